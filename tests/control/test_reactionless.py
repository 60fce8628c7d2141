"""Reaction null-space control (``controller.kind = "reactionless"``, :func:`spacebot.control.reactionless_control`).

Each property is the law's definition, checked on the controller's own model: during the move the coupling
momentum Ĥ_fm φ̇_m^d is zero and the task row of eq. (12) holds, at random states and at every step of a
trial; in the fallback band (γ below ``relaxation_gamma``) the coupling error is the damped pseudo-inverse's
known share and the rates stay bounded as the conflict is approached; after the move the command is eq. (18)'s
(:func:`spacebot.control.simultaneous_control` with the configured null space). Then the move-phase table, the
config, the compiled twin and two physical consequences: while the reaction null space is available the move
leaves the appendage at rest, and after the move the residual vibration decays.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

import spacebot
from spacebot.control.authority import authority_gate
from spacebot.control.controller import ControlInput
from spacebot.control.null_space import simultaneous_control
from spacebot.control.reactionless import reactionless_control
from spacebot.dynamics import CoupledDynamics, coupled_dynamics, null_space_gamma, null_space_projector
from spacebot.errors import ParameterError
from spacebot.sim import engine
from spacebot.sim.build import build_trial
from spacebot.sim.config import ControllerConfig, TrialConfig, robot_config, with_overrides
from spacebot.sim.loop import run_python
from spacebot.sim.run import run_trial
from tests.conftest import assert_engines_agree, random_state, require_compiled

TOL = 1e-9
"""The defining identities hold to this, relative to the size of their terms."""

ROWS = [0, 1]
"""The paper's task rows (x_e, y_e)."""


def task_gamma(H_fm: np.ndarray, J_gm: np.ndarray) -> float:
    """γ of the task's exact projector (J_gm⁺ numpy's: the law's own where J_gm is away from its singularities)."""
    return null_space_gamma(H_fm, null_space_projector(J_gm))


def check_step(
    H_fm: np.ndarray,
    c_f: np.ndarray,
    J_gm: np.ndarray,
    J_gf: np.ndarray,
    phidot_f: np.ndarray,
    xdot: np.ndarray,
    cmd: np.ndarray,
    cfg: Any,
) -> bool:
    """Assert the move phase's identities at one step; True where the constraint is exact (γ ≥ γ_0), False in
    the band.

    Task: J_gm φ̇_m^d + J_gf φ̇_f = ẋ_e^d. Coupling: Ĥ_fm φ̇_m^d = h_d = 0 for γ ≥ γ_0; below it the damped
    pseudo-inverse realises the share γ/γ_0 of what the null space must supply, e = h_d − Ĥ_fm J_gm⁺ r, so
    Ĥ_fm φ̇_m^d − h_d = −(1 − γ/γ_0) e exactly (one virtual joint).
    """
    assert np.linalg.svd(J_gm, compute_uv=False)[-1] >= cfg.singular_value_threshold, "J_gm⁺ would be damped"
    task = J_gm @ cmd + J_gf @ phidot_f
    assert np.linalg.norm(task - xdot) <= TOL * (np.linalg.norm(J_gm) * np.linalg.norm(cmd) + np.linalg.norm(xdot))
    h_d = np.zeros(H_fm.shape[0])
    scale = np.linalg.norm(H_fm) * np.linalg.norm(cmd) + np.linalg.norm(h_d)
    gamma = task_gamma(H_fm, J_gm)
    if gamma >= cfg.relaxation_gamma:
        assert np.linalg.norm(H_fm @ cmd - h_d) <= TOL * scale
        return True
    primary = np.linalg.pinv(J_gm) @ (xdot - J_gf @ phidot_f)
    e = h_d - H_fm @ primary
    want = -(1.0 - gamma / cfg.relaxation_gamma) * e
    assert np.linalg.norm(H_fm @ cmd - h_d - want) <= TOL * (scale + np.linalg.norm(e))
    return False


@pytest.mark.parametrize("root", ["free-flyer", "planar"])
def test_coupling_and_task_at_random_states(root: str, rng: np.random.Generator) -> None:
    """At random states of the flexible model both move-phase identities hold: Ĥ_fm φ̇_m^d = 0 (γ ≥ γ_0, else
    the damped share) and J_gm φ̇_m^d + J_gf φ̇_f = ẋ_e^d."""
    robot = spacebot.load_robot(root=root)
    cfg, dt = ControllerConfig(kind="reactionless"), 0.002
    exact = 0
    for _ in range(40):
        q, v = random_state(robot, rng)
        dyn = coupled_dynamics(robot, q, v, zero_momentum=True)
        J_gm, J_gf = dyn.J_gm[ROWS], dyn.J_gf[ROWS]
        if np.linalg.svd(J_gm, compute_uv=False)[-1] < cfg.singular_value_threshold:
            continue  # a kinematic singularity of the task: eq. (12) itself is damped there
        ref, phidot_f, xdot = rng.uniform(-0.3, 0.3, 3), v[robot.app_v], rng.uniform(-0.1, 0.1, 2)
        cmd = reactionless_control(dyn, ref, phidot_f, xdot, True, dt, cfg)
        exact += check_step(dyn.H_hat_fm, dyn.c_hat_f, J_gm, J_gf, phidot_f, xdot, cmd, cfg)
    assert exact >= 10, f"only {exact} states had γ ≥ γ_0"


@pytest.mark.parametrize("null_space", ["paper", "authority"])
def test_after_the_move_the_law_is_eq18(null_space: str, robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """After the move the command is simultaneous_control's on the same inputs (the configured null space, its
    authority term and D_c bound included), to 1e-12; during the move it is not (h_d = 0 is another target)."""
    cfg, dt = ControllerConfig(kind="reactionless", null_space=null_space), 0.002  # type: ignore[arg-type]
    for _ in range(10):
        q, v = random_state(robot, rng)
        dyn = coupled_dynamics(robot, q, v, zero_momentum=True)
        ref, phidot_f, xdot = rng.uniform(-0.3, 0.3, 3), v[robot.app_v], rng.uniform(-0.1, 0.1, 2)
        extra = rng.uniform(-2.0, 2.0, 3) if null_space == "authority" else None
        want = simultaneous_control(dyn, ref, phidot_f, xdot, dt, cfg, ROWS, extra)
        got = reactionless_control(dyn, ref, phidot_f, xdot, False, dt, cfg, ROWS, extra)
        assert np.linalg.norm(got - want) <= 1e-12 * np.linalg.norm(want)
        moving = reactionless_control(dyn, ref, phidot_f, xdot, True, dt, cfg, ROWS)
        assert np.linalg.norm(moving - want) > 1e-6 * np.linalg.norm(want)


@pytest.mark.slow
def test_coupling_and_task_at_every_step_of_the_default_experiment() -> None:
    """The controller held over a trial of the default experiment (beam plant, velocity-loop servo, lab
    sensors, the authority null space): at every step of the move the command meets the task and the coupling
    identity on the control model, exact before the move has brought the arm near the conflict (the first
    second); at every step after it the command is simultaneous_control's with the held authority term, gated."""
    config = with_overrides(robot_config("paper"), {"controller.kind": "reactionless", "duration_s": 4.0})
    assert config.controller.null_space == "authority" and config.controller.rate_reference == "command"
    s = build_trial(config)
    ctrl, cfg, dt = s.controller, config.controller, config.control_period_s
    steps: list[tuple[Any, ...]] = []
    after: list[float] = []  # |command − eq. (18)'s| / |eq. (18)'s| after the move
    law = ctrl.law

    def recorded(dyn: CoupledDynamics, inp: ControlInput) -> np.ndarray:
        ref = ctrl.reference_rate(inp.phidot_m).copy()
        cmd = law(dyn, inp)
        if inp.moving:
            blocks = (dyn.H_hat_fm.copy(), dyn.c_hat_f.copy(), dyn.J_gm[ROWS].copy(), dyn.J_gf[ROWS].copy())
            steps.append((*blocks, inp.phidot_f.copy(), inp.xdot_des.copy(), cmd.copy()))
        else:
            held = ctrl._held_authority
            assert held is not None  # eq. (18) with the held authority term, gated, without the damper
            a = authority_gate(math.sqrt(ctrl.vibration_ms), cfg) * held.acceleration
            want = simultaneous_control(dyn, ref, inp.phidot_f, inp.xdot_des, dt, cfg, ROWS, a)
            assert np.abs(want).max() < cfg.max_command_radps
            after.append(float(np.linalg.norm(cmd - want) / np.linalg.norm(want)))
        return cmd

    ctrl.law = recorded  # type: ignore[method-assign]
    run_python(s, None, None)
    assert len(steps) + len(after) == s.n_rows and len(steps) > 0 and len(after) > 0
    t = np.arange(len(steps)) * dt
    exact = np.zeros(len(steps), dtype=bool)
    for k, step in enumerate(steps):
        cmd = step[-1]
        assert np.abs(cmd).max() < cfg.max_command_radps, f"step {k} was clipped"
        exact[k] = check_step(*step[:-1], cmd, cfg)
    assert exact[t < 1.0].all()
    assert max(after) <= 1e-12
    print(f"coupling exact at {exact.mean():.0%} of the move's steps, the fallback band at the others")


def test_fallback_is_bounded_near_a_conflict(robot: spacebot.SpaceRobot) -> None:
    """Ĥ_fm moved into the row space of J_gm (γ = ε² → 0, an algorithmic singularity): the exact solution of
    [J_gm; Ĥ_fm] φ̇ = [r; 0] grows as 1/ε, the law's stays within its bound and keeps the task."""
    cfg, dt = ControllerConfig(kind="reactionless"), 0.002
    q, v = robot.initial_configuration(), np.zeros(robot.model.nv)
    dyn = coupled_dynamics(robot, q, v, zero_momentum=True)
    J_gm = dyn.J_gm[ROWS]
    normal = np.linalg.svd(J_gm)[2][-1]  # the task's null direction
    row = 0.6 * J_gm[0] + 0.8 * J_gm[1]
    row *= np.linalg.norm(dyn.H_hat_fm) / np.linalg.norm(row)
    xdot, phidot_f = np.array([0.1, 0.0]), np.zeros(1)
    primary = np.linalg.pinv(J_gm) @ xdot
    for eps in (1e-1, 1e-2, 1e-4, 1e-6, 1e-8):
        H_fm = (row + eps * np.linalg.norm(row) * normal)[None, :]
        H_hat = dyn.H_hat.copy()
        H_hat[3:, :3], H_hat[:3, 3:] = H_fm, H_fm.T
        near = dataclasses.replace(dyn, H_hat=H_hat)
        cmd = reactionless_control(near, np.zeros(3), phidot_f, xdot, True, dt, cfg)
        assert np.linalg.norm(J_gm @ cmd - xdot) <= TOL * np.linalg.norm(xdot)
        e = float(np.linalg.norm(H_fm @ primary))
        bound = np.linalg.norm(primary) + e / (math.sqrt(cfg.relaxation_gamma) * np.linalg.norm(H_fm))
        assert np.linalg.norm(cmd) <= bound * (1 + 1e-12)
        exact = np.linalg.solve(np.vstack([J_gm, H_fm]), np.append(xdot, 0.0))
        if eps <= 1e-4:
            assert np.linalg.norm(exact) > 100 * bound  # what the fallback keeps the arm from
    assert np.linalg.norm(cmd - primary) < 1e-6 * np.linalg.norm(primary)  # at the conflict: eq. (12) alone


def test_moving_is_the_rows_inside_the_move() -> None:
    """TrialSetup.moving is t_k + Δt < t_f, and ẋ_e^d is zero on every row outside it (eq. 22)."""
    config = TrialConfig(duration_s=4.0)
    s = build_trial(config)
    t = np.arange(s.n_rows) * config.control_period_s
    assert s.moving.dtype == bool and s.moving.shape == (s.n_rows,)
    np.testing.assert_array_equal(s.moving, t + config.control_period_s < config.trajectory.duration_s)
    assert not s.xdot_des_next[~s.moving].any() and np.abs(s.xdot_des_next[s.moving]).max() > 0.0


def test_config_accepts_reactionless_and_lists_it() -> None:
    assert with_overrides(TrialConfig(), {"controller.kind": "reactionless"}).controller.kind == "reactionless"
    with pytest.raises(ParameterError, match="reactionless"):
        with_overrides(TrialConfig(), {"controller.kind": "reactionles"})


def _tip_rms(trial: spacebot.Trial, t_end: float) -> float:
    t = np.asarray(trial.t)
    tip = np.asarray(trial.tip_deflection).reshape(len(t), -1)
    return float(np.sqrt(np.mean(np.sum(tip[t <= t_end] ** 2, axis=1))))


def test_the_move_leaves_the_appendage_at_rest_where_the_null_space_allows() -> None:
    """Physics: the first second of the move (γ ≥ γ_0 there, the coupling exact) on the idealised plant
    excites the appendage less than 1/50 as much as the rigid law's, which puts its reaction into it."""
    trials = {
        kind: run_trial(TrialConfig(duration_s=1.0, controller=ControllerConfig(kind=kind)), engine="python")
        for kind in ("rigid", "reactionless")
    }
    rigid, reactionless = (_tip_rms(trials[k], 1.0) for k in ("rigid", "reactionless"))
    assert rigid > 1e-3  # the rigid law does excite it (mm)
    assert reactionless < rigid / 50


def _tip_rms_between(trial: spacebot.Trial, t_start: float, t_end: float) -> float:
    t = np.asarray(trial.t)
    tip = np.asarray(trial.tip_deflection).reshape(len(t), -1)
    window = (t >= t_start) & (t <= t_end)
    return float(np.sqrt(np.mean(np.sum(tip[window] ** 2, axis=1))))


def test_the_residual_vibration_decays_after_the_move(core) -> None:  # type: ignore[no-untyped-def]
    """Physics, default experiment (compiled engine, 10 s): after t_f the tip deflection of the last second is
    below 1/20 of the first second's; with D_c = 0 (no suppression) it is not, so the decay is eq. (16)'s damping."""
    base = with_overrides(robot_config("paper"), {"controller.kind": "reactionless", "duration_s": 10.0})
    t_f = base.trajectory.duration_s
    ratio = {}
    for D_c in (base.controller.D_c, 0.0):
        trial = run_trial(with_overrides(base, {"controller.D_c": D_c}), engine="compiled")
        ratio[D_c] = _tip_rms_between(trial, 9.0, 10.0) / _tip_rms_between(trial, t_f, t_f + 1.0)
    assert ratio[base.controller.D_c] < 1 / 20
    assert ratio[0.0] > 0.5


# --------------------------------------------------------------------------------------------------
# The compiled twin


@pytest.fixture
def core():  # type: ignore[no-untyped-def]
    require_compiled()
    return engine.load_core()


@pytest.mark.parametrize("gamma_0", [0.01, 0.9])  # the second puts most states in the fallback band
def test_compiled_law_is_the_python_one(gamma_0: float, core, robot, rng: np.random.Generator) -> None:  # type: ignore[no-untyped-def]
    """Laws.reactionless (C++) is reactionless_control, in both phases, inside and outside the band."""
    cfg = ControllerConfig(
        kind="reactionless", relaxation_gamma=gamma_0, D_q=0.7, null_space="authority", authority_bandwidth_hz=1.0
    )
    dt = 0.002
    laws = core.twins.Laws(engine.law_spec(cfg), dt)
    for _ in range(6):
        q, v = random_state(robot, rng)
        dyn = coupled_dynamics(robot, q, v)
        ref, phidot_f, xdot = rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.3, 0.3, 1), rng.uniform(-0.1, 0.1, 2)
        extra = rng.uniform(-2.0, 2.0, 3)
        for moving in (True, False):
            a = None if moving else extra
            want = reactionless_control(dyn, ref, phidot_f, xdot, moving, dt, cfg, ROWS, a)
            blocks = (dyn.J_gm[ROWS], dyn.J_gf[ROWS], dyn.H_hat_fm, dyn.c_hat_f, ref, phidot_f, xdot, moving)
            got = laws.reactionless(*blocks, np.zeros(0) if a is None else a, dyn.H_hat_f)
            assert np.linalg.norm(got - want) <= TOL * np.linalg.norm(want)


@pytest.mark.slow
@pytest.mark.parametrize("case", ["default-experiment", "idealised"])
def test_compiled_trial_is_the_python_one(case: str, core) -> None:  # type: ignore[no-untyped-def]
    """Whole trials, both phases, agree between the engines array by array to 1e-9."""
    base = robot_config("paper") if case == "default-experiment" else TrialConfig()
    config = with_overrides(base, {"controller.kind": "reactionless", "duration_s": 4.0})
    compiled, python = run_trial(config, engine="compiled"), run_trial(config, engine="python")
    assert_engines_agree(compiled, python, case)
