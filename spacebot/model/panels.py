"""The solar panels of a loaded robot: where each sits in the model, what an F/T sensor at its root reads,
how far its tip is deflected.

The panels themselves are named in the robot's companion file (:class:`~spacebot.model.companion.PanelSpec`,
``robot.panels``); this module turns them into Pinocchio ids and evaluates them on a ``pin.Data``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from spacebot.model.robot import SpaceRobot


@dataclass(frozen=True)
class PanelLayout:
    """Where one panel sits in a loaded robot.

    Attributes:
        name: the panel's name (``panel_left``, ``panel_right``).
        joints: its passive joints, root to tip; ``first_joint_id`` the Pinocchio id of ``joints[0]``.
        appendage_index: positions of ``joints`` in the robot's φ_f (read-only).
        root_frame_id, tip_frame_id: the bus-fixed root frame (the F/T sensor's) and the tip frame.
        normal_index: the axis (0, 1, 2) of the root frame along the panel's normal.
    """

    name: str
    joints: tuple[str, ...]
    first_joint_id: int
    appendage_index: np.ndarray
    root_frame_id: int
    tip_frame_id: int
    normal_index: int = 1


def panel_layouts(robot: SpaceRobot) -> tuple[PanelLayout, ...]:
    """The panels of ``robot`` (``robot.panels``) as Pinocchio ids; empty for a robot without panels."""
    model, out = robot.model, []
    for panel in robot.panels:
        ordered = tuple(sorted(panel.joints, key=model.getJointId))  # parents come first in Pinocchio
        index = np.array([robot.appendage_joints.index(j) for j in ordered], dtype=np.int64)
        index.setflags(write=False)
        out.append(
            PanelLayout(
                name=panel.name,
                joints=ordered,
                first_joint_id=model.getJointId(ordered[0]),
                appendage_index=index,
                root_frame_id=model.getFrameId(panel.root_frame),
                tip_frame_id=model.getFrameId(panel.tip_frame),
                normal_index=panel.normal_index,
            )
        )
    return tuple(out)


def panel_root_wrenches(robot: SpaceRobot, data: pin.Data, layouts: tuple[PanelLayout, ...]) -> np.ndarray:
    """What a 6-axis F/T sensor at each panel root reads: the wrench the panel exerts on the bus.

    Call after ``pin.rnea(model, data, q, v, a)`` with the plant's acceleration ``a``. Rows are
    [force (3) [N]; moment (3) [N m]] in the panel's root frame (x along the panel, y its normal,
    z across), so the moment about z of a bending-first chain is K φ_1 + D φ̇_1, the sign of
    :mod:`spacebot.sim.sensors` (τ_ft = −τ_f of eq. 5). Returns (n_panels, 6).
    """
    model = robot.model
    out = np.empty((len(layouts), 6))
    for i, panel in enumerate(layouts):
        jid = panel.first_joint_id
        joint_to_root = model.jointPlacements[jid].inverse() * data.liMi[jid]  # the joint's own motion
        out[i] = -joint_to_root.act(data.f[jid]).vector
    return out


def update_panel_frames(robot: SpaceRobot, data: pin.Data, layouts: tuple[PanelLayout, ...]) -> None:
    """Place each panel's root and tip frames in ``data`` (``pin.updateFramePlacement``), after forward kinematics."""
    for panel in layouts:
        pin.updateFramePlacement(robot.model, data, panel.root_frame_id)
        pin.updateFramePlacement(robot.model, data, panel.tip_frame_id)


def panel_tip_deflections(robot: SpaceRobot, data: pin.Data, layouts: tuple[PanelLayout, ...]) -> np.ndarray:
    """Each panel tip's displacement along the panel normal, in its root frame [m]; after frame kinematics
    (:func:`update_panel_frames`)."""
    out = np.empty(len(layouts))
    for i, panel in enumerate(layouts):
        relative = data.oMf[panel.root_frame_id].inverse() * data.oMf[panel.tip_frame_id]
        out[i] = relative.translation[panel.normal_index]
    return out


__all__ = ["PanelLayout", "panel_layouts", "panel_root_wrenches", "panel_tip_deflections", "update_panel_frames"]
