"""Running the trials of a command: one after the other, or side by side in the live viewer; a progress bar; the
log saved, or on Ctrl-C and divergence the partial log kept beside a finished one."""

from __future__ import annotations

import argparse
import ipaddress
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from spacebot.apps._warnings import warnings_as_lines
from spacebot.apps.cli._options import load_robot
from spacebot.apps.cli._output import warn
from spacebot.errors import SpacebotError


def partial_log_path(path: Path) -> Path:
    """Where the partial log of a failed trial goes: ``path`` itself, unless ``path`` holds a complete
    log (a finished earlier run), which is kept; then ``NAME.partial.npz`` beside it."""
    from spacebot.sim.trial import read_trial_meta

    if not path.exists():
        return path
    try:
        complete = read_trial_meta(path).complete
    except SpacebotError:
        complete = False  # not a readable log: nothing finished to keep
    return path.with_name(f"{path.stem}.partial{path.suffix}") if complete else path


def tracked_names(names: Sequence[str]) -> list[str]:
    """The files a run may leave in its folder: ``names`` and, for each log, the partial log of a failed trial
    that may go beside it (:func:`partial_log_path`), for the folder's manifest."""
    logs = [Path(name) for name in names if name.endswith(".npz")]
    return [*names, *(f"{p.stem}.partial{p.suffix}" for p in logs)]


def save_partial(trial: Any, path: Path) -> str:
    """Save the partial log of a failed trial (see :func:`partial_log_path`); says where, for the message."""
    target = partial_log_path(path)
    trial.save(target)
    where = f"the partial log ({len(trial)} samples) is in {target}"
    if target != path:
        where += f"; the complete log of an earlier run is kept in {path}"
    return where


@contextmanager
def progress_bar(label: str, quiet: bool, position: int = 0) -> Iterator[Callable[[int, int], None] | None]:
    """A tqdm bar that appears only for runs longer than a second."""
    if quiet:
        yield None
        return
    from tqdm import tqdm

    bar: Any = None

    def update(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(
                total=total, desc=label, unit="step", delay=1.0, leave=False, dynamic_ncols=True, position=position
            )
        bar.update(done - bar.n)  # tqdm's own pacing: nothing before its delay, at most a few redraws a second

    try:
        yield update
    finally:
        if bar is not None:
            bar.close()


def real_time_factor_text(simulated_s: float, elapsed_s: float) -> str:
    """How fast a run of ``simulated_s`` took ``elapsed_s`` of wall-clock time: ``"36x real time"``, ``"2.5x real
    time"``, or below real time ``"3.2x slower than real time"`` (two significant digits below 10)."""
    if not elapsed_s > 0.0:
        return "too fast to time"
    factor = simulated_s / elapsed_s
    if round(factor, 1) >= 1.0:
        return f"{factor:.0f}x real time" if factor >= 9.95 else f"{factor:.1f}x real time"
    if not factor > 0.0:
        return "no simulated time"
    slower = 1.0 / factor
    return f"{slower:.0f}x slower than real time" if slower >= 9.95 else f"{slower:.1f}x slower than real time"


def run_and_save(
    config: Any,
    path: Path,
    label: str,
    quiet: bool,
    *,
    robot: Any = None,
    robots: Any = None,
    observer: Callable[[float, Any], None] | None = None,
    position: int = 0,
    engine: str | None = None,
) -> Any:
    """Run one trial on ``engine`` (None: :func:`spacebot.run_trial`'s choice); on Ctrl-C or divergence save what
    was logged, then re-raise."""
    from spacebot.sim.run import run_trial
    from spacebot.sim.trial import TrialDiverged, TrialInterrupted

    start = time.perf_counter()
    with progress_bar(label, quiet, position) as progress:
        try:
            trial = run_trial(config, engine=engine, robot=robot, robots=robots, progress=progress, observer=observer)
        except TrialInterrupted as exc:
            if exc.trial.complete:  # stopped after its last step: the finished log is saved as it would have been
                exc.trial.save(path)
                print(f"interrupted after the trial finished: its log is in {path}", file=sys.stderr)
            else:
                print(f"interrupted: {save_partial(exc.trial, path)}", file=sys.stderr)
            raise
        except TrialDiverged as exc:
            raise SpacebotError(f"{exc} ({save_partial(exc.trial, path)})") from None
    trial.save(path)
    elapsed = time.perf_counter() - start
    speed = real_time_factor_text(config.duration_s, elapsed)
    print(f"{label}: {config.duration_s:g} s simulated in {elapsed:.1f} s ({speed}) -> {path}")
    return trial


def viewer_warnings() -> Any:
    """Show each :class:`spacebot.viz.errors.ViewerWarning` as one ``spacebot: warning:`` line on stderr."""
    from spacebot.viz.errors import ViewerWarning

    return warnings_as_lines(ViewerWarning)


@contextmanager
def live_viewer(args: argparse.Namespace, jobs: list[tuple[str, Any, Any]]) -> Iterator[Any]:
    """A live viewer of the plants of ``jobs`` ((name, config, the trial's robots, :class:`~spacebot.sim.robots.TrialRobots`)),
    or None without --view.

    A viewer that cannot start gives one warning and None: the trials run without it. With --open, a browser
    that cannot be opened (or does not connect within BROWSER_WAIT_S) gives one line with the URL to open by
    hand; the viewer serves it for the whole run all the same.
    """
    if not getattr(args, "view", False):
        yield None
        return
    from spacebot.viz import live
    from spacebot.viz.live import open_live_viewer
    from spacebot.viz.model import desired_path, view_model_of_robot

    viewer = open_live_viewer(  # the robot drawn is the plant (the beam's chain): the trials report its q
        [(name, view_model_of_robot(robots.plant)) for name, config, robots in jobs],
        paths={name: desired_path(config, robots.model) for name, config, robots in jobs},
        speed=args.speed,
        host=args.host,
        port=args.port,
    )
    try:
        if viewer is not None and args.open:
            wait_s = live.BROWSER_WAIT_S
            why = {
                "no browser": "no browser to open here",
                "not connected": f"no browser connected within {wait_s:g} s",
            }
            outcome = viewer.open_browser(wait_s=wait_s)
            if outcome in why:
                print(f"{why[outcome]}: open {viewer.url} by hand (served until the run ends)", file=sys.stderr)
        yield viewer
    finally:
        if viewer is not None:
            viewer.close()


def run_concurrently(jobs: list[dict[str, Any]]) -> list[Any]:
    """Run ``run_and_save(**job)`` for every job in its own thread, in step; Ctrl-C stops them all.

    Each job's observer is wrapped so that an interrupt in the main thread raises
    KeyboardInterrupt inside every trial, which saves its partial log as usual.
    """
    stop = threading.Event()
    results: list[Any] = [None] * len(jobs)
    errors: list[BaseException | None] = [None] * len(jobs)

    def stoppable(observer: Callable[[float, Any], None] | None) -> Callable[[float, Any], None]:
        def observe(t: float, q: Any) -> None:
            if stop.is_set():
                raise KeyboardInterrupt
            if observer is not None:
                observer(t, q)

        return observe

    def work(i: int, job: dict[str, Any]) -> None:
        try:
            results[i] = run_and_save(**{**job, "observer": stoppable(job.get("observer"))})
        except BaseException as exc:
            errors[i] = exc

    threads = [threading.Thread(target=work, args=(i, job), daemon=True) for i, job in enumerate(jobs)]
    for thread in threads:
        thread.start()
    try:
        for thread in threads:
            while thread.is_alive():
                thread.join(timeout=0.1)
    except KeyboardInterrupt:
        stop.set()
        for thread in threads:
            thread.join()
        raise
    for exc in errors:
        if exc is not None:
            raise exc
    return results


def viewer_host_warning(host: str) -> str | None:
    """The warning for a viewer bound to a ``host`` other machines may reach (it has no authentication).

    None for a loopback address, and for a name that does not resolve (the viewer then cannot start
    and says so); a name is looked up, and warned about if any of its addresses is not loopback.
    """
    try:
        addresses = {ipaddress.ip_address(host)}
    except ValueError:
        try:
            addresses = {ipaddress.ip_address(str(info[4][0]).split("%")[0]) for info in socket.getaddrinfo(host, None)}
        except (OSError, UnicodeError, ValueError):
            return None
    if all(address.is_loopback for address in addresses):
        return None
    return (
        f"the viewer listens on {host}, which other machines may reach, and it has no authentication: "
        "anyone who can reach its port can watch the robot; use --host 127.0.0.1 (the default) "
        "unless the network is trusted"
    )


def warn_about_host(args: argparse.Namespace) -> None:
    message = viewer_host_warning(str(args.host))
    if message is not None:
        warn(message)


def run_all(
    args: argparse.Namespace, jobs: list[tuple[str, Any, Path, str]], robot: Any
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run the trials ``jobs`` ((name, config, log path, label)): one after the other with the controller's
    model ``robot``, or, with --view, side by side in the viewer and in step (each on a robot of its own). Returns
    ({name: trial}, {name: its robots}): each trial's robots (:func:`spacebot.sim.robots.trial_robots`) are built
    once, and the viewer, the trial and the clearance read them."""
    from spacebot.sim.robots import trial_robots

    if not args.view:
        built = {name: trial_robots(config, robot) for name, config, *_ in jobs}
        trials = {
            name: run_and_save(config, path, label, args.quiet, robots=built[name], engine=args.engine)
            for name, config, path, label in jobs
        }
        return trials, built
    warn_about_host(args)
    built = {name: trial_robots(config, load_robot(config)) for name, config, *_ in jobs}
    with viewer_warnings(), live_viewer(args, [(name, config, built[name]) for name, config, *_ in jobs]) as viewer:
        work = [
            dict(config=config, path=path, label=label, quiet=args.quiet, robots=built[name],
                 observer=viewer.observer(name) if viewer is not None else None, position=i, engine=args.engine)
            for i, (name, config, path, label) in enumerate(jobs)
        ]  # fmt: skip
        trials = dict(zip([name for name, *_ in jobs], run_concurrently(work), strict=True))
    return trials, built


def shaper_line(config: Any, robot: Any) -> str | None:
    """The input shaper of a ``shaped`` trial in one line, with where its move ends; None for other laws."""
    from spacebot.sim.shaping import shaper_for

    shaper = shaper_for(config, robot)
    return None if shaper is None else shaper.describe(config.trajectory.duration_s)
