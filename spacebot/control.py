"""The control laws of Sec. III, one function per equation, and the controller that feeds them.

All laws return the commanded manipulator joint rates φ̇_m^d for one control period Δt. The
end-point task is the rows ``task_rows`` of the 6-D end-point velocity (linear, then angular, world
axes): x_e, y_e in the paper's experiment, all six for the Panda servicer, the position for the UR5.

- eq. (16): :func:`suppression_acceleration`, eq. (17): :func:`suppression_control`;
  in the authority null space its gain bounded by :func:`bandwidth_limited_gain` (eq. 15);
- eq. (18): :func:`simultaneous_control` (eq. 12 with the desired velocity, eq. 17 in its null space),
  with ``null_space = "authority"`` plus :func:`authority_acceleration` and :func:`authority_damper` in that
  null space;
- eq. (25): :func:`rigid_control` (``kind = "rigid"``, and ``"shaped"`` on the input-shaped profile);
- reaction null-space control (ref. [6]): :func:`reactionless_control`, no coupling momentum into the
  appendage joint during the move (in the task's null space), eq. (18) after it;
- end-point position feedback on any law: :func:`position_feedback`;
- the pseudo-inverses they use: :func:`damped_pinv` (J_gm⁺), :func:`suppression_pinv` (Ĥ_fm⁺).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from spacebot.dynamics import (
    POSITION_ROWS,
    CoupledDynamics,
    evaluate,
    null_space_gamma,
    null_space_gamma_gradient,
    null_space_projector,
)
from spacebot.errors import ParameterError
from spacebot.model.robot import SpaceRobot, index_slice
from spacebot.sim.config import ControllerConfig

ROW_PINV_EPS = 1e-12
"""Regularisation of :func:`row_pinv`: |h|² (or the Gram matrix's diagonal) is at least this."""

AUTHORITY_GRADIENT_FLOOR = 1e-12
"""Below this |∇γ| :func:`authority_acceleration` is zero (no direction to follow)."""

RIGID_MODEL_KINDS = ("rigid", "shaped")
"""The kinds whose law is eq. (25) on the appendage-locked model; ``shaped`` tracks an input-shaped profile."""

CHAIN_DAMPING_FRACTION = 1e-2
"""For an appendage of several virtual joints, Ĥ_fm⁺ is damped below σ_min = this × σ_max (see
:func:`suppression_pinv`); one joint, the paper's appendage, is not affected."""


def variable_damping(sigma_min: float, threshold: float, max_damping: float) -> float:
    """λ² of :func:`damped_pinv` (Chiaverini's scheme): 0 for σ_min ≥ ``threshold``, growing smoothly
    below it to ``max_damping²`` at σ_min = 0."""
    if sigma_min < threshold:
        return max_damping**2 * (1.0 - (sigma_min / threshold) ** 2)
    return 0.0


def svd(J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The thin singular value decomposition J = U diag(σ) Vᵀ (σ descending): LAPACK's ``dgesdd``, which
    ``numpy.linalg.svd`` calls, without its wrapper's checks (they cost more than the SVD of a 2 × 3 task
    Jacobian, every control step). LinAlgError if LAPACK does not converge."""
    U, sigma, Vt, info = lapack.dgesdd(J, full_matrices=False)
    if info != 0:
        raise np.linalg.LinAlgError(f"the SVD did not converge (LAPACK dgesdd info {info})")
    return U, sigma, Vt


def damped_pinv(J: np.ndarray, threshold: float = 0.02, max_damping: float = 0.02) -> np.ndarray:
    """J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ that stays bounded near singularities: damped least squares, λ² from the
    smallest singular value σ_min by :func:`variable_damping`.

    The exact pseudo-inverse away from singularities (σ_min ≥ ``threshold``), never larger than
    1/(2λ) near them.
    """
    m, n = J.shape
    if m == 0:
        return np.zeros((n, 0))
    U, sigma, Vt = svd(J)  # J = U diag(σ) Vᵀ
    lam2 = variable_damping(float(sigma[-1]) if m <= n else 0.0, threshold, max_damping)
    return (Vt.T * (sigma / (sigma**2 + lam2))) @ U.T  # Jᵀ(JJᵀ + λ²I)⁻¹ = V diag(σ / (σ² + λ²)) Uᵀ


def row_pinv(h: np.ndarray, eps: float = ROW_PINV_EPS) -> np.ndarray:
    """Pseudo-inverse of a full-rank matrix in closed form: hᵀ(h hᵀ)⁻¹ when wide (a row: hᵀ/|h|²),
    (hᵀh)⁻¹hᵀ when tall (more appendage joints than arm joints); ``eps`` keeps a zero h finite."""
    if h.shape[0] == 1:
        return h.T / max(float(h[0] @ h[0]), eps)
    if h.shape[0] <= h.shape[1]:
        return h.T @ np.linalg.inv(h @ h.T + eps * np.eye(h.shape[0]))
    return np.linalg.inv(h.T @ h + eps * np.eye(h.shape[1])) @ h.T


Rows = slice | list[int]


def task_index(task_rows: tuple[int, ...] | list[int]) -> Rows:
    """The task rows of the 6-D end-point velocity, as a slice where they are contiguous (a view, no copy)."""
    rows = [int(r) for r in task_rows]
    if not rows or sorted(set(rows)) != rows or rows[0] < 0 or rows[-1] > 5:
        raise ParameterError(f"task rows must be distinct increasing indices in 0..5, got {tuple(task_rows)}")
    return slice(rows[0], rows[-1] + 1) if rows == list(range(rows[0], rows[-1] + 1)) else rows


_ROWS: Rows = task_index(POSITION_ROWS)
"""The paper's task rows (x_e, y_e), the default of every law."""


def suppression_pinv(H_hat_fm: np.ndarray) -> np.ndarray:
    """Ĥ_fm⁺ of eq. (16): hᵀ/|h|² for one appendage joint; damped least squares for a chain.

    A chain's joints load the arm in nearly parallel directions, so Ĥ_fm is close to rank-deficient
    (for 2 joints on the paper's robot σ_min/σ_max ≈ 3e-4) and the plain pseudo-inverse would
    command unbounded rates on the weak direction; :func:`damped_pinv` with threshold and damping
    ``CHAIN_DAMPING_FRACTION × σ_max`` bounds that gain.
    """
    if H_hat_fm.shape[0] == 1:
        return row_pinv(H_hat_fm)
    scale = CHAIN_DAMPING_FRACTION * float(np.linalg.norm(H_hat_fm, 2))
    return damped_pinv(H_hat_fm, scale, scale)


def rigid_control(
    dyn_rigid: CoupledDynamics, xdot_des: np.ndarray, cfg: ControllerConfig, rows: Rows = _ROWS
) -> np.ndarray:
    """Eq. (25): φ̇_m^d = J_g⁺ ẋ_e^d of the appendage-locked (fully rigid) model, over the task ``rows``."""
    J = dyn_rigid.J_gm[rows]
    return damped_pinv(J, cfg.singular_value_threshold, cfg.max_damping) @ xdot_des


def suppression_acceleration(
    dyn: CoupledDynamics,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    cfg: ControllerConfig,
    D_c: float | None = None,
) -> np.ndarray:
    """Eq. (16): φ̈_m^d = Ĥ_fm⁺ (D_c φ̇_f − ĉ_f) − D_q φ̇_m.

    ``phidot_m`` is the reference rate of ``cfg.rate_reference`` (:meth:`Controller.reference_rate`):
    the previous command or the measured rate. ``D_c``: the gain to use (default ``cfg.D_c``)."""
    gain = cfg.D_c if D_c is None else D_c
    return suppression_pinv(dyn.H_hat_fm) @ (gain * phidot_f - dyn.c_hat_f) - cfg.D_q * phidot_m


def suppression_control(
    dyn: CoupledDynamics,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    dt: float,
    cfg: ControllerConfig,
    D_c: float | None = None,
) -> np.ndarray:
    """Eq. (17): φ̇_m^d = φ̇_m + Δt φ̈_m^d, the acceleration of eq. (16) held over one period.

    ``phidot_m`` is the reference rate (:meth:`Controller.reference_rate`): with ``rate_reference =
    "command"`` the previous command, φ̇_m^d(k−1) + Δt φ̈_m^d; with ``"measured"`` the paper's literal form.
    ``D_c``: eq. (16)'s gain (default ``cfg.D_c``)."""
    return phidot_m + dt * suppression_acceleration(dyn, phidot_m, phidot_f, cfg, D_c)


def bandwidth_limited_gain(H_hat_f: np.ndarray, gamma: float, cfg: ControllerConfig) -> float:
    """D_c of eq. (16) in the authority null space: min(D_c, 2π f_s λ_min(Ĥ_f) / γ), f_s =
    ``cfg.authority_bandwidth_hz``.

    Why. With eq. (16)'s φ̈_m^d projected by eq. (18)'s P, the reaction on the appendage is
    −Ĥ_fm P Ĥ_fm⁺ D_c φ̇_f, and for one joint Ĥ_fm P Ĥ_fm⁺ = |Ĥ_fm P|² / |Ĥ_fm|² = γ
    (:func:`spacebot.dynamics.null_space_gamma`): eq. (15) becomes Ĥ_f φ̈_f + γ D_c φ̇_f + K_f φ_f = 0. On the
    paper's robot (Ĥ_f ≈ 0.024 kg m², K_f = 0.56 N m/rad) this is overdamped for γ D_c above 0.23 N m s/rad,
    and the loop's crossover is then its rate γ D_c / Ĥ_f, far above the mode: 21 rad/s at D_c = 10, γ = 0.05.
    There the φ̇_f estimate of eq. (19) (a 5 Hz second-order low-pass) lags by 60° and the 20 Hz velocity loop by
    15°, on top of the loop's 90°, and the loop oscillates. Holding γ D_c / Ĥ_f ≤ 2π f_s keeps the crossover below
    the estimator's cutoff whatever γ and D_c; the damping γ D_c that remains, 2π f_s Ĥ_f, still overdamps the
    mode. For a chain λ_min(Ĥ_f) makes the bound conservative. γ = 0 or an infinite f_s: D_c unchanged.
    """
    limit = 2.0 * math.pi * cfg.authority_bandwidth_hz
    if not math.isfinite(limit) or gamma <= 0.0:
        return cfg.D_c
    H_f = float(H_hat_f[0, 0]) if H_hat_f.shape[0] == 1 else float(np.linalg.eigvalsh(H_hat_f)[0])
    return min(cfg.D_c, limit * H_f / gamma)


def authority_weight(gamma: float, gamma_0: float) -> float:
    """w(γ) = clamp(1 − γ/γ_0, 0, 1)² of :func:`authority_acceleration`: 1 at γ = 0, 0 from γ_0 on, and
    its slope 0 at γ_0 (the term switches on without a jump in φ̈)."""
    return min(max(1.0 - gamma / gamma_0, 0.0), 1.0) ** 2


def authority_acceleration(gamma: float, grad_gamma: np.ndarray, cfg: ControllerConfig) -> np.ndarray:
    """φ̈_a = k_a w(γ) ∇γ / |∇γ|: the null-space acceleration that keeps eq. (18)'s authority γ off zero.

    Why it raises γ. γ(φ_m) (:func:`spacebot.dynamics.null_space_authority`) is a function of the arm angles
    (v = 0: Ĥ and J_g depend on q alone). In eq. (18) φ̈_a is added to eq. (16)'s φ̈_m^d, so the arm
    moves by the projected rate δφ_m = P Δt φ̈_a, P = I − J_gm⁺ J_gm, which leaves the end point where the
    task puts it. To first order γ changes by ∇γᵀ δφ_m = Δt ∇γᵀ P ∇γ · k_a w / |∇γ| = Δt k_a w |P ∇γ|² / |∇γ|
    ≥ 0 (P is symmetric and idempotent, so ∇γᵀ P ∇γ = |P ∇γ|²): the self-motion climbs γ unless ∇γ is
    normal to the null space, where no end-point-preserving motion can change γ. This is Liégeois'
    gradient projection with γ as the objective.

    Why the weight. w(γ) = clamp(1 − γ/γ_0, 0, 1)² (:func:`authority_weight`) is 1 at the singularity
    γ = 0, falls to 0 at γ_0 with a zero slope, and is 0 above: where γ ≥ γ_0 the null space is left to
    the suppression alone (eq. 18 as the paper writes it); as γ falls towards 0, where eq. (16)'s term
    vanishes under P, the climb takes over. A stationary point of the paper's self-motion with γ < γ_0 is
    no longer stationary unless P ∇γ = 0 there.

    Why normalised. |∇γ| varies by orders of magnitude over the workspace and is 0 at γ's extrema; with
    ∇γ / |∇γ| the authority term is an acceleration bounded by k_a [rad/s²] whatever the scale of γ, and
    its size is set by k_a and w alone. Where |∇γ| < :data:`AUTHORITY_GRADIENT_FLOOR` there is no direction
    and φ̈_a = 0.

    With ``rate_reference = "command"`` the term is integrated with eq. (17) into the null-space rate and
    damped by eq. (16)'s −D_q φ̇_m: under a steady push its share of the self-motion rate tends to
    P φ̈_a / D_q, at most k_a w / D_q in size. With ``relaxation`` the whole null-space term, this one
    included, is scaled by min(1, γ / relaxation_gamma), which fades it out near γ = 0 as well.
    """
    norm = float(np.linalg.norm(grad_gamma))
    if norm < AUTHORITY_GRADIENT_FLOOR:
        return np.zeros_like(grad_gamma)
    return (cfg.authority_gain_radps2 * authority_weight(gamma, cfg.authority_gamma) / norm) * grad_gamma


def authority_gate(vibration_rms_radps: float, cfg: ControllerConfig) -> float:
    """g ∈ [0, 1], the share of the authority term that acts: clamp(r / r_0 − 1, 0, 1)², r the RMS of the model's
    estimated φ̇_f (:meth:`Controller.vibration_rms`), r_0 = ``cfg.authority_gate_radps``.

    Zero up to r_0 (the estimate's noise at rest stays below it) with a zero slope there, full from 2 r_0 on:
    the self-motion that keeps γ off zero runs while there is vibration to suppress and stops with it. r_0 = 0
    leaves the term always on."""
    r0 = cfg.authority_gate_radps
    if r0 <= 0.0:
        return 1.0
    x = min(max(vibration_rms_radps / r0 - 1.0, 0.0), 1.0)
    return x * x


def authority_damper(
    rate: np.ndarray, gamma: float, grad_gamma: np.ndarray, P: np.ndarray, cfg: ControllerConfig
) -> np.ndarray:
    """δ: the null-space rate added to eq. (18)'s command ``rate`` so that γ falls no faster than a velocity damper allows.

    The bound. Wherever γ < γ_0 (``cfg.authority_gamma``) the commanded motion must satisfy

        γ̇ = ∇γᵀ φ̇_m^d ≥ −(γ − γ_s) / τ,    γ_s = ``cfg.authority_gamma_floor``, τ = ``cfg.authority_damper_time_s``.

    Held, it gives γ(t) − γ_s ≥ (γ(t_0) − γ_s) exp(−(t − t_0)/τ) (comparison with the linear equation): γ
    approaches γ_s at most exponentially and does not cross it, and from below γ_s the bound is positive and
    lifts γ back. This is the velocity damper of collision avoidance (Faverjon and Tournassoud) with γ as the
    distance. The authority term (:func:`authority_acceleration`) pushes γ up at the acceleration level; the
    self-motion's momentum can still carry the arm through γ = 0 before the push has turned it (on the paper's
    experiment under K_f −20 %, γ reached 0.0000 after t_f); the damper takes that momentum out at the rate level.

    The correction. Where ∇γᵀ ``rate`` is below the bound by s > 0, δ = P ∇γ s / |P ∇γ|²: with the exact projector
    (P symmetric, idempotent) ∇γᵀ δ = s, so the bound holds with equality; δ is the smallest such rate in the null
    space, and J_gm δ = 0 leaves the end-point task as eq. (18) sets it.

    The limit. Where |P ∇γ| is small the bound would need a large rate: δ never takes the command's rate along
    P ∇γ / |P ∇γ| above ``cfg.authority_damper_max_radps`` (it stops there, and the bound then holds in part; a
    command already above it is left as it is). The limit is on that rate, not on δ: with
    ``rate_reference = "command"`` the command carries δ into the next period's eq. (17), and a limit on each
    period's δ alone would let the corrections add up there. 0 turns the damper off. ∇γ is the held gradient of
    the authority term; γ and P are the law's, of this period. Where γ ≥ γ_0, the bound holds, or
    |P ∇γ| < :data:`AUTHORITY_GRADIENT_FLOOR`, δ = 0.
    """
    limit = cfg.authority_damper_max_radps
    if limit <= 0.0 or gamma >= cfg.authority_gamma:
        return np.zeros_like(rate)
    shortfall = -(gamma - cfg.authority_gamma_floor) / cfg.authority_damper_time_s - float(grad_gamma @ rate)
    n = P @ grad_gamma
    n2 = float(n @ n)
    if shortfall <= 0.0 or n2 < AUTHORITY_GRADIENT_FLOOR**2:
        return np.zeros_like(rate)
    norm = math.sqrt(n2)
    along = float(n @ rate) / norm  # the rate along n / |n| now
    target = min(along + shortfall / norm, limit)  # what meets the bound, at most the limit
    if target <= along:
        return np.zeros_like(rate)
    return ((target - along) / norm) * n


def simultaneous_control(
    dyn: CoupledDynamics,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    xdot_des: np.ndarray,
    dt: float,
    cfg: ControllerConfig,
    rows: Rows = _ROWS,
    phiddot_a: np.ndarray | None = None,
    grad_gamma: np.ndarray | None = None,
) -> np.ndarray:
    """Eq. (18): end-point task first, vibration suppression (eq. 17) in its null space.

    φ̇_m^d = J_gm⁺ (ẋ_e^d − J_gf φ̇_f) + (I − J_gm⁺ J_gm) (φ̇_m + Δt (φ̈_m^d + φ̈_a))

    ``phidot_m`` is eq. (17)'s reference rate (:meth:`Controller.reference_rate`), the previous command
    or the measured rate; the model ``dyn`` was evaluated at the measured rates. ``phiddot_a``: the
    authority term of :func:`authority_acceleration` (``null_space = "authority"``), none for the paper's law;
    ``grad_gamma``: the ∇γ it was computed from, which adds :func:`authority_damper` to the command. J_gm⁺ is
    :func:`damped_pinv`. With ``null_space = "authority"`` eq. (16)'s D_c is
    :func:`bandwidth_limited_gain` (γ of this projector). With ``cfg.relaxation`` the null-space term is scaled by
    min(1, γ / relaxation_gamma), γ of :func:`spacebot.dynamics.null_space_gamma` for this projector:
    near an algorithmic singularity (γ → 0) the lower-priority task fades out instead of pushing the
    arm through a null space that cannot reach the appendage (Sec. III.C, lower-priority relaxation).
    """
    J_gm, J_gf = dyn.J_gm[rows], dyn.J_gf[rows]
    J_gm_pinv = damped_pinv(J_gm, cfg.singular_value_threshold, cfg.max_damping)
    P = null_space_projector(J_gm, J_gm_pinv)
    primary = J_gm_pinv @ (xdot_des - J_gf @ phidot_f)  # eq. (12) with the desired velocity
    limited = cfg.null_space == "authority" and math.isfinite(cfg.authority_bandwidth_hz)
    relaxed = cfg.relaxation and cfg.relaxation_gamma > 0.0
    damped = grad_gamma is not None and cfg.authority_damper_max_radps > 0.0
    gamma = null_space_gamma(dyn.H_hat_fm, P) if limited or relaxed or damped else 0.0
    D_c = bandwidth_limited_gain(dyn.H_hat_f, gamma, cfg) if limited else cfg.D_c
    rate = suppression_control(dyn, phidot_m, phidot_f, dt, cfg, D_c)
    if phiddot_a is not None:
        rate = rate + dt * phiddot_a
    secondary = P @ rate
    if relaxed:
        secondary *= min(1.0, gamma / cfg.relaxation_gamma)
    cmd = primary + secondary
    if damped and grad_gamma is not None:
        cmd += authority_damper(cmd, gamma, grad_gamma, P, cfg)
    return cmd


def position_feedback(
    xdot_des: np.ndarray, x_des: np.ndarray, x_hat: np.ndarray, gain_per_s: float, task_rows: tuple[int, ...]
) -> np.ndarray:
    """The task velocity a law is given with end-point position feedback: ẋ_e^d + K_p (x_e^d − x̂_e).

    ``xdot_des`` over the ``task_rows`` of the 6-D end-point velocity [m/s, rad/s]; ``x_des`` and ``x_hat``
    the desired and the estimated end-point position, world axes (3,) [m]. Only the linear rows (0-2) are
    corrected: the angular rows of a 6-D task keep ẋ_e^d. Where the law realises the task velocity
    (ẋ_e = ẋ_e^d + K_p e, e = x_e^d − x_e), the error obeys ė = −K_p e: it decays as exp(−K_p t).
    """
    out = np.array(xdot_des, dtype=float)
    for i, row in enumerate(task_rows):
        if row < 3:
            out[i] += gain_per_s * (x_des[row] - x_hat[row])
    return out


def reactionless_control(
    dyn: CoupledDynamics,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    xdot_des: np.ndarray,
    moving: bool,
    dt: float,
    cfg: ControllerConfig,
    rows: Rows = _ROWS,
    phiddot_a: np.ndarray | None = None,
) -> np.ndarray:
    """Reaction null-space control (Nenchev et al., the paper's ref. [6]) on the flexible model of eq. (6)-(11).

    The appendage's row of eq. (7), Ĥ_f φ̈_f + Ĥ_fm φ̈_m + ĉ_f = −K_f φ_f − D_f φ̇_f, is driven by the arm
    through the coupling momentum h = Ĥ_fm φ̇_m: ḣ = Ĥ_fm φ̈_m + (dĤ_fm/dt) φ̇_m is the reaction the arm
    puts on the virtual joint. The law prescribes h = h_d with the arm motions the end-point task leaves
    free (the reaction null space within the task's null space):

        φ̇_m^d = J_gm⁺ r + P (Ĥ_fm P)⁺ (h_d − Ĥ_fm J_gm⁺ r),   r = ẋ_e^d − J_gf φ̇_f,   P = I − J_gm⁺ J_gm.

    J_gm P = 0, so the task row of eq. (12), J_gm φ̇_m^d + J_gf φ̇_f = ẋ_e^d, holds wherever J_gm⁺ is exact
    (as in eq. 18); Ĥ_fm φ̇_m^d = Ĥ_fm J_gm⁺ r + (Ĥ_fm P)(Ĥ_fm P)⁺ (h_d − Ĥ_fm J_gm⁺ r) = h_d wherever
    Ĥ_fm P has full row rank and (Ĥ_fm P)⁺ is exact. With the paper's 3 arm joints, a 2-row task and one
    virtual joint the system [J_gm; Ĥ_fm] φ̇_m^d = [r; h_d] is square and this is its unique solution:
    the same as putting the constraint first and the task in P_f = I − Ĥ_fm⁺ Ĥ_fm. The priority only
    decides which of the two gives way where they conflict (below).

    By phase (``moving``: the desired velocity of this period is inside the move, t < t_f):

    - during the move, h_d = 0: the arm's motion puts no coupling momentum into the appendage joint
      (Ĥ_fm φ̈_m = −(dĤ_fm/dt) φ̇_m only, second order in the rates, like ĉ_f);
    - after it, the law is eq. (18), :func:`simultaneous_control` with the configured null space
      (``phiddot_a``: the authority term, held by :meth:`Controller.held_authority`; eq. 16's D_c bounded by
      :func:`bandwidth_limited_gain`), from the first instant after t_f. Nenchev et al. pair the reactionless
      motion with a vibration-suppression phase that uses the redundancy once the motion is over; eq. (18) is
      this paper's suppression that keeps the end point. The reference rate of eq. (17) is the previous
      command (``rate_reference = "command"``), the last reactionless one at the hand-over, so the commanded
      rate is continuous there. Why not a coupling target after the move, h_d = h_ref + Δt (D_c φ̇_f − ĉ_f
      − D_q h_ref) with the end point first: the move ends where γ ≈ 0 (the paper's experiment: γ ≤ 0.041
      from t = 0), inside the fallback band below, so h_d is not realised and D_c has no effect (on the
      default experiment the residual tip RMS is the same at D_c = 0, 1 and 5, and grows to t = 10 s, fed by
      eq. 12's −J_gm⁺ J_gf φ̇_f on the lagged estimate); a smaller band (γ_0 = 0.001) realises it with rates
      of order 1/√γ and diverges. Eq. (18) with the authority term instead climbs γ off zero and bounds the
      loop's rate γ D_c / Ĥ_f (:func:`bandwidth_limited_gain`). It runs without :func:`authority_damper`: the
      damper guards a self-motion that is above γ_s; this move ends at γ ≈ 0, where ∇γ vanishes with γ (γ is the
      square of the normalised coupling along the null space), so the climb it asks for, (γ_s − γ)/τ, has no
      direction to take, and on the default experiment it doubled the residual tip vibration (0.22 against
      0.094 mm).

    The fallback. The constraint and the task conflict where Ĥ_fm lies in the row space of J_gm: eq. (18)'s
    algorithmic singularity, γ = |Ĥ_fm P|² / |Ĥ_fm|² → 0 (:func:`spacebot.dynamics.null_space_gamma`),
    where the exact null-space rate grows as 1/√γ. (Ĥ_fm P)⁺ is :func:`damped_pinv` with threshold and
    damping √γ_0 σ_max(Ĥ_fm), γ_0 = ``cfg.relaxation_gamma``: exact for γ ≥ γ_0; below it σ² + λ² =
    γ_0 σ_max² (σ = √γ |Ĥ_fm| for one joint), so the null-space rate falls as √γ towards the conflict
    instead of growing as 1/√γ, and is never above |h_d − Ĥ_fm J_gm⁺ r| / (√γ_0 σ_max(Ĥ_fm)). The end-point
    task is kept there, the coupling gives way: the end point is the mission, and nothing later
    returns a lost end point to its path (unless ``position_gain_per_s`` > 0), while a coupling error
    only excites the vibration that the damping phase then meets. (Putting the constraint first, with
    (J_gm P_f)⁺ damped, keeps h = h_d at every step but on the paper's experiment leaves the end point
    tens of centimetres off the goal, because this motion's reactionless path runs into the conflict
    before t_f.) For a chain model (several virtual joints) Ĥ_fm⁺ terms are least squares: the
    coupling cannot be held exactly with fewer free arm directions than appendage joints.
    """
    if not moving:  # the suppression phase: eq. (18)
        return simultaneous_control(dyn, phidot_m, phidot_f, xdot_des, dt, cfg, rows, phiddot_a)
    H_fm = dyn.H_hat_fm
    h_des = np.zeros(H_fm.shape[0])
    J_gm, J_gf = dyn.J_gm[rows], dyn.J_gf[rows]
    J_gm_pinv = damped_pinv(J_gm, cfg.singular_value_threshold, cfg.max_damping)
    P = null_space_projector(J_gm, J_gm_pinv)
    primary = J_gm_pinv @ (xdot_des - J_gf @ phidot_f)  # eq. (12) with the desired velocity
    A = H_fm @ P
    scale = math.sqrt(cfg.relaxation_gamma) * float(np.linalg.norm(H_fm, 2))
    return primary + P @ (damped_pinv(A, scale, scale) @ (h_des - H_fm @ primary))


class AuthorityTerm(NamedTuple):
    """What the authority null space holds between evaluations (``authority_update_steps``).

    Attributes:
        acceleration: φ̈_a of :func:`authority_acceleration` [rad/s²].
        gradient: the ∇γ it was computed from [1/rad], which :func:`authority_damper` reads.
    """

    acceleration: np.ndarray
    gradient: np.ndarray


class ControlInput(NamedTuple):
    """What the controller knows at a control instant: sensor readings and estimates (an immutable record).

    Attributes:
        base_attitude: roll, pitch, yaw of the base from the gyroscope [rad].
        phi_m, phidot_m: arm joint angles [rad] and rates [rad/s] from the encoders.
        phidot_f: virtual-joint rate used as feedback [rad/s] (estimated, eq. 19, or true).
        xdot_des: desired end-point velocity over the controlled rows (the paper: x, y) [m/s, rad/s].
        moving: the desired velocity of this period is inside the move (t_k + Δt < t_f): the phase of
            :func:`reactionless_control` (the other laws ignore it).
    """

    base_attitude: np.ndarray
    phi_m: np.ndarray
    phidot_m: np.ndarray
    phidot_f: np.ndarray
    xdot_des: np.ndarray
    moving: bool = True


class Controller:
    """Evaluates the model the way the on-board computer does, then applies one law.

    The model state is built from the sensors alone: base at the origin with the gyroscope's
    attitude, the encoders' φ_m, φ_f = 0 (eq. 20-21), and the base velocity from zero momentum
    (the robot starts at rest, and nothing external acts on it). The model is evaluated into the
    controller's own Pinocchio data.

    The controller keeps its last command: eq. (16)-(17) build on it with ``cfg.rate_reference =
    "command"`` (:meth:`reference_rate`). One controller runs one trial; :meth:`reset` forgets the command.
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
        self.model_robot = robot.locked() if cfg.kind in RIGID_MODEL_KINDS else robot
        self._data = self.model_robot.model.createData()
        self._gradient_data = self.model_robot.model.createData()
        self._q = self.model_robot.initial_configuration()
        self._v = np.zeros(self.model_robot.model.nv)
        r = self.model_robot  # its joints' indices, as slices where contiguous (views)
        self._arm_q, self._arm_v, self._app_v = index_slice(r.arm_q), index_slice(r.arm_v), index_slice(r.app_v)
        self.last_command: np.ndarray | None = None
        """The command of the previous :meth:`law` call, None before the first."""
        self._held_authority: AuthorityTerm | None = None  # φ̈_a and ∇γ, held for authority_update_steps periods
        self._authority_age = 0
        self.vibration_ms = 0.0  # the authority gate's running mean square of φ̇_f [rad²/s²]
        self._fk_data = self.model_robot.model.createData()  # end_point()'s own (the model's stays untouched)
        self._fk_q = self.model_robot.initial_configuration()

    def reset(self) -> None:
        """Forget the previous command and the held authority term (a new trial)."""
        self.last_command = None
        self._held_authority, self._authority_age = None, 0
        self.vibration_ms = 0.0

    def vibration_rms(self, phidot_f: np.ndarray) -> float:
        """The RMS of the model's estimated φ̇_f that :func:`authority_gate` reads [rad/s]: the running mean square
        m ← m + α (|φ̇_f|² − m), α = min(1, Δt / ``authority_gate_time_s``), updated with this period's φ̇_f."""
        alpha = min(1.0, self.dt / self.cfg.authority_gate_time_s)
        self.vibration_ms += alpha * (float(np.dot(phidot_f, phidot_f)) - self.vibration_ms)
        return math.sqrt(max(self.vibration_ms, 0.0))

    def reference_rate(self, phidot_m: np.ndarray) -> np.ndarray:
        """The φ̇_m of eq. (16)-(17): the previous command φ̇_m^d(k−1) with ``rate_reference = "command"``
        (the measured ``phidot_m`` at the first step), else the measured ``phidot_m``."""
        if self.cfg.rate_reference == "command" and self.last_command is not None:
            return self.last_command
        return phidot_m

    def model_state(self, inp: ControlInput) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) of the control model: eq. (20)-(21)'s φ_f = 0, the measured attitude and rates.

        The arrays are the controller's own, overwritten by the next call. The base stays at the
        origin; its velocity is set from zero momentum when the model is evaluated.
        """
        r, q, v = self.model_robot, self._q, self._v
        if len(inp.phi_m) != r.n_arm or len(inp.phidot_m) != r.n_arm or len(inp.phidot_f) < r.n_app:
            raise ValueError("model_state: the readings do not match the control model's joints")
        if r.root == "planar":  # the yaw as a unit complex number
            q[2], q[3] = math.cos(inp.base_attitude[2]), math.sin(inp.base_attitude[2])
        else:  # the quaternion (x, y, z, w) of R = R_z(yaw) R_y(pitch) R_x(roll)
            q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(np.asarray(inp.base_attitude, dtype=float))).coeffs()
        q[self._arm_q] = inp.phi_m
        v[self._arm_v] = inp.phidot_m
        v[self._app_v] = inp.phidot_f[: r.n_app]
        return q, v

    def end_point(self, base_position: np.ndarray, base_attitude: np.ndarray, phi_m: np.ndarray) -> np.ndarray:
        """x̂_e: the end point of the control model (φ_f = 0, eq. 20-21) with its base at ``base_position`` [m]
        and roll-pitch-yaw ``base_attitude`` [rad] (the motion capture's) and the arm at ``phi_m`` [rad] (the
        encoders'), world axes (3,) [m]: Pinocchio's forward kinematics into the controller's third data."""
        r, q = self.model_robot, self._fk_q
        if r.root == "planar":  # x, y and the yaw as a unit complex number
            q[0], q[1] = base_position[0], base_position[1]
            q[2], q[3] = math.cos(base_attitude[2]), math.sin(base_attitude[2])
        else:
            q[0:3] = base_position
            q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(np.asarray(base_attitude, dtype=float))).coeffs()
        q[self._arm_q] = phi_m
        pin.forwardKinematics(r.model, self._fk_data, q)
        return pin.updateFramePlacement(r.model, self._fk_data, r.end_point_frame_id).translation.copy()

    def dynamics(self, inp: ControlInput) -> CoupledDynamics:
        """Eq. (6)-(11) on the control model at the measured state, base velocity from zero momentum."""
        q, v = self.model_state(inp)
        return evaluate(self.model_robot, self._data, q, v, zero_momentum=True)

    def authority(self, dyn: CoupledDynamics, inp: ControlInput) -> AuthorityTerm:
        """φ̈_a of :func:`authority_acceleration` at the model state of ``inp``, and its ∇γ: γ of the exact
        projector from ``dyn`` (Ĥ and J_g do not depend on v), ∇γ by
        :func:`spacebot.dynamics.null_space_gamma_gradient` into the controller's second Pinocchio data
        (``dyn``'s stays untouched)."""
        q, _ = self.model_state(inp)
        J_gm = dyn.J_gm[self._rows]
        gamma = null_space_gamma(dyn.H_hat_fm, null_space_projector(J_gm))
        grad = null_space_gamma_gradient(self.model_robot, self._gradient_data, q, self.task_rows)
        return AuthorityTerm(authority_acceleration(gamma, grad, self.cfg), grad)

    def held_authority(self, dyn: CoupledDynamics, inp: ControlInput) -> AuthorityTerm:
        """:meth:`authority` at the first call and every ``authority_update_steps`` calls after it, the last
        value in between."""
        if self._held_authority is None or self._authority_age >= self.cfg.authority_update_steps:
            self._held_authority, self._authority_age = self.authority(dyn, inp), 0
        self._authority_age += 1
        return self._held_authority

    def command(self, inp: ControlInput) -> np.ndarray:
        """φ̇_m^d for the coming period, bounded by ``max_command_radps`` (NaN passes through: the loop stops)."""
        return self.law(self.dynamics(inp), inp)

    def law(self, dyn: CoupledDynamics, inp: ControlInput) -> np.ndarray:
        """The configured law (eq. 25, 17, 18 or :func:`reactionless_control`) on the model ``dyn``, clipped to ``max_command_radps``; the
        command is kept as :attr:`last_command` for the next call's reference rate."""
        cfg = self.cfg
        if cfg.kind in RIGID_MODEL_KINDS:  # "shaped": the shaping is in xdot_des (spacebot.sim.shaping)
            cmd = rigid_control(dyn, inp.xdot_des, cfg, self._rows)
        else:
            ref = self.reference_rate(inp.phidot_m)
            n_app = self.model_robot.n_app
            gate = (
                authority_gate(self.vibration_rms(inp.phidot_f[:n_app]), cfg) if cfg.null_space == "authority" else 0.0
            )
            if cfg.kind == "suppression":
                cmd = suppression_control(dyn, ref, inp.phidot_f, self.dt, cfg)
            elif cfg.kind == "reactionless":
                after = not inp.moving and cfg.null_space == "authority"  # eq. (18)'s authority term after t_f
                a = gate * self.held_authority(dyn, inp).acceleration if after else None  # no damper: see the law
                cmd = reactionless_control(
                    dyn, ref, inp.phidot_f, inp.xdot_des, inp.moving, self.dt, cfg, self._rows, a
                )
            else:
                a, grad = self.held_authority(dyn, inp) if cfg.null_space == "authority" else (None, None)
                if a is not None:
                    a = gate * a
                cmd = simultaneous_control(dyn, ref, inp.phidot_f, inp.xdot_des, self.dt, cfg, self._rows, a, grad)
        limit = cfg.max_command_radps
        cmd = np.minimum(np.maximum(cmd, -limit), limit)  # a clip (ndarray.clip's wrapper costs more)
        self.last_command = cmd
        return cmd
