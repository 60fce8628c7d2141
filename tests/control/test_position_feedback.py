"""End-point position feedback (``controller.position_gain_per_s``) and the motion capture it reads.

The law is given ẋ_e^d + K_p (x_e^d − x̂_e) (:func:`spacebot.control.end_point_feedback.position_feedback`), x̂_e the control
model's end point at the motion capture's base pose and the encoders' φ_m (:meth:`Controller.end_point`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from spacebot.control.controller import Controller
from spacebot.control.end_point_feedback import position_feedback
from spacebot.errors import ParameterError
from spacebot.sim import engine
from spacebot.sim.build import build_trial
from spacebot.sim.config import TrialConfig, robot_config, with_overrides
from spacebot.sim.engine import run_compiled
from spacebot.sim.loop import run_python
from spacebot.sim.sensors import ChannelNoise, MocapParams, SensorParams, SensorSuite, preset
from spacebot.sim.setup import TrialSetup
from tests.conftest import assert_engines_agree, random_state, require_compiled

GAIN = "controller.position_gain_per_s"


def _regulation(
    gain_per_s: float, offset_m: np.ndarray, run: object = run_python, **overrides: object
) -> tuple[TrialSetup, np.ndarray]:
    """The idealised plant holding still (a zero move), the goal ``offset_m`` away from the end point:
    the setup after the run and the error x_e^d − x_e over the task rows (x, y), one row per instant."""
    config = with_overrides(
        TrialConfig(), {"duration_s": 2.0, "trajectory.distance_m": 0.0, GAIN: gain_per_s, **overrides}
    )
    s = build_trial(config)
    s.x_des_next = s.x_des_next + offset_m
    run(s, None, None)  # type: ignore[operator]
    error = s.x_des_next[:, :2] - s.log.arrays["x_e"][:, :2]
    return s, error


OFFSET = np.array([4e-3, -3e-3, 0.0])
"""The goal's offset from the end point in the regulation trials [m]: 5 mm."""


@pytest.mark.slow
@pytest.mark.parametrize(("feedback", "tolerance"), [("true", 0.01), ("estimated", 0.01)])
def test_error_decays_at_the_gain(feedback: str, tolerance: float) -> None:
    """ė = −K_p e where the law realises the task velocity (eq. 18 with φ̇_f fed back; x̂_e = x_e with
    exact sensors, the end point not depending on φ_f): log |e| falls with slope −K_p (fitted over
    0.1-2 s), a straight line (residual below 1 %), along the offset, from e(0) = the offset."""
    gain = 2.0
    s, error = _regulation(gain, OFFSET, **{"controller.feedback": feedback})
    t = np.arange(s.n_rows) * s.config.control_period_s
    norm = np.linalg.norm(error, axis=1)
    assert norm[0] == pytest.approx(5e-3, rel=1e-6)
    fit = t > 0.1
    line = np.polyfit(t[fit], np.log(norm[fit]), 1)
    assert line[0] == pytest.approx(-gain, rel=tolerance), line[0]
    assert np.abs(np.log(norm[fit]) - np.polyval(line, t[fit])).max() < 0.01  # an exponential
    direction = error[fit] / norm[fit, None]
    assert np.allclose(direction, OFFSET[:2] / np.linalg.norm(OFFSET[:2]), atol=0.01)


@pytest.mark.slow
def test_rigid_law_decays_roughly_at_the_gain() -> None:
    """Eq. (25) ignores the appendage (its J_g is the locked robot's, no J_gf φ̇_f), so the end point carries
    the vibration the correction excites: e(t) follows e0 exp(−K_p t) within 4 % of e0, not exactly."""
    gain = 2.0
    s, error = _regulation(gain, OFFSET, **{"controller.kind": "rigid"})
    t = np.arange(s.n_rows) * s.config.control_period_s
    norm = np.linalg.norm(error, axis=1) / np.linalg.norm(OFFSET)
    assert np.abs(norm - np.exp(-gain * t)).max() < 0.04
    assert norm[-1] < 0.05


@pytest.mark.slow
def test_no_gain_no_correction() -> None:
    """K_p = 0: the offset goal is ignored (the paper's law only sees ẋ_e^d = 0), the end point stays put."""
    _, error = _regulation(0.0, OFFSET)
    assert np.abs(error - error[0]).max() < 1e-9


def test_position_feedback_rows() -> None:
    """The linear task rows get K_p (x_e^d − x̂_e), the angular rows of a 6-D task keep ẋ_e^d."""
    xdot = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    x_des, x_hat = np.array([1.0, 2.0, 3.0]), np.array([0.5, 2.5, 3.0])
    out = position_feedback(xdot, x_des, x_hat, 2.0, (0, 1, 2, 3, 4, 5))
    assert np.allclose(out, [1.1, -0.8, 0.3, 0.4, 0.5, 0.6])
    assert np.allclose(position_feedback(xdot[:2], x_des, x_hat, 2.0, (0, 1)), [1.1, -0.8])
    assert np.allclose(position_feedback(xdot[:1], x_des, x_hat, 2.0, (1,)), [0.1 - 1.0])


def test_end_point_is_the_plants_at_the_true_pose(robot, rng) -> None:  # type: ignore[no-untyped-def]
    """At the true base pose and φ_m (φ_f = 0) the control model's x̂_e is the plant's end point, for a
    random configuration (the model's kinematics are the robot's), on both roots."""
    config = TrialConfig()
    for root in ("free-flyer", "planar"):
        s = build_trial(with_overrides(config, {"root": root}))
        r = s.robot
        q, _ = random_state(r, rng)
        q[r.app_q] = 0.0
        data = r.model.createData()
        pin.framesForwardKinematics(r.model, data, q)
        M = data.oMi[1]
        controller: Controller = s.controller
        x_hat = controller.end_point(M.translation, pin.rpy.matrixToRpy(M.rotation), q[r.arm_q])
        assert np.allclose(x_hat, data.oMf[r.end_point_frame_id].translation, atol=1e-12), root
    del robot


def test_mocap_rate_latency_and_hold() -> None:
    """The lab preset's frames: 100 Hz, held over 5 periods of 2 ms, used 4 ms after they are taken; each
    frame's true pose is the plant's at its instant; frame 0 before the first arrives."""
    params = preset("lab").mocap
    assert (params.rate_hz, params.latency_s) == (100.0, 0.004)
    dt, n = 0.002, 2000
    table = SensorSuite(preset("lab"), seed=3, control_period_s=dt).mocap_table(n)
    k = np.arange(n)
    expected = np.where(k < 2, 0, 5 * ((k - 2) // 5))
    assert np.array_equal(table.source, expected)
    # the noise is one draw per frame: constant while held, new at each frame
    frames = table.noise[table.source > np.roll(table.source, 1)]
    assert len(frames) == n // 5 - 1
    same = table.source == np.roll(table.source, 1)
    assert np.array_equal(table.noise[same][1:], np.roll(table.noise, 1, axis=0)[same][1:])
    # the std per channel, over the frames (400 draws each of 3 values: the estimate within 8 %)
    held = table.noise[np.r_[True, ~same[1:]]]
    assert held[:, :3].std() == pytest.approx(1e-4, rel=0.08)
    assert held[:, 3:].std() == pytest.approx(math.radians(0.05), rel=0.08)


def test_mocap_any_rate_is_causal() -> None:
    """A rate that does not divide the control rate (240 Hz) and a latency: every held frame was taken at
    least ``latency_s`` before it is used, and the newest such frame is the one held."""
    mocap = MocapParams(position=ChannelNoise(std=1e-4), rate_hz=240.0, latency_s=0.005)
    dt, n = 0.002, 3000
    table = SensorSuite(SensorParams(mocap=mocap), seed=1, control_period_s=dt).mocap_table(n)
    t, period = np.arange(n) * dt, 1.0 / 240.0
    frame = np.floor((t - 0.005) / period + 1e-9)
    assert np.all(table.source <= np.arange(n))
    later = frame >= 0
    taken = frame[later] * period
    assert np.all(table.source[later] * dt <= taken + 1e-12)  # the instant at or before the frame's
    assert np.all(taken - table.source[later] * dt < dt)
    assert np.all(taken + 0.005 <= t[later] + 1e-12)  # available when used
    assert np.all(taken + period + 0.005 > t[later])  # and the newest available


def test_mocap_read_and_ideal() -> None:
    """A reading is value + offset + noise, quantised; the ideal preset reads the current pose exactly."""
    mocap = MocapParams(position=ChannelNoise(offset=1e-3, quantum=1e-4), attitude=ChannelNoise(std=1e-3))
    suite = SensorSuite(SensorParams(mocap=mocap))
    noise = np.array([0.0, 0.0, 0.0, 1e-3, -2e-3, 0.0])
    position, rpy = suite.mocap_read(np.array([0.10004, 0.2, -0.3]), np.array([0.1, 0.2, 0.3]), noise)
    assert np.allclose(position, [0.1010, 0.2010, -0.2990], rtol=0, atol=1e-12)  # 0.10104 rounds to 0.1010
    assert np.allclose(rpy, [0.101, 0.198, 0.3])
    ideal = SensorSuite(preset("ideal")).mocap_table(50)
    assert np.array_equal(ideal.source, np.arange(50)) and not ideal.noise.any()


def test_mocap_leaves_the_other_channels_stream() -> None:
    """The frames come from a stream of their own: the five channels' table is default_rng(seed)'s, whatever
    the motion capture and whether its table is drawn before, after or not at all."""
    lab = preset("lab")
    plain = dataclasses.replace(lab, mocap=MocapParams())
    reference = SensorSuite(plain, seed=11).noise_table(300, 3, 1)
    suite = SensorSuite(lab, seed=11)
    suite.mocap_table(300)
    assert np.array_equal(suite.noise_table(300, 3, 1), reference)
    # the stream itself: the first draws of a default_rng(seed) scaled by the first channel that draws
    first = np.random.default_rng(11).standard_normal(1)[0] * lab.gyro_angle.std
    assert reference[0, 6] == first


def test_zero_gain_trial_ignores_the_mocap() -> None:
    """K_p = 0: a lab trial is the same, bit for bit, whatever the motion capture (its draws and FK skipped)."""
    base = with_overrides(TrialConfig(), {"duration_s": 0.3, "sensors.preset": "lab"})
    s1 = build_trial(base)
    run_python(s1, None, None)
    s2 = build_trial(base)
    s2.mocap = s2.mocap._replace(noise=s2.mocap.noise + 1.0, source=np.zeros_like(s2.mocap.source))
    s2.x_des_next = s2.x_des_next + 1.0
    run_python(s2, None, None)
    for name, array in s1.log.arrays.items():
        assert np.array_equal(array, s2.log.arrays[name]), name


def test_gain_is_validated() -> None:
    """K_p < 0 is refused naming the key; a mocap with a negative rate or a drift is refused."""
    with pytest.raises(ParameterError, match=r"controller\.position_gain_per_s"):
        with_overrides(TrialConfig(), {GAIN: -1.0})
    with pytest.raises(ParameterError, match=r"controller\.position_gain_per_s"):
        with_overrides(TrialConfig(), {GAIN: math.nan})
    with pytest.raises(ParameterError, match="rate_hz"):
        MocapParams(rate_hz=-1.0)
    with pytest.raises(ParameterError, match="drift"):
        MocapParams(position=ChannelNoise(drift_per_sqrt_s=1e-6))
    assert with_overrides(TrialConfig(), {GAIN: 2.0}).controller.position_gain_per_s == 2.0


# ---------------------------------------------------------------------------------------------
# the compiled engine


@pytest.mark.slow
def test_compiled_regulation_agrees() -> None:
    """The offset-goal regulation of test_error_decays_at_the_gain, in both engines, to 1e-9."""
    require_compiled()
    python, _ = _regulation(2.0, OFFSET, **{"controller.kind": "rigid"})
    compiled, _ = _regulation(2.0, OFFSET, run_compiled, **{"controller.kind": "rigid"})
    assert_engines_agree(compiled.trial(), python.trial(), "regulation")


def test_compiled_default_experiment_agrees() -> None:
    """The default experiment (beam plant, velocity loop, lab sensors with the motion capture) with K_p > 0."""
    require_compiled()
    config = with_overrides(robot_config("paper"), {"duration_s": 1.0, GAIN: 3.0, "sensors.seed": 4})
    python = build_trial(config)
    run_python(python, None, None)
    compiled = build_trial(config)
    run_compiled(compiled, None, None)
    assert_engines_agree(compiled.trial(), python.trial(), "default experiment, K_p = 3")


@pytest.mark.parametrize(
    ("robot", "overrides"),
    [
        ("orbit-panda", {"sensors.preset": "servicer"}),  # a 6-D task (angular rows uncorrected), 10 Hz frames
        ("paper", {"root": "planar", "plant.appendage": "virtual-joint"}),  # x, y and the yaw of the planar root
    ],
)
def test_compiled_agrees_on_other_robots(robot: str, overrides: dict[str, object]) -> None:
    """K_p > 0 on the 6-D Panda servicer with its sensors and on the planar root, both engines to 1e-9."""
    require_compiled()
    config = with_overrides(robot_config(robot), {"duration_s": 0.5, GAIN: 2.0, **overrides})
    python = build_trial(config)
    run_python(python, None, None)
    compiled = build_trial(config)
    run_compiled(compiled, None, None)
    assert_engines_agree(compiled.trial(), python.trial(), f"{robot} {overrides}")


def test_compiled_twins(rng) -> None:  # type: ignore[no-untyped-def]
    """Controller.end_point and the motion capture's read, each against its C++ twin."""
    require_compiled()
    core = engine.load_core()
    config = with_overrides(robot_config("paper"), {GAIN: 2.0, "duration_s": 0.1})
    for kind in ("simultaneous", "rigid"):
        s = build_trial(with_overrides(config, {"controller.kind": kind}))
        twin = core.twins.Controller(engine.control_spec(s), s.config.control_period_s)
        r = s.controller.model_robot
        for _ in range(5):
            position, rpy, phi_m = rng.normal(0, 0.3, 3), rng.normal(0, 0.5, 3), rng.uniform(-1, 1, r.n_arm)
            want = s.controller.end_point(position, rpy, phi_m)
            assert np.allclose(twin.end_point(position, rpy, phi_m), want, rtol=0, atol=1e-14)
    sensors = core.twins.Sensors(engine.sensor_spec(s), s.n_rows, s.robot.n_arm, len(s.measured), 0.002)
    for k in (0, 7, 49):
        position, rpy = rng.normal(0, 0.3, 3), rng.normal(0, 0.5, 3)
        got = sensors.mocap(k, position, rpy)
        want = s.sensors.mocap_read(position, rpy, s.mocap.noise[k])
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
