"""Trial configuration: the sections of a trial (:class:`TrialConfig` and its parts), frozen dataclasses valid by
construction (:mod:`spacebot.config_fields`), loadable from TOML, and the robots' own defaults.

Every config validates itself when it is built, however it is built: directly (``ControllerConfig(D_c=-5)``),
from a TOML file (:func:`load_config`), from plain data (:func:`from_dict`) or with dotted overrides
(:func:`with_overrides`, the CLI's ``--set``); a bad value raises :class:`~spacebot.errors.ParameterError`
naming the dotted key (``controller.D_c``), the value and what is accepted.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar, Literal

from spacebot.config_fields import (
    INF,
    Validated,
    did_you_mean,
    flatten,
    from_dict,
    num,
    read_config_data,
    set_dotted,
    to_dict,
    tomllib,
)
from spacebot.control.config import (
    ControllerConfig,
    ControllerKind,
    Feedback,
    NullSpace,
    RateReference,
    ShaperKind,
)
from spacebot.errors import ParameterError, SpacebotError
from spacebot.model.params import BEAM_DAMPING_RATIO
from spacebot.model.registry import BEAM_JOINTS_MAX, beam_joints_for, robot_defaults
from spacebot.model.robot import SpaceRobot

__all__ = [
    "IDEAL_OVERRIDES",
    "ControllerConfig",
    "ControllerKind",
    "EstimatorConfig",
    "Feedback",
    "ModelErrorConfig",
    "NullSpace",
    "PlantConfig",
    "RateReference",
    "SensorConfig",
    "ServoConfig",
    "ShaperKind",
    "TrajectoryConfig",
    "TrialConfig",
    "did_you_mean",
    "flatten",
    "for_robot",
    "from_dict",
    "load_config",
    "parse_override",
    "read_config_data",
    "robot_config",
    "to_dict",
    "with_overrides",
]

EstimatorKind = Literal["eq19", "observer"]
SensorPreset = Literal["ideal", "lab", "servicer"]
"""The names of :data:`spacebot.sim.sensors.SENSOR_PRESETS` (a test holds the two equal)."""
ServoModel = Literal["ideal", "lag", "velocity-loop"]
"""``ideal``: each command reached within the period; ``lag``: a first-order lag; ``velocity-loop``: the torque
of a geared motor's PI velocity loop, with the motor's inertia on the joint (:class:`ServoConfig`)."""
RootJoint = Literal["free-flyer", "planar"]
PlantAppendage = Literal["virtual-joint", "beam"]
"""The plant's appendage: the paper's single virtual joint (eq. 1-3, the controller's own model), or the
cantilever beam as a chain of virtual joints fitted to its first modes (:func:`spacebot.model.registry.beam_robot`)."""

BEAM_JOINTS_DEFAULT = 4
"""The beam plant's default N: the beam's first four modes, 0.68-77 Hz. ``python scripts/beam_convergence.py`` runs
the default experiment on N = 1 … 8: from N = 2 (modes to 12 Hz) its figures are within 5 % of N = 8's and its loop's
least damping ratio within 10 % (one joint cannot show the spillover into the second mode at all); 4 keeps twice
that, so that a faster loop (a higher cutoff, larger gains) still finds the modes it could reach in the plant."""

SEED_MAX = 2**63 - 1
"""The largest sensor seed: a 64-bit signed integer, what TOML and the sweep store hold."""


@dataclass(frozen=True)
class EstimatorConfig(Validated):
    """The appendage state estimator: eq. (19) or the model-based observer (:mod:`spacebot.observer`)."""

    SECTION: ClassVar[str] = "estimator"

    kind: EstimatorKind = "eq19"
    """``eq19``: φ_f = τ_ft / K_f and a filtered derivative, for the joints the F/T sensors read (every
    joint of the paper's appendage; the root joint of each panel chain, the others fed back as zero);
    ``observer``: a Kalman filter on all appendage joints from the same readings, with the F/T offset
    as a bias state."""
    cutoff_hz: float = num(
        5.0,
        0.0,
        lo_open=True,
        doc="low-pass cutoff of the φ̇_f differentiator [Hz], below the Nyquist frequency 1 / (2 control_period_s)",
    )
    observer_disturbance_nm_per_sqrt_hz: float = num(
        2e-3,
        0.0,
        doc="the observer's √q_w, white generalized torque covering model error [N m/√Hz] "
        "(ObserverParams.disturbance_nm_per_sqrt_hz): larger trusts the F/T more and the model less",
    )
    """2e-3 in the closed loop of the paper's robot: below 1e-3 a 20 % lighter appendage model makes
    the loop oscillate, above 5e-3 the lab F/T noise passes (φ̇_f error above eq. 19's)."""
    order: int = num(2, 1, 2, doc="order of the low-pass filter (1 or 2)")


@dataclass(frozen=True)
class SensorConfig(Validated):
    """Which sensor preset (see :mod:`spacebot.sim.sensors`) and the seed of its noise."""

    SECTION: ClassVar[str] = "sensors"

    preset: SensorPreset = "ideal"
    seed: int = num(0, 0, SEED_MAX, doc="seed of the sensor noise generator (a 64-bit signed integer ≥ 0)")


@dataclass(frozen=True)
class ServoConfig(Validated):
    """How the joint servos realise the commanded rates (the plant side).

    The ``velocity-loop`` servo is that of a small geared arm like the paper's air-bed arm: a DC motor
    with a planetary gearhead on each joint, a PI loop on the joint rate in the driver. Its defaults are
    datasheet-like figures of a 20 W, 25 mm graphite-brush DC motor with a 100:1 planetary gearhead:

    - rotor inertia 1.08 g cm² plus about 0.1 g cm² of the gearhead's input stage, at the motor shaft:
      ``rotor_inertia_kg_m2`` = 1.2e-6; on the joint it is n² J = 0.012 kg m² (Pinocchio's ``armature``),
      of the order of the link inertia each joint moves (0.005-0.03 kg m² at the initial configuration);
    - continuous (nominal) torque 28 mN m: ``motor_torque_nm``; × n gives 2.8 N m at the joint;
    - no-load speed about 10 000 rpm = 1050 rad/s: ``motor_speed_radps``; / n gives 10.5 rad/s at the joint;
    - the driver's velocity loop closed at ``bandwidth_hz`` = 20 Hz with damping ratio 0.7, the range a
      current-controlled driver reaches on a geared joint read by a 2 ms encoder (a few tens of Hz).

    The joint's limits are the motor's (n × motor torque, no-load speed / n) and ``torque_limit_nm`` /
    ``rate_limit_radps``, whichever is tighter (:attr:`joint_torque_limit_nm`, :attr:`joint_rate_limit_radps`);
    the ``ideal`` and ``lag`` servos have no motor and use the two limits alone.
    """

    SECTION: ClassVar[str] = "servo"

    model: ServoModel = "ideal"
    """``ideal``: the commanded rate is reached at the end of each period (constant acceleration);
    ``lag``: a first-order velocity loop, φ̈_m = (φ̇_m^d − φ̇_m) / time_constant_s; ``velocity-loop``:
    the joints are torque-driven by τ_m = sat(K_P e + K_I ∫e), e = φ̇_m^d − φ̇_m, with the rotor inertia
    n² J_rotor on each joint (:func:`spacebot.sim.plant.velocity_loop_gains`)."""
    time_constant_s: float = num(0.01, 0.0, lo_open=True, doc="time constant of the lag servo [s]")
    rate_limit_radps: float = num(
        INF, 0.0, lo_open=True, hi_open=False, doc="joint-rate limit applied to commands [rad/s] (inf: none)"
    )
    torque_limit_nm: float = num(
        INF, 0.0, lo_open=True, hi_open=False, doc="joint-torque limit of the servos [N m] (inf: none)"
    )
    gear_ratio: float = num(
        100.0, 1.0, doc="gear ratio n of the velocity-loop servo's gearhead (motor turns per joint turn)"
    )
    rotor_inertia_kg_m2: float = num(
        1.2e-6, 0.0, doc="motor rotor and gearhead inertia at the motor shaft [kg m²]; the joint sees n² times it"
    )
    motor_torque_nm: float = num(
        0.028,
        0.0,
        lo_open=True,
        hi_open=False,
        doc="the motor's continuous torque [N m]; the joint's limit is n times it",
    )
    motor_speed_radps: float = num(
        1050.0,
        0.0,
        lo_open=True,
        hi_open=False,
        doc="the motor's no-load speed [rad/s]; the joint's rate limit is it / n",
    )
    bandwidth_hz: float = num(
        20.0, 0.0, lo_open=True, doc="natural frequency of the velocity loop's closed-loop poles [Hz]"
    )
    loop_damping_ratio: float = num(
        0.7, 0.0, lo_open=True, doc="damping ratio of the velocity loop's closed-loop poles"
    )

    @property
    def armature_kg_m2(self) -> float:
        """n² J_rotor: the rotor's inertia seen at the joint (velocity-loop servo; 0 for the others) [kg m²]."""
        return self.gear_ratio**2 * self.rotor_inertia_kg_m2 if self.model == "velocity-loop" else 0.0

    @property
    def joint_torque_limit_nm(self) -> float:
        """The torque bound the plant applies [N m]: ``torque_limit_nm``, and n × the motor's torque for the velocity loop."""
        if self.model == "velocity-loop":
            return min(self.torque_limit_nm, self.gear_ratio * self.motor_torque_nm)
        return self.torque_limit_nm

    @property
    def joint_rate_limit_radps(self) -> float:
        """The bound on the commanded rates [rad/s]: ``rate_limit_radps``, and no-load speed / n for the velocity loop."""
        if self.model == "velocity-loop":
            return min(self.rate_limit_radps, self.motor_speed_radps / self.gear_ratio)
        return self.rate_limit_radps


@dataclass(frozen=True)
class TrajectoryConfig(Validated):
    """The desired end-point motion of eq. (22)-(24)."""

    SECTION: ClassVar[str] = "trajectory"

    distance_m: float = num(0.2, -1.0, 1.0, doc="x_f [m]")
    duration_s: float = num(3.0, 0.0, lo_open=True, doc="t_f [s]")
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    """The unit vector u of the motion in world coordinates (the paper: +x): 3 finite numbers, not all
    zero, scaled to unit length when the config is built (a vector within 1e-12 of unit length is kept)."""

    def _check(self) -> None:
        u = self.direction
        scale = max(abs(c) for c in u)
        if scale == 0.0:
            raise ParameterError(f"trajectory.direction = {list(u)!r} is the zero vector; give the direction of motion")
        norm = math.hypot(*u)
        if abs(norm - 1.0) > 1e-12:
            w = [c / scale for c in u]  # scaled first: no overflow or underflow in the norm
            n = math.hypot(*w)
            object.__setattr__(self, "direction", tuple(c / n for c in w))


@dataclass(frozen=True)
class ModelErrorConfig(Validated):
    """Relative errors of the controller's and estimator's model against the plant (0: exact model)."""

    SECTION: ClassVar[str] = "model_error"

    stiffness: float = num(0.0, -0.9, 10.0, doc="K_f of the estimator (eq. 19) is K_f (1 + stiffness)")
    appendage_mass: float = num(0.0, -0.9, 10.0, doc="appendage inertia of the control model, scaled by (1 + ·)")
    base_inertia: float = num(0.0, -0.9, 10.0, doc="base mass and inertia of the control model, scaled by (1 + ·)")

    def applied_to(self, robot: SpaceRobot) -> SpaceRobot:
        """The model a controller believes: ``robot`` itself when every error is 0, else its perturbed copy
        (:meth:`spacebot.model.robot.SpaceRobot.perturbed`)."""
        if (self.stiffness, self.appendage_mass, self.base_inertia) == (0.0, 0.0, 0.0):
            return robot
        return robot.perturbed(
            stiffness=self.stiffness, appendage_mass=self.appendage_mass, base_inertia=self.base_inertia
        )


@dataclass(frozen=True)
class PlantConfig(Validated):
    """What the simulated robot is, as against the controller's and the estimator's model of it.

    With ``appendage = "beam"`` the paper robot's appendage in the plant is a chain of ``beam_joints``
    virtual joints with the first ``beam_joints`` modes of the Euler-Bernoulli cantilever with its tip cube
    (its mass and rotary inertia; :mod:`spacebot.model.beam`), each mode damped by ``beam_damping_ratio``;
    the controller and the estimator keep the single virtual joint of eq. (1)-(3) as their model. On a
    servicer each solar panel is such a chain, the panel beam with its edge frame
    (:func:`spacebot.model.orbit.beam_plant_params`), and the model keeps one joint per panel.
    """

    SECTION: ClassVar[str] = "plant"

    appendage: PlantAppendage = "virtual-joint"
    beam_joints: int = num(
        BEAM_JOINTS_DEFAULT,
        1,
        BEAM_JOINTS_MAX,
        doc="N, the chain's joints and the beam modes it carries, per appendage (appendage = beam): 1-8 on the "
        f"paper robot, 2-4 per panel on a servicer; {BEAM_JOINTS_DEFAULT}: twice the N that converges against "
        "N = 8 (scripts/beam_convergence.py)",
    )
    beam_damping_ratio: float | tuple[float, ...] = num(
        BEAM_DAMPING_RATIO,
        0.0,
        1.0,
        hi_open=True,
        doc="ζ of every mode of the beam plant, or one per mode (appendage = beam), realised as the damping "
        "matrix with exactly those modal ratios; the default is a spring-steel strip's (spacebot.model.params)",
    )
    base_force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """A constant force on the base, world axes [N], at the base frame's origin: the air bearing's drift on
    a floor that is not level (m g sin θ: 8 kg on a 1e-4 rad slope is 8e-3 N). Off (zero) by default."""
    base_torque_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """A constant torque on the base, world axes [N m] (e.g. the air film's drag on a spinning base). Off by
    default. With the planar root only the x, y force and the z torque act."""


@dataclass(frozen=True)
class TrialConfig(Validated):
    """One trial of the paper's experiment (Sec. IV.C)."""

    robot: str = ""
    """A robot name of :mod:`spacebot.model.registry` (``paper``, ``orbit-panda``, ``orbit-ur5``) or a ``.urdf``
    file (with its companion file); empty: the paper's robot from ``urdf/``."""
    root: RootJoint = "free-flyer"
    duration_s: float = num(10.0, 0.0, 3600.0, lo_open=True, doc="length of the trial [s], at least one period")
    control_period_s: float = num(0.002, 1e-5, 0.1, doc="Δt of the control loop [s] (the paper: 2 ms)")
    substeps: int = num(1, 1, 100, doc="RK4 steps of the plant per control period")
    initial_appendage_rad: float = num(0.0, -0.5, 0.5, doc="initial virtual-joint angle φ_f(0) [rad] (the paper: 0)")
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    servo: ServoConfig = field(default_factory=ServoConfig)
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)
    model_error: ModelErrorConfig = field(default_factory=ModelErrorConfig)
    plant: PlantConfig = field(default_factory=PlantConfig)

    def _check(self) -> None:
        if self.plant.appendage == "beam":
            # a .urdf file may be a copy of the paper robot (its companion carries the paper's trial defaults):
            # the plant then refuses it at the start unless its appendage is one virtual joint (setup.plant_robot)
            # a .urdf file may be a copy of the paper robot (its companion carries the paper's trial defaults):
            # it gets the paper robot's beam plant, refused at the start unless its appendage is one virtual
            # joint (setup.plant_robot)
            allowed = beam_joints_for("paper" if self.robot.endswith(".urdf") else self.robot)
            if self.plant.beam_joints not in allowed:
                raise ParameterError(
                    f"plant.beam_joints = {self.plant.beam_joints} has no beam plant for robot "
                    f"{self.robot or 'paper'!r}; choose one of {', '.join(map(str, allowed))}"
                )
            ratio = self.plant.beam_damping_ratio
            if isinstance(ratio, tuple) and len(ratio) != self.plant.beam_joints:
                raise ParameterError(
                    f"plant.beam_damping_ratio lists {len(ratio)} damping ratios but the beam has "
                    f"plant.beam_joints = {self.plant.beam_joints} modes: give one number, or one per mode"
                )
            if self.estimator.kind == "observer":
                raise ParameterError(
                    "estimator.kind = 'observer' needs plant.appendage = 'virtual-joint': the observer's state is "
                    "the plant's appendage joints; with the beam plant use estimator.kind = 'eq19'"
                )
        if self.n_steps < 1:
            raise ParameterError(
                f"duration_s = {self.duration_s!r} is shorter than one control period "
                f"(control_period_s = {self.control_period_s:g} s)"
            )
        nyquist_hz = 0.5 / self.control_period_s
        if self.estimator.cutoff_hz >= nyquist_hz:
            raise ParameterError(
                f"estimator.cutoff_hz = {self.estimator.cutoff_hz!r} is out of range; allowed: (0, {nyquist_hz:g}) Hz, "
                f"below the Nyquist frequency of control_period_s = {self.control_period_s:g} s"
            )

    @property
    def n_steps(self) -> int:
        """Number of control periods in the trial."""
        return round(self.duration_s / self.control_period_s)


def load_config(path: str | Path) -> TrialConfig:
    """Read a :class:`TrialConfig` from a TOML file (missing keys keep their defaults)."""
    return from_dict(TrialConfig, read_config_data(path))


def with_overrides(config: TrialConfig, overrides: dict[str, Any]) -> TrialConfig:
    """A copy of ``config`` with dotted keys set, e.g. ``{"controller.D_c": 2.0}``, validated.

    Setting ``robot`` to another robot moves the config onto that robot's own experiment first (its gains,
    path: :func:`spacebot.model.registry.robot_defaults`) — see :func:`for_robot` — then sets every key,
    so ``{"robot": "orbit-ur5"}`` gives the trial ``--robot orbit-ur5`` runs, wherever it is applied
    (``--set``, a config file, a sweep axis).
    """
    data = to_dict(config)
    robot = overrides.get("robot", config.robot)
    if isinstance(robot, str) and robot != config.robot:
        data = to_dict(for_robot(config, robot))
    set_dotted(data, overrides)
    return from_dict(TrialConfig, data)


IDEAL_OVERRIDES: Mapping[str, Any] = MappingProxyType(
    {"plant.appendage": "virtual-joint", "servo.model": "ideal", "sensors.preset": "ideal"}
)
"""The idealised experiment (``spacebot compare --ideal``), applied over a robot's defaults: the plant is the
controller's model (one virtual joint), the servos reach each command within the period, the sensors are exact."""


def robot_config(name: str) -> TrialConfig:
    """The default trial of robot ``name``: :class:`TrialConfig`'s defaults, then the settings of the robot's
    experiment (:func:`spacebot.model.registry.robot_defaults`; none for a ``.urdf`` file), with ``robot = name``. ``""`` is the paper's robot: ``robot_config("")`` is
    ``robot_config("paper")``, the paper's experiment as the paper ran it
    (:data:`spacebot.model.params.PAPER_TRIAL_DEFAULTS`), whereas ``TrialConfig()`` stays the idealised case.

    Raises:
        ParameterError: an unknown robot name (the message lists the valid ones), a ``.urdf`` robot whose
            companion file is missing or malformed, or a setting that is not a valid value (naming the key).
    """
    name = name or "paper"
    config = TrialConfig()
    try:
        defaults = robot_defaults(name)
    except SpacebotError as exc:  # an unknown name, a .urdf file without (or with a bad) companion
        raise ParameterError(f"robot = {name!r}: {exc}") from None
    data = to_dict(config)
    set_dotted(data, {**defaults, "robot": name}, where=f"robot = {name!r}: its experiment")
    try:
        return from_dict(TrialConfig, data)
    except ParameterError as exc:
        raise ParameterError(f"robot = {name!r}: its experiment: {exc}") from None


def for_robot(config: TrialConfig, name: str) -> TrialConfig:
    """``config`` moved onto robot ``name``: the new robot's defaults (:func:`robot_config`), then every
    field in which ``config`` differs from its own robot's defaults (what was chosen for this trial, not
    inherited from the robot).

    A robot whose defaults cannot be read any more (a ``.urdf`` file since removed) counts as having none.
    """
    if name == config.robot:
        return config
    try:
        own = flatten(to_dict(robot_config(config.robot)))
    except SpacebotError:
        own = flatten(to_dict(TrialConfig(robot=config.robot)))
    chosen = {k: v for k, v in flatten(to_dict(config)).items() if k != "robot" and own.get(k) != v}
    data = to_dict(robot_config(name))
    set_dotted(data, chosen, where="config")
    return from_dict(TrialConfig, data)


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``key=value`` from the command line; the value is read as TOML (``2.5``, ``"lab"``, ``true``)."""
    if "=" not in text:
        raise ParameterError(f"--set expects KEY=VALUE (e.g. controller.D_c=2.0), got {text!r}")
    key, raw = (s.strip() for s in text.split("=", 1))
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # a bare word such as lab or rigid
    if isinstance(value, float) and math.isinf(value) and "inf" not in raw.lower():
        raise ParameterError(
            f"--set {key}={raw}: {raw} is beyond the range of a float (about 1.8e308); give a finite number"
        )
    return key, value
