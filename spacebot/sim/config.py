"""Trial configuration: :class:`TrialConfig` composed of its sections, each defined beside the module that reads it
(:mod:`spacebot.control.config`, :mod:`spacebot.sim.plant_config`, :mod:`spacebot.estimator`,
:mod:`spacebot.sim.sensor_params`, :mod:`spacebot.sim.trajectory`; the model error here, for :mod:`spacebot.sim.robots`),
frozen dataclasses valid by construction (:mod:`spacebot.config_fields`), loadable from TOML, and the robots' own
experiments.

Every config validates itself when it is built, however it is built: directly (``ControllerConfig(D_c=-5)``),
from a TOML file (:func:`load_config`), from plain data (:func:`from_dict`) or with dotted overrides
(:func:`with_overrides`, the CLI's ``--set``); a bad value raises :class:`~spacebot.errors.ParameterError`
naming the dotted key (``controller.D_c``), the value and what is accepted.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar, Literal, TypeVar

from spacebot.config_fields import (
    Validated,
    did_you_mean,
    flatten,
    from_dict,
    num,
    read_config_data,
    set_dotted,
    to_dict,
    tomllib,
    type_hints,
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
from spacebot.estimator import EstimatorConfig, EstimatorKind
from spacebot.model.params import PAPER_TRIAL_DEFAULTS
from spacebot.model.registry import beam_joints_for, named_robot, robot_defaults
from spacebot.model.robot import SpaceRobot
from spacebot.sim.plant_config import (
    BEAM_JOINTS_DEFAULT,
    PlantAppendage,
    PlantConfig,
    ServoConfig,
    ServoModel,
)
from spacebot.sim.sensor_params import SEED_MAX, SensorConfig, SensorPreset
from spacebot.sim.trajectory import TrajectoryConfig

__all__ = [
    "BEAM_JOINTS_DEFAULT",
    "IDEAL_OVERRIDES",
    "SEED_MAX",
    "ControllerConfig",
    "ControllerKind",
    "EstimatorConfig",
    "EstimatorKind",
    "Feedback",
    "ModelErrorConfig",
    "NullSpace",
    "PlantAppendage",
    "PlantConfig",
    "RateReference",
    "SensorConfig",
    "SensorPreset",
    "ServoConfig",
    "ServoModel",
    "ShaperKind",
    "TrajectoryConfig",
    "TrialConfig",
    "did_you_mean",
    "flatten",
    "for_robot",
    "from_dict",
    "idealised_paper_law",
    "load_config",
    "parse_override",
    "read_config_data",
    "robot_config",
    "to_dict",
    "with_overrides",
]

RootJoint = Literal["free-flyer", "planar"]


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


S = TypeVar("S", bound=Validated)


def _paper_section(section: type[S]) -> Callable[[], S]:
    """The default of a trial's section: the section's own defaults with the paper experiment's settings for it
    (:data:`~spacebot.model.params.PAPER_TRIAL_DEFAULTS`, where each value is typed once and explained)."""

    def make() -> S:
        keys = {k.split(".", 1)[1]: v for k, v in PAPER_TRIAL_DEFAULTS.items() if k.split(".", 1)[0] == section.SECTION}
        return section(**keys)

    return make


@dataclass(frozen=True)
class TrialConfig(Validated):
    """One trial of the paper's experiment (Sec. IV.C); its defaults are the experiment as the paper ran it (the
    beam in the plant, a geared servo's velocity loop, the lab's sensors, the controller's model one virtual
    joint: :data:`~spacebot.model.params.PAPER_TRIAL_DEFAULTS` over each section's own defaults), what
    ``spacebot compare`` runs. A section built by hand (``ControllerConfig(D_c=2)``) has that section's own
    defaults: the law as the paper writes it, on the idealised plant (:func:`idealised_paper_law`)."""

    robot: str = ""
    """A robot name of :mod:`spacebot.model.registry` (``paper``, ``orbit-panda``, ``orbit-ur5``) or a ``.urdf``
    file (with its companion file); empty: the paper's robot from ``urdf/``."""
    root: RootJoint = "free-flyer"
    duration_s: float = num(10.0, 0.0, 3600.0, lo_open=True, doc="length of the trial [s], at least one period")
    control_period_s: float = num(0.002, 1e-5, 0.1, doc="Δt of the control loop [s] (the paper: 2 ms)")
    substeps: int = num(1, 1, 100, doc="RK4 steps of the plant per control period")
    initial_appendage_rad: float = num(0.0, -0.5, 0.5, doc="initial virtual-joint angle φ_f(0) [rad] (the paper: 0)")
    controller: ControllerConfig = field(default_factory=_paper_section(ControllerConfig))
    estimator: EstimatorConfig = field(default_factory=_paper_section(EstimatorConfig))
    sensors: SensorConfig = field(default_factory=_paper_section(SensorConfig))
    servo: ServoConfig = field(default_factory=_paper_section(ServoConfig))
    trajectory: TrajectoryConfig = field(default_factory=_paper_section(TrajectoryConfig))
    model_error: ModelErrorConfig = field(default_factory=_paper_section(ModelErrorConfig))
    plant: PlantConfig = field(default_factory=_paper_section(PlantConfig))

    def _check(self) -> None:
        if self.plant.appendage == "beam":
            # a .urdf file asked for the beam plant gets the paper robot's, refused at the start unless its
            # appendage is one virtual joint (sim.robots.plant_robot)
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


def idealised_paper_law(robot: str = "") -> TrialConfig:
    """Each section's own defaults: eq. (18) as the paper writes it (its null space, eq. (19) at 5 Hz) on the
    idealised plant (the plant is the controller's model, the servos reach each command within the period, the
    sensors are exact), on ``robot``. A ``.urdf`` robot's trials start here (no beam plant is known for it)."""
    hints = type_hints(TrialConfig)
    sections = {f.name: hints[f.name]() for f in fields(TrialConfig) if is_dataclass(hints[f.name])}
    return TrialConfig(robot=robot, **sections)


def robot_config(name: str) -> TrialConfig:
    """The default trial of robot ``name``, with ``robot = name``: for a named robot :class:`TrialConfig`'s
    defaults (the paper's experiment) with the settings of the robot's own experiment
    (:func:`spacebot.model.registry.robot_defaults`; none for the paper's), for another ``.urdf`` file
    :func:`idealised_paper_law`. ``""`` is the paper's robot: ``robot_config("")`` is ``robot_config("paper")``.

    Raises:
        ParameterError: an unknown robot name (the message lists the valid ones), a ``.urdf`` robot whose
            companion file is missing or malformed, or a setting that is not a valid value (naming the key).
    """
    name = name or "paper"
    try:
        defaults = robot_defaults(name)
    except SpacebotError as exc:  # an unknown name, a .urdf file without (or with a bad) companion
        raise ParameterError(f"robot = {name!r}: {exc}") from None
    config = TrialConfig() if named_robot(name) else idealised_paper_law()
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
        own = flatten(to_dict(idealised_paper_law(config.robot)))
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
