"""How often the paper's experiment meets every claim and target, over sensor seeds, for each null space of (ii).

Each seed is one ``spacebot compare``: (i) rigid, (ii) simultaneous and the rest trial on the default experiment
(the beam plant, the velocity-loop servo, the lab sensors drawn from that seed), judged by the verdict of the
acceptance tests (``tests/acceptance/targets.py``: the claims of Sec. IV.D, the default experiment's targets and the
bodies' clearance).
(ii) runs with each null space of ``--null-spaces``: eq. (18) as the paper writes it (``paper``) and with the
authority term (``authority``, the experiment's default). The table gives the passes, the pass fraction with
its 95 % Wilson interval (``scipy.stats.binomtest``), and how often each claim or target failed.

python scripts/seed_pass.py                                    # 100 seeds, both null spaces, on every core
python scripts/seed_pass.py --seeds 20 --set plant.beam_joints=8 --set plant.beam_damping_ratio=0.002
python scripts/seed_pass.py --seeds 20 --set duration_s=30 --csv runs/seed_pass.csv
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import os
import sys
from collections import Counter
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from scipy.stats import binomtest
from tqdm import tqdm

from spacebot.analysis.claims import rest_trial_config
from spacebot.apps.arg_types import whole_number
from spacebot.apps.command import run_command
from spacebot.files import write_atomic
from spacebot.model.registry import get_robot
from spacebot.run_folder import check_output_folder
from spacebot.sim.config import TrialConfig, parse_override, robot_config, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.setup import plant_robot
from spacebot.sim.trial import TrialDiverged

PROG = "seed_pass"
"""The script's name in its error lines."""
NULL_SPACES = ("authority", "paper")
ACCEPTANCE = Path(__file__).resolve().parent.parent / "tests" / "acceptance" / "targets.py"
"""The acceptance bars and the verdict of one experiment, which the acceptance tests hold the experiment to."""


def _acceptance() -> ModuleType:
    """``tests/acceptance/targets.py`` as a module (registered in ``sys.modules``: its dataclasses look it up)."""
    name = "spacebot_acceptance_targets"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ACCEPTANCE)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


KINDS: tuple[str, ...] = _acceptance().KINDS
"""The two experiments of the paper, (i) and (ii), by ``controller.kind``."""


def seed_configs(overrides: dict[str, Any], null_space: str, seed: int) -> dict[str, TrialConfig]:
    """The trials of one experiment, validated: each law of :data:`KINDS` and ``"rest"``, the rest trial of (ii),
    with ``overrides``, (ii)'s ``null_space`` and the sensor ``seed``."""
    base = with_overrides(
        robot_config("paper"), {**overrides, "controller.null_space": null_space, "sensors.seed": seed}
    )
    configs = {kind: with_overrides(base, {"controller.kind": kind}) for kind in KINDS}
    return {**configs, "rest": rest_trial_config(configs["simultaneous"])}


def one_seed(overrides: dict[str, Any], null_space: str, seed: int) -> dict[str, Any]:
    """The verdict of the experiment with ``overrides`` for (ii)'s ``null_space`` and the sensor ``seed``."""
    return judge_seed(null_space, seed, seed_configs(overrides, null_space, seed))


def judge_seed(null_space: str, seed: int, configs: dict[str, TrialConfig]) -> dict[str, Any]:
    """The verdict of one experiment, its trials :func:`seed_configs`'s ``configs``: its row of the table."""
    robot = get_robot("paper")
    row: dict[str, Any] = {"null_space": null_space, "seed": seed}
    try:
        trials = {kind: run_trial(configs[kind], robot=robot) for kind in KINDS}
        rest = run_trial(configs["rest"], robot=robot)
    except TrialDiverged as exc:
        return {**row, "passed": False, "failed": f"diverged: {exc}", "tip_ratio": float("nan")}
    plants = {kind: plant_robot(configs[kind], robot) for kind in KINDS}
    verdict = _acceptance().experiment_verdict(trials, rest, plants)
    m = verdict.metrics
    return {
        **row,
        "passed": verdict.passed,
        "failed": " ".join(verdict.failed()),
        "tip_ratio": m["simultaneous"].residual_tip_rms_m / m["rigid"].residual_tip_rms_m,
        "goal_mm": 1e3 * m["simultaneous"].goal_max_distance_after_m,
        "travel_ratio": m["simultaneous"].joint_travel_rad / m["rigid"].joint_travel_rad,
        "rest_travel_after_deg": m["rest"].joint_travel_after_rad * 57.29577951308232,
    }


def _run(args: tuple[str, int, dict[str, TrialConfig]]) -> dict[str, Any]:
    return judge_seed(*args)


def summary(rows: Sequence[dict[str, Any]], null_space: str) -> str:
    """One null space's line: passes, the fraction and its 95 % Wilson interval, the failures by name."""
    mine = [r for r in rows if r["null_space"] == null_space]
    passes = sum(bool(r["passed"]) for r in mine)
    interval = binomtest(passes, len(mine)).proportion_ci(confidence_level=0.95, method="wilson")
    failures = Counter(
        name for r in mine for name in (r["failed"].split() if not r["failed"].startswith("diverged") else ["diverged"])
    )
    worst = ", ".join(f"{name} {n}" for name, n in failures.most_common()) or "none"

    def spread(key: str, fmt: str) -> str:
        values = np.array([r[key] for r in mine if key in r and np.isfinite(r[key])])
        return "n/a" if not values.size else f"{np.median(values):{fmt}} ({values.max():{fmt}})"

    return (
        f"{null_space:10s} {passes:4d} of {len(mine):<4d} {passes / len(mine):6.1%}  "
        f"[{interval.low:6.1%}, {interval.high:6.1%}]  {spread('tip_ratio', '.3f'):>15s}  "
        f"{spread('goal_mm', '.2f'):>13s}  {spread('travel_ratio', '.2f'):>11s}  "
        f"{spread('rest_travel_after_deg', '.1f'):>11s}   failed: {worst}"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--seeds", type=whole_number(1), default=100, metavar="N", help="sensor seeds 0 … N−1 (default: 100)"
    )
    parser.add_argument(
        "--null-spaces",
        nargs="+",
        default=list(NULL_SPACES),
        choices=NULL_SPACES,
        help="(ii)'s null spaces (default: both)",
    )
    parser.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override a config value"
    )
    parser.add_argument(
        "--workers", type=whole_number(1), default=os.cpu_count() or 1, help="processes (default: one per core)"
    )
    parser.add_argument("--csv", type=Path, default=None, metavar="FILE", help="also write every seed's row to FILE")
    args = parser.parse_args(argv)
    overrides = dict(parse_override(text) for text in args.overrides)
    # every experiment's trials are built (a bad key or value refused) and the table's file checked before any runs
    jobs = [(ns, seed, seed_configs(overrides, ns, seed)) for ns in args.null_spaces for seed in range(args.seeds)]
    if args.csv is not None:
        check_output_folder(args.csv.parent, [args.csv.name], option="--csv")
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(tqdm(pool.map(_run, jobs), total=len(jobs), desc="experiments", unit="seed", file=sys.stderr))
    setting = ", ".join(f"{k} = {v}" for k, v in overrides.items()) or "the default experiment"
    print(f"every claim and target of `spacebot compare` over sensor seeds 0-{args.seeds - 1}, {setting}:")
    print(
        f"{'null space':10s} {'passes':>12s} {'fraction':>7s}  {'95 % Wilson':>16s}  {'tip (ii)/(i)':>15s}  "
        f"{'goal [mm]':>13s}  {'travel ×(i)':>11s}  {'rest [deg]':>11s}"
    )
    print(
        f"{'':10s} {'':12s} {'':7s}  {'interval':>16s}  {'median (max)':>15s}  {'after t_f':>13s}  {'':>11s}  {'after t_f':>11s}"
    )
    for ns in args.null_spaces:
        print(summary(rows, ns))
    if args.csv is not None:

        def write_csv(path: Path) -> None:
            with path.open("w", newline="") as f:
                writer = csv.DictWriter(f, fieldnames=list(rows[0]))
                writer.writeheader()
                writer.writerows(rows)

        write_atomic(args.csv, write_csv)
        print(f"wrote {args.csv}")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_command(lambda: main(sys.argv[1:]), prog=PROG))
