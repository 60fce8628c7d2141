"""
The compiled 500 Hz loop of spacebot (see spacebot.sim.engine); Pinocchio header-only.
"""

from collections.abc import Sequence
import enum
import types
from typing import Annotated

import numpy
from numpy.typing import NDArray


SOURCE_HASH: str = ...

PINOCCHIO_VERSION: str = ...

EIGEN_VERSION: str = ...

PHASES: list = ...

LOG_FIELDS: list = ...

def log_widths(nq: int, nv: int, n_arm: int, n_app: int, n_ft: int, n_tip: int) -> list[tuple[str, int]]:
    """(name, width) of each logged array, in order."""

class JointType(enum.Enum):
    """The Pinocchio joints the compiled loop builds, by their shortname."""

    JointModelFreeFlyer = 0

    JointModelPlanar = 1

    JointModelRX = 2

    JointModelRY = 3

    JointModelRZ = 4

    JointModelRevoluteUnaligned = 5

class RootJoint(enum.Enum):
    """spacebot.sim.config.RootJoint: the model's root joint."""

    free_flyer = 0

    planar = 1

class ServoKind(enum.Enum):
    """spacebot.sim.config.ServoModel: the servo of the arm joints."""

    ideal = 0

    lag = 1

    velocity_loop = 2

class LawKind(enum.Enum):
    """
    spacebot.sim.config.ControllerKind's laws: eq. (25), (17), (18), ref. [6] (shaped: the rigid law).
    """

    rigid = 0

    suppression = 1

    simultaneous = 2

    reactionless = 3

class NullSpace(enum.Enum):
    """spacebot.sim.config.NullSpace: eq. (18)'s null-space term."""

    paper = 0

    authority = 1

class Feedback(enum.Enum):
    """spacebot.sim.config.Feedback: the phidot_f the law is fed."""

    estimated = 0

    true = 1

class RateReference(enum.Enum):
    """spacebot.sim.config.RateReference: the rate eq. (16)-(17) build on."""

    command = 0

    measured = 1

class EstimatorKind(enum.Enum):
    """
    spacebot.sim.config.EstimatorKind: eq. (19) or the model-based observer.
    """

    eq19 = 0

    observer = 1

class TipKind(enum.Enum):
    """spacebot.sim.log.TipKind: what the logged tip deflection is."""

    joint_sine = 0

    chain = 1

    panels = 2

class ModelSpec:
    """A robot's Pinocchio model, joint by joint."""

    def __init__(self, **kwargs) -> None:
        """
        Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.
        """

    FIELDS: list = ...

    @property
    def joint_type(self) -> list[JointType]:
        """the type of each joint after the universe"""

    @joint_type.setter
    def joint_type(self, arg: Sequence[JointType], /) -> None: ...

    @property
    def joint_parent(self) -> list[int]:
        """the parent joint of each joint"""

    @joint_parent.setter
    def joint_parent(self, arg: Sequence[int], /) -> None: ...

    @property
    def joint_placement(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        njoints x 12: the placement in the parent, rotation row by row then translation
        """

    @joint_placement.setter
    def joint_placement(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def joint_axis(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """njoints x 3: the axis of a JointModelRevoluteUnaligned (else zero)"""

    @joint_axis.setter
    def joint_axis(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def inertia(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        njoints x 13: mass [kg], lever [m], rotational inertia at the centre of mass row by row
        """

    @inertia.setter
    def inertia(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def armature(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """the model's armature, nv"""

    @armature.setter
    def armature(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def frame_parent(self) -> int:
        """the joint of the end-point frame"""

    @frame_parent.setter
    def frame_parent(self, arg: int, /) -> None: ...

    @property
    def frame_placement(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        12: the end-point frame in its joint, rotation row by row then translation
        """

    @frame_placement.setter
    def frame_placement(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

class ServoSpec:
    """spacebot.sim.config.ServoConfig."""

    def __init__(self, **kwargs) -> None:
        """
        Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.
        """

    FIELDS: list = ...

    @property
    def kind(self) -> ServoKind:
        """
        ideal, the first-order lag, or the PI velocity loop (torque-driven arm joints)
        """

    @kind.setter
    def kind(self, arg: ServoKind, /) -> None: ...

    @property
    def time_constant_s(self) -> float:
        """the lag servo's time constant [s]"""

    @time_constant_s.setter
    def time_constant_s(self, arg: float, /) -> None: ...

    @property
    def rate_limit_radps(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """bound on the commanded rate of each arm joint [rad/s] (inf: none)"""

    @rate_limit_radps.setter
    def rate_limit_radps(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def torque_limit_nm(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """bound on the torque of each arm joint [N m] (inf: none)"""

    @torque_limit_nm.setter
    def torque_limit_nm(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def k_p(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """the velocity loop's proportional gain per arm joint [N m s/rad]"""

    @k_p.setter
    def k_p(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def k_i(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """the velocity loop's integral gain per arm joint [N m/rad]"""

    @k_i.setter
    def k_i(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

class PlantSpec:
    """spacebot.sim.plant.Plant's robot and servo."""

    def __init__(self, **kwargs) -> None:
        """
        Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.
        """

    FIELDS: list = ...

    @property
    def model(self) -> ModelSpec:
        """the plant's model"""

    @model.setter
    def model(self, arg: ModelSpec, /) -> None: ...

    @property
    def q0(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """the initial configuration, nq"""

    @q0.setter
    def q0(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def v0(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """the initial velocity, nv"""

    @v0.setter
    def v0(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def arm_q(self) -> list[int]:
        """the arm joints' indices in q"""

    @arm_q.setter
    def arm_q(self, arg: Sequence[int], /) -> None: ...

    @property
    def arm_v(self) -> list[int]:
        """the arm joints' indices in v"""

    @arm_v.setter
    def arm_v(self, arg: Sequence[int], /) -> None: ...

    @property
    def app_q(self) -> list[int]:
        """the appendage joints' indices in q"""

    @app_q.setter
    def app_q(self, arg: Sequence[int], /) -> None: ...

    @property
    def app_v(self) -> list[int]:
        """the appendage joints' indices in v"""

    @app_v.setter
    def app_v(self, arg: Sequence[int], /) -> None: ...

    @property
    def stiffness(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """K of eq. (5) over the appendage joints, n_app x n_app [N m/rad]"""

    @stiffness.setter
    def stiffness(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def damping(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """D of eq. (5) over the appendage joints, n_app x n_app [N m s/rad]"""

    @damping.setter
    def damping(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def n_base(self) -> int:
        """the base's velocity dimension (6 free-flyer, 3 planar)"""

    @n_base.setter
    def n_base(self, arg: int, /) -> None: ...

    @property
    def substeps(self) -> int:
        """RK4 steps per control period"""

    @substeps.setter
    def substeps(self, arg: int, /) -> None: ...

    @property
    def flow_step(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        exp(L h) of the chain's linear part L on (phi_f, phidot_f), 2 n_app square (plant.LinearFlow)
        """

    @flow_step.setter
    def flow_step(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def flow_half_step(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """exp(L h / 2), 2 n_app square"""

    @flow_half_step.setter
    def flow_half_step(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def flow_gain(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """M_c^-1 [K D], n_app x 2 n_app: minus L's acceleration rows"""

    @flow_gain.setter
    def flow_gain(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def servo(self) -> ServoSpec:
        """the servo"""

    @servo.setter
    def servo(self, arg: ServoSpec, /) -> None: ...

    @property
    def base_force_n(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """3: the constant force on the base, world axes [N] (air-bearing drift)"""

    @base_force_n.setter
    def base_force_n(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def base_torque_nm(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """3: the constant torque on the base, world axes [N m]"""

    @base_torque_nm.setter
    def base_torque_nm(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

class LawSpec:
    """The law, its gains and the constants of spacebot.control."""

    def __init__(self, **kwargs) -> None:
        """
        Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.
        """

    FIELDS: list = ...

    @property
    def kind(self) -> LawKind:
        """
        rigid (eq. 25), suppression (eq. 17), simultaneous (eq. 18) or reactionless (ref. [6])
        """

    @kind.setter
    def kind(self, arg: LawKind, /) -> None: ...

    @property
    def D_c(self) -> float:
        """vibration-suppression gain D_c of eq. (14) [N m s/rad]"""

    @D_c.setter
    def D_c(self, arg: float, /) -> None: ...

    @property
    def D_q(self) -> float:
        """manipulator joint damping D_q of eq. (16) [1/s]"""

    @D_q.setter
    def D_q(self, arg: float, /) -> None: ...

    @property
    def singular_value_threshold(self) -> float:
        """sigma_min below which the damped pseudo-inverse damps [m/rad]"""

    @singular_value_threshold.setter
    def singular_value_threshold(self, arg: float, /) -> None: ...

    @property
    def max_damping(self) -> float:
        """the largest damping factor lambda, at sigma_min = 0 [m/rad]"""

    @max_damping.setter
    def max_damping(self, arg: float, /) -> None: ...

    @property
    def relaxation(self) -> bool:
        """lower-priority relaxation of eq. (18)'s null-space term"""

    @relaxation.setter
    def relaxation(self, arg: bool, /) -> None: ...

    @property
    def relaxation_gamma(self) -> float:
        """the null-space authority gamma below which relaxation scales the term"""

    @relaxation_gamma.setter
    def relaxation_gamma(self, arg: float, /) -> None: ...

    @property
    def max_command_radps(self) -> float:
        """bound on every commanded joint rate [rad/s]"""

    @max_command_radps.setter
    def max_command_radps(self, arg: float, /) -> None: ...

    @property
    def null_space(self) -> NullSpace:
        """eq. (18)'s null space: the paper's, or with the authority term"""

    @null_space.setter
    def null_space(self, arg: NullSpace, /) -> None: ...

    @property
    def authority_gain_radps2(self) -> float:
        """k_a: the authority term's acceleration at gamma = 0 [rad/s^2]"""

    @authority_gain_radps2.setter
    def authority_gain_radps2(self, arg: float, /) -> None: ...

    @property
    def authority_gamma(self) -> float:
        """gamma_0: the authority gamma above which the authority term is off"""

    @authority_gamma.setter
    def authority_gamma(self, arg: float, /) -> None: ...

    @property
    def authority_gradient_floor(self) -> float:
        """
        spacebot.control.AUTHORITY_GRADIENT_FLOOR: |grad gamma| below it, no term
        """

    @authority_gradient_floor.setter
    def authority_gradient_floor(self, arg: float, /) -> None: ...

    @property
    def authority_update_steps(self) -> int:
        """control periods the authority term is held between evaluations"""

    @authority_update_steps.setter
    def authority_update_steps(self, arg: int, /) -> None: ...

    @property
    def authority_gamma_floor(self) -> float:
        """
        gamma_s: the authority damper keeps gamma above it where gamma < gamma_0
        """

    @authority_gamma_floor.setter
    def authority_gamma_floor(self, arg: float, /) -> None: ...

    @property
    def authority_damper_time_s(self) -> float:
        """tau: the authority damper's time constant of approach to gamma_s [s]"""

    @authority_damper_time_s.setter
    def authority_damper_time_s(self, arg: float, /) -> None: ...

    @property
    def authority_damper_max_radps(self) -> float:
        """bound on the authority damper's null-space rate [rad/s] (0: none)"""

    @authority_damper_max_radps.setter
    def authority_damper_max_radps(self, arg: float, /) -> None: ...

    @property
    def authority_gate_radps(self) -> float:
        """
        r_0: the authority term is off below this RMS of phidot_f, full at 2 r_0 [rad/s]
        """

    @authority_gate_radps.setter
    def authority_gate_radps(self, arg: float, /) -> None: ...

    @property
    def authority_gate_time_s(self) -> float:
        """the time constant of the gate's running mean square of phidot_f [s]"""

    @authority_gate_time_s.setter
    def authority_gate_time_s(self, arg: float, /) -> None: ...

    @property
    def authority_bandwidth_hz(self) -> float:
        """
        f_s: the bound on gamma D_c / H_hat_f in the authority null space [Hz] (inf)
        """

    @authority_bandwidth_hz.setter
    def authority_bandwidth_hz(self, arg: float, /) -> None: ...

    @property
    def gamma_gradient_step(self) -> float:
        """
        spacebot.dynamics.GAMMA_GRADIENT_STEP: the central differences' step [rad]
        """

    @gamma_gradient_step.setter
    def gamma_gradient_step(self, arg: float, /) -> None: ...

    @property
    def row_pinv_eps(self) -> float:
        """spacebot.control.ROW_PINV_EPS: the regulariser of row_pinv"""

    @row_pinv_eps.setter
    def row_pinv_eps(self, arg: float, /) -> None: ...

    @property
    def chain_damping_fraction(self) -> float:
        """spacebot.control.CHAIN_DAMPING_FRACTION: suppression_pinv's damping"""

    @chain_damping_fraction.setter
    def chain_damping_fraction(self, arg: float, /) -> None: ...

class ControlSpec:
    """spacebot.control.Controller: its model and law."""

    def __init__(self, **kwargs) -> None:
        """
        Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.
        """

    FIELDS: list = ...

    @property
    def model(self) -> ModelSpec:
        """the controller's model (locked appendage for the rigid law)"""

    @model.setter
    def model(self, arg: ModelSpec, /) -> None: ...

    @property
    def q0(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        the model's configuration before the readings are written in (eq. 20-21), nq
        """

    @q0.setter
    def q0(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def arm_q(self) -> list[int]:
        """the arm joints' indices in the model's q"""

    @arm_q.setter
    def arm_q(self, arg: Sequence[int], /) -> None: ...

    @property
    def arm_v(self) -> list[int]:
        """the arm joints' indices in the model's v"""

    @arm_v.setter
    def arm_v(self, arg: Sequence[int], /) -> None: ...

    @property
    def app_v(self) -> list[int]:
        """
        the appendage joints' indices in the model's v (none for the rigid model)
        """

    @app_v.setter
    def app_v(self, arg: Sequence[int], /) -> None: ...

    @property
    def root(self) -> RootJoint:
        """the model's root joint"""

    @root.setter
    def root(self, arg: RootJoint, /) -> None: ...

    @property
    def n_base(self) -> int:
        """the base's velocity dimension"""

    @n_base.setter
    def n_base(self, arg: int, /) -> None: ...

    @property
    def task_rows(self) -> list[int]:
        """the rows of the 6-D end-point velocity the task controls"""

    @task_rows.setter
    def task_rows(self, arg: Sequence[int], /) -> None: ...

    @property
    def feedback(self) -> Feedback:
        """feed back the estimate of phidot_f, or the plant's true phidot_f"""

    @feedback.setter
    def feedback(self, arg: Feedback, /) -> None: ...

    @property
    def feedback_joints(self) -> list[int]:
        """
        per model appendage joint: the plant's phi_f index whose estimate it is fed
        """

    @feedback_joints.setter
    def feedback_joints(self, arg: Sequence[int], /) -> None: ...

    @property
    def true_feedback(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        the model's phidot_f from the plant's true phidot_f, n_model_app x n_app
        """

    @true_feedback.setter
    def true_feedback(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def rate_reference(self) -> RateReference:
        """eq. (16)-(17) build on the previous command or the measured rate"""

    @rate_reference.setter
    def rate_reference(self, arg: RateReference, /) -> None: ...

    @property
    def law(self) -> LawSpec:
        """the law and its gains"""

    @law.setter
    def law(self, arg: LawSpec, /) -> None: ...

    @property
    def position_gain_per_s(self) -> float:
        """
        K_p: the law is given xdot_des + K_p (x_des - x_hat) on the linear rows [1/s]
        """

    @position_gain_per_s.setter
    def position_gain_per_s(self, arg: float, /) -> None: ...

class EstimatorSpec:
    """spacebot.estimator.AppendageEstimator."""

    def __init__(self, **kwargs) -> None:
        """
        Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.
        """

    FIELDS: list = ...

    @property
    def measured(self) -> list[int]:
        """indices into phi_f of the joints the F/T sensors read"""

    @measured.setter
    def measured(self, arg: Sequence[int], /) -> None: ...

    @property
    def stiffness_nm_per_rad(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """K_f of each measured joint, the believed one [N m/rad]"""

    @stiffness_nm_per_rad.setter
    def stiffness_nm_per_rad(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def control_period_s(self) -> float:
        """the sample period of the difference [s]"""

    @control_period_s.setter
    def control_period_s(self, arg: float, /) -> None: ...

    @property
    def order(self) -> int:
        """the low-pass order (1 or 2)"""

    @order.setter
    def order(self, arg: int, /) -> None: ...

    @property
    def b(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """the low-pass numerator, order + 1"""

    @b.setter
    def b(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def a(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """the low-pass denominator with its leading 1, order + 1"""

    @a.setter
    def a(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

class ChannelSpec:
    """One sensor channel and its drawn noise."""

    def __init__(self, **kwargs) -> None:
        """
        Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.
        """

    FIELDS: list = ...

    @property
    def offset(self) -> float:
        """the constant offset added to each read"""

    @offset.setter
    def offset(self, arg: float, /) -> None: ...

    @property
    def quantum(self) -> float:
        """the quantisation step (0: none)"""

    @quantum.setter
    def quantum(self, arg: float, /) -> None: ...

    @property
    def noisy(self) -> bool:
        """std > 0: the drawn noise is added"""

    @noisy.setter
    def noisy(self, arg: bool, /) -> None: ...

    @property
    def noise(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """n_rows x width: the drawn noise of each read, already scaled by std"""

    @noise.setter
    def noise(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def drifts(self) -> bool:
        """drift_per_sqrt_s > 0: the offset walks"""

    @drifts.setter
    def drifts(self, arg: bool, /) -> None: ...

    @property
    def drift(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        n_rows x width: the walk's increment at each read, already scaled by drift_per_sqrt_s sqrt(dt)
        """

    @drift.setter
    def drift(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

class SensorSpec:
    """spacebot.sim.sensors.SensorSuite's channels."""

    def __init__(self, **kwargs) -> None:
        """
        Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.
        """

    FIELDS: list = ...

    @property
    def encoder_angle(self) -> ChannelSpec:
        """phi_m [rad]"""

    @encoder_angle.setter
    def encoder_angle(self, arg: ChannelSpec, /) -> None: ...

    @property
    def encoder_rate(self) -> ChannelSpec:
        """phidot_m [rad/s]"""

    @encoder_rate.setter
    def encoder_rate(self, arg: ChannelSpec, /) -> None: ...

    @property
    def gyro_angle(self) -> ChannelSpec:
        """the base's roll, pitch, yaw [rad]"""

    @gyro_angle.setter
    def gyro_angle(self, arg: ChannelSpec, /) -> None: ...

    @property
    def gyro_rate(self) -> ChannelSpec:
        """the base's angular rate [rad/s] (drawn, not used by the loop)"""

    @gyro_rate.setter
    def gyro_rate(self, arg: ChannelSpec, /) -> None: ...

    @property
    def ft_torque(self) -> ChannelSpec:
        """tau_ft of each measured joint [N m]"""

    @ft_torque.setter
    def ft_torque(self, arg: ChannelSpec, /) -> None: ...

    @property
    def encoder_rate_window(self) -> int:
        """
        N: phidot_m differenced from the angle readings over N periods (0: its own channel)
        """

    @encoder_rate_window.setter
    def encoder_rate_window(self, arg: int, /) -> None: ...

    @property
    def mocap_position(self) -> ChannelSpec:
        """
        the motion capture's base position [m], noise n_rows x 3 (held frames; no walk)
        """

    @mocap_position.setter
    def mocap_position(self, arg: ChannelSpec, /) -> None: ...

    @property
    def mocap_attitude(self) -> ChannelSpec:
        """the motion capture's base roll, pitch, yaw [rad], noise n_rows x 3"""

    @mocap_attitude.setter
    def mocap_attitude(self, arg: ChannelSpec, /) -> None: ...

    @property
    def mocap_source(self) -> list[int]:
        """
        n_rows: the control instant whose true base pose the held frame measured
        """

    @mocap_source.setter
    def mocap_source(self, arg: Sequence[int], /) -> None: ...

class ObserverSpec:
    """spacebot.observer.ModalObserver at the start."""

    def __init__(self, **kwargs) -> None:
        """
        Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.
        """

    FIELDS: list = ...

    @property
    def F(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """the discrete state transition, N x N (N = 2 n_app + n_ft)"""

    @F.setter
    def F(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def G(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """the discrete input matrix, N x n_app"""

    @G.setter
    def G(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def Q(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """the discrete process noise, N x N"""

    @Q.setter
    def Q(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def H(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """the measurement matrix, n_ft x N"""

    @H.setter
    def H(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def R(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """the measurement noise, n_ft x n_ft"""

    @R.setter
    def R(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def P0(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """the prior covariance, N x N"""

    @P0.setter
    def P0(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def coupling(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """H_hat_fm at the start, n_app x n_arm"""

    @coupling.setter
    def coupling(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def stiffness_nm_per_rad(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """K of each appendage joint"""

    @stiffness_nm_per_rad.setter
    def stiffness_nm_per_rad(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def damping_nms_per_rad(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """D of each appendage joint"""

    @damping_nms_per_rad.setter
    def damping_nms_per_rad(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def qc(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """the diagonal of the continuous noise intensity Qc, n_app + n_ft"""

    @qc.setter
    def qc(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

class TipSpec:
    """spacebot.sim.log.TipGeometry: the tip deflection logged."""

    def __init__(self, **kwargs) -> None:
        """
        Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.
        """

    FIELDS: list = ...

    @property
    def kind(self) -> TipKind:
        """
        l_f sin phi_f per appendage joint, a chain's tip normal to its strip, or each panel's tip
        """

    @kind.setter
    def kind(self, arg: TipKind, /) -> None: ...

    @property
    def lengths_m(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        joint_sine: l_f of each appendage joint [m] (spacebot.sim.log.tip_lengths)
        """

    @lengths_m.setter
    def lengths_m(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def chain_root(self) -> int:
        """chain: the chain's root joint"""

    @chain_root.setter
    def chain_root(self, arg: int, /) -> None: ...

    @property
    def frame_parent(self) -> list[int]:
        """
        the joint of each frame read: the chain's tip; each panel's root frame then its tip's
        """

    @frame_parent.setter
    def frame_parent(self, arg: Sequence[int], /) -> None: ...

    @property
    def frame_placement(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        n_frames x 12: those frames in their joints, rotation row by row then translation
        """

    @frame_placement.setter
    def frame_placement(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def normal_index(self) -> list[int]:
        """panels: the axis of each panel's root frame along the panel's normal"""

    @normal_index.setter
    def normal_index(self, arg: Sequence[int], /) -> None: ...

class TrialSpec:
    """The whole trial, as spacebot.sim.engine.loop_spec builds it."""

    def __init__(self, **kwargs) -> None:
        """
        Every field by keyword (see FIELDS); a missing, unknown or mistyped one is a TypeError.
        """

    FIELDS: list = ...

    @property
    def n_rows(self) -> int:
        """control instants logged, n_steps + 1"""

    @n_rows.setter
    def n_rows(self, arg: int, /) -> None: ...

    @property
    def control_period_s(self) -> float:
        """the control period dt [s]"""

    @control_period_s.setter
    def control_period_s(self, arg: float, /) -> None: ...

    @property
    def divergence_rate(self) -> float:
        """
        spacebot.sim.setup.DIVERGENCE_RATE: a velocity component above it diverged
        """

    @divergence_rate.setter
    def divergence_rate(self, arg: float, /) -> None: ...

    @property
    def plant(self) -> PlantSpec:
        """the simulated robot"""

    @plant.setter
    def plant(self, arg: PlantSpec, /) -> None: ...

    @property
    def control(self) -> ControlSpec:
        """the controller"""

    @control.setter
    def control(self, arg: ControlSpec, /) -> None: ...

    @property
    def estimator_kind(self) -> EstimatorKind:
        """what estimates phi_f, phidot_f: eq. (19) (estimator) or the observer"""

    @estimator_kind.setter
    def estimator_kind(self, arg: EstimatorKind, /) -> None: ...

    @property
    def estimator(self) -> EstimatorSpec:
        """the eq. (19) estimator"""

    @estimator.setter
    def estimator(self, arg: EstimatorSpec, /) -> None: ...

    @property
    def observer(self) -> ObserverSpec:
        """the model-based observer (empty matrices when it does not run)"""

    @observer.setter
    def observer(self, arg: ObserverSpec, /) -> None: ...

    @property
    def sensors(self) -> SensorSpec:
        """the sensors and their noise"""

    @sensors.setter
    def sensors(self, arg: SensorSpec, /) -> None: ...

    @property
    def tip(self) -> TipSpec:
        """the tip deflection logged"""

    @tip.setter
    def tip(self, arg: TipSpec, /) -> None: ...

    @property
    def xdot_des_next(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        n_rows x task rows: the desired end-point velocity at t_k + dt [m/s, rad/s]
        """

    @xdot_des_next.setter
    def xdot_des_next(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def x_des_next(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """n_rows x 3: the desired end-point position at t_k + dt, world axes [m]"""

    @x_des_next.setter
    def x_des_next(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def moving(self) -> list[int]:
        """
        n_rows: 1 where t_k + dt is inside the move (t_k + dt < t_f), else 0 (setup.TrialSetup.moving)
        """

    @moving.setter
    def moving(self, arg: Sequence[int], /) -> None: ...

    def to_text(self) -> str:
        """The text form the standalone benchmark reads."""

    @staticmethod
    def from_text(text: str) -> TrialSpec:
        """The spec of to_text's text."""

class Loop:
    """
    One trial of the loop: build from a TrialSpec, bind the log arrays, run in chunks.
    """

    def __init__(self, spec: TrialSpec) -> None: ...

    def bind(self, **kwargs) -> None:
        """Write the log into these arrays, one keyword per LOG_FIELDS entry."""

    def run(self, k_stop: int) -> int:
        """
        Run control instants k ... k_stop - 1 (or to a divergence); returns the new k.
        """

    def reset(self) -> None:
        """Back to the initial state, k = 0."""

    @property
    def k(self) -> int: ...

    @property
    def n_rows(self) -> int: ...

    @property
    def diverged_at(self) -> int: ...

    @property
    def q(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def v(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def profile(self) -> bool:
        """Accumulate the time of each phase (phase_ns)."""

    @profile.setter
    def profile(self, arg: bool, /) -> None: ...

    @property
    def phase_ns(self) -> list[float]:
        """Nanoseconds spent in each of PHASES since the last reset."""

twins: types.ModuleType
