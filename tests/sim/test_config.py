"""Trial configs are valid by construction: however a config is built, a bad value raises a ParameterError
that names the dotted key, the value and what is accepted; TOML files and dotted overrides go through it."""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from spacebot.errors import ParameterError
from spacebot.examples import EXAMPLES
from spacebot.sim.config import (
    SEED_MAX,
    ControllerConfig,
    ControllerKind,
    EstimatorConfig,
    EstimatorKind,
    Feedback,
    ModelErrorConfig,
    RootJoint,
    SensorConfig,
    SensorPreset,
    ServoConfig,
    ServoModel,
    TrajectoryConfig,
    TrialConfig,
    from_dict,
    load_config,
    parse_override,
    to_dict,
    with_overrides,
)
from spacebot.sim.run import run_trial
from spacebot.sim.sensors import SENSOR_PRESET_NAMES
from spacebot.sim.trajectory import QuinticProfile

SECTIONS: dict[str, type] = {
    "controller": ControllerConfig,
    "estimator": EstimatorConfig,
    "sensors": SensorConfig,
    "servo": ServoConfig,
    "trajectory": TrajectoryConfig,
    "model_error": ModelErrorConfig,
}
CONFIGS: list[type] = [*SECTIONS.values(), TrialConfig]


def test_defaults_are_the_paper() -> None:
    c = TrialConfig()
    assert (c.controller.D_c, c.controller.D_q, c.control_period_s) == (5.0, 1.0, 0.002)
    assert (c.trajectory.distance_m, c.trajectory.duration_s, c.trajectory.direction) == (0.2, 3.0, (1.0, 0.0, 0.0))
    assert (c.controller.kind, c.estimator.kind, c.root) == ("simultaneous", "eq19", "free-flyer")
    assert c.n_steps == 5000


def test_the_paper_robots_defaults_are_the_experiment_as_the_paper_ran_it() -> None:
    """``robot_config("")`` is ``robot_config("paper")``: the beam plant, the velocity-loop servo, the lab sensors
    (the companion's trial defaults, written from PAPER_TRIAL_DEFAULTS); ``TrialConfig()`` stays the idealised
    case, and IDEAL_OVERRIDES brings the experiment back to it."""
    from spacebot.model.params import PAPER_TRIAL_DEFAULTS
    from spacebot.sim.config import IDEAL_OVERRIDES, robot_config

    paper = robot_config("paper")
    assert robot_config("") == paper
    assert (paper.plant.appendage, paper.servo.model, paper.sensors.preset) == ("beam", "velocity-loop", "lab")
    assert paper == with_overrides(TrialConfig(), {**PAPER_TRIAL_DEFAULTS, "robot": "paper"})
    ideal = TrialConfig()
    assert (ideal.plant.appendage, ideal.servo.model, ideal.sensors.preset) == ("virtual-joint", "ideal", "ideal")
    # --ideal idealises the plant, the servo and the sensors; the experiment's controller and estimator stay
    assert paper.controller.null_space == "authority"
    controller = dataclasses.replace(
        ideal.controller,
        null_space="authority",
        authority_bandwidth_hz=PAPER_TRIAL_DEFAULTS["controller.authority_bandwidth_hz"],
    )
    estimator = dataclasses.replace(ideal.estimator, cutoff_hz=PAPER_TRIAL_DEFAULTS["estimator.cutoff_hz"])
    assert with_overrides(paper, dict(IDEAL_OVERRIDES)) == dataclasses.replace(
        ideal, robot="paper", controller=controller, estimator=estimator
    )


def test_round_trip_and_shipped_toml() -> None:
    c = TrialConfig()
    assert from_dict(TrialConfig, to_dict(c)) == c
    shipped = load_config(EXAMPLES / "paper.toml")
    assert shipped.sensors.preset == "lab" and shipped.controller.kind == "simultaneous"
    assert from_dict(TrialConfig, to_dict(shipped)) == shipped


def test_kinds_are_literal_types() -> None:
    hints = typing.get_type_hints(ControllerConfig)
    assert hints["kind"] is ControllerKind and hints["feedback"] is Feedback
    assert typing.get_type_hints(EstimatorConfig)["kind"] is EstimatorKind
    assert typing.get_type_hints(SensorConfig)["preset"] is SensorPreset
    assert typing.get_type_hints(ServoConfig)["model"] is ServoModel
    assert typing.get_type_hints(TrialConfig)["root"] is RootJoint
    assert set(typing.get_args(ControllerKind)) == {"rigid", "simultaneous", "suppression", "shaped", "reactionless"}
    # the config's preset names are the sensor module's presets, no more and no fewer
    assert sorted(typing.get_args(SensorPreset)) == sorted(SENSOR_PRESET_NAMES)


# Values once accepted that no trial can have, and one refusal per rule: (built how, the message it must give).
DIRECT = [
    (lambda: TrialConfig(duration_s=-1), r"^duration_s = -1\.0 is out of range; allowed: \(0, 3600\]$"),
    (
        lambda: ControllerConfig(kind="rigd"),  # type: ignore[arg-type]
        r"^controller\.kind = 'rigd' is not allowed \(did you mean 'rigid'\?\); "
        r"choose one of rigid, simultaneous, suppression, shaped, reactionless$",
    ),
    (lambda: ControllerConfig(D_c=-5), r"^controller\.D_c = -5\.0 is out of range; allowed: \[0, inf\) \(a finite"),
    (lambda: ControllerConfig(D_c=math.inf), r"^controller\.D_c = inf is out of range; allowed: \[0, inf\)"),
    (lambda: ControllerConfig(D_q=math.nan), r"^controller\.D_q = nan is out of range"),
    (lambda: ControllerConfig(D_c=True), r"^controller\.D_c must be a number, got True$"),
    (lambda: ControllerConfig(D_c="5"), r"^controller\.D_c must be a number, got '5'$"),  # type: ignore[arg-type]
    (lambda: ControllerConfig(D_c=10**400), r"^controller\.D_c must be a number that fits a float"),
    (lambda: ControllerConfig(relaxation=1), r"^controller\.relaxation must be true or false, got 1$"),  # type: ignore[arg-type]
    (lambda: ControllerConfig(feedback="estimate"), r"did you mean 'estimated'\?"),  # type: ignore[arg-type]
    (lambda: ControllerConfig(relaxation_gamma=0.0), r"^controller\.relaxation_gamma = 0\.0 .* \(0, 1\]$"),
    (lambda: ControllerConfig(max_command_radps=0.0), r"^controller\.max_command_radps = 0\.0 .* \(0, inf\]$"),
    (lambda: ControllerConfig(max_damping=-1e-9), r"^controller\.max_damping"),
    (lambda: ControllerConfig(singular_value_threshold=math.inf), r"^controller\.singular_value_threshold = inf"),
    (lambda: EstimatorConfig(kind="eq18"), r"^estimator\.kind = 'eq18' is not allowed \(did you mean 'eq19'\?\)"),  # type: ignore[arg-type]
    (lambda: EstimatorConfig(order=3), r"^estimator\.order = 3 is out of range; allowed: \[1, 2\]$"),
    (lambda: EstimatorConfig(order=2.0), r"^estimator\.order must be an integer, got 2\.0$"),  # type: ignore[arg-type]
    (lambda: EstimatorConfig(cutoff_hz=0), r"^estimator\.cutoff_hz = 0\.0 is out of range; allowed: \(0, inf\)"),
    (lambda: EstimatorConfig(observer_disturbance_nm_per_sqrt_hz=-1), r"^estimator\.observer_disturbance"),
    (lambda: SensorConfig(preset="Lab"), r"^sensors\.preset = 'Lab' is not allowed \(did you mean 'lab'\?\)"),  # type: ignore[arg-type]
    (lambda: SensorConfig(preset=3), r"^sensors\.preset must be a string, one of ideal, lab, servicer; got 3$"),  # type: ignore[arg-type]
    (lambda: SensorConfig(seed=-1), r"^sensors\.seed = -1 is out of range; allowed: \[0, 9223372036854775807\]$"),
    (lambda: SensorConfig(seed=SEED_MAX + 1), r"^sensors\.seed = 9223372036854775808 is out of range"),
    (lambda: SensorConfig(seed=1.0), r"^sensors\.seed must be an integer, got 1\.0$"),  # type: ignore[arg-type]
    (lambda: SensorConfig(seed=False), r"^sensors\.seed must be an integer, got False$"),
    (lambda: ServoConfig(model="lagged"), r"^servo\.model = 'lagged' is not allowed \(did you mean 'lag'\?\)"),  # type: ignore[arg-type]
    (lambda: ServoConfig(time_constant_s=0.0), r"^servo\.time_constant_s = 0\.0 is out of range; allowed: \(0, inf\)"),
    (lambda: ServoConfig(time_constant_s=math.inf), r"^servo\.time_constant_s = inf is out of range"),
    (
        lambda: ServoConfig(rate_limit_radps=0.0),
        r"^servo\.rate_limit_radps = 0\.0 is out of range; allowed: \(0, inf\]$",
    ),
    (lambda: ServoConfig(torque_limit_nm=-math.inf), r"^servo\.torque_limit_nm = -inf is out of range"),
    (
        lambda: TrajectoryConfig(direction=(0, 0, 0)),
        r"^trajectory\.direction = \[0\.0, 0\.0, 0\.0\] is the zero vector",
    ),
    (lambda: TrajectoryConfig(direction=(1, 0)), r"^trajectory\.direction must be a list of 3 numbers, got \(1, 0\)$"),  # type: ignore[arg-type]
    (lambda: TrajectoryConfig(direction=(1, math.nan, 0)), r"^trajectory\.direction must be a list of 3 finite"),
    (lambda: TrajectoryConfig(direction=(1, True, 0)), r"^trajectory\.direction must be a list of 3 finite"),
    (lambda: TrajectoryConfig(direction="xyz"), r"^trajectory\.direction must be a list of 3 numbers"),  # type: ignore[arg-type]
    (lambda: TrajectoryConfig(direction={1.0, 2.0, 3.0}), r"^trajectory\.direction must be a list of 3"),  # type: ignore[arg-type]
    (lambda: TrajectoryConfig(duration_s=math.inf), r"^trajectory\.duration_s = inf is out of range"),
    (lambda: TrajectoryConfig(distance_m=1.5), r"^trajectory\.distance_m = 1\.5 is out of range; allowed: \[-1, 1\]$"),
    (
        lambda: ModelErrorConfig(stiffness=-1.0),
        r"^model_error\.stiffness = -1\.0 is out of range; allowed: \[-0\.9, 10\]$",
    ),
    (lambda: TrialConfig(root="floating"), r"^root = 'floating' is not allowed; choose one of free-flyer, planar$"),  # type: ignore[arg-type]
    (lambda: TrialConfig(robot=None), r"^robot must be a string, got None$"),  # type: ignore[arg-type]
    (lambda: TrialConfig(substeps=0), r"^substeps = 0 is out of range; allowed: \[1, 100\]$"),
    (lambda: TrialConfig(substeps=2.0), r"^substeps must be an integer, got 2\.0$"),  # type: ignore[arg-type]
    (
        lambda: TrialConfig(control_period_s=1e-6),
        r"^control_period_s = 1e-06 is out of range; allowed: \[1e-05, 0\.1\]$",
    ),
    (lambda: TrialConfig(controller={}), r"^controller must be a ControllerConfig, got dict: \{\}$"),  # type: ignore[arg-type]
    (lambda: TrialConfig(servo=SensorConfig()), r"^servo must be a ServoConfig, got SensorConfig"),  # type: ignore[arg-type]
    (lambda: TrialConfig(duration_s=1e-4), r"^duration_s = 0\.0001 is shorter than one control period"),
    (
        lambda: TrialConfig(estimator=EstimatorConfig(cutoff_hz=250.0)),
        r"^estimator\.cutoff_hz = 250\.0 is out of range; allowed: \(0, 250\) Hz, below the Nyquist frequency",
    ),
    (
        lambda: TrialConfig(control_period_s=0.05, estimator=EstimatorConfig(cutoff_hz=10.0)),
        r"^estimator\.cutoff_hz = 10\.0 .* \(0, 10\) Hz",
    ),
]


@pytest.mark.parametrize(
    ("build", "message"), DIRECT, ids=[m.lstrip("^").split(" ")[0].replace("\\", "") for _, m in DIRECT]
)
def test_a_bad_value_is_refused_however_the_config_is_built(build: Any, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        build()


def test_inf_means_no_limit_only_where_it_says_so() -> None:
    servo = ServoConfig(rate_limit_radps=math.inf, torque_limit_nm=math.inf)
    controller = ControllerConfig(max_command_radps=math.inf)
    config = TrialConfig(servo=servo, controller=controller)
    data = to_dict(config)
    assert data["servo"]["rate_limit_radps"] == "inf" and data["controller"]["max_command_radps"] == "inf"
    assert from_dict(TrialConfig, data) == config  # the JSON-safe "inf" reads back
    # TOML's own inf, as the CLI's --set reads it
    limited = with_overrides(TrialConfig(), dict([parse_override("servo.torque_limit_nm=inf")]))
    assert limited.servo.torque_limit_nm == math.inf
    with pytest.raises(ParameterError, match=r"^controller\.D_c = inf is out of range"):
        with_overrides(TrialConfig(), dict([parse_override("controller.D_c=inf")]))
    with pytest.raises(ParameterError, match=r"^controller\.D_c must be a number, got 'inf'$"):
        ControllerConfig(D_c="inf")  # type: ignore[arg-type]  # the string is plain data's spelling, not a number
    with pytest.raises(ParameterError, match=r"^controller\.D_c = inf is out of range"):
        from_dict(ControllerConfig, {"D_c": "inf"})


def test_numbers_are_normalised_to_the_field_type() -> None:
    c = ControllerConfig(D_c=5, D_q=np.float32(0.5))  # type: ignore[arg-type]
    assert type(c.D_c) is float and c.D_c == 5.0 and type(c.D_q) is float and c.D_q == 0.5
    s = SensorConfig(seed=np.int64(7))  # type: ignore[arg-type]
    assert type(s.seed) is int and s.seed == 7
    r = ControllerConfig(relaxation=np.bool_(True))  # type: ignore[arg-type]
    assert r.relaxation is True
    t = TrajectoryConfig(direction=np.array([0.0, 2.0, 0.0]))  # type: ignore[arg-type]
    assert t.direction == (0.0, 1.0, 0.0) and all(type(v) is float for v in t.direction)
    assert ControllerConfig(D_c=5) == ControllerConfig(D_c=5.0) and hash(c) == hash(ControllerConfig(D_c=5.0, D_q=0.5))


@pytest.mark.parametrize("direction", [(1.0, 1.0, 0.0), (0.0, -3.0, 4.0), (1e-300, 1e-300, 0.0), (1e308, 1e308, 1e308)])
def test_direction_is_scaled_to_unit_length_and_the_profile_moves_along_it(direction: tuple[float, ...]) -> None:
    traj = TrajectoryConfig(distance_m=0.2, direction=direction)  # type: ignore[arg-type]
    u = np.array(direction) / max(abs(c) for c in direction)
    u /= np.linalg.norm(u)
    np.testing.assert_allclose(traj.direction, u, rtol=1e-15, atol=1e-15)
    assert TrajectoryConfig(direction=traj.direction) == traj  # scaling a unit vector again changes nothing
    profile = QuinticProfile(traj.distance_m, traj.duration_s, traj.direction)  # accepts it as a unit vector
    start = np.array([0.3, -0.1, 0.0])
    np.testing.assert_allclose(profile.position(traj.duration_s, start) - start, 0.2 * u, atol=1e-15)


def test_configs_are_frozen() -> None:
    c = TrialConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.duration_s = 5.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.controller.D_c = -5.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            {"controller": {"Dc": 1.0}},
            r"unknown key controller\.Dc \(did you mean controller\.D_c\?\); valid keys in controller: D_c, D_q",
        ),
        ({"colour": 1}, r"unknown key colour; valid keys: control_period_s"),
        ({"controller": {"D_c": -1.0}}, r"controller\.D_c = -1\.0 is out of range; allowed: \[0, inf\)"),
        ({"duration_s": 0}, r"duration_s = 0\.0 is out of range; allowed: \(0, 3600\]"),
        ({"sensors": {"preset": "noisy"}}, r"sensors\.preset = 'noisy' is not allowed; choose one of ideal, lab"),
        ({"substeps": 1.5}, r"substeps must be an integer"),
        ({"controller": {"D_c": "big"}}, r"controller\.D_c must be a number"),
        ({"controller": 3}, r"controller must be a table"),
        ({"trajectory": {"direction": [1, 0]}}, r"trajectory\.direction must be a list of 3 numbers"),
        ({"robot": "inf"}, None),  # "inf" is read as inf for float fields only: a robot may be called so
    ],
)
def test_bad_data_names_the_key(data: dict, message: str | None) -> None:
    if message is None:
        assert from_dict(TrialConfig, data).robot == "inf"
        return
    with pytest.raises(ParameterError, match=message):
        from_dict(TrialConfig, data)


def test_bad_toml(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[controller\nD_c = 1")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_config(path)
    with pytest.raises(ParameterError, match="not found"):
        load_config(tmp_path / "missing.toml")
    path.write_text('[controller]\nkind = "rigd"\n')
    with pytest.raises(ParameterError, match=r"controller\.kind = 'rigd' is not allowed \(did you mean 'rigid'\?\)"):
        load_config(path)


def test_overrides() -> None:
    c = with_overrides(
        TrialConfig(), dict([parse_override("controller.D_c=2.5"), parse_override("sensors.preset=lab")])
    )
    assert c.controller.D_c == 2.5 and c.sensors.preset == "lab"
    assert parse_override('controller.kind="rigid"') == ("controller.kind", "rigid")
    assert with_overrides(c, {"trajectory.direction": [0, 1, 1]}).trajectory.direction == pytest.approx(
        (0.0, math.sqrt(0.5), math.sqrt(0.5)), rel=1e-15
    )
    with pytest.raises(ParameterError, match=r"unknown key controller\.gain"):
        with_overrides(TrialConfig(), {"controller.gain": 1})
    with pytest.raises(ParameterError, match=r"unknown key controller\.D_C \(did you mean controller\.D_c\?\)"):
        with_overrides(TrialConfig(), {"controller.D_C": 1})
    with pytest.raises(ParameterError, match=r"^controller\.kind = 'rigd' .*did you mean 'rigid'"):
        with_overrides(TrialConfig(), dict([parse_override("controller.kind=rigd")]))
    with pytest.raises(ParameterError, match=r"^substeps must be an integer, got 2\.0$"):
        with_overrides(TrialConfig(), dict([parse_override("substeps=2.0")]))
    with pytest.raises(ParameterError, match="KEY=VALUE"):
        parse_override("controller.D_c")


@pytest.mark.parametrize("bad", [{}, {"duration_s": 1.0}, "spacebot/examples/paper.toml", ControllerConfig()])
def test_run_trial_refuses_anything_but_a_trial_config(bad: Any) -> None:
    with pytest.raises(
        TypeError, match=rf"^run_trial expects a TrialConfig \(or None for the default\), got {type(bad).__name__}: "
    ):
        run_trial(bad)


# Property-based: any value in any field gives a valid config or a ParameterError naming that field.

_ANYTHING = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.integers(min_value=-3, max_value=200),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e-320, 1e308]),  # rare in st.floats alone
    st.floats(min_value=-2.0, max_value=2.0),
    st.floats(min_value=1e-6, max_value=4000.0),
    st.sampled_from(["inf", "-inf", "nan", "", "rigid", "rigd", "lab", "lag", "eq19", "planar", "true"]),
    st.text(max_size=8),
    st.lists(st.one_of(st.floats(), st.integers(-5, 5), st.booleans(), st.text(max_size=2)), max_size=4),
    st.tuples(st.floats(-10, 10), st.floats(-10, 10), st.floats(-10, 10)),
    st.sampled_from([(0, 0, 0), [0.0, -0.0, 0.0], (1e-320, 0.0, 0.0), (1e308, -1e308, 1e308), (1, 2, "3")]),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)


def _edges(f: dataclasses.Field[Any], hint: Any) -> st.SearchStrategy[Any]:
    """Values at the edges of what the field takes: its bounds and just past them, its choices misspelt."""
    if typing.get_origin(hint) is typing.Literal:
        choices = typing.get_args(hint)
        return st.sampled_from([*choices, *(c.upper() for c in choices), *(c[:-1] for c in choices)])
    if hint == tuple[int, ...]:  # rows of the end-point twist
        return st.sampled_from(
            [(), [0, 1, 2], (3, 4, 5), [2, 1], [0, 0], [6], [-1], [0.0], [True], [0, 1, 2, 3, 4, 5, 6]]
        )
    if typing.get_origin(hint) is tuple:
        return st.sampled_from([(0, 0, 0), [0.0, -0.0, 0.0], (5e-324, 0.0, 0.0), (1e308, -1e308, 1e308), (1, 2)])
    if "range" not in f.metadata:
        return _ANYTHING
    lo, hi, _, _ = f.metadata["range"]
    edges = [lo, hi, math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf), lo - 1, hi + 1]
    scalars = [*edges, *(int(e) for e in edges if math.isfinite(e))]
    if _is_number_or_list(hint):
        return st.one_of(st.sampled_from(scalars), st.lists(st.sampled_from(scalars), max_size=5))
    return st.sampled_from(scalars)


def _field_values(cls: type) -> st.SearchStrategy[dict[str, Any]]:
    """A random subset of ``cls``'s scalar fields, each given an arbitrary value or one at its edges."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if not dataclasses.is_dataclass(hints[f.name])}
    return st.fixed_dictionaries(
        {}, optional={name: st.one_of(_edges(f, hints[name]), _ANYTHING) for name, f in fields.items()}
    )


def _assert_valid(config: Any) -> None:
    """Every field of a config that was accepted holds what its type and range promise."""
    hints = typing.get_type_hints(type(config))
    for f in dataclasses.fields(config):
        value, hint = getattr(config, f.name), hints[f.name]
        if dataclasses.is_dataclass(hint):
            assert type(value) is hint
            _assert_valid(value)
        elif typing.get_origin(hint) is typing.Literal:
            assert value in typing.get_args(hint)
        elif hint is bool:
            assert type(value) is bool
        elif hint is str:
            assert type(value) is str
        elif _is_number_or_list(hint):  # one number, or one per item (the beam's modes), each in range
            values = value if type(value) is tuple else (value,)
            assert len(values) >= 1 and all(type(v) is float for v in values), (f.name, value)
            lo, hi, lo_open, hi_open = f.metadata["range"]
            assert all((lo < v if lo_open else lo <= v) and (v < hi if hi_open else v <= hi) for v in values)
        elif hint == tuple[int, ...]:  # distinct rows 0-5 of the end-point twist, increasing
            assert type(value) is tuple and all(type(v) is int and 0 <= v <= 5 for v in value), (f.name, value)
            assert list(value) == sorted(set(value)), (f.name, value)
        elif typing.get_origin(hint) is tuple:
            assert type(value) is tuple and len(value) == 3 and all(type(v) is float for v in value)
            assert all(math.isfinite(v) for v in value)
            if f.name == "direction":  # the trajectory's unit vector (the others are forces and torques)
                assert math.hypot(*value) == pytest.approx(1.0, abs=1e-12)
        else:
            assert type(value) is hint, (f.name, value)
            lo, hi, lo_open, hi_open = f.metadata["range"]
            assert (lo < value if lo_open else lo <= value) and (value < hi if hi_open else value <= hi), (
                f.name,
                value,
            )
    if isinstance(config, TrialConfig):
        assert config.n_steps >= 1 and config.estimator.cutoff_hz < 0.5 / config.control_period_s


def _is_number_or_list(hint: Any) -> bool:
    return typing.get_origin(hint) in (typing.Union, types.UnionType) and float in typing.get_args(hint)


def _fits(hint: Any, value: Any) -> bool:
    """Whether an accepted input was of a kind the field takes: no bool as a number, no float as an int."""
    if _is_number_or_list(hint):
        return _fits(float, value) or isinstance(value, list | tuple | np.ndarray)
    if hint is bool:
        return isinstance(value, bool | np.bool_)
    if hint is int:
        return isinstance(value, int | np.integer) and not isinstance(value, bool)
    if hint is float:
        return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)
    if hint is str or typing.get_origin(hint) is typing.Literal:
        return isinstance(value, str)
    return isinstance(value, list | tuple | np.ndarray)


def _accepted_or_named(build: Any, keys: set[str], prefix: str) -> Any:
    """``build()``: a valid config (returned), or a ParameterError whose message starts with a given key."""
    try:
        config = build()
    except ParameterError as exc:
        named = {f"{prefix}{k}" for k in keys} | {f"unknown key {prefix}{k}" for k in keys}
        named |= {"duration_s", "estimator.cutoff_hz"}  # the rules between fields name one of their fields
        assert any(str(exc).startswith(k + (" " if "unknown" not in k else "")) for k in named), str(exc)
        return None
    _assert_valid(config)
    assert from_dict(type(config), to_dict(config)) == config  # what to_dict writes reads back the same
    hash(config)
    return config


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_any_field_value_gives_a_valid_config_or_a_parameter_error(cls: type, data: st.DataObject) -> None:
    kwargs = data.draw(_field_values(cls))
    section = getattr(cls, "SECTION", "")
    prefix = f"{section}." if section else ""
    if _accepted_or_named(lambda: cls(**kwargs), set(kwargs), prefix) is not None:
        hints = typing.get_type_hints(cls)
        assert all(_fits(hints[k], v) for k, v in kwargs.items()), kwargs
    _accepted_or_named(lambda: from_dict(cls, kwargs), set(kwargs), prefix)


_KEYS = [
    *(f.name for f in dataclasses.fields(TrialConfig) if f.name not in SECTIONS),
    *(f"{s}.{f.name}" for s, c in SECTIONS.items() for f in dataclasses.fields(c)),
]


@settings(max_examples=300, deadline=None)
@given(
    overrides=st.dictionaries(st.sampled_from(_KEYS), _ANYTHING, max_size=4),
    text=st.tuples(st.sampled_from([*_KEYS, "controller.Dc", "nosuch"]), st.text(max_size=10)),
)
def test_any_override_gives_a_valid_config_or_a_parameter_error(
    overrides: dict[str, Any], text: tuple[str, str]
) -> None:
    """The CLI's path: ``--set KEY=VALUE`` with any text, and dotted overrides with any value."""
    _accepted_or_named(lambda: with_overrides(TrialConfig(), overrides), set(overrides), "")
    try:
        key, value = parse_override("=".join(text))
    except ParameterError:
        return
    _accepted_or_named(lambda: with_overrides(TrialConfig(), {key: value}), {key}, "")


def _valid_value(f: dataclasses.Field[Any], hint: Any) -> st.SearchStrategy[Any]:
    if typing.get_origin(hint) is typing.Literal:
        return st.sampled_from(typing.get_args(hint))
    if hint is bool:
        return st.booleans()
    if hint is str:
        return st.just("")
    if hint == tuple[int, ...]:
        return st.sets(st.integers(0, 5)).map(lambda rows: tuple(sorted(rows)))
    if typing.get_origin(hint) is tuple:
        c = st.floats(-1e6, 1e6)
        return st.tuples(c, c, c).filter(lambda v: any(x != 0.0 for x in v))
    lo, hi, lo_open, hi_open = f.metadata["range"]
    if hint is int:
        return st.integers(int(lo) + lo_open, int(min(hi, 2**63 - 1)) - hi_open)
    finite_hi = hi if math.isfinite(hi) else 1e12
    values = st.floats(lo, finite_hi, exclude_min=lo_open, exclude_max=hi_open and math.isfinite(hi))
    return st.one_of(values, st.just(math.inf)) if math.isinf(hi) and not hi_open else values


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
@settings(max_examples=100, deadline=None)
@given(data=st.data())
def test_every_value_in_range_is_accepted(cls: type, data: st.DataObject) -> None:
    """The other side of validation: nothing the ranges allow is refused (a trial: at least one period long)."""
    hints = typing.get_type_hints(cls)
    fields = [f for f in dataclasses.fields(cls) if not dataclasses.is_dataclass(hints[f.name])]
    kwargs = {f.name: data.draw(_valid_value(f, hints[f.name]), label=f.name) for f in fields}
    if cls is TrialConfig:
        assume(round(kwargs["duration_s"] / kwargs["control_period_s"]) >= 1)
        assume(EstimatorConfig().cutoff_hz < 0.5 / kwargs["control_period_s"])
    _assert_valid(cls(**kwargs))
