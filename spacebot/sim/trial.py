"""The Trial log: one ``.npz`` per trial, with the arrays of the 500 Hz loop and a JSON ``meta``.

Conventions: ``q`` and ``v`` are Pinocchio's (free-flyer root: q = [p, quaternion xyzw, joints],
v = [v_local, ω_local, joints]); ``x_e``-like arrays are N × 3 in world coordinates;
``base_attitude`` is N × 3 roll-pitch-yaw [rad]; arm and appendage arrays are ordered as
``meta.arm_joints`` and ``meta.appendage_joints`` (a :class:`~spacebot.sim.meta.TrialMeta`).
"""

from __future__ import annotations

import json
import math
import struct
import tokenize
import zipfile
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from spacebot.errors import OutputPathError, SpacebotError, TrialFileError
from spacebot.files import write_atomic
from spacebot.signals import signals_deferred
from spacebot.sim.log_checks import (
    RERUN,
    ROOT_NORM_TOLERANCE,
    TIME_TOLERANCE,
    array_widths,
    bad_log,
    check_layout,
    check_t_layout,
    check_time,
    check_values,
)
from spacebot.sim.meta import MetaError, TrialMeta

__all__ = [
    "ARRAY_FIELDS",
    "MAX_ARRAY_BYTES",
    "MAX_LOG_BYTES",
    "MAX_TEXT_BYTES",
    "ROOT_NORM_TOLERANCE",
    "TIME_TOLERANCE",
    "Trial",
    "TrialDiverged",
    "TrialInterrupted",
    "load_trial",
    "meta_json",
    "read_trial_meta",
]


@dataclass(frozen=True)
class Trial:
    """One trial's log, sampled at the control instants t_k = k Δt.

    Attributes (N samples; n_m arm joints, n_f appendage joints):
        t: time [s], N.
        q, v: full Pinocchio configuration and velocity, N × nq and N × nv.
        x_e, x_e_des: end-point position and its desired path (eq. 22 integrated) [m], N × 3.
        xdot_e, xdot_e_des: end-point velocity and the desired one (eq. 22) [m/s], N × 3.
        phi_m, phidot_m: arm joint angles [rad] and rates [rad/s], N × n_m.
        phi_f, phidot_f: true virtual-joint angle and rate, N × n_f.
        phi_f_est, phidot_f_est: the estimator's (eq. 19) values, N × n_f.
        tau_ft: the F/T sensor's torque reading (noise, offset, quantisation included) [N m], one
            column per measured joint: N × n_f for the paper's robot, N × n_panels (the moment about
            each panel's root joint) for the servicers.
        tip_deflection: lateral tip deflection of each appendage [m]: l_f sin φ_f (N × 1) for the
            paper's robot, one column per panel for the servicers.
        base_attitude: roll, pitch, yaw of the base [rad], N × 3.
        qdot_m_cmd: commanded arm joint rates, the controller's output [rad/s], N × n_m.
        tau_m: arm joint torques the servo needed over the period starting at t_k [N m], N × n_m.
        momentum: total linear and angular momentum about the centre of mass, world frame, N × 6.
        joint_names: Pinocchio's joint order (without the universe joint).
        meta: the :class:`~spacebot.sim.meta.TrialMeta`: config, URDF text, joint roles, stiffness,
            damping, engine, version, and ``complete`` (False for an interrupted or diverged trial)
            with ``error``.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    x_e: np.ndarray
    x_e_des: np.ndarray
    xdot_e: np.ndarray
    xdot_e_des: np.ndarray
    phi_m: np.ndarray
    phidot_m: np.ndarray
    phi_f: np.ndarray
    phidot_f: np.ndarray
    phi_f_est: np.ndarray
    phidot_f_est: np.ndarray
    tau_ft: np.ndarray
    tip_deflection: np.ndarray
    base_attitude: np.ndarray
    qdot_m_cmd: np.ndarray
    tau_m: np.ndarray
    momentum: np.ndarray
    joint_names: tuple[str, ...]
    meta: TrialMeta = field(default_factory=TrialMeta)

    def __post_init__(self) -> None:
        if not isinstance(self.meta, TrialMeta):
            raise TypeError(
                f"Trial.meta must be a TrialMeta, got {type(self.meta).__name__}; build one with TrialMeta(...) "
                "(plain data as a log stores it: TrialMeta.from_json_dict(data))"
            )

    @property
    def complete(self) -> bool:
        """True unless the trial was interrupted or diverged."""
        return self.meta.complete

    @property
    def control_period_s(self) -> float:
        return float(self.t[1] - self.t[0]) if len(self.t) > 1 else float("nan")

    @property
    def phidot_f_model(self) -> np.ndarray:
        """The plant's true φ̇_f in the coordinates of the controller's model, T φ̇_f (``meta.model_rate_map``),
        N × the model's appendage joints: on the beam plant the equivalent one-joint rate, the chain's root spring
        moment's rate over K_f (what eq. 19 estimates); the plant's own rates where the plant is the model."""
        rates = np.asarray(self.phidot_f, dtype=float).reshape(len(self.t), -1)
        if not self.meta.model_rate_map:
            return rates
        return rates @ np.asarray(self.meta.model_rate_map, dtype=float).T

    @property
    def phidot_f_est_model(self) -> np.ndarray:
        """The estimates fed back for the model's appendage joints, N × the model's appendage joints: the measured
        joints' (in ``meta.measured_appendage_joints`` order) where the plant's joints are not the model's, every
        joint's (zero where no sensor reads) where they are."""
        estimate = np.asarray(self.phidot_f_est, dtype=float).reshape(len(self.t), -1)
        model, plant = self.meta.model_appendage_joints, self.meta.appendage_joints
        if not model or tuple(model) == tuple(plant):
            return estimate
        return estimate[:, [plant.index(name) for name in self.meta.measured_appendage_joints]]

    @property
    def controller(self) -> str:
        """The control law's kind (``config.controller.kind``), ``"?"`` when the log has no config."""
        return "?" if self.meta.config is None else self.meta.config.controller.kind

    def save(self, path: str | Path) -> Path:
        """Write the trial to ``path`` (``.npz``), creating the folder; returns the path.

        The log is written whole or not at all (:func:`spacebot.files.write_atomic`: a unique temporary
        beside it, renamed into place), so an interrupted save never leaves a half-written log under the real
        name, nor touches an earlier one. Ctrl-C, SIGTERM and SIGHUP are held while it writes
        (:func:`spacebot.signals.signals_deferred`), so the log of a finished trial reaches the disk whichever of
        them arrives, and the run stops as the signal asks once it has. ``meta`` is strict JSON: a non-finite
        float in it is written as ``null``.

        Raises:
            OutputPathError: the folder cannot be created or written (the message names it).
        """
        path = Path(path)
        members: dict[str, Any] = {name: getattr(self, name) for name in ARRAY_FIELDS}
        members |= {"joint_names": np.array(self.joint_names), "meta": np.array(meta_json(self.meta))}
        try:
            with signals_deferred():
                write_atomic(path, lambda tmp: np.savez_compressed(tmp, **members))
        except OSError as exc:
            raise OutputPathError(
                f"cannot write the trial log {path}: {exc.strerror or exc}; choose a folder you can write to"
            ) from exc
        return path

    def __len__(self) -> int:
        return len(self.t)


ARRAY_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(Trial) if f.name not in ("joint_names", "meta"))
"""The arrays of a :class:`Trial`, in its field order: the fields themselves are the one list of them."""


def meta_json(meta: TrialMeta) -> str:
    """``meta`` as strict JSON text (:meth:`TrialMeta.to_json_dict`): NaN and ±inf become ``null``."""
    return json.dumps(meta.to_json_dict(), allow_nan=False)


_ZIP_MAGIC = b"PK\x03\x04"
_NPY_MAGIC = b"\x93NUMPY"
_READ_ERRORS: tuple[type[BaseException], ...] = (
    OSError,
    EOFError,
    ValueError,
    KeyError,
    TypeError,
    OverflowError,
    RuntimeError,
    NotImplementedError,
    SyntaxError,
    tokenize.TokenError,
    struct.error,
    zipfile.BadZipFile,
    zlib.error,
)
"""What the zip and .npy readers raise on damaged bytes (RuntimeError: a member flagged as encrypted;
SyntaxError, TokenError: a damaged .npy header, which numpy parses as a Python literal)."""

_LOG_VALUES = 500_000_000
"""The most values a trial's log holds: :data:`spacebot.sim.setup.MAX_LOG_VALUES`, repeated here because setup
imports this module (tests/sim/test_trial_values.py holds the two equal)."""
_NPY_HEADER_BYTES = 1 << 16
"""Room for one member's .npy magic, version and header (numpy reads at most 10,000 bytes of header)."""

MAX_ARRAY_BYTES = 8 * _LOG_VALUES + _NPY_HEADER_BYTES
"""The most bytes one array of a log may inflate to (4 GB), checked from its zip entry before any of it is read:
all the values a trial's log may hold (a longer trial is refused before it starts) as float64, and its header."""
MAX_TEXT_BYTES = 1 << 26
"""The most bytes the meta (the config and the URDF text, 4 bytes a character) or the joint names may inflate to."""
MAX_LOG_BYTES = 2 * 8 * _LOG_VALUES + len(ARRAY_FIELDS) * _NPY_HEADER_BYTES + 2 * MAX_TEXT_BYTES
"""The most bytes a log's members may inflate to together (8 GB): twice the values a trial's log may hold (the
engines' arrays, and those that follow from them, each no wider than one of theirs), the headers, meta and joint
names."""
_CHUNK_BYTES = 1 << 20


def _gb(size: int) -> str:
    return f"{size / 1e9:,.1f} GB" if size >= 1e8 else f"{size:,} bytes"


def _open_log(path: Path) -> zipfile.ZipFile:
    """The log's zip archive, after telling an empty file, a lone .npy array or a text file from an .npz."""
    if not path.is_file():
        raise TrialFileError(f"trial log not found: {path} (give a .npz written by `spacebot trial` or `compare`)")
    with path.open("rb") as f:
        head = f.read(64)
    if not head:
        raise bad_log(path, "the file is empty (0 bytes); the run that wrote it probably stopped before saving")
    if head.startswith(_NPY_MAGIC):
        raise bad_log(path, "it holds a single NumPy array (.npy), not the arrays and meta of a trial (.npz)")
    if not head.startswith(_ZIP_MAGIC):
        try:
            head.decode("utf-8")
            kind = "a text file"
        except UnicodeDecodeError:
            kind = f"not a zip archive (it starts with {head[:8]!r})"
        raise bad_log(path, f"it is {kind}, not an .npz archive")
    try:
        return zipfile.ZipFile(path)
    except _READ_ERRORS as exc:
        raise bad_log(path, f"the archive is truncated or corrupt ({exc}); {RERUN}") from exc


def _members(path: Path, archive: zipfile.ZipFile, names: tuple[str, ...]) -> dict[str, zipfile.ZipInfo]:
    """The zip entries of ``names``, each one's inflated size (from the zip header, nothing read) within its cap
    (:data:`MAX_TEXT_BYTES` for meta and joint names, :data:`MAX_ARRAY_BYTES` for an array) and all within
    :data:`MAX_LOG_BYTES`."""
    try:
        entries = {info.filename: info for info in archive.infolist()}
    except _READ_ERRORS as exc:
        raise bad_log(path, f"the archive is corrupt ({exc})") from exc
    missing = [name for name in names if name + ".npy" not in entries]
    if missing:
        raise bad_log(path, "it has no meta" if names == ("meta",) else f"missing {', '.join(missing)}")
    infos = {name: entries[name + ".npy"] for name in names}
    for name, info in infos.items():
        cap = MAX_TEXT_BYTES if name in ("meta", "joint_names") else MAX_ARRAY_BYTES
        if info.file_size > cap:
            raise bad_log(
                path,
                f"its {'array ' if cap == MAX_ARRAY_BYTES else ''}{name!r} would inflate to {_gb(info.file_size)}, "
                f"more than a trial log holds ({_gb(cap)} at most); it is damaged or not a spacebot log: {RERUN}",
            )
    total = sum(info.file_size for info in infos.values())
    if total > MAX_LOG_BYTES:
        raise bad_log(
            path,
            f"its arrays and meta would inflate to {_gb(total)} together, more than a trial log holds ({_gb(MAX_LOG_BYTES)} "
            f"at most); it is damaged or not a spacebot log: {RERUN}",
        )
    return infos


def _read_member(
    path: Path,
    archive: zipfile.ZipFile,
    info: zipfile.ZipInfo,
    name: str,
    check: Callable[[tuple[int, ...], np.dtype[Any]], None] | None = None,
) -> np.ndarray:
    """The array ``name``: its .npy header read first, its shape and dtype checked (``check`` raises the
    :class:`TrialFileError` of a layout the log does not allow) and its size against the zip entry's; only then
    its data, in chunks into the array itself."""
    try:
        with archive.open(info) as f:
            major, _ = np.lib.format.read_magic(f)
            read_header = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
            shape, fortran_order, dtype = read_header(f)
            if dtype.hasobject:
                raise ValueError("it holds Python objects, which a trial log never does")
            count = math.prod(shape)
            size = count * dtype.itemsize
            if size > MAX_ARRAY_BYTES:
                raise bad_log(
                    path,
                    f"its array {name!r} declares {shape} of {dtype}, {_gb(size)}, more than a trial log holds "
                    f"({_gb(MAX_ARRAY_BYTES)} at most); it is damaged or not a spacebot log: {RERUN}",
                )
            if check is not None:
                check(shape, dtype)
            held = info.file_size - f.tell()
            if size != held:
                raise ValueError(f"its header says {shape} of {dtype} but it holds {held} bytes of data")
            data = bytearray(size)
            view, done = memoryview(data), 0
            while done < size:
                chunk = f.read(min(_CHUNK_BYTES, size - done))
                if not chunk:
                    raise EOFError(f"its data ends after {done} of {size} bytes")
                view[done : done + len(chunk)] = chunk
                done += len(chunk)
            if f.read(1):
                raise ValueError("it holds more data than its header says")
        array = np.frombuffer(data, dtype=dtype, count=count)
        return array.reshape(shape, order="F" if fortran_order else "C")
    except _READ_ERRORS as exc:
        raise bad_log(path, f"its array {name!r} is corrupt ({exc}); {RERUN}") from exc


def _read_meta(path: Path, archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> TrialMeta:
    def one_string(shape: tuple[int, ...], dtype: np.dtype[Any]) -> None:
        if shape != () or dtype.kind != "U":
            raise bad_log(path, f"its meta is not one JSON string (got {dtype} of shape {shape})")

    text = _read_member(path, archive, info, "meta", one_string)
    try:
        meta = json.loads(str(text))
    except ValueError as exc:
        raise bad_log(path, f"its meta is not valid JSON ({exc})") from exc
    if not isinstance(meta, dict):
        raise bad_log(path, f"its meta is JSON {type(meta).__name__}, not an object of named fields")
    try:
        return TrialMeta.from_json_dict(meta)
    except MetaError as exc:
        raise bad_log(path, f"its {exc}") from exc


def _read_joint_names(path: Path, archive: zipfile.ZipFile, info: zipfile.ZipInfo, meta: TrialMeta) -> tuple[str, ...]:
    """The joint names, each joint the meta lists (arm, appendage, measured) among them."""

    def names_list(shape: tuple[int, ...], dtype: np.dtype[Any]) -> None:
        if len(shape) != 1 or dtype.kind != "U":
            raise bad_log(path, f"its joint_names are {dtype} of shape {shape}, not a list of names")

    names = tuple(str(n) for n in _read_member(path, archive, info, "joint_names", names_list))
    if names:
        roles = (
            ("arm", meta.arm_joints),
            ("appendage", meta.appendage_joints),
            ("measured", meta.measured_appendage_joints),
        )
        for role, listed in roles:
            stray = [n for n in listed if n not in names]
            if stray:
                raise bad_log(
                    path,
                    f"its meta lists the {role} joint {stray[0]!r}, which is not one of its joints "
                    f"({', '.join(names)}): its meta and arrays are not of one robot; {RERUN}",
                )
    return names


def read_trial_meta(path: str | Path) -> TrialMeta:
    """The :class:`~spacebot.sim.meta.TrialMeta` of the trial log at ``path`` alone (its config,
    ``complete``, ...), without the arrays; an older log's missing keys take the documented defaults.

    Raises:
        TrialFileError: the file is missing or is not a readable trial log, or its meta has a key of the
            wrong type (the message says why, naming the key).
    """
    path = Path(path)
    with _open_log(path) as archive:
        return _read_meta(path, archive, _members(path, archive, ("meta",))["meta"])


def load_trial(path: str | Path) -> Trial:
    """Read a trial written by :meth:`Trial.save`.

    Every member is checked: a log from elsewhere or a damaged one gives a :class:`TrialFileError`,
    never a half-read :class:`Trial`. Before anything is inflated, each member's size in its zip entry is
    checked against :data:`MAX_ARRAY_BYTES` (:data:`MAX_TEXT_BYTES` for meta and joint names) and their sum
    against :data:`MAX_LOG_BYTES`; each array's .npy header against what the log allows before its data is read.
    A log loads only if:

    - ``t`` has N ≥ 1 samples, N = ``config.n_steps + 1`` for a complete log with a config (at most that for an
      incomplete one); t is finite, starts at 0, increases strictly, and is t_k = k Δt to :data:`TIME_TOLERANCE` Δt,
      Δt the config's ``control_period_s`` (without a config, the first step, a control period a trial can have),
      ending no later than the longest trial (``TrialConfig.duration_s``);
    - every other array is N × n: x_e-like and ``base_attitude`` 3 columns, ``momentum`` 6; as many as the meta lists
      arm joints for ``phi_m``, ``phidot_m``, ``qdot_m_cmd``, ``tau_m``, appendage joints for ``phi_f``,
      ``phidot_f``, ``phi_f_est``, ``phidot_f_est``, measured joints for ``tau_ft``, panels for ``tip_deflection``
      (else one, or one per appendage joint); ``q`` and ``v`` the root's nq / nv plus 1 to 7 / 6 per other joint
      of ``joint_names``, which hold every joint the meta lists (a meta without a list checks none of its arrays);
    - a complete log's values are all finite, but for the columns of ``tip_deflection`` that are NaN throughout
      (an appendage joint without a tip frame); an incomplete log (interrupted, diverged: kept to be looked at)
      may also hold non-finite values in its last sample, the state it stopped on, and ``tau_m`` in the sample
      before (the torque over the period that led there);
    - the base's orientation in ``q`` has unit norm to :data:`ROOT_NORM_TOLERANCE` in every sample but the last of
      an incomplete log (the free-flyer's quaternion ``q[3:7]``, the planar root's ``q[2:4]``).

    Raises:
        TrialFileError: the file is missing, empty, truncated, corrupt, not an ``.npz``, lacks what a
            trial log holds, has a meta key of the wrong type, or breaks a rule above (the message names the
            file, the array, the sample and what was expected).
    """
    path = Path(path)
    with _open_log(path) as archive:
        infos = _members(path, archive, (*ARRAY_FIELDS, "joint_names", "meta"))
        meta = _read_meta(path, archive, infos["meta"])
        joint_names = _read_joint_names(path, archive, infos["joint_names"], meta)
        t = _read_member(path, archive, infos["t"], "t", partial(check_t_layout, path, meta))
        check_time(path, t, meta)
        widths = array_widths(meta, joint_names)
        arrays = {"t": t}
        for name in ARRAY_FIELDS:
            if name != "t":
                layout = partial(check_layout, path, name, len(t), widths.get(name))
                arrays[name] = _read_member(path, archive, infos[name], name, layout)
    check_values(path, arrays, meta)
    return Trial(**arrays, joint_names=joint_names, meta=meta)


class TrialDiverged(SpacebotError):
    """The simulation produced NaN or exploding velocities; ``trial`` holds the log up to then."""

    def __init__(self, message: str, trial: Trial) -> None:
        super().__init__(message)
        self.trial = trial


class TrialInterrupted(KeyboardInterrupt):
    """Ctrl-C during a trial; ``trial`` holds the log up to then, marked incomplete (or the whole log, complete,
    when the signal came after its last step)."""

    def __init__(self, trial: Trial) -> None:
        super().__init__(f"trial interrupted at t = {trial.t[-1] if len(trial) else 0.0:.3f} s")
        self.trial = trial
