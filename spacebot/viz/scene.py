"""The scene: each robot drawn from its URDF visuals, the desired path, the end-point trail, the goal, a label;
where the robots go side by side and where the camera looks from.

A robot whose joints all turn about world z (the paper's robot on its air bed) is viewed from above:
screen up is world +x (the direction of the paper's motion), screen right is world −y, robots side by
side in y. Any other robot (the 3-D servicers of :mod:`spacebot.model.orbit`) is viewed obliquely from −y
and above, against a dark sky, with the robots side by side in x and the view framed to the robot's extent.
"""

from __future__ import annotations

import math
import uuid
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

with warnings.catch_warnings():  # meshcat 0.3.2's server module warns with pyzmq >= 17
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as g
    from pinocchio.visualize import MeshcatVisualizer

from spacebot.viz.model import ViewModel

ROBOT_SPACING_M = 0.75
"""Distance in y between robots shown side by side."""
WINDOW_SIZE_PX = (1280, 720)
"""The view is framed for this window shape (it scales with the window)."""

_BACKGROUND_TOP = [0.98, 0.98, 0.98]  # RGB in 0..1 (MeshCat's viewer scales by 255)
_BACKGROUND_BOTTOM = [0.84, 0.855, 0.885]
_CAMERA_FOV_DEG = 35.0  # narrower than MeshCat's 75 degrees: a near-orthographic top view
_CAMERA_TILT = 0.15  # eye offset towards -x, per unit of height: a near top view with +x up
_SKY_TOP = [0.04, 0.05, 0.09]  # the 3-D view's background: a dark sky, so that white arms stand out
_SKY_BOTTOM = [0.16, 0.18, 0.24]
_LABEL_PLATE = 0xA8B0C0  # behind the labels' black text on that sky
_OBLIQUE_CAMERA_FOV_DEG = 40.0
_OBLIQUE_EYE = np.array([0.45, -1.0, 0.55])
"""Direction from the scene's centre to the eye in the 3-D view (world): from −y, above, a little from +x."""
EXTENT_MARGIN_M = 0.3
"""Added on every side of a 3-D robot's frames to frame it (link and panel widths, bending)."""


@dataclass(frozen=True)
class RobotStyle:
    """How one robot of a scene is told apart: its label and line colours (0xRRGGBB)."""

    label: str
    trail_colour: int = 0xC2185B
    path_colour: int = 0x2E7D32
    goal_colour: int = 0x2E7D32


STYLES: dict[str, RobotStyle] = {
    "rigid": RobotStyle("(i) rigid", trail_colour=0x595959),
    "simultaneous": RobotStyle("(ii) simultaneous", trail_colour=0x1F77B4),
    "suppression": RobotStyle("suppression only", trail_colour=0x8E24AA),
}
"""Default style per controller kind (the colours of :mod:`spacebot.analysis.plots`)."""


def style_for(kind: str) -> RobotStyle:
    """The style of a controller kind (a plain label for unknown kinds)."""
    return STYLES.get(kind, RobotStyle(kind))


def _translation(p: Sequence[float] | np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


class _Plane:
    """A flat rectangle in the local x-y plane, facing +z (three.js ``PlaneGeometry``)."""

    field = "geometries"

    def __init__(self, width: float, height: float) -> None:
        self.uuid = str(uuid.uuid1())
        self.width, self.height = width, height

    def intrinsic_transform(self) -> np.ndarray:
        return np.eye(4)

    def lower_in_object(self, object_data: dict[str, Any]) -> str:
        object_data.setdefault(self.field, []).append(
            {"uuid": self.uuid, "type": "PlaneGeometry", "width": self.width, "height": self.height}
        )
        return self.uuid


class _TextTexture:
    """MeshCat's ``_text`` texture: the browser draws ``text`` on a 256 × 256 canvas."""

    field = "textures"

    def __init__(self, text: str, font_size: int = 40, font_face: str = "sans-serif") -> None:
        self.uuid = str(uuid.uuid1())
        self.text, self.font_size, self.font_face = text, font_size, font_face

    def lower_in_object(self, object_data: dict[str, Any]) -> str:
        object_data.setdefault(self.field, []).append(
            {"uuid": self.uuid, "type": "_text", "text": self.text, "font_size": self.font_size,
             "font_face": self.font_face}
        )  # fmt: skip
        return self.uuid


def line(points: np.ndarray, colour: int) -> Any:
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    if len(pts) == 1:
        pts = np.vstack([pts, pts])
    return g.Line(g.PointsGeometry(pts.T), g.LineBasicMaterial(color=colour))


class RobotView:
    """One robot in a MeshCat scene, under the node ``/meshcat/<node>``, shifted by ``offset``.

    Holds a Pinocchio ``MeshcatVisualizer`` for the URDF visuals; draws the desired path, the
    goal and a label; keeps the end-point trail.
    """

    def __init__(
        self,
        vis: meshcat.Visualizer,
        vm: ViewModel,
        node: str,
        *,
        offset: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
        style: RobotStyle | None = None,
    ) -> None:
        self.vis, self.vm, self.node = vis, vm, node
        self.offset = np.asarray(offset, dtype=float)
        self.style = style or RobotStyle(node)
        self.viz = MeshcatVisualizer(vm.model, None, vm.visual_model)
        self.viz.initViewer(viewer=vis)
        self.viz.loadViewerModel(rootNodeName=node)
        vis[node].set_transform(_translation(self.offset))
        self.trail: list[np.ndarray] = []

    def show_label(self, position: Sequence[float], *, upright: bool = False, size_m: float = 0.4) -> None:
        """Write the style's label at ``position`` (robot coordinates), reading left to right.

        Flat on the floor for the top view (text along world −y, its up along +x); ``upright``:
        standing in the x-z plane and facing −y, for the oblique 3-D view (text along +x, up along +z).
        """
        material = g.MeshBasicMaterial(map=_TextTexture(self.style.label), transparent=True, side=0)
        node = self.vis[f"{self.node}/label"]
        node.set_object(g.Mesh(_Plane(size_m, size_m), material))
        R = np.eye(4)
        if upright:
            R[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
            # MeshCat draws the text black: on the 3-D view's dark sky it sits on a light plate, a
            # band behind the text's line (the canvas is square, the line about a fifth of its height)
            plate = g.MeshBasicMaterial(color=_LABEL_PLATE, opacity=0.85, transparent=True, side=2)
            plate_node = self.vis[f"{self.node}/label_plate"]
            plate_node.set_object(g.Mesh(g.Box([1.0 * size_m, 0.24 * size_m, 1e-3]), plate))
            behind = np.asarray(position, dtype=float) + np.array([0.0, 0.01 * size_m, 0.0])  # seen from −y
            plate_node.set_transform(_translation(behind) @ R)
        else:
            R[:2, :2] = [[0.0, 1.0], [-1.0, 0.0]]
        node.set_transform(_translation(position) @ R)

    def show_path(self, path: np.ndarray) -> None:
        """Draw the desired end-point path (N × 3, world) and the goal at its end."""
        path = np.asarray(path, dtype=float)
        self.vis[f"{self.node}/desired_path"].set_object(line(path, self.style.path_colour))
        goal = g.MeshLambertMaterial(color=self.style.goal_colour, opacity=0.45, transparent=True)
        self.vis[f"{self.node}/goal"].set_object(g.Sphere(0.02), goal)
        self.vis[f"{self.node}/goal"].set_transform(_translation(path[-1]))

    def end_point(self) -> np.ndarray:
        """The end-point position of the configuration last displayed (world, without the offset)."""
        pin.updateFramePlacement(self.vm.model, self.viz.data, self.vm.end_point_frame_id)
        return np.array(self.viz.data.oMf[self.vm.end_point_frame_id].translation)

    def display(self, q: np.ndarray, *, trail: bool = True) -> None:
        """Place the robot at ``q``; with ``trail``, extend the end-point trail to it and redraw it."""
        self.viz.display(np.asarray(q, dtype=float))
        if trail:
            self.trail.append(self.end_point())
            self.vis[f"{self.node}/trail"].set_object(line(np.array(self.trail), self.style.trail_colour))

    def reset_trail(self) -> None:
        self.trail.clear()
        self.vis[f"{self.node}/trail"].delete()


@dataclass(frozen=True)
class SceneLayout:
    """Where the robots of a scene go and where the camera looks from.

    Attributes:
        offsets: one offset [m] per robot (its root's origin in the scene).
        label_position: where each robot's label goes (robot coordinates) [m].
        oblique: the 3-D view (from −y and above) rather than the top view.
        eye_m: the camera's position [m], world coordinates; it looks at the origin.
        fov_deg: vertical field of view.
        label_size_m: the label's edge.
    """

    offsets: tuple[np.ndarray, ...]
    label_position: np.ndarray
    oblique: bool
    eye_m: np.ndarray
    fov_deg: float
    label_size_m: float


def scene_layout(models: Sequence[ViewModel]) -> SceneLayout:
    """The layout of robots side by side: the paper's top view for planar robots, an oblique view otherwise.

    The 3-D view frames the box around every robot's frames (:meth:`ViewModel.extent_m`, grown by
    :data:`EXTENT_MARGIN_M`), robots in a row along x, the row centred on the origin the camera orbits.
    """
    n = len(models)
    w, h = WINDOW_SIZE_PX
    if all(vm.planar for vm in models):
        centre = np.array([0.16, -0.13, 0.0])  # middle of the paper robot's footprint, base at the origin
        offsets = tuple(np.array([0.0, ROBOT_SPACING_M * ((n - 1) / 2 - i), 0.0]) - centre for i in range(n))
        width = 0.75 + ROBOT_SPACING_M * (n - 1)  # across the screen (world y)
        height = 0.8  # up the screen (world x)
        tan_v = math.tan(math.radians(_CAMERA_FOV_DEG / 2))
        distance = max(height / 2 / tan_v, width / 2 / (tan_v * w / h)) * 1.15 + 0.1  # + the base's top
        eye = np.array([-_CAMERA_TILT * distance, 0.0, distance])
        return SceneLayout(offsets, np.array([0.62, 0.16, 0.0]), False, eye, _CAMERA_FOV_DEG, 0.4)
    boxes = [vm.extent_m() for vm in models]
    lo = np.min([b[0] for b in boxes], axis=0) - EXTENT_MARGIN_M
    hi = np.max([b[1] for b in boxes], axis=0) + EXTENT_MARGIN_M
    size = hi - lo
    spacing = size[0] + 0.5
    centre = (lo + hi) / 2
    offsets = tuple(np.array([spacing * (i - (n - 1) / 2), 0.0, 0.0]) - centre for i in range(n))
    eye_dir = _OBLIQUE_EYE / np.linalg.norm(_OBLIQUE_EYE)
    forward = -eye_dir
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tan_v = 0.95 * math.tan(math.radians(_OBLIQUE_CAMERA_FOV_DEG / 2))  # 5 % of the view as a border
    signs = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    corners = np.vstack([lo + signs * size + offset for offset in offsets])
    # nearest eye along eye_dir that sees every corner: |p·up| < tan_v (d + p·forward), likewise across
    depth = corners @ forward
    distance = float(max(np.max(np.abs(corners @ up) / tan_v - depth), np.max(np.abs(corners @ right) / (tan_v * w / h) - depth)))  # fmt: skip
    eye = eye_dir * distance
    label_size = max(0.4, 0.25 * size[0])
    label = np.array([centre[0], lo[1], hi[2] + 0.5 * label_size])
    return SceneLayout(offsets, label, True, eye, _OBLIQUE_CAMERA_FOV_DEG, label_size)


def setup_scene(vis: meshcat.Visualizer, layout: SceneLayout) -> None:
    """Background, camera (from above with +x up, or oblique for 3-D robots), no axes."""
    top, bottom = (_SKY_TOP, _SKY_BOTTOM) if layout.oblique else (_BACKGROUND_TOP, _BACKGROUND_BOTTOM)
    vis["/Background"].set_property("top_color", top)
    vis["/Background"].set_property("bottom_color", bottom)
    vis["/Axes"].set_property("visible", False)
    if layout.oblique:
        vis["/Grid"].set_property("visible", False)  # no floor in orbit
    camera = vis["/Cameras/default/rotated/<object>"]
    camera.set_property("fov", layout.fov_deg)
    # The camera's frame is MeshCat's "rotated" node (y up): world (x, y, z) is local (x, z, -y).
    x, y, z = (float(c) for c in layout.eye_m)
    camera.set_property("position", [x, z, -y])
