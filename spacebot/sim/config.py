"""Trial configuration: frozen dataclasses, loadable from TOML, validated with messages that name the key.

Every numeric field carries its allowed range in the dataclass field's metadata; :func:`from_dict`
rejects unknown keys (listing the valid ones) and out-of-range values (saying the range), and
:func:`with_overrides` sets dotted keys such as ``controller.D_c`` (used by the CLI's ``--set``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar, cast, get_args, get_origin, get_type_hints

from spacebot.errors import ParameterError
from spacebot.sim.sensors import SENSOR_PRESET_NAMES

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

INF = math.inf
T = TypeVar("T")


def _num(default: float, lo: float, hi: float = INF, *, lo_open: bool = False, doc: str = "") -> Any:
    return field(default=default, metadata={"range": (lo, hi), "lo_open": lo_open, "doc": doc})


def _choice(default: str, *choices: str) -> Any:
    return field(default=default, metadata={"choices": choices})


@dataclass(frozen=True)
class ControllerConfig:
    """The control law and its gains (Sec. III, IV.C)."""

    kind: str = _choice("simultaneous", "rigid", "simultaneous", "suppression")
    D_c: float = _num(5.0, 0.0, doc="vibration-suppression gain D_c of eq. (14) [N m s/rad]")
    D_q: float = _num(1.0, 0.0, doc="manipulator joint damping D_q of eq. (16) [1/s]")
    feedback: str = _choice("estimated", "estimated", "true")
    """Source of φ̇_f in eq. (18): the F/T estimator of eq. (19), or the plant's true value."""
    singular_value_threshold: float = _num(
        0.02, 0.0, doc="σ_min of the task Jacobian below which DLS damping starts [m/rad]"
    )
    max_damping: float = _num(0.02, 0.0, doc="largest damped-least-squares factor λ, reached at σ_min = 0 [m/rad]")
    relaxation: bool = False
    """Lower-priority relaxation (Sec. III.C): shrink the null-space term near algorithmic singularities."""
    relaxation_gamma: float = _num(
        0.01, 0.0, 1.0, doc="null-space authority γ below which relaxation scales the term by γ / relaxation_gamma"
    )
    max_command_radps: float = _num(10.0, 0.0, lo_open=True, doc="bound on every commanded joint rate [rad/s]")


@dataclass(frozen=True)
class EstimatorConfig:
    """The appendage state estimator: eq. (19) or the model-based observer (:mod:`spacebot.observer`)."""

    kind: str = _choice("eq19", "eq19", "observer")
    """``eq19``: φ_f = τ_ft / K_f and a filtered derivative, for the joints the F/T sensors read (every
    joint of the paper's appendage; the root joint of each panel chain, the others fed back as zero);
    ``observer``: a Kalman filter on all appendage joints from the same readings, with the F/T offset
    as a bias state."""
    cutoff_hz: float = _num(5.0, 0.0, 250.0, lo_open=True, doc="low-pass cutoff of the φ̇_f differentiator [Hz]")
    observer_disturbance_nm_per_sqrt_hz: float = _num(
        2e-3,
        0.0,
        doc="the observer's √q_w, white generalized torque covering model error [N m/√Hz] "
        "(ObserverParams.disturbance_nm_per_sqrt_hz): larger trusts the F/T more and the model less",
    )
    """2e-3 in the closed loop of the paper's robot: below 1e-3 a 20 % lighter appendage model makes
    the loop oscillate, above 5e-3 the lab F/T noise passes (φ̇_f error above eq. 19's)."""
    order: int = _num(2, 1, 2, doc="order of the low-pass filter (1 or 2)")


@dataclass(frozen=True)
class SensorConfig:
    """Which sensor preset (see :mod:`spacebot.sim.sensors`) and the seed of its noise."""

    preset: str = _choice("ideal", *SENSOR_PRESET_NAMES)
    seed: int = _num(0, 0, doc="seed of the sensor noise generator")


@dataclass(frozen=True)
class ServoConfig:
    """How the joint servos realise the commanded rates (the plant side)."""

    model: str = _choice("ideal", "ideal", "lag")
    """``ideal``: the commanded rate is reached at the end of each period (constant acceleration);
    ``lag``: a first-order velocity loop, φ̈_m = (φ̇_m^d − φ̇_m) / time_constant_s."""
    time_constant_s: float = _num(0.01, 0.0, lo_open=True, doc="time constant of the lag servo [s]")
    rate_limit_radps: float = _num(INF, 0.0, lo_open=True, doc="joint-rate limit applied to commands [rad/s]")
    torque_limit_nm: float = _num(INF, 0.0, lo_open=True, doc="joint-torque limit of the servos [N m]")


@dataclass(frozen=True)
class TrajectoryConfig:
    """The desired end-point motion of eq. (22)-(24)."""

    distance_m: float = _num(0.2, -1.0, 1.0, doc="x_f [m]")
    duration_s: float = _num(3.0, 0.0, lo_open=True, doc="t_f [s]")
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0)


@dataclass(frozen=True)
class ModelErrorConfig:
    """Relative errors of the controller's and estimator's model against the plant (0: exact model)."""

    stiffness: float = _num(0.0, -0.9, 10.0, doc="K_f of the estimator (eq. 19) is K_f (1 + stiffness)")
    appendage_mass: float = _num(0.0, -0.9, 10.0, doc="appendage inertia of the control model, scaled by (1 + ·)")
    base_inertia: float = _num(0.0, -0.9, 10.0, doc="base mass and inertia of the control model, scaled by (1 + ·)")


@dataclass(frozen=True)
class TrialConfig:
    """One trial of the paper's experiment (Sec. IV.C)."""

    robot: str = ""
    """A robot name of :mod:`spacebot.model.registry` (``paper``, ``orbit-panda``, ``orbit-ur5``) or a ``.urdf``
    file (with its companion file); empty: the paper's robot from ``urdf/``."""
    root: str = _choice("free-flyer", "free-flyer", "planar")
    duration_s: float = _num(10.0, 0.0, 3600.0, lo_open=True, doc="length of the trial [s]")
    control_period_s: float = _num(0.002, 1e-5, 0.1, doc="Δt of the control loop [s] (the paper: 2 ms)")
    substeps: int = _num(1, 1, 100, doc="RK4 steps of the plant per control period")
    initial_appendage_rad: float = _num(0.0, -0.5, 0.5, doc="initial virtual-joint angle φ_f(0) [rad] (the paper: 0)")
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    servo: ServoConfig = field(default_factory=ServoConfig)
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)
    model_error: ModelErrorConfig = field(default_factory=ModelErrorConfig)

    @property
    def n_steps(self) -> int:
        """Number of control periods in the trial."""
        return round(self.duration_s / self.control_period_s)


def to_dict(config: Any) -> dict[str, Any]:
    """The config as plain data (for TOML-like files and the trial's ``meta``)."""
    out = dataclasses.asdict(config)
    return _plain(out)


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return value


@functools.cache
def _type_hints(cls: type) -> dict[str, Any]:
    return get_type_hints(cls)


def from_dict(cls: type[T], data: dict[str, Any], prefix: str = "") -> T:
    """Build (and validate) the dataclass ``cls`` from nested plain data."""
    if not isinstance(data, dict):
        raise ParameterError(f"{prefix.rstrip('.') or 'config'} must be a table, got {data!r}")
    hints = _type_hints(cast(type, cls))
    names = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ParameterError(
            f"unknown key {prefix}{unknown[0]}; valid keys{' in ' + prefix.rstrip('.') if prefix else ''}: "
            + ", ".join(sorted(names))
        )
    kwargs = {}
    for key, value in data.items():
        f, hint = names[key], hints[key]
        if dataclasses.is_dataclass(hint):
            kwargs[key] = from_dict(hint, value, prefix=f"{prefix}{key}.")  # type: ignore[arg-type]
        else:
            kwargs[key] = _check_value(f"{prefix}{key}", f, hint, value)
    return cls(**kwargs)


def _check_value(key: str, f: dataclasses.Field[Any], hint: Any, value: Any) -> Any:
    if value in ("inf", "-inf"):
        value = INF if value == "inf" else -INF
    if hint is bool:
        if not isinstance(value, bool):
            raise ParameterError(f"{key} must be true or false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ParameterError(f"{key} must be a string, got {value!r}")
        choices = f.metadata.get("choices")
        if choices and value not in choices:
            raise ParameterError(f"{key} = {value!r} is not allowed; choose one of {', '.join(choices)}")
        return value
    if get_origin(hint) is tuple:
        n = len(get_args(hint))
        if not isinstance(value, list | tuple) or len(value) != n:
            raise ParameterError(f"{key} must be a list of {n} numbers, got {value!r}")
        return tuple(float(v) for v in value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int | float) or int(value) != value:
            raise ParameterError(f"{key} must be an integer, got {value!r}")
        value = int(value)
    elif hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(f"{key} must be a number, got {value!r}")
        value = float(value)
    lo, hi = f.metadata.get("range", (-INF, INF))
    lo_open = f.metadata.get("lo_open", False)
    if math.isnan(value) or value < lo or value > hi or (lo_open and value == lo):
        lo_text = f"{'(' if lo_open else '['}{lo:g}"
        raise ParameterError(f"{key} = {value!r} is out of range; allowed: {lo_text}, {hi:g}]")
    return value


def read_config_data(path: str | Path, what: str = "config file") -> dict[str, Any]:
    """The plain data of a TOML file, not yet validated (see :func:`load_config`); ``what`` names it in errors."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"{what} not found: {path}")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path} is not valid TOML: {exc}") from exc


def load_config(path: str | Path) -> TrialConfig:
    """Read a :class:`TrialConfig` from a TOML file (missing keys keep their defaults)."""
    return from_dict(TrialConfig, read_config_data(path))


def flatten(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested plain data as dotted keys, ``{"controller": {"D_c": 2}}`` → ``{"controller.D_c": 2}``."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def with_overrides(config: TrialConfig, overrides: dict[str, Any]) -> TrialConfig:
    """A copy of ``config`` with dotted keys set, e.g. ``{"controller.D_c": 2.0}``, validated."""
    data = to_dict(config)
    for dotted, value in overrides.items():
        node = data
        *parents, leaf = dotted.split(".")
        for part in parents:
            if not isinstance(node.get(part), dict):
                raise ParameterError(f"unknown key {dotted}: {part!r} is not a section")
            node = node[part]
        if leaf not in node:
            raise ParameterError(f"unknown key {dotted}; valid keys here: {', '.join(sorted(node))}")
        node[leaf] = value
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
    return key, value
