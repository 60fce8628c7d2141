"""The servicers' truth plant: each panel the panel beam with its first N modes and modal damping, the arms'
drives with the makers' limits, and the task rows a trial may choose."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import spacebot
from spacebot.errors import ParameterError, URDFError
from spacebot.model.companion import ArmDrive, Companion
from spacebot.model.multimode import fit_chain
from spacebot.model.orbit import ORBIT_PANDA, ORBIT_UR5, PANDA, UR5, ArmSpec, OrbitParams, load_arm
from spacebot.model.registry import SERVICER_BEAM_JOINTS, beam_robot, get_robot
from spacebot.sim.build import build_trial
from spacebot.sim.config import robot_config, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.setup import appendage_blocks, plant_robot
from tests.conftest import assert_engines_agree, ideal_config, require_compiled

SERVICERS = {"orbit-panda": ORBIT_PANDA, "orbit-ur5": ORBIT_UR5}


def _panel_blocks(robot: spacebot.SpaceRobot) -> list[np.ndarray]:
    blocks = appendage_blocks(robot)
    assert [len(b) for b in blocks] == [robot.n_app // 2] * 2 and np.array_equal(
        np.sort(np.concatenate(blocks)), np.arange(robot.n_app)
    )
    return blocks


@pytest.mark.parametrize("n_joints", SERVICER_BEAM_JOINTS)
@pytest.mark.parametrize("name", list(SERVICERS))
def test_beam_plant_panels_have_the_beams_first_modes(name: str, n_joints: int) -> None:
    """With the bus and the arm held, each panel of the committed beam plant vibrates at exactly the panel
    beam's first N Euler-Bernoulli frequencies (its edge frame a tip mass), the two panels do not couple, and the
    controllers' model's one joint per panel has the first of them."""
    plant = beam_robot(n_joints, robot=name)
    beam = SERVICERS[name].panel.beam()
    exact = beam.frequencies_hz(n_joints)
    M, K = plant.fixed_base_appendage_inertia(), plant.stiffness_matrix
    np.testing.assert_allclose(K, K.T, rtol=0, atol=0)
    left, right = _panel_blocks(plant)
    assert np.all(M[np.ix_(left, right)] == 0.0) and np.all(K[np.ix_(left, right)] == 0.0)
    for block in (left, right):
        cell = np.ix_(block, block)
        hz = np.sqrt(scipy.linalg.eigvalsh(K[cell], M[cell])) / (2.0 * np.pi)
        np.testing.assert_allclose(hz, exact, rtol=1e-6)
    model = get_robot(name)
    model_hz = np.sqrt(model.stiffness / np.diag(model.fixed_base_appendage_inertia())) / (2.0 * np.pi)
    np.testing.assert_allclose(model_hz, beam.fe_frequencies_hz(1)[0], rtol=1e-6)
    assert plant.total_mass_kg == pytest.approx(model.total_mass_kg, rel=1e-12)  # the same bodies, cut finer
    assert exact[0] == pytest.approx(fit_chain(SERVICERS[name].panel, n_joints, modal=True).bending_frequencies_hz[0])


def test_plant_damps_every_panel_mode_by_its_ratio() -> None:
    """plant.beam_damping_ratio, one per mode: each panel's mode i decays with exactly ζ_i (the damped block's
    eigenvalues, -ζω ± iω√(1-ζ²)), at the undamped frequencies."""
    zeta = [0.01, 0.02, 0.03, 0.04]
    config = with_overrides(robot_config("orbit-panda"), {"plant.beam_damping_ratio": zeta})
    plant = plant_robot(config, get_robot("orbit-panda"))
    M, K, D = plant.fixed_base_appendage_inertia(), plant.stiffness_matrix, plant.damping_matrix
    exact = ORBIT_PANDA.panel.beam().frequencies_hz(4)
    left, right = _panel_blocks(plant)
    assert np.all(D[np.ix_(left, right)] == 0.0)
    for block in (left, right):
        cell = np.ix_(block, block)
        Minv = np.linalg.inv(M[cell])
        n = len(block)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K[cell], -Minv @ D[cell]]])
        lam = np.linalg.eigvals(A)
        lam = lam[lam.imag > 0]
        lam = lam[np.argsort(np.abs(lam))]
        np.testing.assert_allclose(-lam.real / np.abs(lam), zeta, rtol=1e-8)
        np.testing.assert_allclose(np.abs(lam) / (2.0 * np.pi), exact, rtol=1e-8)


@pytest.mark.parametrize(("name", "spec"), [("orbit-panda", PANDA), ("orbit-ur5", UR5)])
def test_arm_drives_are_the_makers_figures(name: str, spec: ArmSpec) -> None:
    """Each arm joint's drive carries the arm URDF's effort and velocity limits (Franka's, Universal Robots'),
    and the velocity-loop plant runs with them and with each drive's rotor inertia at the joint."""
    robot = get_robot(name)
    limits = {j.name: j.limit for j in load_arm(spec).joints if j.name in spec.arm_joints}
    assert len(robot.arm_drives) == robot.n_arm == len(spec.arm_joints)
    for joint, drive in zip(robot.arm_joints, robot.arm_drives, strict=True):
        assert drive.torque_limit_nm == limits[joint].effort and drive.rate_limit_radps == limits[joint].velocity
        assert drive.gear_ratio == spec.drive_gear_ratio and drive.armature_kg_m2 == spec.drive_armature_kg_m2
    torque = [d.torque_limit_nm for d in robot.arm_drives]
    assert torque == ([87.0] * 4 + [12.0] * 3 if name == "orbit-panda" else [150.0] * 3 + [28.0] * 3)
    setup = build_trial(robot_config(name), robot)
    assert setup.config.servo.model == "velocity-loop"
    np.testing.assert_array_equal(setup.plant.torque_limit_nm, torque)
    np.testing.assert_array_equal(setup.plant.rate_limit_radps, [d.rate_limit_radps for d in robot.arm_drives])
    np.testing.assert_array_equal(setup.plant.model.armature[setup.plant.robot.arm_v], spec.drive_armature_kg_m2)
    # a config limit below a drive's takes over, joint by joint
    tight = build_trial(with_overrides(robot_config(name), {"servo.torque_limit_nm": 20.0}), robot)
    np.testing.assert_array_equal(tight.plant.torque_limit_nm, np.minimum(torque, 20.0))


def test_arm_drives_round_trip_and_are_checked(tmp_path) -> None:  # type: ignore[no-untyped-def]
    companion = Companion.read(get_robot("orbit-ur5").urdf_path)
    assert set(companion.arm_drives) == set(companion.arm_joints)
    path = tmp_path / "orbit_ur5.urdf"
    path.write_text(get_robot("orbit-ur5").urdf_text)
    assert Companion.read(companion.write(path).with_suffix("").with_suffix(".urdf")).arm_drives == companion.arm_drives
    with pytest.raises(URDFError, match="rate_limit_radps must be a finite number > 0"):
        ArmDrive(100.0, 0.1, 10.0, 0.0)
    with pytest.raises(URDFError, match="armature_kg_m2 must be a finite number >= 0"):
        ArmDrive(100.0, -0.1, 10.0, 1.0)
    first = companion.arm_joints[0]
    with pytest.raises(URDFError, match="give one drive for each arm joint"):
        Companion(**{**_fields(companion), "arm_drives": {first: companion.arm_drives[first]}})


def _fields(companion: Companion) -> dict[str, object]:
    import dataclasses

    return {f.name: getattr(companion, f.name) for f in dataclasses.fields(companion)}


def test_servicer_beam_plants_are_refused_where_they_do_not_exist() -> None:
    with pytest.raises(ParameterError, match="choose one of 2, 3, 4"):
        with_overrides(robot_config("orbit-ur5"), {"plant.beam_joints": 8})
    with pytest.raises(ParameterError, match=r"lists 2 damping ratios but the beam has plant\.beam_joints = 4"):
        with_overrides(robot_config("orbit-ur5"), {"plant.beam_damping_ratio": [0.01, 0.02]})
    with pytest.raises(ParameterError, match="not 5"):
        from spacebot.model.orbit import beam_plant_params

        beam_plant_params(OrbitParams(), 5)


# --------------------------------------------------------------------------------------------------
# controller.task_rows


def test_task_rows_are_validated() -> None:
    for rows, match in (([2, 1], "increasing order"), ([0, 0], "distinct"), ([6], "0-5"), ([0.0], "integers")):
        with pytest.raises(ParameterError, match=match):
            with_overrides(ideal_config(), {"controller.task_rows": rows})
    paper = spacebot.load_robot()
    with pytest.raises(ParameterError, match="asks for 4 end-point rows of an arm of 3 joints"):
        build_trial(with_overrides(ideal_config(), {"controller.task_rows": [0, 1, 2, 5]}), paper)
    # the planar arm cannot lift its end point off the table: z is out of its reach
    with pytest.raises(ParameterError, match=r"cannot move the end point.*x, z.*\[0, 1, 5\]"):
        build_trial(with_overrides(ideal_config(), {"controller.task_rows": [0, 2]}), paper)


def test_the_robots_own_rows_give_the_same_trial() -> None:
    """``task_rows`` equal to the robot's own (or empty) is the robot's trial, to the bit."""
    base = with_overrides(ideal_config(duration_s=0.5), {"trajectory.duration_s": 0.3})
    own = run_trial(base)
    same = run_trial(with_overrides(base, {"controller.task_rows": [0, 1]}))
    for name in ("q", "v", "qdot_m_cmd", "phi_f_est"):
        np.testing.assert_array_equal(getattr(same, name), getattr(own, name), err_msg=name)


@pytest.mark.parametrize("kind", ["rigid", "simultaneous", "suppression", "reactionless", "shaped"])
def test_every_law_controls_the_chosen_rows_in_both_engines(kind: str) -> None:
    """The paper robot controlling its end point's x alone (y left free): every law runs on it, the two engines
    agree, and where the law has an end-point task the x path is followed while y is not held."""
    require_compiled()
    config = with_overrides(
        ideal_config(duration_s=1.0),
        {
            "controller.kind": kind,
            "controller.task_rows": [0],
            "trajectory.duration_s": 0.6,
            "trajectory.direction": [1.0, 1.0, 0.0],
        },
    )
    setup = build_trial(config)
    assert setup.xdot_des_next.shape == (config.n_steps + 1, 1)
    python = run_trial(config, engine="python")
    compiled = run_trial(config, engine="compiled")
    assert_engines_agree(compiled, python, f"paper x only, {kind}")
    if kind != "suppression":  # x follows its 0.14 m path (a fast move: the rigid model's error is centimetric)
        error = np.abs(python.x_e - python.x_e_des).max(axis=0)
        travel = np.ptp(python.x_e_des, axis=0)
        assert error[0] < 0.1 * travel[0] and error[1] > 0.5 * travel[1], (error, travel)


def test_panda_position_task_frees_four_joints() -> None:
    """With ``[0, 1, 2]`` the Panda's generalized Jacobian over the task is 3 × 7: a four-dimensional null space."""
    robot = get_robot("orbit-panda")
    setup = build_trial(with_overrides(robot_config("orbit-panda"), {"controller.task_rows": [0, 1, 2]}), robot)
    model = setup.believed
    assert model.task_rows == setup.robot.task_rows == (0, 1, 2) and setup.xdot_des_next.shape[1] == 3
    J = spacebot.coupled_dynamics(model, model.initial_configuration(), np.zeros(model.model.nv)).J_gm
    assert np.linalg.matrix_rank(J[[0, 1, 2]]) == 3 and robot.n_arm - 3 == 4
