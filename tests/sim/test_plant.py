"""The plant: prescribed-acceleration servos, the passive joint, and the RK4 integrator's physics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import spacebot
from spacebot.analysis.metrics import damping_ratio_log_decrement
from spacebot.dynamics import coupled_dynamics
from spacebot.sim.config import ServoConfig
from spacebot.sim.plant import Plant, solve_spd

DT = 0.002


def _plant(robot: spacebot.SpaceRobot, **servo: float | str) -> Plant:
    return Plant(robot, ServoConfig(**servo), DT)  # type: ignore[arg-type]


def test_solve_spd_solves_and_refuses_indefinite_matrices(rng: np.random.Generator) -> None:
    """The plant's SPD solve: A x = b to round-off, the caller's arrays kept; a matrix that is not
    positive definite, or a non-finite system, raises LinAlgError (the loop reports it as a divergence)."""
    for n in (1, 6, 7):
        M = rng.standard_normal((n, n))
        A, b = M @ M.T + n * np.eye(n), rng.standard_normal(n)
        A0, b0 = A.copy(), b.copy()
        np.testing.assert_allclose(A @ solve_spd(A, b), b, atol=1e-12)
        np.testing.assert_array_equal(A, A0)
        np.testing.assert_array_equal(b, b0)
    for bad in (np.diag([1.0, -1.0, 2.0]), np.array([[1.0, 2.0], [2.0, 1.0]])):
        with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
            solve_spd(bad, np.ones(bad.shape[0]))
    for A, b in ((np.diag([1.0, np.nan]), np.ones(2)), (np.eye(2), np.array([1.0, np.inf]))):
        with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
            solve_spd(A, b)


def test_accelerations_satisfy_eq4(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """Zero base wrench, eq. (5) on the appendage, the prescribed arm acceleration: RNEA agrees."""
    plant = _plant(robot)
    for _ in range(10):
        q = pin.integrate(robot.model, robot.initial_configuration(), rng.uniform(-0.5, 0.5, robot.model.nv))
        v = rng.uniform(-0.5, 0.5, robot.model.nv)
        a_m = rng.uniform(-2, 2, 3)
        a, tau_m = plant.accelerations(q, v, a_m)
        np.testing.assert_array_equal(a[robot.arm_v], a_m)
        tau = pin.rnea(robot.model, robot.data, q, v, a)
        np.testing.assert_allclose(tau[robot.base_v], 0.0, atol=1e-10)
        np.testing.assert_allclose(tau[robot.app_v], plant.passive_torque(q, v), atol=1e-10)
        np.testing.assert_allclose(tau[robot.arm_v], tau_m, atol=1e-10)


def test_ideal_servo_reaches_the_command(robot: spacebot.SpaceRobot) -> None:
    plant = _plant(robot)
    cmd = np.array([0.3, -0.2, 0.1])
    plant.step(cmd)
    np.testing.assert_allclose(plant.v[robot.arm_v], cmd, atol=1e-12)
    with pytest.raises(ValueError, match="one rate per arm joint"):
        plant.step(cmd[:2])


def test_lag_servo_is_first_order(robot: spacebot.SpaceRobot) -> None:
    """φ̇_m(t) = cmd (1 − e^(−t/τ)), and the RK4 error shrinks at 4th order with the substeps."""
    tau = 0.01
    cmd = np.array([0.2, 0.1, -0.1])
    exact = cmd * (1 - np.exp(-5 * DT / tau))
    errors = []
    for substeps in (1, 4):
        plant = Plant(robot, ServoConfig(model="lag", time_constant_s=tau), DT, substeps)
        for _ in range(5):
            plant.step(cmd)
        errors.append(np.abs(plant.v[robot.arm_v] - exact).max())
    assert errors[0] < 2e-5 * np.abs(cmd).max()
    assert errors[1] < errors[0] / 150  # 4^4 = 256 for a 4th-order method


def test_rate_and_torque_limits(robot: spacebot.SpaceRobot) -> None:
    plant = _plant(robot, rate_limit_radps=0.1)
    plant.step(np.array([1.0, -1.0, 0.05]))
    np.testing.assert_allclose(plant.v[robot.arm_v], [0.1, -0.1, 0.05], atol=1e-12)
    free = _plant(robot).step(np.array([1.0, 0.0, 0.0])).tau_m
    limit = 0.5 * np.abs(free).max()
    limited = _plant(robot, torque_limit_nm=limit)
    result = limited.step(np.array([1.0, 0.0, 0.0]))
    assert np.abs(result.tau_m).max() <= limit + 1e-9
    assert limited.v[robot.arm_v][0] < 1.0  # the saturated joint could not reach the command


def test_free_vibration_frequency_and_damping(robot: spacebot.SpaceRobot) -> None:
    """Arm held, appendage released from 0.05 rad: the mode of eq. (15) with D_c = 0."""
    plant = _plant(robot)
    plant.q[robot.app_q] = 0.05
    dyn = coupled_dynamics(robot, plant.q, np.zeros(robot.model.nv))
    H_f, K, D = dyn.H_hat_f[0, 0], robot.stiffness[0], robot.damping[0]
    omega_n = np.sqrt(K / H_f)
    zeta = D / (2 * np.sqrt(K * H_f))
    n = 3000
    t, phi = np.arange(n) * DT, np.empty(n)
    for k in range(n):
        phi[k] = plant.q[robot.app_q][0]
        plant.step(np.zeros(3))
    crossings = t[1:][(phi[:-1] > 0) & (phi[1:] <= 0)]
    period = np.mean(np.diff(crossings))
    omega_d = omega_n * np.sqrt(1 - zeta**2)
    assert 2 * np.pi / period == pytest.approx(omega_d, rel=2e-3)
    assert damping_ratio_log_decrement(t, phi) == pytest.approx(zeta, rel=0.05)


def _momentum_and_scale(robot: spacebot.SpaceRobot, plant: Plant, steps: int, cmd_of_t) -> tuple[float, float]:
    """Largest drift of the centroidal momentum, relative to the arm's own momentum scale."""
    data = robot.model.createData()
    h0 = pin.computeCentroidalMomentum(robot.model, data, plant.q, plant.v).vector.copy()
    drift, scale = 0.0, 0.0
    for k in range(steps):
        plant.step(cmd_of_t(k * DT))
        h = pin.computeCentroidalMomentum(robot.model, data, plant.q, plant.v).vector
        drift = max(drift, float(np.abs(h - h0).max()))
        H = pin.crba(robot.model, data, plant.q)
        H = np.triu(H) + np.triu(H, 1).T
        scale = max(scale, float(np.abs(H[:6][:, robot.arm_v] @ plant.v[robot.arm_v]).max()))
    return drift, scale


def test_rk4_conserves_momentum(robot: spacebot.SpaceRobot) -> None:
    """Zero gravity, no external wrench: linear and angular momentum are conserved (10 s)."""

    def cmd(t: float) -> np.ndarray:
        return 0.4 * np.array([np.sin(2 * t), np.cos(3 * t) - 1, np.sin(5 * t)])

    plant = _plant(robot)
    plant.q[robot.app_q] = 0.05
    drift, scale = _momentum_and_scale(robot, plant, 5000, cmd)
    assert scale > 0.05
    assert drift <= 1e-6 * scale, f"momentum drift {drift:.2e} vs arm momentum scale {scale:.2e}"
