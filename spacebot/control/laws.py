"""The paper's control laws (Sec. III, IV.C), one function per equation, as the paper writes them.

All laws return the commanded manipulator joint rates φ̇_m^d for one control period Δt. The end-point
task is the rows ``rows`` of the 6-D end-point velocity (linear, then angular, world axes): x_e, y_e in
the paper's experiment (:func:`task_index`).

- eq. (12): :func:`end_point_task`, the task's rate J_gm⁺ (ẋ_e^d − J_gf φ̇_f) and the null-space projector;
- eq. (16): :func:`suppression_acceleration`; eq. (17): :func:`suppression_control`;
- eq. (18): :func:`simultaneous_control`, eq. (12) with eq. (17) in its null space;
- eq. (25): :func:`rigid_control`, the fully rigid model's baseline.

The extensions of eq. (18)'s null space live beside these (:mod:`spacebot.control.null_space`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from spacebot.control.config import ControllerConfig
from spacebot.control.pinv import damped_pinv, suppression_pinv
from spacebot.dynamics import POSITION_ROWS, CoupledDynamics, null_space_projector
from spacebot.errors import ParameterError

Rows = slice | list[int]
"""Task rows of the 6-D end-point velocity, as an index."""


def task_index(task_rows: tuple[int, ...] | list[int]) -> Rows:
    """The task rows of the 6-D end-point velocity, as a slice where they are contiguous (a view, no copy)."""
    rows = [int(r) for r in task_rows]
    if not rows or sorted(set(rows)) != rows or rows[0] < 0 or rows[-1] > 5:
        raise ParameterError(f"task rows must be distinct increasing indices in 0..5, got {tuple(task_rows)}")
    return slice(rows[0], rows[-1] + 1) if rows == list(range(rows[0], rows[-1] + 1)) else rows


PAPER_ROWS: Rows = task_index(POSITION_ROWS)
"""The paper's task rows (x_e, y_e), the default of every law."""


class EndPointTask(NamedTuple):
    """Eq. (12) with the desired end-point velocity, in its two parts.

    Attributes:
        rate: J_gm⁺ (ẋ_e^d − J_gf φ̇_f), the arm rates of the end-point task [rad/s].
        projector: I − J_gm⁺ J_gm, which maps any ζ into the task's null space.
    """

    rate: np.ndarray
    projector: np.ndarray


def end_point_task(
    dyn: CoupledDynamics, phidot_f: np.ndarray, xdot_des: np.ndarray, cfg: ControllerConfig, rows: Rows = PAPER_ROWS
) -> EndPointTask:
    """Eq. (12): φ̇_m = J_gm⁺ (ẋ_e^d − J_gf φ̇_f) + (I − J_gm⁺ J_gm) ζ, its two parts for the task ``rows``.

    J_gm⁺ is :func:`~spacebot.control.pinv.damped_pinv` (the exact pseudo-inverse away from the task's
    kinematic singularities), with ``cfg``'s threshold and damping."""
    J_gm, J_gf = dyn.J_gm[rows], dyn.J_gf[rows]
    J_gm_pinv = damped_pinv(J_gm, cfg.singular_value_threshold, cfg.max_damping)
    return EndPointTask(J_gm_pinv @ (xdot_des - J_gf @ phidot_f), null_space_projector(J_gm, J_gm_pinv))


def suppression_acceleration(
    dyn: CoupledDynamics,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    cfg: ControllerConfig,
    D_c: float | None = None,
) -> np.ndarray:
    """Eq. (16): φ̈_m^d = Ĥ_fm⁺ (D_c φ̇_f − ĉ_f) − D_q φ̇_m.

    ``phidot_m`` is the reference rate of ``cfg.rate_reference``
    (:meth:`~spacebot.control.Controller.reference_rate`): the previous command or the measured rate.
    ``D_c``: the gain to use (default ``cfg.D_c``). Ĥ_fm⁺ is :func:`~spacebot.control.pinv.suppression_pinv`.
    """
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

    ``phidot_m`` is the reference rate (:meth:`~spacebot.control.Controller.reference_rate`): with
    ``rate_reference = "command"`` the previous command, φ̇_m^d(k−1) + Δt φ̈_m^d; with ``"measured"`` the
    paper's literal form. ``D_c``: eq. (16)'s gain (default ``cfg.D_c``)."""
    return phidot_m + dt * suppression_acceleration(dyn, phidot_m, phidot_f, cfg, D_c)


def simultaneous_control(
    dyn: CoupledDynamics,
    phidot_m: np.ndarray,
    phidot_f: np.ndarray,
    xdot_des: np.ndarray,
    dt: float,
    cfg: ControllerConfig,
    rows: Rows = PAPER_ROWS,
) -> np.ndarray:
    """Eq. (18): the end-point task first (eq. 12), vibration suppression (eq. 17) in its null space.

    φ̇_m^d = J_gm⁺ (ẋ_e^d − J_gf φ̇_f) + (I − J_gm⁺ J_gm) (φ̇_m + Δt φ̈_m^d),  φ̈_m^d of eq. (16).

    ``phidot_m`` is eq. (17)'s reference rate; the model ``dyn`` was evaluated at the measured rates.
    """
    task = end_point_task(dyn, phidot_f, xdot_des, cfg, rows)
    return task.rate + task.projector @ suppression_control(dyn, phidot_m, phidot_f, dt, cfg)


def rigid_control(
    dyn_rigid: CoupledDynamics, xdot_des: np.ndarray, cfg: ControllerConfig, rows: Rows = PAPER_ROWS
) -> np.ndarray:
    """Eq. (25): φ̇_m^d = J_g⁺ ẋ_e^d of the appendage-locked (fully rigid) model, over the task ``rows``."""
    return damped_pinv(dyn_rigid.J_gm[rows], cfg.singular_value_threshold, cfg.max_damping) @ xdot_des
