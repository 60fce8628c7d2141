"""The trial's log buffers: preallocated arrays, one row per control instant, that both engines fill.

The engines write the state-dependent arrays (:data:`ENGINE_FIELDS`, the one list of them: the compiled
loop takes them by these names, ``Loop.bind(**arrays)``, and refuses a missing or extra one), the tip
deflection among them, from the kinematics each step already has (:class:`TipGeometry`); the rest of a
:class:`~spacebot.sim.trial.Trial` (time, the joint angles and rates picked out of q and v, the desired path)
follows from them in :meth:`TrialLog.trial`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

import numpy as np
import pinocchio as pin

from spacebot.model.panels import PanelLayout, panel_layouts, panel_tip_deflections, update_panel_frames
from spacebot.model.robot import SpaceRobot
from spacebot.sim.meta import TrialMeta
from spacebot.sim.trajectory import Profile
from spacebot.sim.trial import Trial

ENGINE_FIELDS: Mapping[str, str | int] = MappingProxyType(
    {
        "q": "nq",
        "v": "nv",
        "x_e": 3,
        "xdot_e": 3,
        "phi_f_est": "n_app",
        "phidot_f_est": "n_app",
        "tau_ft": "n_ft",
        "base_attitude": 3,
        "qdot_m_cmd": "n_arm",
        "tau_m": "n_arm",
        "momentum": 6,
        "tip_deflection": "n_tip",
    }
)
"""The arrays both engines write, one row per control instant, and each one's width: a number, or the
dimension it equals (nq, nv of the plant; n_arm, n_app joints; n_ft F/T readings; n_tip the columns of the
tip deflection, :attr:`TipGeometry.width`). The compiled loop's
twin is ``SPACEBOT_LOG_FIELDS`` in ``spacebot/sim/_loop/spec.hpp``; tests/sim/test_compiled_components.py
holds the two equal."""


TipKind = Literal["joint_sine", "chain", "panels"]
"""What a robot's tip deflection is: l_f sin φ_f per appendage joint (the paper's), a chain appendage's tip
displacement normal to the undeformed strip, or each panel tip's displacement along the panel normal."""


@dataclass(frozen=True)
class TipGeometry:
    """What the logged tip deflection of a robot is and what it is read from; both engines log it at every step.

    Attributes:
        kind: the deflection logged (:data:`TipKind`): ``panels`` for a robot with solar panels, ``chain``
            for an appendage of several joints in series ending at its last tip frame, else ``joint_sine``.
        lengths_m: l_f of each appendage joint [m] (:func:`tip_lengths`; read-only), for ``joint_sine``.
        panels: the panels' layouts, for ``panels``.
        chain_root: the Pinocchio id of the chain's root joint, for ``chain`` (else -1).
        chain_tip_frame: the id of the chain's tip frame, for ``chain`` (else -1).
    """

    kind: TipKind
    lengths_m: np.ndarray
    panels: tuple[PanelLayout, ...] = ()
    chain_root: int = -1
    chain_tip_frame: int = -1

    @classmethod
    def of(cls, robot: SpaceRobot) -> TipGeometry:
        lengths = tip_lengths(robot)
        lengths.setflags(write=False)
        panels = panel_layouts(robot)
        if panels:
            return cls("panels", lengths, panels)
        if robot.n_app > 1 and is_serial_chain(robot):
            root, tip = robot.appendage_joint_ids[0], robot.appendage_tip_frame_ids[-1]
            return cls("chain", lengths, chain_root=int(root), chain_tip_frame=int(tip))
        return cls("joint_sine", lengths)

    @property
    def width(self) -> int:
        """The columns of the logged deflection: one per panel, one for a chain, one per appendage joint."""
        return len(self.panels) if self.kind == "panels" else 1 if self.kind == "chain" else len(self.lengths_m)

    def row(self, robot: SpaceRobot, data: pin.Data, q: np.ndarray) -> np.ndarray:
        """The tip deflection at ``q`` [m]; ``data`` holds the joint placements of q (after forward kinematics),
        and the frames it reads are placed here."""
        if self.kind == "joint_sine":
            return self.lengths_m * np.sin(q[robot.app_q])  # l_f sin φ_f
        if self.kind == "chain":
            pin.updateFramePlacement(robot.model, data, self.chain_tip_frame)
            return np.array([chain_tip_deflection(robot, data)])
        update_panel_frames(robot, data, self.panels)
        return panel_tip_deflections(robot, data, self.panels)


def engine_widths(robot: SpaceRobot, n_ft: int) -> dict[str, int]:
    """The width of each of :data:`ENGINE_FIELDS` for ``robot`` with ``n_ft`` F/T readings."""
    dims = {"nq": robot.model.nq, "nv": robot.model.nv, "n_arm": robot.n_arm, "n_app": robot.n_app, "n_ft": n_ft}
    dims["n_tip"] = TipGeometry.of(robot).width
    return {name: dims[w] if isinstance(w, str) else w for name, w in ENGINE_FIELDS.items()}


class TrialLog:
    """Preallocated log buffers, one row per control instant.

    The engines write the state-dependent arrays (:data:`ENGINE_FIELDS`, the tip deflection of :attr:`tip`
    among them); the rest (time, the joint angles and rates picked out of q and v, the desired path)
    follow from them and are filled in :meth:`trial`.
    """

    def __init__(self, n: int, robot: SpaceRobot, dt: float, profile: Profile, n_ft: int | None = None) -> None:
        widths = engine_widths(robot, robot.n_app if n_ft is None else n_ft)
        self.arrays = {k: np.full((n, w), np.nan) for k, w in widths.items()}
        self.n = 0
        self.dt, self.profile = dt, profile
        self.tip = TipGeometry.of(robot)

    def trial(self, robot: SpaceRobot, meta: TrialMeta) -> Trial:
        arrays = {k: a[: self.n].copy() for k, a in self.arrays.items()}
        q, v = arrays["q"], arrays["v"]
        t = np.arange(self.n) * self.dt
        x0 = arrays["x_e"][0] if self.n else np.zeros(3)
        arrays.update(
            t=t,
            phi_m=q[:, robot.arm_q],
            phidot_m=v[:, robot.arm_v],
            phi_f=q[:, robot.app_q],
            phidot_f=v[:, robot.app_v],
            x_e_des=self.profile.position(t, x0).reshape(self.n, 3),
            xdot_e_des=self.profile.velocity(t).reshape(self.n, 3),
        )
        names = tuple(robot.model.names[1:])
        return Trial(**arrays, joint_names=names, meta=meta)


def tip_lengths(robot: SpaceRobot) -> np.ndarray:
    """Distance from each appendage joint to its tip frame (l_f), for the deflection l_f sin φ_f."""
    lengths = []
    for jid, fid in zip(robot.appendage_joint_ids, robot.appendage_tip_frame_ids, strict=False):
        frame = robot.model.frames[fid]
        placement = frame.placement if frame.parentJoint == jid else pin.SE3.Identity()
        lengths.append(float(np.linalg.norm(placement.translation)))
    if len(lengths) < robot.n_app:
        lengths += [math.nan] * (robot.n_app - len(lengths))
    return np.array(lengths)


def is_serial_chain(robot: SpaceRobot) -> bool:
    """The appendage joints are one chain, root to tip (each joint's parent the one before), ending at
    the last of ``appendage_tip_frames``."""
    ids = robot.appendage_joint_ids
    serial = all(robot.model.parents[b] == a for a, b in itertools.pairwise(ids))
    tips = robot.appendage_tip_frame_ids
    return serial and len(tips) > 0 and robot.model.frames[tips[-1]].parentJoint == ids[-1]


def chain_tip_deflection(robot: SpaceRobot, data: pin.Data) -> float:
    """The chain's tip displacement normal to the undeformed strip [m], from ``data``'s frame placements.

    The undeformed strip's frame is the root joint's at zero angle (its parent's placement times the
    joint placement): x along the strip, z the joints' axis, so the normal is its y. One joint: l_f sin φ_f.
    """
    root = robot.appendage_joint_ids[0]
    model = robot.model
    undeformed = data.oMi[model.parents[root]] * model.jointPlacements[root]
    tip = data.oMf[robot.appendage_tip_frame_ids[-1]].translation
    return float(undeformed.rotation[:, 1] @ (tip - undeformed.translation))
