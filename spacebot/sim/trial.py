"""The Trial log: one ``.npz`` per trial, with the arrays of the 500 Hz loop and a JSON ``meta``.

Conventions: ``q`` and ``v`` are Pinocchio's (free-flyer root: q = [p, quaternion xyzw, joints],
v = [v_local, ω_local, joints]); ``x_e``-like arrays are N × 3 in world coordinates;
``base_attitude`` is N × 3 roll-pitch-yaw [rad]; arm and appendage arrays are ordered as
``meta.arm_joints`` and ``meta.appendage_joints`` (a :class:`~spacebot.sim.meta.TrialMeta`).
"""

from __future__ import annotations

import io
import json
import math
import struct
import zipfile
import zlib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from spacebot.errors import OutputPathError, SpacebotError, TrialFileError
from spacebot.files import write_atomic
from spacebot.sim.meta import MetaError, TrialMeta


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
        name, nor touches an earlier one. ``meta`` is strict JSON: a non-finite float in it is written as
        ``null``.

        Raises:
            OutputPathError: the folder cannot be created or written (the message names it).
        """
        path = Path(path)
        members: dict[str, Any] = {name: getattr(self, name) for name in ARRAY_FIELDS}
        members |= {"joint_names": np.array(self.joint_names), "meta": np.array(meta_json(self.meta))}
        try:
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
    struct.error,
    zipfile.BadZipFile,
    zlib.error,
)
"""What the zip and .npy readers raise on damaged bytes (RuntimeError: a member flagged as encrypted)."""


def _bad(path: Path, what: str) -> TrialFileError:
    return TrialFileError(f"{path} is not a readable spacebot trial log: {what}")


def _open_log(path: Path) -> zipfile.ZipFile:
    """The log's zip archive, after telling an empty file, a lone .npy array or a text file from an .npz."""
    if not path.is_file():
        raise TrialFileError(f"trial log not found: {path} (give a .npz written by `spacebot trial` or `compare`)")
    with path.open("rb") as f:
        head = f.read(64)
    if not head:
        raise _bad(path, "the file is empty (0 bytes); the run that wrote it probably stopped before saving")
    if head.startswith(_NPY_MAGIC):
        raise _bad(path, "it holds a single NumPy array (.npy), not the arrays and meta of a trial (.npz)")
    if not head.startswith(_ZIP_MAGIC):
        try:
            head.decode("utf-8")
            kind = "a text file"
        except UnicodeDecodeError:
            kind = f"not a zip archive (it starts with {head[:8]!r})"
        raise _bad(path, f"it is {kind}, not an .npz archive")
    try:
        return zipfile.ZipFile(path)
    except _READ_ERRORS as exc:
        raise _bad(path, f"the archive is truncated or corrupt ({exc}); rerun the trial that wrote it") from exc


def _read_member(path: Path, archive: zipfile.ZipFile, name: str) -> np.ndarray:
    """The array ``name`` of the archive, its header checked against its size before anything is allocated."""
    try:
        raw = archive.read(name + ".npy")
        f = io.BytesIO(raw)
        major, _ = np.lib.format.read_magic(f)
        read_header = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
        shape, fortran_order, dtype = read_header(f)
        if dtype.hasobject:
            raise ValueError("it holds Python objects, which a trial log never does")
        size = math.prod(shape) * dtype.itemsize
        if size != len(raw) - f.tell():
            raise ValueError(f"its header says {shape} of {dtype} but it holds {len(raw) - f.tell()} bytes of data")
        data = np.frombuffer(raw, dtype=dtype, count=math.prod(shape), offset=f.tell())
        return data.reshape(shape, order="F" if fortran_order else "C").copy()
    except _READ_ERRORS as exc:
        raise _bad(path, f"its array {name!r} is corrupt ({exc}); rerun the trial that wrote it") from exc


def _read_meta(path: Path, archive: zipfile.ZipFile) -> TrialMeta:
    text = _read_member(path, archive, "meta")
    if text.shape != () or text.dtype.kind != "U":
        raise _bad(path, f"its meta is not one JSON string (got {text.dtype} of shape {text.shape})")
    try:
        meta = json.loads(str(text))
    except ValueError as exc:
        raise _bad(path, f"its meta is not valid JSON ({exc})") from exc
    if not isinstance(meta, dict):
        raise _bad(path, f"its meta is JSON {type(meta).__name__}, not an object of named fields")
    try:
        return TrialMeta.from_json_dict(meta)
    except MetaError as exc:
        raise _bad(path, f"its {exc}") from exc


def _check_arrays(path: Path, arrays: dict[str, np.ndarray], joint_names: np.ndarray) -> None:
    """Every array numeric, t one-dimensional with at least one sample, the others N × something."""
    for name, a in arrays.items():
        if a.dtype.kind not in "fiub":
            raise _bad(path, f"its array {name!r} is {a.dtype}, not numbers")
    t = arrays["t"]
    if t.ndim != 1:
        raise _bad(path, f"its time array t has shape {t.shape}, not (N,)")
    if len(t) == 0:
        raise _bad(path, "it has zero samples (t is empty): the trial stopped before its first step")
    for name, a in arrays.items():
        if name != "t" and (a.ndim != 2 or a.shape[0] != len(t)):
            raise _bad(path, f"its array {name!r} has shape {a.shape}, not ({len(t)}, n) like t")
    if joint_names.ndim != 1 or joint_names.dtype.kind != "U":
        raise _bad(path, f"its joint_names are {joint_names.dtype} of shape {joint_names.shape}, not a list of names")


def read_trial_meta(path: str | Path) -> TrialMeta:
    """The :class:`~spacebot.sim.meta.TrialMeta` of the trial log at ``path`` alone (its config,
    ``complete``, ...), without the arrays; an older log's missing keys take the documented defaults.

    Raises:
        TrialFileError: the file is missing or is not a readable trial log, or its meta has a key of the
            wrong type (the message says why, naming the key).
    """
    path = Path(path)
    with _open_log(path) as archive:
        if "meta.npy" not in archive.namelist():
            raise _bad(path, "it has no meta")
        return _read_meta(path, archive)


def load_trial(path: str | Path) -> Trial:
    """Read a trial written by :meth:`Trial.save`.

    Every member is checked: a log from elsewhere or a damaged one gives a :class:`TrialFileError`,
    never a half-read :class:`Trial`.

    Raises:
        TrialFileError: the file is missing, empty, truncated, corrupt, not an ``.npz``, lacks what a
            trial log holds, or has a meta key of the wrong type (the message names the file and what
            is wrong).
    """
    path = Path(path)
    with _open_log(path) as archive:
        try:
            members = archive.namelist()
        except _READ_ERRORS as exc:
            raise _bad(path, f"the archive is corrupt ({exc})") from exc
        present = {m.removesuffix(".npy") for m in members}
        missing = [name for name in (*ARRAY_FIELDS, "joint_names", "meta") if name not in present]
        if missing:
            raise _bad(path, f"missing {', '.join(missing)}")
        arrays = {name: _read_member(path, archive, name) for name in ARRAY_FIELDS}
        joint_names = _read_member(path, archive, "joint_names")
        meta = _read_meta(path, archive)
    _check_arrays(path, arrays, joint_names)
    return Trial(**arrays, joint_names=tuple(str(n) for n in joint_names), meta=meta)


class TrialDiverged(SpacebotError):
    """The simulation produced NaN or exploding velocities; ``trial`` holds the log up to then."""

    def __init__(self, message: str, trial: Trial) -> None:
        super().__init__(message)
        self.trial = trial


class TrialInterrupted(KeyboardInterrupt):
    """Ctrl-C during a trial; ``trial`` holds the log up to then, marked incomplete."""

    def __init__(self, trial: Trial) -> None:
        super().__init__(f"trial interrupted at t = {trial.t[-1] if len(trial) else 0.0:.3f} s")
        self.trial = trial
