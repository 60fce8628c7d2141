"""Eq. (18) with the null space a :class:`~spacebot.sim.config.ControllerConfig` chooses.

The paper's eq. (18) (:func:`spacebot.control.laws.simultaneous_control`) puts eq. (17) into the end-point
task's null space. The config can change that null-space term in two ways, composed here around the paper's
parts (:func:`~spacebot.control.laws.end_point_task`, :func:`~spacebot.control.laws.suppression_control`):

- ``relaxation``: the lower-priority relaxation of Sec. III.C, the term scaled by :func:`relaxation_factor`;
- ``null_space = "authority"``: eq. (16)'s D_c bounded, the authority term added to eq. (16)'s acceleration
  and the authority damper added to the command (:mod:`spacebot.control.authority`).

With neither, :func:`simultaneous_control` is the paper's law itself.
"""

from __future__ import annotations

import numpy as np

import spacebot.control.laws as laws
from spacebot.control.authority import authority_damper, bandwidth_limited_gain
from spacebot.control.config import ControllerConfig
from spacebot.control.laws import PAPER_ROWS, Rows, end_point_task, suppression_control
from spacebot.dynamics import CoupledDynamics, null_space_gamma


def relaxation_factor(gamma: float, cfg: ControllerConfig) -> float:
    """min(1, γ / ``cfg.relaxation_gamma``): the lower-priority relaxation of Sec. III.C (the paper's ref. [13]).

    Near an algorithmic singularity (γ → 0, :func:`spacebot.dynamics.null_space_gamma`) the lower-priority task
    fades out instead of pushing the arm through a null space that cannot reach the appendage; the end-point
    task is kept."""
    return min(1.0, gamma / cfg.relaxation_gamma)


def simultaneous_control(
    dyn: CoupledDynamics,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    xdot_des: np.ndarray,
    dt: float,
    cfg: ControllerConfig,
    rows: Rows = PAPER_ROWS,
    phiddot_a: np.ndarray | None = None,
    grad_gamma: np.ndarray | None = None,
) -> np.ndarray:
    """Eq. (18) with the null space ``cfg`` configures:

        φ̇_m^d = J_gm⁺ (ẋ_e^d − J_gf φ̇_f) + s P (φ̇_m + Δt (φ̈_m^d + φ̈_a)) + δ,   P = I − J_gm⁺ J_gm,

    φ̈_m^d of eq. (16) with D_c = :func:`~spacebot.control.authority.bandwidth_limited_gain` (``null_space =
    "authority"``, γ of this P), s = :func:`relaxation_factor` (``cfg.relaxation``), ``phiddot_a`` the authority
    term (:func:`~spacebot.control.authority.authority_acceleration`) and δ =
    :func:`~spacebot.control.authority.authority_damper` from ``grad_gamma``, the ∇γ the term was computed from.
    Each part left out is s = 1, φ̈_a = 0, δ = 0, D_c = ``cfg.D_c``; with all of them left out (the paper's null
    space, no relaxation) this is :func:`spacebot.control.laws.simultaneous_control`. ``phidot_m`` is eq. (17)'s
    reference rate.
    """
    if cfg.null_space == "paper" and not cfg.relaxation and phiddot_a is None and grad_gamma is None:
        return laws.simultaneous_control(dyn, phidot_m, phidot_f, xdot_des, dt, cfg, rows)
    task = end_point_task(dyn, phidot_f, xdot_des, cfg, rows)  # eq. (12)'s two parts
    gamma = null_space_gamma(dyn.H_hat_fm, task.projector)
    D_c = bandwidth_limited_gain(dyn.H_hat_f, gamma, cfg) if cfg.null_space == "authority" else cfg.D_c
    zeta = suppression_control(dyn, phidot_m, phidot_f, dt, cfg, D_c)  # eq. (17)
    if phiddot_a is not None:
        zeta = zeta + dt * phiddot_a
    secondary = task.projector @ zeta
    if cfg.relaxation:
        secondary *= relaxation_factor(gamma, cfg)
    cmd = task.rate + secondary
    if grad_gamma is not None:
        cmd += authority_damper(cmd, gamma, grad_gamma, task.projector, cfg)
    return cmd
