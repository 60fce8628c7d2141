"""The robot object: URDF → Pinocchio model and data, index sets by joint name, the end-point frame."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from spacebot.errors import FrameNotFound, JointNotFound, ParameterError, StateError, URDFError
from spacebot.model.companion import PAPER_TASK_ROWS, ROOTS, ArmDrive, Companion, PanelSpec, read_text_file
from spacebot.model.urdf_values import check_moving_bodies, check_urdf_values

Root = Literal["free-flyer", "planar"]


def _urdf_dir() -> Path:
    """urdf/ of the source tree (editable installs), else the copy installed inside the package."""
    package = Path(__file__).resolve().parents[1]
    source_tree = package.parent / "urdf"
    if (source_tree / "paper_robot.urdf").is_file():
        return source_tree
    return package / "_urdf"


URDF_DIR = _urdf_dir()
"""The folder of the committed robot descriptions (URDF + companion)."""

DEFAULT_URDF = URDF_DIR / "paper_robot.urdf"


def _read_only(values: Any, dtype: type) -> np.ndarray:
    """A fresh array of ``values`` that no one can write to (the robot's arrays are shared)."""
    out: np.ndarray = np.array(values, dtype=dtype)
    out.setflags(write=False)
    return out


def index_slice(idx: np.ndarray) -> np.ndarray | slice:
    """An index array as a slice when it is a contiguous ascending run (indexing then makes a view, not a copy)."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


def _passive_matrix(what: str, values: np.ndarray, joints: tuple[str, ...], source: str, definite: bool) -> np.ndarray:
    """Eq. (5)'s K or D over the appendage joints as a read-only n × n matrix, from one value per joint (a
    diagonal) or a full matrix; refused unless finite, symmetric and positive (semi-)definite, naming the joints."""
    values = np.asarray(values, dtype=float)
    n = len(joints)
    if values.shape == (n,):
        matrix = np.diag(values)
    elif values.shape == (n, n):
        matrix = values
    else:
        raise ParameterError(
            f"need one {what} per appendage joint {joints} (or an {n} × {n} matrix), got {values.shape}"
        )
    if not np.all(np.isfinite(matrix)) or not np.array_equal(matrix, matrix.T):
        raise ParameterError(f"passive-joint {what} must be finite and symmetric, got {matrix.tolist()} for {source}")
    if n:
        diagonal = np.diag(matrix)
        lowest = float(np.linalg.eigvalsh(matrix).min())
        bound = 1e-12 * float(np.abs(matrix).max(initial=0.0))
        if definite and (np.any(diagonal <= 0.0) or lowest <= 0.0):
            values_by_joint = dict(zip(joints, diagonal.tolist(), strict=True))
            raise ParameterError(f"passive-joint stiffness must be positive, got {values_by_joint} for {source}")
        if not definite and (np.any(diagonal < 0.0) or lowest < -bound):
            values_by_joint = dict(zip(joints, diagonal.tolist(), strict=True))
            raise ParameterError(f"passive-joint damping must be >= 0, got {values_by_joint} for {source}")
    return _read_only(matrix, float)


def _diagonal_of(what: str, matrix: np.ndarray, robot: SpaceRobot) -> np.ndarray:
    off = matrix - np.diag(np.diag(matrix))
    if np.any(off != 0.0):
        raise StateError(f"{robot._source}'s appendage {what} couples its joints (a full matrix); read {what}_matrix")
    return _read_only(np.diag(matrix), float)


def _root_joint(root: str) -> pin.JointModel:
    if root == "free-flyer":
        return pin.JointModelFreeFlyer()
    if root == "planar":
        return pin.JointModelPlanar()
    raise ParameterError(f"unknown root {root!r}; choose one of {', '.join(ROOTS)}")


class SpaceRobot:
    """A free-floating robot: base, rigid manipulator, virtual-joint appendage (Fig. 3).

    Owns the Pinocchio ``model`` and ``data`` (gravity zero: micro-gravity). Joint roles come from
    the companion file next to the URDF (:class:`~spacebot.model.companion.Companion`), and every index
    set from joint *names*: Pinocchio orders joints by tree traversal, so the appendage may come before
    the arm. The arrays below are read-only: controllers, estimators and plants share them.

    Attributes:
        model, data: Pinocchio model (root joint ``root_joint``) and its data.
        urdf_path, urdf_text: the URDF file loaded and its text.
        root: ``"free-flyer"`` (6 base DoF) or ``"planar"`` (3 base DoF: x, y, yaw; the air bed).
        arm_joints, appendage_joints: joint names, in the order used everywhere (φ_m, φ_f).
        end_point_frame: name of the end-point frame; ``end_point_frame_id`` its Pinocchio id.
        stiffness_matrix, damping_matrix: K [N m/rad] and D [N m s/rad] of eq. (5) over the appendage joints,
            τ_f = −K φ_f − D φ̇_f (diagonal where each joint has its own spring and damper; full where the
            springs couple the joints, the beam plant's chain).
        stiffness, damping: the per-joint K_f and D_f (their diagonals), for appendages whose matrices are
            diagonal; a :class:`~spacebot.errors.StateError` for a coupled chain (read the matrices).
        base_v: slice of v for the base; arm_q/arm_v, app_q/app_v: integer index arrays.
        joint_v: arm then appendage indices into v (the ordering of φ = [φ_m; φ_f]).
        appendage_tip_frames: frames at the appendage tips (for the tip deflection).
        task_rows: the end-point rows the loop controls (0-2 position, 3-5 orientation).
        ft_joints: the appendage joints whose torque the F/T sensors read; ``ft_index`` their
            positions in φ_f.
        panels: the solar panels (:class:`~spacebot.model.companion.PanelSpec`), empty for the paper's robot.
        arm_drives: each arm joint's drive (:class:`~spacebot.model.companion.ArmDrive`), in ``arm_joints`` order;
            empty where the companion names none (the velocity-loop servo then takes the config's motor).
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
        task_rows: Sequence[int] = PAPER_TASK_ROWS,
        ft_joints: Sequence[str] = (),
        panels: Sequence[PanelSpec] = (),
        arm_drives: Sequence[ArmDrive] = (),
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
        stiffness_matrix = _passive_matrix("stiffness", stiffness, appendage_joints, source, definite=True)
        damping_matrix = _passive_matrix("damping", damping, appendage_joints, source, definite=False)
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
        self.appendage_tip_frame_ids = tuple(self.model.getFrameId(name) for name in appendage_tip_frames)
        self.stiffness_matrix, self.damping_matrix = stiffness_matrix, damping_matrix
        self.initial_arm_angles_rad = _read_only(initial_arm_angles_rad, float)
        jid = {name: self.model.getJointId(name) for name in arm_joints + appendage_joints}
        self.arm_joint_ids = tuple(jid[j] for j in arm_joints)
        self.appendage_joint_ids = tuple(jid[j] for j in appendage_joints)
        self.arm_q = _read_only([self.model.joints[i].idx_q for i in self.arm_joint_ids], np.int64)
        self.arm_v = _read_only([self.model.joints[i].idx_v for i in self.arm_joint_ids], np.int64)
        self.app_q = _read_only([self.model.joints[i].idx_q for i in self.appendage_joint_ids], np.int64)
        self.app_v = _read_only([self.model.joints[i].idx_v for i in self.appendage_joint_ids], np.int64)
        self.n_base: int = self.model.joints[1].nv
        self.base_v = slice(0, self.n_base)
        self.joint_v = _read_only(np.concatenate([self.arm_v, self.app_v]), np.int64)
        self.n_arm, self.n_app = len(arm_joints), len(appendage_joints)
        self.task_rows: tuple[int, ...] = tuple(int(r) for r in task_rows)
        self.panels: tuple[PanelSpec, ...] = tuple(panels)
        for panel in self.panels:
            for frame in (panel.root_frame, panel.tip_frame):
                if not self.model.existFrame(frame):
                    raise FrameNotFound(f"panel {panel.name!r}: frame {frame!r} not in {source}")
            stray = [j for j in panel.joints if j not in appendage_joints]
            if stray:
                raise JointNotFound(f"panel {panel.name!r}: joints {stray} are not appendage joints of {source}")
        stray = [j for j in ft_joints if j not in appendage_joints]
        if stray:
            raise JointNotFound(f"F/T joints {stray} are not appendage joints of {source}")
        self.ft_joints: tuple[str, ...] = tuple(ft_joints) or appendage_joints
        self.ft_index = _read_only([appendage_joints.index(j) for j in self.ft_joints], np.int64)
        self.arm_drives: tuple[ArmDrive, ...] = tuple(arm_drives)
        if self.arm_drives and len(self.arm_drives) != self.n_arm:
            raise ParameterError(f"need one arm drive per arm joint {arm_joints}, got {len(self.arm_drives)}")

    @classmethod
    def from_description(
        cls, urdf_text: str, companion: Companion, root: str = "free-flyer", *, urdf_path: Path | None = None
    ) -> SpaceRobot:
        """The robot of a URDF text and its companion: the one way a :class:`SpaceRobot` is built from files."""
        if root not in companion.roots:
            raise ParameterError(
                f"{urdf_path.name if urdf_path else 'this robot'} has no {root!r} root; "
                f"choose one of {', '.join(companion.roots)}"
            )
        source = str(urdf_path) if urdf_path is not None else "the URDF"
        check_urdf_values(urdf_text, source)
        try:
            model = pin.buildModelFromXML(urdf_text, _root_joint(root), "root_joint")
        except (RuntimeError, ValueError) as exc:
            raise URDFError(f"Pinocchio cannot parse {source}: {exc}") from exc
        check_moving_bodies(model, source)
        passive = companion.passive_joints
        diagonal_k = np.array([p.stiffness_nm_per_rad for p in passive.values()])
        diagonal_d = np.array([p.damping_nms_per_rad for p in passive.values()])
        return cls(
            model,
            root=root,
            arm_joints=companion.arm_joints,
            appendage_joints=companion.appendage_joints,
            end_point_frame=companion.end_point_frame,
            appendage_tip_frames=companion.appendage_tip_frames,
            stiffness=np.array(companion.stiffness_matrix) if companion.stiffness_matrix else diagonal_k,
            damping=np.array(companion.damping_matrix) if companion.damping_matrix else diagonal_d,
            initial_arm_angles_rad=np.radians(np.asarray(companion.initial_arm_angles_deg, dtype=float)),
            task_rows=companion.task_rows,
            ft_joints=companion.ft_joints,
            panels=companion.panels,
            arm_drives=tuple(companion.arm_drives[j] for j in companion.arm_joints) if companion.arm_drives else (),
            urdf_path=urdf_path,
            urdf_text=urdf_text,
        )

    @classmethod
    def from_urdf(cls, urdf_path: str | Path, root: Root | None = None) -> SpaceRobot:
        """Parse a URDF and the companion file next to it; ``root=None`` is the companion's default root."""
        urdf_path = Path(urdf_path)
        if not urdf_path.is_file():
            raise URDFError(
                f"URDF file not found: {urdf_path}; pass an existing path, or urdf=None for the paper's robot"
            )
        companion = Companion.read(urdf_path)
        chosen = root or companion.roots[0]
        return cls.from_description(read_text_file(urdf_path, "URDF"), companion, chosen, urdf_path=urdf_path)

    def _with(self, model: pin.Model, **changes: Any) -> SpaceRobot:
        """A robot like this one on ``model``, with some constructor arguments changed."""
        kwargs: dict[str, Any] = dict(
            root=self.root,
            arm_joints=self.arm_joints,
            appendage_joints=self.appendage_joints,
            end_point_frame=self.end_point_frame,
            appendage_tip_frames=self.appendage_tip_frames,
            stiffness=self.stiffness_matrix,
            damping=self.damping_matrix,
            initial_arm_angles_rad=self.initial_arm_angles_rad,
            task_rows=self.task_rows,
            ft_joints=self.ft_joints,
            panels=self.panels,
            arm_drives=self.arm_drives,
            urdf_path=self.urdf_path,
            urdf_text=self.urdf_text,
        )
        kwargs.update(changes)
        return SpaceRobot(model, **kwargs)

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

    def fixed_base_appendage_inertia(self) -> np.ndarray:
        """M_c, the appendage's inertia about its own joints with the base and the arm held: the appendage
        block of CRBA at the initial configuration (φ_f = 0), symmetric [kg m²]. The base's and the arm's
        pose do not change it (the appendage hangs from the base), only the appendage's own bending does."""
        H = pin.crba(self.model, self.model.createData(), self.initial_configuration())
        M = H[np.ix_(self.app_v, self.app_v)]
        return 0.5 * (M + M.T)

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
        return self._with(
            self.locked_model(q_ref),
            appendage_joints=(),
            stiffness=np.zeros(0),
            damping=np.zeros(0),
            ft_joints=(),
            panels=(),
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
        return self._with(model, stiffness=self.stiffness_matrix * (1.0 + stiffness))

    def with_task_rows(self, task_rows: Sequence[int]) -> SpaceRobot:
        """A copy whose end-point task is the rows ``task_rows`` of the 6-D twist (0-2 position, 3-5 orientation)."""
        return self._with(self.model, task_rows=tuple(int(r) for r in task_rows))

    def with_damping(self, damping: np.ndarray) -> SpaceRobot:
        """A copy whose appendage damping matrix D of eq. (5) is ``damping`` (n_app × n_app, or per joint)."""
        return self._with(self.model, damping=damping)

    @property
    def stiffness(self) -> np.ndarray:
        """K_f of each appendage joint [N m/rad] (the diagonal of :attr:`stiffness_matrix`, which must be diagonal)."""
        return _diagonal_of("stiffness", self.stiffness_matrix, self)

    @property
    def damping(self) -> np.ndarray:
        """D_f of each appendage joint [N m s/rad] (the diagonal of :attr:`damping_matrix`, which must be diagonal)."""
        return _diagonal_of("damping", self.damping_matrix, self)

    def with_arm_armature(self, armature_kg_m2: float | np.ndarray) -> SpaceRobot:
        """A copy whose arm joints carry the rotor inertia ``armature_kg_m2`` (Pinocchio's ``armature``, n² J_rotor
        of a geared motor; one for all or one per arm joint): the plant of a velocity-loop servo. The base rows of
        H do not contain it."""
        model = pin.Model(self.model)
        model.armature[self.arm_v] = armature_kg_m2
        return self._with(model)

    def __repr__(self) -> str:
        return (
            f"SpaceRobot({self._source!r}, root={self.root!r}, arm={list(self.arm_joints)}, "
            f"appendage={list(self.appendage_joints)}, nq={self.model.nq}, nv={self.model.nv})"
        )


def load_robot(urdf: str | Path | None = None, root: Root | None = None) -> SpaceRobot:
    """Load a :class:`SpaceRobot`; ``urdf=None`` loads the paper's robot from ``urdf/``.

    ``root=None`` is the first root the companion file allows (the free flyer for every robot here).
    """
    return SpaceRobot.from_urdf(DEFAULT_URDF if urdf is None else Path(urdf), root=root)
