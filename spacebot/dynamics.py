"""Coupled dynamics, eq. (4)-(11): H, c from Pinocchio; the base eliminated by a Schur complement.

Velocity convention is Pinocchio's: for the free-flyer root v = [v_base_local, ω_base_local, joints].
φ = [φ_m; φ_f] orders the arm joints first, then the appendage joints, whatever Pinocchio's order.

Each equation is one function: eq. (7) :func:`generalized_inertia`, eq. (8)
:func:`generalized_velocity_terms`, eq. (10)-(11) :func:`generalized_jacobian`, the upper row of
eq. (4) from rest :func:`zero_momentum_base_velocity`; :func:`coupled_dynamics` evaluates them at one
state. The base block H_b is factored once per configuration by Cholesky (``scipy.linalg.cho_factor``),
together with the one solve H_b⁻¹ H_bc that eq. (7), (8) and (10) share (:func:`base_factor`; eq. 9's H_bc).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import scipy.linalg

from spacebot.model.robot import SpaceRobot

POSITION_ROWS = (0, 1)
"""Rows of the 6-D end-point velocity controlled in the paper's experiment: x_e and y_e."""

GAMMA_FLOOR = 1e-300
"""The denominator |Ĥ_fm|² of :func:`null_space_gamma` is at least this (γ = 0 for a zero coupling)."""

GAMMA_GRADIENT_STEP = 1e-4
"""The step h [rad] of :func:`null_space_gamma_gradient`'s central differences over the arm joints: the
truncation error is O(h²), the rounding error O(1e-16 / h); both engines use this one value."""


@dataclass(frozen=True)
class CoupledDynamics:
    """The coupled model at one state (q, v).

    Attributes:
        H: joint-space inertia (CRBA), nv × nv, eq. (4).
        c: velocity terms (RNEA with zero acceleration, no gravity), nv.
        H_hat: generalized inertia matrix, eq. (7), (n_arm + n_app)².
        c_hat: generalized velocity terms, eq. (8).
        J: end-point frame Jacobian, 6 × nv, LOCAL_WORLD_ALIGNED.
        J_g: generalized Jacobian, eq. (10), 6 × (n_arm + n_app), arm columns first.
        v: the velocity evaluated (its base part from zero momentum where that was asked for).
        n_arm: number of arm joints (splits φ into φ_m and φ_f).
        n_base: number of base velocity coordinates (6 free-flyer, 3 planar).
    """

    H: np.ndarray
    c: np.ndarray
    H_hat: np.ndarray
    c_hat: np.ndarray
    J: np.ndarray
    J_g: np.ndarray
    v: np.ndarray
    n_arm: int
    n_base: int

    @property
    def momentum(self) -> np.ndarray:
        """Base-coordinate momentum H_b v_b + H_bc φ̇, the upper row of eq. (4) (conserved in zero gravity)."""
        return self.H[: self.n_base] @ self.v

    @property
    def drift(self) -> np.ndarray:
        """End-point velocity due to the momentum, J_b H_b⁻¹ (H_b v_b + H_bc φ̇), so that ẋ_e = J_g φ̇ + drift."""
        nb = self.n_base
        H_b = scipy.linalg.cho_factor(self.H[:nb, :nb])
        return self.J[:, :nb] @ scipy.linalg.cho_solve(H_b, self.momentum)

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


class BaseFactor(NamedTuple):
    """What eq. (7), (8) and (10) share at one configuration: H_b factored, H_bc of eq. (9), H_b⁻¹ H_bc.

    Attributes:
        H_b: the Cholesky factor of the base's block of H, as ``scipy.linalg.cho_factor`` returns it
            (for ``scipy.linalg.cho_solve``).
        H_bc: eq. (9), [H_bm H_bf]: the base rows of H over the joints φ = [φ_m; φ_f].
        Hb_inv_Hbc: H_b⁻¹ H_bc.
    """

    H_b: tuple[np.ndarray, bool]
    H_bc: np.ndarray
    Hb_inv_Hbc: np.ndarray


def base_factor(H_base: np.ndarray, H_bc: np.ndarray) -> BaseFactor:
    """H_b (the base's block ``H_base`` of H, symmetric positive definite) factored by Cholesky, H_bc of
    eq. (9) and H_b⁻¹ H_bc solved with that factor. LinAlgError when H_b is not positive definite."""
    H_b = scipy.linalg.cho_factor(H_base)
    return BaseFactor(H_b, H_bc, scipy.linalg.cho_solve(H_b, H_bc))


def zero_momentum_base_velocity(base: BaseFactor, phidot: np.ndarray) -> np.ndarray:
    """v_b = −H_b⁻¹ H_bc φ̇: the upper row of eq. (4) integrated from rest, H_b v_b + H_bc φ̇ = 0."""
    return -base.Hb_inv_Hbc @ phidot


def generalized_inertia(H_rr: np.ndarray, base: BaseFactor) -> np.ndarray:
    """Eq. (7): Ĥ = H_rr − H_bcᵀ H_b⁻¹ H_bc, the Schur complement of H_b in H (symmetrized).

    ``H_rr``: the joints' block of H, [[H_m, H_mf], [H_mfᵀ, H_f]]; H_b⁻¹ H_bc from :func:`base_factor`.
    """
    H_hat = H_rr - base.H_bc.T @ base.Hb_inv_Hbc
    return 0.5 * (H_hat + H_hat.T)


def generalized_velocity_terms(c_r: np.ndarray, c_b: np.ndarray, base: BaseFactor) -> np.ndarray:
    """Eq. (8): ĉ = c_r − H_bcᵀ H_b⁻¹ c_b, with c_r = [c_m; c_f] and c_b the base's velocity terms.

    H_b is symmetric, so H_bcᵀ H_b⁻¹ = (H_b⁻¹ H_bc)ᵀ: the solve :func:`base_factor` made already, no other.
    """
    return c_r - base.Hb_inv_Hbc.T @ c_b


def generalized_jacobian(J_r: np.ndarray, J_b: np.ndarray, base: BaseFactor) -> np.ndarray:
    """Eq. (10)-(11): J_g = J_r − J_b H_b⁻¹ H_bc, the end-point Jacobian of a zero-momentum motion.

    ``J_r``, ``J_b``: the joints' and the base's columns of the end-point Jacobian. Its first n_arm
    columns are J_gm, the rest J_gf (eq. 11).
    """
    return J_r - J_b @ base.Hb_inv_Hbc


def coupled_dynamics(
    robot: SpaceRobot,
    q: np.ndarray,
    v: np.ndarray,
    *,
    zero_momentum: bool = False,
    data: pin.Data | None = None,
) -> CoupledDynamics:
    """H (CRBA), c (RNEA), J (frame Jacobian) and the base-eliminated Ĥ, ĉ, J_g of eq. (6)-(11).

    With ``zero_momentum=True`` the base part of ``v`` is ignored and replaced by the base velocity
    that makes the total momentum zero (the upper row of eq. 4 with the robot started at rest),
    which is what a controller that measures only joint rates assumes when it evaluates ĉ.
    ``data``: the Pinocchio data to evaluate into (default: the robot's).
    """
    robot.check_state(q, v)
    return evaluate(robot, robot.data if data is None else data, q, v, zero_momentum=zero_momentum)


def evaluate(
    robot: SpaceRobot, data: pin.Data, q: np.ndarray, v: np.ndarray, *, zero_momentum: bool = False
) -> CoupledDynamics:
    """:func:`coupled_dynamics` into ``data``, without checking q and v (the controller's, every step)."""
    model, base, joints = robot.model, robot.base_v, robot.joint_v
    H = pin.crba(model, data, q)  # Pinocchio's binding returns it whole (both triangles), a new array
    H_joints = H[:, joints]  # the joints' columns: H_bc of eq. (9) in the base rows, H_rr in the joints'
    factor = base_factor(H[base, base], H_joints[base])
    v = np.array(v, dtype=float)  # the caller's stays as it is
    if zero_momentum:
        v[base] = zero_momentum_base_velocity(factor, v[joints])
    c = pin.rnea(model, data, q, v, np.zeros(model.nv))  # no gravity: the velocity terms
    J = pin.computeFrameJacobian(model, data, q, robot.end_point_frame_id, pin.LOCAL_WORLD_ALIGNED)
    return CoupledDynamics(
        H=H,
        c=c,
        H_hat=generalized_inertia(H_joints[joints], factor),
        c_hat=generalized_velocity_terms(c[joints], c[base], factor),
        J=J,
        J_g=generalized_jacobian(J[:, joints], J[:, base], factor),
        v=v,
        n_arm=robot.n_arm,
        n_base=robot.n_base,
    )


def null_space_projector(J: np.ndarray, J_pinv: np.ndarray | None = None) -> np.ndarray:
    """I − J⁺J, the projector onto the null space of J (eq. 12); ``J_pinv``: a J⁺ to use (default: numpy's)."""
    J_pinv = np.linalg.pinv(J) if J_pinv is None else J_pinv
    return np.eye(J.shape[1]) - J_pinv @ J


def null_space_gamma(H_hat_fm: np.ndarray, P: np.ndarray) -> float:
    """γ = |Ĥ_fm P|² / |Ĥ_fm|² (Frobenius norms): the share of eq. (16)'s coupling that survives the
    null-space projection P of eq. (18).

    For an exact projector (P symmetric and idempotent) this is tr(Ĥ_fm P Ĥ_fmᵀ) / tr(Ĥ_fm Ĥ_fmᵀ);
    the lower-priority relaxation of eq. (18) evaluates it with the damped projector of the law.
    """
    hp, h = (H_hat_fm @ P).ravel(), H_hat_fm.ravel()  # the squared Frobenius norms are these dot products
    return float(hp @ hp) / max(float(h @ h), GAMMA_FLOOR)


def null_space_authority(
    robot: SpaceRobot,
    q: np.ndarray,
    task_rows: tuple[int, ...] = POSITION_ROWS,
    *,
    data: pin.Data | None = None,
) -> float:
    """γ of :func:`null_space_gamma` for the exact null space of the end-point task, at rest (v = 0).

    γ ∈ [0, 1] says how much of the vibration-suppression law eq. (16) survives the null-space
    projection of eq. (18): 1 when the arm's null-space motion is fully coupled to the appendage,
    0 when it cannot move the appendage at all. Ĥ and J_g depend on q alone, so γ does too.
    ``data``: the Pinocchio data to evaluate into (default: the robot's).
    """
    dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv), data=data)
    return null_space_gamma(dyn.H_hat_fm, null_space_projector(dyn.J_gm[list(task_rows)]))


def null_space_gamma_gradient(
    robot: SpaceRobot,
    data: pin.Data,
    q: np.ndarray,
    task_rows: tuple[int, ...] = POSITION_ROWS,
    step: float = GAMMA_GRADIENT_STEP,
) -> np.ndarray:
    """∇γ = ∂γ/∂φ_m: the gradient of :func:`null_space_authority` over the arm joint angles at q.

    Central differences, ∂γ/∂φ_i ≈ (γ(q ⊕ h e_i) − γ(q ⊖ h e_i)) / 2h, each configuration stepped on
    the manifold (``pin.integrate`` along arm joint i's velocity coordinate), with the exact projector
    I − J_gm⁺ J_gm of the task rows and v = 0. The base pose and the appendage angles stay as in q.
    Evaluated into ``data``, the caller's own (the controller's: never the plant's).
    """
    grad = np.zeros(robot.n_arm)
    dq = np.zeros(robot.model.nv)
    for i, k in enumerate(robot.arm_v):
        dq[k] = step
        plus = null_space_authority(robot, pin.integrate(robot.model, q, dq), task_rows, data=data)
        minus = null_space_authority(robot, pin.integrate(robot.model, q, -dq), task_rows, data=data)
        dq[k] = 0.0
        grad[i] = (plus - minus) / (2.0 * step)
    return grad


def mode_frequency_hz(robot: SpaceRobot, q: np.ndarray) -> float:
    """Lowest appendage mode with the arm held and the base free [Hz].

    One joint: sqrt(K_f / Ĥ_f) / 2π (eq. 15 undamped); a chain: the lowest eigenfrequency of
    Ĥ_f φ̈_f + K φ_f = 0 (K the robot's stiffness matrix).
    """
    if not robot.n_app:
        return float("nan")
    dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
    if robot.n_app == 1:
        return float(np.sqrt(robot.stiffness_matrix[0, 0] / dyn.H_hat_f[0, 0]) / (2 * np.pi))
    lowest = scipy.linalg.eigh(robot.stiffness_matrix, dyn.H_hat_f, eigvals_only=True)[0]
    return float(np.sqrt(lowest) / (2 * np.pi))
