"""The ``spacebot`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from spacebot.errors import SpacebotError


def _cmd_report(args: argparse.Namespace) -> int:
    from spacebot.report import model_report
    from spacebot.robot import load_robot

    robot = load_robot(args.urdf, root=args.root)
    print(robot)
    print(model_report(robot))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="spacebot",
        description="Simulate and control a free-flying space robot with a flexible appendage.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser(
        "report",
        help="print a short report of the robot model",
        description="Print masses, K_f, "
        "the virtual joint's eigenfrequency and the null-space authority γ of a robot model.",
    )
    p.add_argument("--urdf", default=None, help="URDF file (default: the paper's robot)")
    p.add_argument(
        "--root", default="free-flyer", choices=["free-flyer", "planar"], help="root joint (default: %(default)s)"
    )
    p.set_defaults(func=_cmd_report)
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
