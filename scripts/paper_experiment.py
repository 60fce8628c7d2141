"""The paper's experiment, (i) rigid vs. (ii) simultaneous, as a script to edit and rerun.

    python scripts/paper_experiment.py                  # 10 s trials of spacebot compare's default, into runs/paper
    python scripts/paper_experiment.py --set controller.D_c=2.0 --out runs/dc2

Change the gains below (or pass --set KEY=VALUE) and rerun; the figure and table follow.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from spacebot.analysis.claims import claim_mark, paper_claims, rest_trial_config
from spacebot.analysis.formatting import comparison_table
from spacebot.analysis.metrics import trial_metrics
from spacebot.analysis.plots import fig9
from spacebot.apps.command import run_command
from spacebot.run_folder import run_folder
from spacebot.sim.config import parse_override, robot_config, with_overrides
from spacebot.sim.run import run_trial

PROG = "paper_experiment"
"""The script's name in its error lines."""

# Edit here: the experiment as the paper ran it (Sec. IV.C), over the paper robot's defaults
# (robot_config("paper"): the beam plant, the velocity-loop servo, the lab sensors).
EXPERIMENT = {
    "duration_s": 10.0,
    "controller.D_c": 5.0,
    "controller.D_q": 1.0,
    "estimator.cutoff_hz": 5.0,
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--out", type=Path, default=Path("runs/paper"), help="output folder (default: %(default)s)")
    parser.add_argument("--duration", type=float, default=None, help="trial length [s] (default: 10)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    settings = dict(EXPERIMENT)
    if args.duration is not None:
        settings["duration_s"] = args.duration
    settings.update(parse_override(o) for o in args.overrides)
    # the trials are built (so validated) before the first one runs
    configs = {
        kind: with_overrides(robot_config("paper"), {**settings, "controller.kind": kind})
        for kind in ("rigid", "simultaneous")
    }
    # the rest trial: (ii) with the end point at rest, the floor of "the arm keeps moving after t_f"
    rest_config = rest_trial_config(with_overrides(robot_config("paper"), settings))
    with run_folder(args.out, ["rigid.npz", "simultaneous.npz", "fig9.png"], {**configs, "rest": rest_config}):
        trials = {}
        for kind, config in configs.items():
            trials[kind] = run_trial(config)
            trials[kind].save(args.out / f"{kind}.npz")
        rest = trial_metrics(run_trial(rest_config))
        rigid, simultaneous = (trial_metrics(trials[k]) for k in ("rigid", "simultaneous"))
        fig9(trials["rigid"], trials["simultaneous"], path=args.out / "fig9.png")
    print(comparison_table(rigid, simultaneous))
    for claim, holds in paper_claims(rigid, simultaneous, rest).items():
        print(f"  {claim_mark(holds)} {claim}")
    print(f"wrote {args.out}/rigid.npz, simultaneous.npz, fig9.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_command(lambda: main(sys.argv[1:]), prog=PROG))
