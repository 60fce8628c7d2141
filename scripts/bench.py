"""Time the loop engines on the paper's trial: ``python scripts/bench.py [--quick] [--json FILE]``.

The same as ``spacebot bench`` (see spacebot/apps/bench.py); edit the options here for a study.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from spacebot.apps.cli.bench import add_arguments, run
from spacebot.apps.command import run_command
from spacebot.run_folder import check_output_folder
from spacebot.sim.config import robot_config, with_overrides

PROG = "bench"
"""The script's name in its error lines."""
HERE = Path(__file__).resolve().parent


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=PROG, description="Time the spacebot loop engines.")
    add_arguments(parser)
    parser.set_defaults(build_dir=HERE.parent / "build" / "bench")
    args = parser.parse_args(argv)
    # the timed trial and the JSON's folder are checked before anything is built or timed
    if args.duration is not None:
        with_overrides(robot_config("paper"), {"duration_s": args.duration})
    if args.json is not None:
        check_output_folder(args.json.parent, [args.json.name], option="--json")
    return run(args)


if __name__ == "__main__":
    raise SystemExit(run_command(lambda: main(sys.argv[1:]), prog=PROG))
