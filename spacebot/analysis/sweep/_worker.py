"""The task of a sweep, as it runs on a Dask worker: one trial in, one results row out.

Kept apart from the rest of :mod:`spacebot.analysis.sweep` so that what a task needs is in one place; the
loaded robots are cached here, once per worker thread (a sweep's workers have one thread each).
"""

from __future__ import annotations

import math
import os
import tempfile
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from distributed import get_worker

from spacebot.analysis.authority import AUTHORITY_METRIC_NAMES, authority_metrics, controller_model
from spacebot.analysis.metrics import trial_metrics, undefined_metric_reasons
from spacebot.model.registry import get_robot
from spacebot.model.robot import SpaceRobot
from spacebot.sim.config import TrialConfig, from_dict
from spacebot.sim.run import run_trial
from spacebot.sim.trial import Trial, TrialDiverged

STATUS_OK, STATUS_FAILED, STATUS_UNDEFINED = "ok", "failed", "undefined"
"""A row's status: the trial ran and every requested metric is a number; it raised or diverged (``error``
says why); it ran but a requested metric is undefined, NaN (``error`` names the metrics and why)."""

_UNDEFINED_GAMMA = "the trial ends before t_f (the end of the motion, eq. 22): there is no sample after t_f"
"""Why :data:`~spacebot.analysis.authority.AUTHORITY_METRIC_NAMES` are NaN (no sample after t_f)."""

_WORKER = threading.local()
"""Per worker thread: the loaded robots, so each process parses a URDF once (Pinocchio data is not shared
between threads)."""


def _worker_robot(config: TrialConfig) -> SpaceRobot:
    robots: dict[tuple[str, str], SpaceRobot] = _WORKER.__dict__.setdefault("robots", {})
    key = (config.robot, config.root)
    if key not in robots:
        robots[key] = get_robot(config.robot or "paper", root=config.root)
    return robots[key]


def _worker_address() -> str:
    try:
        return str(get_worker().address)
    except ValueError:  # not on a Dask worker
        return f"pid {os.getpid()}"


def run_trial_task(
    config_data: dict[str, Any], metrics: Sequence[str], keep_log: bool = False, engine: str | None = None
) -> dict[str, Any]:
    """Run one trial on the loop ``engine`` (None: :func:`spacebot.sim.run.run_trial`'s choice) and measure it: the
    Dask task of a sweep, a pure function of the config and the engine.

    Returns ``{metric: value, ..., status, error, wall_s, worker, log_npz}``: status ``ok``; ``undefined``
    when a requested metric is NaN (``error`` names it and why); or ``failed`` with the error text (a trial
    that raises or diverges never fails the task); ``log_npz`` is the
    trial's ``.npz`` as bytes when ``keep_log`` (the partial log of a diverged trial), else None.
    """
    start = time.perf_counter()
    out: dict[str, Any] = dict.fromkeys(metrics, math.nan)
    trial = None
    try:
        config = from_dict(TrialConfig, config_data)
        trial = run_trial(config, engine=engine, robot=_worker_robot(config))
        measured = trial_metrics(trial)
        values: dict[str, float] = measured.as_dict()
        undefined = {m: why for m, why in undefined_metric_reasons(trial, measured).items() if m in metrics}
        if any(m in AUTHORITY_METRIC_NAMES for m in metrics):  # γ along the log, on the controller's model
            values.update(authority_metrics(trial, controller_model(config, _worker_robot(config))))
            undefined.update(
                {m: _UNDEFINED_GAMMA for m in AUTHORITY_METRIC_NAMES if m in metrics and math.isnan(values[m])}
            )
        out.update({m: values[m] for m in metrics})
        out.update(status=STATUS_OK, error=None)
        if undefined:
            by_reason: dict[str, list[str]] = {}
            for m, why in undefined.items():
                by_reason.setdefault(why, []).append(m)
            text = "; ".join(f"{', '.join(names)} undefined: {why}" for why, names in by_reason.items())
            out.update(status=STATUS_UNDEFINED, error=text)
    except Exception as exc:
        if isinstance(exc, TrialDiverged):
            trial = exc.trial
        out.update(status=STATUS_FAILED, error=f"{type(exc).__name__}: {exc}")
    out["log_npz"] = _npz_bytes(trial) if keep_log and trial is not None else None
    out.update(wall_s=time.perf_counter() - start, worker=_worker_address())
    return out


def _npz_bytes(trial: Trial) -> bytes:
    with tempfile.TemporaryDirectory() as tmp:
        return Path(trial.save(Path(tmp) / "trial.npz")).read_bytes()
