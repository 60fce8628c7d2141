"""``spacebot bench``: the loop benchmark of :mod:`spacebot.apps.bench` on the command line.

The library measures and reports figures; the targets the project holds the engines to are judged
here, where they are printed (:data:`TARGETS`).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from spacebot.apps.arg_types import whole_number
from spacebot.files import write_text_atomic

TARGETS: tuple[tuple[str, str, str, float], ...] = (
    ("compiled engine vs the standalone C++ loop", "compiled/cpp", "<=", 1.2),
    ("compiled engine, real time", "realtime", ">=", 150.0),
    ("Python reference vs the standalone C++ loop", "python/cpp", "<=", 40.0),
)
"""(what, figure, comparison, bound): the figure is a ratio of :func:`spacebot.apps.bench.run_bench`'s
``ratios``, or ``realtime``, the compiled engine's real-time factor."""


def judge(doc: dict[str, Any]) -> list[dict[str, Any]]:
    """Each of :data:`TARGETS` against the figures of ``doc``: its value and whether it is met (None: not measured)."""
    out = []
    for what, figure, op, bound in TARGETS:
        value = doc["realtime_factor"]["compiled"] if figure == "realtime" else doc["ratios"][figure]
        met = None if value is None else (value <= bound if op == "<=" else value >= bound)
        out.append({"target": f"{what}: {figure} {op} {bound:g}", "value": value, "met": met})
    return out


def format_targets(judged: list[dict[str, Any]]) -> str:
    """The judged targets as the lines ``spacebot bench`` prints."""
    lines = ["targets:"]
    for row in judged:
        mark = "?" if row["met"] is None else "x" if row["met"] else " "
        value = "not measured" if row["value"] is None else f"{row['value']:.2f}"
        lines.append(f"  [{mark}] {row['target']} ({value})")
    return "\n".join(lines)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``spacebot bench`` (shared with ``scripts/bench.py``)."""
    p.add_argument("--quick", action="store_true", help="a run-through in seconds (0.2 s trials, one repeat)")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="timed trial length (default: 10 s)")
    p.add_argument(
        "--repeats",
        type=whole_number(1, "a whole number of rounds"),
        default=None,
        metavar="N",
        help="interleaved rounds, one trial per engine each (default: 11)",
    )
    p.add_argument("--no-cpp", action="store_true", help="do not build and time the standalone C++ executable")
    p.add_argument(
        "--build-dir",
        type=Path,
        default=None,
        metavar="DIR",
        help="CMake build folder of the standalone executable (default: build/bench; kept, rebuilt incrementally)",
    )
    p.add_argument("--json", type=Path, default=None, metavar="FILE", help="write the figures to FILE as JSON")


def run(args: argparse.Namespace) -> int:
    """Run the benchmark the options ask for, print the tables, write the JSON."""
    from spacebot.apps.bench import QUICK, BenchOptions, format_report, run_bench

    options = QUICK if args.quick else BenchOptions()
    changes: dict[str, object] = {"cpp": not args.no_cpp}
    if args.duration is not None:
        changes["duration_s"] = args.duration
    if args.repeats is not None:
        changes["repeats"] = args.repeats
    if args.build_dir is not None:
        changes["build_dir"] = args.build_dir
    options = dataclasses.replace(options, **changes)  # type: ignore[arg-type]
    doc = run_bench(options)
    judged = judge(doc)
    print()
    print(format_report(doc))
    print()
    print(format_targets(judged))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(args.json, json.dumps(doc | {"targets": judged}, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    return 0


def add_command(sub: argparse._SubParsersAction) -> None:
    """Add ``spacebot bench``."""
    p = sub.add_parser(
        "bench",
        help="time the loop engines (compiled, python, standalone C++) on the same trial",
        description="Time the compiled engine (called from Python, 100 and 1 steps per call), the Python "
        "engine and a standalone C++ executable of the same loop (built here with CMake) on the paper's "
        "trial; print µs per control step, ratios, real-time factor, the phase breakdown and the scaling "
        "with the number of virtual joints.",
    )
    add_arguments(p)
    p.set_defaults(func=run)


def main(argv: Sequence[str] | None = None) -> int:
    """``spacebot bench`` on its own (for scripts/bench.py)."""
    from spacebot.apps.command import run_command

    parser = argparse.ArgumentParser(prog="bench", description="Time the spacebot loop engines.")
    add_arguments(parser)
    args = parser.parse_args(argv)
    return run_command(lambda: run(args), prog="bench")
