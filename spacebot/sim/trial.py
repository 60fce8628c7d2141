"""The Trial log: one ``.npz`` per trial, with the arrays of the 500 Hz loop and a JSON ``meta``.

Conventions: ``q`` and ``v`` are Pinocchio's (free-flyer root: q = [p, quaternion xyzw, joints],
v = [v_local, ω_local, joints]); ``x_e``-like arrays are N × 3 in world coordinates;
``base_attitude`` is N × 3 roll-pitch-yaw [rad]; arm and appendage arrays are ordered as
``meta["arm_joints"]`` and ``meta["appendage_joints"]``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from spacebot.errors import SpacebotError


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
        meta: config, URDF text (``urdf``), joint roles, stiffness, damping, version, and
            ``complete`` (False for an interrupted or diverged trial) with ``error``.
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
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        """True unless the trial was interrupted or diverged."""
        return bool(self.meta.get("complete", True))

    @property
    def control_period_s(self) -> float:
        return float(self.t[1] - self.t[0]) if len(self.t) > 1 else float("nan")

    @property
    def controller(self) -> str:
        return str(self.meta.get("config", {}).get("controller", {}).get("kind", "?"))

    def save(self, path: str | Path) -> Path:
        """Write the trial to ``path`` (``.npz``), creating the folder; returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {name: getattr(self, name) for name in ARRAY_FIELDS}
        tmp = path.with_name(path.name + ".part.npz")
        np.savez_compressed(tmp, **arrays, joint_names=np.array(self.joint_names), meta=np.array(json.dumps(self.meta)))
        tmp.replace(path)  # an interrupted save never leaves a half-written log under the real name
        return path

    def __len__(self) -> int:
        return len(self.t)


ARRAY_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(Trial) if f.name not in ("joint_names", "meta"))
"""The arrays of a :class:`Trial`, in its field order: the fields themselves are the one list of them."""


def load_trial(path: str | Path) -> Trial:
    """Read a trial written by :meth:`Trial.save`."""
    path = Path(path)
    if not path.is_file():
        raise SpacebotError(f"trial log not found: {path}")
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [name for name in (*ARRAY_FIELDS, "joint_names", "meta") if name not in data.files]
            if missing:
                raise SpacebotError(f"{path} is not a spacebot trial log: missing {', '.join(missing)}")
            kwargs: dict[str, Any] = {name: data[name] for name in ARRAY_FIELDS}
            kwargs["joint_names"] = tuple(str(n) for n in data["joint_names"])
            kwargs["meta"] = json.loads(str(data["meta"]))
    except (OSError, ValueError) as exc:
        raise SpacebotError(f"cannot read trial log {path}: {exc}") from exc
    return Trial(**kwargs)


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
