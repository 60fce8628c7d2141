"""The paper's laws against their equations' defining properties (eq. 12-18, 25), the bounded pseudo-inverses,
and the controller's model state."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import spacebot
from spacebot.control import null_space
from spacebot.control.controller import ControlInput, Controller
from spacebot.control.laws import (
    end_point_task,
    rigid_control,
    simultaneous_control,
    suppression_acceleration,
    suppression_control,
    task_index,
)
from spacebot.control.pinv import damped_pinv, row_pinv
from spacebot.dynamics import coupled_dynamics, null_space_authority, null_space_gamma, null_space_projector
from spacebot.sim.config import ControllerConfig, ServoConfig
from spacebot.sim.plant import Plant
from tests.conftest import random_state

DT = 0.002
ROWS = [0, 1]


def _case(robot: spacebot.SpaceRobot, rng: np.random.Generator):  # type: ignore[no-untyped-def]
    q, v = random_state(robot, rng)
    dyn = coupled_dynamics(robot, q, v, zero_momentum=True)
    return dyn, v[robot.arm_v], v[robot.app_v]


def _null_space_basis(J: np.ndarray) -> np.ndarray:
    """An orthonormal basis of the null space of J, from its SVD (columns)."""
    _, sigma, Vt = np.linalg.svd(J)
    rank = int(np.sum(sigma > 1e-12 * sigma.max()))
    return Vt[rank:].T


def _eq17_one_joint(dyn, phidot_m: np.ndarray, phidot_f: np.ndarray, cfg: ControllerConfig) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Eq. (16)-(17) written out for one appendage joint: Ĥ_fm⁺ = Ĥ_fmᵀ / |Ĥ_fm|²."""
    h = dyn.H_hat_fm[0]
    accel = h / (h @ h) * (cfg.D_c * phidot_f[0] - dyn.c_hat_f[0]) - cfg.D_q * phidot_m
    return phidot_m + DT * accel


def test_end_point_task_is_eq12(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Eq. (12)'s parts: the task's rate realises J_gm φ̇_m = ẋ_e^d − J_gf φ̇_f with the least norm (no component
    in the null space of J_gm, from the SVD), and J_gm P = 0 (any ζ through P leaves the end point alone)."""
    cfg = ControllerConfig(singular_value_threshold=0.0)
    for _ in range(10):
        dyn, _, phidot_f = _case(robot, rng)
        xdot = rng.uniform(-0.1, 0.1, 2)
        task = end_point_task(dyn, phidot_f, xdot, cfg)
        J_gm = dyn.J_gm[ROWS]
        np.testing.assert_allclose(J_gm @ task.rate, xdot - dyn.J_gf[ROWS] @ phidot_f, atol=1e-12)
        N = _null_space_basis(J_gm)
        np.testing.assert_allclose(N.T @ task.rate, 0.0, atol=1e-12)
        np.testing.assert_allclose(J_gm @ task.projector, 0.0, atol=1e-12)
        np.testing.assert_allclose(task.projector, N @ N.T, atol=1e-12)


def test_simultaneous_tracks_end_point_velocity(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Eq. (18), primary task: J_gm φ̇_m^d + J_gf φ̇_f = ẋ_e^d, whatever the null-space term does."""
    cfg = ControllerConfig(singular_value_threshold=0.0)
    for _ in range(20):
        dyn, phidot_m, phidot_f = _case(robot, rng)
        xdot = rng.uniform(-0.1, 0.1, 2)
        cmd = simultaneous_control(dyn, phidot_m, phidot_f, xdot, DT, cfg)
        np.testing.assert_allclose(dyn.J_gm[ROWS] @ cmd + dyn.J_gf[ROWS] @ phidot_f, xdot, atol=1e-12)


def test_simultaneous_null_space_term_is_eq17_projected(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Eq. (18)'s second term: the command's null-space component of J_gm is that of eq. (17)'s rates,
    with the null space from the SVD of J_gm (no pseudo-inverse of the law's)."""
    cfg = ControllerConfig(singular_value_threshold=0.0)
    for _ in range(10):
        dyn, phidot_m, phidot_f = _case(robot, rng)
        cmd = simultaneous_control(dyn, phidot_m, phidot_f, rng.uniform(-0.1, 0.1, 2), DT, cfg)
        N = _null_space_basis(dyn.J_gm[ROWS])
        assert N.shape == (3, 1)  # 3 joints, 2 task rows: one redundant direction
        zeta = _eq17_one_joint(dyn, phidot_m, phidot_f, cfg)
        np.testing.assert_allclose(N.T @ cmd, N.T @ zeta, rtol=1e-10, atol=1e-13)


def test_null_space_projector_is_an_orthogonal_projector(rng: np.random.Generator) -> None:
    """I − J⁺J is symmetric and idempotent, annihilated by J, and the identity on J's null space;
    so is the law's projector with the damped J⁺ away from singularities."""
    for rows in (1, 2, 3):
        J = rng.uniform(-1, 1, (rows, 4))
        for J_pinv in (None, damped_pinv(J, 0.0, 0.0)):
            P = null_space_projector(J, J_pinv)
            np.testing.assert_allclose(P, P.T, atol=1e-14)
            np.testing.assert_allclose(P @ P, P, atol=1e-14)
            np.testing.assert_allclose(J @ P, 0.0, atol=1e-14)
            N = _null_space_basis(J)
            np.testing.assert_allclose(P @ N, N, atol=1e-14)
            assert np.trace(P) == pytest.approx(4 - rows)


def test_suppression_realises_eq14(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Eq. (17) with D_q = 0: the acceleration it holds satisfies Ĥ_fm φ̈_m = D_c φ̇_f − ĉ_f (eq. 14)."""
    cfg = ControllerConfig(D_c=0.7, D_q=0.0)
    for _ in range(10):
        dyn, phidot_m, phidot_f = _case(robot, rng)
        accel = (suppression_control(dyn, phidot_m, phidot_f, DT, cfg) - phidot_m) / DT
        np.testing.assert_allclose(dyn.H_hat_fm @ accel, cfg.D_c * phidot_f - dyn.c_hat_f, rtol=1e-10)
        # and it is the minimum-norm such acceleration: it lies in the row space of Ĥ_fm
        assert np.linalg.matrix_rank(np.vstack([dyn.H_hat_fm, accel])) == 1


def test_suppression_damps_the_appendage(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Eq. (16)'s acceleration (D_q = 0) prescribed on the full free-floating robot (the plant's eq. 4: RNEA and
    CRBA, the base free, eq. 5 on the appendage) gives eq. (15): Ĥ_f φ̈_f + (D_c + D_f) φ̇_f + K_f φ_f = 0, so the
    appendage's energy ½ Ĥ_f φ̇_f² + ½ K_f φ_f² changes at the rate −(D_c + D_f) φ̇_f², faster than with D_c = 0."""
    plant = Plant(robot, ServoConfig(), DT)
    K_f, D_f = robot.stiffness[0], robot.damping[0]
    for _ in range(10):
        q, v = random_state(robot, rng)
        dyn = coupled_dynamics(robot, q, v, zero_momentum=True)  # the state: its base rate from zero momentum
        phi_f, phidot_f = q[robot.app_q], dyn.v[robot.app_v]
        power = {}
        for D_c in (0.0, 5.0):
            a_m = suppression_acceleration(dyn, dyn.v[robot.arm_v], phidot_f, ControllerConfig(D_c=D_c, D_q=0.0))
            a, _ = plant.accelerations(q, dyn.v, a_m)
            np.testing.assert_array_equal(a[robot.arm_v], a_m)  # no torque limit changed the prescribed motion
            residual = dyn.H_hat_f @ a[robot.app_v] + (D_c + D_f) * phidot_f + K_f * phi_f
            np.testing.assert_allclose(residual, 0.0, atol=1e-10)
            power[D_c] = float(phidot_f @ (dyn.H_hat_f @ a[robot.app_v] + K_f * phi_f))
            assert power[D_c] == pytest.approx(-(D_c + D_f) * float(phidot_f @ phidot_f), rel=1e-8, abs=1e-14)
        assert power[5.0] < power[0.0] <= 0.0


def test_joint_damping_slows_the_arm(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Eq. (16)'s −D_q φ̇_m: the arm rates that do not reach the appendage (the null space of Ĥ_fm, from the SVD)
    are scaled by 1 − Δt D_q over one period of eq. (17); along Ĥ_fm eq. (14) holds with the damping added."""
    cfg = ControllerConfig(D_c=0.0, D_q=1.0)
    for _ in range(10):
        dyn, phidot_m, _ = _case(robot, rng)
        cmd = suppression_control(dyn, phidot_m, np.zeros(1), DT, cfg)
        N = _null_space_basis(dyn.H_hat_fm)
        assert N.shape == (3, 2)
        np.testing.assert_allclose(N.T @ cmd, (1.0 - DT * cfg.D_q) * (N.T @ phidot_m), rtol=1e-12, atol=1e-15)
        assert np.linalg.norm(N.T @ cmd) < np.linalg.norm(N.T @ phidot_m)
        accel = (cmd - phidot_m) / DT
        np.testing.assert_allclose(dyn.H_hat_fm @ accel, -dyn.c_hat_f - cfg.D_q * dyn.H_hat_fm @ phidot_m, rtol=1e-9)


def test_rigid_control_eq25(robot: spacebot.SpaceRobot) -> None:
    rigid = robot.locked()
    q = rigid.initial_configuration()
    dyn = coupled_dynamics(rigid, q, np.zeros(rigid.model.nv))
    xdot = np.array([0.05, -0.02])
    cmd = rigid_control(dyn, xdot, ControllerConfig(kind="rigid"))
    np.testing.assert_allclose(dyn.J_gm[ROWS] @ cmd, xdot, atol=1e-13)
    np.testing.assert_allclose(cmd, np.linalg.pinv(dyn.J_gm[ROWS]) @ xdot, atol=1e-13)


def test_damped_pinv_is_exact_away_from_singularities(rng: np.random.Generator) -> None:
    for _ in range(10):
        J = rng.uniform(-0.2, 0.2, (2, 3))
        if np.linalg.svd(J, compute_uv=False)[-1] < 0.05:
            continue
        np.testing.assert_allclose(damped_pinv(J, 0.02, 0.02), np.linalg.pinv(J), atol=1e-12)
    h = rng.uniform(-1, 1, (1, 3))
    np.testing.assert_allclose(row_pinv(h), np.linalg.pinv(h), atol=1e-12)


def test_damped_pinv_bounded_at_singularities() -> None:
    lam = 0.02
    for sigma in (0.0, 1e-9, 1e-4, 0.01):
        J = np.array([[0.2, 0.1, 0.0], [0.0, sigma, 0.0]])
        Jp = damped_pinv(J, threshold=0.02, max_damping=lam)
        assert np.all(np.isfinite(Jp))
        # the damped inverse of a singular value σ is σ/(σ²+λ²) ≤ 1/(2λ), with λ ≤ max_damping
        assert np.linalg.norm(Jp, 2) <= max(1 / (2 * lam * np.sqrt(1 - (sigma / 0.02) ** 2)), 1 / 0.2) + 1e-9
    assert np.all(np.isfinite(row_pinv(np.zeros((1, 3)))))


def test_damped_pinv_is_damped_least_squares(rng: np.random.Generator) -> None:
    """One, two and three rows against Jᵀ(JJᵀ + λ²I)⁻¹ with λ² from the SVD's σ_min, inside the
    damped band (σ_min < threshold) and outside it."""
    threshold, max_damping = 0.02, 0.03
    cases = [(1, 0.005), (1, 0.5), (2, 0.0), (2, 0.004), (2, 0.015), (2, 0.3), (3, 0.0), (3, 0.01), (3, 0.2)]
    for rows, sigma in cases:
        U, _ = np.linalg.qr(rng.standard_normal((rows, rows)))
        V, _ = np.linalg.qr(rng.standard_normal((4, 4)))
        J = U @ np.diag([*[0.4, 0.3][: rows - 1], sigma]) @ V[:rows]
        s_min = np.linalg.svd(J, compute_uv=False)[-1]
        lam2 = max_damping**2 * (1 - (s_min / threshold) ** 2) if s_min < threshold else 0.0
        expected = J.T @ np.linalg.inv(J @ J.T + lam2 * np.eye(rows))
        np.testing.assert_allclose(damped_pinv(J, threshold, max_damping), expected, rtol=1e-10, atol=1e-12)
    assert damped_pinv(np.zeros((0, 3))).shape == (3, 0)


def test_relaxation_fades_the_null_space_term(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Lower-priority relaxation: with relaxation_gamma = 1 the null-space component of the command is eq. (17)'s
    (written out) scaled by γ, the trace form tr(Ĥ_fm N Nᵀ Ĥ_fmᵀ) / tr(Ĥ_fm Ĥ_fmᵀ) with N the SVD's null-space
    basis; the end-point task is kept."""
    cfg = ControllerConfig(D_c=5.0, singular_value_threshold=0.0, relaxation=True, relaxation_gamma=1.0)
    for _ in range(5):
        dyn, phidot_m, phidot_f = _case(robot, rng)
        xdot = rng.uniform(-0.1, 0.1, 2)
        relaxed = null_space.simultaneous_control(dyn, phidot_m, phidot_f, xdot, DT, cfg)
        J = dyn.J_gm[ROWS]
        N = _null_space_basis(J)
        h = dyn.H_hat_fm
        gamma = np.trace(h @ N @ N.T @ h.T) / np.trace(h @ h.T)
        assert 0.0 < gamma < 1.0
        zeta = _eq17_one_joint(dyn, phidot_m, phidot_f, cfg)
        np.testing.assert_allclose(N.T @ relaxed, gamma * (N.T @ zeta), rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(J @ relaxed + dyn.J_gf[ROWS] @ phidot_f, xdot, atol=1e-12)


def test_paper_null_space_is_the_paper_law(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """With the paper's null space and no relaxation, eq. (18) as configured is eq. (18) as the paper writes it."""
    cfg = ControllerConfig()
    assert cfg.null_space == "paper" and not cfg.relaxation
    dyn, phidot_m, phidot_f = _case(robot, rng)
    xdot = rng.uniform(-0.1, 0.1, 2)
    np.testing.assert_array_equal(
        null_space.simultaneous_control(dyn, phidot_m, phidot_f, xdot, DT, cfg),
        simultaneous_control(dyn, phidot_m, phidot_f, xdot, DT, cfg),
    )


def test_null_space_gamma_is_the_trace_form(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """γ of the exact projector: |Ĥ_fm P|² / |Ĥ_fm|² = tr(Ĥ_fm P Ĥ_fmᵀ) / tr(Ĥ_fm Ĥ_fmᵀ), and
    null_space_authority is that γ at rest, with P from an independent null-space basis."""
    for _ in range(10):
        q, _ = random_state(robot, rng)
        dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
        N = _null_space_basis(dyn.J_gm[ROWS])
        h = dyn.H_hat_fm
        trace_form = np.trace(h @ N @ N.T @ h.T) / np.trace(h @ h.T)
        assert null_space_gamma(h, N @ N.T) == pytest.approx(trace_form, rel=1e-12)
        assert null_space_authority(robot, q) == pytest.approx(trace_form, rel=1e-9)
    assert null_space_gamma(np.zeros((1, 3)), np.eye(3)) == 0.0


def test_controller_uses_the_equilibrium_model(robot: spacebot.SpaceRobot) -> None:
    """Eq. (20)-(21): the control model has φ_f = 0 whatever the appendage does."""
    ctrl = Controller(robot, ControllerConfig(), DT)
    inp = ControlInput(np.array([0, 0, 0.3]), np.array([1.0, -0.5, 0.2]), np.zeros(3), np.array([0.1]), np.zeros(2))
    q, v = ctrl.model_state(inp)
    assert q[robot.app_q].tolist() == [0.0]
    assert robot.base_yaw(q) == pytest.approx(0.3)
    np.testing.assert_array_equal(q[robot.arm_q], inp.phi_m)
    assert v[robot.app_v].tolist() == [0.1]
    cmd = ctrl.command(inp)
    assert cmd.shape == (3,) and np.all(np.abs(cmd) <= ControllerConfig().max_command_radps)
    short = inp._replace(phi_m=np.array([1.0, -0.5]))  # one arm angle missing: refused, not read past the end
    with pytest.raises(ValueError, match="do not match the control model's joints"):
        ctrl.model_state(short)


def test_controller_clips_the_command(robot: spacebot.SpaceRobot) -> None:
    """Every commanded rate is bounded by max_command_radps; a NaN passes through (the loop stops on it)."""
    cfg = ControllerConfig(max_command_radps=0.05)
    ctrl = Controller(robot, cfg, DT)
    inp = ControlInput(np.zeros(3), robot.initial_arm_angles_rad, np.zeros(3), np.zeros(1), np.array([5.0, -5.0]))
    cmd = ctrl.command(inp)
    assert np.abs(cmd).max() == pytest.approx(0.05) and ctrl.last_command is cmd
    dyn = ctrl.dynamics(inp)
    assert np.isnan(ctrl.law(dyn, inp._replace(xdot_des=np.array([np.nan, 0.0])))).any()


def test_task_rows_select_the_controlled_rows(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """A contiguous task is a slice (a view), any other a list; bad rows are refused with the rule."""
    from spacebot.errors import ParameterError

    assert task_index((0, 1)) == slice(0, 2) and task_index((0, 1, 2, 3, 4, 5)) == slice(0, 6)
    assert task_index((0, 2)) == [0, 2]
    for bad in ((), (1, 0), (0, 0), (0, 6)):
        with pytest.raises(ParameterError, match="task rows"):
            task_index(bad)
    # the rigid law on rows (0, 1, 5) realises ẋ and ẏ and zero yaw rate of the end point
    rigid = robot.locked()
    dyn = coupled_dynamics(rigid, rigid.initial_configuration(), np.zeros(rigid.model.nv))
    xdot = rng.normal(size=2) * 0.05
    cmd = rigid_control(dyn, np.array([*xdot, 0.0]), ControllerConfig(), task_index((0, 1, 5)))
    np.testing.assert_allclose(dyn.J_gm[[0, 1, 5]] @ cmd, [*xdot, 0.0], atol=1e-10)


def test_model_state_attitude_is_the_gyroscopes_rotation(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """The control model's base orientation, through Pinocchio's kinematics, is R = R_z R_y R_x of the
    measured roll-pitch-yaw (pin.rpy.rpyToMatrix's convention), for any attitude."""
    ctrl = Controller(robot, ControllerConfig(), DT)
    data = robot.model.createData()
    for rpy in rng.uniform(-3.1, 3.1, (50, 3)):
        inp = ControlInput(rpy, robot.initial_arm_angles_rad, np.zeros(3), np.zeros(1), np.zeros(2))
        q, _ = ctrl.model_state(inp)
        assert abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-15
        pin.forwardKinematics(robot.model, data, q)
        np.testing.assert_allclose(data.oMi[1].rotation, pin.rpy.rpyToMatrix(rpy), atol=1e-14)


def test_controller_evaluates_into_its_own_data(robot: spacebot.SpaceRobot) -> None:
    """The controller's model evaluation leaves the robot's Pinocchio data alone."""
    ctrl = Controller(robot, ControllerConfig(), DT)
    pin.forwardKinematics(robot.model, robot.data, robot.initial_configuration())
    before = robot.data.oMi[1].copy()
    inp = ControlInput(np.array([0.1, -0.2, 0.3]), np.array([1.0, -0.5, 0.2]), np.ones(3), np.ones(1), np.zeros(2))
    ctrl.command(inp)
    assert robot.data.oMi[1].isApprox(before, 0.0)
