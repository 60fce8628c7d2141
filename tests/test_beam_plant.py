"""The beam plant: the paper robot's appendage as a chain of joints fitted to the cantilever's first modes,
under a controller and an estimator that keep the single virtual joint of eq. (1)-(3)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import spacebot
from spacebot.errors import ParameterError
from spacebot.model.appendage import beam_from_params
from spacebot.model.multimode import chain_frequencies_hz
from spacebot.model.params import PAPER_ROBOT
from spacebot.model.registry import BEAM_JOINTS_MAX, beam_robot
from spacebot.sim.config import BEAM_JOINTS_DEFAULT, TrialConfig, with_overrides
from spacebot.sim.log import chain_tip_deflection
from spacebot.sim.run import run_trial
from spacebot.sim.setup import prepare_trial
from tests.conftest import load_script

BEAM = beam_from_params(PAPER_ROBOT.appendage)


def _beam_config(n_joints: int = BEAM_JOINTS_DEFAULT, **overrides: object) -> TrialConfig:
    return with_overrides(TrialConfig(), {"plant.appendage": "beam", "plant.beam_joints": n_joints, **overrides})


def _fixed_base_mass_matrix(robot: spacebot.SpaceRobot) -> np.ndarray:
    """The appendage's inertia about its own joints (CRBA's appendage block: the fixed-base chain)."""
    H = pin.crba(robot.model, robot.model.createData(), robot.initial_configuration())
    M = H[np.ix_(robot.app_v, robot.app_v)]
    return 0.5 * (M + M.T)


@pytest.mark.parametrize("n_joints", [1, 2, 3, 5, BEAM_JOINTS_MAX])
def test_chain_modes_are_the_fe_beams(n_joints: int) -> None:
    """The fitted chain's first N fixed-base eigenfrequencies are the FE cantilever's first N."""
    robot = beam_robot(n_joints)
    assert robot.n_app == n_joints and robot.ft_joints == robot.appendage_joints[:1]
    freqs = chain_frequencies_hz(_fixed_base_mass_matrix(robot), np.asarray(robot.stiffness))
    targets = BEAM.fe_frequencies_hz(n_joints)
    assert freqs[0] == pytest.approx(targets[0], rel=2e-6)  # the first mode (K to 6 digits)
    np.testing.assert_allclose(freqs, targets, rtol=0.04)  # the others as near as equal segments allow


def test_chain_tends_to_the_beams_static_stiffness() -> None:
    """Not fitted: the chain's static tip stiffness 1 / Σ (l − x_i)² / k_i approaches the beam's 3 EI / l³."""
    errors = []
    for n in (2, 4, BEAM_JOINTS_MAX):
        robot = beam_robot(n)
        arm = BEAM.length_m * (1.0 - np.arange(n) / n)  # lever of each joint to the tip
        stiffness = 1.0 / np.sum(arm**2 / np.asarray(robot.stiffness))
        errors.append(abs(stiffness / BEAM.tip_stiffness_n_per_m - 1.0))
    assert errors[-1] < 0.02 and errors[-1] < errors[0], errors


def test_beam_plant_is_cached_but_each_robot_is_fresh() -> None:
    a, b = beam_robot(3), beam_robot(3)
    assert a is not b and a.model is not b.model and a.data is not b.data
    assert a.urdf_text is b.urdf_text  # the description is read once
    with pytest.raises(ParameterError, match="1 to 8"):
        beam_robot(BEAM_JOINTS_MAX + 1)


def test_plant_is_the_beam_and_the_model_the_virtual_joint() -> None:
    s = prepare_trial(_beam_config(4, duration_s=0.01))
    assert s.robot.n_app == 4 and s.believed.n_app == 1 and s.controller.model_robot.n_app == 1
    assert s.plant.robot is s.robot and list(s.measured) == [0]
    # eq. (19) divides by the model's K_f, not the chain root's stiffness
    np.testing.assert_array_equal(s.estimator.stiffness_nm_per_rad, [PAPER_ROBOT.appendage.stiffness_nm_per_rad])
    off = prepare_trial(_beam_config(4, duration_s=0.01, **{"model_error.stiffness": 0.2}))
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
    plain = run_trial(with_overrides(TrialConfig(), {"duration_s": 0.2}), engine="python")
    assert plain.meta.appendage_joints == plain.meta.model_appendage_joints == ("appendage_joint",)


def test_ft_reads_the_chain_roots_spring_damper_moment() -> None:
    """τ_ft = k_1 φ_1 + D_1 φ̇_1 of the chain's root joint (the moment it passes to the base), and eq. (19)
    divides it by the model's K_f."""
    tr = run_trial(_beam_config(4, duration_s=2.0), engine="python")
    robot = beam_robot(4)
    k1, d1 = robot.stiffness[0], robot.damping[0]
    moment = k1 * tr.phi_f[:, 0] + d1 * tr.phidot_f[:, 0]
    assert np.abs(moment).max() > 1e-3  # the chain was bent
    np.testing.assert_allclose(tr.tau_ft[:, 0], moment, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(tr.phi_f_est[:, 0], tr.tau_ft[:, 0] / PAPER_ROBOT.appendage.stiffness_nm_per_rad)
    assert np.all(tr.phi_f_est[:, 1:] == 0.0)  # the joints no sensor reads


@pytest.mark.parametrize("n_joints", [2, 4])
def test_beam_plant_conserves_momentum(n_joints: int) -> None:
    """Zero gravity, no external wrench: the centroidal momentum of the free-floating beam plant stays
    at its initial value to 1e-10 of the momentum its bodies carry."""
    tr = run_trial(_beam_config(n_joints, duration_s=3.0), engine="python")  # the arm swings the chain
    robot = beam_robot(n_joints)
    model, data = robot.model, robot.model.createData()
    scale = 0.0
    for q, v in zip(tr.q[::25], tr.v[::25], strict=True):
        pin.forwardKinematics(model, data, q, v)
        bodies = [data.oMi[i].act(model.inertias[i] * data.v[i]) for i in range(1, model.njoints)]
        scale = max(
            scale, sum(np.linalg.norm(h.linear) for h in bodies), sum(np.linalg.norm(h.angular) for h in bodies)
        )
    drift = np.abs(tr.momentum - tr.momentum[0]).max(axis=0)
    assert scale > 1e-2, scale
    assert drift[:3].max() <= 1e-10 * scale and drift[3:].max() <= 1e-10 * scale, (drift, scale)


def test_chain_tip_deflection_is_the_tip_normal_to_the_strip() -> None:
    """All joints at θ: the tip is at Σ_i s sin(i θ) across the strip; one joint: l_f sin φ_f."""
    theta, n = 0.03, 4
    robot = beam_robot(n)
    q = robot.initial_configuration()
    q[robot.app_q] = theta
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    s = PAPER_ROBOT.appendage.length_m / n
    expected = sum(s * math.sin(i * theta) for i in range(1, n + 1))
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
        ({"robot": "orbit-panda"}, "paper robot's appendage"),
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
    assert "smallest N within 1% (first mode) and 5% (figures) of N = 2:" in out
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert [row[0] for row in rows] == ["1", "2"] and rows[1][-2:] == ["0.0%", "yes"]  # the reference itself
