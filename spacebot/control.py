"""The control laws of Sec. III, one function per equation, and the controller that feeds them.

All laws return the commanded manipulator joint rates φ̇_m^d for one control period Δt. The
end-point task is the rows ``task_rows`` of the 6-D end-point velocity (linear, then angular, world
axes): x_e, y_e in the paper's experiment, all six for the Panda servicer, the position for the UR5.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from spacebot._jit import bound, jit, matmul, matvec
from spacebot.dynamics import POSITION_ROWS, CoupledDynamics, empty_dynamics, evaluate
from spacebot.errors import ParameterError
from spacebot.model.robot import SpaceRobot
from spacebot.sim.config import ControllerConfig


@jit
def damped_pinv(J: np.ndarray, threshold: float = 0.02, max_damping: float = 0.02) -> np.ndarray:
    """J⁺ that stays bounded near singularities: damped least squares with a variable factor.

    λ² = 0 while the smallest singular value σ_min ≥ ``threshold``; below it λ² grows smoothly to
    ``max_damping²`` at σ_min = 0 (Chiaverini's scheme), so J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ is the exact
    pseudo-inverse away from singularities and never larger than 1/(2λ) near them. One and two
    rows (the paper's x-y task) are done in closed form, as loops (no temporaries); more rows use
    LAPACK.
    """
    m, n = J.shape
    if m == 0:
        return np.zeros((n, 0))
    if m > 2:
        Jt = np.ascontiguousarray(J.T)
        JJt = matmul(J, Jt)
        sigma_min = math.sqrt(max(np.linalg.eigvalsh(JJt)[0], 0.0))
        lam2 = _damping(sigma_min, threshold, max_damping)
        return matmul(Jt, np.linalg.solve(JJt + lam2 * np.eye(m), np.eye(m)))
    out = np.empty((n, m))
    a = 0.0
    for k in range(n):
        a += J[0, k] * J[0, k]
    if m == 1:
        g = a + _damping(math.sqrt(a), threshold, max_damping)
        for k in range(n):
            out[k, 0] = J[0, k] / g
        return out
    b, d = 0.0, 0.0
    for k in range(n):
        b += J[0, k] * J[1, k]
        d += J[1, k] * J[1, k]
    # the eigenvalues of the 2 × 2 Gram matrix; λ_min as det / λ_max has no cancellation near singular
    lam_max = 0.5 * (a + d) + math.hypot(0.5 * (a - d), b)
    lam_min = (a * d - b * b) / lam_max if lam_max > 0.0 else 0.0
    lam2 = _damping(math.sqrt(max(lam_min, 0.0)), threshold, max_damping)
    a, d = a + lam2, d + lam2
    det = a * d - b * b
    for k in range(n):  # Jᵀ (J Jᵀ + λ² I)⁻¹
        out[k, 0] = (J[0, k] * d - J[1, k] * b) / det
        out[k, 1] = (J[1, k] * a - J[0, k] * b) / det
    return out


@jit
def _damping(sigma_min: float, threshold: float, max_damping: float) -> float:
    """λ² of :func:`damped_pinv` for the smallest singular value σ_min."""
    if sigma_min < threshold:
        return max_damping**2 * (1.0 - (sigma_min / threshold) ** 2)
    return 0.0


ROW_PINV_EPS = 1e-12
"""The regulariser of :func:`row_pinv`: |h|² and the diagonal of h hᵀ (or hᵀh) never fall below it."""


@jit
def row_pinv(h: np.ndarray, eps: float = ROW_PINV_EPS) -> np.ndarray:
    """Pseudo-inverse of a full-rank matrix in closed form: hᵀ(h hᵀ)⁻¹ when wide (a row: hᵀ/|h|²),
    (hᵀh)⁻¹hᵀ when tall (more appendage joints than arm joints)."""
    if h.shape[0] == 1:
        g = 0.0
        for k in range(h.shape[1]):
            g += h[0, k] * h[0, k]
        out = np.empty((h.shape[1], 1))
        for k in range(h.shape[1]):
            out[k, 0] = h[0, k] / max(g, eps)
        return out
    ht = np.ascontiguousarray(h.T)
    if h.shape[0] <= h.shape[1]:
        return matmul(ht, np.linalg.inv(matmul(h, ht) + eps * np.eye(h.shape[0])))
    return matmul(np.linalg.inv(matmul(ht, h) + eps * np.eye(h.shape[1])), ht)


Rows = slice | list[int]


def task_index(task_rows: tuple[int, ...] | list[int]) -> Rows:
    """The task rows of the 6-D end-point velocity, as a slice where they are contiguous (a view, no copy)."""
    rows = [int(r) for r in task_rows]
    if not rows or sorted(set(rows)) != rows or rows[0] < 0 or rows[-1] > 5:
        raise ParameterError(f"task rows must be distinct increasing indices in 0..5, got {tuple(task_rows)}")
    return slice(rows[0], rows[-1] + 1) if rows == list(range(rows[0], rows[-1] + 1)) else rows


_ROWS: Rows = task_index(POSITION_ROWS)
"""The paper's task rows (x_e, y_e), the default of every law."""


CHAIN_DAMPING_FRACTION = 1e-2
"""For an appendage of several virtual joints, Ĥ_fm⁺ is damped below σ_min = this × σ_max (see
:func:`suppression_pinv`); one joint, the paper's appendage, is not affected."""


@jit
def suppression_pinv(h: np.ndarray) -> np.ndarray:
    """Ĥ_fm⁺ of eq. (16): hᵀ/|h|² for one appendage joint; damped least squares for a chain.

    A chain's joints load the arm in nearly parallel directions, so Ĥ_fm is close to rank-deficient
    (for 2 joints on the paper's robot σ_min/σ_max ≈ 3e-4) and the plain pseudo-inverse would
    command unbounded rates on the weak direction; :func:`damped_pinv` with threshold and damping
    ``CHAIN_DAMPING_FRACTION × σ_max`` bounds that gain.
    """
    if h.shape[0] == 1:
        return row_pinv(h)
    scale = CHAIN_DAMPING_FRACTION * np.linalg.norm(np.ascontiguousarray(h), 2)
    return damped_pinv(h, scale, scale)


@jit
def suppression_accelerations(
    H_hat_fm: np.ndarray, c_hat_f: np.ndarray, phidot_m: np.ndarray, phidot_f: np.ndarray, D_c: float, D_q: float
) -> np.ndarray:
    """Eq. (16) on arrays: φ̈_m^d = Ĥ_fm⁺ (D_c φ̇_f − ĉ_f) − D_q φ̇_m."""
    return matvec(suppression_pinv(H_hat_fm), D_c * phidot_f - c_hat_f) - D_q * phidot_m


@jit
def suppression_rates(
    H_hat_fm: np.ndarray,
    c_hat_f: np.ndarray,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    dt: float,
    D_c: float,
    D_q: float,
) -> np.ndarray:
    """Eq. (17) on arrays: φ̇_m + Δt φ̈_m^d, with eq. (16)'s acceleration held over the period."""
    return phidot_m + dt * suppression_accelerations(H_hat_fm, c_hat_f, phidot_m, phidot_f, D_c, D_q)


@jit
def simultaneous_rates(
    J_g: np.ndarray,
    H_hat: np.ndarray,
    c_hat: np.ndarray,
    n_arm: int,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    xdot_des: np.ndarray,
    dt: float,
    D_c: float,
    D_q: float,
    threshold: float,
    max_damping: float,
    relaxation_gamma: float,
    out: np.ndarray,
) -> None:
    """Eq. (18) on arrays (see :func:`simultaneous_control`), written into ``out``: J_g's task rows, Ĥ
    and ĉ of eq. (7)-(8), split after the ``n_arm`` arm joints; ``relaxation_gamma`` ≤ 0: no relaxation."""
    J_gm, J_gf = J_g[:, :n_arm], J_g[:, n_arm:]
    H_hat_fm, c_hat_f = H_hat[n_arm:, :n_arm], c_hat[n_arm:]
    J_pinv = damped_pinv(J_gm, threshold, max_damping)
    P = np.eye(n_arm) - matmul(J_pinv, J_gm)
    primary = matvec(J_pinv, xdot_des - matvec(J_gf, phidot_f))  # eq. (12) with the desired velocity
    secondary = matvec(P, suppression_rates(H_hat_fm, c_hat_f, phidot_m, phidot_f, dt, D_c, D_q))
    if relaxation_gamma > 0.0:
        gamma = np.sum(matmul(H_hat_fm, P) ** 2) / max(np.sum(H_hat_fm**2), 1e-300)
        secondary *= min(1.0, gamma / relaxation_gamma)
    out[:] = primary + secondary


def rigid_control(
    dyn_rigid: CoupledDynamics, xdot_des: np.ndarray, cfg: ControllerConfig, rows: Rows = _ROWS
) -> np.ndarray:
    """Eq. (25): φ̇_m^d = J_g⁺ ẋ_e^d of the appendage-locked (fully rigid) model, over the task ``rows``."""
    J = dyn_rigid.J_gm[rows]
    return damped_pinv(J, cfg.singular_value_threshold, cfg.max_damping) @ xdot_des


def suppression_acceleration(
    dyn: CoupledDynamics, phidot_m: np.ndarray, phidot_f: np.ndarray, cfg: ControllerConfig
) -> np.ndarray:
    """Eq. (16): φ̈_m^d = Ĥ_fm⁺ (D_c φ̇_f − ĉ_f) − D_q φ̇_m."""
    return suppression_accelerations(dyn.H_hat_fm, dyn.c_hat_f, phidot_m, phidot_f, cfg.D_c, cfg.D_q)


def suppression_control(
    dyn: CoupledDynamics, phidot_m: np.ndarray, phidot_f: np.ndarray, dt: float, cfg: ControllerConfig
) -> np.ndarray:
    """Eq. (17): φ̇_m^d = φ̇_m + Δt φ̈_m^d, the acceleration of eq. (16) held over one period."""
    return suppression_rates(dyn.H_hat_fm, dyn.c_hat_f, phidot_m, phidot_f, dt, cfg.D_c, cfg.D_q)


def simultaneous_control(
    dyn: CoupledDynamics,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    xdot_des: np.ndarray,
    dt: float,
    cfg: ControllerConfig,
    rows: Rows = _ROWS,
) -> np.ndarray:
    """Eq. (18): end-point task first, vibration suppression (eq. 17) in its null space.

    φ̇_m^d = J_gm⁺ (ẋ_e^d − J_gf φ̇_f) + (I − J_gm⁺ J_gm) (φ̇_m + Δt φ̈_m^d)

    With ``cfg.relaxation`` the null-space term is scaled by min(1, γ / relaxation_gamma), where
    γ = |P Ĥ_fmᵀ|² / |Ĥ_fmᵀ|² measures how much of eq. (16) survives the projection: near an
    algorithmic singularity (γ → 0) the lower-priority task fades out instead of pushing the arm
    through a null space that cannot reach the appendage (Sec. III.C, lower-priority relaxation).
    """
    gamma = cfg.relaxation_gamma if cfg.relaxation else 0.0
    cmd = np.empty(dyn.n_arm)  # numpy's allocation is cheaper than numba's return
    simultaneous_rates(
        dyn.J_g[rows], dyn.H_hat, dyn.c_hat, dyn.n_arm, phidot_m, phidot_f, xdot_des, dt,
        cfg.D_c, cfg.D_q, cfg.singular_value_threshold, cfg.max_damping, gamma, cmd,
    )  # fmt: skip
    return cmd


class ControlInput(NamedTuple):
    """What the controller knows at a control instant: sensor readings and estimates (an immutable record).

    Attributes:
        base_attitude: roll, pitch, yaw of the base from the gyroscope [rad].
        phi_m, phidot_m: arm joint angles [rad] and rates [rad/s] from the encoders.
        phidot_f: virtual-joint rate used as feedback [rad/s] (estimated, eq. 19, or true).
        xdot_des: desired end-point velocity over the controlled rows (the paper: x, y) [m/s, rad/s].
    """

    base_attitude: np.ndarray
    phi_m: np.ndarray
    phidot_m: np.ndarray
    phidot_f: np.ndarray
    xdot_des: np.ndarray


class Controller:
    """Evaluates the model the way the on-board computer does, then applies one law.

    The model state is built from the sensors alone: base at the origin with the gyroscope's
    attitude, the encoders' φ_m, φ_f = 0 (eq. 20-21), and the base velocity from zero momentum
    (the robot starts at rest, and nothing external acts on it).
    """

    def __init__(
        self,
        robot: SpaceRobot,
        cfg: ControllerConfig,
        control_period_s: float,
        task_rows: tuple[int, ...] = POSITION_ROWS,
    ) -> None:
        self.cfg, self.dt = cfg, control_period_s
        self.task_rows = tuple(int(r) for r in task_rows)
        self._rows = task_index(self.task_rows)
        self.model_robot = robot.locked() if cfg.kind == "rigid" else robot
        self._q = self.model_robot.initial_configuration()
        self._v = np.zeros(self.model_robot.model.nv)
        r = self.model_robot
        # where measured_state writes the readings: the root's kind, then φ_m in q, φ̇_m and φ̇_f in v
        self._state_index = (r.root == "planar", r.arm_q, r.arm_v, r.app_v)
        self._dynamics = empty_dynamics(r)  # overwritten by every evaluation (see :meth:`dynamics`)

    def model_state(self, inp: ControlInput) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) of the control model: eq. (20)-(21)'s φ_f = 0, the measured attitude and rates."""
        q, v = self._q, self._v
        measured_state(q, v, inp.base_attitude, inp.phi_m, inp.phidot_m, inp.phidot_f, *self._state_index)
        return q, v

    def dynamics(self, inp: ControlInput) -> CoupledDynamics:
        """Eq. (6)-(11) on the control model at the measured state, base velocity from zero momentum.

        The record is the controller's own, overwritten by the next call: copy what must outlive it.
        """
        q, v = self.model_state(inp)
        r = self.model_robot
        return evaluate(r, r.data, q, v, zero_momentum=True, out=self._dynamics)

    def command(self, inp: ControlInput) -> np.ndarray:
        """φ̇_m^d for the coming period, bounded by ``max_command_radps`` (NaN passes through: the loop stops)."""
        return self.law(self.dynamics(inp), inp)

    def law(self, dyn: CoupledDynamics, inp: ControlInput) -> np.ndarray:
        """The configured law (eq. 25, 17 or 18) on the model ``dyn``, clipped to ``max_command_radps``."""
        cfg = self.cfg
        if cfg.kind == "rigid":
            cmd = rigid_control(dyn, inp.xdot_des, cfg, self._rows)
        elif cfg.kind == "suppression":
            cmd = suppression_control(dyn, inp.phidot_m, inp.phidot_f, self.dt, cfg)
        else:
            cmd = simultaneous_control(dyn, inp.phidot_m, inp.phidot_f, inp.xdot_des, self.dt, cfg, self._rows)
        bound(cmd, cfg.max_command_radps)  # cmd is the law's own array
        return cmd


@jit
def measured_state(
    q: np.ndarray,
    v: np.ndarray,
    base_attitude: np.ndarray,
    phi_m: np.ndarray,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    planar: bool,
    arm_q: np.ndarray,
    arm_v: np.ndarray,
    app_v: np.ndarray,
) -> None:
    """Writes the readings into the control model's (q, v), in place: the base's attitude (the yaw's
    unit complex for a planar root, the quaternion otherwise), φ_m into q, φ̇_m and φ̇_f into v.

    The rest of q, v is left as it is: the base at the origin and φ_f = 0 (eq. 20-21); the base
    velocity is set from zero momentum when the model is evaluated.
    """
    if len(phi_m) != len(arm_q) or len(phidot_m) != len(arm_v) or len(phidot_f) < len(app_v):
        raise ValueError("measured_state: the readings do not match the control model's joints")
    if planar:
        q[2], q[3] = math.cos(base_attitude[2]), math.sin(base_attitude[2])
    else:
        quaternion_from_rpy(base_attitude, q[3:7])
    for i in range(len(arm_q)):
        q[arm_q[i]] = phi_m[i]
    for i in range(len(arm_v)):
        v[arm_v[i]] = phidot_m[i]
    for i in range(len(app_v)):
        v[app_v[i]] = phidot_f[i]


@jit
def quaternion_from_rpy(rpy: np.ndarray, out: np.ndarray) -> None:
    """Writes (x, y, z, w), Pinocchio's coefficient order, of the rotation R = R_z(yaw) R_y(pitch) R_x(roll).

    The convention of ``pin.rpy.rpyToMatrix``; w ≥ 0 for |roll|, |pitch|, |yaw| < π/2.
    """
    cr, sr = math.cos(0.5 * rpy[0]), math.sin(0.5 * rpy[0])
    cp, sp = math.cos(0.5 * rpy[1]), math.sin(0.5 * rpy[1])
    cy, sy = math.cos(0.5 * rpy[2]), math.sin(0.5 * rpy[2])
    out[0] = sr * cp * cy - cr * sp * sy
    out[1] = cr * sp * cy + sr * cp * sy
    out[2] = cr * cp * sy - sr * sp * cy
    out[3] = cr * cp * cy + sr * sp * sy
