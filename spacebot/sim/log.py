"""The trial's log buffers: preallocated arrays, one row per control instant, that both engines fill.

The engines write the state-dependent arrays (:data:`ENGINE_FIELDS`); the rest of a
:class:`~spacebot.sim.trial.Trial` (time, the joint angles and rates picked out of q and v, the tip
deflection, the desired path) follows from them in :meth:`TrialLog.trial`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from spacebot.model.panels import panel_layouts, panel_tip_deflections
from spacebot.model.robot import SpaceRobot
from spacebot.sim.trajectory import QuinticProfile
from spacebot.sim.trial import Trial


class TrialLog:
    """Preallocated log buffers, one row per control instant.

    The engines write the state-dependent arrays (``ENGINE_FIELDS``); the rest (time, the joint
    angles and rates picked out of q and v, the tip deflection, the desired path) follow from them
    and are filled in :meth:`trial`.
    """

    ENGINE_FIELDS = (
        "q", "v", "x_e", "xdot_e", "phi_f_est", "phidot_f_est", "tau_ft", "base_attitude", "qdot_m_cmd", "tau_m",
        "momentum",
    )  # fmt: skip

    def __init__(self, n: int, robot: SpaceRobot, dt: float, profile: QuinticProfile, n_ft: int | None = None) -> None:
        nq, nv, nm, nf = robot.model.nq, robot.model.nv, robot.n_arm, robot.n_app
        n_ft = nf if n_ft is None else n_ft
        widths = {
            "q": nq, "v": nv, "x_e": 3, "xdot_e": 3, "phi_f_est": nf, "phidot_f_est": nf, "tau_ft": n_ft,
            "base_attitude": 3, "qdot_m_cmd": nm, "tau_m": nm, "momentum": 6,
        }  # fmt: skip
        self.arrays = {k: np.full((n, w), np.nan) for k, w in widths.items()}
        self.n = 0
        self.dt, self.profile = dt, profile
        self.tip_lengths = tip_lengths(robot)
        self.panels = panel_layouts(robot)

    def tip_deflection(self, robot: SpaceRobot, q: np.ndarray) -> np.ndarray:
        """l_f sin φ_f per joint (the paper); per panel, the tip's displacement along its normal (3-D)."""
        if not self.panels:
            return self.tip_lengths * np.sin(q[:, robot.app_q])
        model, data = robot.model, robot.model.createData()
        out = np.empty((len(q), len(self.panels)))
        for k, qk in enumerate(q):
            pin.framesForwardKinematics(model, data, qk)
            out[k] = panel_tip_deflections(robot, data, self.panels)
        return out

    def trial(self, robot: SpaceRobot, meta: dict[str, Any]) -> Trial:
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
