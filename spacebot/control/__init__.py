"""The control laws of Sec. III and IV.C, their extensions, and the controller that feeds them.

All laws return the commanded manipulator joint rates φ̇_m^d for one control period Δt, over the task rows
of the 6-D end-point velocity. One idea per module:

- :mod:`spacebot.control.laws`: the paper's laws as it writes them, eq. (12) :func:`end_point_task`,
  eq. (16) :func:`suppression_acceleration`, eq. (17) :func:`suppression_control`, eq. (18)
  ``laws.simultaneous_control``, eq. (25) :func:`rigid_control`;
- :mod:`spacebot.control.null_space`: eq. (18) with the null space the config chooses,
  :func:`simultaneous_control` (the paper's, the lower-priority relaxation, the authority null space);
  with neither extension it is the paper's eq. (18) itself;
- :mod:`spacebot.control.authority`: the authority null space's parts, :func:`authority_acceleration`,
  :func:`authority_gate`, :func:`authority_damper`, :func:`bandwidth_limited_gain`;
- :mod:`spacebot.control.end_point_feedback`: end-point position feedback on any law, :func:`position_feedback`;
- :mod:`spacebot.control.reactionless`: reaction null-space control (ref. [6]), :func:`reactionless_control`;
- :mod:`spacebot.control.pinv`: the pseudo-inverses, :func:`damped_pinv` (J_gm⁺), :func:`suppression_pinv`
  (Ĥ_fm⁺), :func:`row_pinv`, :func:`svd`;
- :mod:`spacebot.control.controller`: :class:`Controller`, the model evaluated from the sensors and the
  configured law, what the loops call each period.
"""

from spacebot.control.authority import (
    AUTHORITY_GRADIENT_FLOOR,
    AuthorityTerm,
    authority_acceleration,
    authority_damper,
    authority_gate,
    authority_weight,
    bandwidth_limited_gain,
)
from spacebot.control.controller import RIGID_MODEL_KINDS, ControlInput, Controller
from spacebot.control.end_point_feedback import position_feedback
from spacebot.control.laws import (
    EndPointTask,
    Rows,
    end_point_task,
    rigid_control,
    suppression_acceleration,
    suppression_control,
    task_index,
)
from spacebot.control.null_space import relaxation_factor, simultaneous_control
from spacebot.control.pinv import (
    CHAIN_DAMPING_FRACTION,
    ROW_PINV_EPS,
    damped_pinv,
    row_pinv,
    suppression_pinv,
    svd,
    variable_damping,
)
from spacebot.control.reactionless import reactionless_control

__all__ = [
    "AUTHORITY_GRADIENT_FLOOR",
    "CHAIN_DAMPING_FRACTION",
    "RIGID_MODEL_KINDS",
    "ROW_PINV_EPS",
    "AuthorityTerm",
    "ControlInput",
    "Controller",
    "EndPointTask",
    "Rows",
    "authority_acceleration",
    "authority_damper",
    "authority_gate",
    "authority_weight",
    "bandwidth_limited_gain",
    "damped_pinv",
    "end_point_task",
    "position_feedback",
    "reactionless_control",
    "relaxation_factor",
    "rigid_control",
    "row_pinv",
    "simultaneous_control",
    "suppression_acceleration",
    "suppression_control",
    "suppression_pinv",
    "svd",
    "task_index",
    "variable_damping",
]
