"""The rules a trial log read from disk must keep, array by array: the layout of each array its meta and joint
names allow, the control instants of its time, finite values and a unit-norm base orientation.

:func:`spacebot.sim.trial.load_trial` reads each member and holds it to these before a
:class:`~spacebot.sim.trial.Trial` is made; each rule raises a :class:`~spacebot.errors.TrialFileError` that
names the file, the array, the sample and what was expected.
"""

from __future__ import annotations

import sys
from collections.abc import Collection
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from spacebot.errors import TrialFileError
from spacebot.sim.config import TrialConfig
from spacebot.sim.meta import TrialMeta

RERUN = "rerun the trial that wrote it"
"""The advice every damaged-log message ends with."""

TIME_TOLERANCE = 1e-6
"""How far a sample's time may be from k Δt, relative to the control period Δt."""
ROOT_NORM_TOLERANCE = 1e-6
"""How far from 1 the norm of the base's orientation in ``q`` may be: the free-flyer's quaternion ``q[3:7]``, the
planar root's (cos θ, sin θ) ``q[2:4]``."""

_ROOTS: dict[str, tuple[int, int, slice, str]] = {
    "free-flyer": (7, 6, slice(3, 7), "quaternion q[3:7]"),
    "planar": (4, 3, slice(2, 4), "(cos θ, sin θ) q[2:4]"),
}
"""For each root joint: its nq, nv, where its orientation sits in q, and its name there."""
_JOINT_NQ, _JOINT_NV = 7, 6
"""The most coordinates and velocities one Pinocchio joint has (a free flyer)."""
_RANGES = {f.name: f.metadata["range"] for f in fields(TrialConfig) if "range" in f.metadata}
_PERIOD_S: tuple[float, float] = _RANGES["control_period_s"][:2]
"""The control periods a trial can have [s] (``TrialConfig.control_period_s``)."""
_MAX_DURATION_S: float = _RANGES["duration_s"][1]
"""The longest trial [s] (``TrialConfig.duration_s``)."""


def bad_log(path: Path, what: str) -> TrialFileError:
    """The error for a file that is not a readable trial log, and why."""
    return TrialFileError(f"{path} is not a readable spacebot trial log: {what}")


def _samples(meta: TrialMeta) -> tuple[int, str] | None:
    """How many samples the trial of the meta's config has (n_steps + 1), and why; None without a config."""
    config = meta.config
    if config is None:
        return None
    why = f"duration_s = {config.duration_s:g} s at control_period_s = {config.control_period_s:g} s"
    return config.n_steps + 1, why


def check_t_layout(path: Path, meta: TrialMeta, shape: tuple[int, ...], dtype: np.dtype[Any]) -> None:
    """t numeric, one-dimensional, at least one sample, and no more than its config's trial has (as many for a
    complete log)."""
    if dtype.kind not in "fiub":
        raise bad_log(path, f"its array 't' is {dtype}, not numbers")
    if len(shape) != 1:
        raise bad_log(path, f"its time array t has shape {shape}, not (N,)")
    n = shape[0]
    if n == 0:
        raise bad_log(path, "it has zero samples (t is empty): the trial stopped before its first step")
    expected = _samples(meta)
    if expected is None:
        return
    rows, why = expected
    if meta.complete and n != rows:
        raise bad_log(
            path,
            f"it holds {n:,} samples but is marked complete and its config's trial has {rows:,} ({why}); {RERUN}",
        )
    if n > rows:
        raise bad_log(path, f"it holds {n:,} samples, more than its config's trial has ({rows:,}: {why}); {RERUN}")


def check_time(path: Path, t: np.ndarray, meta: TrialMeta) -> None:
    """t finite, from 0, strictly increasing, at the control instants k Δt (Δt the config's; without a config the
    first step, within the periods a trial can have), and no longer than the longest trial."""
    t = np.asarray(t, dtype=float)
    bad = np.flatnonzero(~np.isfinite(t))
    if len(bad):
        k = int(bad[0])
        raise bad_log(path, f"its time t is {t[k]} at sample {k}, not a finite number; the log is damaged: {RERUN}")
    if t[0] != 0.0:
        raise bad_log(path, f"its time t starts at {t[0]:g} s, not 0; the log is damaged: {RERUN}")
    bad = np.flatnonzero(np.diff(t) <= 0.0)
    if len(bad):
        k = int(bad[0]) + 1
        raise bad_log(
            path,
            f"its time t does not increase at sample {k} (t[{k - 1}] = {t[k - 1]:g} s, t[{k}] = {t[k]:g} s); "
            f"the log is damaged: {RERUN}",
        )
    if len(t) < 2:
        return
    if meta.config is not None:
        dt, source = meta.config.control_period_s, "the control_period_s of its config"
    else:
        dt, source = float(t[1]), "its first step"
        lo, hi = _PERIOD_S
        if not lo <= dt <= hi:
            raise bad_log(
                path,
                f"its time step t[1] - t[0] = {dt:g} s is not a control period a trial can have ({lo:g} to {hi:g} s); "
                f"the log is damaged: {RERUN}",
            )
    instants = np.arange(len(t)) * dt
    bad = np.flatnonzero(np.abs(t - instants) > TIME_TOLERANCE * dt)
    if len(bad):
        k = int(bad[0])
        raise bad_log(
            path,
            f"its time t is {t[k]:g} s at sample {k}, not {k} × {dt:g} s = {instants[k]:g} s (Δt = {dt:g} s, "
            f"{source}); the log is damaged: {RERUN}",
        )
    if t[-1] > _MAX_DURATION_S + dt:
        raise bad_log(
            path, f"its time t ends at {t[-1]:g} s, longer than a trial can be ({_MAX_DURATION_S:g} s); {RERUN}"
        )


_Columns = tuple[Collection[int], str]
"""The columns an array may have, and the same in words with why (``"3 (x, y, z)"``)."""


def _exactly(n: int, why: str) -> _Columns:
    return (n,), f"{n} ({why})"


def array_widths(meta: TrialMeta, joint_names: tuple[str, ...]) -> dict[str, _Columns]:
    """The columns of each array, as far as the meta and the joint names determine them (an older log's meta may
    not list the joints: their arrays are then not checked)."""
    nq, nv, _, _ = _ROOTS[meta.root]
    out = dict.fromkeys(("x_e", "x_e_des", "xdot_e", "xdot_e_des"), _exactly(3, "x, y, z"))
    out |= {"base_attitude": _exactly(3, "roll, pitch, yaw"), "momentum": _exactly(6, "linear and angular")}
    if joint_names:
        others = len(joint_names) - 1
        why = (
            f"a {meta.root} root and {others} more joints of 1 to {_JOINT_NQ} coordinates, 1 to {_JOINT_NV} rates each"
        )
        out["q"] = (
            range(nq + others, nq + _JOINT_NQ * others + 1),
            f"{nq + others} to {nq + _JOINT_NQ * others} ({why})",
        )
        out["v"] = (
            range(nv + others, nv + _JOINT_NV * others + 1),
            f"{nv + others} to {nv + _JOINT_NV * others} ({why})",
        )
    else:
        out["q"] = range(nq, sys.maxsize), f"at least {nq} (a {meta.root} root)"
        out["v"] = range(nv, sys.maxsize), f"at least {nv} (a {meta.root} root)"
    if meta.arm_joints:
        arm = _exactly(len(meta.arm_joints), "one per arm joint its meta lists")
        out |= dict.fromkeys(("phi_m", "phidot_m", "qdot_m_cmd", "tau_m"), arm)
    if meta.appendage_joints:
        n, why = len(meta.appendage_joints), "one per appendage joint its meta lists"
        out |= dict.fromkeys(("phi_f", "phidot_f", "phi_f_est", "phidot_f_est"), _exactly(n, why))
        out["tip_deflection"] = (1, n), f"1 or {n} (one, or {why})" if n > 1 else f"1 ({why})"
    if meta.measured_appendage_joints:
        out["tau_ft"] = _exactly(len(meta.measured_appendage_joints), "one per joint its meta lists as measured")
    if meta.panels:
        out["tip_deflection"] = _exactly(len(meta.panels), "one per panel its meta lists")
    return out


def check_layout(
    path: Path, name: str, rows: int, columns: _Columns | None, shape: tuple[int, ...], dtype: np.dtype[Any]
) -> None:
    """An array numeric, N × something (N the samples of t), with the columns its meta allows."""
    if dtype.kind not in "fiub":
        raise bad_log(path, f"its array {name!r} is {dtype}, not numbers")
    if len(shape) != 2 or shape[0] != rows:
        raise bad_log(path, f"its array {name!r} has shape {shape}, not ({rows}, n) like t")
    if columns is not None and shape[1] not in columns[0]:
        raise bad_log(
            path,
            f"its array {name!r} has {shape[1]} columns, not {columns[1]}: its arrays do not fit its meta; {RERUN}",
        )


def check_values(path: Path, arrays: dict[str, np.ndarray], meta: TrialMeta) -> None:
    """Finite values where the log must have them (see :func:`spacebot.sim.trial.load_trial`), and the base's orientation of unit norm."""
    t, n = arrays["t"], len(arrays["t"])
    for name, a in arrays.items():
        if name == "t" or a.dtype.kind != "f":
            continue
        checked = n if meta.complete else max(n - (2 if name == "tau_m" else 1), 0)
        bad = ~np.isfinite(a[:checked])
        if name == "tip_deflection":
            bad &= ~np.isnan(a).all(axis=0)
        if bad.any():
            k, column = (int(i) for i in np.argwhere(bad)[0])
            rule = (
                "a complete log holds finite values only"
                if meta.complete
                else "an interrupted or diverged log may hold them only in its last sample (and tau_m in the one "
                "before)"
            )
            raise bad_log(
                path,
                f"its array {name!r} holds {a[k, column]} at sample {k} (t = {t[k]:g} s), column {column}: {rule}; "
                f"the log is damaged: {RERUN}",
            )
    _, _, orientation, what = _ROOTS[meta.root]
    q = arrays["q"][: n if meta.complete else n - 1, orientation]
    norm = np.sqrt(np.sum(np.square(q, dtype=float), axis=1))
    bad = np.flatnonzero(np.abs(norm - 1.0) > ROOT_NORM_TOLERANCE)
    if len(bad):
        k = int(bad[0])
        raise bad_log(
            path,
            f"its base orientation (the {meta.root} root's {what}) has norm {norm[k]:.6g} at sample {k} "
            f"(t = {t[k]:g} s), not 1; the log is damaged: {RERUN}",
        )
