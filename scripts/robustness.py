"""Robustness to model error: (i) vs (ii) when the controller's model is off from the plant.

For each robot and each case the controllers' (and estimator's) model has one parameter off by
±ERROR (default 20 %): the appendage stiffness K_f (``model_error.stiffness``, eq. 19 and the
observer use it too), the appendage links' inertia (``model_error.appendage_mass``) or the base's
(``model_error.base_inertia``); the plant keeps the true values (:meth:`spacebot.SpaceRobot.perturbed`).
Both experiments run with the same wrong model, and the table gives the residual tip vibration (RMS
over the last 3 s) of each and the ratio (ii)/(i): below 1, the simultaneous control still
suppresses the vibration; the end-point error (the largest distance from the goal after t_f) says whether
the task still holds, and the smallest null-space authority γ after t_f (:mod:`spacebot.analysis.authority`)
whether the self-motion stayed where the suppression can act. Each robot runs its
own default trial (the paper robot: ``spacebot compare``'s experiment, the beam plant, the velocity-loop
servo, the lab sensors), and (ii) runs with each null space of ``--null-spaces``: eq. (18) as the paper
writes it (``paper``) and with the authority term (``authority``, :func:`spacebot.control.authority_acceleration`).

Eq. (18) and (25) resolve the end-point velocity through the model's generalized Jacobian, open loop: a wrong
model moves the end point off the goal under both laws. ``--position-gain`` runs every case with the end-point
position feedback ẋ_e^d + K_p (x_e^d − x̂_e) (``controller.position_gain_per_s``, x̂_e from the motion capture's
base pose and the encoders), for (i) and (ii) alike; give several gains for one table per gain. After the table
the targets of the authority null space (γ after t_f ≥ 0.005, (ii)/(i) ≤ 0.3, within 1 mm of the goal
after t_f, collision-free) are judged over every case of each robot, null space and gain. Each row also
gives (ii)'s smallest clearance between the bodies that must not touch (:func:`spacebot.analysis.clearance.trial_clearance`,
with the plant's geometry, as ``spacebot compare`` checks it; "(collision)" marks a penetrating trial).

python scripts/robustness.py                                   # paper and orbit-panda, ±20 %, both null spaces
python scripts/robustness.py --robots paper --position-gain 0 4  # without and with end-point position feedback
python scripts/robustness.py --robots paper --error 0.5 --sensors ideal --out runs/robustness
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spacebot.analysis.authority import controller_model, min_gamma_after_t_f
from spacebot.analysis.claims import format_claim
from spacebot.analysis.clearance import trial_clearance
from spacebot.analysis.gain_map import GAMMA_FLOOR, GOAL_BOUND_M, TIP_RATIO_BOUND, TargetResult
from spacebot.analysis.metrics import trial_metrics
from spacebot.analysis.plots import _new_figure, save_figure
from spacebot.apps.arg_types import finite_number
from spacebot.apps.command import run_command
from spacebot.files import write_text_atomic
from spacebot.model.registry import get_robot
from spacebot.model.robot import SpaceRobot
from spacebot.run_folder import run_folder
from spacebot.sim.config import TrialConfig, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.sensors import SENSOR_PRESET_NAMES
from spacebot.sim.setup import default_config, plant_robot
from spacebot.sim.trial import TrialDiverged

PROG = "robustness"
"""The script's name in its error lines."""
PARAMETERS = ("stiffness", "appendage_mass", "base_inertia")
"""The ``model_error`` keys varied, one at a time."""


@dataclass(frozen=True)
class Case:
    """One robot with one model error: the residual vibration of (i) and (ii), the largest distance from the
    goal after t_f of each, and of (ii) the smallest null-space authority γ after t_f and the smallest clearance
    [m] and whether any pair penetrated; both laws with the end-point position gain ``position_gain_per_s`` [1/s]."""

    robot: str
    null_space: str
    parameter: str
    error: float
    rigid_tip_rms_m: float
    simultaneous_tip_rms_m: float
    simultaneous_goal_error_m: float
    simultaneous_min_gamma: float = math.nan
    position_gain_per_s: float = 0.0
    rigid_goal_error_m: float = math.nan
    simultaneous_min_clearance_m: float = math.nan
    simultaneous_penetrating: bool = False

    @property
    def label(self) -> str:
        return "nominal" if self.error == 0.0 else f"{self.parameter} {self.error:+.0%}"

    @property
    def group(self) -> str:
        """The robot, the null space of (ii) and a nonzero position gain, e.g. ``paper, authority, K_p = 2/s``."""
        gain = f", K_p = {self.position_gain_per_s:g}/s" if self.position_gain_per_s else ""
        return f"{self.robot}, {self.null_space}{gain}"

    @property
    def ratio(self) -> float:
        """Residual vibration (ii)/(i); NaN when either diverged."""
        if not (self.rigid_tip_rms_m > 0.0) or math.isnan(self.simultaneous_tip_rms_m):
            return math.nan
        return self.simultaneous_tip_rms_m / self.rigid_tip_rms_m


def cases(error: float) -> list[tuple[str, float]]:
    """(parameter, relative error) of every case: the nominal model, then each parameter at ±error."""
    return [("none", 0.0)] + [(p, s * error) for p in PARAMETERS for s in (-1.0, 1.0)]


@dataclass(frozen=True)
class _Run:
    """What one trial gives the table; NaN for a diverged trial (or a quantity after t_f of one ending before)."""

    tip_rms_m: float = math.nan
    goal_error_m: float = math.nan
    min_gamma: float = math.nan
    min_clearance_m: float = math.nan
    penetrating: bool = False


def _run(config: TrialConfig, robot: SpaceRobot, *, authority: bool = True) -> _Run:
    """Residual tip RMS, largest goal distance after t_f, smallest γ after t_f (``authority``) and smallest
    clearance of one trial of ``config`` on ``robot``."""
    try:
        trial = run_trial(config, robot=robot)
    except TrialDiverged:
        return _Run()
    m = trial_metrics(trial)
    clearance = trial_clearance(trial, plant_robot(config, robot))
    return _Run(
        m.residual_tip_rms_m,
        m.goal_max_distance_after_m,
        min_gamma_after_t_f(trial, controller_model(config, robot)) if authority else math.nan,
        clearance.min_clearance_m,
        clearance.penetrating,
    )


@dataclass(frozen=True)
class CaseTrials:
    """The trials of one case, validated before any runs: (i) once, (ii) with each null space (name, config)."""

    parameter: str
    error: float
    rigid: TrialConfig
    simultaneous: tuple[tuple[str, TrialConfig], ...]


def case_trials(
    parameter: str,
    error: float,
    base: TrialConfig,
    null_spaces: Sequence[str] = (),
    position_gain_per_s: float | None = None,
) -> CaseTrials:
    """The trials of the case ``model_error.<parameter> = error``: (i), and (ii) with each null space of
    ``null_spaces`` (none given: the one of ``base``), both with the end-point position gain
    ``position_gain_per_s`` [1/s] (None: the one of ``base``)."""
    config = base if parameter == "none" else with_overrides(base, {f"model_error.{parameter}": error})
    if position_gain_per_s is not None:
        config = with_overrides(config, {"controller.position_gain_per_s": position_gain_per_s})
    simultaneous = tuple(
        (ns, with_overrides(config, {"controller.kind": "simultaneous", "controller.null_space": ns}))
        for ns in null_spaces or (config.controller.null_space,)
    )
    return CaseTrials(parameter, error, with_overrides(config, {"controller.kind": "rigid"}), simultaneous)


def run_case(
    name: str,
    parameter: str,
    error: float,
    base: TrialConfig,
    robot: SpaceRobot,
    null_spaces: Sequence[str] = (),
    position_gain_per_s: float | None = None,
) -> list[Case]:
    """Both experiments of robot ``name`` with ``model_error.<parameter> = error``: (i) once, (ii) with each
    null space of ``null_spaces`` (none given: the one of ``base``), both with the end-point position gain
    ``position_gain_per_s`` [1/s] (None: the one of ``base``)."""
    return run_trials(name, case_trials(parameter, error, base, null_spaces, position_gain_per_s), robot)


def run_trials(name: str, trials: CaseTrials, robot: SpaceRobot) -> list[Case]:
    """The rows of one case of robot ``name``: its trials run on ``robot``, (i) once, (ii) with each null space."""
    gain = trials.rigid.controller.position_gain_per_s
    rigid = _run(trials.rigid, robot, authority=False)
    out = []
    for null_space, config in trials.simultaneous:
        ii = _run(config, robot)
        out.append(
            Case(
                name,
                null_space,
                trials.parameter,
                trials.error,
                rigid.tip_rms_m,
                ii.tip_rms_m,
                ii.goal_error_m,
                ii.min_gamma,
                position_gain_per_s=gain,
                rigid_goal_error_m=rigid.goal_error_m,
                simultaneous_min_clearance_m=ii.min_clearance_m,
                simultaneous_penetrating=ii.penetrating,
            )
        )
    return out


def table(results: Sequence[Case]) -> str:
    """The results as an aligned text table (the columns of the first tables first, the added ones after)."""
    header = (
        "robot",
        "null space",
        "model error",
        "(i) tip RMS [mm]",
        "(ii) tip RMS [mm]",
        "(ii)/(i)",
        "(ii) goal after t_f [mm]",
        "(ii) min γ after t_f",
        "(i) goal after t_f [mm]",
        "(ii) min clearance [mm]",
        "K_p [1/s]",
    )
    rows = [
        (
            c.robot,
            c.null_space,
            c.label,
            f"{1e3 * c.rigid_tip_rms_m:.4g}",
            f"{1e3 * c.simultaneous_tip_rms_m:.4g}",
            f"{c.ratio:.3g}",
            f"{1e3 * c.simultaneous_goal_error_m:.3g}",
            f"{c.simultaneous_min_gamma:.3g}",
            f"{1e3 * c.rigid_goal_error_m:.3g}",
            f"{1e3 * c.simultaneous_min_clearance_m:.3g}" + (" (collision)" if c.simultaneous_penetrating else ""),
            f"{c.position_gain_per_s:g}",
        )
        for c in results
    ]
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]

    def line(r: Sequence[str]) -> str:
        return "  ".join(
            [*(c.ljust(w) for c, w in zip(r[:3], widths[:3], strict=True))]
            + [c.rjust(w) for c, w in zip(r[3:], widths[3:], strict=True)]
        )

    return "\n".join([line(header), "  ".join("-" * w for w in widths), *(line(r) for r in rows)])


def _worst(cases_: Sequence[Case], value: Callable[[Case], float], largest: bool) -> tuple[float, str]:
    """The largest (or smallest) ``value`` over ``cases_`` and its case's label; NaN and the first such case if any is NaN."""
    undefined = [c for c in cases_ if math.isnan(value(c))]
    if undefined:
        return math.nan, undefined[0].label
    pick = (max if largest else min)(cases_, key=value)
    return value(pick), pick.label


def targets(results: Sequence[Case]) -> dict[str, tuple[TargetResult, ...]]:
    """{group (:attr:`Case.group`): its targets judged over every case of the group}: the authority null space's
    targets (those of the gain map, :mod:`spacebot.analysis.gain_map`), residual tip vibration (ii)/(i) ≤ 0.3 in
    every case, γ after t_f ≥ 0.005, (ii) within 1 mm of the goal after t_f, no penetration; a diverged case (NaN)
    fails the target it reads."""
    out: dict[str, tuple[TargetResult, ...]] = {}
    for group in dict.fromkeys(c.group for c in results):
        cases_ = [c for c in results if c.group == group]
        ratio, ratio_at = _worst(cases_, lambda c: c.ratio, True)
        gamma, gamma_at = _worst(cases_, lambda c: c.simultaneous_min_gamma, False)
        goal, goal_at = _worst(cases_, lambda c: c.simultaneous_goal_error_m, True)
        # shown beside the goal: (i) resolves the end point open loop too
        rigid_goal, _ = _worst(cases_, lambda c: c.rigid_goal_error_m, True)
        hits = [c.label for c in cases_ if c.simultaneous_penetrating]
        out[group] = (
            TargetResult("tip_ratio_in_every_case", ratio <= TIP_RATIO_BOUND,
                         f"worst {ratio:.3g} ({ratio_at}) ≤ {TIP_RATIO_BOUND:g}", ratio, TIP_RATIO_BOUND),
            TargetResult("gamma_after_t_f_above_floor", gamma >= GAMMA_FLOOR,
                         f"smallest {gamma:.3g} ({gamma_at}) ≥ {GAMMA_FLOOR:g}", gamma, GAMMA_FLOOR),
            TargetResult("goal_within_1_mm_after_t_f", goal <= GOAL_BOUND_M,
                         f"worst {1e3 * goal:.3g} mm ({goal_at}) ≤ {1e3 * GOAL_BOUND_M:g} mm; (i) worst {1e3 * rigid_goal:.3g} mm",
                         goal, GOAL_BOUND_M),
            TargetResult("no_penetration", not hits, f"collision in {', '.join(hits)}" if hits else "collision-free",
                         float(len(hits)), 0.0),
        )  # fmt: skip
    return out


def plot(results: Sequence[Case], path: Path) -> Path:
    """Bars of (ii)/(i) per case, one series per robot and null space; the line at 1 is 'no suppression left'."""
    robots = list(dict.fromkeys(c.group for c in results))
    labels = list(dict.fromkeys(c.label for c in results))
    fig = _new_figure((max(6.0, 1.1 * len(labels)), 3.8))
    ax = fig.subplots()
    width = 0.8 / max(len(robots), 1)
    x = np.arange(len(labels))
    for i, name in enumerate(robots):
        by_label = {c.label: c.ratio for c in results if c.group == name}
        ax.bar(x + (i - (len(robots) - 1) / 2) * width, [by_label.get(lb, np.nan) for lb in labels], width, label=name)
    ax.axhline(1.0, color="0.3", linestyle="--", linewidth=0.8)
    ax.set_xticks(x, labels, rotation=30, ha="right", fontsize="small")
    ax.set(ylabel="residual vibration (ii)/(i)", title="Suppression under model error (controller's model vs plant)")
    ax.set_yscale("log")
    ax.legend(fontsize="small")
    ax.grid(True, axis="y", linewidth=0.3, alpha=0.5)
    return save_figure(fig, path)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--robots", nargs="+", default=["paper", "orbit-panda"], help="robot names (default: %(default)s)"
    )
    parser.add_argument(
        "--error",
        type=finite_number(0.0, "a finite relative model error (0.2: ±20 %)"),
        default=0.2,
        help="relative model error, ± (default: %(default)s)",
    )
    parser.add_argument(
        "--sensors", choices=SENSOR_PRESET_NAMES, default=None, help="sensor preset (default: the robot's)"
    )
    parser.add_argument("--estimator", choices=["eq19", "observer"], default="eq19", help="estimator.kind")
    parser.add_argument(
        "--null-spaces",
        nargs="+",
        choices=["paper", "authority"],
        default=["paper", "authority"],
        help="eq. (18)'s null space(s) for (ii) (default: both)",
    )
    parser.add_argument(
        "--position-gain",
        nargs="+",
        type=float,
        default=[0.0],
        metavar="K_P",
        help="end-point position feedback gain(s) K_p [1/s] of both laws, controller.position_gain_per_s; "
        "several: every case with each (default: 0, the paper's open-loop ẋ_e^d)",
    )
    parser.add_argument("--duration", type=float, default=None, help="trial length [s] (default: the robot's)")
    parser.add_argument("--out", type=Path, default=Path("runs/robustness"), help="folder of the table and the plot")
    args = parser.parse_args(argv)
    # every robot is loaded and every trial built (so validated) before the first one runs
    robots = {name: get_robot(name) for name in dict.fromkeys(args.robots)}  # an unknown name: the known ones
    overrides: dict[str, object] = {"estimator.kind": args.estimator}
    if args.sensors is not None:
        overrides["sensors.preset"] = args.sensors
    if args.duration is not None:
        overrides["duration_s"] = args.duration
    plan: list[tuple[str, CaseTrials]] = []
    for name in args.robots:
        base = with_overrides(default_config(name), overrides)
        for gain in args.position_gain:
            for parameter, error in cases(args.error):
                plan.append((name, case_trials(parameter, error, base, args.null_spaces, gain)))
    configs = {
        f"{name} K_p={trials.rigid.controller.position_gain_per_s:g} {trials.parameter} {trials.error:+g} {law}": config
        for name, trials in plan
        for law, config in [("rigid", trials.rigid), *trials.simultaneous]
    }
    names = ["robustness.json", "robustness.png"]
    with run_folder(args.out, names, configs):
        results = []
        for name, trials in plan:
            for case in run_trials(name, trials, robots[name]):
                results.append(case)
                print(
                    f"  {case.group}: {case.label}: (ii)/(i) = {case.ratio:.3f}, "
                    f"goal after t_f {1e3 * case.simultaneous_goal_error_m:.3g} mm, "
                    f"min γ {case.simultaneous_min_gamma:.3g}",
                    file=sys.stderr,
                    flush=True,
                )
        print(table(results))
        print("\ntargets (the authority null space's; eq. 18's own, paper, judged alongside):")
        for group, judged in targets(results).items():
            print(f"{group}:")
            for target in judged:
                print(format_claim(target))
        doc = [dict(robot=c.robot, null_space=c.null_space, case=c.label, parameter=c.parameter, error=c.error, ratio=c.ratio,
                    rigid_tip_rms_m=c.rigid_tip_rms_m, simultaneous_tip_rms_m=c.simultaneous_tip_rms_m,
                    simultaneous_goal_error_m=c.simultaneous_goal_error_m,
                    simultaneous_min_gamma=c.simultaneous_min_gamma, position_gain_per_s=c.position_gain_per_s,
                    rigid_goal_error_m=c.rigid_goal_error_m, simultaneous_min_clearance_m=c.simultaneous_min_clearance_m,
                    simultaneous_penetrating=c.simultaneous_penetrating) for c in results]  # fmt: skip
        write_text_atomic(args.out / "robustness.json", json.dumps(doc, indent=2) + "\n")
        path = plot(results, args.out / "robustness.png")
    print(f"\nwrote {args.out / 'robustness.json'}, {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_command(lambda: main(sys.argv[1:]), prog=PROG))
