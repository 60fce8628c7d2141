"""End-point position feedback (``controller.position_gain_per_s``): the task velocity any law is given.

The paper's laws take the desired end-point velocity alone (eq. 22-24), so nothing returns an end point that
has left its path. With feedback the law is given ẋ_e^d + K_p (x_e^d − x̂_e) instead, x̂_e the control model's
end point (:meth:`spacebot.control.Controller.end_point`); the loop applies it before the law.
"""

from __future__ import annotations

import numpy as np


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
