"""Each C++ function of the compiled loop that has a Python twin, compared alone, so a failure names the function.

The twins (``spacebot.sim._loop._core.twins``) are built from the same typed specs the whole loop gets
(:func:`spacebot.sim.engine.loop_spec` and its parts) and fed the same inputs as the Python functions:
base elimination (eq. 6-11, :func:`spacebot.dynamics.coupled_dynamics`), each law (eq. 17, 18, 25 and
their pseudo-inverses, :mod:`spacebot.control`), the eq. (19) estimator step, the observer step and
one RK4 step of the plant. Whole trials are compared in tests/sim/test_compiled*.py. Also here: the
boundary itself (typed fields, the text form, the logged arrays) and the build stamp.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import get_args

import numpy as np
import pinocchio as pin
import pytest

import spacebot
from spacebot import control
from spacebot.dynamics import coupled_dynamics, null_space_authority, null_space_gamma_gradient
from spacebot.errors import SpacebotError
from spacebot.estimator import AppendageEstimator
from spacebot.model.registry import get_robot
from spacebot.sim import engine, extension
from spacebot.sim.build import build_trial
from spacebot.sim.config import (
    ControllerKind,
    EstimatorKind,
    Feedback,
    NullSpace,
    RateReference,
    RootJoint,
    ServoModel,
    TrialConfig,
    with_overrides,
)
from spacebot.sim.log import ENGINE_FIELDS, engine_widths
from spacebot.sim.run import run_trial
from spacebot.sim.setup import TrialSetup, default_config
from tests.conftest import ideal_config, random_state, require_compiled

RTOL = 1e-11
"""Norm-wise relative difference allowed between a C++ function and its twin on one call."""


@pytest.fixture(autouse=True)
def compiled() -> None:
    require_compiled()


@pytest.fixture(scope="module")
def core():  # type: ignore[no-untyped-def]
    return engine.load_core()


def _random_input(rng: np.random.Generator, r: spacebot.SpaceRobot, ctrl: control.Controller) -> control.ControlInput:
    """A control input near the controller's initial configuration: attitude, arm angles and rates, φ̇_f, ẋ_e^d."""
    return control.ControlInput(
        rng.uniform(-0.2, 0.2, 3),
        r.initial_arm_angles_rad + rng.uniform(-0.3, 0.3, r.n_arm),
        rng.uniform(-0.3, 0.3, r.n_arm),
        rng.uniform(-0.3, 0.3, r.n_app),
        rng.uniform(-0.05, 0.05, len(ctrl.task_rows)),
    )


def _close(cpp: np.ndarray, py: np.ndarray, function: str, rtol: float = RTOL) -> None:
    """|cpp − py| ≤ rtol |py| (norm-wise), the message naming the C++ function and its twin."""
    cpp, py = np.asarray(cpp, dtype=float), np.asarray(py, dtype=float)
    assert cpp.shape == py.shape, f"{function}: shape {cpp.shape}, its Python twin's {py.shape}"
    diff, scale = float(np.linalg.norm(cpp - py)), float(np.linalg.norm(py))
    assert diff <= rtol * max(scale, 1e-300), f"{function}: |C++ − Python| = {diff:.3e} against |Python| = {scale:.3e}"


def _setup(config: TrialConfig, robot: spacebot.SpaceRobot) -> TrialSetup:
    return build_trial(config, robot, "compiled")


@pytest.fixture(scope="module")
def chains(tmp_path_factory: pytest.TempPathFactory) -> dict[int, spacebot.SpaceRobot]:
    from spacebot.apps.bench import chain_robot

    folder = tmp_path_factory.mktemp("chains")
    return {n: chain_robot(n, folder) for n in (2, 4)}


def _robots(chains: dict[int, spacebot.SpaceRobot]) -> dict[str, tuple[spacebot.SpaceRobot, TrialConfig]]:
    """The robots the components meet: the paper's (both roots), chains (Ĥ_fm wide and tall), the Panda (6-D task)."""
    return {
        "paper": (spacebot.load_robot(), ideal_config()),
        "paper-planar": (spacebot.load_robot(root="planar"), ideal_config(root="planar")),
        "chain2": (chains[2], ideal_config()),
        "chain4": (chains[4], ideal_config()),
        "orbit-panda": (get_robot("orbit-panda"), default_config("orbit-panda")),
    }


ROBOTS = ("paper", "paper-planar", "chain2", "chain4", "orbit-panda")


@pytest.fixture(scope="module")
def robots(chains: dict[int, spacebot.SpaceRobot]) -> dict[str, tuple[spacebot.SpaceRobot, TrialConfig]]:
    return _robots(chains)


# --------------------------------------------------------------------------------------------------
# Base elimination, eq. (6)-(11)


@pytest.mark.parametrize("name", ROBOTS)
def test_coupled_dynamics(name: str, robots, core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Controller.coupled_dynamics (C++) is dynamics.coupled_dynamics: Ĥ (eq. 7), ĉ (eq. 8), J_g (eq. 10)."""
    robot, config = robots[name]
    s = _setup(config, robot)
    model_robot = s.controller.model_robot
    twin = core.twins.Controller(engine.control_spec(s), config.control_period_s)
    for _ in range(4):
        q, v = random_state(model_robot, rng)
        twin.set_state(q, v)
        twin.coupled_dynamics(zero_momentum=False)
        dyn = coupled_dynamics(model_robot, q, v)
        _close(twin.H_hat, dyn.H_hat, "Controller.coupled_dynamics: H_hat (eq. 7)")
        _close(twin.c_hat, dyn.c_hat, "Controller.coupled_dynamics: c_hat (eq. 8)")
        _close(twin.J_g, dyn.J_g, "Controller.coupled_dynamics: J_g (eq. 10)")


@pytest.mark.parametrize("name", ["paper", "paper-planar", "orbit-panda"])
def test_zero_momentum_base_velocity(name: str, robots, core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """With zero momentum the C++ model's base velocity makes the total momentum vanish (upper row of eq. 4),
    and Ĥ, ĉ at that velocity are the Python twin's."""
    robot, config = robots[name]
    s = _setup(config, robot)
    model_robot = s.controller.model_robot
    twin = core.twins.Controller(engine.control_spec(s), config.control_period_s)
    q, v = random_state(model_robot, rng)
    twin.set_state(q, v)
    twin.coupled_dynamics(zero_momentum=True)
    v_zero = twin.v
    np.testing.assert_array_equal(v_zero[model_robot.n_base :], v[model_robot.n_base :])
    data = model_robot.model.createData()
    momentum = pin.computeCentroidalMomentum(model_robot.model, data, q, v_zero).vector
    H = pin.crba(model_robot.model, data, q)
    scale = float(np.linalg.norm(np.triu(H) + np.triu(H, 1).T) * np.linalg.norm(v))
    assert np.linalg.norm(momentum) <= 1e-12 * scale, "Controller.coupled_dynamics(zero_momentum): momentum left"
    dyn = coupled_dynamics(model_robot, q, v_zero)
    _close(twin.c_hat, dyn.c_hat, "Controller.coupled_dynamics(zero_momentum): c_hat (eq. 8)")


def test_model_state_is_eq_20_21(robots, core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Controller.model_state: the gyroscope's attitude as the base rotation, φ_m in q, φ_f = 0 (eq. 20-21)."""
    robot, config = robots["orbit-panda"]
    s = _setup(config, robot)
    r = s.controller.model_robot
    twin = core.twins.Controller(engine.control_spec(s), config.control_period_s)
    attitude = rng.uniform(-0.4, 0.4, 3)
    phi_m, phidot_m, phidot_f = rng.uniform(-1, 1, r.n_arm), rng.uniform(-1, 1, r.n_arm), rng.uniform(-1, 1, r.n_app)
    q, v = twin.model_state(attitude, phi_m, phidot_m, phidot_f)
    R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    _close(R, pin.rpy.rpyToMatrix(*attitude), "Controller.model_state: base rotation", rtol=1e-14)
    np.testing.assert_array_equal(q[r.arm_q], phi_m)
    np.testing.assert_array_equal(q[r.app_q], 0.0)
    np.testing.assert_array_equal(v[r.arm_v], phidot_m)
    np.testing.assert_array_equal(v[r.app_v], phidot_f)


# --------------------------------------------------------------------------------------------------
# The laws, eq. (17), (18), (25), and their pseudo-inverses


def _law_inputs(robot: spacebot.SpaceRobot, rng: np.random.Generator, n_rows: int):  # type: ignore[no-untyped-def]
    q, v = random_state(robot, rng)
    dyn = coupled_dynamics(robot, q, v)
    return dyn, rng.uniform(-0.3, 0.3, robot.n_arm), rng.uniform(-0.3, 0.3, robot.n_app), rng.uniform(-0.1, 0.1, n_rows)


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("relaxation", [False, True])
def test_laws(name: str, relaxation: bool, robots, core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Laws.rigid, .suppression, .simultaneous (C++) are control.rigid_control (eq. 25), suppression_control
    (eq. 17) and simultaneous_control (eq. 18), with and without the lower-priority relaxation."""
    robot, config = robots[name]
    cfg = with_overrides(
        config, {"controller.relaxation": relaxation, "controller.relaxation_gamma": 0.5, "controller.D_q": 0.7}
    ).controller
    dt = config.control_period_s
    rows = list(build_trial(config, robot).controller.task_rows)
    laws = core.twins.Laws(engine.law_spec(cfg), dt)
    for _ in range(4):
        dyn, phidot_m, phidot_f, xdot = _law_inputs(robot, rng, len(rows))
        J_gm, J_gf = dyn.J_gm[rows], dyn.J_gf[rows]
        rigid = robot.locked()
        dyn_rigid = coupled_dynamics(rigid, rigid.initial_configuration(), np.zeros(rigid.model.nv))
        _close(
            laws.rigid(dyn_rigid.J_gm[rows], xdot),
            control.rigid_control(dyn_rigid, xdot, cfg, rows),
            "Laws.rigid (eq. 25)",
        )
        _close(
            laws.suppression(dyn.H_hat_fm, dyn.c_hat_f, phidot_m, phidot_f),
            control.suppression_control(dyn, phidot_m, phidot_f, dt, cfg),
            "Laws.suppression (eq. 17)",
        )
        _close(
            laws.simultaneous(J_gm, J_gf, dyn.H_hat_fm, dyn.c_hat_f, phidot_m, phidot_f, xdot, H_hat_f=dyn.H_hat_f),
            control.simultaneous_control(dyn, phidot_m, phidot_f, xdot, dt, cfg, rows),
            "Laws.simultaneous (eq. 18)",
        )


@pytest.mark.parametrize("reference", ["command", "measured"])
@pytest.mark.parametrize("name", ["paper", "orbit-panda"])
def test_controller_rate_reference(name: str, reference: str, robots, core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Controller.law (C++) is control.Controller.law over successive calls: eq. (16)-(17) on the previous
    command (rate_reference = command; the measured rate at the first call) or on the measured rate."""
    robot, config = robots[name]
    s = _setup(with_overrides(config, {"controller.rate_reference": reference}), robot)
    r, ctrl = s.controller.model_robot, s.controller
    twin = core.twins.Controller(engine.control_spec(s), config.control_period_s)
    previous = None
    for _ in range(3):
        inp = _random_input(rng, r, ctrl)
        attitude, phi_m, phidot_m, phidot_f, xdot = inp[:5]
        dyn = ctrl.dynamics(inp)
        want = ctrl.law(dyn, inp)
        twin.model_state(attitude, phi_m, phidot_m, phidot_f)
        twin.coupled_dynamics(zero_momentum=True)
        _close(twin.law(phidot_m, phidot_f, xdot), want, f"Controller.law ({reference})")
        ref = phidot_m if reference == "measured" or previous is None else previous
        rows = list(ctrl.task_rows)
        literal = control.simultaneous_control(dyn, ref, phidot_f, xdot, config.control_period_s, ctrl.cfg, rows)
        _close(want, literal, f"Controller.law: eq. (18) on the {reference} reference")
        previous = want


@pytest.mark.parametrize("name", ROBOTS)
def test_authority_gradient(name: str, robots, core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Controller.authority_at and .authority_gradient (C++) are dynamics.null_space_authority and
    null_space_gamma_gradient (γ of the exact projector, its central differences on the manifold)."""
    robot, config = robots[name]
    s = _setup(config, robot)
    model_robot, rows = s.controller.model_robot, tuple(s.controller.task_rows)
    twin = core.twins.Controller(engine.control_spec(s), config.control_period_s)
    data = model_robot.model.createData()
    for _ in range(3):
        q, v = random_state(model_robot, rng)
        twin.set_state(q, v)
        _close(np.array([twin.authority_at(q)]), np.array([null_space_authority(model_robot, q, rows)]),
               "Controller.authority_at (dynamics.null_space_authority)")  # fmt: skip
        _close(twin.authority_gradient(), null_space_gamma_gradient(model_robot, data, q, rows),
               "Controller.authority_gradient (dynamics.null_space_gamma_gradient)", rtol=1e-8)  # fmt: skip


@pytest.mark.parametrize("name", ["paper", "chain2", "orbit-panda"])
def test_authority_law(name: str, robots, core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Laws.authority and .simultaneous with the authority term (C++) are control.authority_acceleration and
    simultaneous_control; Controller.law with null_space = authority is control.Controller.law."""
    robot, config = robots[name]
    config = with_overrides(
        config,
        {
            "controller.null_space": "authority",
            "controller.authority_gamma": 1.0,
            "controller.authority_gain_radps2": 3.0,
        },
    )
    cfg, dt = config.controller, config.control_period_s
    laws = core.twins.Laws(engine.law_spec(cfg), dt)
    rows = list(build_trial(config, robot).controller.task_rows)
    for gamma in (0.0, 0.3, 0.99):
        grad = rng.normal(size=robot.n_arm)
        _close(laws.authority(gamma, grad), control.authority_acceleration(gamma, grad, cfg), "Laws.authority")
        dyn, phidot_m, phidot_f, xdot = _law_inputs(robot, rng, len(rows))
        extra = control.authority_acceleration(gamma, grad, cfg)
        _close(
            laws.simultaneous(
                dyn.J_gm[rows], dyn.J_gf[rows], dyn.H_hat_fm, dyn.c_hat_f, phidot_m, phidot_f, xdot, extra, dyn.H_hat_f
            ),
            control.simultaneous_control(dyn, phidot_m, phidot_f, xdot, dt, cfg, rows, extra),
            "Laws.simultaneous with the authority term",
        )
    s = _setup(config, robot)
    r, ctrl = s.controller.model_robot, s.controller
    twin = core.twins.Controller(engine.control_spec(s), dt)
    for _ in range(3):
        inp = _random_input(rng, r, ctrl)
        attitude, phi_m, phidot_m, phidot_f, xdot = inp[:5]
        dyn = ctrl.dynamics(inp)
        ref = ctrl.reference_rate(phidot_m)
        want = ctrl.law(dyn, inp)
        twin.model_state(attitude, phi_m, phidot_m, phidot_f)
        twin.coupled_dynamics(zero_momentum=True)
        _close(twin.law(phidot_m, phidot_f, xdot), want, "Controller.law (null_space = authority)", rtol=1e-9)
        paper = control.simultaneous_control(dyn, ref, phidot_f, xdot, dt, cfg, list(ctrl.task_rows))
        assert np.linalg.norm(want - np.clip(paper, -cfg.max_command_radps, cfg.max_command_radps)) > 1e-6


@pytest.mark.parametrize("shape", [(1, 3), (2, 3), (3, 7), (6, 7)])
def test_damped_pinv(shape: tuple[int, int], core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Laws.damped_pinv is control.damped_pinv, away from singularities and inside the damped band."""
    laws = core.twins.Laws(engine.law_spec(ideal_config().controller), 0.002)
    for scale in (1.0, 1e-3):  # the second: σ_min below the threshold, the damping active
        J = rng.standard_normal(shape)
        J[-1] = J[0] + scale * rng.standard_normal(shape[1]) if shape[0] > 1 else scale * J[-1]
        _close(laws.damped_pinv(J, 0.02, 0.02), control.damped_pinv(J, 0.02, 0.02), f"Laws.damped_pinv {shape}")


@pytest.mark.parametrize("shape", [(1, 3), (2, 3), (4, 3)])
def test_row_and_suppression_pinv(shape: tuple[int, int], core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Laws.row_pinv and .suppression_pinv are control's (wide, a row, tall Ĥ_fm)."""
    laws = core.twins.Laws(engine.law_spec(ideal_config().controller), 0.002)
    h = rng.standard_normal(shape)
    _close(laws.row_pinv(h), control.row_pinv(h), f"Laws.row_pinv {shape}")
    _close(laws.suppression_pinv(h), control.suppression_pinv(h), f"Laws.suppression_pinv {shape}")


# --------------------------------------------------------------------------------------------------
# Estimator (eq. 19) and observer


@pytest.mark.parametrize("order", [1, 2])
def test_estimator_update(order: int, core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Estimator.update is AppendageEstimator.update step by step (eq. 19, the filtered difference), and reset."""
    stiffness = np.array([1.3, 0.4, 2.2])
    py = AppendageEstimator(stiffness, 0.002, 6.0, order=order)
    cpp = core.twins.Estimator(engine.estimator_spec(py, np.arange(3)))
    torques = np.cumsum(rng.normal(0, 1e-3, (60, 3)), axis=0)
    for k, tau in enumerate(torques):
        if k == 40:
            py.reset()
            cpp.reset()
        phi_py, phidot_py = py.update(tau)
        phi_cpp, phidot_cpp = cpp.update(tau)
        _close(phi_cpp, phi_py, f"Estimator.update: phi_f (eq. 19), step {k}", rtol=1e-15)
        _close(phidot_cpp, phidot_py, f"Estimator.update: phidot_f, step {k}")
    assert np.abs(phidot_py).max() > 0.0


@pytest.mark.parametrize("name", ["paper", "orbit-ur5"])
def test_observer_update(name: str, core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Observer.update and .set_inertia are ModalObserver's: the state, the covariance, the discretisation."""
    robot = spacebot.load_robot() if name == "paper" else get_robot(name)
    config = ideal_config() if name == "paper" else default_config(name)
    overrides = {"estimator.kind": "observer", "sensors.preset": "lab", "plant.appendage": "virtual-joint"}
    s = _setup(with_overrides(config, overrides), robot)
    obs = s.observer
    assert obs is not None
    cpp = core.twins.Observer(engine.observer_spec(s), robot.n_app, obs.m, robot.n_arm, config.control_period_s)
    dyn = coupled_dynamics(robot, robot.initial_configuration(), np.zeros(robot.model.nv))
    for k in range(12):
        y = rng.normal(0.0, 0.02, obs.m)
        if k == 0:  # the first reading: correction only
            args: dict[str, np.ndarray] = {}
        else:
            q, v = random_state(robot, rng)
            dyn = coupled_dynamics(robot, q, v)
            args = {"arm_accel": rng.normal(0, 0.1, robot.n_arm), "coupling": dyn.H_hat_fm, "c_hat_f": dyn.c_hat_f}
        x_py = obs.update(y, **args)
        x_cpp = cpp.update(y, **args)
        for got, want, what in zip(x_cpp, x_py, ("phi_f", "phidot_f"), strict=True):
            _close(got, want, f"Observer.update: {what}, step {k}", rtol=1e-10)
        _close(cpp.P, obs.P, f"Observer.update: P, step {k}", rtol=1e-10)
        obs.set_inertia(dyn.H_hat_f)
        cpp.set_inertia(dyn.H_hat_f)
        for what in ("F", "G", "Q"):
            _close(getattr(cpp, what), getattr(obs, what), f"Observer.set_inertia: {what}", rtol=1e-10)


# --------------------------------------------------------------------------------------------------
# The plant: one RK4 step


PLANT_CASES = {
    "ideal": {},
    "lag": {"servo.model": "lag"},
    "torque-limit": {"servo.torque_limit_nm": 0.02, "servo.rate_limit_radps": 0.3},
    "substeps": {"substeps": 3},
    "velocity-loop": {"servo.model": "velocity-loop"},
    "velocity-loop-saturated": {"servo.model": "velocity-loop", "servo.motor_torque_nm": 2e-4},
    "drift": {"plant.base_force_n": [0.02, -0.01, 0.005], "plant.base_torque_nm": [1e-3, -2e-3, 3e-3]},
}


@pytest.mark.parametrize("case", list(PLANT_CASES))
@pytest.mark.parametrize("name", ["paper", "paper-planar", "chain4", "orbit-panda"])
def test_plant_step(case: str, name: str, robots, core, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Plant.step (C++) is Plant.step: one control period of RK4 on the manifold, with the servo and its limits."""
    model, config = robots[name]
    s = _setup(with_overrides(config, PLANT_CASES[case]), model)
    robot = s.robot  # the plant's (the servicer's: its panels as beams)
    cpp = core.twins.Plant(engine.plant_spec(s), config.control_period_s)
    for _ in range(3):
        q, v = random_state(robot, rng)
        v[: robot.n_base] *= 0.1
        cmd = rng.uniform(-0.5, 0.5, robot.n_arm)
        s.plant.q, s.plant.v = q.copy(), v.copy()
        cpp.q, cpp.v = q, v
        integral = rng.uniform(-0.01, 0.01, robot.n_arm)  # the velocity loop's state
        s.plant.servo_integral, cpp.integral = integral.copy(), integral
        tau_py = s.plant.step(cmd).tau_m
        tau_cpp = cpp.step(cmd)
        _close(cpp.q, s.plant.q, f"Plant.step: q ({case})")
        _close(cpp.v, s.plant.v, f"Plant.step: v ({case})")
        _close(tau_cpp, tau_py, f"Plant.step: tau_m ({case})")
        _close(cpp.integral, s.plant.servo_integral, f"Plant.step: servo integral ({case})")
        a_m = rng.uniform(-1, 1, robot.n_arm)
        for got, want, what in zip(
            cpp.accelerations(q, v, a_m), s.plant.accelerations(q, v, a_m), ("a", "tau_m"), strict=True
        ):
            _close(got, want, f"Plant.accelerations: {what} ({case})")
    if case == "torque-limit":  # the saturated branch ran: without the limit the step is another
        spec = engine.plant_spec(s)
        spec.servo.torque_limit_nm = np.full(robot.n_arm, np.inf)
        free = core.twins.Plant(spec, config.control_period_s)
        free.q, free.v = q, v
        tau_free = free.step(cmd)
        assert np.abs(tau_free).max() > 0.02 and np.linalg.norm(tau_free - tau_cpp) > 1e-3


# --------------------------------------------------------------------------------------------------
# The boundary: typed fields, the text form, the logged arrays


def test_spec_fields_are_typed(core) -> None:  # type: ignore[no-untyped-def]
    """A missing, unknown or mistyped field is a TypeError that names it; a misspelt attribute is refused."""
    good = {
        "kind": core.ServoKind.lag,
        "time_constant_s": 0.01,
        "rate_limit_radps": np.full(3, np.inf),
        "torque_limit_nm": np.full(3, np.inf),
        "k_p": np.zeros(0),
        "k_i": np.zeros(0),
    }
    servo = core.ServoSpec(**good)
    assert servo.kind == core.ServoKind.lag and servo.time_constant_s == 0.01
    with pytest.raises(TypeError, match="ServoSpec is missing torque_limit_nm"):
        core.ServoSpec(**{k: v for k, v in good.items() if k != "torque_limit_nm"})
    with pytest.raises(TypeError, match="ServoSpec has no field time_constant"):
        core.ServoSpec(**good, time_constant=0.01)
    with pytest.raises(TypeError, match=r"ServoSpec\.time_constant_s: cannot take a str"):
        core.ServoSpec(**(good | {"time_constant_s": "fast"}))
    with pytest.raises(TypeError, match=r"ServoSpec\.kind: cannot take a str"):  # a kind is an enum, not a string
        core.ServoSpec(**(good | {"kind": "lag"}))
    with pytest.raises(AttributeError):
        servo.time_constant = 0.02
    assert list(core.ServoSpec.FIELDS) == list(good)


@pytest.mark.parametrize(
    ("enum", "literal"),
    [
        ("LawKind", ControllerKind),
        ("NullSpace", NullSpace),
        ("ServoKind", ServoModel),
        ("EstimatorKind", EstimatorKind),
        ("Feedback", Feedback),
        ("RateReference", RateReference),
        ("RootJoint", RootJoint),
    ],
)
def test_every_config_kind_has_its_enum(core, enum: str, literal: object) -> None:  # type: ignore[no-untyped-def]
    """Each string of the config's Literal converts to a value of the compiled loop's enum, and each value is one
    (the controller's shaped kind runs the rigid law on its shaped table)."""
    kinds = getattr(core, enum)
    names = {str(value) for value in get_args(literal)} - {"shaped"}
    assert {engine.enum_of(kinds, name) for name in names} == set(kinds)
    assert all(engine.enum_of(kinds, name).name == name.replace("-", "_") for name in names)
    with pytest.raises(SpacebotError, match=f"the compiled loop has no {enum} 'none'; it knows "):
        engine.enum_of(kinds, "none")


def test_the_joint_types_are_the_compiled_joints(core) -> None:  # type: ignore[no-untyped-def]
    assert set(core.JointType.__members__) == engine.COMPILED_JOINTS


def test_spec_sizes_are_checked(core) -> None:  # type: ignore[no-untyped-def]
    """A field of the wrong size is refused when the loop is built, naming the field."""
    s = _setup(ideal_config(duration_s=0.1), spacebot.load_robot())
    spec = engine.loop_spec(s)
    spec.plant.stiffness = np.zeros((3, 3))
    with pytest.raises(ValueError, match=r"plant\.stiffness is 3 x 3, expected 1 x 1"):
        core.Loop(spec)
    with pytest.raises(TypeError):
        spec.control.law.kind = "pid"


def test_text_form_round_trip(core) -> None:  # type: ignore[no-untyped-def]
    """The text form the standalone benchmark reads gives back the same spec, hence the same trial, bit for bit."""
    s = _setup(with_overrides(ideal_config(duration_s=0.2), {"sensors.preset": "lab"}), spacebot.load_robot())
    spec = engine.loop_spec(s)
    text = spec.to_text()
    back = core.TrialSpec.from_text(text)
    assert back.to_text() == text
    assert "divergence_rate 1000\n" in text and "control.law.row_pinv_eps 9.9999999999999998e-13\n" in text
    assert "control.law.kind simultaneous\n" in text and "plant.servo.kind ideal\n" in text
    assert "plant.model.joint_type 5 JointModelFreeFlyer JointModelRZ JointModelRZ JointModelRZ JointModelRZ\n" in text
    logs = []
    for candidate in (spec, back):
        loop = core.Loop(candidate)
        arrays = {name: np.full_like(a, np.nan) for name, a in s.log.arrays.items()}
        loop.bind(**arrays)
        assert loop.run(s.n_rows) == s.n_rows
        logs.append(arrays)
    for name in ENGINE_FIELDS:
        np.testing.assert_array_equal(logs[1][name], logs[0][name], err_msg=name)
    lines = text.splitlines()
    with pytest.raises(ValueError, match=r"spec field plant\.q0 is missing"):
        core.TrialSpec.from_text("\n".join(line for line in lines if not line.startswith("plant.q0 ")))
    with pytest.raises(ValueError, match=r"unknown spec field plant\.q1"):
        core.TrialSpec.from_text(text + "plant.q1 1 0\n")
    with pytest.raises(ValueError, match=r"spec field control\.law\.kind: 'pid' is none of rigid, suppression, "):
        core.TrialSpec.from_text(text.replace("control.law.kind simultaneous\n", "control.law.kind pid\n"))


def test_log_fields_are_the_python_ones(core) -> None:  # type: ignore[no-untyped-def]
    """The C++ loop's logged arrays (spec.hpp) are sim.log.ENGINE_FIELDS, with the same widths."""
    panda = get_robot("orbit-panda")
    widths = engine_widths(panda, 2)
    cpp = core.log_widths(panda.model.nq, panda.model.nv, panda.n_arm, panda.n_app, 2, widths["tip_deflection"])
    assert [(name, width) for name, width in cpp] == list(widths.items())
    assert list(core.LOG_FIELDS) == list(ENGINE_FIELDS)


def test_bind_refuses_a_missing_or_extra_array(core) -> None:  # type: ignore[no-untyped-def]
    s = _setup(ideal_config(duration_s=0.1), spacebot.load_robot())
    loop = core.Loop(engine.loop_spec(s))
    arrays = dict(s.log.arrays)
    with pytest.raises(TypeError, match="missing the log array momentum"):
        loop.bind(**{k: a for k, a in arrays.items() if k != "momentum"})
    with pytest.raises(TypeError, match="does not write"):
        loop.bind(**arrays, extra=np.zeros((s.n_rows, 1)))
    with pytest.raises(ValueError, match=r"log array q must have shape"):
        loop.bind(**(arrays | {"q": np.zeros((s.n_rows, 3))}))
    with pytest.raises(ValueError, match="bind the log arrays"):
        loop.run(1)


# --------------------------------------------------------------------------------------------------
# The build stamp


def test_the_build_is_of_these_sources(core) -> None:  # type: ignore[no-untyped-def]
    assert core.SOURCE_HASH == engine.source_hash()


def test_source_hash_follows_the_sources(tmp_path: Path) -> None:
    """A changed source changes the hash; a file the build does not use does not."""
    folder = tmp_path / "_loop"
    shutil.copytree(engine.LOOP_SOURCES, folder, ignore=shutil.ignore_patterns("build*", "__pycache__", "*.so"))
    before = engine.source_hash(folder)
    assert before == engine.source_hash()
    (folder / "notes.txt").write_text("not a source\n")
    assert engine.source_hash(folder) == before
    (folder / "loop.hpp").write_text((folder / "loop.hpp").read_text() + "// edited\n")
    assert engine.source_hash(folder) != before


def test_a_stale_build_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    """Sources changed since the build: load_core refuses it with the command that fixes it, and so does a trial."""
    monkeypatch.setattr(extension, "_core", None)
    monkeypatch.setattr(extension, "source_hash", lambda folder=extension.LOOP_SOURCES: "0" * 64)
    with pytest.raises(engine.StaleBuildError, match=r"rebuild it with `pip install -e \.` from the repository root"):
        engine.load_core()
    with pytest.raises(engine.StaleBuildError):
        run_trial(ideal_config(duration_s=0.02))  # the default engine too: no silent fallback
    assert run_trial(ideal_config(duration_s=0.02), engine="python").meta.engine == "python"
