"""The type stub of the extension, ``_core.pyi``, written by nanobind's stub generator from the built module.

``python -m spacebot.sim._loop._stubs`` rewrites ``_core.pyi`` next to this file from the extension as built;
``--check`` only compares and exits 1 when the checked-in stub differs (a binding changed without its stub).

The stub is generated with ``--exclude-values`` (the build's versions and hash are not part of the interface)
and with :data:`PATTERNS`: the submodule ``twins`` (the classes with a Python twin, for the component tests)
is declared a module, since a one-file stub cannot hold a submodule's own stub.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

MODULE = "spacebot.sim._loop._core"
"""The extension the stub describes."""

STUB = Path(__file__).resolve().parent / "_core.pyi"
"""The checked-in stub, shipped in the package next to the extension."""

PATTERNS = """\
# nanobind stub-generator patterns (a query, then the lines that replace the matched entry)
_core\\.twins$:
    \\import types
    twins: types.ModuleType
"""
"""The stub generator's replacement patterns (its ``-p`` file)."""


def generate() -> str:
    """The stub of the built extension, as nanobind's stub generator writes it."""
    with tempfile.TemporaryDirectory() as folder:
        patterns, out = Path(folder) / "patterns.txt", Path(folder) / "_core.pyi"
        patterns.write_text(PATTERNS)
        command = [sys.executable, "-m", "nanobind.stubgen", "-q", "--exclude-values"]
        command += ["-m", MODULE, "-p", str(patterns), "-o", str(out)]
        subprocess.run(command, check=True)
        return out.read_text()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the checked-in stub, write nothing")
    args = parser.parse_args(argv)
    text = generate()
    if args.check:
        same = STUB.exists() and STUB.read_text() == text
        print(f"{STUB.name} is {'up to date' if same else 'out of date: rerun without --check'}")
        return 0 if same else 1
    STUB.write_text(text)
    print(f"wrote {STUB}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
