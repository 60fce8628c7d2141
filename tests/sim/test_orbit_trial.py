"""The 3-D servicers in the trial loop: every controller runs, momentum is conserved, (ii) damps the panels."""

from __future__ import annotations

import numpy as np
import pytest

import spacebot
from spacebot.analysis.metrics import trial_metrics
from spacebot.dynamics import mode_frequency_hz
from spacebot.errors import SpacebotError
from spacebot.model.panels import panel_layouts
from spacebot.model.registry import get_robot, robot_task_rows
from spacebot.sim.build import build_trial
from spacebot.sim.config import TrialConfig, with_overrides
from spacebot.sim.engine import compiled_available, compiled_unsupported
from spacebot.sim.run import run_trial
from spacebot.sim.setup import default_config, plant_robot
from tests.conftest import ideal_config


@pytest.fixture(scope="module")
def panda() -> spacebot.SpaceRobot:
    return get_robot("orbit-panda")


def _short(name: str, **overrides: object) -> TrialConfig:
    """A short trial of robot ``name``: a 0.1 m move in 0.5 s, 1 s in all (on its default plant: the panels as
    beams, the arm's velocity loops, the flight sensors)."""
    base = {"duration_s": 1.0, "trajectory.duration_s": 0.5, "trajectory.distance_m": 0.1}
    return with_overrides(default_config(name), {**base, **overrides})


EXACT_READINGS = {"servo.model": "ideal", "sensors.preset": "ideal"}
"""The beam plant read exactly and its arm obeying at once: the loop's own arithmetic laid bare."""


def _expected_engine(config: TrialConfig, robot: spacebot.SpaceRobot) -> str:
    """The engine ``run_trial`` picks: compiled where the built extension supports the trial."""
    if compiled_available() and compiled_unsupported(build_trial(config, robot)) is None:
        return "compiled"
    return "python"


@pytest.mark.parametrize("kind", ["rigid", "suppression", "simultaneous"])
@pytest.mark.parametrize("estimator", ["eq19", "observer"])
def test_short_trial_runs_for_each_controller(panda: spacebot.SpaceRobot, kind: str, estimator: str) -> None:
    """Every law runs on the servicer, eq. (19) on the beam plant, the observer (whose state is the plant's
    joints) on the controller's model."""
    plant = {"plant.appendage": "virtual-joint"} if estimator == "observer" else {}
    config = _short(
        "orbit-panda", **{"controller.kind": kind, "estimator.kind": estimator, "sensors.preset": "lab", **plant}
    )
    tr = run_trial(config, robot=panda)
    n, panels = config.n_steps + 1, len(panel_layouts(panda))
    assert tr.meta.complete and tr.meta.engine == _expected_engine(config, panda)
    assert tr.tip_deflection.shape == (n, panels) and tr.tau_ft.shape == (n, panels)
    assert tr.phidot_f_est.shape == (n, plant_robot(config, panda).n_app)
    assert np.all(np.isfinite(tr.q)) and np.abs(tr.tip_deflection).max() > 0.0
    if kind != "suppression":  # the end point follows the 3-D path to well under a millimetre
        assert trial_metrics(tr).position_max_error_during_m < 1e-3


def test_momentum_conserved_in_a_3d_trial(panda: spacebot.SpaceRobot) -> None:
    """Zero gravity, no external force: the momentum stays at its initial zero, ≤ 1e-6 of the arm's scale."""
    tr = run_trial(_short("orbit-panda"), robot=panda, engine="python")  # physics on the reference
    arm_mass = sum(panda.model.inertias[j].mass for j in panda.arm_joint_ids)
    scale = arm_mass * float(np.linalg.norm(tr.xdot_e, axis=1).max())
    drift = np.abs(tr.momentum - tr.momentum[0]).max()
    assert scale > 0.0 and drift <= 1e-6 * scale


def test_panda_holds_its_hand_orientation(panda: spacebot.SpaceRobot) -> None:
    """The 6-D task commands zero angular velocity: the hand moves 0.1 m and keeps its orientation."""
    import pinocchio as pin

    config = _short("orbit-panda")
    setup = build_trial(config, panda)
    assert setup.xdot_des_next.shape == (config.n_steps + 1, 6) and np.all(setup.xdot_des_next[:, 3:] == 0.0)
    assert robot_task_rows("orbit-panda") == (0, 1, 2, 3, 4, 5) and robot_task_rows("") == (0, 1)
    tr = run_trial(config, robot=panda)
    plant = plant_robot(config, panda)  # the log's q is the plant's
    model, data = plant.model, plant.model.createData()
    rotations = []
    for q in (tr.q[0], tr.q[-1]):
        pin.framesForwardKinematics(model, data, q)
        rotations.append(data.oMf[plant.end_point_frame_id].rotation.copy())
    turned = float(np.linalg.norm(pin.log3(rotations[0].T @ rotations[1])))
    assert np.linalg.norm(tr.x_e[-1] - tr.x_e[0]) > 0.09 and turned < 1e-3


def test_eq19_feeds_back_only_the_measured_root_joints(panda: spacebot.SpaceRobot) -> None:
    """Each panel's F/T sensor reads its root joint's moment (K φ + D φ̇ of the plant's coupled matrices, row of
    the root); eq. (19) turns it into the model's one joint per panel, φ_f = τ_ft / K_f of the model."""
    config = _short("orbit-panda", **EXACT_READINGS)
    tr = run_trial(config, robot=panda)
    plant = plant_robot(config, panda)
    roots = [plant.appendage_joints.index(p.joints[0]) for p in panel_layouts(plant)]
    others = [i for i in range(plant.n_app) if i not in roots]
    assert plant.n_app == 8 and tr.meta.measured_appendage_joints == tuple(plant.appendage_joints[i] for i in roots)
    assert np.all(tr.phidot_f_est[:, others] == 0.0)
    np.testing.assert_allclose(tr.phi_f_est[:, roots], tr.tau_ft / panda.stiffness)  # eq. (19) per panel root
    K, D = plant.stiffness_matrix[roots], plant.damping_matrix[roots]
    np.testing.assert_allclose(tr.tau_ft, tr.phi_f @ K.T + tr.phidot_f @ D.T, rtol=1e-9, atol=1e-12)


def test_mode_frequency_is_the_lowest_chain_mode(panda: spacebot.SpaceRobot, robot: spacebot.SpaceRobot) -> None:
    q = panda.initial_configuration()
    f = mode_frequency_hz(panda, q)
    assert 0.5 < f < 0.7  # the panels' first bending mode, 0.60 Hz cantilevered, a little higher on the bus
    paper = mode_frequency_hz(robot, robot.initial_configuration())
    dyn = spacebot.coupled_dynamics(robot, robot.initial_configuration(), np.zeros(robot.model.nv))
    assert paper == float(np.sqrt(robot.stiffness[0] / dyn.H_hat_f[0, 0]) / (2 * np.pi))


def test_engine_selection(panda: spacebot.SpaceRobot) -> None:
    """A 3-D trial and an observer trial run compiled where the extension is built; python on request."""
    config = _short("orbit-panda", duration_s=0.02)
    observer = with_overrides(ideal_config(duration_s=0.02), {"estimator.kind": "observer"})
    assert run_trial(config, robot=panda).meta.engine == _expected_engine(config, panda)
    assert run_trial(observer).meta.engine == _expected_engine(observer, get_robot("paper"))
    assert run_trial(config, robot=panda, engine="python").meta.engine == "python"
    if compiled_available():
        assert run_trial(ideal_config(duration_s=0.02)).meta.engine == "compiled"


@pytest.mark.parametrize("sensors", ["ideal", "servicer"])
def test_simultaneous_damps_the_panels(panda: spacebot.SpaceRobot, sensors: str) -> None:
    """The 3-D (i) vs (ii) comparison of `spacebot compare --robot orbit-panda` on its beam plant: (ii) leaves at
    most 0.3 of the residual panel vibration of (i), over the last 3 s of the default 12 s trial, with ideal
    sensors and with the flight-grade ``servicer`` set (the default)."""
    config = with_overrides(default_config("orbit-panda"), {"sensors.preset": sensors})
    rigid = trial_metrics(run_trial(with_overrides(config, {"controller.kind": "rigid"}), robot=panda))
    simultaneous = trial_metrics(run_trial(config, robot=panda))
    assert rigid.residual_tip_rms_m > 0.0
    assert simultaneous.residual_tip_rms_m <= 0.3 * rigid.residual_tip_rms_m


def test_robot_defaults_under_file_and_command_line(tmp_path) -> None:
    """--robot applies the robot's defaults; a config file and --set override them, in that order."""
    from spacebot.apps.cli import _config_from, build_parser

    toml = tmp_path / "c.toml"
    toml.write_text('robot = "orbit-ur5"\n[controller]\nD_c = 60.0\n[trajectory]\nduration_s = 3.0\n')
    parse = build_parser().parse_args
    config = _config_from(parse(["trial", "--config", str(toml), "--set", "trajectory.duration_s=2.5"]))
    assert config.robot == "orbit-ur5" and config.controller.D_c == 60.0 and config.trajectory.duration_s == 2.5
    assert config.duration_s == default_config("orbit-ur5").duration_s != ideal_config().duration_s
    assert _config_from(parse(["trial", "--robot", "orbit-panda"])).controller.D_c == 150.0
    assert _config_from(parse(["trial"])) == default_config("paper")  # the paper's experiment, untouched
    with pytest.raises(SpacebotError, match="unknown robot"):
        _config_from(parse(["trial", "--robot", "nope"]))


@pytest.mark.slow
def test_compare_command_on_the_servicer(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    """`spacebot compare --robot orbit-panda` writes both logs, the 3-D figure and the metrics."""
    import json

    from spacebot.analysis.metrics import trial_position_rows
    from spacebot.apps.cli import main
    from spacebot.sim.trial import load_trial

    out = tmp_path / "cmp"
    assert main(["compare", "--robot", "orbit-panda", "--duration", "1", "--out", str(out)]) == 0
    assert (out / "fig9.png").stat().st_size > 0
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc) >= {"rigid", "simultaneous", "claims"}
    trial = load_trial(out / "simultaneous.npz")
    assert trial.meta.config.robot == "orbit-panda" and trial_position_rows(trial) == [0, 1, 2]
    assert "residual_tip_rms [mm]" in capsys.readouterr().out


def test_a_servicer_under_the_paper_name_is_refused(panda: spacebot.SpaceRobot) -> None:
    with pytest.raises(SpacebotError, match=r"set config\.robot"):
        build_trial(ideal_config(duration_s=0.02), panda)


def test_panel_root_wrench_log_holds_the_sensor_moment(panda: spacebot.SpaceRobot) -> None:
    """The 6-axis wrench at each panel root from RNEA: its moment about the first joint axis is the
    passive joint's (K φ + D φ̇)_1 on the beam plant, what the loop's one-axis F/T reading is (ideal sensors)."""
    from spacebot.analysis.panel_wrench import panel_root_wrench_log

    config = _short("orbit-panda", duration_s=0.5, **EXACT_READINGS)
    tr = run_trial(config, robot=panda)
    wrench = panel_root_wrench_log(tr, plant_robot(config, panda))
    assert wrench.shape == (len(tr.t), 2, 6)
    np.testing.assert_allclose(wrench[:, :, 5], tr.tau_ft, rtol=1e-6, atol=1e-9 * np.abs(tr.tau_ft).max())
    assert np.abs(wrench[:, :, :3]).max() > 0.0  # the root also carries force
    with pytest.raises(SpacebotError, match="no solar panels"):
        panel_root_wrench_log(tr, spacebot.load_robot())


def test_observer_in_the_loop_beats_eq19_under_lab_sensors(robot: spacebot.SpaceRobot) -> None:
    """The paper's experiment with the lab sensors: the observer's φ̇_f is closer to the truth than
    eq. (19)'s, without its delay, and (ii) with it still halves the residual vibration of (i)."""
    # eq. (17) on the measured rate: built on the command, (ii) damps the mode to 0.05 mm in the last 3 s and
    # the delay of φ̇_f (a cross-correlation) is measured on little more than the sensors' noise
    lab = with_overrides(ideal_config(), {"sensors.preset": "lab", "controller.rate_reference": "measured"})
    rigid = trial_metrics(run_trial(with_overrides(lab, {"controller.kind": "rigid"}), robot=robot))
    eq19 = trial_metrics(run_trial(lab, robot=robot))
    observer = trial_metrics(run_trial(with_overrides(lab, {"estimator.kind": "observer"}), robot=robot))
    assert observer.estimator_rms_error_radps < eq19.estimator_rms_error_radps
    assert observer.estimator_delay_s < 0.5 * eq19.estimator_delay_s
    assert observer.residual_tip_rms_m < 0.5 * rigid.residual_tip_rms_m
