"""The results table of a sweep: small Parquet parts written as trials finish, consolidated at the end.

Results land in ``DIR/results/part-*.parquet`` as they finish, keyed by the trial hash, and are merged
into ``DIR/results.parquet`` (and optionally ``results.csv``) at the end.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

RESULTS_PARTS = "results"
"""Sub-folder of DIR with one small Parquet file per batch of finished trials."""
RESULTS_FILE = "results.parquet"
RESULTS_CSV = "results.csv"
META_COLUMNS: tuple[str, ...] = ("status", "error", "wall_s", "worker", "finished_at", "log")
"""Columns after the parameters and metrics of a results row."""


def _part_files(out: Path) -> list[Path]:
    return sorted((out / RESULTS_PARTS).glob("part-*.parquet"))


def read_results(out: str | Path) -> pd.DataFrame:
    """The results table in DIR: ``results.parquet`` and every part written since, one row per trial hash
    (the latest row of a hash wins, so a retried trial replaces its failed row)."""
    out = Path(out)
    files = ([out / RESULTS_FILE] if (out / RESULTS_FILE).is_file() else []) + _part_files(out)
    frames = [f for f in (pd.read_parquet(p) for p in files) if len(f)]
    if not frames:
        return pd.DataFrame()
    table = frames[0] if len(frames) == 1 else pd.concat(frames, ignore_index=True)
    table = table.drop_duplicates("hash", keep="last")
    return table.sort_values("trial", kind="stable").reset_index(drop=True)


def write_atomic(path: Path, write: Callable[[Path], Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    write(tmp)
    tmp.replace(path)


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
    """Merge the parts into DIR/results.parquet (and results.csv), then remove the merged parts."""
    parts = _part_files(out)
    table = read_results(out)
    if len(table):
        write_atomic(out / RESULTS_FILE, lambda p: table.to_parquet(p, index=False))
        if csv:
            write_atomic(out / RESULTS_CSV, lambda p: table.to_csv(p, index=False))
    for p in parts:
        p.unlink(missing_ok=True)
    return table
