"""The trial's log buffers: preallocated arrays, one row per control instant, that both engines fill.

The engines write the state-dependent arrays (:data:`ENGINE_FIELDS`, the one list of them: the compiled
loop takes them by these names, ``Loop.bind(**arrays)``, and refuses a missing or extra one); the rest of a
:class:`~spacebot.sim.trial.Trial` (time, the joint angles and rates picked out of q and v, the tip
deflection, the desired path) follows from them in :meth:`TrialLog.trial`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from spacebot.model.panels import panel_layouts, panel_tip_deflections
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
    }
)
"""The arrays both engines write, one row per control instant, and each one's width: a number, or the
dimension it equals (nq, nv of the plant; n_arm, n_app joints; n_ft F/T readings). The compiled loop's
twin is ``SPACEBOT_LOG_FIELDS`` in ``spacebot/sim/_loop/spec.hpp``; tests/test_compiled_components.py
holds the two equal."""


def engine_widths(robot: SpaceRobot, n_ft: int) -> dict[str, int]:
    """The width of each of :data:`ENGINE_FIELDS` for ``robot`` with ``n_ft`` F/T readings."""
    dims = {"nq": robot.model.nq, "nv": robot.model.nv, "n_arm": robot.n_arm, "n_app": robot.n_app, "n_ft": n_ft}
    return {name: dims[w] if isinstance(w, str) else w for name, w in ENGINE_FIELDS.items()}


class TrialLog:
    """Preallocated log buffers, one row per control instant.

    The engines write the state-dependent arrays (:data:`ENGINE_FIELDS`); the rest (time, the joint
    angles and rates picked out of q and v, the tip deflection, the desired path) follow from them
    and are filled in :meth:`trial`.
    """

    def __init__(self, n: int, robot: SpaceRobot, dt: float, profile: Profile, n_ft: int | None = None) -> None:
        widths = engine_widths(robot, robot.n_app if n_ft is None else n_ft)
        self.arrays = {k: np.full((n, w), np.nan) for k, w in widths.items()}
        self.n = 0
        self.dt, self.profile = dt, profile
        self.tip_lengths = tip_lengths(robot)
        self.panels = panel_layouts(robot)
        self.chain = robot.n_app > 1 and not self.panels and is_serial_chain(robot)

    def tip_deflection(self, robot: SpaceRobot, q: np.ndarray) -> np.ndarray:
        """l_f sin φ_f per joint (the paper); for a chain appendage (the beam plant), its tip's displacement
        normal to the undeformed strip (:func:`chain_tip_deflection`), one column; per panel, the tip's
        displacement along its normal (3-D)."""
        if not self.panels and not self.chain:
            return self.tip_lengths * np.sin(q[:, robot.app_q])
        model, data = robot.model, robot.model.createData()
        out = np.empty((len(q), len(self.panels) or 1))
        for k, qk in enumerate(q):
            pin.framesForwardKinematics(model, data, qk)
            out[k] = (
                panel_tip_deflections(robot, data, self.panels) if self.panels else chain_tip_deflection(robot, data)
            )
        return out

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
            tip_deflection=self.tip_deflection(robot, q),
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
