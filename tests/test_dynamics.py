"""Eq. (4)-(11) against physics: Pinocchio's own algorithms, momentum, and finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import spacebot
from spacebot.dynamics import base_factor, coupled_dynamics, null_space_authority
from tests.conftest import random_state

N_CASES = 25


def test_generalized_inertia_is_spd(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    for _ in range(N_CASES):
        q, v = random_state(robot, rng)
        dyn = coupled_dynamics(robot, q, v)
        np.testing.assert_array_equal(dyn.H, dyn.H.T)
        np.testing.assert_allclose(dyn.H_hat, dyn.H_hat.T, atol=1e-15)
        assert np.linalg.eigvalsh(dyn.H_hat).min() > 0
        # The Schur complement is "softer" than the fixed-base joint inertia (base free to recoil).
        assert np.linalg.eigvalsh(dyn.H[np.ix_(robot.joint_v, robot.joint_v)] - dyn.H_hat).min() > -1e-12


def test_base_factor_solves_with_the_base_block(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """H_b X = H_bc for the X = H_b⁻¹ H_bc solved with the Cholesky factor (H_b, H_bc: the base rows of CRBA's H,
    eq. 9); a base block that is not positive definite raises LinAlgError."""
    for _ in range(N_CASES):
        q, _ = random_state(robot, rng)
        H = pin.crba(robot.model, robot.data, q)
        H = np.triu(H) + np.triu(H, 1).T
        b, joints = robot.base_v, robot.joint_v
        H_b, H_bc = H[b][:, b], H[b][:, joints]
        factor = base_factor(H_b, H_bc)
        np.testing.assert_allclose(H_b @ factor.Hb_inv_Hbc, H_bc, rtol=0, atol=1e-12 * np.abs(H_bc).max())
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        base_factor(np.diag([1.0, -1.0, 1.0]), np.ones((3, 2)))


def test_base_block_is_total_mass(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    q, v = random_state(robot, rng)
    dyn = coupled_dynamics(robot, q, v)
    np.testing.assert_allclose(dyn.H[:3, :3], robot.total_mass_kg * np.eye(3), rtol=0, atol=1e-12)


def test_velocity_terms_are_rnea(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    q, v = random_state(robot, rng)
    dyn = coupled_dynamics(robot, q, v)
    np.testing.assert_allclose(dyn.c, pin.nonLinearEffects(robot.model, robot.data, q, v), atol=1e-14)


def test_aba_satisfies_eq6(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Zero base wrench, random joint torques: ABA's φ̈ obeys Ĥ φ̈ + ĉ = τ (eq. 6) to 1e-9."""
    for _ in range(N_CASES):
        q, v = random_state(robot, rng)
        tau = np.zeros(robot.model.nv)
        tau[robot.joint_v] = rng.uniform(-1, 1, robot.n_arm + robot.n_app)
        a = pin.aba(robot.model, robot.data, q, v, tau)
        dyn = coupled_dynamics(robot, q, v)
        residual = dyn.H_hat @ a[robot.joint_v] + dyn.c_hat - tau[robot.joint_v]
        assert np.abs(residual).max() < 1e-9


def _zero_momentum_velocity(robot: spacebot.SpaceRobot, q: np.ndarray, phidot: np.ndarray) -> np.ndarray:
    """Full v with the base velocity that keeps the total momentum zero (upper row of eq. 4)."""
    H = pin.crba(robot.model, robot.data, q)
    H = np.triu(H) + np.triu(H, 1).T
    v = np.zeros(robot.model.nv)
    v[robot.joint_v] = phidot
    b = robot.base_v
    v[b] = -np.linalg.solve(H[b, b], H[b][:, robot.joint_v] @ phidot)
    return v


def _end_point_velocity(robot: spacebot.SpaceRobot, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    pin.forwardKinematics(robot.model, robot.data, q, v)
    return pin.getFrameVelocity(robot.model, robot.data, robot.end_point_frame_id, pin.LOCAL_WORLD_ALIGNED).vector


def test_generalized_jacobian_zero_momentum(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """J_g φ̇ is the end-point velocity of a zero-momentum motion (eq. 10), to 1e-9."""
    for _ in range(N_CASES):
        q, _ = random_state(robot, rng)
        phidot = rng.uniform(-1, 1, robot.n_arm + robot.n_app)
        v = _zero_momentum_velocity(robot, q, phidot)
        dyn = coupled_dynamics(robot, q, v)
        assert np.abs(dyn.momentum).max() < 1e-12
        np.testing.assert_allclose(dyn.J_g @ phidot, _end_point_velocity(robot, q, v), rtol=0, atol=1e-9)
        np.testing.assert_allclose(dyn.J_gm @ phidot[:3] + dyn.J_gf @ phidot[3:], dyn.J_g @ phidot, atol=1e-15)


def test_generalized_jacobian_with_momentum(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """With any base momentum, ẋ_e = J_g φ̇ + drift."""
    for _ in range(N_CASES):
        q, v = random_state(robot, rng)
        dyn = coupled_dynamics(robot, q, v)
        assert np.abs(dyn.momentum).max() > 1e-3
        np.testing.assert_allclose(dyn.J_g @ v[robot.joint_v] + dyn.drift, _end_point_velocity(robot, q, v), atol=1e-9)


def test_generalized_jacobian_finite_difference(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """A short simulated zero-momentum motion moves the end point by J_g φ̇ h (to O(h²))."""
    q0, _ = random_state(robot, rng)
    phidot = rng.uniform(-1, 1, robot.n_arm + robot.n_app)
    J_g = coupled_dynamics(robot, q0, np.zeros(robot.model.nv)).J_g

    def displacement(h: float, steps: int = 20) -> np.ndarray:
        q = q0.copy()
        for _ in range(steps):  # midpoint rule on the manifold
            v = _zero_momentum_velocity(robot, q, phidot)
            q_mid = pin.integrate(robot.model, q, v * h / (2 * steps))
            q = pin.integrate(robot.model, q, _zero_momentum_velocity(robot, q_mid, phidot) * h / steps)
        pin.framesForwardKinematics(robot.model, robot.data, q)
        x1 = robot.data.oMf[robot.end_point_frame_id].translation.copy()
        pin.framesForwardKinematics(robot.model, robot.data, q0)
        return x1 - robot.data.oMf[robot.end_point_frame_id].translation

    errors = []
    for h in (1e-2, 5e-3):
        errors.append(np.linalg.norm(displacement(h) - J_g[:3] @ phidot * h))
    assert errors[0] < 1e-4
    assert errors[1] < errors[0] / 3.0, "second-order convergence of the finite difference"


def test_planar_and_free_flyer_agree_in_plane(
    robot: spacebot.SpaceRobot, planar_robot: spacebot.SpaceRobot, rng: np.random.Generator
) -> None:
    for _ in range(N_CASES):
        angles = robot.initial_arm_angles_rad + rng.uniform(-0.6, 0.6, 3)
        phi_f = rng.uniform(-0.2, 0.2, 1)
        yaw, xy = rng.uniform(-1, 1), rng.uniform(-0.3, 0.3, 2)
        phidot = rng.uniform(-1, 1, 4)
        out = []
        for r in (robot, planar_robot):
            q = r.initial_configuration()
            if r.root == "planar":
                q[:4] = [*xy, np.cos(yaw), np.sin(yaw)]
            else:
                q[:7] = [*xy, 0.0, 0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]
            q[r.arm_q], q[r.app_q] = angles, phi_f
            v = np.zeros(r.model.nv)
            v[r.joint_v] = phidot
            dyn = coupled_dynamics(r, q, v)
            out.append((dyn.H_hat, dyn.c_hat, dyn.J_g[[0, 1, 5]]))
        for a, b in zip(*out, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-12)


def test_locked_model_has_same_mass_and_inertia(robot: spacebot.SpaceRobot) -> None:
    """The appendage-locked rigid model of experiment (i): same composite body at φ_f = 0."""
    q0 = robot.initial_configuration()
    rigid = robot.locked_model(q0)
    data = rigid.createData()
    q_rigid = np.delete(q0, robot.app_q)
    pin.ccrba(robot.model, robot.data, q0, np.zeros(robot.model.nv))
    pin.ccrba(rigid, data, q_rigid, np.zeros(rigid.nv))
    assert data.Ig.mass == pytest.approx(robot.data.Ig.mass, rel=1e-14)
    np.testing.assert_allclose(data.Ig.lever, robot.data.Ig.lever, atol=1e-14)
    np.testing.assert_allclose(data.Ig.inertia, robot.data.Ig.inertia, atol=1e-14)


def test_null_space_authority(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    q0 = robot.initial_configuration()
    gamma = null_space_authority(robot, q0)
    assert 0.0 < gamma < 1.0
    # With no task at all the whole coupling survives; with the full planar task (x, y, yaw: 3 rows
    # for 3 joints) nothing does.
    assert null_space_authority(robot, q0, task_rows=()) == pytest.approx(1.0)
    assert null_space_authority(robot, q0, task_rows=(0, 1, 5)) == pytest.approx(0.0, abs=1e-12)


def test_schur_complement_is_the_inverse_of_the_joint_block_of_H_inverse(
    robot: spacebot.SpaceRobot, rng: np.random.Generator
) -> None:
    """Eq. (7) against an independent algorithm: Ĥ⁻¹ is the joints' block of H⁻¹ (block inversion),
    with H⁻¹ from Pinocchio's ABA-based computeMinverse."""
    joints = robot.joint_v
    for _ in range(N_CASES):
        q, v = random_state(robot, rng)
        dyn = coupled_dynamics(robot, q, v)
        M_inv = pin.computeMinverse(robot.model, robot.data, q)
        M_inv = np.triu(M_inv) + np.triu(M_inv, 1).T  # the upper triangle is what the algorithm fills
        np.testing.assert_allclose(np.linalg.inv(dyn.H_hat), M_inv[np.ix_(joints, joints)], rtol=1e-9, atol=1e-9)


def test_zero_momentum_evaluation_replaces_the_base_velocity(
    robot: spacebot.SpaceRobot, rng: np.random.Generator
) -> None:
    """zero_momentum=True: the base velocity given is ignored, the momentum is zero, the joints' rates
    are kept, the caller's v is untouched, and ĉ is that of the zero-momentum state."""
    q, v = random_state(robot, rng)
    v_given = v.copy()
    dyn = coupled_dynamics(robot, q, v, zero_momentum=True)
    np.testing.assert_array_equal(v, v_given)
    np.testing.assert_array_equal(dyn.v[robot.joint_v], v[robot.joint_v])
    assert np.abs(dyn.momentum).max() < 1e-12
    np.testing.assert_allclose(dyn.v, _zero_momentum_velocity(robot, q, v[robot.joint_v]), atol=1e-12)
    again = coupled_dynamics(robot, q, dyn.v)
    np.testing.assert_allclose(dyn.c_hat, again.c_hat, atol=1e-14)
