"""The viewer without a browser: pacing, throttling, the scene, failure modes, replays and HTML export.

A real MeshCat server process is started (once per module where possible); clocks are faked
where the behaviour depends on time, except where the code reads the wall clock itself (a replay
paced by loop-rate-limiters, the CLI's real-time factor): those durations are held to bounds that
a loaded machine meets.
"""

from __future__ import annotations

import logging
import math
import re
import socket
import subprocess
import sys
import time
import warnings
from pathlib import Path

import loop_rate_limiters
import numpy as np
import pytest

import spacebot
from spacebot.apps.cli import main, real_time_factor_text
from spacebot.model.robot import DEFAULT_URDF
from spacebot.sim.trial import load_trial
from spacebot.viz.errors import RobotMismatch, ViewerError, ViewerWarning
from spacebot.viz.html import export_html
from spacebot.viz.live import LiveViewer, open_live_viewer
from spacebot.viz.model import (
    check_same_robot,
    desired_path,
    end_point_positions,
    robot_differences,
    view_model_of_robot,
    view_model_of_trial,
)
from spacebot.viz.pacing import RealTimePacer, rate_limiter
from spacebot.viz.replay import frame_indices, replay, replay_viewer
from spacebot.viz.server import MeshcatServer, visualizer, wait_for_browser
from tests.conftest import ideal_config


class FakeClock:
    """A clock that advances only when told to, and a sleep that advances it."""

    def __init__(self) -> None:
        self.now = 100.0
        self.slept: list[float] = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        self.slept.append(s)
        self.now += s


def short(duration: float, **overrides: object) -> spacebot.TrialConfig:
    return spacebot.with_overrides(ideal_config(), {"duration_s": duration, **overrides})


@pytest.fixture(scope="module")
def server() -> MeshcatServer:
    with MeshcatServer(port=7600) as s:
        yield s


@pytest.fixture(scope="module")
def two_trials(robot: spacebot.SpaceRobot) -> list[spacebot.Trial]:
    return [spacebot.run_trial(short(1.0, **{"controller.kind": k}), robot=robot) for k in ("rigid", "simultaneous")]


# --- pacing ---------------------------------------------------------------------------------


def test_rate_limiter_is_loop_rate_limiters_quiet_and_checked() -> None:
    rate = rate_limiter(50.0, name="replay")
    assert isinstance(rate, loop_rate_limiters.RateLimiter)
    assert rate.dt == pytest.approx(0.02) and rate.name == "replay" and not rate.warn
    for bad in (0.0, -30.0, math.nan, math.inf):
        with pytest.raises(spacebot.ParameterError, match="replay: frequency"):
            rate_limiter(bad, name="replay")


def test_real_time_pacer_holds_simulated_time_to_the_wall_clock() -> None:
    clock = FakeClock()
    pacer = RealTimePacer(2.0, tolerance_s=0.01, clock=clock, sleep=clock.sleep)
    start = clock.now
    for k in range(1, 1001):  # 2 s of simulated time in 2 ms steps, computed in no time
        pacer.wait(k * 0.002)
    assert clock.now - start == pytest.approx((1000 - 1) * 0.002 / 2.0, abs=0.011)  # speed 2: half the time
    assert len(clock.slept) < 1000 / 4  # sleeps about once per tolerance, not once per step
    # A simulation slower than real time is never slowed, and does not burst to catch up later.
    clock.now += 5.0
    before = len(clock.slept)
    pacer.wait(2.004)
    assert len(clock.slept) == before
    pacer.wait(2.2)  # paced again from where the simulation is: 0.196 s later at speed 2
    assert clock.slept[-1] == pytest.approx(0.098)
    unpaced = RealTimePacer(0.0, clock=clock, sleep=clock.sleep)
    unpaced.wait(100.0)
    assert not unpaced.paced and clock.slept[-1] == pytest.approx(0.098)


# --- the live viewer ------------------------------------------------------------------------


def test_viewer_throttles_to_the_display_rate_and_draws_the_last_state(
    server: MeshcatServer, robot: spacebot.SpaceRobot
) -> None:
    """Fed at 2500 Hz for one (fake) second, the viewer draws 30 frames, then the final state on close."""
    clock = FakeClock()
    vm = view_model_of_robot(robot)
    viewer = LiveViewer([("a", vm)], server=server, speed=0.0, display_rate_hz=30.0, clock=clock)
    observe = viewer.observer("a")
    q0 = robot.initial_configuration()
    qs = [q0.copy() for _ in range(2500)]
    for k, q in enumerate(qs):
        q[robot.arm_q[0]] += 0.2 * k / len(qs)
        observe(k * 4e-4, q)
        clock.now += 4e-4
    assert viewer.frames_drawn in (30, 31)
    viewer.close(stop_server=False)
    assert viewer.frames_drawn in (31, 32)  # close draws the last state fed
    trail = np.array(viewer.view("a").trail)
    assert np.allclose(trail[-1], end_point_positions(vm, qs[-1][None])[0])
    assert np.linalg.norm(trail[-1] - trail[0]) > 0.01  # the trail follows the end point


def test_viewer_fed_in_chunks_draws_interpolated_frames(server: MeshcatServer, robot: spacebot.SpaceRobot) -> None:
    """Fed once per 0.1 s (a compiled engine's chunks) at speed 1, it still draws 30 frames a second,
    each the configuration interpolated at its own time."""
    clock = FakeClock()
    vm = view_model_of_robot(robot)
    viewer = LiveViewer([("a", vm)], server=server, speed=1.0, clock=clock, sleep=clock.sleep)
    observe = viewer.observer("a")
    q0 = robot.initial_configuration()

    def q_at(t: float) -> np.ndarray:
        q = q0.copy()
        q[robot.arm_q[0]] += 0.5 * t  # joint 1 turns at 0.5 rad/s
        return q

    for k in range(11):
        observe(0.1 * k, q_at(0.1 * k))
    assert clock.now - 100.0 == pytest.approx(1.0, abs=0.011)  # paced to real time
    assert 29 <= viewer.frames_drawn <= 32  # not 11
    trail = np.array(viewer.view("a").trail)
    expected = end_point_positions(vm, np.array([q_at(t) for t in np.linspace(0, 1, 200)]))
    gaps = np.linalg.norm(trail[:, None, :] - expected[None], axis=2).min(axis=1)
    assert gaps.max() < 2e-3  # every frame lies on the robot's actual motion
    steps = np.linalg.norm(np.diff(trail, axis=0), axis=1)
    assert steps.max() < 2.0 * np.median(steps)  # evenly spaced: no jumps from chunk to chunk
    viewer.close(stop_server=False)


def test_live_trial_trail_ends_at_the_logged_end_point(server: MeshcatServer, robot: spacebot.SpaceRobot) -> None:
    """The viewer's model (from the URDF text) puts the end point where the loop logged it."""
    config = short(0.5)
    viewer = LiveViewer([("simultaneous", view_model_of_robot(robot))], server=server, speed=0.0)
    path = desired_path(config, robot)
    trial = spacebot.run_trial(config, robot=robot, observer=viewer.observer("simultaneous"))
    viewer.close(stop_server=False)
    trail = np.array(viewer.view("simultaneous").trail)
    assert np.allclose(trail[-1], trial.x_e[-1], atol=1e-9)
    assert np.allclose(path[0], trial.x_e_des[0], atol=1e-9)  # the desired path starts where the loop's does
    assert np.allclose(path[-1] - path[0], [0.2, 0.0, 0.0])  # x_f = 0.2 m along +x (Sec. IV.C)


def test_server_binds_loopback_and_skips_a_busy_port() -> None:
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    port = busy.getsockname()[1]
    try:
        with MeshcatServer(port=port) as s:
            assert s.address.port > port and port in s.address.busy_ports
            assert f"port {port} busy, using {s.address.port}" in s.address.describe()
            assert s.url == f"http://127.0.0.1:{s.address.port}/static/"
            if sys.platform.startswith("linux"):
                listening = _listening_addresses(s.address.port)
                assert listening == {"127.0.0.1"}, listening
    finally:
        busy.close()


def _listening_addresses(port: int) -> set[str]:
    """IPv4 and IPv6 addresses listening on ``port``, from /proc/net/tcp*."""
    found = set()
    for name in ("tcp", "tcp6"):
        path = Path("/proc/net") / name
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            addr, hexport = local.rsplit(":", 1)
            if state == "0A" and int(hexport, 16) == port:  # 0A: LISTEN
                if len(addr) == 8:
                    found.add(socket.inet_ntoa(bytes.fromhex(addr)[::-1]))
                else:
                    found.add("::" if set(addr) == {"0"} else addr)
    return found


def test_viewer_that_cannot_start_gives_one_warning(robot: spacebot.SpaceRobot) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        viewer = open_live_viewer([("a", view_model_of_robot(robot))], host="256.1.1.1", announce=print)
    assert viewer is None
    assert [w.category for w in caught] == [ViewerWarning]
    assert "cannot listen on 256.1.1.1" in str(caught[0].message)


def test_cli_trial_completes_when_the_viewer_cannot_start(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["trial", "--view", "--host", "256.1.1.1", "--duration", "0.3", "--out", str(tmp_path), "--quiet"]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert err.count("spacebot: warning:") == 1 and "no viewer" in err
    trial = load_trial(tmp_path / "simultaneous.npz")
    assert trial.complete and len(trial) == 151


def test_viewer_dying_mid_trial_gives_one_warning_and_an_intact_log(robot: spacebot.SpaceRobot, tmp_path: Path) -> None:
    own = MeshcatServer(port=7650)
    viewer = LiveViewer([("simultaneous", view_model_of_robot(robot))], server=own, speed=0.0)
    observe = viewer.observer("simultaneous")

    def observer(t: float, q: np.ndarray) -> None:
        if t >= 0.2 and own.alive():
            own.process.kill()
            own.process.wait()
        observe(t, q)

    config = short(0.6)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        trial = spacebot.run_trial(config, robot=robot, observer=observer)
        viewer.close()
    assert [w.category for w in caught] == [ViewerWarning]
    assert "the viewer stopped at t = 0.2" in str(caught[0].message)
    assert viewer.failed and not viewer.pacer.paced
    reference = spacebot.run_trial(config, robot=robot)
    assert trial.complete and len(trial) == config.n_steps + 1
    assert np.array_equal(trial.q, reference.q)  # the viewer never touched the simulation
    again = load_trial(trial.save(tmp_path / "t.npz"))
    assert np.array_equal(again.q, trial.q)


# --- --open without a browser -----------------------------------------------------------------


def test_waiting_for_a_browser_that_never_comes_leaves_the_server_taking_commands(server: MeshcatServer) -> None:
    """meshcat's server takes no command while a ``wait`` is unanswered: a wait that times out is answered."""
    import meshcat.geometry as g

    vis = visualizer(server.address.zmq_url, server.address.web_url, timeout_s=2.0)
    try:
        assert wait_for_browser(server.address, 0.2) is False
        vis["probe"].set_object(g.Box([0.01, 0.01, 0.01]))  # raised zmq's Again after the timeout when wedged
        vis["probe"].set_transform(np.eye(4))
        vis["probe"].delete()
        assert wait_for_browser(server.address, 0.2) is False  # and again
        vis["probe"].set_transform(np.eye(4))
    finally:
        vis.window.close()


class ViewerAtClose:
    """Records, for every LiveViewer that closes, whether it was still drawing and its server still serving."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.states: list[tuple[str | None, bool, int]] = []
        close = LiveViewer.close

        def recording_close(viewer: LiveViewer, **kwargs: bool | None) -> None:
            self.states.append((viewer.failed, viewer.server.alive(), viewer.frames_drawn))
            close(viewer, **kwargs)

        monkeypatch.setattr(LiveViewer, "close", recording_close)


def test_cli_open_without_a_browser_says_so_at_once_and_serves_the_whole_trial(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """No browser to open: one line with the URL before the trial starts, no waiting, the viewer alive to the end."""
    import spacebot.sim.run

    opened: list[str] = []

    def no_browser(url: str, new: int = 0, autoraise: bool = True) -> bool:
        opened.append(url)
        return False

    monkeypatch.setattr("webbrowser.open", no_browser)
    monkeypatch.setattr("spacebot.viz.live.wait_for_browser", lambda *a: pytest.fail("waited for no browser"))
    before_trial: list[str] = []
    run_trial = spacebot.sim.run.run_trial

    def trial_after_reading_stderr(*args: object, **kwargs: object) -> spacebot.Trial:
        before_trial.append(capsys.readouterr().err)
        return run_trial(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(spacebot.sim.run, "run_trial", trial_after_reading_stderr)
    at_close = ViewerAtClose(monkeypatch)
    args = ["trial", "--view", "--open", "--speed", "0", "--port", "7700", "--duration", "0.3", "--out", str(tmp_path)]
    with warnings.catch_warnings():
        warnings.simplefilter("error", ViewerWarning)
        assert main([*args, "--quiet"]) == 0
    (url,) = opened
    (err,) = before_trial
    assert err.strip() == f"no browser to open here: open {url} by hand (served until the run ends)"
    assert "warning" not in capsys.readouterr().err
    ((failed, alive, frames),) = at_close.states
    assert failed is None and alive and frames > 0
    assert load_trial(tmp_path / "simultaneous.npz").complete


@pytest.mark.slow
def test_cli_open_with_a_browser_that_never_connects_keeps_the_viewer(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A browser command that starts but never connects (``BROWSER=true``): after the wait, the line with the URL,
    and the viewer draws the whole trial (it used to stop at its first frame, the server deaf after the wait)."""
    monkeypatch.setattr("webbrowser.open", lambda url, new=0, autoraise=True: True)
    monkeypatch.setattr("spacebot.viz.live.BROWSER_WAIT_S", 0.3)
    at_close = ViewerAtClose(monkeypatch)
    args = ["trial", "--view", "--open", "--speed", "0", "--port", "7710", "--duration", "0.3", "--out", str(tmp_path)]
    with warnings.catch_warnings():
        warnings.simplefilter("error", ViewerWarning)
        assert main([*args, "--quiet"]) == 0
    err = capsys.readouterr().err
    assert re.fullmatch(r"no browser connected within 0\.3 s: open http://127\.0\.0\.1:\d+/static/ by hand "
                        r"\(served until the run ends\)\n", err), err  # fmt: skip
    ((failed, alive, frames),) = at_close.states
    assert failed is None and alive and frames > 0


def _frames_received(ws_url: str, proc: subprocess.Popen[str], timeout_s: float = 60.0) -> int:
    """How many messages a browser's websocket at ``ws_url`` receives while the process ``proc`` runs."""
    import asyncio

    from tornado.websocket import websocket_connect

    async def browse() -> int:
        ws = await websocket_connect(ws_url)
        received = 0
        deadline = time.monotonic() + timeout_s
        while proc.poll() is None and time.monotonic() < deadline:
            try:
                message = await asyncio.wait_for(ws.read_message(), 0.5)
            except asyncio.TimeoutError:
                continue
            if message is None:
                break
            received += 1
        ws.close()
        return received

    return asyncio.run(browse())


@pytest.mark.slow
def test_cli_trial_streams_to_a_browser_opened_by_hand_after_no_browser_was_found(tmp_path: Path) -> None:
    """``trial --view --open`` where no browser can be opened (``BROWSER=false``): a browser opened by hand once the
    URL is shown gets the trial's frames, and the trial, paced at half speed, says it ran slower than real time."""
    import os
    import subprocess

    args = ["trial", "--view", "--open", "--speed", "0.5", "--duration", "1.5", "--port", "7720", "--quiet"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "spacebot.apps.cli", *args, "--out", str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "BROWSER": "false"},
    )
    try:
        assert proc.stderr is not None
        line = next(line for line in proc.stderr if "by hand" in line)
        assert line.startswith("no browser to open here: open http://127.0.0.1:")
        ws_url = line.split()[6].replace("http://", "ws://").replace("/static/", "/")

        received = _frames_received(ws_url, proc)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "warning" not in err, err
    assert received > 30 * 10  # a second and more of frames, each the placement of every link
    (slower,) = re.findall(r"simulated in [\d.]+ s \((\d+\.\d)x slower than real time\)", out)
    assert float(slower) >= 1.9  # paced at half speed: 1.5 s took at least 3 s


@pytest.mark.parametrize(
    ("simulated_s", "elapsed_s", "text"),
    [
        (10.0, 0.3, "33x real time"),
        (10.0, 3.1, "3.2x real time"),
        (10.0, 10.2, "1.0x real time"),
        (3.0, 5.1, "1.7x slower than real time"),
        (10.0, 31.0, "3.1x slower than real time"),
        (10.0, 250.0, "25x slower than real time"),
    ],
)
def test_real_time_factor_text(simulated_s: float, elapsed_s: float, text: str) -> None:
    """How fast a run was, both ways, never "0x": two significant digits below 10."""
    assert real_time_factor_text(simulated_s, elapsed_s) == text


# --- which robot a log belongs to -----------------------------------------------------------


def test_log_from_a_different_robot_is_a_clear_error(two_trials: list[spacebot.Trial], tmp_path: Path) -> None:
    trial = two_trials[1]
    text = DEFAULT_URDF.read_text()
    check_same_robot(trial, text)  # the robot it was simulated with
    recoloured = text.replace('rgba="0.95 0.55 0.1 1.0"', 'rgba="0.1 0.8 0.1 1.0"')
    assert recoloured != text and robot_differences(text, recoloured) == []  # visuals do not matter
    longer = re.sub(r'(<joint name="arm_joint2".*?<origin xyz=")0.12 ', r"\g<1>0.15 ", text, count=1, flags=re.DOTALL)
    assert longer != text
    other = tmp_path / "other_robot.urdf"
    other.write_text(longer)
    with pytest.raises(RobotMismatch, match=r"different robot than other_robot.urdf: joint 'arm_joint2' is placed"):
        view_model_of_trial(trial, other)
    assert main(["view", str(trial.save(tmp_path / "log.npz")), "--urdf", str(other), "--html", "x.html"]) == 2
    heavier = text.replace('<mass value="0.555"/>', '<mass value="0.6"/>')
    assert any("weighs 0.555 kg vs 0.6 kg" in d for d in robot_differences(text, heavier))
    # A log without its URDF is checked against the default robot by its joints and q.
    planar = spacebot.run_trial(short(0.1, root="planar"))
    bare = spacebot.Trial(**{**planar.__dict__, "meta": spacebot.TrialMeta(root="free-flyer")})
    with pytest.raises(RobotMismatch, match="does not fit"):
        view_model_of_trial(bare)


# --- replays and the HTML animation -----------------------------------------------------------


def test_frame_indices_subsample_to_the_rate() -> None:
    t = np.arange(0, 5001) * 0.002
    idx = frame_indices(t, 30.0)
    assert idx[0] == 0 and idx[-1] == 5000
    assert np.allclose(np.diff(t[idx][:-1]), 1 / 30, atol=0.002)


def test_replay_draws_every_trial_at_each_frame(server: MeshcatServer, two_trials: list[spacebot.Trial]) -> None:
    viewer = replay_viewer(two_trials, server=server)
    times: list[float] = []
    frames = replay(viewer, two_trials, speed=0.0, rate_hz=30.0, on_frame=times.append)
    viewer.close(stop_server=False)
    assert frames == len(times) == math.ceil(1.0 * 30) + 1 and times[-1] == pytest.approx(1.0)
    for name, trial in zip(("rigid", "simultaneous"), two_trials, strict=True):
        trail = np.array(viewer.view(name).trail)
        assert len(trail) == frames and np.allclose(trail[-1], trial.x_e[-1], atol=1e-9)


def test_paced_replay_takes_its_simulated_time_over_speed(
    server: MeshcatServer, two_trials: list[spacebot.Trial], caplog: pytest.LogCaptureFixture
) -> None:
    """At speed 2 and 30 frames/s the 1 s trials play in 16 frames over 15 periods (0.5 s of wall time);
    a frame that stalls for 0.2 s delays the rest, not catching up in a burst, and is not logged as late."""
    viewer = replay_viewer(two_trials, server=server)
    times: list[float] = []
    stall_s = 0.2

    def on_frame(t: float) -> None:
        times.append(t)
        if len(times) == 5:
            time.sleep(stall_s)

    library_log = logging.getLogger("loop_rate_limiters")  # it does not propagate to the root logger
    library_log.addHandler(caplog.handler)
    try:
        start = time.perf_counter()
        frames = replay(viewer, two_trials, speed=2.0, rate_hz=30.0, on_frame=on_frame)
        elapsed = time.perf_counter() - start
    finally:
        library_log.removeHandler(caplog.handler)
        viewer.close(stop_server=False)
    assert frames == len(times) == 16 and np.allclose(np.diff(times), 2 / 30) and times[-1] == pytest.approx(1.0)
    # at least 15 periods plus the stall less the one period it overlaps; generous above: a loaded machine
    assert 1.0 / 2.0 + stall_s - 1 / 30 <= elapsed < 2 * (1.0 / 2.0 + stall_s), elapsed
    assert not caplog.records, [r.getMessage() for r in caplog.records]


def test_html_export_is_self_contained(server: MeshcatServer, two_trials: list[spacebot.Trial], tmp_path: Path) -> None:
    path = export_html(two_trials, tmp_path / "anim.html", server=server)
    html = path.read_text()
    assert "var viewer = new MeshCat.Viewer" in html and "spacebotDuration" in html
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)  # nothing fetched from a network
    assert "<title>" in html and "(i) rigid vs. (ii) simultaneous" in html
    with pytest.raises(ViewerError, match="at least one trial"):
        export_html([], tmp_path / "none.html", server=server)


def test_cli_view_writes_html(
    two_trials: list[spacebot.Trial], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = two_trials[0].save(tmp_path / "rigid.npz")
    assert main(["view", str(log), "--html", str(tmp_path / "x.html")]) == 0
    assert "x.html#t=2.5 opens it paused" in capsys.readouterr().out
    assert (tmp_path / "x.html").stat().st_size > 500_000  # MeshCat's viewer is inlined


def test_cli_says_which_port_it_took(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    port = busy.getsockname()[1]
    try:
        args = ["trial", "--view", "--speed", "0", "--port", str(port), "--duration", "0.2", "--out", str(tmp_path)]
        assert main([*args, "--quiet"]) == 0
    finally:
        busy.close()
    out = capsys.readouterr().out
    assert re.search(rf"viewer: open http://127\.0\.0\.1:\d+/static/ \(port {port} busy, using \d+\)", out), out
    assert load_trial(tmp_path / "simultaneous.npz").complete


@pytest.mark.slow
def test_cli_replay_streams_to_a_connected_browser(two_trials: list[spacebot.Trial], tmp_path: Path) -> None:
    """``spacebot view LOG`` waits for a browser, then streams every frame to it."""
    import subprocess

    log = two_trials[1].save(tmp_path / "simultaneous.npz")
    port = 7680
    proc = subprocess.Popen(
        [sys.executable, "-m", "spacebot.apps.cli", "view", str(log), "--speed", "0", "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        url = next(line.split()[2] for line in proc.stdout if line.startswith("viewer: open "))
        ws_url = url.replace("http://", "ws://").replace("/static/", "/")

        received = _frames_received(ws_url, proc)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    frames = math.ceil(1.0 * 30) + 1
    assert f"replayed {frames} frames" in out
    assert received > frames * 10  # every frame sends the placement of each link (and the trail)


# --- the 3-D servicer -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def orbit_trial() -> spacebot.Trial:
    return spacebot.run_trial(short(0.3, robot="orbit-panda"))


def test_orbit_scene_loads_the_arm_meshes_and_frames_the_robot(
    server: MeshcatServer, orbit_trial: spacebot.Trial, robot: spacebot.SpaceRobot
) -> None:
    """The log's URDF names its meshes package://example-robot-data/...: every one is found, the
    robot is viewed obliquely with its whole extent inside the camera's view, and the live
    viewer puts the end point where the loop logged it."""
    from spacebot.model.meshes import resolve_mesh_path
    from spacebot.model.orbit import mesh_filenames
    from spacebot.viz.scene import scene_layout

    vm = view_model_of_trial(orbit_trial)
    visual_meshes = [g.meshPath for g in vm.visual_model.geometryObjects if g.meshPath.endswith(".dae")]
    wanted = {str(resolve_mesh_path(f)) for f in mesh_filenames(vm.urdf_text) if "/visual/" in f}
    assert len(visual_meshes) >= 10 and set(visual_meshes) == wanted  # the Panda's links, hand and fingers
    assert all(Path(m).is_file() for m in visual_meshes)
    assert not vm.planar and view_model_of_robot(robot).planar
    layout = scene_layout([vm, vm])
    assert layout.oblique and layout.eye_m[2] > 0 and layout.eye_m[1] < 0  # from -y and above
    assert not scene_layout([view_model_of_robot(robot)]).oblique  # the paper robot keeps its top view
    # every corner of both robots' boxes lies inside the camera's field of view (16:9 window)
    lo, hi = vm.extent_m()
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    forward = -layout.eye_m / np.linalg.norm(layout.eye_m)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tan_v = math.tan(math.radians(layout.fov_deg / 2))
    for offset in layout.offsets:
        rel = corners + offset - layout.eye_m
        depth = rel @ forward
        assert np.all(depth > 0)
        assert np.all(np.abs(rel @ up) / depth < tan_v) and np.all(np.abs(rel @ right) / depth < tan_v * 16 / 9)
    viewer = LiveViewer([("simultaneous", vm)], server=server, speed=0.0)
    for t, q in zip(orbit_trial.t[::10], orbit_trial.q[::10], strict=True):
        viewer.observer("simultaneous")(float(t), q)
    viewer.observer("simultaneous")(float(orbit_trial.t[-1]), orbit_trial.q[-1])
    viewer.close(stop_server=False)
    assert np.allclose(viewer.view("simultaneous").trail[-1], orbit_trial.x_e[-1], atol=1e-9)


@pytest.mark.slow
def test_cli_view_writes_html_of_an_orbit_trial(
    orbit_trial: spacebot.Trial, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The HTML animation of a servicer's trial inlines every mesh of the arm: it plays offline."""
    log = orbit_trial.save(tmp_path / "orbit.npz")
    assert main(["view", str(log), "--html", str(tmp_path / "orbit.html")]) == 0
    assert "orbit.html" in capsys.readouterr().out
    html = (tmp_path / "orbit.html").read_text()
    meshes = [g.meshPath for g in view_model_of_trial(orbit_trial).visual_model.geometryObjects if g.meshPath.endswith(".dae")]  # fmt: skip
    inlined = _inlined_meshes(html)
    assert len(inlined) == len(meshes)
    assert sorted(inlined) == sorted(Path(m).read_text() for m in meshes)  # each mesh file, whole
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)


def _inlined_meshes(html: str) -> list[str]:
    """The mesh files (COLLADA text) among the MeshCat commands inlined in a static HTML page."""
    import base64

    import umsgpack

    found: list[str] = []

    def walk(x: object) -> None:
        if isinstance(x, dict):
            if x.get("format") == "dae" and isinstance(x.get("data"), str):
                found.append(x["data"])
            for v in x.values():
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)

    for blob in re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"\)', html):
        walk(umsgpack.unpackb(base64.b64decode(blob)))
    return found
