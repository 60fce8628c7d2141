"""The robot object: URDF → Pinocchio model and data, index sets by joint name, the end-point frame."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin

from spacebot.errors import FrameNotFound, JointNotFound, ParameterError, StateError, URDFError
from spacebot.model.urdf import COMPANION_SUFFIX

Root = Literal["free-flyer", "planar"]
ROOTS: tuple[str, ...] = ("free-flyer", "planar")


def _default_urdf() -> Path:
    """urdf/ of the source tree (editable installs), else the copy installed inside the package."""
    package = Path(__file__).resolve().parents[1]
    source_tree = package.parent / "urdf" / "paper_robot.urdf"
    if source_tree.is_file():
        return source_tree
    return package / "_urdf" / "paper_robot.urdf"


DEFAULT_URDF = _default_urdf()


def _companion_path(urdf_path: Path) -> Path:
    return urdf_path.with_name(urdf_path.name.removesuffix(".urdf") + COMPANION_SUFFIX)


def index_slice(idx: np.ndarray) -> np.ndarray | slice:
    """An index array as a slice when it is a contiguous ascending run (indexing then makes a view, not a copy)."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


def _root_joint(root: str) -> pin.JointModel:
    if root == "free-flyer":
        return pin.JointModelFreeFlyer()
    if root == "planar":
        return pin.JointModelPlanar()
    raise ParameterError(f"unknown root {root!r}; choose one of {', '.join(ROOTS)}")


class SpaceRobot:
    """A free-floating robot: base, rigid manipulator, virtual-joint appendage (Fig. 3).

    Owns the Pinocchio ``model`` and ``data`` (gravity zero: micro-gravity). Joint roles come from
    the companion file next to the URDF, and every index set from joint *names*: Pinocchio orders
    joints by tree traversal, so the appendage may come before the arm.

    Attributes:
        model, data: Pinocchio model (root joint ``root_joint``) and its data.
        urdf_path, urdf_text: the URDF file loaded and its text.
        root: ``"free-flyer"`` (6 base DoF) or ``"planar"`` (3 base DoF: x, y, yaw; the air bed).
        arm_joints, appendage_joints: joint names, in the order used everywhere (φ_m, φ_f).
        end_point_frame: name of the end-point frame; ``end_point_frame_id`` its Pinocchio id.
        stiffness, damping: K_f [N m/rad] and D_f [N m s/rad] over the appendage joints (eq. 5).
        base_v: slice of v for the base; arm_q/arm_v, app_q/app_v: integer index arrays.
        joint_v: arm then appendage indices into v (the ordering of φ = [φ_m; φ_f]).
        appendage_tip_frames: frames at the appendage tips (for the tip deflection).
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        root: str,
        arm_joints: Sequence[str],
        appendage_joints: Sequence[str],
        end_point_frame: str,
        stiffness: np.ndarray,
        damping: np.ndarray,
        initial_arm_angles_rad: np.ndarray,
        appendage_tip_frames: Sequence[str] = (),
        urdf_path: Path | None = None,
        urdf_text: str = "",
    ) -> None:
        self.model = model
        self.model.gravity.setZero()
        self.data: pin.Data = self.model.createData()
        self.root, self.urdf_path, self.urdf_text = root, urdf_path, urdf_text
        source = urdf_path.name if urdf_path is not None else "the model"
        self._source = source
        arm_joints, appendage_joints = tuple(arm_joints), tuple(appendage_joints)
        self._check_joints(arm_joints + appendage_joints)
        stiffness, damping = np.asarray(stiffness, dtype=float), np.asarray(damping, dtype=float)
        if stiffness.shape != (len(appendage_joints),) or damping.shape != stiffness.shape:
            raise ParameterError(f"need one stiffness and one damping per appendage joint {appendage_joints}")
        if np.any(stiffness <= 0.0) or not np.all(np.isfinite(stiffness)):
            values = dict(zip(appendage_joints, stiffness.tolist(), strict=True))
            raise ParameterError(f"passive-joint stiffness must be positive, got {values} for {source}")
        if np.any(damping < 0.0) or not np.all(np.isfinite(damping)):
            values = dict(zip(appendage_joints, damping.tolist(), strict=True))
            raise ParameterError(f"passive-joint damping must be >= 0, got {values} for {source}")
        if not self.model.existFrame(end_point_frame):
            names = sorted({f.name for f in self.model.frames})
            raise FrameNotFound(f"end-point frame {end_point_frame!r} not in {source}; frames: {', '.join(names)}")
        if len(initial_arm_angles_rad) != len(arm_joints):
            raise URDFError(f"need {len(arm_joints)} initial arm angles, got {len(initial_arm_angles_rad)}")
        self.arm_joints, self.appendage_joints = arm_joints, appendage_joints
        self.end_point_frame = end_point_frame
        self.end_point_frame_id: int = self.model.getFrameId(end_point_frame)
        for name in appendage_tip_frames:
            if not self.model.existFrame(name):
                raise FrameNotFound(f"appendage tip frame {name!r} not in {source}")
        self.appendage_tip_frames = tuple(appendage_tip_frames)
        self.appendage_tip_frame_ids = [self.model.getFrameId(name) for name in appendage_tip_frames]
        self.stiffness, self.damping = stiffness, damping
        self.initial_arm_angles_rad = np.asarray(initial_arm_angles_rad, dtype=float)
        jid = {name: self.model.getJointId(name) for name in arm_joints + appendage_joints}
        self.arm_joint_ids = [jid[j] for j in arm_joints]
        self.appendage_joint_ids = [jid[j] for j in appendage_joints]
        # int64 on every platform: the loop's numba kernels are compiled (and cached) for it
        self.arm_q = np.array([self.model.joints[i].idx_q for i in self.arm_joint_ids], dtype=np.int64)
        self.arm_v = np.array([self.model.joints[i].idx_v for i in self.arm_joint_ids], dtype=np.int64)
        self.app_q = np.array([self.model.joints[i].idx_q for i in self.appendage_joint_ids], dtype=np.int64)
        self.app_v = np.array([self.model.joints[i].idx_v for i in self.appendage_joint_ids], dtype=np.int64)
        self.n_base: int = self.model.joints[1].nv
        self.base_v = slice(0, self.n_base)
        self.joint_v = np.concatenate([self.arm_v, self.app_v])
        self.n_arm, self.n_app = len(arm_joints), len(appendage_joints)

    @classmethod
    def from_urdf(cls, urdf_path: str | Path, root: Root = "free-flyer") -> SpaceRobot:
        """Parse a URDF and the companion file next to it (joint roles, K_f, D_f)."""
        urdf_path = Path(urdf_path)
        if not urdf_path.is_file():
            raise URDFError(
                f"URDF file not found: {urdf_path}; pass an existing path, or urdf=None for the paper's robot"
            )
        companion = _companion_path(urdf_path)
        if not companion.is_file():
            raise URDFError(
                f"companion file {companion.name} not found next to {urdf_path.name}; it names the arm joints, "
                "the end-point frame and the passive joints' stiffness/damping (see scripts/make_urdf.py)"
            )
        try:
            roles = json.loads(companion.read_text())
            arm_joints = tuple(roles["arm_joints"])
            passive = roles["passive_joints"]
            app_joints = tuple(passive)
            kwargs = dict(
                arm_joints=arm_joints,
                appendage_joints=app_joints,
                end_point_frame=str(roles["end_point_frame"]),
                appendage_tip_frames=tuple(roles.get("appendage_tip_frames", ())),
                stiffness=np.array([float(passive[j]["stiffness_nm_per_rad"]) for j in app_joints]),
                damping=np.array([float(passive[j]["damping_nms_per_rad"]) for j in app_joints]),
                initial_arm_angles_rad=np.radians(
                    [float(a) for a in roles.get("initial_arm_angles_deg", [0.0] * len(arm_joints))]
                ),
            )
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
            raise URDFError(f"malformed companion file {companion}: {exc!r}") from exc
        urdf_text = urdf_path.read_text()
        root_joint = _root_joint(root)
        try:
            model = pin.buildModelFromXML(urdf_text, root_joint, "root_joint")
        except (RuntimeError, ValueError) as exc:
            raise URDFError(f"Pinocchio cannot parse {urdf_path}: {exc}") from exc
        return cls(model, root=root, urdf_path=urdf_path, urdf_text=urdf_text, **kwargs)  # type: ignore[arg-type]

    def _check_joints(self, names: Sequence[str]) -> None:
        have = [n for n in self.model.names[1:] if n != "root_joint"]
        for name in names:
            if not self.model.existJointName(name):
                raise JointNotFound(f"joint {name!r} not in {self._source}; joints: {', '.join(have)}")
            joint = self.model.joints[self.model.getJointId(name)]
            if joint.nq != 1 or joint.nv != 1 or not joint.shortname().startswith("JointModelR"):
                raise URDFError(
                    f"joint {name!r} is {joint.shortname()}; spacebot needs single-DoF revolute joints "
                    "(URDF type 'revolute', not 'continuous' or 'prismatic')"
                )

    @property
    def total_mass_kg(self) -> float:
        """Mass of the whole robot."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    def initial_configuration(self) -> np.ndarray:
        """The full q of the experiment: base at the origin, φ_m = [90, -45, -45] deg, φ_f = 0."""
        q = pin.neutral(self.model)
        q[self.arm_q] = self.initial_arm_angles_rad
        return q

    def check_state(self, q: np.ndarray, v: np.ndarray | None = None) -> None:
        """Raise :class:`StateError` unless q (and v) have the model's sizes and are finite."""
        for name, vec, size in (("q", q, self.model.nq), ("v", v, self.model.nv)):
            if vec is None:
                continue
            vec = np.asarray(vec)
            if vec.shape != (size,):
                raise StateError(f"{name} must have shape ({size},) for this {self.root} robot, got {vec.shape}")
            if not np.all(np.isfinite(vec)):
                bad = np.flatnonzero(~np.isfinite(vec)).tolist()
                raise StateError(f"{name} has non-finite entries at indices {bad}")

    def arm_angles(self, q: np.ndarray) -> np.ndarray:
        """φ_m from a full configuration."""
        return np.asarray(q)[self.arm_q]

    def appendage_angles(self, q: np.ndarray) -> np.ndarray:
        """φ_f from a full configuration."""
        return np.asarray(q)[self.app_q]

    def base_yaw(self, q: np.ndarray) -> float:
        """Base attitude about z (rad), for either root."""
        if self.root == "planar":
            return math.atan2(q[3], q[2])
        return float(pin.rpy.matrixToRpy(pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix())[2])

    def locked_model(self, q_ref: np.ndarray | None = None) -> pin.Model:
        """The appendage-locked (fully rigid) model of experiment (i), via ``pin.buildReducedModel``."""
        q_ref = self.initial_configuration() if q_ref is None else q_ref
        reduced = pin.buildReducedModel(self.model, list(self.appendage_joint_ids), q_ref)
        reduced.gravity.setZero()
        return reduced

    def locked(self, q_ref: np.ndarray | None = None) -> SpaceRobot:
        """The appendage-locked robot (appendage rigid at its ``q_ref`` angle, φ_f = 0 by default)."""
        return SpaceRobot(
            self.locked_model(q_ref),
            root=self.root,
            arm_joints=self.arm_joints,
            appendage_joints=(),
            end_point_frame=self.end_point_frame,
            appendage_tip_frames=self.appendage_tip_frames,
            stiffness=np.zeros(0),
            damping=np.zeros(0),
            initial_arm_angles_rad=self.initial_arm_angles_rad,
            urdf_path=self.urdf_path,
            urdf_text=self.urdf_text,
        )

    def perturbed(
        self, *, stiffness: float = 0.0, appendage_mass: float = 0.0, base_inertia: float = 0.0
    ) -> SpaceRobot:
        """A copy whose parameters are off by relative errors: the model a controller believes.

        ``stiffness`` scales K_f (and D_f stays), ``appendage_mass`` scales the appendage links'
        spatial inertias (mass, first and second moments), ``base_inertia`` the base body's.
        """
        for name, value in (
            ("stiffness", stiffness),
            ("appendage_mass", appendage_mass),
            ("base_inertia", base_inertia),
        ):
            if not value > -1.0:
                raise ParameterError(f"model error {name} = {value} must be > -1 (a relative error)")
        model = pin.Model(self.model)
        scaled = [(jid, 1.0 + appendage_mass) for jid in self.appendage_joint_ids] + [(1, 1.0 + base_inertia)]
        for jid, factor in scaled:
            inertia = model.inertias[jid]
            model.inertias[jid] = pin.Inertia(factor * inertia.mass, inertia.lever, factor * inertia.inertia)
        return SpaceRobot(
            model,
            root=self.root,
            arm_joints=self.arm_joints,
            appendage_joints=self.appendage_joints,
            end_point_frame=self.end_point_frame,
            appendage_tip_frames=self.appendage_tip_frames,
            stiffness=self.stiffness * (1.0 + stiffness),
            damping=self.damping,
            initial_arm_angles_rad=self.initial_arm_angles_rad,
            urdf_path=self.urdf_path,
            urdf_text=self.urdf_text,
        )

    def __repr__(self) -> str:
        return (
            f"SpaceRobot({self._source!r}, root={self.root!r}, arm={list(self.arm_joints)}, "
            f"appendage={list(self.appendage_joints)}, nq={self.model.nq}, nv={self.model.nv})"
        )


def load_robot(urdf: str | Path | None = None, root: Root = "free-flyer") -> SpaceRobot:
    """Load a :class:`SpaceRobot`; ``urdf=None`` loads the paper's robot from ``urdf/``."""
    return SpaceRobot.from_urdf(DEFAULT_URDF if urdf is None else Path(urdf), root=root)
