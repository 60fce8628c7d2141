"""The velocity-loop servo (a geared motor's PI rate loop), eq. (17)'s reference rate, and the base's drift."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy import signal

import spacebot
from spacebot.dynamics import coupled_dynamics
from spacebot.model.registry import beam_robot
from spacebot.sim.config import ControllerConfig, PlantConfig, ServoConfig, TrialConfig, with_overrides
from spacebot.sim.plant import Plant, logged_servo_integral, nominal_arm_inertia, velocity_loop_gains
from tests.conftest import load_script

DT = 0.002
LOOP = ServoConfig(model="velocity-loop")


def _momentum(robot: spacebot.SpaceRobot, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return pin.computeCentroidalMomentum(robot.model, robot.model.createData(), q, v).vector.copy()


def test_armature_is_the_plants_own(robot: spacebot.SpaceRobot) -> None:
    """The velocity loop's plant carries n² J_rotor on each arm joint, and only there: the robot it was given
    (which the controller may share) keeps no armature, and CRBA's arm diagonal grows by exactly n² J_rotor."""
    plant = Plant(robot, LOOP, DT)
    n2J = LOOP.gear_ratio**2 * LOOP.rotor_inertia_kg_m2
    assert plant.robot is not robot
    np.testing.assert_array_equal(robot.model.armature, 0.0)
    np.testing.assert_array_equal(plant.model.armature[robot.arm_v], n2J)
    np.testing.assert_array_equal(np.delete(plant.model.armature, robot.arm_v), 0.0)
    q = robot.initial_configuration()
    H0 = pin.crba(robot.model, robot.model.createData(), q)
    H1 = pin.crba(plant.model, plant.model.createData(), q)
    np.testing.assert_allclose(np.diag(H1 - H0)[robot.arm_v], n2J, rtol=1e-12)
    np.testing.assert_allclose(np.triu(H1 - H0, 1), 0.0, atol=1e-15)
    assert Plant(robot, ServoConfig(model="lag"), DT).robot is robot  # the other servos: no copy


def test_forward_dynamics_is_eq4_with_the_armature(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> None:
    """ABA with the armature solves (H + diag(armature)) a = τ − c: the base's zero wrench, eq. (5) on the
    appendage, the servo torques on the arm (RNEA, which adds armature × a in this Pinocchio, gives them back)."""
    plant = Plant(robot, LOOP, DT)
    model = plant.model
    for _ in range(5):
        q = pin.integrate(model, robot.initial_configuration(), rng.uniform(-0.5, 0.5, model.nv))
        v = rng.uniform(-0.5, 0.5, model.nv)
        tau_m = rng.uniform(-0.2, 0.2, robot.n_arm)
        a = plant.forward_dynamics(q, v, tau_m)
        tau = pin.rnea(model, model.createData(), q, v, a)
        np.testing.assert_allclose(tau[robot.base_v], 0.0, atol=1e-10)
        np.testing.assert_allclose(tau[robot.app_v], plant.passive_torque(q, v), atol=1e-10)
        np.testing.assert_allclose(tau[robot.arm_v], tau_m, atol=1e-10)


def _linear_robot_with_loops(plant: Plant) -> signal.StateSpace:
    """The robot at rest with its velocity loops, linearised: Ĥ φ̈ = S τ_m − K φ − D φ̇ (eq. 7 with the base
    free, the arm torques S τ_m, eq. 5 on the appendage), τ_m = K_P (φ̇_m^d − φ̇_m) + K_I z, ż = φ̇_m^d − φ̇_m;
    state [φ, φ̇, z], input φ̇_m^d, output φ̇_m."""
    robot = plant.robot
    assert plant.gains is not None
    K_P, K_I = np.diag(plant.gains[0]), np.diag(plant.gains[1])
    H = coupled_dynamics(robot, robot.initial_configuration(), np.zeros(robot.model.nv)).H_hat
    n, m = robot.n_arm + robot.n_app, robot.n_arm
    S = np.vstack([np.eye(m), np.zeros((robot.n_app, m))])
    K = np.diag(np.concatenate([np.zeros(m), robot.stiffness]))
    D = np.diag(np.concatenate([np.zeros(m), robot.damping]))
    Hinv = np.linalg.inv(H)
    A = np.block(
        [
            [np.zeros((n, n)), np.eye(n), np.zeros((n, m))],
            [-Hinv @ K, -Hinv @ (D + S @ K_P @ S.T), Hinv @ S @ K_I],
            [np.zeros((m, n)), -S.T, np.zeros((m, m))],
        ]
    )
    B = np.vstack([np.zeros((n, m)), Hinv @ S @ K_P, np.eye(m)])
    C = np.hstack([np.zeros((m, n)), S.T, np.zeros((m, m))])
    return signal.StateSpace(A, B, C, np.zeros((m, m)))


def test_step_response_matches_the_closed_loop_transfer_function(robot: spacebot.SpaceRobot) -> None:
    """A small rate step on one joint of the robot at rest: the simulated rates follow the linearised robot's
    closed loop (all joints coupled through Ĥ, each held by its own loop; scipy.signal) within 0.5 % of the
    step, the residue of the nonlinear terms over 4 mrad of motion and of RK4; and the stepped joint
    follows the single-joint design model φ̇/φ̇^d = (K_P s + K_I) / (J s² + K_P s + K_I) on the nominal J
    within 10 %: the gains' design neglects the coupling to the other joints and the appendage."""
    servo = LOOP
    step = 0.02  # rad/s: far from the torque and rate limits
    n = 100  # 0.2 s, four time constants of the 20 Hz loop
    t = np.arange(n + 1) * DT
    for joint in range(robot.n_arm):
        plant = Plant(robot, servo, DT, substeps=4)
        J = nominal_arm_inertia(plant.robot)
        K_P, K_I = velocity_loop_gains(servo, J)
        cmd = np.zeros(robot.n_arm)
        cmd[joint] = step
        rates = [plant.v[robot.arm_v].copy()]
        for _ in range(n):
            plant.step(cmd)
            rates.append(plant.v[robot.arm_v].copy())
        simulated = np.array(rates)
        _, coupled, _ = signal.lsim(_linear_robot_with_loops(plant), np.tile(cmd, (n + 1, 1)), t)
        error = np.abs(simulated - coupled).max()
        assert error < 5e-3 * step, f"joint {joint + 1}: off the linearised closed loop by {error / step:.2%}"
        design = signal.lti([K_P[joint], K_I[joint]], [J[joint], K_P[joint], K_I[joint]])
        _, single = signal.step(design, T=t)
        error = np.abs(simulated[:, joint] - step * single).max()
        assert error < 0.10 * step, f"joint {joint + 1}: off the design model by {error / step:.1%}"
        assert simulated[:, joint].max() > 1.02 * step  # the PI loop's zero overshoots: the loop's response, not a lag


def test_velocity_loop_gains_place_the_poles() -> None:
    """K_P = 2 ζ ω J, K_I = ω² J: the closed loop's poles have natural frequency 2π bandwidth_hz and damping ζ."""
    servo = ServoConfig(model="velocity-loop", bandwidth_hz=15.0, loop_damping_ratio=0.8)
    J = np.array([0.01, 0.03])
    K_P, K_I = velocity_loop_gains(servo, J)
    for j in range(2):
        poles = np.roots([J[j], K_P[j], K_I[j]])
        assert np.abs(poles) == pytest.approx(2 * math.pi * 15.0, rel=1e-12)
        assert -poles.real / np.abs(poles) == pytest.approx(0.8, rel=1e-12)


def test_torque_saturation_holds_the_bound_and_recovers(robot: spacebot.SpaceRobot) -> None:
    """A large rate step saturates the motor: the torque stays within n × the motor's torque at every RK4
    stage (the logged mean, and the torque the loop asks for), and with the back-calculation anti-windup
    the joint settles on the command without the integrator's wound-up overshoot."""
    servo = ServoConfig(model="velocity-loop", motor_torque_nm=0.001)  # 0.1 N m at the joint
    limit = servo.joint_torque_limit_nm
    plant = Plant(robot, servo, DT)
    cmd = np.array([0.0, 0.0, 2.0])
    rates, torques = [], []
    for _ in range(500):
        torques.append(plant.step(cmd).tau_m)
        rates.append(plant.v[robot.arm_v][2])
    torques_arr, rates_arr = np.array(torques), np.array(rates)
    assert np.abs(torques_arr).max() <= limit * (1 + 1e-12)
    assert np.abs(torques_arr[:, 2]).max() == pytest.approx(limit)  # it did saturate
    assert rates_arr[-1] == pytest.approx(2.0, rel=1e-3)
    assert rates_arr.max() < 2.0 * 1.1  # windup would overshoot by the integral gathered while saturated


def test_rate_limit_is_the_motors(robot: spacebot.SpaceRobot) -> None:
    """Commands are bounded by the motor's no-load speed over the gear ratio (and the config's rate limit)."""
    servo = ServoConfig(model="velocity-loop", motor_speed_radps=50.0, gear_ratio=100.0)
    assert servo.joint_rate_limit_radps == pytest.approx(0.5)
    assert ServoConfig(model="velocity-loop", rate_limit_radps=0.2).joint_rate_limit_radps == 0.2
    assert ServoConfig(model="lag").joint_rate_limit_radps == math.inf  # the other servos have no motor
    plant = Plant(robot, servo, DT)
    for _ in range(300):
        plant.step(np.array([3.0, -3.0, 0.1]))
    np.testing.assert_allclose(plant.v[robot.arm_v], [0.5, -0.5, 0.1], rtol=1e-3)


def _momentum_drift(sim: spacebot.SpaceRobot, substeps: int, steps: int) -> tuple[float, float]:
    """The velocity-loop plant under varying commands: the largest drift of the centroidal momentum, and
    the arm's momentum scale (total mass × largest arm rate × 0.1 m)."""
    plant = Plant(sim, LOOP, DT, substeps=substeps)
    plant.q[sim.app_q] = 0.02
    h0 = _momentum(sim, plant.q, plant.v)
    drift, scale = 0.0, 0.0
    for k in range(steps):
        t = k * DT
        plant.step(0.4 * np.array([np.sin(2 * t), np.cos(3 * t) - 1, np.sin(5 * t)]))
        drift = max(drift, float(np.abs(_momentum(sim, plant.q, plant.v) - h0).max()))
        scale = max(scale, sim.total_mass_kg * float(np.abs(plant.v[sim.arm_v]).max()) * 0.1)
    return drift, scale


def test_velocity_loop_conserves_momentum(robot: spacebot.SpaceRobot) -> None:
    """Zero gravity, no wrench on the base: the armature sits on the arm rows of H only, so the centroidal
    momentum stays at its initial zero (2 s of varying commands) to 1e-8 of the arm's momentum."""
    drift, scale = _momentum_drift(robot, 1, 1000)
    assert scale > 0.05
    assert drift <= 1e-8 * scale, f"momentum drift {drift:.2e} against {scale:.2e}"


def test_velocity_loop_conserves_momentum_on_the_beam_plant() -> None:
    """The same on the beam plant (4 joints, each deflected by 0.02 rad at the start, which rings every mode):
    what drift remains is the truncation of the base's reaction to the chain's lightly damped 32 and 77 Hz modes,
    shrinking at 4th order with the step (halving h divides it by more than 10) to below 3e-8 of the scale."""
    sim = beam_robot(4)
    coarse, _ = _momentum_drift(sim, 8, 500)
    fine, scale = _momentum_drift(sim, 16, 500)
    assert scale > 0.05
    assert fine < coarse / 10.0 and fine <= 3e-8 * scale, (coarse, fine, scale)


@pytest.mark.parametrize("root", ["free-flyer", "planar"])
def test_base_drift_force_changes_the_momentum_at_its_rate(root: str) -> None:
    """With a constant world-frame force F (and a torque) on the base, the linear momentum grows as dp/dt = F
    whatever the arm does; the same plant without drift stays at zero momentum."""
    robot = spacebot.load_robot(root=root)  # type: ignore[arg-type]
    F, T = np.array([3e-3, -2e-3, 0.0]), np.array([0.0, 0.0, 1e-3])
    plant = Plant(robot, ServoConfig(), DT, drift=PlantConfig(base_force_n=tuple(F), base_torque_nm=tuple(T)))
    still = Plant(robot, ServoConfig(), DT, drift=PlantConfig())
    n = 500
    for k in range(n):
        cmd = 0.3 * np.array([np.sin(3 * k * DT), 0.0, np.cos(2 * k * DT) - 1])
        plant.step(cmd)
        still.step(cmd)
    p = _momentum(robot, plant.q, plant.v)[:3]
    np.testing.assert_allclose(p, F * n * DT, rtol=1e-8, atol=1e-12)
    assert np.abs(_momentum(robot, still.q, still.v)).max() < 1e-12


def test_default_plant_has_no_drift() -> None:
    assert PlantConfig().base_force_n == (0.0, 0.0, 0.0) and PlantConfig().base_torque_nm == (0.0, 0.0, 0.0)


def _suppression_config(**overrides: object) -> TrialConfig:
    base = {
        "duration_s": 3.0,
        "initial_appendage_rad": 0.05,
        "controller.kind": "suppression",
        "controller.D_c": 0.05,  # a few periods of the mode to damp (the paper's D_c = 5 is for eq. 18's null space)
        "controller.feedback": "true",
    }
    return with_overrides(TrialConfig(), {**base, **overrides})


def test_rate_references_agree_on_the_ideal_servo() -> None:
    """The ideal servo reaches each command by the end of the period, so the measured rate *is* the previous
    command (ideal sensors): the two references of eq. (17) give the same trial to round-off."""
    a = spacebot.run_trial(_suppression_config(**{"duration_s": 1.0, "controller.rate_reference": "command"}))
    b = spacebot.run_trial(_suppression_config(**{"duration_s": 1.0, "controller.rate_reference": "measured"}))
    np.testing.assert_allclose(a.qdot_m_cmd, b.qdot_m_cmd, atol=1e-9)


def test_command_reference_suppresses_through_a_lagging_servo() -> None:
    """With a 10 ms first-order lag the encoders' rate trails the command: eq. (17) built on the measured
    rate loses most of each period's Δt φ̈_m^d, built on the previous command it keeps it. The appendage
    released from 0.05 rad then decays much faster with the command reference (its last second's tip
    deflection less than half the measured reference's), about as fast as on the ideal servo."""
    lag = {"servo.model": "lag", "servo.time_constant_s": 0.01}
    rms = {}
    for ref in ("command", "measured"):
        trial = spacebot.run_trial(_suppression_config(**lag, **{"controller.rate_reference": ref}))
        last = trial.t >= trial.t[-1] - 1.0
        rms[ref] = float(np.sqrt(np.mean(np.square(trial.tip_deflection[last]))))
    ideal = spacebot.run_trial(_suppression_config())
    last = ideal.t >= ideal.t[-1] - 1.0
    rms["ideal"] = float(np.sqrt(np.mean(np.square(ideal.tip_deflection[last]))))
    assert rms["command"] < 0.5 * rms["measured"], rms
    assert rms["command"] < 1.5 * rms["ideal"], rms


def test_rate_reference_is_validated() -> None:
    with pytest.raises(spacebot.ParameterError, match="rate_reference"):
        ControllerConfig(rate_reference="previous")  # type: ignore[arg-type]


@pytest.mark.slow
def test_servo_lag_script_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """scripts/servo_lag.py: a row per T, both references, the plot written; on the 10 ms lag the command
    reference leaves less residual tip vibration than the measured one (the table's own figures)."""
    script = load_script("servo_lag")
    out = tmp_path / "lag.png"
    assert script.main(["--lags-ms", "0", "10", "--duration", "10.0", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    rows = {float(line.split()[0]): line.split() for line in text.splitlines() if line.strip()[:1].isdigit()}
    assert sorted(rows) == [0.0, 10.0] and out.stat().st_size > 0
    header = next(line.split() for line in text.splitlines() if line.startswith("T ms") or "T ms" in line)
    assert "measured:" in header and "command:" in header
    measured_tip, command_tip = float(rows[10.0][2]), float(rows[10.0][5])  # T, (i) goal, then 3 per reference
    assert command_tip < measured_tip


def test_the_integral_is_recovered_from_the_log(robot: spacebot.SpaceRobot) -> None:
    """logged_servo_integral: Σ φ̇_m^d Δt − (φ_m − φ_m(0)) is the plant's own ∫e at every instant (RK4 moves
    both with the same stage rates), while the torque stays inside the limit."""
    plant = Plant(robot, LOOP, DT, substeps=2)
    phi, cmds, integrals = [], [], []
    for k in range(300):
        cmd = 0.3 * np.array([np.sin(4 * k * DT), np.cos(3 * k * DT) - 1, np.sin(7 * k * DT)])
        phi.append(plant.q[robot.arm_q].copy())
        integrals.append(plant.servo_integral.copy())
        cmds.append(cmd)
        plant.step(cmd)
    got = logged_servo_integral(np.array(phi), np.array(cmds), DT)
    want = np.array(integrals)
    assert np.abs(want).max() > 1e-5  # the loop did integrate an error
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_panel_wrench_of_a_velocity_loop_trial() -> None:
    """The panel-root wrench over a velocity-loop trial (the servo's torque, forward dynamics, the integral
    from the log): its moment about the first joint axis is the F/T reading."""
    from spacebot.analysis.panel_wrench import panel_root_wrench_log
    from spacebot.model.registry import get_robot
    from spacebot.sim.setup import default_config, plant_robot

    panda = get_robot("orbit-panda")  # the Panda's drives, the panels as beams
    config = with_overrides(
        default_config("orbit-panda"), {"duration_s": 0.2, "servo.model": "velocity-loop", "sensors.preset": "ideal"}
    )
    tr = spacebot.run_trial(config, robot=panda)
    wrench = panel_root_wrench_log(tr, plant_robot(config, panda))
    np.testing.assert_allclose(wrench[:, :, 5], tr.tau_ft, rtol=1e-6, atol=1e-9 * np.abs(tr.tau_ft).max())
    assert np.abs(wrench[:, :, :3]).max() > 0.0
