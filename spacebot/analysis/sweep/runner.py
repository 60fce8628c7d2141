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
from typing import Any, cast

import pandas as pd
from distributed import Client, as_completed
from distributed.scheduler import KilledWorker
from tqdm import tqdm

from spacebot._version import __version__
from spacebot.analysis.sweep._cluster import dask_client
from spacebot.analysis.sweep._worker import STATUS_FAILED, STATUS_OK, STATUS_UNDEFINED, run_trial_task
from spacebot.analysis.sweep.spec import SweepPoint, SweepSpec, as_spec
from spacebot.analysis.sweep.store import (
    RESULTS_CSV,
    RESULTS_FILE,
    RESULTS_PARTS,
    PartWriter,
    check_writable,
    consolidate,
    read_results,
)
from spacebot.errors import OutputPathError, ParameterError
from spacebot.files import write_atomic
from spacebot.run_folder import folder_lock
from spacebot.signals import stop_signals_as_interrupt
from spacebot.sim.engine import resolve_engine

SPEC_FILE = "spec.json"
POLL_S = 0.05
"""How often the sweep looks for finished trials when none is ready [s]."""
LOGS = "logs"


class _Progress:
    """A tqdm bar over the trials to run, with ok / failed / remaining and tqdm's ETA."""

    def __init__(self, total: int, skipped: int, enabled: bool) -> None:
        self.ok = self.failed = self.undefined = 0
        self.total = total
        self.bar: Any = None
        if enabled and total:
            desc = f"sweep ({skipped} done before)" if skipped else "sweep"
            self.bar = tqdm(total=total, desc=desc, unit="trial", dynamic_ncols=True, smoothing=0.1)
            self._postfix()

    def _postfix(self) -> None:
        remaining = self.total - self.ok - self.failed - self.undefined
        undefined = f" undefined={self.undefined}" if self.undefined else ""
        self.bar.set_postfix_str(f"ok={self.ok} failed={self.failed}{undefined} remaining={remaining}", refresh=False)

    def update(self, status: str) -> None:
        if status == STATUS_OK:
            self.ok += 1
        elif status == STATUS_UNDEFINED:
            self.undefined += 1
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
    force: bool = False,
    engine: str | None = None,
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
        retry_failed: run again the trials whose row says ``failed`` (not ``undefined``: a trial is a
            deterministic function of its key, its metrics would be undefined again).
        progress: a tqdm bar with ok / failed / remaining and the ETA.
        flush_s: finished rows are written to DIR at least this often [s].
        on_result: called with each finished row (e.g. a live plot in a notebook).
        force: DIR holds another spec's results: move them aside and start over (see :func:`claim_folder`).
        engine: the loop every trial runs on: ``"compiled"`` (the C++ loop), ``"python"`` (the readable reference,
            which an edit of spacebot's Python takes effect in), None: :func:`spacebot.sim.run.run_trial`'s choice.
            Part of each trial's key: rows of another engine in DIR are not this run's.

    Columns: ``trial`` (position in the spec), ``hash`` (:func:`trial_hash`), the axes (dotted names),
    the metrics, ``status`` (ok / undefined / failed), ``error``, ``wall_s`` (the task's time), ``worker``,
    ``finished_at``, ``log`` (path in DIR of the trial's .npz, with ``keep_logs``). ``attrs`` holds
    ``ran``, ``skipped``, ``failed``, ``undefined``, ``lost`` (tasks the cluster lost: rerun to finish) and ``out``.

    Raises:
        ParameterError: the spec is invalid (before anything runs).
        SpacebotError: the engine is unknown, or compiled and not built (before anything runs).
        OutputPathError: DIR cannot be written, holds another spec's results, or another sweep is running into it
            (before anything runs).
        KeyboardInterrupt: Ctrl-C or SIGTERM; every row finished until then is on disk.
    """
    spec = as_spec(spec)
    if scheduler and workers:
        raise ParameterError("--workers sizes the local cluster; an existing cluster (--scheduler) is used as it is")
    if workers is not None and workers < 1:
        raise ParameterError(f"workers must be >= 1, got {workers}")
    if engine is not None:
        engine = resolve_engine(engine)  # an unknown engine, or the compiled one not built: refused before any trial
    points = spec.points(engine)
    out = Path(out) if out is not None else default_out(spec)
    check_writable(out, (RESULTS_PARTS, LOGS) if spec.keep_logs else (RESULTS_PARTS,))
    with folder_lock(out):  # one sweep at a time per folder: a second is refused, naming the first
        claim_folder(spec, out, force=force)
        existing = read_results(out)
        done: set[str] = set()
        if len(existing):
            keep = existing[existing["status"] != STATUS_FAILED] if retry_failed else existing
            done = set(keep["hash"])
        todo = [p for p in points if p.hash not in done]
        stats = {"ran": 0, "skipped": len(points) - len(todo), "failed": 0, "undefined": 0, "lost": 0}
        if todo:
            with dask_client(client, scheduler, workers) as connected, stop_signals_as_interrupt():
                _run(connected, spec, todo, out, stats, progress, flush_s, on_result, engine)
        table = consolidate(out, csv)
    index = {p.hash: p.trial for p in points}
    if len(table):
        table = table[table["hash"].isin(index)].copy()
        table["trial"] = table["hash"].map(index)
        table = table.sort_values("trial").reset_index(drop=True)
    table.attrs.update(stats, out=str(out))
    return table


def _spec_identity(spec: SweepSpec) -> dict[str, Any]:
    """The spec as it is written to DIR/spec.json (plain JSON data), which decides what a folder holds."""
    return cast(dict[str, Any], json.loads(json.dumps(spec.to_dict(), default=str)))


def claim_folder(spec: SweepSpec, out: Path, *, force: bool = False) -> None:
    """Make DIR the folder of ``spec``: one results folder holds one spec.

    A folder with no results, or the results of this same spec (a rerun: finished trials are skipped), is
    used; its spec.json is written. A folder with another spec's results (or results and no spec.json) is
    refused, unless ``force``: the old results are then moved into ``DIR/previous-<UTC time>/``, not deleted.

    Raises:
        OutputPathError: DIR holds another spec's results and ``force`` is False.
    """
    spec_file = out / SPEC_FILE
    mine = _spec_identity(spec)
    stored: Any = None
    if spec_file.is_file():
        try:
            stored = json.loads(spec_file.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            stored = "unreadable"
    if isinstance(stored, dict):
        stored.pop("spacebot_version", None)
    old = [out / name for name in (SPEC_FILE, RESULTS_FILE, RESULTS_PARTS, RESULTS_CSV, LOGS) if (out / name).exists()]
    has_results = any(p.name != SPEC_FILE and (p.is_file() or any(p.iterdir())) for p in old)
    if has_results and stored != mine:
        if not force:
            if isinstance(stored, dict):
                changed = sorted(k for k in set(stored) | set(mine) if stored.get(k) != mine.get(k))
                what = f"another sweep spec ({stored.get('name')!r}; it differs in {', '.join(changed)})"
            else:
                what = "results of a sweep whose spec.json is missing or unreadable"
            raise OutputPathError(
                f"{out} holds {what}: one results folder holds one spec. Give another folder (--out DIR), "
                f"or --force to move the old results into {out}/previous-<time>/ and start this spec there"
            )
        aside = out / f"previous-{datetime.now(timezone.utc):%Y%m%dT%H%M%S%fZ}"
        aside.mkdir()
        for path in old:
            path.rename(aside / path.name)
        print(f"sweep: the previous results in {out} were moved to {aside}", file=sys.stderr)
    doc = {**mine, "spacebot_version": __version__}
    write_atomic(spec_file, lambda p: p.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8"))


def _run(
    client: Client,
    spec: SweepSpec,
    todo: list[SweepPoint],
    out: Path,
    stats: dict[str, int],
    progress: bool,
    flush_s: float,
    on_result: Callable[[dict[str, Any]], None] | None,
    engine: str | None,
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
            engine=engine,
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
                    stats["failed"] += row["status"] == STATUS_FAILED
                    stats["undefined"] += row["status"] == STATUS_UNDEFINED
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
