"""The ``spacebot`` command line: ``report``, ``trial``, ``compare``."""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from spacebot.errors import SpacebotError

DEFAULT_OUT = Path("runs")
PLUGGED_COMMANDS: tuple[str, ...] = ("spacebot.cli_sweep", "spacebot.cli_robots")
"""Modules whose ``add_commands(subparsers)`` adds more commands (one module per command group)."""


def _add_trial_options(p: argparse.ArgumentParser, *, controller: bool) -> None:
    if controller:
        p.add_argument(
            "--controller",
            choices=["rigid", "simultaneous", "suppression"],
            default=None,
            help="control law: rigid (eq. 25), simultaneous (eq. 18), suppression alone (eq. 17) "
            "(default: the config's, simultaneous)",
        )
    p.add_argument("--config", type=Path, default=None, help="TOML file with a trial config (see scripts/*.toml)")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="trial length in seconds (default: 10)")
    p.add_argument("--sensors", choices=["ideal", "lab"], default=None, help="sensor preset (default: ideal)")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override any config value, e.g. --set controller.D_c=2.0 --set estimator.cutoff_hz=8 (repeatable)",
    )
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="output folder (default: runs/<command>)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _config_from(args: argparse.Namespace, **fixed: Any) -> Any:
    from spacebot.config import TrialConfig, load_config, parse_override, with_overrides

    config = load_config(args.config) if args.config else TrialConfig()
    overrides: dict[str, Any] = {}
    if getattr(args, "controller", None):
        overrides["controller.kind"] = args.controller
    if args.duration is not None:
        overrides["duration_s"] = args.duration
    if args.sensors:
        overrides["sensors.preset"] = args.sensors
    overrides.update(parse_override(o) for o in args.overrides)
    overrides.update(fixed)
    return with_overrides(config, overrides)


@contextmanager
def _progress_bar(label: str, quiet: bool) -> Iterator[Callable[[int, int], None] | None]:
    """A tqdm bar that appears only for runs longer than a second."""
    if quiet:
        yield None
        return
    from tqdm import tqdm

    bar: Any = None

    def update(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, desc=label, unit="step", delay=1.0, leave=False, dynamic_ncols=True)
        bar.n = done
        bar.refresh()

    try:
        yield update
    finally:
        if bar is not None:
            bar.close()


def _run_and_save(config: Any, path: Path, label: str, quiet: bool) -> Any:
    """Run one trial; on Ctrl-C or divergence save what was logged, then re-raise."""
    from spacebot.loop import TrialDiverged, TrialInterrupted, run_trial

    start = time.perf_counter()
    with _progress_bar(label, quiet) as progress:
        try:
            trial = run_trial(config, progress=progress)
        except TrialInterrupted as exc:
            exc.trial.save(path)
            print(f"interrupted: the partial log ({len(exc.trial)} samples) is in {path}", file=sys.stderr)
            raise
        except TrialDiverged as exc:
            exc.trial.save(path)
            raise SpacebotError(f"{exc} (log up to then saved in {path})") from None
    trial.save(path)
    elapsed = time.perf_counter() - start
    print(
        f"{label}: {config.duration_s:g} s simulated in {elapsed:.1f} s ({config.duration_s / elapsed:.0f}x real time) -> {path}"
    )
    return trial


def _cmd_report(args: argparse.Namespace) -> int:
    from spacebot.report import model_report
    from spacebot.robot import load_robot

    robot = load_robot(args.urdf, root=args.root)
    print(robot)
    print(model_report(robot))
    return 0


def _cmd_trial(args: argparse.Namespace) -> int:
    from spacebot.metrics import trial_metrics

    config = _config_from(args)
    out = args.out or DEFAULT_OUT / "trial"
    trial = _run_and_save(config, out / f"{config.controller.kind}.npz", config.controller.kind, args.quiet)
    metrics = trial_metrics(trial)
    for name, value in metrics.as_dict().items():
        print(f"  {name:34s} {value:.6g}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from spacebot.metrics import comparison_table, paper_claims, trial_metrics
    from spacebot.plots import fig9

    out = args.out or DEFAULT_OUT / "compare"
    trials = {}
    for kind in ("rigid", "simultaneous"):
        config = _config_from(args, **{"controller.kind": kind})
        label = "(i) rigid" if kind == "rigid" else "(ii) simultaneous"
        trials[kind] = _run_and_save(config, out / f"{kind}.npz", label, args.quiet)
    metrics = {kind: trial_metrics(trial) for kind, trial in trials.items()}
    claims = paper_claims(metrics["rigid"], metrics["simultaneous"])
    fig9(trials["rigid"], trials["simultaneous"], path=out / "fig9.png")
    doc: dict[str, Any] = {kind: m.as_dict() for kind, m in metrics.items()}
    doc["claims"] = claims
    (out / "metrics.json").write_text(json.dumps(doc, indent=2) + "\n")
    print()
    print(comparison_table(metrics["rigid"], metrics["simultaneous"]))
    print()
    for claim, holds in claims.items():
        print(f"  [{'x' if holds else ' '}] {claim}")
    print(f"\nwrote {out / 'rigid.npz'}, {out / 'simultaneous.npz'}, {out / 'fig9.png'}, {out / 'metrics.json'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="spacebot",
        description="Simulate and control a free-flying space robot with a flexible appendage "
        "(virtual joint model). Start with `spacebot compare`: the paper's experiment (i) vs. (ii).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "compare",
        help="run the paper's experiment: (i) rigid-model vs. (ii) simultaneous control, Fig. 9 and metrics",
        description="Run experiments (i) end-point control on the fully rigid model (eq. 25) and (ii) "
        "simultaneous end-point and vibration-suppression control (eq. 18); write rigid.npz, "
        "simultaneous.npz, fig9.png and metrics.json, and print the comparison.",
    )
    _add_trial_options(p, controller=False)
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser(
        "trial",
        help="run one trial with one controller and save its log",
        description="Run one trial of the paper's experiment and write DIR/<controller>.npz.",
    )
    _add_trial_options(p, controller=True)
    p.set_defaults(func=_cmd_trial)

    p = sub.add_parser(
        "report",
        help="print a short report of the robot model",
        description="Print masses, K_f, the virtual joint's eigenfrequency and the null-space authority γ.",
    )
    p.add_argument("--urdf", default=None, help="URDF file (default: the paper's robot)")
    p.add_argument(
        "--root", default="free-flyer", choices=["free-flyer", "planar"], help="root joint (default: %(default)s)"
    )
    p.set_defaults(func=_cmd_report)
    for module in PLUGGED_COMMANDS:
        importlib.import_module(module).add_commands(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except SpacebotError as exc:
        print(f"spacebot: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("spacebot: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
