"""The authority-aware null space: γ's gradient on the manifold, the term that climbs it, and the trials.

γ(φ_m) is the null-space authority of :func:`spacebot.dynamics.null_space_authority`; ∇γ its gradient over
the arm joints (:func:`spacebot.dynamics.null_space_gamma_gradient`); φ̈_a the term of
:func:`spacebot.control.authority.authority_acceleration` that ``controller.null_space = "authority"`` adds to eq. (18)
(:func:`spacebot.control.null_space.simultaneous_control`).
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

import spacebot
from spacebot.analysis.authority import controller_model, gamma_along, min_gamma_after_t_f
from spacebot.control.authority import (
    authority_acceleration,
    authority_damper,
    authority_gate,
    authority_weight,
    bandwidth_limited_gain,
)
from spacebot.control.null_space import simultaneous_control
from spacebot.control.pinv import damped_pinv
from spacebot.dynamics import (
    POSITION_ROWS,
    coupled_dynamics,
    null_space_authority,
    null_space_gamma,
    null_space_gamma_gradient,
    null_space_projector,
)
from spacebot.errors import ParameterError
from spacebot.sim.config import ControllerConfig, TrialConfig, robot_config, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.trial import ARRAY_FIELDS, Trial
from tests.conftest import random_state, require_compiled


def _states(robot: spacebot.SpaceRobot, rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """Random configurations away from the task's kinematic singularity (σ_min(J_gm) > 0.05), where γ is smooth."""
    out: list[np.ndarray] = []
    while len(out) < n:
        q, _ = random_state(robot, rng)
        dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
        if np.linalg.svd(dyn.J_gm[list(POSITION_ROWS)], compute_uv=False)[-1] > 0.05:
            out.append(q)
    return out


def _arm_step(robot: spacebot.SpaceRobot, q: np.ndarray, d_arm: np.ndarray) -> np.ndarray:
    """q moved by d_arm along the arm joints, on the manifold."""
    dq = np.zeros(robot.model.nv)
    dq[robot.arm_v] = d_arm
    return pin.integrate(robot.model, q, dq)


def test_gradient_is_the_derivative_on_the_manifold(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """∇γ (central differences, h = 1e-4) against a five-point stencil with h = 1e-3, each point stepped with
    pin.integrate: the two differ by truncation and rounding only."""
    data = robot.model.createData()
    for q in _states(robot, rng, 6):
        grad = null_space_gamma_gradient(robot, data, q)
        h = 1e-3
        want = np.zeros(robot.n_arm)
        for i in range(robot.n_arm):
            e = np.zeros(robot.n_arm)
            e[i] = h
            g = [null_space_authority(robot, _arm_step(robot, q, k * e)) for k in (2, 1, -1, -2)]
            want[i] = (-g[0] + 8 * g[1] - 8 * g[2] + g[3]) / (12 * h)
        assert np.linalg.norm(grad) > 1e-3, "a flat γ tests nothing"
        np.testing.assert_allclose(grad, want, rtol=0, atol=1e-6 * np.linalg.norm(want))


def test_gradient_predicts_directional_derivatives(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """∇γ · d is the rate of change of γ along a random arm direction d."""
    data = robot.model.createData()
    for q in _states(robot, rng, 4):
        grad = null_space_gamma_gradient(robot, data, q)
        for _ in range(3):
            d = rng.normal(size=robot.n_arm)
            d /= np.linalg.norm(d)
            eps = 1e-5
            slope = (
                null_space_authority(robot, _arm_step(robot, q, eps * d))
                - null_space_authority(robot, _arm_step(robot, q, -eps * d))
            ) / (2 * eps)
            assert slope == pytest.approx(float(grad @ d), abs=1e-6 * np.linalg.norm(grad))


def test_gamma_climbs_along_the_projected_gradient(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """A small self-motion step δ = ε P∇γ / |P∇γ| raises γ by ε |P∇γ| to first order (∇γᵀ P ∇γ = |P∇γ|²):
    the reason the authority term, projected by eq. (18)'s P, climbs γ."""
    data = robot.model.createData()
    for q in _states(robot, rng, 6):
        grad = null_space_gamma_gradient(robot, data, q)
        dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
        P = null_space_projector(dyn.J_gm[list(POSITION_ROWS)])
        p_grad = P @ grad
        eps = 1e-4
        rise = null_space_authority(robot, _arm_step(robot, q, eps * p_grad / np.linalg.norm(p_grad)))
        rise -= null_space_authority(robot, q)
        assert rise > 0.0
        assert rise == pytest.approx(eps * np.linalg.norm(p_grad), rel=2e-2)


def test_gradient_uses_the_data_it_is_given(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """The robot's own data is left as it was (the controller evaluates into its own)."""
    q = _states(robot, rng, 1)[0]
    coupled_dynamics(robot, q, np.zeros(robot.model.nv))
    before = robot.data.M.copy()
    null_space_gamma_gradient(robot, robot.model.createData(), pin.neutral(robot.model))
    np.testing.assert_array_equal(robot.data.M, before)


def test_authority_acceleration() -> None:
    """k_a along ∇γ/|∇γ| at γ = 0, fading as (1 − γ/γ_0)² to none from γ_0 on, none without a gradient."""
    cfg = ControllerConfig(null_space="authority", authority_gain_radps2=3.0, authority_gamma=0.04)
    grad = np.array([0.3, -0.4, 0.0])
    np.testing.assert_allclose(authority_acceleration(0.0, grad, cfg), 3.0 * grad / 0.5, rtol=1e-15)
    np.testing.assert_allclose(authority_acceleration(0.02, grad, cfg), 0.75 * grad / 0.5, rtol=1e-15)
    assert not authority_acceleration(0.04, grad, cfg).any() and not authority_acceleration(0.5, grad, cfg).any()
    assert not authority_acceleration(0.0, np.full(3, 1e-14), cfg).any()
    assert authority_weight(0.0, 0.04) == 1.0 and authority_weight(-1.0, 0.04) == 1.0


def test_authority_gate() -> None:
    """g = clamp(r / r_0 − 1, 0, 1)²: off up to r_0, (r / r_0 − 1)² between, full from 2 r_0 on; r_0 = 0: always on."""
    cfg = ControllerConfig(null_space="authority", authority_gate_radps=0.01)
    assert authority_gate(0.0, cfg) == 0.0 and authority_gate(0.01, cfg) == 0.0
    assert authority_gate(0.015, cfg) == pytest.approx(0.25, rel=1e-12)
    assert authority_gate(0.02, cfg) == 1.0 and authority_gate(1.0, cfg) == 1.0
    assert authority_gate(0.0, ControllerConfig(authority_gate_radps=0.0)) == 1.0


def test_authority_null_space_keeps_the_end_point_task(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Eq. (18)'s priority survives every extension at once (the authority term, the bound on D_c, the damper and the
    relaxation): J_gm φ̇_m^d + J_gf φ̇_f = ẋ_e^d, i.e. what the extensions add lies in the null space of J_gm."""
    cfg = ControllerConfig(
        null_space="authority",
        singular_value_threshold=0.0,
        relaxation=True,
        relaxation_gamma=0.5,
        authority_gamma=1.0,
        authority_gamma_floor=0.5,
        authority_bandwidth_hz=0.5,
    )
    data, rows = robot.model.createData(), list(POSITION_ROWS)
    for q in _states(robot, rng, 4):
        dyn = coupled_dynamics(robot, q, rng.normal(size=robot.model.nv) * 0.1)
        grad = null_space_gamma_gradient(robot, data, q)
        phidot_m, phidot_f, xdot = rng.normal(size=3), rng.normal(size=1) * 0.1, rng.normal(size=2) * 0.01
        cmd = simultaneous_control(dyn, phidot_m, phidot_f, xdot, 0.002, cfg, rows, rng.normal(size=3), grad)
        np.testing.assert_allclose(dyn.J_gm[rows] @ cmd + dyn.J_gf[rows] @ phidot_f, xdot, atol=1e-12)


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("authority_gamma", 0.0, r"controller\.authority_gamma = 0\.0 is out of range; allowed: \(0, 1\]"),
        ("authority_gamma", 1.5, r"controller\.authority_gamma"),
        ("authority_gain_radps2", -1.0, r"controller\.authority_gain_radps2 .*\[0, inf\)"),
        ("null_space", "Authority", r"did you mean 'authority'"),
    ],
)
def test_authority_fields_are_validated(key: str, value: object, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        ControllerConfig(**{key: value})  # type: ignore[arg-type]


def _same_trials(a: Trial, b: Trial) -> None:
    for name in ARRAY_FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_paper_is_the_old_law(engine: str, robot: spacebot.SpaceRobot) -> None:
    """With k_a = 0, no bandwidth bound and no damper the authority null space is eq. (18) exactly; with k_a > 0 (γ_0 = 1:
    always on) it is not."""
    if engine == "compiled":
        require_compiled()
    base = with_overrides(TrialConfig(), {"duration_s": 1.5, "sensors.preset": "lab"})
    paper = run_trial(base, engine=engine, robot=robot)
    off = with_overrides(
        base,
        {
            "controller.null_space": "authority",
            "controller.authority_gain_radps2": 0.0,
            "controller.authority_bandwidth_hz": float("inf"),
            "controller.authority_damper_max_radps": 0.0,
        },
    )
    _same_trials(run_trial(off, engine=engine, robot=robot), paper)
    on = with_overrides(off, {"controller.authority_gain_radps2": 2.0, "controller.authority_gamma": 1.0})
    moved = run_trial(on, engine=engine, robot=robot)
    assert np.abs(moved.phi_m - paper.phi_m).max() > 1e-4


def _gamma_after_t_f(trial: Trial, model_robot: spacebot.SpaceRobot, t_f: float) -> np.ndarray:
    """γ of the control model at the logged arm angles and base attitude, every 10th sample after t_f."""
    q = model_robot.initial_configuration()
    out = []
    for k in np.flatnonzero(trial.t >= t_f)[::10]:
        q[model_robot.arm_q] = trial.phi_m[k]
        q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(trial.base_attitude[k])).coeffs()
        out.append(null_space_authority(model_robot, q))
    return np.array(out)


def test_authority_keeps_the_suppression_on_the_paper_experiment() -> None:
    """The default experiment (beam plant, velocity-loop servo, lab sensors), sensor seed 1: eq. (18)'s
    self-motion settles at the algorithmic singularity (γ → 0) and the residual tip vibration of (ii) is
    no smaller than (i)'s; the authority term keeps γ off zero and (ii) ≤ 0.3 of (i)."""
    require_compiled()
    from spacebot.analysis.metrics import trial_metrics

    config = with_overrides(robot_config("paper"), {"sensors.seed": 1, "duration_s": 10.0})
    robot = spacebot.load_robot()  # the controller's model: the paper's single virtual joint
    t_f = config.trajectory.duration_s
    rigid = trial_metrics(run_trial(with_overrides(config, {"controller.kind": "rigid"}), engine="compiled"))
    gamma, ratio = {}, {}
    for null_space in ("paper", "authority"):
        trial = run_trial(with_overrides(config, {"controller.null_space": null_space}), engine="compiled")
        gamma[null_space] = _gamma_after_t_f(trial, robot, t_f)
        ratio[null_space] = trial_metrics(trial).residual_tip_rms_m / rigid.residual_tip_rms_m
    n_last = round(2.0 / (10 * config.control_period_s))  # the last 2 s, where the self-motion has settled
    settled = {k: g[-n_last:] for k, g in gamma.items()}
    assert settled["paper"].max() < 1e-3 and ratio["paper"] > 0.5, "seed 1 no longer settles at γ = 0"
    assert gamma["authority"].min() > gamma["paper"].min() and settled["authority"].min() > 0.02
    assert ratio["authority"] <= 0.3


# --------------------------------------------------------------------------------------------------
# The suppression loop's rate in the null space (eq. 15 with eq. 18's projector) and its bound


def test_projected_coupling_is_gamma(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """For one appendage joint Ĥ_fm P Ĥ_fm⁺ = γ (P the exact projector, Ĥ_fm⁺ numpy's): the reaction of eq. (16)'s
    projected acceleration on the appendage is γ D_c φ̇_f, the identity :func:`bandwidth_limited_gain` rests on."""
    for q in _states(robot, rng, 5):
        dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
        P = null_space_projector(dyn.J_gm[list(POSITION_ROWS)])
        h = dyn.H_hat_fm
        coupling = float((h @ P @ np.linalg.pinv(h))[0, 0])
        assert 1e-4 < coupling < 1.0
        assert coupling == pytest.approx(null_space_gamma(h, P), rel=1e-10)


def test_bandwidth_limited_gain() -> None:
    """γ D_c / Ĥ_f is held at 2π f_s where it would pass it; D_c is kept below, at γ = 0 and for f_s = inf."""
    cfg = ControllerConfig(null_space="authority", D_c=10.0, authority_bandwidth_hz=1.0)
    H_f = np.array([[0.024]])
    gain = bandwidth_limited_gain(H_f, 0.1, cfg)
    assert gain < 10.0 and 0.1 * gain / 0.024 == pytest.approx(2 * np.pi * 1.0, rel=1e-14)
    assert bandwidth_limited_gain(H_f, 1e-3, cfg) == 10.0  # γ D_c / Ĥ_f = 0.42 rad/s, below 2π
    assert bandwidth_limited_gain(H_f, 0.0, cfg) == 10.0
    unbounded = ControllerConfig(null_space="authority", D_c=10.0, authority_bandwidth_hz=float("inf"))
    assert bandwidth_limited_gain(H_f, 0.5, unbounded) == 10.0
    chain = np.diag([0.05, 0.02])  # the smallest eigenvalue bounds a chain
    assert bandwidth_limited_gain(chain, 0.5, cfg) == pytest.approx(2 * np.pi * 0.02 / 0.5, rel=1e-14)
    with pytest.raises(ParameterError, match=r"controller\.authority_bandwidth_hz"):
        ControllerConfig(authority_bandwidth_hz=0.0)


def _null_space_loop_rate(dyn: object, cfg: ControllerConfig, rng: np.random.Generator) -> tuple[float, float]:
    """(γ, the suppression loop's rate in eq. (18)'s null space) read off the configured law's command: the reaction
    of its null-space part on the appendage per unit φ̇_f, Ĥ_fm N Nᵀ ∂φ̇_m^d/∂φ̇_f / Δt = γ D_c (N the null-space
    basis of J_gm from the SVD, the command affine in φ̇_f), over Ĥ_f [1/s]; γ of N."""
    J = dyn.J_gm[list(POSITION_ROWS)]  # type: ignore[attr-defined]
    h, H_f = dyn.H_hat_fm, float(dyn.H_hat_f[0, 0])  # type: ignore[attr-defined]
    N = np.linalg.svd(J)[2][2:].T
    phidot_m, xdot, dt = rng.normal(size=3), np.array([0.01, -0.02]), 0.002

    def command(phidot_f: float) -> np.ndarray:
        return simultaneous_control(dyn, phidot_m, np.array([phidot_f]), xdot, dt, cfg, phiddot_a=np.zeros(3))  # type: ignore[arg-type]

    reaction = float((h @ N @ N.T @ (command(0.2) - command(0.0)))[0]) / (0.2 * dt)
    return float(np.trace(h @ N @ N.T @ h.T) / np.trace(h @ h.T)), reaction / H_f


def test_bandwidth_bound_only_in_the_authority_null_space(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """The suppression loop's rate in eq. (18)'s null space, γ D_c / Ĥ_f read off the command: with null_space =
    authority (k_a = 0) 2π f_s where γ D_c / Ĥ_f would pass it; with the paper's null space γ D_c / Ĥ_f unbounded."""
    common = {"D_c": 50.0, "singular_value_threshold": 0.0, "authority_gain_radps2": 0.0}
    bounded = ControllerConfig(**common, null_space="authority", authority_bandwidth_hz=1.0)  # type: ignore[arg-type]
    paper = ControllerConfig(**common)  # type: ignore[arg-type]
    for q in _states(robot, rng, 4):
        dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
        gamma, rate = _null_space_loop_rate(dyn, bounded, rng)
        H_f = float(dyn.H_hat_f[0, 0])
        assert gamma * 50.0 / H_f > 2 * np.pi, "the bound would not act"
        assert rate == pytest.approx(2 * np.pi * 1.0, rel=1e-9)
        _, free = _null_space_loop_rate(dyn, paper, rng)
        assert free == pytest.approx(gamma * 50.0 / H_f, rel=1e-9)


def _law_gamma(dyn: object, cfg: ControllerConfig) -> float:
    """γ with the law's damped projector, as simultaneous_control evaluates it."""
    J = dyn.J_gm[list(POSITION_ROWS)]  # type: ignore[attr-defined]
    P = null_space_projector(J, damped_pinv(J, cfg.singular_value_threshold, cfg.max_damping))
    return null_space_gamma(dyn.H_hat_fm, P)  # type: ignore[attr-defined]


def test_bandwidth_bound_twin(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Laws.bandwidth_limited_gain and Laws.simultaneous with Ĥ_f (C++) are the Python functions, bound active."""
    require_compiled()
    from spacebot.sim import engine

    core = engine.load_core()
    cfg = ControllerConfig(D_c=50.0, null_space="authority", authority_bandwidth_hz=0.5)
    laws = core.twins.Laws(engine.law_spec(cfg), 0.002)
    rows = list(POSITION_ROWS)
    for q in _states(robot, rng, 4):
        dyn = coupled_dynamics(robot, q, rng.normal(size=robot.model.nv) * 0.1)
        gamma = _law_gamma(dyn, cfg)
        want = bandwidth_limited_gain(dyn.H_hat_f, gamma, cfg)
        assert want < cfg.D_c
        assert laws.bandwidth_limited_gain(dyn.H_hat_f, gamma) == pytest.approx(want, rel=1e-12)
        phidot_m, phidot_f, xdot, extra = (
            rng.normal(size=3),
            rng.normal(size=1) * 0.1,
            rng.normal(size=2) * 0.01,
            rng.normal(size=3),
        )
        got = laws.simultaneous(
            dyn.J_gm[rows], dyn.J_gf[rows], dyn.H_hat_fm, dyn.c_hat_f, phidot_m, phidot_f, xdot, extra, dyn.H_hat_f
        )
        ref = simultaneous_control(dyn, phidot_m, phidot_f, xdot, 0.002, cfg, rows, extra)
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12)


# --------------------------------------------------------------------------------------------------
# The authority damper: γ̇ ≥ −(γ − γ_s)/τ below γ_0, by the smallest null-space rate


def _damper_case(
    robot: spacebot.SpaceRobot, q: np.ndarray, data: pin.Data, rows: tuple[int, ...] = POSITION_ROWS
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """(J_gm, exact P, γ, ∇γ) of the task ``rows`` at q."""
    dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
    J = dyn.J_gm[list(rows)]
    P = null_space_projector(J)
    return J, P, null_space_gamma(dyn.H_hat_fm, P), null_space_gamma_gradient(robot, data, q, rows)


def test_damper_meets_the_bound_by_the_smallest_null_space_rate(
    robot: spacebot.SpaceRobot, rng: np.random.Generator
) -> None:
    """Where ∇γᵀ φ̇ is below the bound b = −(γ − γ_s)/τ, φ̇ + δ meets it with equality, J_gm δ = 0 (the task is
    untouched), and no other null-space rate P z meeting it is smaller (checked with the x row alone as the task,
    a 2-D null space: the paper's x, y task leaves a 1-D one); where φ̇ already meets it, δ = 0."""
    cfg = ControllerConfig(
        null_space="authority", authority_gamma=1.0, authority_gamma_floor=0.3, authority_damper_max_radps=1e6
    )
    data = robot.model.createData()
    for q, rows in itertools.product(_states(robot, rng, 4), [POSITION_ROWS, (0,)]):
        J, P, gamma, grad = _damper_case(robot, q, data, rows)
        bound = -(gamma - cfg.authority_gamma_floor) / cfg.authority_damper_time_s
        base = rng.normal(size=3)
        below = base + grad * (bound - 0.5 - grad @ base) / (grad @ grad)  # ∇γᵀ φ̇ = b − 0.5
        delta = authority_damper(below, gamma, grad, P, cfg)
        assert grad @ (below + delta) == pytest.approx(bound, abs=1e-12)
        np.testing.assert_allclose(J @ delta, 0.0, atol=1e-12)
        for z in rng.normal(size=(5, 3)):
            other = P @ z * ((bound - grad @ below) / (grad @ P @ z))
            assert np.linalg.norm(other) >= np.linalg.norm(delta) * (1 - 1e-9)
        above = base + grad * (bound + 0.5 - grad @ base) / (grad @ grad)
        assert not authority_damper(above, gamma, grad, P, cfg).any()


def test_damper_is_bounded_and_only_below_gamma_0(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """The command's rate along n = P∇γ ends at most at authority_damper_max_radps (the bound then met in part),
    and a command already past it is left alone, so corrections carried from period to period (eq. 17 on the
    last command) do not add up; nothing from γ_0 on or with the limit 0 (no damper)."""
    data = robot.model.createData()
    q = _states(robot, rng, 1)[0]
    _, P, gamma, grad = _damper_case(robot, q, data)
    cfg = ControllerConfig(null_space="authority", authority_gamma=1.0, authority_gamma_floor=0.3)
    bound = -(gamma - 0.3) / cfg.authority_damper_time_s
    n = P @ grad / np.linalg.norm(P @ grad)
    rate = -grad * (100.0 + abs(bound)) / (grad @ grad)  # far below the bound
    small = ControllerConfig(**{**cfg.__dict__, "authority_damper_max_radps": 0.5})
    delta = authority_damper(rate, gamma, grad, P, small)
    assert n @ (rate + delta) == pytest.approx(0.5, rel=1e-12) and grad @ (rate + delta) < bound
    again = rate + delta  # the next period, on the same state: nothing more is added
    np.testing.assert_allclose(authority_damper(again, gamma, grad, P, small), 0.0, atol=1e-12)
    above = ControllerConfig(null_space="authority", authority_gamma=gamma, authority_gamma_floor=0.0)
    assert not authority_damper(rate, gamma, grad, P, above).any()
    off = ControllerConfig(**{**cfg.__dict__, "authority_damper_max_radps": 0.0})
    assert not authority_damper(rate, gamma, grad, P, off).any()


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("authority_gamma_floor", 1.0, r"controller\.authority_gamma_floor = 1\.0 is out of range; allowed: \[0, 1\)"),
        ("authority_damper_time_s", 0.0, r"controller\.authority_damper_time_s = 0\.0 is out of range"),
        ("authority_damper_max_radps", -1.0, r"controller\.authority_damper_max_radps = -1\.0 is out of range"),
    ],
)
def test_damper_fields_are_validated(key: str, value: float, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        ControllerConfig(**{key: value})  # type: ignore[arg-type]


def test_damper_twin(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Laws.simultaneous with ∇γ (C++) is simultaneous_control with the damper, in the cases where it acts."""
    require_compiled()
    from spacebot.sim import engine

    cfg = ControllerConfig(null_space="authority", authority_gamma=1.0, authority_gamma_floor=0.5)
    laws = engine.load_core().twins.Laws(engine.law_spec(cfg), 0.002)
    rows, data, acted = list(POSITION_ROWS), robot.model.createData(), 0
    for q in _states(robot, rng, 6):
        dyn = coupled_dynamics(robot, q, rng.normal(size=robot.model.nv) * 0.1)
        grad = null_space_gamma_gradient(robot, data, q) * rng.choice([-1.0, 1.0])
        phidot_m, phidot_f, xdot, extra = (
            rng.normal(size=3),
            rng.normal(size=1) * 0.1,
            rng.normal(size=2) * 0.01,
            rng.normal(size=3),
        )
        args = (dyn.J_gm[rows], dyn.J_gf[rows], dyn.H_hat_fm, dyn.c_hat_f, phidot_m, phidot_f, xdot, extra, dyn.H_hat_f)
        got = laws.simultaneous(*args, grad)
        want = simultaneous_control(dyn, phidot_m, phidot_f, xdot, 0.002, cfg, rows, extra, grad)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
        undamped = simultaneous_control(dyn, phidot_m, phidot_f, xdot, 0.002, cfg, rows, extra)
        acted += bool(np.abs(want - undamped).max() > 1e-6)
    assert acted >= 2, "the damper acted in too few cases to compare the engines"


@pytest.mark.slow
def test_damper_holds_gamma_under_stiffness_error() -> None:
    """The default experiment with the model's K_f 20 % low, sensor seed 3, and a faster suppression loop that
    keeps the authority term on (the bound at 1 Hz, no gate): without the damper the self-motion carries γ through
    0 after t_f (the authority term alone does not turn it in time); with it γ stays above 0.005 and the residual
    tip vibration of (ii) stays ≤ 0.3 of (i)'s."""
    from spacebot.analysis.metrics import trial_metrics

    config = with_overrides(
        robot_config("paper"),
        {
            "sensors.seed": 3,
            "model_error.stiffness": -0.2,
            "controller.null_space": "authority",
            "controller.authority_bandwidth_hz": 1.0,
            "controller.authority_gate_radps": 0.0,
        },
    )
    rigid = trial_metrics(run_trial(with_overrides(config, {"controller.kind": "rigid"})))
    damped = run_trial(config)
    undamped = run_trial(with_overrides(config, {"controller.authority_damper_max_radps": 0.0}))
    assert min_gamma_after_t_f(undamped) < 0.002
    assert min_gamma_after_t_f(damped) > 0.005
    assert trial_metrics(damped).residual_tip_rms_m <= 0.3 * rigid.residual_tip_rms_m


# --------------------------------------------------------------------------------------------------
# The smallest γ after t_f (spacebot.analysis.authority)


def test_min_gamma_after_t_f_reads_the_log(robot: spacebot.SpaceRobot) -> None:
    """min_gamma_after_t_f is the smallest γ of the control model at the logged arm angles after t_f (the
    reference: :func:`_gamma_after_t_f` above, every 10th sample); a trial ending before t_f gives NaN."""
    config = with_overrides(
        TrialConfig(), {"duration_s": 3.6, "sensors.preset": "lab", "controller.null_space": "authority"}
    )
    trial = run_trial(config, robot=robot)
    t_f = config.trajectory.duration_s
    want = _gamma_after_t_f(trial, robot, t_f)
    assert min_gamma_after_t_f(trial, robot, stride=10) == pytest.approx(want.min(), rel=1e-12)
    assert min_gamma_after_t_f(trial) <= want.min() + 1e-15  # every 5th sample includes every 10th
    t, gamma = gamma_along(trial, robot, t_from=t_f, stride=10)
    assert t[0] >= t_f and gamma.size == want.size
    short = run_trial(with_overrides(config, {"duration_s": 0.5}), robot=robot)
    assert np.isnan(min_gamma_after_t_f(short, robot))


def test_controller_model_carries_the_model_error(robot: spacebot.SpaceRobot) -> None:
    """The model γ is read on is the controller's: the config's model_error applied, the plant's robot untouched."""
    assert controller_model(TrialConfig(), robot) is robot
    wrong = controller_model(with_overrides(TrialConfig(), {"model_error.appendage_mass": -0.2}), robot)
    q = robot.initial_configuration()
    assert null_space_authority(wrong, q) != pytest.approx(null_space_authority(robot, q), rel=1e-6)


def test_sweep_worker_measures_gamma() -> None:
    """The sweep's task returns min_gamma_after_t_f as a metric; NaN, with the reason, when the trial ends before t_f."""
    from spacebot.analysis.sweep._worker import STATUS_OK, STATUS_UNDEFINED, run_trial_task
    from spacebot.sim.config import to_dict

    config = with_overrides(TrialConfig(), {"duration_s": 3.3, "controller.null_space": "authority"})
    row = run_trial_task(to_dict(config), ["residual_tip_rms_m", "min_gamma_after_t_f"])
    assert row["status"] == STATUS_OK and 0.0 < row["min_gamma_after_t_f"] < 1.0
    short = run_trial_task(to_dict(with_overrides(config, {"duration_s": 0.4})), ["min_gamma_after_t_f"])
    assert short["status"] == STATUS_UNDEFINED and "t_f" in short["error"]
