"""Time the loop engines on the paper's trial: ``python scripts/bench.py [--quick] [--json FILE]``.

The same as ``spacebot bench`` (see spacebot/apps/bench.py); edit the options here for a study.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from spacebot.apps.cli_bench import main as bench_main

HERE = Path(__file__).resolve().parent


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if "--build-dir" not in args:
        args += ["--build-dir", str(HERE.parent / "build" / "bench")]
    return bench_main(args)


if __name__ == "__main__":
    raise SystemExit(main())
