"""The viewer in a real browser: headless Chromium renders (a) the live view of a running
``spacebot compare --view`` and (b) an exported HTML animation, offline.

Playwright drives the system's Chromium (software WebGL: SwiftShader). Each test takes screenshots
at two instants and checks that the robots are drawn where the model puts them (pixels of the
URDF's orange links, rgba 0.95 0.55 0.10, and blue appendage, 0.20 0.35 0.80, inside the
projection of the links' positions) and that they moved between the shots.

Without Chromium (or Playwright) the tests skip, except in CI (``CI=true``), where they fail.
"""

from __future__ import annotations

import base64
import io
import itertools
import json
import os
import shutil
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image

import spacebot
from spacebot.sim.trial import load_trial
from spacebot.viz.html import export_html
from spacebot.viz.model import ViewModel, view_model_of_trial

pytestmark = [pytest.mark.browser, pytest.mark.slow]

if TYPE_CHECKING:
    from playwright.sync_api import Playwright

VIEWPORT = (1280, 720)
TIMEOUT_S = 90.0  # generous: a loaded 2-core machine renders WebGL in software
ARM_FRAMES = ("arm_joint1", "arm_joint2", "arm_joint3", "end_point")
APPENDAGE_FRAMES = ("appendage_joint", "appendage_tip")
MARGIN_PX = 30
CHROMIUM_ARGS = ["--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-sandbox"]


def _missing(message: str) -> NoReturn:
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(message)
    pytest.skip(message)


def _chromium() -> str:
    for name in (os.environ.get("SPACEBOT_CHROMIUM", ""), "chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name) if name else None
        if path:
            return path
    _missing("Chromium not found (Debian: apt-get install chromium); the real-browser viewer tests need it")


class Browser:
    """Headless Chromium with one page of ``VIEWPORT`` pixels, driven by Playwright."""

    def __init__(self, playwright: Playwright, executable: str) -> None:
        self.browser = playwright.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS, headless=True)
        self.page = self.browser.new_page(viewport={"width": VIEWPORT[0], "height": VIEWPORT[1]}, device_scale_factor=1)
        self.page.set_default_timeout(TIMEOUT_S * 1e3)
        # Screenshots straight from the DevTools protocol: page.screenshot first runs scripts in the
        # page (and waits for its fonts), which waits seconds behind a live view drawing in software.
        self.devtools = self.page.context.new_cdp_session(self.page)

    def eval(self, expression: str) -> Any:
        return self.page.evaluate(expression)

    def wait_for(self, expression: str, what: str, timeout_s: float = TIMEOUT_S) -> Any:
        """Wait until ``expression`` is truthy (an expression that throws, e.g. before the viewer exists, is not)."""
        from playwright.sync_api import TimeoutError as PlaywrightTimeout

        predicate = f"() => {{ try {{ return ({expression}); }} catch (e) {{ return false; }} }}"
        try:
            return self.page.wait_for_function(predicate, polling=100, timeout=timeout_s * 1e3).json_value()
        except PlaywrightTimeout:
            raise AssertionError(f"the page never showed {what} within {timeout_s:g} s") from None

    def screenshot(self) -> np.ndarray:
        png = base64.b64decode(self.devtools.send("Page.captureScreenshot", {"format": "png"})["data"])
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)

    def projector(self, node: list[str]) -> Any:
        """A function mapping points in the frame of scene node ``node`` to pixels (x right, y down).

        It uses the page's camera and node placement as they are now, so it keeps working after
        the page is gone.
        """
        js = f"""(function () {{
            const node = viewer.scene_tree.find({json.dumps(node)}).object;
            node.updateMatrixWorld(true); viewer.camera.updateMatrixWorld(true);
            const el = viewer.renderer.domElement;
            return [node.matrixWorld.elements, viewer.camera.matrixWorldInverse.elements,
                    viewer.camera.projectionMatrix.elements, el.clientWidth, el.clientHeight];
        }})()"""
        node_m, view_m, proj_m, w, h = self.eval(js)
        to_clip = np.reshape(proj_m, (4, 4)).T @ np.reshape(view_m, (4, 4)).T @ np.reshape(node_m, (4, 4)).T

        def project(points: np.ndarray) -> np.ndarray:
            p = np.asarray(points, dtype=float).reshape(-1, 3)
            clip = np.hstack([p, np.ones((len(p), 1))]) @ to_clip.T
            ndc = clip[:, :2] / clip[:, 3:4]
            return np.column_stack([(ndc[:, 0] + 1) / 2 * w, (1 - ndc[:, 1]) / 2 * h])

        return project

    def close(self) -> None:
        if self.browser.is_connected():
            self.browser.close()


@pytest.fixture(scope="module")
def playwright() -> Iterator[Playwright]:
    _chromium()  # first: without Chromium the tests skip (or fail in CI) saying so
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("Playwright not installed (pip install -e '.[test]'); the real-browser viewer tests need it")
    with sync_playwright() as p:
        yield p


@pytest.fixture
def browser(playwright: Playwright) -> Iterator[Browser]:
    b = Browser(playwright, _chromium())
    try:
        yield b
    finally:
        b.close()


# --- what the pixels say ----------------------------------------------------------------------


def orange(img: np.ndarray) -> np.ndarray:
    """Pixels of the links' orange (0.95, 0.55, 0.10) under MeshCat's lights."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 120) & (g > 0.35 * r) & (g < 0.8 * r) & (b < 0.25 * r)


def blue(img: np.ndarray) -> np.ndarray:
    """Pixels of the appendage's blue (0.20, 0.35, 0.80)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (b > 110) & (b > r + 60) & (b > g + 40)


def box_mask(points_px: np.ndarray, shape: tuple[int, ...], margin: int = MARGIN_PX) -> np.ndarray:
    """The bounding box of projected points, grown by ``margin`` pixels, as a mask."""
    mask = np.zeros(shape[:2], dtype=bool)
    x0, y0 = np.floor(points_px.min(axis=0)).astype(int) - margin
    x1, y1 = np.ceil(points_px.max(axis=0)).astype(int) + margin
    mask[max(y0, 0) : max(y1, 0), max(x0, 0) : max(x1, 0)] = True
    return mask


def frame_points(robot: spacebot.SpaceRobot, q: np.ndarray, frames: tuple[str, ...], n: int = 8) -> np.ndarray:
    """Points along the chain of frames (joints and the end point) at configuration q."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    corners = [data.oMf[robot.model.getFrameId(name)].translation for name in frames]
    return np.array([a + s * (b - a) for a, b in itertools.pairwise(corners) for s in np.linspace(0, 1, n)])


def robot_regions(project: Any, robot: spacebot.SpaceRobot, qs: np.ndarray, shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Masks where the arm and the appendage of a robot are over the configurations ``qs``."""
    arm = np.vstack([frame_points(robot, q, ARM_FRAMES) for q in qs])
    app = np.vstack([frame_points(robot, q, APPENDAGE_FRAMES) for q in qs])
    return box_mask(project(arm), shape), box_mask(project(app), shape)


def shot_with_robots(browser: Browser, regions: list[np.ndarray], min_pixels: int = 150) -> np.ndarray:
    """A screenshot once every region has the links' orange in it (retried while the canvas fills)."""
    deadline = time.monotonic() + TIMEOUT_S
    while True:
        img = browser.screenshot()
        counts = [int((orange(img) & region).sum()) for region in regions]
        if min(counts) >= min_pixels:
            return img
        if time.monotonic() > deadline:
            raise AssertionError(f"orange pixels per robot region {counts}, expected >= {min_pixels} each")
        time.sleep(0.5)


def assert_drawn(img: np.ndarray, arms: list[np.ndarray], appendages: list[np.ndarray]) -> None:
    """Every robot's orange links and blue appendage are inside their regions, and nothing orange is outside."""
    everywhere = np.logical_or.reduce(arms)
    inside, total = int((orange(img) & everywhere).sum()), int(orange(img).sum())
    assert inside >= 0.97 * total, f"orange pixels outside the robots' regions: {total - inside} of {total}"
    for arm, appendage in zip(arms, appendages, strict=True):
        assert int((orange(img) & arm).sum()) >= 150, "a robot's links are not drawn where the model puts them"
        assert int((blue(img) & appendage).sum()) >= 40, "a robot's appendage is not drawn where the model puts it"


def assert_moved(img1: np.ndarray, img2: np.ndarray, regions: list[np.ndarray]) -> None:
    """Pixels changed between the shots in every robot's region."""
    for region in regions:
        changed = int(((np.abs(img1 - img2).max(axis=2) > 40) & region).sum())
        assert changed >= 200, f"a robot did not move between the shots ({changed} px changed)"


# --- (b) the exported HTML, offline -----------------------------------------------------------


def test_exported_html_plays_offline(browser: Browser, robot: spacebot.SpaceRobot, tmp_path: Path) -> None:
    trials = [
        spacebot.run_trial(
            spacebot.with_overrides(spacebot.TrialConfig(), {"duration_s": 4.0, "controller.kind": kind}), robot=robot
        )
        for kind in ("rigid", "simultaneous")
    ]
    path = export_html(trials, tmp_path / "compare.html")
    browser.page.context.set_offline(True)
    times = (0.3, 3.5)
    browser.page.goto(f"{path.as_uri()}#t={times[0]}")
    browser.wait_for(f"window.spacebotShown === {times[0]}", f"the animation at t = {times[0]}")
    assert browser.eval("viewer.animator.duration") == pytest.approx(4.0, abs=1 / 30)
    controls = browser.eval("viewer.animator.folder.__folders['default'].__controllers.map(c => c.property)")
    assert {"play", "pause", "time"} <= set(controls)
    shots, arms, appendages = [], [], []
    for i, t in enumerate(times):
        if i:
            browser.eval(f"window.location.hash = 't={t}'")
            browser.wait_for(f"window.spacebotShown === {t}", f"the animation at t = {t}")
        shape = (VIEWPORT[1], VIEWPORT[0])
        regions = [robot_regions(browser.projector(["meshcat", node]), robot, tr.q[[np.searchsorted(tr.t, t)]], shape)
                   for node, tr in zip(("rigid", "simultaneous"), trials, strict=True)]  # fmt: skip
        arms.append([r[0] for r in regions])
        appendages.append([r[1] for r in regions])
        shots.append(shot_with_robots(browser, arms[-1]))
        Image.fromarray(shots[-1].astype(np.uint8)).save(tmp_path / f"html_t{t}.png")
    for i in (0, 1):  # each shot: the robots inside the regions of their own instant
        assert_drawn(shots[i], arms[i], appendages[i])
    assert_moved(shots[0], shots[1], [a | b for a, b in zip(arms[0], arms[1], strict=True)])
    for k in (0, 1):  # and at t = 3.5 s the arms are where the model puts them then, not at t = 0.3 s
        own = int((orange(shots[1]) & arms[1][k]).sum())
        stale = int((orange(shots[1]) & arms[0][k] & ~arms[1][k]).sum())
        assert own > 2 * stale, (own, stale)


# --- (a) the live viewer of a running compare ---------------------------------------------------


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_live_view_of_compare_in_a_browser(browser: Browser, robot: spacebot.SpaceRobot, tmp_path: Path) -> None:
    out = tmp_path / "compare"
    # quarter speed: the 3 s motion lasts 12 s of wall time, so both shots fall inside it even when the
    # browser is slow to connect and to draw on a loaded machine
    # --ideal: the plant is the robot the regions below are computed on (one virtual joint)
    args = [sys.executable, "-m", "spacebot.apps.cli", "compare", "--ideal", "--view", "--speed", "0.25",
            "--duration", "5", "--port", str(_free_port()), "--out", str(out), "--quiet"]  # fmt: skip
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = None
        assert proc.stdout is not None
        for line in proc.stdout:
            if line.startswith("viewer: open "):
                url = line.split()[2]
                break
        assert url and url.startswith("http://127.0.0.1:"), f"no viewer URL printed (got {url!r})"
        browser.page.goto(url)
        has_robots = "['rigid', 'simultaneous'].every(n => Object.keys(viewer.scene_tree.find(['meshcat', n, 'visuals']).children).length >= 10)"  # fmt: skip
        browser.wait_for(has_robots, "both robots")
        trail = (
            "viewer.scene_tree.find(['meshcat', '{}', 'trail', '<object>']).object.geometry.attributes.position.count"
        )
        shape = (VIEWPORT[1], VIEWPORT[0])
        projectors = [browser.projector(["meshcat", n]) for n in ("rigid", "simultaneous")]
        halves = [np.zeros(shape, dtype=bool), np.zeros(shape, dtype=bool)]
        halves[0][:, : shape[1] // 2] = halves[1][:, shape[1] // 2 :] = True  # (i) left, (ii) right
        shot1 = shot_with_robots(browser, halves)
        n1 = browser.eval(trail.format("simultaneous"))
        time.sleep(1.5)
        shot2 = shot_with_robots(browser, halves)
        n2 = browser.eval(trail.format("simultaneous"))
        for name, shot in (("live_1", shot1), ("live_2", shot2)):
            Image.fromarray(shot.astype(np.uint8)).save(tmp_path / f"{name}.png")
        assert n2 > n1 >= 2, "the end-point trail did not grow between the shots"
        assert proc.poll() is None, "the trial ended before the second shot: the test saw no live view"
        browser.close()  # the browser goes away mid-trial
        _, stderr = proc.communicate(timeout=TIMEOUT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, stderr
    assert "warning" not in stderr, stderr  # a browser leaving is not a viewer failure
    trials = [load_trial(out / f"{kind}.npz") for kind in ("rigid", "simultaneous")]
    for trial in trials:
        assert trial.complete and len(trial) == 2501
    # Where each robot may have been on screen: its links over the whole (logged) trial.
    regions = [robot_regions(p, robot, tr.q[::25], shape) for p, tr in zip(projectors, trials, strict=True)]
    arms, appendages = [r[0] for r in regions], [r[1] for r in regions]
    assert_drawn(shot1, arms, appendages)
    assert_drawn(shot2, arms, appendages)
    assert_moved(shot1, shot2, arms)


# --- (c) the 3-D servicer's exported HTML -------------------------------------------------------


def gold(img: np.ndarray) -> np.ndarray:
    """Pixels of the servicer bus's gold foil (0.85, 0.68, 0.25)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 110) & (g > 0.6 * r) & (g < 0.92 * r) & (b < 0.55 * r)


def box_corners(vm: ViewModel, q: np.ndarray, prefix: str) -> np.ndarray:
    """The corners of the box visuals whose names start with ``prefix`` (the panels), world frame."""
    data, geom_data = vm.model.createData(), vm.visual_model.createData()
    pin.framesForwardKinematics(vm.model, data, q)
    pin.updateGeometryPlacements(vm.model, data, vm.visual_model, geom_data)
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    out = [geom_data.oMg[k].act(signs[j] * g.geometry.halfSide) for k, g in enumerate(vm.visual_model.geometryObjects)
           if g.name.startswith(prefix) and hasattr(g.geometry, "halfSide") for j in range(8)]  # fmt: skip
    return np.array(out)


def test_orbit_servicer_html_shows_the_bus_panels_and_a_moving_arm(browser: Browser, tmp_path: Path) -> None:
    """The Panda servicer in the oblique 3-D view: the bus's gold and the panels' blue where the
    model puts them, the frame not blank, and the arm's meshes moving between two instants."""
    config = spacebot.with_overrides(spacebot.TrialConfig(), {"robot": "orbit-panda", "duration_s": 3.0})
    robot = spacebot.get_robot("orbit-panda")
    trial = spacebot.run_trial(config, robot=robot)
    path = export_html([trial], tmp_path / "orbit.html")
    vm = view_model_of_trial(trial)
    times = (0.3, 2.8)
    shape = (VIEWPORT[1], VIEWPORT[0])
    shots, arm_masks = [], []
    for i, t in enumerate(times):
        if i:
            browser.eval(f"window.location.hash = 't={t}'")
        else:
            browser.page.goto(f"{path.as_uri()}#t={t}")
        browser.wait_for(f"window.spacebotShown === {t}", f"the animation at t = {t}")
        project = browser.projector(["meshcat", trial.controller])
        q = trial.q[np.searchsorted(trial.t, t)]
        panel_mask = box_mask(project(box_corners(vm, q, "panel_")), shape, margin=10)
        arm = frame_points(robot, q, ("panda_link0", "panda_link4", robot.end_point_frame))
        arm_masks.append(box_mask(project(arm), shape, margin=40))
        deadline = time.monotonic() + TIMEOUT_S
        while True:  # retried while the software renderer fills the canvas
            img = browser.screenshot()
            img[:300, 1030:] = img[-1, 0]  # MeshCat's controls (their slider is blue): painted as background
            if int(blue(img).sum()) > 5000 or time.monotonic() > deadline:
                break
            time.sleep(0.5)
        Image.fromarray(img.astype(np.uint8)).save(tmp_path / f"orbit_t{t}.png")
        shots.append(img)
        n_blue, n_gold = int(blue(img).sum()), int(gold(img).sum())
        assert n_blue > 5000 and int((blue(img) & panel_mask).sum()) >= 0.97 * n_blue, (n_blue, "panels")
        assert n_gold > 5000, f"the bus is not drawn ({n_gold} gold px)"
        assert img.reshape(-1, 3).std(axis=0).max() > 20, "a blank frame"
        white = (img.min(axis=2) > 170) & arm_masks[-1]  # the Panda's white links
        assert int(white.sum()) >= 150, "the arm's meshes are not drawn where the model puts them"
    assert_moved(shots[0], shots[1], [arm_masks[0] | arm_masks[1]])
