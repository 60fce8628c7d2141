"""The authority null space: what ``controller.null_space = "authority"`` adds to eq. (18)'s null space.

γ (:func:`spacebot.dynamics.null_space_gamma`) is the share of eq. (16)'s coupling that survives eq. (18)'s
projection; where the self-motion brings γ to 0 (an algorithmic singularity) the suppression vanishes. Four
parts keep it working there, each one function:

- :func:`authority_acceleration` (weighted by :func:`authority_weight`): a null-space acceleration along ∇γ
  that climbs γ off zero;
- :func:`authority_gate`: that term acts only while there is vibration to suppress;
- :func:`authority_damper`: a null-space rate that keeps γ from falling faster than a velocity damper allows;
- :func:`bandwidth_limited_gain`: eq. (16)'s D_c bounded so that eq. (15)'s loop in the null space stays
  inside the estimator's band.

:func:`spacebot.control.null_space.simultaneous_control` puts them into eq. (18).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from spacebot.control.config import ControllerConfig

AUTHORITY_GRADIENT_FLOOR = 1e-12
"""Below this |∇γ| :func:`authority_acceleration` is zero (no direction to follow)."""


class AuthorityTerm(NamedTuple):
    """What the authority null space holds between evaluations (``authority_update_steps``).

    Attributes:
        acceleration: φ̈_a of :func:`authority_acceleration` [rad/s²].
        gradient: the ∇γ it was computed from [1/rad], which :func:`authority_damper` reads.
    """

    acceleration: np.ndarray
    gradient: np.ndarray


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
    estimated φ̇_f (:meth:`~spacebot.control.Controller.vibration_rms`), r_0 = ``cfg.authority_gate_radps``.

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
    self-motion's momentum can still carry the arm through γ = 0 before the push has turned it; the damper takes
    that momentum out at the rate level.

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


def bandwidth_limited_gain(H_hat_f: np.ndarray, gamma: float, cfg: ControllerConfig) -> float:
    """D_c of eq. (16) in the authority null space: min(D_c, 2π f_s λ_min(Ĥ_f) / γ), f_s =
    ``cfg.authority_bandwidth_hz``.

    Why. With eq. (16)'s φ̈_m^d projected by eq. (18)'s P, the reaction on the appendage is
    −Ĥ_fm P Ĥ_fm⁺ D_c φ̇_f, and for one joint Ĥ_fm P Ĥ_fm⁺ = |Ĥ_fm P|² / |Ĥ_fm|² = γ
    (:func:`spacebot.dynamics.null_space_gamma`): eq. (15) becomes Ĥ_f φ̈_f + γ D_c φ̇_f + K_f φ_f = 0. Where γ D_c
    is large against 2 √(K_f Ĥ_f) this is overdamped, and the loop's crossover is then its rate γ D_c / Ĥ_f, which
    can lie far above the mode. There the φ̇_f estimate of eq. (19) (a low-pass) and the servo's velocity loop add
    their lags to the loop's 90°, and the loop oscillates. Holding γ D_c / Ĥ_f ≤ 2π f_s keeps the crossover below
    the estimator's cutoff whatever γ and D_c; the damping γ D_c that remains, 2π f_s Ĥ_f, overdamps the mode
    where 2π f_s > 2 ω_f (ω_f = √(K_f / Ĥ_f)). For a chain λ_min(Ĥ_f) makes the bound conservative. γ = 0 or an
    infinite f_s: D_c unchanged.
    """
    limit = 2.0 * math.pi * cfg.authority_bandwidth_hz
    if not math.isfinite(limit) or gamma <= 0.0:
        return cfg.D_c
    H_f = float(H_hat_f[0, 0]) if H_hat_f.shape[0] == 1 else float(np.linalg.eigvalsh(H_hat_f)[0])
    return min(cfg.D_c, limit * H_f / gamma)
