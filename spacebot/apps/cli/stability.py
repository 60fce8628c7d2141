"""``spacebot stability``: the closed loop's modes (:mod:`spacebot.analysis.stability`) on the command line."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from spacebot.apps.cli._options import add_config_options, config_from, load_robot
from spacebot.files import write_text_atomic
from spacebot.run_folder import check_output_folder

DELAY_MAGNITUDE = 1e-9
"""|z| below which a mode is a pure delay (the encoders' window, shifting its readings along), counted, not listed."""

MODE_TABLE_HEADER = f"  {'frequency [Hz]':>14}  {'damping ratio':>13}  {'|z| per period':>14}  mode"


def run(args: argparse.Namespace) -> int:
    """Linearise the loop at its points and print every mode, the least damped marked; --json writes them."""
    from spacebot.analysis.formatting import experiment_description
    from spacebot.analysis.stability import closed_loop_stability

    config = config_from(args)
    if args.json is not None:
        check_output_folder(args.json.parent if str(args.json.parent) else Path("."), [args.json.name])
    robot = load_robot(config)
    print(experiment_description(config, robot), flush=True)
    result = closed_loop_stability(config, robot, progress=lambda line: print(line, flush=True))
    for point in result.points:
        least = point.least_damped
        delays = sum(1 for m in point.modes if m.magnitude < DELAY_MAGNITUDE)
        print(
            f"\n{point.label} (t = {point.t_s:g} s, arm at "
            + ", ".join(f"{a * 57.29577951308232:.1f}" for a in point.phi_m_rad)
            + " deg):"
        )
        print(MODE_TABLE_HEADER)
        for mode in point.modes:
            if mode.magnitude < DELAY_MAGNITUDE:
                continue
            mark = "  <- least damped" if mode is least else ""
            print(f"  {mode.frequency_hz:14.3f}  {mode.damping_ratio:13.5f}  {mode.magnitude:14.6f}  {mode.name}{mark}")
        print(
            f"  and {delays} pure delays (|z| < {DELAY_MAGNITUDE:g}), {point.neutral} neutral (the base's drift, the arm's self-motion "
            "and the end point's open-loop position, slower than 0.01 rad/s)"
        )
    verdict = "stable" if result.least_damping_ratio > 0.0 else "UNSTABLE"
    worst = result.worst
    print(
        f"\nleast damping ratio {result.least_damping_ratio:.5f} ({worst.least_damped.name}, "
        f"{worst.least_damped.frequency_hz:.2f} Hz, {worst.label}); spectral radius {result.spectral_radius:.6f}: "
        f"{verdict}"
    )
    if args.json is not None:
        doc = {"experiment": experiment_description(config, robot), **result.as_dict()}
        write_text_atomic(args.json, json.dumps(doc, indent=2, allow_nan=False) + "\n")
        print(f"wrote {args.json}")
    return 0


def add_command(sub: argparse._SubParsersAction) -> None:
    """Add ``spacebot stability``."""
    p = sub.add_parser(
        "stability",
        help="linearise the closed loop and print every mode's frequency and damping ratio",
        description="Linearise the whole 500 Hz loop (the plant, the servo, the encoders' differencing, eq. (19)'s "
        "filter, the law and eq. (17)'s command memory) by finite differences of its one-period map, the sensor "
        "noise off, at the end of the move and at rest at the trial's end (the arm's poses on the noise-free trial); "
        "print every closed-loop eigenvalue as a frequency and a damping ratio, with the part of the loop it "
        "belongs to, and mark the least damped. Positive damping everywhere: the loop is stable there. Takes the "
        "options of `spacebot compare` that make the experiment.",
    )
    add_config_options(p)
    p.add_argument(
        "--json", type=Path, default=None, metavar="FILE", help="also write the modes and the verdict to FILE as JSON"
    )
    p.set_defaults(func=run)
