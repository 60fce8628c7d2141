"""The orbital servicer: composition, Pinocchio model, momentum identities, panel modes, exported URDF, registry."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import spacebot
from spacebot.dynamics import coupled_dynamics
from spacebot.errors import ParameterError
from spacebot.model.meshes import example_robot_data_share, resolve_mesh_path
from spacebot.model.multimode import fit_chain
from spacebot.model.orbit import (
    ORBIT_PANDA,
    ORBIT_UR5,
    PANDA,
    UR5,
    OrbitParams,
    arm_mass_kg,
    build_orbit_robot,
    compose,
    export_orbit,
    mesh_filenames,
    with_panels,
)
from spacebot.model.panels import panel_layouts, panel_root_wrenches, panel_tip_deflections
from spacebot.model.registry import get_robot, list_robots
from tests.conftest import ROOT, load_script

N_CASES = 10
CASES = {"panda": ORBIT_PANDA, "ur5": ORBIT_UR5, "panda-torsion": with_panels(ORBIT_PANDA, 3, torsion=True)}


@pytest.fixture(scope="module", params=list(CASES))
def case(request: pytest.FixtureRequest) -> tuple[OrbitParams, spacebot.SpaceRobot]:
    params = CASES[request.param]
    return params, build_orbit_robot(params)


def _n_panel_joints(params: OrbitParams) -> int:
    return 2 * params.panel_joints * (2 if params.panel_torsion else 1)


def test_loads_with_a_free_flyer_root(case: tuple[OrbitParams, spacebot.SpaceRobot]) -> None:
    params, robot = case
    n_arm, n_app = len(params.arm.arm_joints), _n_panel_joints(params)
    assert robot.model.joints[1].shortname() == "JointModelFreeFlyer"
    assert (robot.model.nv, robot.model.nq) == (6 + n_arm + n_app, 7 + n_arm + n_app)
    assert (robot.n_arm, robot.n_app) == (n_arm, n_app)
    assert robot.model.njoints == 2 + n_arm + n_app  # universe, root, and nothing else: fingers are locked
    assert np.all(robot.model.gravity.linear == 0)
    for frame in (robot.end_point_frame, "panel_left_root", "panel_right_root", "panel_left_tip", "panel_right_tip"):
        assert robot.model.existFrame(frame)


def test_total_mass_is_the_sum_of_parts(case: tuple[OrbitParams, spacebot.SpaceRobot]) -> None:
    params, robot = case
    expected = params.bus.mass_kg + arm_mass_kg(params.arm) + 2 * (params.panel.beam_mass_kg + params.panel.tip_mass_kg)
    assert robot.total_mass_kg == pytest.approx(expected, rel=1e-13)
    # the arm's mass, straight from its own URDF text (fingers included)
    urdf = yourdfpy.URDF.load(
        str(example_robot_data_share() / "example-robot-data" / params.arm.urdf),
        build_scene_graph=False,
        load_meshes=False,
    )
    own = sum(link.inertial.mass for link in urdf.robot.links if link.inertial is not None)
    assert arm_mass_kg(params.arm) == pytest.approx(own, rel=1e-14)
    dyn = coupled_dynamics(robot, robot.initial_configuration(), np.zeros(robot.model.nv))
    np.testing.assert_allclose(dyn.H[:3, :3], expected * np.eye(3), rtol=0, atol=1e-10)


def test_generalized_inertia_and_jacobian(case: tuple[OrbitParams, spacebot.SpaceRobot]) -> None:
    params, robot = case
    rng = np.random.default_rng(7)
    for _ in range(N_CASES):
        q = pin.integrate(robot.model, robot.initial_configuration(), rng.uniform(-0.4, 0.4, robot.model.nv))
        v = rng.uniform(-0.3, 0.3, robot.model.nv)
        dyn = coupled_dynamics(robot, q, v)
        assert dyn.J_g.shape == (6, len(params.arm.arm_joints) + _n_panel_joints(params))
        np.testing.assert_allclose(dyn.H_hat, dyn.H_hat.T, atol=1e-12)
        assert np.linalg.eigvalsh(dyn.H_hat).min() > 0
        tau = np.zeros(robot.model.nv)
        tau[robot.joint_v] = rng.uniform(-1, 1, robot.n_arm + robot.n_app)
        a = pin.aba(robot.model, robot.data, q, v, tau)
        assert np.abs(dyn.H_hat @ a[robot.joint_v] + dyn.c_hat - tau[robot.joint_v]).max() < 1e-9  # eq. (6)


def test_generalized_jacobian_zero_momentum(case: tuple[OrbitParams, spacebot.SpaceRobot]) -> None:
    """J_g φ̇ is the end-point velocity of a zero-momentum motion (eq. 10), to 1e-9."""
    _, robot = case
    rng = np.random.default_rng(11)
    for _ in range(N_CASES):
        q = pin.integrate(robot.model, robot.initial_configuration(), rng.uniform(-0.4, 0.4, robot.model.nv))
        phidot = rng.uniform(-1, 1, robot.n_arm + robot.n_app)
        H = pin.crba(robot.model, robot.data, q)
        H = np.triu(H) + np.triu(H, 1).T
        v = np.zeros(robot.model.nv)
        v[robot.joint_v] = phidot
        v[:6] = -np.linalg.solve(H[:6, :6], H[:6][:, robot.joint_v] @ phidot)
        dyn = coupled_dynamics(robot, q, v)
        assert np.abs(dyn.momentum).max() < 1e-10
        assert np.abs(pin.computeCentroidalMomentum(robot.model, robot.data, q, v).vector).max() < 1e-10
        pin.forwardKinematics(robot.model, robot.data, q, v)
        twist = pin.getFrameVelocity(robot.model, robot.data, robot.end_point_frame_id, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(dyn.J_g @ phidot, twist.vector, rtol=0, atol=1e-9)


def _panel_frequencies(robot: spacebot.SpaceRobot, *, base_free: bool) -> np.ndarray:
    """Appendage eigenfrequencies with the arm held: over Ĥ_f (base free) or H_ff (base fixed too)."""
    q = robot.initial_configuration()
    dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
    a = robot.app_v
    M = dyn.H_hat_f if base_free else dyn.H[np.ix_(a, a)]
    lam = np.linalg.eigvals(np.linalg.solve(M, np.diag(robot.stiffness))).real
    return np.sort(np.sqrt(lam)) / (2 * math.pi)


def test_panel_modes_fixed_and_free_base(case: tuple[OrbitParams, spacebot.SpaceRobot]) -> None:
    params, robot = case
    chain = fit_chain(params.panel, params.panel_joints, torsion=params.panel_torsion)
    # bus and arm held: each panel is the fitted chain, so every chain frequency appears twice
    single = np.sort(np.concatenate([chain.bending_frequencies_hz, chain.torsion_frequencies_hz]))
    np.testing.assert_allclose(_panel_frequencies(robot, base_free=False), np.repeat(single, 2), rtol=1e-9)
    np.testing.assert_allclose(
        chain.bending_frequencies_hz, params.panel.beam().fe_frequencies_hz(params.panel_joints), rtol=0.01
    )
    # base free: Ĥ_f ≤ H_ff, so every frequency rises (Courant-Fischer); a 100× heavier bus brings them back
    free = _panel_frequencies(robot, base_free=True)
    assert np.all(free >= np.repeat(single, 2) * (1 - 1e-12))
    heavy_bus = OrbitParams(
        name=params.name, bus=type(params.bus)(mass_kg=100 * params.bus.mass_kg, size_x_m=params.bus.size_x_m,
        size_y_m=params.bus.size_y_m, size_z_m=params.bus.size_z_m), arm=params.arm, panel=params.panel,
        panel_joints=params.panel_joints, panel_torsion=params.panel_torsion,
    )  # fmt: skip
    np.testing.assert_allclose(
        _panel_frequencies(build_orbit_robot(heavy_bus), base_free=True), np.repeat(single, 2), rtol=0.01
    )


def test_free_vibration_with_the_arm_held() -> None:
    """Simulated (nonlinear, ABA, RK4) free vibration of the lowest mode has the linear model's frequency."""
    robot = build_orbit_robot(ORBIT_PANDA)
    q0 = robot.initial_configuration()
    locked = pin.buildReducedModel(robot.model, list(robot.arm_joint_ids), q0)
    locked.gravity.setZero()
    data = locked.createData()
    idx = [locked.joints[locked.getJointId(n)].idx_v for n in robot.appendage_joints]
    idq = [locked.joints[locked.getJointId(n)].idx_q for n in robot.appendage_joints]
    dyn = coupled_dynamics(robot, q0, np.zeros(robot.model.nv))
    lam, shapes = np.linalg.eig(np.linalg.solve(dyn.H_hat_f, np.diag(robot.stiffness)))
    first = int(np.argmin(lam.real))
    f_linear = math.sqrt(lam[first].real) / (2 * math.pi)
    shape = shapes[:, first].real / np.abs(shapes[:, first].real).max()

    def accel(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        tau = np.zeros(locked.nv)
        tau[idx] = -robot.stiffness * q[idq] - robot.damping * v[idx]
        return pin.aba(locked, data, q, v, tau)

    q = pin.neutral(locked)
    q[idq] = 1e-3 * shape
    v = np.zeros(locked.nv)
    h, n = 0.005, int(2.5 / f_linear / 0.005)
    signal = np.empty(n)
    for k in range(n):
        signal[k] = q[idq] @ shape
        a1 = accel(q, v)
        a2 = accel(pin.integrate(locked, q, 0.5 * h * v), v + 0.5 * h * a1)
        a3 = accel(pin.integrate(locked, q, 0.5 * h * (v + 0.5 * h * a1)), v + 0.5 * h * a2)
        a4 = accel(pin.integrate(locked, q, h * (v + 0.5 * h * a2)), v + h * a3)
        q = pin.integrate(locked, q, h * (v + h / 6 * (a1 + a2 + a3)))
        v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    crossings = np.flatnonzero(np.sign(signal[1:]) != np.sign(signal[:-1]))
    times = (crossings + signal[crossings] / (signal[crossings] - signal[crossings + 1])) * h
    f_simulated = 1.0 / (2 * np.mean(np.diff(times)))
    assert f_simulated == pytest.approx(f_linear, rel=2e-3)
    assert f_linear > fit_chain(ORBIT_PANDA.panel, ORBIT_PANDA.panel_joints).bending_frequencies_hz[0]


def test_initial_pose_is_well_conditioned_and_within_limits(case: tuple[OrbitParams, spacebot.SpaceRobot]) -> None:
    params, robot = case
    q = robot.initial_configuration()
    for name, angle in zip(robot.arm_joints, robot.arm_angles(q), strict=True):
        jid = robot.model.getJointId(name)
        iq = robot.model.joints[jid].idx_q
        assert robot.model.lowerPositionLimit[iq] < angle < robot.model.upperPositionLimit[iq], name
    dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
    rows = [0, 1, 2, 3, 4, 5] if params.arm is PANDA else [0, 1, 2]
    sigma = np.linalg.svd(dyn.J_gm[rows], compute_uv=False)
    assert sigma.min() > 0.1  # [m/rad or rad/rad]: far from a singularity of the end-point task
    pin.framesForwardKinematics(robot.model, robot.data, q)
    x_e = robot.data.oMf[robot.end_point_frame_id].translation
    assert x_e[0] > params.bus.size_x_m / 2  # the end point is out in front of the arm's face


def test_fingers_are_locked_not_dropped() -> None:
    robot = build_orbit_robot(ORBIT_PANDA)
    assert not robot.model.existJointName("panda_finger_joint1")
    assert robot.model.existFrame("panda_leftfinger") and robot.model.existFrame("panda_rightfinger")
    assert all(j.shortname() != "JointModelPrismatic" for j in robot.model.joints)


@pytest.mark.slow
def test_exported_urdf_is_valid_and_its_meshes_resolve(tmp_path: Path) -> None:
    urdf_path, companion_path = export_orbit(ORBIT_PANDA, tmp_path)
    text = urdf_path.read_text()
    meshes = mesh_filenames(text)
    assert len(meshes) >= 16  # Panda: 8 links + hand visual and collision meshes, 2 finger visuals
    assert all(m.startswith("package://example-robot-data/") for m in meshes)  # no path of this machine
    assert str(example_robot_data_share()) not in text
    for m in meshes:
        assert resolve_mesh_path(m).is_file(), m
    urdf = yourdfpy.URDF.load(
        str(urdf_path), load_meshes=True, filename_handler=lambda fname: str(resolve_mesh_path(fname))
    )
    assert urdf.validate() and urdf.validate_filenames()
    assert len(urdf.scene.geometry) > len(meshes) // 2
    # Pinocchio loads the same file and its visual meshes with the package folder
    model, _, visual = pin.buildModelsFromUrdf(
        str(urdf_path), package_dirs=[str(example_robot_data_share())], root_joint=pin.JointModelFreeFlyer()
    )
    assert model.nv == build_orbit_robot(ORBIT_PANDA).model.nv
    assert sum(1 for g in visual.geometryObjects if g.meshPath.endswith(".dae")) == 11
    # the file pair loads as a SpaceRobot like any URDF
    robot = spacebot.load_robot(urdf_path)
    assert robot.appendage_joints == tuple(json.loads(companion_path.read_text())["passive_joints"])
    assert robot.total_mass_kg == pytest.approx(build_orbit_robot(ORBIT_PANDA).total_mass_kg, rel=1e-12)


def test_absolute_export(tmp_path: Path) -> None:
    urdf_path, _ = export_orbit(ORBIT_UR5, tmp_path, mesh_paths="absolute")
    meshes = mesh_filenames(urdf_path.read_text())
    assert meshes and all(Path(m).is_absolute() and Path(m).is_file() for m in meshes)
    assert yourdfpy.URDF.load(str(urdf_path), load_meshes=False).validate_filenames()
    with pytest.raises(ParameterError, match="mesh_paths"):
        compose(ORBIT_UR5, "relative")  # type: ignore[arg-type]


def test_committed_files_match_generator(tmp_path: Path) -> None:
    script = load_script("make_orbit_urdf")
    for path, text in script.generated_files().items():
        assert path.exists(), f"{path.name} missing: run python scripts/make_orbit_urdf.py"
        assert script.same_text(path.read_text(), text), f"{path.name} is stale: run python scripts/make_orbit_urdf.py"
        assert "package://example-robot-data/" in text or path.suffix == ".json"
    assert script.main(["--check"]) == 0
    assert script.main(["--out", str(tmp_path)]) == 0 and (tmp_path / "orbit_ur5.urdf").is_file()
    assert not script.same_text("k 1.0 x", "k 1.1 x") and script.same_text("k 1.0 x", "k 1.0000000000001 x")


def test_registry() -> None:
    names = [entry.name for entry in list_robots()]
    assert names == ["paper", "orbit-panda", "orbit-ur5"]
    assert all(entry.description for entry in list_robots())
    assert get_robot("paper").n_arm == 3 and get_robot("paper", "planar").root == "planar"
    panda = get_robot("orbit-panda")  # the committed description, which the generator still writes
    script = load_script("make_orbit_urdf")
    assert panda.arm_joints == PANDA.arm_joints and script.same_text(panda.urdf_text, compose(ORBIT_PANDA).urdf_text)
    composed = build_orbit_robot(ORBIT_PANDA)
    np.testing.assert_allclose(panda.stiffness, composed.stiffness, rtol=1e-12)
    assert panda.total_mass_kg == pytest.approx(composed.total_mass_kg, rel=1e-12)
    assert get_robot("orbit-ur5").arm_joints == UR5.arm_joints
    assert get_robot(str(ROOT / "urdf" / "orbit_ur5.urdf")).n_app == 2  # the controller's model: a joint per panel
    with pytest.raises(ParameterError, match="paper, orbit-panda, orbit-ur5"):
        get_robot("orbit-kuka")
    with pytest.raises(ParameterError, match="free-flyer"):
        get_robot("orbit-panda", "planar")


def test_servicers_carry_their_panels_and_defaults() -> None:
    """The committed companions name each panel and its F/T joint (the root joint); each servicer's experiment (its
    gains, the beam plant of its panels, its drives' velocity loops) is the registry's."""
    from spacebot.model.registry import robot_defaults

    for name, params in (("orbit-panda", ORBIT_PANDA), ("orbit-ur5", ORBIT_UR5)):
        robot, experiment = get_robot(name), robot_defaults(name)
        assert [p.name for p in robot.panels] == ["panel_left", "panel_right"]
        assert robot.ft_joints == tuple(p.joints[0] for p in robot.panels) == ("panel_left_bend1", "panel_right_bend1")
        assert robot.task_rows == params.arm.task_rows and experiment["controller.D_c"] == 150.0
        assert experiment["plant.appendage"] == "beam" and experiment["servo.model"] == "velocity-loop"
        layouts = panel_layouts(robot)
        assert [robot.appendage_joints[i] for i in robot.ft_index] == [p.joints[0] for p in layouts]
    assert get_robot("orbit-panda").task_rows == (0, 1, 2, 3, 4, 5) and get_robot("orbit-ur5").task_rows == (0, 1, 2)
    assert get_robot("paper").panels == () and get_robot("paper").locked().ft_joints == ()


def test_cli_lists_and_exports(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from spacebot.apps.cli import main

    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in ("paper", "orbit-panda", "orbit-ur5"))
    assert main(["robots", "--export", "orbit-ur5", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "orbit_ur5.urdf").is_file() and (tmp_path / "orbit_ur5.spacebot.json").is_file()
    assert main(["robots", "--export", "nope"]) == 2
    assert "orbit-panda" in capsys.readouterr().err


def test_panel_root_wrench_is_the_six_axis_ft_reading(case: tuple[OrbitParams, spacebot.SpaceRobot]) -> None:
    """Root wrench: its moment about the first joint's axis is K φ + D φ̇ (eq. 5's reaction), its force
    the panel's momentum rate m a_com (Pinocchio's subtree centre of mass)."""
    params, robot = case
    layouts = panel_layouts(robot)
    assert [p.name for p in layouts] == ["panel_left", "panel_right"]
    assert sum(len(p.joints) for p in layouts) == robot.n_app
    model, data = robot.model, robot.data
    rng = np.random.default_rng(5)
    first_axis = 3 if params.panel_torsion else 5  # twist about x first, else bend about z
    for _ in range(3):
        q = pin.integrate(model, robot.initial_configuration(), rng.uniform(-0.3, 0.3, model.nv))
        v = rng.uniform(-0.3, 0.3, model.nv)
        tau = np.zeros(model.nv)
        tau[robot.app_v] = -robot.stiffness * q[robot.app_q] - robot.damping * v[robot.app_v]
        tau[robot.arm_v] = rng.uniform(-1, 1, robot.n_arm)
        a = pin.aba(model, data, q, v, tau)
        pin.rnea(model, data, q, v, a)
        wrench = panel_root_wrenches(robot, data, layouts)
        pin.forwardKinematics(model, data, q, v, a)
        pin.updateFramePlacements(model, data)
        pin.centerOfMass(model, data, q, v, a, True)
        for panel, w in zip(layouts, wrench, strict=True):
            j = panel.appendage_index[0]
            assert w[first_axis] == pytest.approx(-tau[robot.app_v][j], rel=1e-9)
            jid = panel.first_joint_id
            momentum_rate = data.mass[jid] * data.oMi[jid].rotation @ data.acom[jid]
            np.testing.assert_allclose(
                -data.oMf[panel.root_frame_id].rotation @ w[:3], momentum_rate, rtol=1e-9, atol=1e-9
            )


def test_panel_tip_deflection(case: tuple[OrbitParams, spacebot.SpaceRobot]) -> None:
    params, robot = case
    layouts = panel_layouts(robot)
    q = robot.initial_configuration()
    phi = np.zeros(robot.n_app)
    bend = [i for i, name in enumerate(robot.appendage_joints) if "_bend" in name]
    phi[bend] = 1e-5
    q[robot.app_q] = phi
    pin.framesForwardKinematics(robot.model, robot.data, q)
    h = params.panel.length_m / params.panel_joints
    arms = params.panel.length_m - h * np.arange(params.panel_joints)  # lever of each joint on the tip
    np.testing.assert_allclose(panel_tip_deflections(robot, robot.data, layouts), 1e-5 * arms.sum(), rtol=1e-4)
