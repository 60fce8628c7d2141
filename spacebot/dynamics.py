"""Coupled dynamics, eq. (4)-(11): H, c from Pinocchio; base eliminated by Schur complement.

Velocity convention is Pinocchio's: for the free-flyer root v = [v_base_local, ω_base_local, joints].
φ = [φ_m; φ_f] orders the arm joints first, then the appendage joints, whatever Pinocchio's order.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import scipy.linalg

from spacebot._jit import jit, matmul, matvec
from spacebot.model.robot import SpaceRobot

POSITION_ROWS = (0, 1)
"""Rows of the 6-D end-point velocity controlled in the paper's experiment: x_e and y_e."""


class CoupledDynamics(NamedTuple):
    """The coupled model at one state (q, v) (an immutable record: a named tuple, cheap to make every step).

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
    robot: SpaceRobot,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    *,
    zero_momentum: bool = False,
    out: CoupledDynamics | None = None,
) -> CoupledDynamics:
    """:func:`coupled_dynamics` on a given ``data``, without checking q and v (the loop's fast path).

    With ``out`` (a record of the same robot, e.g. from :func:`empty_dynamics`) its arrays are
    overwritten and it is returned: the loop's controller evaluates the model without allocating.
    """
    model, nb, r, nv = robot.model, robot.n_base, robot.joint_v, robot.model.nv
    out = empty_dynamics(robot) if out is None else out
    H, c, H_hat, c_hat, J, J_g, momentum, drift, _ = out
    v = np.array(v, dtype=float)  # its base part is replaced with zero_momentum: the caller's stays
    Hb_inv, Hb_inv_Hbc = np.empty((nb, nb)), np.empty((nb, nv - nb))
    eliminate_base(pin.crba(model, data, q), nb, r, v, zero_momentum, H, Hb_inv, Hb_inv_Hbc)
    c_raw = pin.rnea(model, data, q, v, _zeros(nv))
    J_raw = pin.computeFrameJacobian(model, data, q, robot.end_point_frame_id, pin.LOCAL_WORLD_ALIGNED)
    generalized_model(H, c_raw, J_raw, v, r, nb, Hb_inv, Hb_inv_Hbc, c, J, H_hat, c_hat, J_g, momentum, drift)
    return out


def empty_dynamics(robot: SpaceRobot) -> CoupledDynamics:
    """A :class:`CoupledDynamics` of ``robot``'s shapes with uninitialized arrays, for :func:`evaluate`'s ``out``."""
    nv, nb = robot.model.nv, robot.n_base
    n, e = nv - nb, np.empty
    return CoupledDynamics(e((nv, nv)), e(nv), e((n, n)), e(n), e((6, nv)), e((6, n)), e(nb), e(6), robot.n_arm)


@jit
def symmetrize_upper(H: np.ndarray) -> np.ndarray:
    """Copy the upper triangle of H onto its lower one, in place (CRBA fills only the upper); returns H."""
    for i in range(H.shape[0]):
        for j in range(i):
            H[i, j] = H[j, i]
    return H


@jit
def cholesky_solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """X = A⁻¹ B for a symmetric positive-definite A (see :func:`cholesky_solve_in_place`); A and B are kept."""
    X = B.copy()
    cholesky_solve_in_place(A.copy(), X)
    return X


@jit
def cholesky_solve_in_place(A: np.ndarray, B: np.ndarray) -> None:
    """B ← A⁻¹ B for a symmetric positive-definite A, whose lower triangle becomes the Cholesky factor
    L (L Lᵀ = A); then the two triangular solves, column by column of B.

    Plain loops: for the loop's 6 × 6 to 9 × 9 matrices, a LAPACK call's set-up costs more than the
    factorization. Raises LinAlgError when A is not positive definite (or not finite).
    """
    n, m = B.shape
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= A[j, k] * A[j, k]
        if not d > 0.0:  # also NaN
            raise np.linalg.LinAlgError("Matrix is not positive definite.")
        d = math.sqrt(d)
        A[j, j] = d
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= A[i, k] * A[j, k]
            A[i, j] = t / d
    for k in range(m):
        for i in range(n):  # L y = b
            t = B[i, k]
            for j in range(i):
                t -= A[i, j] * B[j, k]
            B[i, k] = t / A[i, i]
        for i in range(n - 1, -1, -1):  # Lᵀ x = y
            t = B[i, k]
            for j in range(i + 1, n):
                t -= A[j, i] * B[j, k]
            B[i, k] = t / A[i, i]


@jit
def eliminate_base(
    H_upper: np.ndarray,
    n_base: int,
    r: np.ndarray,
    v: np.ndarray,
    zero_momentum: bool,
    H: np.ndarray,
    Hb_inv: np.ndarray,
    Hb_inv_Hbc: np.ndarray,
) -> None:
    """Writes H (symmetric, from CRBA's upper triangle), H_b⁻¹ and H_b⁻¹ H_bc of eq. (9), without
    numba's array expressions (a temporary each, see :func:`generalized_model`).

    With ``zero_momentum`` also sets the base part of ``v`` to v_b = −H_b⁻¹ H_bc φ̇: the upper row
    of eq. (4) integrated from rest, H_b v_b + H_bc φ̇ = 0.
    """
    nv, n = H.shape[0], len(r)
    for i in range(nv):  # the copy and symmetrize_upper in one pass (H[:] = H_upper costs more here)
        for j in range(i, nv):
            H[i, j] = H[j, i] = H_upper[i, j]
    Hb = np.empty((n_base, n_base))
    H_bc = np.empty((n_base, n))
    for i in range(n_base):
        for j in range(n_base):
            Hb[i, j] = H[i, j]
        for j in range(n):
            H_bc[i, j] = H[i, r[j]]
    Hb_inv[:] = 0.0
    for i in range(n_base):
        Hb_inv[i, i] = 1.0
    cholesky_solve_in_place(Hb, Hb_inv)  # Hb is a scratch copy
    Hb_inv_Hbc[:] = matmul(Hb_inv, H_bc)
    if zero_momentum:
        for i in range(n_base):
            v[i] = 0.0
            for j in range(len(r)):
                v[i] -= Hb_inv_Hbc[i, j] * v[r[j]]


@jit
def generalized_model(
    H: np.ndarray,
    c_raw: np.ndarray,
    J_raw: np.ndarray,
    v: np.ndarray,
    r: np.ndarray,
    n_base: int,
    Hb_inv: np.ndarray,
    Hb_inv_Hbc: np.ndarray,
    c: np.ndarray,
    J: np.ndarray,
    H_hat: np.ndarray,
    c_hat: np.ndarray,
    J_g: np.ndarray,
    momentum: np.ndarray,
    drift: np.ndarray,
) -> None:
    """Writes c and J (copies of Pinocchio's outputs), Ĥ (eq. 7), ĉ (eq. 8), J_g (eq. 10), the
    base-coordinate momentum H_b v_b + H_bc φ̇ and its end-point drift J_b H_b⁻¹ momentum.

    Written as loops over the joint indices ``r`` (the arm's, then the appendage's): numba's array
    expressions would allocate a temporary per operation, which costs more than these products.
    """
    nv, n, rows = H.shape[0], len(r), J_raw.shape[0]
    for i in range(nv):
        c[i] = c_raw[i]
        for k in range(rows):
            J[k, i] = J_raw[k, i]
    for i in range(n):  # eq. (7), symmetric: Ĥ = H_rr − H_bcᵀ H_b⁻¹ H_bc
        for j in range(i, n):
            t = H[r[i], r[j]]
            for k in range(n_base):
                t -= H[k, r[i]] * Hb_inv_Hbc[k, j]
            H_hat[i, j] = t
        for j in range(i):
            H_hat[i, j] = H_hat[j, i]
    for i in range(n):  # eq. (8): ĉ = c_r − (H_b⁻¹ H_bc)ᵀ c_b
        t = c[r[i]]
        for k in range(n_base):
            t -= Hb_inv_Hbc[k, i] * c[k]
        c_hat[i] = t
    for i in range(rows):  # eq. (10): J_g = J_r − J_b H_b⁻¹ H_bc
        for j in range(n):
            t = J[i, r[j]]
            for k in range(n_base):
                t -= J[i, k] * Hb_inv_Hbc[k, j]
            J_g[i, j] = t
    for i in range(n_base):  # H_b v_b + H_bc φ̇
        t = 0.0
        for j in range(nv):
            t += H[i, j] * v[j]
        momentum[i] = t
    Hb_inv_momentum = matvec(Hb_inv, momentum)
    for i in range(rows):
        t = 0.0
        for k in range(n_base):
            t += J[i, k] * Hb_inv_momentum[k]
        drift[i] = t


@functools.lru_cache(maxsize=16)
def _zeros(nv: int) -> np.ndarray:
    """A read-only zero acceleration (RNEA with it gives the velocity terms c)."""
    zeros = np.zeros(nv)
    zeros.flags.writeable = False
    return zeros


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


def mode_frequency_hz(robot: SpaceRobot, q: np.ndarray) -> float:
    """Lowest appendage mode with the arm held and the base free [Hz].

    One joint: sqrt(K_f / Ĥ_f) / 2π (eq. 15 undamped); a chain: the lowest eigenfrequency of
    Ĥ_f φ̈_f + diag(K_f) φ_f = 0.
    """
    if not robot.n_app:
        return float("nan")
    dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
    if robot.n_app == 1:
        return float(np.sqrt(robot.stiffness[0] / dyn.H_hat_f[0, 0]) / (2 * np.pi))
    lowest = scipy.linalg.eigh(np.diag(robot.stiffness), dyn.H_hat_f, eigvals_only=True)[0]
    return float(np.sqrt(lowest) / (2 * np.pi))
