"""The modal Kalman observer against the eq. (19) estimator on a simulated mode with the lab F/T sensor."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

import spacebot
from spacebot.dynamics import coupled_dynamics
from spacebot.errors import ParameterError, StateError
from spacebot.estimator import AppendageEstimator
from spacebot.model.multimode import fit_chain
from spacebot.model.orbit import DEFAULT_PANEL
from spacebot.observer import ModalObserver, ObserverParams, discretise
from spacebot.sim.sensors import SensorSuite, preset

DT = 0.002
LAB = preset("lab")
ARM_ACCEL_AMPLITUDE = np.array([0.8, -0.5, 0.3])  # rad/s², one sine cycle over 3 s then rest


@dataclass(frozen=True)
class Mode:
    """The paper robot's appendage mode (arm held, base free), driven by a known arm motion."""

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    D: np.ndarray

    @staticmethod
    def arm_accel(t: float) -> np.ndarray:
        return ARM_ACCEL_AMPLITUDE * (math.sin(2 * math.pi * t / 3.0) if t < 3.0 else 0.0)

    def rhs(self, t: float, s: np.ndarray) -> np.ndarray:
        n = self.K.size
        phi, w = s[:n], s[n:]
        return np.concatenate([w, np.linalg.solve(self.M, -self.K * phi - self.D * w - self.C @ self.arm_accel(t))])


@pytest.fixture(scope="module")
def robot() -> spacebot.SpaceRobot:
    return spacebot.load_robot()


@pytest.fixture(scope="module")
def mode(robot: spacebot.SpaceRobot) -> Mode:
    dyn = coupled_dynamics(robot, robot.initial_configuration(), np.zeros(robot.model.nv))
    return Mode(dyn.H_hat_f, dyn.H_hat_fm, robot.stiffness, robot.damping)


@dataclass(frozen=True)
class Run:
    t: np.ndarray
    phi: np.ndarray
    w: np.ndarray
    wdot: np.ndarray
    tau: np.ndarray


@pytest.fixture(scope="module")
def run(mode: Mode) -> Run:
    """10 s of the mode (accurate ODE solution) read by the lab F/T sensor (noise, 0.01 N m offset, quantum)."""
    t = np.arange(5001) * DT
    sol = scipy.integrate.solve_ivp(mode.rhs, (0, t[-1]), np.zeros(2), t_eval=t, rtol=1e-10, atol=1e-13, max_step=0.01)
    phi, w = sol.y[0], sol.y[1]
    wdot = np.array([mode.rhs(tk, s)[1] for tk, s in zip(t, sol.y.T, strict=True)])
    suite = SensorSuite(LAB, seed=3)
    zeros = np.zeros(3)
    tau = np.array(
        [suite.read(zeros, zeros, zeros, zeros, np.array([x])).tau_ft for x in mode.K[0] * phi + mode.D[0] * w]
    )
    return Run(t, phi, w, wdot, tau)


def _observe(obs: ModalObserver | AppendageEstimator, run: Run, *, with_input: bool) -> tuple[np.ndarray, np.ndarray]:
    phi, w = np.empty_like(run.t), np.empty_like(run.t)
    for k, tk in enumerate(run.t):
        if with_input and k > 0:
            assert isinstance(obs, ModalObserver)
            out = obs.update(run.tau[k], arm_accel=Mode.arm_accel(tk - DT / 2))  # the last period's (mid-point)
        else:
            out = obs.update(run.tau[k])
        phi[k], w[k] = out[0][0], out[1][0]
    return phi, w


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2)))


def _delay_s(est: np.ndarray, run: Run, mask: np.ndarray) -> float:
    """τ from est ≈ α φ̇(t − τ) ≈ α (φ̇ − τ φ̈), least squares over the narrow-band free vibration."""
    (alpha, beta), *_ = np.linalg.lstsq(np.column_stack([run.w[mask], run.wdot[mask]]), est[mask], rcond=None)
    return float(-beta / alpha)


@pytest.mark.slow
def test_observer_beats_eq19_under_lab_sensors(
    robot: spacebot.SpaceRobot, mode: Mode, run: Run, capsys: pytest.CaptureFixture[str]
) -> None:
    """RMS error of φ̇_f and delay: eq. (19) at 5 Hz, 2nd order vs. the observer (`pytest -k beats -s` prints them)."""
    settled, free = run.t >= 1.0, run.t >= 4.0
    eq19 = AppendageEstimator(robot.stiffness, DT, 5.0, 2)
    _, w19 = _observe(eq19, run, with_input=False)
    params = ObserverParams.for_sensor(LAB.ft_torque)
    rows = {"eq. (19), 5 Hz, 2nd order": w19}
    for label, with_input in (("observer, arm coupling known", True), ("observer, coupling as noise", False)):
        rows[label] = _observe(ModalObserver.from_robot(robot, DT, params), run, with_input=with_input)[1]
    figures = {label: (_rms(w[settled] - run.w[settled]), _delay_s(w, run, free)) for label, w in rows.items()}
    with capsys.disabled():
        print(f"\n φ̇_f of a {_rms(run.w[settled]):.4f} rad/s RMS mode, lab F/T sensor")
        print(" estimator                        RMS error [rad/s]   delay at the mode [ms]")
        for label, (rms, delay) in figures.items():
            print(f" {label:32s} {rms:.5f}            {delay * 1e3:6.1f}")
    rms19, delay19 = figures["eq. (19), 5 Hz, 2nd order"]
    assert delay19 == pytest.approx(eq19.group_delay_s(0.78), rel=0.15)  # the filter's own group delay
    for label in ("observer, arm coupling known", "observer, coupling as noise"):
        rms, delay = figures[label]
        assert rms < rms19, label
        assert abs(delay) < delay19 / 5, label
    assert figures["observer, arm coupling known"][0] < figures["observer, coupling as noise"][0]


def test_bias_converges_to_the_offset(robot: spacebot.SpaceRobot, run: Run) -> None:
    obs = ModalObserver.from_robot(robot, DT, ObserverParams.for_sensor(LAB.ft_torque))
    phi, _ = _observe(obs, run, with_input=True)
    offset = LAB.ft_torque.offset
    assert obs.bias_nm[0] == pytest.approx(offset, abs=3 * obs.std[2])
    assert obs.bias_nm[0] == pytest.approx(offset, rel=0.05)
    # the observer's φ_f is offset-free; eq. (19)'s carries offset / K_f
    late = run.t >= 5.0
    assert abs(np.mean(phi[late] - run.phi[late])) < 0.05 * offset / robot.stiffness[0]
    phi19, _ = _observe(AppendageEstimator(robot.stiffness, DT, 5.0), run, with_input=False)
    assert np.mean(phi19[late] - run.phi[late]) == pytest.approx(offset / robot.stiffness[0], rel=0.05)


def _consistency_world(M: np.ndarray, K: np.ndarray, D: np.ndarray, p: ObserverParams, n_steps: int, seed: int):
    """A world that is what the filter assumes: white torque disturbance, a random-walk offset, Gaussian noise.

    Simulated independently of the filter's Van Loan formula: 20 exact deterministic substeps per period,
    each adding the noise integral to first order, L √(h Qc) ξ.
    """
    rng = np.random.default_rng(seed)
    n = K.size
    Minv = np.linalg.inv(M)
    A = np.zeros((3 * n, 3 * n))
    A[:n, n : 2 * n] = np.eye(n)
    A[n : 2 * n, :n], A[n : 2 * n, n : 2 * n] = -Minv * K, -Minv * D
    sub = 20
    h = DT / sub
    step = scipy.linalg.expm(A * h)
    x = np.zeros(3 * n)
    x[:n], x[2 * n :] = 0.02, 0.01
    readings = np.empty((n_steps, n))
    for k in range(n_steps):
        readings[k] = K * x[:n] + D * x[n : 2 * n] + x[2 * n :] + p.torque_noise_std_nm * rng.standard_normal(n)
        for _ in range(sub):
            x = step @ x
            x[n : 2 * n] += Minv @ (p.disturbance_nm_per_sqrt_hz * math.sqrt(h) * rng.standard_normal(n))
            x[2 * n :] += p.bias_walk_nm_per_sqrt_s * math.sqrt(h) * rng.standard_normal(n)
    return readings


@pytest.mark.parametrize("joints", [1, 2])
def test_consistency_normalised_innovation_squared(mode: Mode, joints: int) -> None:
    """In a world that matches its assumptions the filter is consistent: mean NIS ≈ n, innovations white."""
    if joints == 1:
        M, K, D = mode.M, mode.K, mode.D
    else:  # a two-joint panel chain: coupled M, two modes (0.6 and 4.3 Hz)
        chain = fit_chain(DEFAULT_PANEL, 2)
        M, K, D = chain.mass_matrix, chain.bending_stiffness_nm_per_rad, chain.bending_damping_nms_per_rad
    p = ObserverParams(torque_noise_std_nm=1.5e-3, disturbance_nm_per_sqrt_hz=1e-2, bias_walk_nm_per_sqrt_s=1e-3)
    readings = _consistency_world(M, K, D, p, 4000, seed=joints)
    cautious = ObserverParams(torque_noise_std_nm=4.5e-3, disturbance_nm_per_sqrt_hz=3e-2, bias_walk_nm_per_sqrt_s=3e-3)
    for params, expect in ((p, "consistent"), (cautious, "every noise 3x too large")):
        obs = ModalObserver(K, D, M, DT, params)
        nis, nu = [], []
        for y in readings:
            obs.update(y)
            nis.append(obs.nis)
            nu.append(obs.innovation / np.sqrt(np.diag(obs.innovation_covariance)))
        mean_nis = np.mean(nis[200:]) / joints
        if expect == "consistent":
            assert mean_nis == pytest.approx(1.0, abs=0.1)
            z = np.array(nu[200:])[:, 0]
            assert abs(np.corrcoef(z[1:], z[:-1])[0, 1]) < 0.1  # white innovations
            # the state model (process noise) matters: the prediction's share of S is not negligible
            assert (obs.H @ obs.P @ obs.H.T)[0, 0] > 0.05 * obs.R[0, 0]
        else:
            assert mean_nis < 0.3  # an over-cautious filter shows in the NIS (1/9 in the limit): the test can fail


def test_discretisation_is_exact(mode: Mode) -> None:
    """F = e^{AΔt}, G = ∫ e^{As} ds B and Q = ∫ e^{As} L Qc Lᵀ e^{Aᵀs} ds, against numerical quadrature."""
    obs = ModalObserver(
        mode.K, mode.D, mode.M, DT, ObserverParams(disturbance_nm_per_sqrt_hz=0.3, bias_walk_nm_per_sqrt_s=0.2)
    )
    A, B = obs.A, obs.B
    n = mode.K.size
    L = np.zeros((3 * n, 2 * n))
    L[n : 2 * n, :n] = np.linalg.inv(mode.M)
    L[2 * n :, n:] = np.eye(n)
    Qc = np.diag([0.3**2, 0.2**2])
    np.testing.assert_allclose(obs.F, scipy.linalg.expm(A * DT), rtol=1e-12, atol=1e-15)
    G = scipy.integrate.quad_vec(lambda s: scipy.linalg.expm(A * s) @ B, 0, DT, epsabs=1e-16)[0]
    np.testing.assert_allclose(obs.G, G, rtol=1e-9, atol=1e-16)
    Q = scipy.integrate.quad_vec(
        lambda s: scipy.linalg.expm(A * s) @ L @ Qc @ L.T @ scipy.linalg.expm(A.T * s), 0, DT, epsabs=1e-18
    )[0]
    np.testing.assert_allclose(obs.Q, Q, rtol=1e-8, atol=1e-18)
    F2, G2, _ = discretise(A, B, L, Qc, 2 * DT)  # two periods are one period applied twice
    np.testing.assert_allclose(F2, obs.F @ obs.F, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(G2, obs.F @ obs.G + obs.G, rtol=1e-10, atol=1e-16)


def test_free_mode_is_predicted_without_readings_noise(mode: Mode) -> None:
    """Noise-free readings of a free oscillation: after convergence φ̇_f is exact to a fraction of a percent."""
    n = 3000
    F = scipy.linalg.expm(np.array([[0.0, 1.0], [-mode.K[0] / mode.M[0, 0], -mode.D[0] / mode.M[0, 0]]]) * DT)
    x = np.array([0.05, 0.0])
    obs = ModalObserver(
        mode.K,
        mode.D,
        mode.M,
        DT,
        ObserverParams(torque_noise_std_nm=1e-6, disturbance_nm_per_sqrt_hz=0.0, bias_walk_nm_per_sqrt_s=0.0),
    )
    for _ in range(n):
        _, w = obs.update(np.array([mode.K[0] * x[0] + mode.D[0] * x[1]]))
        x = F @ x
    truth = np.linalg.solve(F, x)[1]  # the state at the last reading
    assert w[0] == pytest.approx(truth, abs=1e-4 * 0.05 * 2 * math.pi * 0.78)


def test_interface(robot: spacebot.SpaceRobot) -> None:
    obs = ModalObserver.from_robot(robot, DT)
    assert obs.coupling is not None and obs.coupling.shape == (1, 3)
    phi, w = obs.update(np.array([0.01]), arm_accel=np.ones(3))  # first reading: no prediction, input ignored
    first = obs.x.copy()
    obs.reset()
    np.testing.assert_array_equal(obs.update(np.array([0.01]))[0], phi)
    np.testing.assert_array_equal(obs.x, first)
    phi[:] = 5.0
    w[:] = 5.0
    assert obs.phi_f[0] != 5.0 and obs.phidot_f[0] != 5.0
    # the coupling input moves the prediction: +Ĥ_fm φ̈_m pushes the mode the other way
    a = np.array([1.0, 0.0, 0.0])
    pushed = ModalObserver.from_robot(robot, DT)
    pushed.update(np.array([0.0]))
    obs.reset()
    obs.update(np.array([0.0]))
    obs.update(np.array([0.0]))
    pushed.update(np.array([0.0]), arm_accel=a)
    assert np.sign(pushed.phidot_f[0] - obs.phidot_f[0]) == -np.sign(robot_coupling(robot)[0, 0])
    with pytest.raises(StateError, match="shape"):
        obs.update(np.zeros(2))
    with pytest.raises(StateError, match="arm_accel"):
        obs.update(np.zeros(1), arm_accel=np.zeros(2))
    bare = ModalObserver(np.array([1.0]), np.array([0.0]), np.array([1.0]), DT)
    with pytest.raises(ParameterError, match="coupling"):
        bare.update(np.zeros(1), arm_accel=np.zeros(3))
    bare.update(np.zeros(1), arm_accel=np.zeros(3), coupling=np.ones((1, 3)), c_hat_f=np.zeros(1))


def robot_coupling(robot: spacebot.SpaceRobot) -> np.ndarray:
    return coupled_dynamics(robot, robot.initial_configuration(), np.zeros(robot.model.nv)).H_hat_fm


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"stiffness_nm_per_rad": np.array([0.0])}, "stiffness"),
        ({"damping_nms_per_rad": np.array([-1.0])}, "damping"),
        ({"damping_nms_per_rad": np.array([0.1, 0.1])}, "damping"),
        ({"inertia_kg_m2": np.array([[1.0, 2.0], [2.0, 1.0]])}, "inertia"),
        ({"inertia_kg_m2": np.array([-1.0])}, "inertia"),
        ({"control_period_s": 0.0}, "control_period_s"),
    ],
)
def test_bad_arguments(kwargs: dict[str, object], word: str) -> None:
    args: dict[str, object] = {
        "stiffness_nm_per_rad": np.array([0.5]),
        "damping_nms_per_rad": np.array([0.001]),
        "inertia_kg_m2": np.array([0.03]),
        "control_period_s": DT,
    }
    args.update(kwargs)
    with pytest.raises(ParameterError, match=word):
        ModalObserver(**args)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="torque_noise_std_nm"):
        ObserverParams(torque_noise_std_nm=0.0)
    with pytest.raises(ParameterError, match="disturbance"):
        ObserverParams(disturbance_nm_per_sqrt_hz=-1.0)


def test_chain_observed_from_its_root_joint_only() -> None:
    """A two-joint panel read only at its root (what a root F/T sensor gives): both rates are estimated."""
    chain = fit_chain(DEFAULT_PANEL, 2)
    M, K, D = chain.mass_matrix, chain.bending_stiffness_nm_per_rad, chain.bending_damping_nms_per_rad
    p = ObserverParams(torque_noise_std_nm=0.05, initial_angle_std_rad=0.05, initial_bias_std_nm=1.0)
    obs = ModalObserver(K, D, M, DT, p, measured=[0])
    assert obs.H.shape == (1, 5) and obs.x.size == 5
    O = np.vstack([obs.H @ np.linalg.matrix_power(obs.F, i) for i in range(obs.x.size)])
    assert np.linalg.matrix_rank(O) == obs.x.size  # observable: joint 2 shows in joint 1 through M
    A = obs.A[:4, :4]
    step = scipy.linalg.expm(A * DT)
    x = np.array([0.01, -0.004, 0.0, 0.0])  # both modes excited
    rng = np.random.default_rng(9)
    offset = 0.5
    rates, estimates = [], []
    for _ in range(3000):
        y = K[0] * x[0] + D[0] * x[2] + offset + p.torque_noise_std_nm * rng.standard_normal()
        estimates.append(obs.update(np.array([y]))[1])
        rates.append(x[2:].copy())
        x = step @ x
    rates_a, est = np.array(rates), np.array(estimates)
    late = slice(1000, None)
    err = np.sqrt(np.mean((est[late] - rates_a[late]) ** 2, axis=0))
    assert np.all(err < 0.1 * np.sqrt(np.mean(rates_a[late] ** 2, axis=0)))  # 1 % and 4 % here
    assert obs.bias_nm[0] == pytest.approx(offset, abs=3 * obs.std[4])
    with pytest.raises(StateError, match="measured joint"):
        obs.update(np.zeros(2))
    with pytest.raises(ParameterError, match="measured"):
        ModalObserver(K, D, M, DT, p, measured=[0, 0])
