"""Which code made a result: a hash of the spacebot sources.

A sweep keys each trial by its config, its robot's files, spacebot's version and :func:`source_hash`
(:func:`spacebot.analysis.sweep.trial_hash`), so that after any change to the code (a Python module, the
compiled loop's C++ or its CMake file) a rerun runs the trials again instead of reporting the old rows.
The version alone would not do: between two builds it stays the same while the sources change.
:func:`spacebot.sim.extension.source_hash` is the narrower stamp of the compiled loop's sources that the
extension carries.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
"""The folder of the imported spacebot package (the source tree's ``spacebot/`` in an editable install)."""
SOURCE_SUFFIXES: tuple[str, ...] = (".py", ".hpp", ".cpp", ".cmake")
SOURCE_NAMES: tuple[str, ...] = ("CMakeLists.txt",)
"""The files :func:`source_tree_hash` covers: these suffixes and these names."""


def _skipped(folder: Path) -> bool:
    """Caches, hidden folders and build trees (``build``, or any folder holding a ``CMakeCache.txt``)."""
    name = folder.name
    return (
        name == "__pycache__"
        or name.startswith(".")
        or name == "build"
        or name.endswith(".egg-info")
        or (folder / "CMakeCache.txt").is_file()
    )


def source_files(root: Path) -> list[str]:
    """The source files under ``root`` as sorted ``/``-separated paths relative to it."""
    found: list[str] = []
    for folder, subfolders, files in os.walk(root):
        here = Path(folder)
        subfolders[:] = [name for name in subfolders if not _skipped(here / name)]
        found += [
            (here / name).relative_to(root).as_posix()
            for name in files
            if name in SOURCE_NAMES or name.endswith(SOURCE_SUFFIXES)
        ]
    return sorted(found)


def source_tree_hash(root: Path) -> str:
    """SHA-256 (hex) of the source files under ``root`` (:func:`source_files`): for each in order its relative
    path, its length and its bytes, so that renaming, moving, adding or deleting a file changes it too."""
    digest = hashlib.sha256()
    for relative in source_files(root):
        data = (root / relative).read_bytes()
        digest.update(f"{relative}\0{len(data)}\0".encode())
        digest.update(data)
    return digest.hexdigest()


@functools.cache
def source_hash() -> str:
    """:func:`source_tree_hash` of the imported spacebot package, computed once per process."""
    return source_tree_hash(PACKAGE_DIR)
