"""The results table of a sweep: small Parquet parts written as trials finish, consolidated at the end.

Results land in ``DIR/results/part-*.parquet`` as they finish, keyed by the trial hash, and are merged
into ``DIR/results.parquet`` (and optionally ``results.csv``) at the end.
"""

from __future__ import annotations

import os
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import pandas as pd

from spacebot.errors import OutputPathError
from spacebot.files import write_atomic

RESULTS_PARTS = "results"
"""Sub-folder of DIR with one small Parquet file per batch of finished trials."""
RESULTS_FILE = "results.parquet"
RESULTS_CSV = "results.csv"
META_COLUMNS: tuple[str, ...] = ("status", "error", "wall_s", "worker", "finished_at", "log")
"""Columns after the parameters and metrics of a results row."""


REQUIRED_COLUMNS: tuple[str, ...] = ("trial", "hash", "status")
"""Columns without which a Parquet file in DIR is not a results table (it is skipped, its trials rerun)."""
CORRUPT_SUFFIX = ".corrupt"
"""A file of DIR that cannot be read is renamed ``NAME.corrupt`` when the sweep consolidates (kept, not read)."""


class SweepWarning(UserWarning):
    """Something in a sweep's results folder was skipped (a corrupt part); the message says what and why."""


def _part_files(out: Path) -> list[Path]:
    return sorted((out / RESULTS_PARTS).glob("part-*.parquet"))


def _read_frames(out: Path, warn: bool = True) -> tuple[list[pd.DataFrame], list[Path]]:
    """The readable results files of DIR as frames, and the files that are not (corrupt, truncated, not a
    results table), each with a :class:`SweepWarning` if ``warn``."""
    files = ([out / RESULTS_FILE] if (out / RESULTS_FILE).is_file() else []) + _part_files(out)
    frames: list[pd.DataFrame] = []
    bad: list[Path] = []
    for path in files:
        try:
            frame = pd.read_parquet(path)
            missing = [c for c in REQUIRED_COLUMNS if c not in frame.columns]
            if missing:
                raise ValueError(f"no {', '.join(missing)} column: not a sweep results table")
        except Exception as exc:  # pyarrow raises ArrowInvalid, OSError, ... for a damaged file
            bad.append(path)
            if not warn:
                continue
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            warnings.warn(
                f"{path} cannot be read ({reason}); skipped: the trials it held are not done and run again",
                SweepWarning,
                stacklevel=3,
            )
            continue
        if len(frame):
            frames.append(frame)
    return frames, bad


def read_results(out: str | Path) -> pd.DataFrame:
    """The results table in DIR: ``results.parquet`` and every part written since, one row per trial hash
    (the latest row of a hash wins, so a retried trial replaces its failed row). A file that cannot be read
    is skipped with a :class:`SweepWarning` (its trials count as not done)."""
    frames, _ = _read_frames(Path(out))
    if not frames:
        return pd.DataFrame()
    table = frames[0] if len(frames) == 1 else pd.concat(frames, ignore_index=True)
    table = table.drop_duplicates("hash", keep="last")
    return table.sort_values("trial", kind="stable").reset_index(drop=True)


def check_writable(out: Path, folders: tuple[str, ...] = (RESULTS_PARTS,)) -> None:
    """Make sure the sweep can write in DIR and in its sub-folders ``folders`` before any trial runs.

    Creates them if missing, then writes and removes a probe file in each (a permission check alone is
    not enough: root, read-only mounts, a full disk).

    Raises:
        OutputPathError: DIR or a sub-folder is a file, cannot be created, or cannot be written.
    """
    for folder in (out, *(out / f for f in folders)):
        if folder.exists() and not folder.is_dir():
            raise OutputPathError(f"sweep results folder {folder} is an existing file, not a folder; move it")
        try:
            folder.mkdir(parents=True, exist_ok=True)
            with tempfile.NamedTemporaryFile(dir=folder, prefix=".spacebot-probe-"):
                pass
        except OSError as exc:
            raise OutputPathError(
                f"sweep results folder {folder}: cannot write in it ({exc.strerror or exc}); give another "
                "--out folder or make it writable"
            ) from None


class PartWriter:
    """Appends finished rows as small Parquet parts, at most one per ``flush_s``; never a row twice."""

    def __init__(self, out: Path, written: set[str], flush_s: float) -> None:
        self.out, self.written, self.flush_s = out, written, flush_s
        self.rows: list[dict[str, Any]] = []
        self.last = time.monotonic()
        self.count = 0

    def add(self, row: dict[str, Any]) -> bool:
        """Queue ``row`` unless its hash was written before; False if it was."""
        if row["hash"] in self.written:
            return False
        self.written.add(row["hash"])
        self.rows.append(row)
        self.tick()
        return True

    def tick(self) -> None:
        """Write the queued rows if the last part is ``flush_s`` old."""
        if self.rows and time.monotonic() - self.last >= self.flush_s:
            self.flush()

    def flush(self) -> None:
        self.last = time.monotonic()
        if not self.rows:
            return
        frame = pd.DataFrame(self.rows)
        name = f"part-{time.time_ns():020d}-{os.getpid()}-{self.count:05d}.parquet"
        write_atomic(self.out / RESULTS_PARTS / name, lambda p: frame.to_parquet(p, index=False))
        self.rows, self.count = [], self.count + 1


def consolidate(out: Path, csv: bool) -> pd.DataFrame:
    """Merge the parts into DIR/results.parquet (and results.csv), then remove the merged parts; a file that
    cannot be read is renamed ``NAME.corrupt`` (kept for inspection, no longer read)."""
    parts = _part_files(out)
    frames, bad = _read_frames(out, warn=False)  # the sweep warned when it read DIR at its start
    for path in bad:
        path.replace(path.with_name(path.name + CORRUPT_SUFFIX))
    table = read_results(out) if frames else pd.DataFrame()
    if len(table):
        write_atomic(out / RESULTS_FILE, lambda p: table.to_parquet(p, index=False))
        if csv:
            write_atomic(out / RESULTS_CSV, lambda p: table.to_csv(p, index=False))
    for p in parts:
        p.unlink(missing_ok=True)
    return table
