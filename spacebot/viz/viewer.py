"""MeshCat views of trials: live while a trial runs, replays of saved logs, offline HTML animations.

The scene draws each robot from its URDF visuals with Pinocchio's ``MeshcatVisualizer`` (the base,
the links, the appendage turning on its virtual joint), and beside it the desired end-point path
(a line, eq. 22 integrated), the end-point trail (a line that grows as the robot moves) and the
goal (a sphere). Several robots share one scene, offset and labelled, so that experiments (i)
and (ii) are seen side by side. A robot whose joints all turn about world z (the paper's robot on
its air bed) is viewed from above: screen up is world +x (the direction of the paper's motion),
screen right is world −y, robots side by side in y. Any other robot (the 3-D servicers of
:mod:`spacebot.model.orbit`) is viewed obliquely from −y and above, against a dark sky, with the
robots side by side in x and the view framed to the robot's extent.

- :class:`LiveViewer` is fed by ``run_trial(..., observer=viewer.observer(name))`` at any rate
  (every step, or once per chunk of steps) and pushes frames at the display rate only
  (30 Hz: ``MeshcatVisualizer.display`` recomputes every placement), pacing the trial to
  ``speed`` × wall-clock time. If the viewer fails mid-trial it warns once
  (:class:`ViewerWarning`) and the trial goes on unpaced, its log untouched.
- :func:`replay` plays saved trials in a live viewer; :func:`export_html` writes a self-contained
  HTML file (MeshCat's animation and static HTML) that plays offline with play/pause and a time
  slider; ``OUT.html#t=2.5`` opens it paused at t = 2.5 s.
- The model is built from the URDF text the trial was simulated with (``meta["urdf"]``), its
  ``package://example-robot-data/...`` meshes resolved in the installed example-robot-data
  (:func:`spacebot.model.meshes.example_robot_data_share`); :func:`check_same_robot` refuses a log from a
  different robot than a given URDF.

The MeshCat server runs in its own process (:mod:`spacebot.viz._meshcat_server`), listening on
127.0.0.1 unless told otherwise, from port 7000 up to the first free one.
"""

from __future__ import annotations

import math
import subprocess
import sys
import tempfile
import threading
import time
import warnings
import webbrowser
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from spacebot.errors import SpacebotError
from spacebot.sim.trial import Trial
from spacebot.viz.pacing import RateLimiter, RealTimePacer

if TYPE_CHECKING:
    import meshcat

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 7000
DISPLAY_RATE_HZ = 30.0
"""Frames pushed to the browser per second, whatever the rate the viewer is fed at."""
EXPORT_RATE_HZ = 30.0
"""Frames per second of the HTML animation (the 500 Hz log is subsampled)."""
SERVER_START_TIMEOUT_S = 60.0
"""How long the server process may take to say where it listens (a loaded machine is slow)."""
COMMAND_TIMEOUT_S = 5.0
"""A command the server does not acknowledge within this time means the viewer is gone."""
ROBOT_SPACING_M = 0.75
"""Distance in y between robots shown side by side."""
TRAIL_SEGMENT_S = 0.1
"""In the HTML animation the trail grows by one segment per this much time."""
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


class ViewerError(SpacebotError):
    """The viewer could not start or could not be reached."""


class RobotMismatch(ViewerError):
    """A trial log and a URDF describe different robots."""


class ViewerWarning(UserWarning):
    """The viewer failed; what it was showing goes on without it (e.g. the trial)."""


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


# --------------------------------------------------------------------------------------------
# The robot model, from URDF text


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


def mesh_package_dirs(urdf_text: str) -> list[str]:
    """Folders that resolve the ``package://`` mesh URIs of a URDF text (for Pinocchio's ``package_dirs``).

    The composed servicers (:mod:`spacebot.model.orbit`) name the arm's meshes
    ``package://example-robot-data/...``: that package's share folder resolves them.

    Raises:
        ViewerError: the URDF needs example-robot-data and it is not installed.
    """
    from spacebot.errors import URDFError
    from spacebot.model.meshes import PACKAGE_PREFIX, example_robot_data_share

    if PACKAGE_PREFIX not in urdf_text:
        return []
    try:
        return [str(example_robot_data_share())]
    except URDFError as exc:
        raise ViewerError(f"the robot's meshes cannot be found: {exc}") from exc


def view_model(urdf_text: str, root: str = "free-flyer", end_point_frame: str = "end_point") -> ViewModel:
    """Build a :class:`ViewModel` from URDF text (no companion file needed; meshes by :func:`mesh_package_dirs`)."""
    package_dirs = mesh_package_dirs(urdf_text)
    try:
        model = pin.buildModelFromXML(urdf_text, _root_joint(root), "root_joint")
        visual = pin.buildGeomFromUrdfString(model, urdf_text, pin.GeometryType.VISUAL, package_dirs=package_dirs)
    except (RuntimeError, ValueError) as exc:
        raise ViewerError(f"Pinocchio cannot parse the URDF: {exc}") from exc
    if not model.existFrame(end_point_frame):
        frames = ", ".join(sorted({f.name for f in model.frames}))
        raise ViewerError(f"end-point frame {end_point_frame!r} not in the URDF; frames: {frames}")
    return ViewModel(model, visual, end_point_frame, root, urdf_text)


def view_model_of_robot(robot: Any) -> ViewModel:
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

    The log's ``meta["urdf"]`` (the URDF text it was simulated with) is compared with
    ``urdf_text`` by :func:`robot_differences`; a log without it is compared by joint names and
    the width of ``q``.
    """
    root = str(trial.meta.get("root", "free-flyer"))
    logged = trial.meta.get("urdf")
    if logged:
        diffs = robot_differences(str(logged), urdf_text, root)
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
    """The model to show ``trial`` with: from ``meta["urdf"]``, or from ``urdf`` after checking it.

    Raises:
        RobotMismatch: ``urdf`` is a different robot than the log's; or the log has no URDF and
            ``urdf`` (default: the paper's robot) does not fit its joints.
    """
    end_point = str(trial.meta.get("end_point_frame", "end_point"))
    root = str(trial.meta.get("root", "free-flyer"))
    if urdf is not None:
        path = Path(urdf)
        if not path.is_file():
            raise ViewerError(f"URDF file not found: {path}")
        text = path.read_text()
        check_same_robot(trial, text, source=path.name)
    elif trial.meta.get("urdf"):
        text = str(trial.meta["urdf"])
    else:
        from spacebot.model.robot import DEFAULT_URDF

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


def desired_path(config: Any, robot: Any, n: int = 121) -> np.ndarray:
    """The desired end-point path of a trial (eq. 22-24 integrated from the start point), n × 3.

    The start point is the end point at the trial's initial configuration (the arm's initial
    angles, φ_f = ``config.initial_appendage_rad``), as in :func:`spacebot.sim.run.run_trial`.
    """
    from spacebot.sim.trajectory import QuinticProfile

    q0 = robot.initial_configuration()
    q0[robot.app_q] = config.initial_appendage_rad
    x0 = end_point_positions(view_model_of_robot(robot), q0[None, :])[0]
    traj = config.trajectory
    profile = QuinticProfile(traj.distance_m, traj.duration_s, traj.direction)
    return np.asarray(profile.position(np.linspace(0.0, traj.duration_s, n), x0))


# --------------------------------------------------------------------------------------------
# The server process and the connection to it


@dataclass(frozen=True)
class ServerAddress:
    """Where a MeshCat server listens: the browser URL, the command socket, the ports it skipped."""

    web_url: str
    zmq_url: str
    host: str
    port: int
    busy_ports: tuple[int, ...] = ()

    def describe(self) -> str:
        """One line for the terminal: the URL, and which busy ports were skipped."""
        text = f"viewer: open {self.web_url}"
        if self.host not in ("127.0.0.1", "localhost", "::1"):
            text += f" (listening on {self.host})"
        if self.busy_ports:
            busy = ", ".join(str(p) for p in self.busy_ports)
            text += f" (port {busy} busy, using {self.port})"
        return text


class _StartTimeout(Exception):
    """The server process did not report its address in time (retried once, then a ViewerError)."""


class MeshcatServer:
    """A MeshCat server in its own process, bound to ``host`` from ``port`` up to the first free one.

    Use as a context manager, or call :meth:`close`; the process is also killed at exit.

    Raises:
        ViewerError: the process could not start or did not report its address in time.
    """

    def __init__(
        self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *, timeout_s: float = SERVER_START_TIMEOUT_S
    ) -> None:
        if not 0 < port < 65536:
            raise ViewerError(f"port must be in 1..65535, got {port}")
        import atexit

        atexit.register(self.close)
        # Started as a script, not with -m: the server needs tornado, zmq and meshcat, not spacebot's
        # own imports. A start that stalls is retried once in a fresh process before giving up.
        for attempt in (1, 2):
            self._start(host, port)
            try:
                fields_ = self._read_address(timeout_s)
                break
            except _StartTimeout as exc:
                if attempt == 2:
                    raise ViewerError(str(exc)) from None
        busy = tuple(int(p) for p in fields_["busy_ports"].split(",") if p)
        port_used = int(fields_["web_url"].rsplit(":", 1)[1].split("/", 1)[0])
        self.address = ServerAddress(fields_["web_url"], fields_["zmq_url"], host, port_used, busy)

    def _start(self, host: str, port: int) -> None:
        self._out = tempfile.TemporaryFile()
        self._err = tempfile.TemporaryFile()
        script = str(Path(__file__).with_name("_meshcat_server.py"))
        args = [sys.executable, script, "--host", host, "--port", str(port)]
        try:
            self.process = subprocess.Popen(args, stdout=self._out, stderr=self._err, stdin=subprocess.DEVNULL)
        except OSError as exc:
            raise ViewerError(f"cannot start the MeshCat server: {exc}") from exc

    def _read_address(self, timeout_s: float) -> dict[str, str]:
        deadline = time.monotonic() + timeout_s
        wanted = ("zmq_url", "web_url", "busy_ports")
        while True:
            self._out.seek(0)
            lines = self._out.read().decode("utf-8", "replace").splitlines()
            found = dict(line.split("=", 1) for line in lines if "=" in line)
            if all(k in found for k in wanted) and len(lines) >= len(wanted):
                return found
            if self.process.poll() is not None:
                self._err.seek(0)
                err = self._err.read().decode("utf-8", "replace").strip().splitlines()
                raise ViewerError(
                    f"the MeshCat server exited with code {self.process.returncode}: "
                    + (err[-1] if err else "no message")
                )
            if time.monotonic() > deadline:
                self._err.seek(0)
                err = self._err.read().decode("utf-8", "replace").strip().splitlines()
                self.close()
                said = f"; it said: {err[-1]}" if err else ""
                raise _StartTimeout(f"the MeshCat server did not start within {timeout_s:g} s{said}")
            time.sleep(0.05)

    @property
    def url(self) -> str:
        return self.address.web_url

    def alive(self) -> bool:
        return self.process.poll() is None

    def close(self) -> None:
        """Stop the server process (browsers keep the last scene they were sent)."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        for f in (self._out, self._err):
            if not f.closed:
                f.close()

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _import_meshcat() -> None:
    """Import meshcat (and Pinocchio's visualizer of it) without the DeprecationWarning that
    meshcat 0.3.2's server module gives with pyzmq >= 17."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat.visualizer  # noqa: F401
        import pinocchio.visualize  # noqa: F401


def _visualizer(zmq_url: str, web_url: str, timeout_s: float = COMMAND_TIMEOUT_S) -> meshcat.Visualizer:
    """A ``meshcat.Visualizer`` on a running server, whose commands time out instead of hanging."""
    _import_meshcat()
    import meshcat
    import zmq
    from meshcat.visualizer import ViewerWindow

    class _Window(ViewerWindow):
        def __init__(self) -> None:  # meshcat's prints the URL and blocks without a timeout
            self.server_proc = None
            self.zmq_url, self.web_url = zmq_url, web_url
            self.connect_zmq()

        def connect_zmq(self) -> None:
            self.zmq_socket = self.context.socket(zmq.REQ)
            ms = int(1e3 * timeout_s)
            for option, value in ((zmq.RCVTIMEO, ms), (zmq.SNDTIMEO, ms), (zmq.LINGER, 0)):
                self.zmq_socket.setsockopt(option, value)
            self.zmq_socket.connect(self.zmq_url)

        def close(self) -> None:
            self.zmq_socket.close(linger=0)

    return meshcat.Visualizer(window=_Window())


def wait_for_browser(address: ServerAddress, timeout_s: float | None) -> bool:
    """Block until a browser has the viewer open (``timeout_s=None``: forever); True if one has."""
    import zmq

    ctx: Any = zmq.Context.instance()
    sock = ctx.socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    try:
        sock.connect(address.zmq_url)
        sock.send(b"wait")
        deadline = math.inf if timeout_s is None else time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if sock.poll(200):
                sock.recv()
                return True
        return False
    finally:
        sock.close(linger=0)


# --------------------------------------------------------------------------------------------
# The scene


def _translation(p: Sequence[float] | np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


class _Plane:
    """A flat rectangle in the local x-y plane, facing +z (three.js ``PlaneGeometry``)."""

    field = "geometries"

    def __init__(self, width: float, height: float) -> None:
        import uuid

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
        import uuid

        self.uuid = str(uuid.uuid1())
        self.text, self.font_size, self.font_face = text, font_size, font_face

    def lower_in_object(self, object_data: dict[str, Any]) -> str:
        object_data.setdefault(self.field, []).append(
            {"uuid": self.uuid, "type": "_text", "text": self.text, "font_size": self.font_size,
             "font_face": self.font_face}
        )  # fmt: skip
        return self.uuid


def _line(points: np.ndarray, colour: int) -> Any:
    import meshcat.geometry as g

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
        from pinocchio.visualize import MeshcatVisualizer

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
        import meshcat.geometry as g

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
        import meshcat.geometry as g

        path = np.asarray(path, dtype=float)
        self.vis[f"{self.node}/desired_path"].set_object(_line(path, self.style.path_colour))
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
            self.vis[f"{self.node}/trail"].set_object(_line(np.array(self.trail), self.style.trail_colour))

    def reset_trail(self) -> None:
        self.trail.clear()
        self.vis[f"{self.node}/trail"].delete()


@dataclass
class _Slot:
    """The latest state one robot was fed, and when its next frame is due."""

    view: RobotView
    next_frame_s: float = -math.inf
    pending: tuple[float, np.ndarray] | None = None
    t_shown: float = -math.inf
    last: tuple[float, np.ndarray] | None = None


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


def _setup_scene(vis: meshcat.Visualizer, layout: SceneLayout) -> None:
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


class LiveViewer:
    """A live MeshCat view of one or more robots, fed at any rate and drawn at the display rate.

    ``observer(name)`` gives the callable ``f(t, q)`` for ``run_trial(observer=...)``. Each call
    first paces: it sleeps until simulated time ``t`` is due at ``speed`` × wall-clock time
    (``speed = 0``: never), with one pacer shared by all robots so that they move in step; then,
    if the robot's next frame is due (``display_rate_hz``), it draws ``q`` and extends the trail;
    otherwise it only remembers ``q``, which :meth:`flush` (and :meth:`close`) draws. Fed more
    sparsely than the display rate (the compiled engine calls once per chunk of steps), it draws
    the frames in between, interpolated, while it waits.

    Any error while drawing (server gone, command timeout) disables the viewer with one
    :class:`ViewerWarning`; the observers then return at once and pacing stops.

    Args:
        robots: ``(name, model)`` pairs, one robot each, shown side by side in this order.
        paths: desired end-point path per name (N × 3), drawn with the goal at its end.
        styles: label and colours per name (default: :data:`STYLES` by name).
        server: a running :class:`MeshcatServer` to use; default: start one on host/port.
    """

    def __init__(
        self,
        robots: Sequence[tuple[str, ViewModel]],
        *,
        paths: dict[str, np.ndarray] | None = None,
        styles: dict[str, RobotStyle] | None = None,
        speed: float = 1.0,
        display_rate_hz: float = DISPLAY_RATE_HZ,
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        server: MeshcatServer | None = None,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if not robots:
            raise ViewerError("a viewer needs at least one robot")
        if not display_rate_hz > 0:
            raise ViewerError(f"display_rate_hz must be > 0, got {display_rate_hz}")
        self._own_server = server is None
        self.server = server if server is not None else MeshcatServer(host, port)
        try:
            self.vis = _visualizer(self.server.address.zmq_url, self.server.address.web_url)
            self.layout = scene_layout([vm for _, vm in robots])
            _setup_scene(self.vis, self.layout)
            styles = styles or {}
            self._slots: dict[str, _Slot] = {}
            for (name, vm), offset in zip(robots, self.layout.offsets, strict=True):
                view = RobotView(self.vis, vm, name, offset=offset, style=styles.get(name, style_for(name)))
                if len(robots) > 1:
                    view.show_label(list(self.layout.label_position), upright=self.layout.oblique,
                                    size_m=self.layout.label_size_m)  # fmt: skip
                if paths and name in paths:
                    view.show_path(paths[name])
                self._slots[name] = _Slot(view)
        except Exception as exc:
            if self._own_server:
                self.server.close()
            raise ViewerError(f"cannot set up the MeshCat scene: {exc}") from exc
        self.pacer = RealTimePacer(speed, clock=clock, sleep=sleep)
        self.frame_period_s = 1.0 / display_rate_hz
        self._clock, self._sleep = clock, sleep
        self._lock = threading.Lock()
        self.failed: str | None = None
        self.frames_drawn = 0

    @property
    def url(self) -> str:
        return self.server.url

    @property
    def address(self) -> ServerAddress:
        return self.server.address

    def view(self, name: str) -> RobotView:
        return self._slots[name].view

    def observer(self, name: str) -> Callable[[float, np.ndarray], None]:
        """The ``observer(t, q)`` that feeds robot ``name``."""
        if name not in self._slots:
            raise ViewerError(f"no robot {name!r} in this viewer; robots: {', '.join(self._slots)}")
        slot = self._slots[name]

        def observe(t: float, q: np.ndarray) -> None:
            if self.failed is not None:
                return
            q = np.array(q, dtype=float)
            if slot.last is not None and self.pacer.paced:
                self._fill_in(slot, t, q)
            self.pacer.wait(t)
            slot.last = (t, q)
            now = self._clock()
            if now < slot.next_frame_s:
                slot.pending = (t, q)
                return
            slot.next_frame_s = max(slot.next_frame_s + self.frame_period_s, now)
            self._draw(slot, t, q)

        return observe

    def _fill_in(self, slot: _Slot, t: float, q: np.ndarray) -> None:
        """Fed more sparsely than the display rate (a compiled engine's chunks), draw the frames in between.

        While the pacer waits for ``t`` to be due, each frame shows the configuration interpolated
        on the manifold (``pin.interpolate``) between the previous state fed and ``q`` at the
        simulated time of that frame, so the motion stays smooth at the display rate.
        """
        assert slot.last is not None
        t_prev, q_prev = slot.last
        if t - t_prev <= self.pacer.speed * self.frame_period_s:
            return
        model = slot.view.vm.model
        while self.failed is None:
            wall = max(slot.next_frame_s, self._clock())
            t_frame = self.pacer.sim_time(wall)
            if t_frame is None or t_frame >= t:
                return
            ahead = wall - self._clock()
            if ahead > 0:
                self._sleep(ahead)
            u = min(max((t_frame - t_prev) / (t - t_prev), 0.0), 1.0)
            self._draw(slot, t_frame, pin.interpolate(model, q_prev, q, u))
            slot.next_frame_s = wall + self.frame_period_s

    def _draw(self, slot: _Slot, t: float, q: np.ndarray) -> None:
        with self._lock:
            if self.failed is not None:
                return
            try:
                if not self.server.alive():
                    raise ViewerError("the MeshCat server process has exited")
                slot.view.display(q)
                slot.pending, slot.t_shown = None, t
                self.frames_drawn += 1
            except Exception as exc:
                self.failed = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
                self.pacer.speed = 0.0
                warnings.warn(
                    f"the viewer stopped at t = {t:.2f} s ({self.failed}); the trial goes on without it",
                    ViewerWarning,
                    stacklevel=4,
                )

    def show(self, name: str, q: np.ndarray, *, trail: bool = True) -> None:
        """Draw robot ``name`` at ``q`` now (no throttle, no pacing).

        Raises:
            ViewerError: the server is gone or does not answer.
        """
        with self._lock:
            try:
                if not self.server.alive():
                    raise ViewerError("the MeshCat server process has exited")
                self._slots[name].view.display(q, trail=trail)
                self.frames_drawn += 1
            except ViewerError:
                raise
            except Exception as exc:  # zmq errors, timeouts
                raise ViewerError(f"the viewer stopped: {type(exc).__name__}: {exc}") from exc

    def flush(self) -> None:
        """Draw the latest state of each robot that was fed but not drawn yet."""
        for slot in self._slots.values():
            if slot.pending is not None:
                self._draw(slot, *slot.pending)

    def reset(self) -> None:
        """Clear the trails and restart pacing (before feeding a new run)."""
        self.pacer.reset()
        for slot in self._slots.values():
            slot.next_frame_s, slot.pending, slot.t_shown, slot.last = -math.inf, None, -math.inf, None
            if self.failed is None:
                try:
                    with self._lock:
                        slot.view.reset_trail()
                except Exception as exc:
                    self.failed = str(exc)
                    warnings.warn(f"the viewer stopped ({exc})", ViewerWarning, stacklevel=2)

    def open_browser(self, wait_s: float | None = 15.0) -> bool:
        """Open the viewer in the local browser and wait (up to ``wait_s``) until it has connected."""
        webbrowser.open(self.url, new=2)
        return wait_for_browser(self.address, wait_s)

    def close(self, *, stop_server: bool | None = None) -> None:
        """Draw the final states, disconnect, and stop the server if this viewer started it."""
        self.flush()
        try:
            self.vis.window.close()
        except Exception:
            pass
        if stop_server if stop_server is not None else self._own_server:
            self.server.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_live_viewer(
    robots: Sequence[tuple[str, ViewModel]], *, announce: Callable[[str], None] = print, **kwargs: Any
) -> LiveViewer | None:
    """A :class:`LiveViewer`, or None with one :class:`ViewerWarning` if it cannot start.

    ``announce`` gets the line with the URL (and the busy ports skipped).
    """
    try:
        viewer = LiveViewer(robots, **kwargs)
    except ViewerError as exc:
        warnings.warn(f"no viewer: {exc}; running without it", ViewerWarning, stacklevel=2)
        return None
    announce(viewer.address.describe())
    return viewer


# --------------------------------------------------------------------------------------------
# Replays and HTML export


def _trial_label(trial: Trial, name: str) -> RobotStyle:
    return STYLES.get(trial.controller, RobotStyle(name))


def _names(trials: Sequence[Trial]) -> list[str]:
    """Node names for trials: their controller kinds, numbered if repeated."""
    names: list[str] = []
    for k, trial in enumerate(trials):
        base = "".join(c if c.isalnum() or c in "_-" else "_" for c in trial.controller) or f"trial{k}"
        name, i = base, 2
        while name in names:
            name, i = f"{base}_{i}", i + 1
        names.append(name)
    return names


def frame_indices(t: np.ndarray, rate_hz: float) -> np.ndarray:
    """Indices of the log samples nearest to the instants 0, 1/rate, 2/rate, ... (the last one included)."""
    t = np.asarray(t, dtype=float)
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    instants = np.arange(t[0], t[-1], 1.0 / rate_hz)
    idx = np.clip(np.searchsorted(t, instants), 0, len(t) - 1)
    return np.unique(np.append(idx, len(t) - 1))


def replay(
    viewer: LiveViewer,
    trials: Sequence[Trial],
    *,
    speed: float = 1.0,
    loop: bool = False,
    rate_hz: float = DISPLAY_RATE_HZ,
    on_frame: Callable[[float], None] | None = None,
) -> int:
    """Play saved trials in ``viewer`` (from :func:`replay_viewer`) at ``speed`` × real time.

    Frames are drawn at ``rate_hz`` wall-clock frames per second, each showing every trial at
    the same simulated time; ``speed = 0`` draws the frames one after the other without waiting.
    ``loop`` starts again from t = 0 until interrupted (Ctrl-C). ``on_frame(t)`` is called after
    each frame. Returns the number of frames drawn.

    Raises:
        ViewerError: the viewer stopped (its server is gone or does not answer).
    """
    if not speed >= 0:
        raise ViewerError(f"speed must be >= 0 (0: as fast as possible), got {speed}")
    names = _names(trials)
    t_end = max(float(tr.t[-1]) for tr in trials)
    step = (speed if speed > 0 else 1.0) / rate_hz
    n_steps = math.ceil(t_end / step - 1e-9)
    drawn = 0
    while True:
        viewer.reset()
        limiter = RateLimiter(rate_hz, name="replay")
        for j in range(n_steps + 1):
            t = min(j * step, t_end)
            for name, trial in zip(names, trials, strict=True):
                k = min(int(np.searchsorted(trial.t, t - 1e-9)), len(trial.t) - 1)
                viewer.show(name, trial.q[k])
            drawn += 1
            if on_frame is not None:
                on_frame(t)
            if speed > 0 and j < n_steps:
                limiter.sleep()
        if not loop:
            return drawn


def replay_viewer(
    trials: Sequence[Trial],
    *,
    urdf: str | Path | None = None,
    host: str = DEFAULT_HOST,
    port: int = DEFAULT_PORT,
    server: MeshcatServer | None = None,
) -> LiveViewer:
    """A :class:`LiveViewer` that shows ``trials`` (side by side, labelled, with their paths)."""
    models = [view_model_of_trial(trial, urdf) for trial in trials]
    names = _names(trials)
    return LiveViewer(
        list(zip(names, models, strict=True)),
        paths={n: tr.x_e_des for n, tr in zip(names, trials, strict=True)},
        styles={n: _trial_label(tr, n) for n, tr in zip(names, trials, strict=True)},
        speed=0.0,
        server=server,
        host=host,
        port=port,
    )


_HTML_HOOK = """
<script>
// spacebot: open the animation controls; "#t=2.5" in the address shows the animation paused at t = 2.5 s.
(function () {
  function whenLoaded(f) {
    if (viewer.animator.actions.length > 0) { f(); } else { setTimeout(function () { whenLoaded(f); }, 50); }
  }
  function seekFromHash() {
    var m = /t=([0-9.eE+-]+)/.exec(window.location.hash);
    if (!m) { return; }
    var t = parseFloat(m[1]);
    var a = viewer.animator;
    a.play(); a.pause(); a.seek(t); a.display_progress(t);
    requestAnimationFrame(function () { requestAnimationFrame(function () { window.spacebotShown = t; }); });
  }
  whenLoaded(function () {
    viewer.gui.open();
    var scene = viewer.gui.__folders["Scene"];
    if (scene) { scene.close(); }
    window.spacebotDuration = viewer.animator.duration;
    seekFromHash();
  });
  window.addEventListener("hashchange", function () { whenLoaded(seekFromHash); });
  document.title = "__TITLE__";
})();
</script>
"""


def export_html(
    trials: Sequence[Trial],
    path: str | Path,
    *,
    rate_hz: float = EXPORT_RATE_HZ,
    urdf: str | Path | None = None,
    autoplay: bool = True,
    repetitions: int = 1,
    server: MeshcatServer | None = None,
) -> Path:
    """Write a self-contained HTML animation of ``trials`` (side by side) to ``path``.

    The log is subsampled to ``rate_hz`` frames per second; the animation's clock is the trial's.
    The file embeds MeshCat's viewer and plays offline (play/pause and a time slider in the
    "Animations" panel); ``path#t=2.5`` opens it paused at t = 2.5 s. The trail grows in steps of
    :data:`TRAIL_SEGMENT_S`. Needs a MeshCat server for the page (``server``, or one started on a
    free port of 127.0.0.1 and stopped afterwards).
    """
    _import_meshcat()
    import meshcat.animation

    if not trials:
        raise ViewerError("export_html needs at least one trial")
    path = Path(path)
    own = server is None
    server = server or MeshcatServer(DEFAULT_HOST, DEFAULT_PORT + 100)
    try:
        viewer = replay_viewer(trials, urdf=urdf, server=server)
        names = _names(trials)
        anim = meshcat.animation.Animation(default_framerate=rate_hz)
        t_end = max(float(tr.t[-1]) for tr in trials)
        n_frames = math.floor(t_end * rate_hz + 1e-9) + 1
        per_segment = max(1, round(TRAIL_SEGMENT_S * rate_hz))
        for name, trial in zip(names, trials, strict=True):
            view = viewer.view(name)
            idx = frame_indices(trial.t, rate_hz)
            frames = np.clip(np.round((trial.t[idx] - trial.t[0]) * rate_hz).astype(int), 0, n_frames - 1)
            live = view.viz.viewer
            points = np.empty((len(idx), 3))
            for j, (k, f) in enumerate(zip(idx, frames, strict=True)):
                view.viz.viewer = anim.at_frame(viewer.vis, int(f))
                view.viz.display(trial.q[k])
                points[j] = view.end_point()
            view.viz.viewer = live
            view.viz.display(trial.q[idx[0]])
            for s, start in enumerate(range(0, len(idx) - 1, per_segment)):
                stop = min(start + per_segment, len(idx) - 1)
                node = f"{name}/trail/{s:04d}"
                viewer.vis[node].set_object(_line(points[start : stop + 1], view.style.trail_colour))
                with anim.at_frame(viewer.vis, 0) as frame:
                    frame[node].set_property("visible", "boolean", False)
                with anim.at_frame(viewer.vis, int(frames[stop])) as frame:
                    frame[node].set_property("visible", "boolean", True)
        viewer.vis.set_animation(anim, play=autoplay, repetitions=repetitions)
        html = viewer.vis.static_html()
        viewer.close(stop_server=False)
    finally:
        if own:
            server.close()
    title = "spacebot: " + " vs. ".join(
        style.label for style in (_trial_label(t, n) for t, n in zip(trials, names, strict=True))
    )
    hook = _HTML_HOOK.replace("__TITLE__", title.replace('"', "'"))
    if "</body>" not in html:
        raise ViewerError("MeshCat's static HTML has no </body>; cannot add the controls")
    html = html.replace("</body>", hook + "</body>", 1)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(html, encoding="utf-8")
    return path
