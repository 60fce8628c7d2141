"""The beam plant: the paper robot's appendage as a chain of joints fitted to the cantilever's first modes,
under a controller and an estimator that keep the single virtual joint of eq. (1)-(3)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

import spacebot
from spacebot.errors import ParameterError
from spacebot.model.appendage import beam_from_params
from spacebot.model.beam import fit_beam
from spacebot.model.params import PAPER_ROBOT
from spacebot.model.registry import BEAM_JOINTS_MAX, beam_robot
from spacebot.sim.build import build_trial
from spacebot.sim.config import BEAM_JOINTS_DEFAULT, TrialConfig, with_overrides
from spacebot.sim.log import chain_tip_deflection
from spacebot.sim.run import run_trial
from tests.conftest import ideal_config, load_script

BEAM = beam_from_params(PAPER_ROBOT.appendage)


def _beam_config(n_joints: int = BEAM_JOINTS_DEFAULT, **overrides: object) -> TrialConfig:
    return with_overrides(ideal_config(), {"plant.appendage": "beam", "plant.beam_joints": n_joints, **overrides})


@pytest.mark.parametrize("n_joints", list(range(1, BEAM_JOINTS_MAX + 1)))
def test_chain_modes_are_the_beams(n_joints: int) -> None:
    """The chain's first N fixed-base eigenfrequencies are the Euler-Bernoulli beam's first N, tip cube included
    (K written to 9 digits)."""
    robot = beam_robot(n_joints)
    assert robot.n_app == n_joints and robot.ft_joints == robot.appendage_joints[:1]
    M = robot.fixed_base_appendage_inertia()
    freqs = np.sqrt(scipy.linalg.eigh(robot.stiffness_matrix, M, eigvals_only=True)) / (2 * math.pi)
    np.testing.assert_allclose(freqs, BEAM.frequencies_hz(n_joints), rtol=1e-7)


@pytest.mark.parametrize(("n_joints", "modes", "within"), [(4, 3, 0.05), (8, 4, 0.03)])
def test_chain_frequencies_within_bounds_of_the_beam(n_joints: int, modes: int, within: float) -> None:
    fit = fit_beam(n_joints)
    np.testing.assert_allclose(fit.frequencies_hz[:modes], BEAM.frequencies_hz(modes), rtol=within)


def test_root_moment_per_tip_deflection_follows_the_beam_mode_by_mode() -> None:
    """What the F/T sensor reads per metre of tip deflection, chain mode against beam mode: mode 1 within 1 %
    for every N, modes 1-4 within 20 % at N = 4 and within 5 % at N = 8 (not fitted: the chain's shapes are
    the beam's only as far as N segments hold them)."""
    beam = [BEAM.root_moment_per_tip_deflection(i) for i in (1, 2, 3, 4)]
    for n in range(2, BEAM_JOINTS_MAX + 1):
        fit = fit_beam(n)
        assert fit.root_moment_per_tip_deflection()[0] == pytest.approx(beam[0], rel=0.01)
    for n, within in ((4, 0.2), (8, 0.05)):
        np.testing.assert_allclose(fit_beam(n).root_moment_per_tip_deflection()[:4], beam, rtol=within)


def test_chain_tends_to_the_beams_static_stiffness() -> None:
    """Not fitted: the chain's static tip stiffness 1 / (J K⁻¹ Jᵀ) (J the tip's lateral lever arms) approaches
    the beam's 3 EI / l³."""
    errors = []
    for n in (2, 4, BEAM_JOINTS_MAX):
        fit = fit_beam(n)
        arm = BEAM.length_m - fit.joint_positions_m
        stiffness = 1.0 / float(arm @ np.linalg.solve(fit.stiffness_matrix, arm))
        errors.append(abs(stiffness / BEAM.tip_stiffness_n_per_m - 1.0))
    assert errors[-1] < 0.01 and errors[-1] < errors[0], errors


def _fixed_base_damping_ratios(M: np.ndarray, K: np.ndarray, D: np.ndarray) -> np.ndarray:
    n = len(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    return -lam[np.argsort(np.abs(lam))].real / np.abs(lam[np.argsort(np.abs(lam))])


@pytest.mark.parametrize("ratio", [0.002, 0.005, 0.02, (0.001, 0.003, 0.01, 0.02)])
def test_modal_damping_gives_every_mode_its_ratio(ratio: float | tuple[float, ...]) -> None:
    """The plant's D (plant.beam_damping_ratio, realised by modal_damping): on a fixed base, the eigenvalues of
    M φ̈ + D φ̇ + K φ = 0 have exactly the configured damping ratio in every mode, and its modes stay K's."""
    s = build_trial(_beam_config(4, duration_s=0.01, **{"plant.beam_damping_ratio": ratio}))
    robot = s.robot
    M = robot.fixed_base_appendage_inertia()
    zeta = _fixed_base_damping_ratios(M, robot.stiffness_matrix, robot.damping_matrix)
    np.testing.assert_allclose(zeta, np.broadcast_to(ratio, (4,)), rtol=1e-9)
    assert np.allclose(robot.damping_matrix, robot.damping_matrix.T)
    assert s.meta.appendage_damping == tuple(tuple(row) for row in robot.damping_matrix.tolist())
    assert s.meta.appendage_stiffness == tuple(tuple(row) for row in robot.stiffness_matrix.tolist())


def test_plant_dynamics_have_the_modal_damping() -> None:
    """Independently of the M the damping was built on: Pinocchio's ABA derivatives of the plant with the base and
    the arm held give the appendage the configured ζ in every mode."""
    s = build_trial(_beam_config(4, duration_s=0.01, **{"plant.beam_damping_ratio": 0.003}))
    robot, plant = s.robot, s.plant
    q, v = plant.q.copy(), np.zeros(robot.model.nv)
    tau = np.zeros(robot.model.nv)
    data = robot.model.createData()
    pin.computeABADerivatives(robot.model, data, q, v, tau)
    # the appendage held alone: its rows of M⁻¹ on its own joints, torque −K φ − D φ̇
    M_app = pin.crba(robot.model, data, q)[np.ix_(robot.app_v, robot.app_v)]
    M_app = 0.5 * (M_app + M_app.T)
    zeta = _fixed_base_damping_ratios(M_app, robot.stiffness_matrix, robot.damping_matrix)
    np.testing.assert_allclose(zeta, 0.003, rtol=1e-9)
    # and the plant's own passive torque is −K φ − D φ̇ of those matrices
    q[robot.app_q], v[robot.app_v] = [0.01, -0.02, 0.005, 0.003], [0.1, 0.0, -0.2, 0.05]
    np.testing.assert_allclose(
        plant.passive_torque(q, v),
        -robot.stiffness_matrix @ q[robot.app_q] - robot.damping_matrix @ v[robot.app_v],
        rtol=1e-14,
    )


def test_beam_plant_is_cached_but_each_robot_is_fresh() -> None:
    a, b = beam_robot(3), beam_robot(3)
    assert a is not b and a.model is not b.model and a.data is not b.data
    assert a.urdf_text is b.urdf_text  # the description is read once
    with pytest.raises(ParameterError, match="1 to 8"):
        beam_robot(BEAM_JOINTS_MAX + 1)


def test_plant_is_the_beam_and_the_model_the_virtual_joint() -> None:
    s = build_trial(_beam_config(4, duration_s=0.01))
    assert s.robot.n_app == 4 and s.believed.n_app == 1 and s.controller.model_robot.n_app == 1
    assert s.plant.robot is s.robot and list(s.measured) == [0]
    # eq. (19) divides by the model's K_f, not the chain root's stiffness
    np.testing.assert_array_equal(s.estimator.stiffness_nm_per_rad, [PAPER_ROBOT.appendage.stiffness_nm_per_rad])
    off = build_trial(_beam_config(4, duration_s=0.01, **{"model_error.stiffness": 0.2}))
    np.testing.assert_allclose(off.estimator.stiffness_nm_per_rad, [1.2 * PAPER_ROBOT.appendage.stiffness_nm_per_rad])


def test_meta_records_plant_and_model() -> None:
    tr = run_trial(_beam_config(3, duration_s=0.2), engine="python")
    names = tuple(f"appendage_joint{i}" for i in (1, 2, 3))
    assert tr.meta.appendage_joints == names and tr.meta.model_appendage_joints == ("appendage_joint",)
    assert "appendage_joint3" in tr.meta.urdf and tr.meta.measured_appendage_joints == names[:1]
    assert tr.meta.config is not None and (tr.meta.config.plant.appendage, tr.meta.config.plant.beam_joints) == (
        "beam",
        3,
    )
    assert tr.phi_f.shape == (len(tr), 3) and tr.tip_deflection.shape == (len(tr), 1)
    plain = run_trial(with_overrides(ideal_config(), {"duration_s": 0.2}), engine="python")
    assert plain.meta.appendage_joints == plain.meta.model_appendage_joints == ("appendage_joint",)


def test_ft_reads_the_chain_roots_spring_damper_moment() -> None:
    """τ_ft = (K φ_f + D φ̇_f)₁, the moment the chain's root joint passes to the base, and eq. (19) divides it
    by the model's K_f."""
    s = build_trial(_beam_config(4, duration_s=2.0))
    tr = run_trial(s.config, engine="python")
    K, D = s.robot.stiffness_matrix, s.robot.damping_matrix
    moment = tr.phi_f @ K[0] + tr.phidot_f @ D[0]
    assert np.abs(moment).max() > 1e-3  # the chain was bent
    np.testing.assert_allclose(tr.tau_ft[:, 0], moment, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(tr.phi_f_est[:, 0], tr.tau_ft[:, 0] / PAPER_ROBOT.appendage.stiffness_nm_per_rad)
    assert np.all(tr.phi_f_est[:, 1:] == 0.0)  # the joints no sensor reads


def _momentum_drift_and_scale(n_joints: int, substeps: int) -> tuple[np.ndarray, float]:
    """The largest drift of the centroidal momentum over a 3 s trial in which the arm swings the chain, and the
    momentum its bodies carry."""
    tr = run_trial(_beam_config(n_joints, duration_s=3.0, substeps=substeps), engine="python")
    robot = beam_robot(n_joints)
    model, data = robot.model, robot.model.createData()
    scale = 0.0
    for q, v in zip(tr.q[::25], tr.v[::25], strict=True):
        pin.forwardKinematics(model, data, q, v)
        bodies = [data.oMi[i].act(model.inertias[i] * data.v[i]) for i in range(1, model.njoints)]
        scale = max(
            scale, sum(np.linalg.norm(h.linear) for h in bodies), sum(np.linalg.norm(h.angular) for h in bodies)
        )
    return np.abs(tr.momentum - tr.momentum[0]).max(axis=0), scale


@pytest.mark.slow
def test_beam_plant_conserves_momentum() -> None:
    """Zero gravity, no external wrench: the centroidal momentum of the free-floating beam plant stays at its
    initial value. Two joints (modes at 0.68 and 12 Hz, both RK4's): to 1e-10 of the momentum its bodies carry.
    Four joints, whose modes at 32 and 77 Hz the plant integrates exactly on a fixed base (plant.LinearFlow): the
    base's reaction to them is RK4's, so the momentum drifts by RK4's truncation, under 1e-6 of the scale, and a
    step half as long divides the drift by more than 10 (4th order)."""
    drift, scale = _momentum_drift_and_scale(2, 1)
    assert scale > 1e-2, scale
    assert drift.max() <= 1e-10 * scale, (drift, scale)
    coarse, scale = _momentum_drift_and_scale(4, 1)
    fine, _ = _momentum_drift_and_scale(4, 2)
    assert coarse.max() <= 1e-6 * scale and fine.max() < coarse.max() / 10.0, (coarse, fine, scale)


def test_chain_tip_deflection_is_the_tip_normal_to_the_strip() -> None:
    """All joints at θ: the tip is at Σ_i s sin(i θ) across the strip; one joint: l_f sin φ_f."""
    theta, n = 0.03, 4
    robot = beam_robot(n)
    q = robot.initial_configuration()
    q[robot.app_q] = theta
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    lengths = fit_beam(n).segment_lengths_m
    expected = sum(h * math.sin(i * theta) for i, h in enumerate(lengths, start=1))
    assert chain_tip_deflection(robot, data) == pytest.approx(expected, rel=1e-12)
    paper = spacebot.load_robot()
    q = paper.initial_configuration()
    q[paper.app_q] = theta
    pin.framesForwardKinematics(paper.model, data := paper.model.createData(), q)
    assert chain_tip_deflection(paper, data) == pytest.approx(0.3 * math.sin(theta), rel=1e-12)


def test_beam_trial_suppresses_the_beams_vibration() -> None:
    """The single-joint model controls the chain: (ii) leaves less tip vibration than (i) after t_f."""
    rigid = spacebot.trial_metrics(run_trial(_beam_config(3, **{"controller.kind": "rigid"})))
    simultaneous = spacebot.trial_metrics(run_trial(_beam_config(3)))
    assert simultaneous.residual_tip_rms_m < 0.5 * rigid.residual_tip_rms_m


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"plant.beam_joints": 0}, "plant.beam_joints"),
        ({"plant.beam_joints": BEAM_JOINTS_MAX + 1}, "plant.beam_joints"),
        ({"plant.beam_joints": 2.0}, "integer"),
        ({"plant.appendage": "beams"}, "did you mean 'beam'"),
        (
            {"robot": "orbit-panda", "plant.beam_joints": 5},
            "no beam plant for robot 'orbit-panda'; choose one of 2, 3, 4",
        ),
        ({"estimator.kind": "observer"}, "observer"),
    ],
)
def test_plant_config_is_validated(overrides: dict[str, object], match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        _beam_config(2, **overrides)


def test_convergence_script_runs(capsys: pytest.CaptureFixture[str]) -> None:
    script = load_script("beam_convergence")
    assert script.main(["--max-joints", "2", "--duration", "4.0"]) == 0
    out = capsys.readouterr().out
    assert "smallest N within 5% of N = 2 (figures) and 10% (the loop's least damping ratio):" in out
    assert out.rstrip().endswith(f"the default experiment's plant.beam_joints: {BEAM_JOINTS_DEFAULT}")
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert [row[0] for row in rows] == ["1", "2"] and rows[1][-2:] == ["0.0%", "yes"]  # the reference itself


def test_estimate_is_compared_in_the_models_coordinates() -> None:
    """Eq. (19) on the beam plant estimates the model's one joint from the chain's root moment: φ̂_f = (K φ_f)₁ / K_f
    (damping neglected). Fig. 9(d) and the estimator's error compare it with the plant's equivalent one-joint rate
    T φ̇_f = (K φ̇_f)₁ / K_f (Trial.phidot_f_model): with exact sensors and a 20 Hz filter they agree to 15 % of the
    rate's RMS, where the chain's root joint's own rate is a factor k_11 / K_f away. (The rigid law: the estimate
    is logged, not fed back, so no feedback of the beam's higher modes through a fast filter can run away.)"""
    config = _beam_config(4, duration_s=4.0, **{"estimator.cutoff_hz": 20.0, "controller.kind": "rigid"})
    tr = run_trial(config)
    K = build_trial(config).robot.stiffness_matrix
    K_f = PAPER_ROBOT.appendage.stiffness_nm_per_rad
    np.testing.assert_allclose(tr.phidot_f_model[:, 0], tr.phidot_f @ K[0] / K_f, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(tr.phidot_f_est_model[:, 0], tr.phidot_f_est[:, 0])  # the root's estimate
    settled = tr.t > 0.1
    scale = np.sqrt(np.mean(tr.phidot_f_model[settled, 0] ** 2))
    error = spacebot.trial_metrics(tr).estimator_rms_error_radps
    raw = np.sqrt(np.mean((tr.phidot_f_est[settled, 0] - tr.phidot_f[settled, 0]) ** 2))
    assert error < 0.15 * scale and raw > 0.5 * scale, (error, raw, scale)
    assert K[0, 0] / K_f > 2.0
