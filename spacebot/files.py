"""Files written whole or not at all: the one way spacebot writes a file (logs, figures, JSON, HTML, URDFs,
companions, sweep tables, the scripts' outputs).

:func:`write_atomic` writes into a fresh temporary file beside the target, flushes it to the disk, then renames it
over the target:

- the temporary is created exclusively (``O_EXCL``) under a unique name, so two writers into one folder never
  share it and no link planted at a temporary name is followed;
- a link at the target is replaced by the new file, not written through (the rename replaces the link itself), so
  a file elsewhere is never overwritten;
- on any failure, a signal included, the earlier file stays byte-identical and the temporary is removed; an
  ``OSError`` that names no file is raised again naming the target.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


FILE_MODE = 0o666 & ~_umask()
"""The mode a new file gets, as ``open`` would give it under the process's umask (read once, at import)."""


def write_atomic(path: str | Path, write: Callable[[Path], Any]) -> Path:
    """Write ``path`` by calling ``write(tmp)`` on a temporary path beside it (same folder, same suffix, so that
    writers that read the format off the suffix work), then rename it into place; create the folder. Returns
    ``path``. See the module docstring for what it guarantees."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}")
    os.close(fd)
    tmp = Path(name)
    try:
        os.chmod(tmp, FILE_MODE)
        write(tmp)
        flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0)
        fd = os.open(tmp, flags)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, OSError) and exc.filename is None:
            raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
        raise
    _sync_folder(path.parent)
    return path


def _sync_folder(folder: Path) -> None:
    """Flush the folder's entry of the renamed file to the disk where the platform allows it."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_text_atomic(path: str | Path, text: str) -> Path:
    """:func:`write_atomic` of UTF-8 text."""
    return write_atomic(path, lambda p: p.write_text(text, encoding="utf-8"))


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """:func:`write_atomic` of bytes."""
    return write_atomic(path, lambda p: p.write_bytes(data))


__all__ = ["FILE_MODE", "write_atomic", "write_bytes_atomic", "write_text_atomic"]
