"""How many joints the beam plant needs: the paper's experiment on chains of N = 1 … 8 fitted joints.

For each N the paper robot's appendage in the plant is the cantilever as N virtual joints fitted to its
first N modes (``plant.appendage = "beam"``), the controller keeping its single virtual joint; the script
runs (i) rigid and (ii) simultaneous and prints, against N = 8 (the reference):

- f1 fit: the chain's first fixed-base eigenfrequency against the FE beam's (the fit's own error);
- f1 robot: the plant's first appendage mode with the base free and the arm held (``mode_frequency_hz``);
- the claims' figures of :func:`spacebot.analysis.metrics.trial_metrics` for (i) and (ii): residual tip
  vibration RMS, base-attitude oscillation, velocity error after t_f, goal distance after t_f.

The chosen N is the smallest whose first modes are within 1 % and whose figures are within 5 % of N = 8.

    python scripts/beam_convergence.py
    python scripts/beam_convergence.py --max-joints 6 --engine python
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from tqdm import tqdm

from spacebot.analysis.metrics import TrialMetrics, trial_metrics
from spacebot.dynamics import mode_frequency_hz
from spacebot.model.appendage import beam_from_params
from spacebot.model.multimode import chain_frequencies_hz
from spacebot.model.params import PAPER_ROBOT
from spacebot.model.registry import BEAM_JOINTS_MAX, beam_robot
from spacebot.sim.config import TrialConfig, with_overrides
from spacebot.sim.run import run_trial

FIGURES: tuple[tuple[str, str, float], ...] = (
    ("residual_tip_rms_m", "tip mm", 1e3),
    ("base_attitude_oscillation_rad", "att mrad", 1e3),
    ("velocity_rms_error_after_mps", "vel mm/s", 1e3),
    ("goal_max_distance_after_m", "goal mm", 1e3),
)
"""The claims' figures: metric, column title, display scale."""
MODE_TOLERANCE = 0.01
FIGURE_TOLERANCE = 0.05


@dataclass(frozen=True)
class Row:
    """One N of the study: the first mode's fit error, the plant's first mode [Hz], each law's metrics."""

    n_joints: int
    fit_error: float
    robot_mode_hz: float
    rigid: TrialMetrics
    simultaneous: TrialMetrics

    def figures(self) -> list[float]:
        """The claims' figures, (i) then (ii), in :data:`FIGURES` order."""
        return [getattr(m, name) for m in (self.rigid, self.simultaneous) for name, _, _ in FIGURES]


def first_mode_fit_error(n_joints: int) -> float:
    """The chain's first fixed-base eigenfrequency against the FE cantilever's, relative."""
    robot = beam_robot(n_joints)
    H = pin.crba(robot.model, robot.model.createData(), robot.initial_configuration())
    M = H[np.ix_(robot.app_v, robot.app_v)]
    f_chain = chain_frequencies_hz(0.5 * (M + M.T), np.asarray(robot.stiffness))[0]
    f_beam = beam_from_params(PAPER_ROBOT.appendage).fe_frequencies_hz(1)[0]
    return float(f_chain / f_beam - 1.0)


def study_row(n_joints: int, base: TrialConfig, engine: str | None) -> Row:
    """Run (i) and (ii) on the N-joint beam plant."""
    robot = beam_robot(n_joints)
    laws = {}
    for kind in ("rigid", "simultaneous"):
        config = with_overrides(base, {"plant.beam_joints": n_joints, "controller.kind": kind})
        laws[kind] = trial_metrics(run_trial(config, engine=engine))
    mode_hz = mode_frequency_hz(robot, robot.initial_configuration())
    return Row(n_joints, first_mode_fit_error(n_joints), mode_hz, laws["rigid"], laws["simultaneous"])


def relative(value: float, reference: float) -> float:
    return abs(value - reference) / abs(reference) if reference else abs(value)


def table(rows: list[Row]) -> tuple[str, int | None]:
    """The study as text, and the smallest N within the tolerances of the last row (the reference)."""
    ref = rows[-1]
    titles = [f"{law} {title}" for law in ("(i)", "(ii)") for _, title, _ in FIGURES]
    scales = [scale for _ in range(2) for _, _, scale in FIGURES]
    header = ["N", "f1 fit", "f1 robot Hz", "vs ref", *titles, "worst vs ref", "ok"]
    lines = []
    chosen: int | None = None
    for row in rows:
        mode_off = relative(row.robot_mode_hz, ref.robot_mode_hz)
        offs = [relative(v, r) for v, r in zip(row.figures(), ref.figures(), strict=True)]
        ok = abs(row.fit_error) <= MODE_TOLERANCE and mode_off <= MODE_TOLERANCE and max(offs) <= FIGURE_TOLERANCE
        if ok and chosen is None:
            chosen = row.n_joints
        cells = [
            str(row.n_joints),
            f"{row.fit_error:+.1e}",
            f"{row.robot_mode_hz:.4f}",
            f"{mode_off:.2%}",
            *(f"{v * s:.4g}" for v, s in zip(row.figures(), scales, strict=True)),
            f"{max(offs):.1%}",
            "yes" if ok else "no",
        ]
        lines.append(cells)
    widths = [max(len(c) for c in col) for col in zip(header, *lines, strict=True)]
    text = [" ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in [header, *lines]]
    return "\n".join(text), chosen


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--max-joints",
        type=int,
        default=BEAM_JOINTS_MAX,
        help=f"the reference N, the largest run (default {BEAM_JOINTS_MAX})",
    )
    parser.add_argument(
        "--engine", choices=("compiled", "python"), default=None, help="the loop (default: compiled if built)"
    )
    parser.add_argument("--duration", type=float, default=10.0, help="trial length [s] (default 10, the paper's)")
    args = parser.parse_args(argv)
    if not 1 <= args.max_joints <= BEAM_JOINTS_MAX:
        parser.error(f"--max-joints must be in 1 … {BEAM_JOINTS_MAX}")
    base = with_overrides(TrialConfig(), {"plant.appendage": "beam", "duration_s": args.duration})
    rows = [study_row(n, base, args.engine) for n in tqdm(range(1, args.max_joints + 1), desc="N", unit="plant")]
    text, chosen = table(rows)
    print(text)
    print(
        f"smallest N within {MODE_TOLERANCE:.0%} (first mode) and {FIGURE_TOLERANCE:.0%} (figures) of N = "
        f"{args.max_joints}: {chosen}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
