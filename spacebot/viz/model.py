"""The robot as the viewer sees it: a Pinocchio model and its URDF visuals, built from URDF text.

The model is built from the URDF text a trial was simulated with (``meta.urdf``), its meshes only from
``package://`` URIs inside the known robot packages (:func:`trusted_visual_urdf`: a log is data from
elsewhere); :func:`check_same_robot` refuses a log from a
different robot than a given URDF. No MeshCat here: this module is plain Pinocchio.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from spacebot.errors import URDFError
from spacebot.model.companion import read_text_file
from spacebot.model.meshes import with_trusted_meshes
from spacebot.model.robot import DEFAULT_URDF, SpaceRobot
from spacebot.sim.config import TrialConfig
from spacebot.sim.trajectory import QuinticProfile
from spacebot.sim.trial import Trial
from spacebot.viz.errors import RobotMismatch, ViewerError


@dataclass(frozen=True)
class ViewModel:
    """What the viewer needs of a robot: Pinocchio model and visuals, and the end-point frame.

    Attributes:
        model: kinematic model (root joint ``root``), built from ``urdf_text``.
        visual_model: the URDF's visual geometry.
        end_point_frame: name of the end-point frame (for the trail).
        root: ``"free-flyer"`` or ``"planar"``.
        urdf_text: the URDF the model was built from.
    """

    model: pin.Model
    visual_model: pin.GeometryModel
    end_point_frame: str
    root: str
    urdf_text: str

    @property
    def end_point_frame_id(self) -> int:
        return int(self.model.getFrameId(self.end_point_frame))

    @property
    def planar(self) -> bool:
        """True if every joint below the root turns (or slides) only about / along world z at the
        neutral configuration: the robot moves in the x-y plane and is viewed from above."""
        data = self.model.createData()
        q = pin.neutral(self.model)
        J = pin.computeJointJacobians(self.model, data, q)
        root_nv = self.model.joints[1].nv if self.model.njoints > 1 else 0
        angular = J[3:, root_nv:]
        linear_z = J[2, root_nv:]
        return bool(np.allclose(angular[:2], 0.0, atol=1e-9) and np.allclose(linear_z, 0.0, atol=1e-9))

    def extent_m(self, q: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners [m] of the box around every frame at ``q`` (default: neutral)."""
        data = self.model.createData()
        q = pin.neutral(self.model) if q is None else q
        pin.framesForwardKinematics(self.model, data, q)
        points = [data.oMf[i].translation for i in range(self.model.nframes)]
        geom_data = self.visual_model.createData()
        pin.updateGeometryPlacements(self.model, data, self.visual_model, geom_data)
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
        for k, geom in enumerate(self.visual_model.geometryObjects):
            half = getattr(geom.geometry, "halfSide", None)  # boxes (the bus, the panels): their corners
            if half is not None:
                M = geom_data.oMg[k]
                points.extend(M.translation + (corners * np.asarray(half)) @ M.rotation.T)
        box = np.array(points)
        return box.min(axis=0), box.max(axis=0)


def _root_joint(root: str) -> pin.JointModel:
    if root == "free-flyer":
        return pin.JointModelFreeFlyer()
    if root == "planar":
        return pin.JointModelPlanar()
    raise ViewerError(f"unknown root {root!r}; choose free-flyer or planar")


def trusted_visual_urdf(urdf_text: str) -> str:
    """``urdf_text`` with its mesh files checked and made absolute, for Pinocchio to load the visuals from.

    The viewer shows URDFs from elsewhere (a trial log carries the one it was simulated with), so it loads
    files only from ``package://`` URIs inside the known robot packages
    (:func:`spacebot.model.meshes.with_trusted_meshes`): example-robot-data's share, for the servicers'
    arms, and spacebot's own descriptions.

    Raises:
        ViewerError: a mesh outside those packages (the message names it), or a text that is not XML.
    """
    try:
        return with_trusted_meshes(urdf_text)
    except URDFError as exc:
        raise ViewerError(f"the robot's meshes are refused: {exc}") from exc


def view_model(urdf_text: str, root: str = "free-flyer", end_point_frame: str = "end_point") -> ViewModel:
    """Build a :class:`ViewModel` from URDF text (no companion file needed; meshes by :func:`trusted_visual_urdf`)."""
    visual_text = trusted_visual_urdf(urdf_text)
    try:
        model = pin.buildModelFromXML(urdf_text, _root_joint(root), "root_joint")
        visual = pin.buildGeomFromUrdfString(model, visual_text, pin.GeometryType.VISUAL, package_dirs=[])
    except (RuntimeError, ValueError) as exc:
        raise ViewerError(f"Pinocchio cannot parse the URDF: {exc}") from exc
    if not model.existFrame(end_point_frame):
        frames = ", ".join(sorted({f.name for f in model.frames}))
        raise ViewerError(f"end-point frame {end_point_frame!r} not in the URDF; frames: {frames}")
    return ViewModel(model, visual, end_point_frame, root, urdf_text)


def view_model_of_robot(robot: SpaceRobot) -> ViewModel:
    """The :class:`ViewModel` of a loaded :class:`spacebot.model.robot.SpaceRobot`."""
    return view_model(robot.urdf_text, robot.root, robot.end_point_frame)


def robot_differences(urdf_a: str, urdf_b: str, root: str = "free-flyer") -> list[str]:
    """What differs between two URDFs as the simulation sees them (empty: the same robot).

    Compared: joint names, types, parents, placements and axes, and every body's mass,
    centre of mass and rotational inertia (to 1e-9). Visuals, materials, names of links and
    formatting are not.
    """
    a = pin.buildModelFromXML(urdf_a, _root_joint(root), "root_joint")
    b = pin.buildModelFromXML(urdf_b, _root_joint(root), "root_joint")
    names_a, names_b = list(a.names), list(b.names)
    if names_a != names_b:
        return [f"joints {names_a[1:]} vs {names_b[1:]}"]
    out = []
    for i in range(1, a.njoints):
        name = names_a[i]
        if a.joints[i].shortname() != b.joints[i].shortname():
            out.append(f"joint {name!r} is {a.joints[i].shortname()} vs {b.joints[i].shortname()}")
        if a.parents[i] != b.parents[i]:
            out.append(f"joint {name!r} has parent {names_a[a.parents[i]]!r} vs {names_b[b.parents[i]]!r}")
        if not a.jointPlacements[i].isApprox(b.jointPlacements[i], 1e-9):
            out.append(
                f"joint {name!r} is placed at {np.round(a.jointPlacements[i].translation, 6).tolist()} vs "
                f"{np.round(b.jointPlacements[i].translation, 6).tolist()} (or rotated differently)"
            )
        ia, ib = a.inertias[i], b.inertias[i]
        if not math.isclose(ia.mass, ib.mass, rel_tol=1e-9, abs_tol=1e-12):
            out.append(f"the body on joint {name!r} weighs {ia.mass:.6g} kg vs {ib.mass:.6g} kg")
        elif not (np.allclose(ia.lever, ib.lever, atol=1e-9) and np.allclose(ia.inertia, ib.inertia, atol=1e-12)):
            out.append(f"the body on joint {name!r} has a different centre of mass or inertia")
    return out


def check_same_robot(trial: Trial, urdf_text: str, *, source: str = "the URDF") -> None:
    """Raise :class:`RobotMismatch` unless ``trial`` was simulated with the robot of ``urdf_text``.

    The log's ``meta.urdf`` (the URDF text it was simulated with) is compared with
    ``urdf_text`` by :func:`robot_differences`; a log without it is compared by joint names and
    the width of ``q``.
    """
    root = trial.meta.root
    if trial.meta.urdf:
        diffs = robot_differences(trial.meta.urdf, urdf_text, root)
        if diffs:
            shown = "; ".join(diffs[:3]) + (f"; and {len(diffs) - 3} more" if len(diffs) > 3 else "")
            raise RobotMismatch(
                f"this log was simulated with a different robot than {source}: {shown} (log vs. URDF). "
                "View it with the robot it was simulated with (leave out --urdf: the log carries its URDF), "
                "or rerun the trial with this URDF"
            )
        return
    model = view_model(urdf_text, root).model
    names = tuple(model.names[1:])
    if tuple(trial.joint_names) != names or trial.q.shape[1] != model.nq:
        raise RobotMismatch(
            f"this log does not fit {source}: the log has joints {list(trial.joint_names)} and q of width "
            f"{trial.q.shape[1]}, the URDF joints {list(names)} and nq = {model.nq}; view the log with the URDF "
            "it was simulated with"
        )


def view_model_of_trial(trial: Trial, urdf: str | Path | None = None) -> ViewModel:
    """The model to show ``trial`` with: from ``meta.urdf``, or from ``urdf`` after checking it.

    Raises:
        RobotMismatch: ``urdf`` is a different robot than the log's; or the log has no URDF and
            ``urdf`` (default: the paper's robot) does not fit its joints.
    """
    end_point, root = trial.meta.end_point_frame, trial.meta.root
    if urdf is not None:
        path = Path(urdf)
        if not path.is_file():
            raise ViewerError(f"URDF file not found: {path}")
        try:
            text = read_text_file(path, "URDF")
        except URDFError as exc:
            raise ViewerError(str(exc)) from None
        check_same_robot(trial, text, source=path.name)
    elif trial.meta.urdf:
        text = trial.meta.urdf
    else:
        text = DEFAULT_URDF.read_text()
        check_same_robot(trial, text, source=f"the default robot ({DEFAULT_URDF.name})")
    vm = view_model(text, root, end_point)
    if trial.q.ndim != 2 or trial.q.shape[1] != vm.model.nq:
        raise RobotMismatch(f"the log's q has shape {trial.q.shape}, the robot needs N × {vm.model.nq}")
    return vm


def end_point_positions(vm: ViewModel, q: np.ndarray) -> np.ndarray:
    """End-point positions in the world for each row of ``q`` (N × nq → N × 3)."""
    data = vm.model.createData()
    fid = vm.end_point_frame_id
    out = np.empty((len(q), 3))
    for k, qk in enumerate(np.asarray(q, dtype=float)):
        pin.framesForwardKinematics(vm.model, data, qk)
        out[k] = data.oMf[fid].translation
    return out


def desired_path(config: TrialConfig, robot: SpaceRobot, n: int = 121) -> np.ndarray:
    """The desired end-point path of a trial (eq. 22-24 integrated from the start point), n × 3.

    The start point is the end point at the trial's initial configuration (the arm's initial
    angles, φ_f = ``config.initial_appendage_rad``), as in :func:`spacebot.sim.run.run_trial`.
    """
    q0 = robot.initial_configuration()
    q0[robot.app_q] = config.initial_appendage_rad
    x0 = end_point_positions(view_model_of_robot(robot), q0[None, :])[0]
    traj = config.trajectory
    profile = QuinticProfile(traj.distance_m, traj.duration_s, traj.direction)
    return np.asarray(profile.position(np.linspace(0.0, traj.duration_s, n), x0))
