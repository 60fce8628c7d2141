"""Coupled dynamics, eq. (4)-(11): H, c from Pinocchio; base eliminated by Schur complement.

Velocity convention is Pinocchio's: for the free-flyer root v = [v_base_local, ω_base_local, joints].
φ = [φ_m; φ_f] orders the arm joints first, then the appendage joints, whatever Pinocchio's order.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dpotrf as _dpotrf
from scipy.linalg.lapack import dpotrs as _dpotrs

from spacebot.robot import SpaceRobot

POSITION_ROWS = (0, 1)
"""Rows of the 6-D end-point velocity controlled in the paper's experiment: x_e and y_e."""


@dataclass(frozen=True)
class CoupledDynamics:
    """The coupled model at one state (q, v).

    Attributes:
        H: joint-space inertia (CRBA, symmetrized), nv × nv, eq. (4).
        c: velocity terms (RNEA with zero acceleration, no gravity), nv.
        H_hat: generalized inertia matrix, eq. (7), (n_arm + n_app)².
        c_hat: generalized velocity terms, eq. (8).
        J: end-point frame Jacobian, 6 × nv, LOCAL_WORLD_ALIGNED.
        J_g: generalized Jacobian, eq. (10), 6 × (n_arm + n_app), arm columns first.
        momentum: base-coordinate momentum H_b v_b + H_bc φ̇ (conserved in zero gravity).
        drift: end-point velocity due to that momentum, J_b H_b⁻¹ momentum, so that
            ẋ_e = J_g φ̇ + drift.
        n_arm: number of arm joints (splits φ into φ_m and φ_f).
    """

    H: np.ndarray
    c: np.ndarray
    H_hat: np.ndarray
    c_hat: np.ndarray
    J: np.ndarray
    J_g: np.ndarray
    momentum: np.ndarray
    drift: np.ndarray
    n_arm: int

    @property
    def J_gm(self) -> np.ndarray:
        """Manipulator part of the generalized Jacobian, eq. (11)."""
        return self.J_g[:, : self.n_arm]

    @property
    def J_gf(self) -> np.ndarray:
        """Appendage part of the generalized Jacobian, eq. (11)."""
        return self.J_g[:, self.n_arm :]

    @property
    def H_hat_m(self) -> np.ndarray:
        """Manipulator block of Ĥ."""
        return self.H_hat[: self.n_arm, : self.n_arm]

    @property
    def H_hat_fm(self) -> np.ndarray:
        """Appendage-manipulator coupling block Ĥ_fm of eq. (13)."""
        return self.H_hat[self.n_arm :, : self.n_arm]

    @property
    def H_hat_f(self) -> np.ndarray:
        """Appendage block Ĥ_f of eq. (13)."""
        return self.H_hat[self.n_arm :, self.n_arm :]

    @property
    def c_hat_m(self) -> np.ndarray:
        """Manipulator part of ĉ."""
        return self.c_hat[: self.n_arm]

    @property
    def c_hat_f(self) -> np.ndarray:
        """Appendage part ĉ_f of eq. (13)."""
        return self.c_hat[self.n_arm :]


def coupled_dynamics(
    robot: SpaceRobot, q: np.ndarray, v: np.ndarray, *, zero_momentum: bool = False
) -> CoupledDynamics:
    """H (CRBA), c (RNEA), J (frame Jacobian) and the base-eliminated Ĥ, ĉ, J_g of eq. (6)-(11).

    With ``zero_momentum=True`` the base part of ``v`` is ignored and replaced by the base velocity
    that makes the total momentum zero (the upper row of eq. 4 with the robot started at rest),
    which is what a controller that measures only joint rates assumes when it evaluates ĉ.
    """
    robot.check_state(q, v)
    return evaluate(robot, robot.data, q, v, zero_momentum=zero_momentum)


def evaluate(
    robot: SpaceRobot, data: pin.Data, q: np.ndarray, v: np.ndarray, *, zero_momentum: bool = False
) -> CoupledDynamics:
    """:func:`coupled_dynamics` on a given ``data``, without checking q and v (the loop's fast path)."""
    model = robot.model
    idx = _indices(robot)
    H = pin.crba(model, data, q)
    np.copyto(H, H.T, where=idx.lower)  # CRBA fills the upper triangle
    b, r = robot.base_v, robot.joint_v
    H_b = H[b, b]
    H_bc = H[b][:, r]  # eq. (9)
    # One factorisation of H_b serves the solves of eq. (7), (8) and (10).
    chol = _Cholesky(H_b)
    Hb_inv_Hbc = chol.solve(H_bc)
    if zero_momentum:
        v = np.array(v, dtype=float)
        v[b] = -Hb_inv_Hbc @ v[r]
    c = pin.rnea(model, data, q, v, idx.zeros).copy()
    J = pin.computeFrameJacobian(model, data, q, robot.end_point_frame_id, pin.LOCAL_WORLD_ALIGNED).copy()
    Hb_inv_cb = chol.solve(c[b])
    H_hat = H[idx.rr] - H_bc.T @ Hb_inv_Hbc  # eq. (7)
    H_hat = 0.5 * (H_hat + H_hat.T)
    c_hat = c[r] - H_bc.T @ Hb_inv_cb  # eq. (8)
    J_b = J[:, b]
    J_g = J[:, r] - J_b @ Hb_inv_Hbc  # eq. (10), generalized Jacobian
    momentum = H[b, :] @ v
    drift = J_b @ chol.solve(momentum)
    return CoupledDynamics(
        H=H, c=c, H_hat=H_hat, c_hat=c_hat, J=J, J_g=J_g, momentum=momentum, drift=drift, n_arm=robot.n_arm
    )


@dataclass(frozen=True)
class _Indices:
    lower: np.ndarray  # the strictly lower triangle of H
    rr: tuple[np.ndarray, ...]  # np.ix_(joint_v, joint_v)
    zeros: np.ndarray  # a zero acceleration (never written)


_INDICES: weakref.WeakKeyDictionary[SpaceRobot, _Indices] = weakref.WeakKeyDictionary()


def _indices(robot: SpaceRobot) -> _Indices:
    """The robot's index sets for :func:`evaluate`, made once per robot."""
    idx = _INDICES.get(robot)
    if idx is None:
        nv = robot.model.nv
        zeros = np.zeros(nv)
        zeros.flags.writeable = False
        idx = _Indices(np.tri(nv, k=-1, dtype=bool), np.ix_(robot.joint_v, robot.joint_v), zeros)
        _INDICES[robot] = idx
    return idx


class _Cholesky:
    """H_b = Uᵀ U (LAPACK ``dpotrf``), and solves with it (``dpotrs``)."""

    def __init__(self, A: np.ndarray) -> None:
        self.U, info = _dpotrf(A, lower=0)
        if info != 0:
            raise np.linalg.LinAlgError(f"the base inertia H_b is not positive definite (LAPACK info {info})")

    def solve(self, B: np.ndarray) -> np.ndarray:
        x, _ = _dpotrs(self.U, B, lower=0)
        return x


def null_space_projector(J: np.ndarray) -> np.ndarray:
    """I - J⁺J, the projector onto the null space of J (eq. 12)."""
    return np.eye(J.shape[1]) - np.linalg.pinv(J) @ J


def null_space_authority(robot: SpaceRobot, q: np.ndarray, task_rows: tuple[int, ...] = POSITION_ROWS) -> float:
    """γ = tr(Ĥ_fm P Ĥ_fmᵀ) / tr(Ĥ_fm Ĥ_fmᵀ), P the null-space projector of the end-point task.

    γ ∈ [0, 1] says how much of the vibration-suppression law eq. (16) survives the null-space
    projection of eq. (18): 1 when the arm's null-space motion is fully coupled to the appendage,
    0 when it cannot move the appendage at all. Evaluated at rest (v = 0).
    """
    dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
    P = null_space_projector(dyn.J_gm[list(task_rows)])
    h = dyn.H_hat_fm
    return float(np.trace(h @ P @ h.T) / np.trace(h @ h.T))
