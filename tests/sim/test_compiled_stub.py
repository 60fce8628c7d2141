"""The extension's type stub ``spacebot/sim/_loop/_core.pyi`` is the one nanobind's stub generator writes from
the built extension, and it ships in the package beside it."""

from __future__ import annotations

import difflib
import fnmatch
import sys

import pytest

from tests.conftest import ROOT, require_compiled

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


@pytest.mark.slow
def test_the_stub_is_the_one_the_build_gives() -> None:
    require_compiled()
    from spacebot.sim._loop import _stubs

    now, checked_in = _stubs.generate(), _stubs.STUB.read_text()
    diff = "".join(difflib.unified_diff(checked_in.splitlines(True), now.splitlines(True), "checked in", "built"))
    assert now == checked_in, f"the bindings changed: rerun python -m spacebot.sim._loop._stubs\n{diff[:4000]}"


def test_the_stub_ships_beside_the_extension() -> None:
    """The wheel takes the whole package (wheel.packages) and excludes neither the stub nor the typed marker."""
    from spacebot.sim._loop import _stubs

    wheel = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["scikit-build"]["wheel"]
    assert "spacebot" in wheel["packages"]
    for path in (_stubs.STUB, ROOT / "spacebot" / "py.typed"):
        assert path.is_file(), path
        relative = path.relative_to(ROOT).as_posix()
        assert not any(fnmatch.fnmatch(relative, pattern) for pattern in wheel.get("exclude", [])), relative
    assert _stubs.STUB.parent == ROOT / "spacebot" / "sim" / "_loop"
