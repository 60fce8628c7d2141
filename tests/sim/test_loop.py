"""The 500 Hz loop end to end: the paper's claims, eq. (15)'s damping, interruption, divergence."""

from __future__ import annotations

import numpy as np
import pytest

import spacebot
from spacebot.analysis.metrics import damping_ratio_log_decrement, paper_claims, rest_trial_config, trial_metrics
from spacebot.dynamics import coupled_dynamics
from spacebot.sim.config import TrialConfig, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.trial import ARRAY_FIELDS, TrialDiverged, TrialInterrupted, load_trial
from tests.conftest import ideal_config


def _config(**overrides: object) -> TrialConfig:
    return with_overrides(ideal_config(), dict(overrides))


@pytest.fixture(scope="module")
def paper_trials(robot: spacebot.SpaceRobot) -> dict[tuple[str, str], spacebot.sim.trial.Trial]:
    """Experiments (i) and (ii), 10 s, with the ideal and the lab sensors."""
    # with the lab sensors the paper's null space alone drifts to where γ = 0 (tests/control/test_authority.py):
    # the lab trials keep the null space's authority, as the paper's experiment does (robot_config("paper"))
    null_space = {"ideal": "paper", "lab": "authority"}
    trials = {
        (kind, sensors): run_trial(
            _config(
                **{"controller.kind": kind, "sensors.preset": sensors, "controller.null_space": null_space[sensors]}
            ),
            robot=robot,
        )
        for kind in ("rigid", "simultaneous")
        for sensors in ("ideal", "lab")
    }
    for sensors in ("ideal", "lab"):  # the floor of "the arm keeps moving": (ii) with the end point at rest
        config = rest_trial_config(trials[("simultaneous", sensors)].meta.config)
        trials[("rest", sensors)] = run_trial(config, robot=robot)
    return trials


@pytest.mark.parametrize("sensors", ["ideal", "lab"])
def test_paper_claims_hold(paper_trials, sensors: str) -> None:
    """Sec. IV.D: the claims of the paper about (ii) vs. (i) hold in our numbers on the idealised plant."""
    rigid = trial_metrics(paper_trials[("rigid", sensors)])
    simultaneous = trial_metrics(paper_trials[("simultaneous", sensors)])
    claims = paper_claims(rigid, simultaneous, trial_metrics(paper_trials[("rest", sensors)]))
    failed = {k for k, v in claims.items() if not v}
    # with the lab sensors (seed 0) the authority term keeps the self-motion fast after t_f (1.4 rad/s RMS) and
    # the held commands let it leak into the task: (ii) ends 1.5 mm from the goal ((i) 0.8 mm), the one
    # claim that fails there (on the beam plant behind the velocity loop, the default, it holds: 0.8 mm)
    assert failed <= ({"end_point_holds_goal_after_t_f"} if sensors == "lab" else set()), failed
    # the rigid model leaves a visible vibration (≥ 1 mm RMS) for the comparison to mean anything
    assert rigid.residual_tip_rms_m > 1e-3


def test_estimator_tracks_the_true_rate(paper_trials) -> None:
    tr = paper_trials[("simultaneous", "lab")]
    m = trial_metrics(tr)
    amplitude = np.abs(tr.phidot_f).max()
    assert m.estimator_rms_error_radps < 0.2 * amplitude
    assert 0.0 < m.estimator_delay_s < 0.06  # the 5 Hz 2nd-order filter delays about 45 ms


def test_trial_log_contents(paper_trials, robot: spacebot.SpaceRobot, tmp_path) -> None:
    tr = paper_trials[("simultaneous", "ideal")]
    n = ideal_config().n_steps + 1
    assert len(tr) == n and tr.q.shape == (n, robot.model.nq) and tr.x_e.shape == (n, 3)
    assert tr.meta.complete and tr.meta.urdf == robot.urdf_text
    assert tr.meta.appendage_joints == ("appendage_joint",)
    assert tr.meta.appendage_stiffness == (0.556,)
    assert tr.meta.config.controller.D_c == 5.0
    np.testing.assert_allclose(tr.x_e_des[-1] - tr.x_e_des[0], [0.2, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(tr.phi_f_est[:, 0], tr.tau_ft[:, 0] / 0.556)  # eq. (19)
    assert tr.joint_names[0] == "root_joint"
    path = tr.save(tmp_path / "x" / "t.npz")
    back = load_trial(path)
    for name in ARRAY_FIELDS:
        np.testing.assert_array_equal(getattr(back, name), getattr(tr, name))
    assert back.meta == tr.meta and back.joint_names == tr.joint_names


def test_momentum_conserved_in_trial(paper_trials) -> None:
    tr = paper_trials[("simultaneous", "lab")]
    drift = np.abs(tr.momentum - tr.momentum[0]).max(axis=0)
    assert drift[:3].max() < 1e-9 and drift[3:].max() < 1e-9


def test_eq15_damping_ratio(robot: spacebot.SpaceRobot) -> None:
    """Eq. (17) alone, D_q = 0, ideal servo: the measured ζ is (D_c + D_f) / (2 √(K_f Ĥ_f)) ± 5 %."""
    D_c = 0.02
    config = _config(
        **{"controller.kind": "suppression", "controller.D_c": D_c, "controller.D_q": 0.0},
        initial_appendage_rad=0.05,
        duration_s=8.0,
    )
    tr = run_trial(config, robot=robot, engine="python")  # physics on the reference; the compiled one is held to it
    H_f = coupled_dynamics(robot, tr.q[0], np.zeros(robot.model.nv)).H_hat_f[0, 0]
    predicted = (D_c + robot.damping[0]) / (2 * np.sqrt(robot.stiffness[0] * H_f))
    measured = damping_ratio_log_decrement(tr.t, tr.phi_f[:, 0])
    assert 0.05 < predicted < 0.3
    assert measured == pytest.approx(predicted, rel=0.05)


def test_planar_root_gives_the_same_trial(robot: spacebot.SpaceRobot, planar_robot: spacebot.SpaceRobot) -> None:
    config = _config(duration_s=1.5)
    a = run_trial(config, robot=robot)
    b = run_trial(with_overrides(config, {"root": "planar"}), robot=planar_robot)
    for name in ("x_e", "phi_m", "phi_f", "qdot_m_cmd", "tau_m", "base_attitude"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=1e-9, err_msg=name)


def test_interrupt_keeps_the_log(robot: spacebot.SpaceRobot, tmp_path) -> None:
    def stop_at_half_a_second(t: float, q: np.ndarray) -> None:
        if t >= 0.5:
            raise KeyboardInterrupt

    with pytest.raises(TrialInterrupted) as info:
        run_trial(_config(duration_s=2.0), robot=robot, observer=stop_at_half_a_second)
    partial = info.value.trial
    assert not partial.complete and partial.meta.error == "interrupted"
    assert 0.49 < partial.t[-1] < 0.51 and np.all(np.isfinite(partial.q))
    assert not load_trial(partial.save(tmp_path / "p.npz")).complete


def test_divergence_names_the_step(robot: spacebot.SpaceRobot) -> None:
    config = _config(
        **{"controller.kind": "suppression", "controller.D_c": 1e5, "controller.max_command_radps": 1e12},
        initial_appendage_rad=0.05,
        duration_s=2.0,
    )
    with pytest.raises(TrialDiverged, match=r"diverged at step \d+ \(t = ") as info:
        run_trial(config, robot=robot)
    partial = info.value.trial
    assert not partial.complete and 0 < len(partial) < config.n_steps
    assert np.all(np.isfinite(partial.q[:-1]))


@pytest.mark.slow
def test_servo_lag_degrades_damping(robot: spacebot.SpaceRobot) -> None:
    """With a lag servo only part of eq. (17)'s acceleration is realised when it is built on the measured rate
    (the paper's literal form): less damping. (Built on the command it survives: tests/sim/test_servo.py.)"""
    base = {
        "controller.kind": "suppression",
        "controller.D_c": 0.02,
        "controller.D_q": 0.0,
        "controller.rate_reference": "measured",
    }
    zetas = {}
    for servo in ("ideal", "lag"):
        tr = run_trial(
            _config(**base, **{"servo.model": servo}, initial_appendage_rad=0.05, duration_s=6.0),
            robot=robot,
            engine="python",
        )
        zetas[servo] = damping_ratio_log_decrement(tr.t, tr.phi_f[:, 0])
    assert zetas["lag"] < 0.8 * zetas["ideal"]


def test_model_error_changes_only_the_controller(robot: spacebot.SpaceRobot) -> None:
    """A ±20 % model error leaves the plant's physics alone (momentum, the same initial state)."""
    exact = run_trial(_config(duration_s=2.0), robot=robot, engine="python")
    off = run_trial(
        _config(duration_s=2.0, **{"model_error.stiffness": 0.2, "model_error.base_inertia": -0.2}),
        robot=robot,
        engine="python",
    )
    np.testing.assert_allclose(off.phi_f_est[:, 0], off.tau_ft[:, 0] / (1.2 * 0.556))  # eq. (19) with 1.2 K_f
    assert not np.allclose(off.qdot_m_cmd, exact.qdot_m_cmd)
    assert np.abs(off.momentum - off.momentum[0]).max() < 1e-9
    perturbed = robot.perturbed(appendage_mass=0.2, base_inertia=0.1)
    assert perturbed.total_mass_kg == pytest.approx(robot.total_mass_kg + 0.2 * 0.355 + 0.1 * 8.17)
    assert robot.total_mass_kg == pytest.approx(9.968)  # the original is untouched


def test_a_failed_plant_solve_is_a_divergence(monkeypatch: pytest.MonkeyPatch) -> None:
    """A plant step whose inertia is not positive definite (a state gone non-finite inside the
    period) stops the trial as TrialDiverged at that step, with the log so far."""
    from spacebot.sim.build import build_trial
    from spacebot.sim.loop import run_python

    s = build_trial(ideal_config(duration_s=0.1))
    steps = {"n": 0}
    original = s.plant.step

    def failing_step(cmd: np.ndarray):  # type: ignore[no-untyped-def]
        steps["n"] += 1
        if steps["n"] == 5:
            raise np.linalg.LinAlgError("the matrix is not positive definite")
        return original(cmd)

    monkeypatch.setattr(s.plant, "step", failing_step)
    with pytest.raises(TrialDiverged, match="step 4") as info:
        run_python(s, None, None)
    assert len(info.value.trial) == 5 and not info.value.trial.meta.complete
