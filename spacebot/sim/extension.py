"""The compiled loop's extension ``spacebot.sim._loop._core``: where its sources are, the stamp of the sources it
was built from, loading it (refusing a stale build with the command that rebuilds it) and choosing the engine.

The extension carries the hash of the C++ sources it was built from (``SOURCE_HASH``, computed by CMake);
:func:`load_core` compares it with :func:`source_hash` of the sources in the package.
"""

from __future__ import annotations

import hashlib
import importlib
from pathlib import Path
from types import ModuleType
from typing import cast

from spacebot.errors import SpacebotError
from spacebot.sim.meta import EngineName

ENGINES: tuple[EngineName, ...] = ("compiled", "python")
"""The loop engines: the compiled C++ loop and the readable Python reference."""

LOOP_SOURCES = Path(__file__).resolve().parent / "_loop"
"""The C++ sources of the compiled loop and its CMake project."""

BUILD_COMMAND = "pip install -e ."
"""What builds (or rebuilds) the extension, run from the repository root."""

BUILD_HINT = (
    f"build it with `{BUILD_COMMAND}` (or `pip install .`) from the repository root: pip compiles "
    "spacebot/sim/_loop with CMake, about 1-2 minutes on 2 cores"
)


class StaleBuildError(SpacebotError):
    """The extension was built from other C++ sources than the package holds now."""


_core: ModuleType | None = None


def source_files(folder: Path = LOOP_SOURCES) -> list[Path]:
    """The files the build's stamp covers: every ``.hpp`` and ``.cpp`` of the folder and its ``CMakeLists.txt``."""
    files = [
        p for p in folder.iterdir() if p.is_file() and (p.suffix in (".hpp", ".cpp") or p.name == "CMakeLists.txt")
    ]
    return sorted(files, key=lambda p: p.name)


def source_hash(folder: Path = LOOP_SOURCES) -> str | None:
    """The hash CMake compiles into the extension, of the sources in ``folder`` now (None without sources).

    SHA-256 of the lines ``<file name> <SHA-256 of the file>\\n``, files sorted by name (the same
    recipe as ``spacebot/sim/_loop/CMakeLists.txt``).
    """
    files = source_files(folder) if folder.is_dir() else []
    if not files:
        return None
    stamp = "".join(f"{p.name} {hashlib.sha256(p.read_bytes()).hexdigest()}\n" for p in files)
    return hashlib.sha256(stamp.encode()).hexdigest()


def load_core() -> ModuleType:
    """The extension module ``spacebot.sim._loop._core``.

    Raises :class:`SpacebotError` saying how to build it when it is absent, and :class:`StaleBuildError`
    saying how to rebuild it when its sources changed since it was built.
    """
    global _core
    if _core is None:
        try:
            core = importlib.import_module("spacebot.sim._loop._core")
        except ImportError as exc:
            raise SpacebotError(f"the compiled engine is not built ({exc}); {BUILD_HINT}") from None
        built, now = getattr(core, "SOURCE_HASH", "(none)"), source_hash()
        if now is not None and built != now:
            raise StaleBuildError(
                f"the compiled engine was built from other sources than {LOOP_SOURCES.name}/ holds now "
                f"(build {built[:12]}, sources {now[:12]}): rebuild it with `{BUILD_COMMAND}` from the repository root"
            )
        _core = core
    return _core


def compiled_available() -> bool:
    """True when the compiled loop is built; a stale build raises :class:`StaleBuildError` (rebuild it)."""
    try:
        load_core()
    except StaleBuildError:
        raise
    except SpacebotError:
        return False
    return True


def default_engine() -> EngineName:
    """``"compiled"`` where the extension is built, else ``"python"``."""
    return "compiled" if compiled_available() else "python"


def resolve_engine(engine: str | None) -> EngineName:
    """The engine to run: ``engine`` checked, or the default for ``None``."""
    if engine is None:
        return default_engine()
    if engine not in ENGINES:
        raise SpacebotError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
    if engine == "compiled":
        load_core()
    return cast(EngineName, engine)


__all__ = [
    "BUILD_COMMAND",
    "BUILD_HINT",
    "ENGINES",
    "LOOP_SOURCES",
    "StaleBuildError",
    "compiled_available",
    "default_engine",
    "load_core",
    "resolve_engine",
    "source_files",
    "source_hash",
]
