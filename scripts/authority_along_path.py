"""The null-space authority γ and the workspace margin along the paper's paths, (i) and (ii).

    python scripts/authority_along_path.py              # 10 s trials, ideal sensors
    python scripts/authority_along_path.py --duration 4

γ = |P Ĥ_fmᵀ|² / |Ĥ_fmᵀ|² says how much of eq. (16) survives the projection of eq. (18); the margin
is how far the end point stays inside the arm's reach (the workspace boundary).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pinocchio as pin

from spacebot.apps.arg_types import whole_number
from spacebot.apps.command import run_command
from spacebot.dynamics import null_space_authority
from spacebot.model.params import PAPER_ROBOT
from spacebot.model.robot import load_robot
from spacebot.sim.config import idealised_paper_law, with_overrides
from spacebot.sim.run import run_trial

PROG = "authority_along_path"
"""The script's name in its error lines."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--duration", type=float, default=10.0, help="trial length [s] (default: %(default)s)")
    parser.add_argument(
        "--every",
        type=whole_number(1, "a whole number of control steps"),
        default=25,
        help="evaluate every N-th control step (default: %(default)s)",
    )
    args = parser.parse_args(argv)
    # both trials are built (so validated) before the first one runs
    configs = {
        kind: with_overrides(idealised_paper_law(), {"controller.kind": kind, "duration_s": args.duration})
        for kind in ("rigid", "simultaneous")
    }
    robot = load_robot()
    data = robot.model.createData()
    reach = PAPER_ROBOT.arm.reach_m
    print(f"{'controller':>13} {'γ min':>8} {'γ max':>8} {'γ end':>8} {'margin min [mm]':>16}")
    for kind, config in configs.items():
        trial = run_trial(config, robot=robot)
        gammas, distances = [], []
        for q in trial.q[:: args.every]:
            gammas.append(null_space_authority(robot, q))
            pin.framesForwardKinematics(robot.model, data, q)
            shoulder = data.oMi[robot.arm_joint_ids[0]].translation
            distances.append(np.linalg.norm((data.oMf[robot.end_point_frame_id].translation - shoulder)[:2]))
        print(
            f"{kind:>13} {min(gammas):8.4f} {max(gammas):8.4f} {gammas[-1]:8.4f} {1e3 * (reach - max(distances)):16.1f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(run_command(lambda: main(sys.argv[1:]), prog=PROG))
