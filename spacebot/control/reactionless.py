"""Reaction null-space control (Nenchev et al., the paper's ref. [6]): a baseline on the flexible model of eq. (6)-(11).

During the move the arm's rates keep the coupling momentum into the appendage joint at zero, in the
end-point task's null space; after it, eq. (18) with the configured null space
(:func:`spacebot.control.null_space.simultaneous_control`).
"""

from __future__ import annotations

import math

import numpy as np

from spacebot.control.config import ControllerConfig
from spacebot.control.laws import PAPER_ROWS, Rows, end_point_task
from spacebot.control.null_space import simultaneous_control
from spacebot.control.pinv import damped_pinv
from spacebot.dynamics import CoupledDynamics


def reactionless_control(
    dyn: CoupledDynamics,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    xdot_des: np.ndarray,
    moving: bool,
    dt: float,
    cfg: ControllerConfig,
    rows: Rows = PAPER_ROWS,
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
    - after it, the law is eq. (18), :func:`spacebot.control.null_space.simultaneous_control` with the
      configured null space (``phiddot_a``: the authority term, held by
      :meth:`~spacebot.control.Controller.held_authority`; eq. 16's D_c bounded by
      :func:`~spacebot.control.authority.bandwidth_limited_gain`), from the first instant after t_f. Nenchev et
      al. pair the reactionless motion with a vibration-suppression phase that uses the redundancy once the
      motion is over; eq. (18) is this paper's suppression that keeps the end point. The reference rate of
      eq. (17) is the previous command (``rate_reference = "command"``), the last reactionless one at the
      hand-over, so the commanded rate is continuous there. Why not a coupling target after the move, h_d =
      h_ref + Δt (D_c φ̇_f − ĉ_f − D_q h_ref) with the end point first: the move can end where γ ≈ 0, inside
      the fallback band below, so h_d is not realised and D_c has no effect, while a smaller band realises it
      with rates of order 1/√γ. Eq. (18) with the authority term instead climbs γ off zero and bounds the
      loop's rate γ D_c / Ĥ_f. It runs without :func:`~spacebot.control.authority.authority_damper`: the
      damper guards a self-motion that is above γ_s; where the move ends at γ ≈ 0, ∇γ vanishes with γ (γ is
      the square of the normalised coupling along the null space), so the climb it asks for, (γ_s − γ)/τ, has
      no direction to take.

    The fallback. The constraint and the task conflict where Ĥ_fm lies in the row space of J_gm: eq. (18)'s
    algorithmic singularity, γ = |Ĥ_fm P|² / |Ĥ_fm|² → 0 (:func:`spacebot.dynamics.null_space_gamma`),
    where the exact null-space rate grows as 1/√γ. (Ĥ_fm P)⁺ is :func:`~spacebot.control.pinv.damped_pinv`
    with threshold and damping √γ_0 σ_max(Ĥ_fm), γ_0 = ``cfg.relaxation_gamma``: exact for γ ≥ γ_0; below it
    σ² + λ² = γ_0 σ_max² (σ = √γ |Ĥ_fm| for one joint), so the null-space rate falls as √γ towards the
    conflict instead of growing as 1/√γ, and is never above |h_d − Ĥ_fm J_gm⁺ r| / (√γ_0 σ_max(Ĥ_fm)). The
    end-point task is kept there, the coupling gives way: the end point is the mission, and nothing later
    returns a lost end point to its path (unless ``position_gain_per_s`` > 0), while a coupling error
    only excites the vibration that the damping phase then meets. (Putting the constraint first, with
    (J_gm P_f)⁺ damped, keeps h = h_d at every step but gives up the end point wherever the move's
    reactionless path runs into the conflict before t_f.) For a chain model (several virtual joints) Ĥ_fm⁺
    terms are least squares: the coupling cannot be held exactly with fewer free arm directions than
    appendage joints.
    """
    if not moving:  # the suppression phase: eq. (18)
        return simultaneous_control(dyn, phidot_m, phidot_f, xdot_des, dt, cfg, rows, phiddot_a)
    H_fm = dyn.H_hat_fm
    h_des = np.zeros(H_fm.shape[0])
    task = end_point_task(dyn, phidot_f, xdot_des, cfg, rows)  # eq. (12) with the desired velocity
    P = task.projector
    scale = math.sqrt(cfg.relaxation_gamma) * float(np.linalg.norm(H_fm, 2))
    return task.rate + P @ (damped_pinv(H_fm @ P, scale, scale) @ (h_des - H_fm @ task.rate))
