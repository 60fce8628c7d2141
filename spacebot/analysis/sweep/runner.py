"""Running a sweep: each trial a Dask task, its row written to the results table as it finishes.

Each trial is a pure function of its config (so Dask may rerun it on another worker); a rerun into the
same DIR skips the trials whose hash already has a row.
"""

from __future__ import annotations

import json
import math
import sys
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import pandas as pd
from distributed import Client, as_completed
from distributed.scheduler import KilledWorker
from tqdm import tqdm

from spacebot.analysis.sweep._cluster import dask_client
from spacebot.analysis.sweep._worker import STATUS_FAILED, STATUS_OK, run_trial_task
from spacebot.analysis.sweep.spec import SweepPoint, SweepSpec, as_spec
from spacebot.analysis.sweep.store import PartWriter, consolidate, read_results, write_atomic
from spacebot.errors import ParameterError

SPEC_FILE = "spec.json"
POLL_S = 0.05
"""How often the sweep looks for finished trials when none is ready [s]."""
LOGS = "logs"


class _Progress:
    """A tqdm bar over the trials to run, with ok / failed / remaining and tqdm's ETA."""

    def __init__(self, total: int, skipped: int, enabled: bool) -> None:
        self.ok = self.failed = 0
        self.total = total
        self.bar: Any = None
        if enabled and total:
            desc = f"sweep ({skipped} done before)" if skipped else "sweep"
            self.bar = tqdm(total=total, desc=desc, unit="trial", dynamic_ncols=True, smoothing=0.1)
            self._postfix()

    def _postfix(self) -> None:
        remaining = self.total - self.ok - self.failed
        self.bar.set_postfix_str(f"ok={self.ok} failed={self.failed} remaining={remaining}", refresh=False)

    def update(self, status: str) -> None:
        if status == STATUS_OK:
            self.ok += 1
        else:
            self.failed += 1
        if self.bar is not None:
            self._postfix()
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _row(point: SweepPoint, result: dict[str, Any], metrics: Sequence[str], out: Path) -> dict[str, Any]:
    log = None
    if result.get("log_npz") is not None:
        log = f"{LOGS}/{point.hash}.npz"
        write_atomic(out / log, lambda p: p.write_bytes(result["log_npz"]))
    return {
        "trial": point.trial,
        "hash": point.hash,
        **point.params,
        **{m: float(result.get(m, math.nan)) for m in metrics},
        "status": result["status"],
        "error": result.get("error"),
        "wall_s": float(result.get("wall_s", math.nan)),
        "worker": result.get("worker"),
        "finished_at": datetime.now(timezone.utc),
        "log": log,
    }


def default_out(spec: SweepSpec) -> Path:
    """Where a sweep writes when no DIR is given: ``runs/sweep/<spec name>``."""
    return Path("runs") / "sweep" / spec.name


def run_sweep(
    spec: SweepSpec | str | Path | Mapping[str, Any],
    out: str | Path | None = None,
    *,
    client: Client | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    csv: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
    flush_s: float = 1.0,
    on_result: Callable[[dict[str, Any]], None] | None = None,
) -> pd.DataFrame:
    """Run a sweep on Dask and return its results table, one row per trial of the spec.

    Args:
        spec: a :class:`SweepSpec`, a TOML spec file, or the spec as plain data.
        out: the results folder DIR (default :func:`default_out`). Trials whose hash already has a row
            in DIR are skipped, so rerunning an interrupted sweep finishes it.
        client: an existing ``distributed.Client`` to use (left open).
        scheduler: address of an existing Dask scheduler (``tcp://host:8786``), used unchanged.
        workers: worker processes of the local cluster made when neither ``client`` nor ``scheduler``
            is given (default: one per core; one thread each).
        csv: also write DIR/results.csv.
        retry_failed: run again the trials whose row says ``failed``.
        progress: a tqdm bar with ok / failed / remaining and the ETA.
        flush_s: finished rows are written to DIR at least this often [s].
        on_result: called with each finished row (e.g. a live plot in a notebook).

    Columns: ``trial`` (position in the spec), ``hash`` (:func:`trial_hash`), the axes (dotted names),
    the metrics, ``status`` (ok / failed), ``error``, ``wall_s`` (the task's time), ``worker``,
    ``finished_at``, ``log`` (path in DIR of the trial's .npz, with ``keep_logs``). ``attrs`` holds
    ``ran``, ``skipped``, ``failed``, ``lost`` (tasks the cluster lost: rerun to finish) and ``out``.

    Raises:
        ParameterError: the spec is invalid (before anything runs).
        KeyboardInterrupt: Ctrl-C; every row finished until then is on disk.
    """
    spec = as_spec(spec)
    if scheduler and workers:
        raise ParameterError("--workers sizes the local cluster; an existing cluster (--scheduler) is used as it is")
    if workers is not None and workers < 1:
        raise ParameterError(f"workers must be >= 1, got {workers}")
    points = spec.points()
    out = Path(out) if out is not None else default_out(spec)
    out.mkdir(parents=True, exist_ok=True)
    (out / SPEC_FILE).write_text(json.dumps(spec.to_dict(), indent=2, default=str) + "\n")
    existing = read_results(out)
    done: set[str] = set()
    if len(existing):
        keep = existing if not retry_failed else existing[existing["status"] == STATUS_OK]
        done = set(keep["hash"])
    todo = [p for p in points if p.hash not in done]
    stats = {"ran": 0, "skipped": len(points) - len(todo), "failed": 0, "lost": 0}
    if todo:
        with dask_client(client, scheduler, workers) as connected:
            _run(connected, spec, todo, out, stats, progress, flush_s, on_result)
    table = consolidate(out, csv)
    index = {p.hash: p.trial for p in points}
    if len(table):
        table = table[table["hash"].isin(index)].copy()
        table["trial"] = table["hash"].map(index)
        table = table.sort_values("trial").reset_index(drop=True)
    table.attrs.update(stats, out=str(out))
    return table


def _run(
    client: Client,
    spec: SweepSpec,
    todo: list[SweepPoint],
    out: Path,
    stats: dict[str, int],
    progress: bool,
    flush_s: float,
    on_result: Callable[[dict[str, Any]], None] | None,
) -> None:
    run = uuid.uuid4().hex[:8]  # a fresh key per run: never a cancelled task of an earlier run
    writer = PartWriter(out, set(), flush_s)
    bar = _Progress(len(todo), stats["skipped"], progress)
    futures: list[Any] = []
    try:
        futures = client.map(
            run_trial_task,
            [p.config_data for p in todo],
            metrics=spec.metrics,
            keep_log=spec.keep_logs,
            key=[f"spacebot-trial-{p.hash[:16]}-{run}" for p in todo],
        )
        by_key = {f.key: p for f, p in zip(futures, todo, strict=True)}
        finished = as_completed(futures)
        while not finished.is_empty():
            batch = finished.next_batch(block=False)
            if not batch:
                writer.tick()  # rows of slow trials reach the disk within flush_s, not at the next row
                time.sleep(POLL_S)
                continue
            for future in batch:
                point = by_key[future.key]
                try:
                    result = future.result()
                except KilledWorker as exc:  # the trial took down its worker every time it ran
                    result = {"status": STATUS_FAILED, "error": f"KilledWorker: {exc}"}
                except Exception as exc:  # the cluster lost the task: no row, a rerun finishes it
                    stats["lost"] += 1
                    print(f"sweep: trial {point.trial} lost ({type(exc).__name__}: {exc})", file=sys.stderr)
                    continue
                finally:
                    future.release()
                row = _row(point, result, spec.metrics, out)
                if writer.add(row):
                    stats["ran"] += 1
                    stats["failed"] += row["status"] != STATUS_OK
                    bar.update(row["status"])
                    if on_result is not None:
                        on_result(row)
            writer.tick()
    except KeyboardInterrupt:
        writer.flush()
        bar.close()
        client.cancel(futures)
        print(
            f"sweep interrupted: {stats['ran']} trial(s) of this run and {stats['skipped']} from before are in "
            f"{out}; rerun the same command to finish the rest",
            file=sys.stderr,
        )
        raise
    finally:
        writer.flush()
        bar.close()
