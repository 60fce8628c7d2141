"""The ``spacebot`` command line: ``report``, ``trial``, ``compare``, ``view``."""

from __future__ import annotations

import argparse
import importlib
import io
import ipaddress
import json
import os
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from spacebot.apps._warnings import warnings_as_lines
from spacebot.apps.command import run_command
from spacebot.errors import SpacebotError
from spacebot.files import write_text_atomic
from spacebot.run_folder import check_output_folder, run_folder
from spacebot.sim.sensors import SENSOR_PRESET_NAMES

DEFAULT_OUT = Path("runs")
PLUGGED_COMMANDS: tuple[str, ...] = (
    "spacebot.apps.cli_sweep",
    "spacebot.apps.cli_robots",
    "spacebot.apps.cli_bench",
    "spacebot.apps.cli_stability",
)
"""Modules whose ``add_commands(subparsers)`` adds more commands (one module per command group)."""


def _add_trial_options(p: argparse.ArgumentParser, *, controller: bool) -> None:
    if controller:
        from typing import get_args

        from spacebot.sim.config import ControllerKind

        p.add_argument(
            "--controller",
            choices=list(get_args(ControllerKind)),
            default=None,
            help="control law: rigid (eq. 25), simultaneous (eq. 18), suppression (eq. 17 alone: the arm moves only to "
            "damp the appendage, with no end-point task, so nothing bounds its self-motion and it drifts at its rate "
            "limit; for studying eq. 15's damping, not for moving the end point), shaped (eq. 25 on the input-shaped "
            "profile), reactionless (reaction null-space control) (default: the config's, simultaneous)",
        )
    _add_config_options(p)
    p.add_argument(
        "--engine",
        choices=["compiled", "python"],
        default=None,
        help="the loop that runs the trials: compiled (the C++ loop) or python (the readable reference, which an "
        "edit of spacebot's Python takes effect in) (default: compiled where it supports the trial, else python)",
    )
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="output folder (default: runs/<command>)")
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar and no metrics table (warnings and errors still show)"
    )
    _add_view_options(p, live=True)


def _add_config_options(p: argparse.ArgumentParser) -> None:
    """The options that make a trial's config (:func:`_config_from`): --robot, --ideal, --config, --duration,
    --sensors, --set."""
    p.add_argument(
        "--robot",
        default=None,
        metavar="NAME",
        help="robot: a name from `spacebot robots` (paper, orbit-panda, orbit-ur5) or a .urdf file with its "
        "companion; its defaults (the paper's: its experiment as the paper ran it; a servicer's: its gains and path) "
        "apply under --ideal, --config and --set (default: the config's, paper)",
    )
    p.add_argument(
        "--ideal",
        action="store_true",
        help="the idealised case: plant = the controller's model (one virtual joint), ideal servo, ideal sensors; "
        "applied over the robot's defaults, under --config and --set (default: the experiment as the paper ran it: "
        "beam plant, a geared servo's velocity loop, lab sensors)",
    )
    p.add_argument(
        "--config",
        type=Path,
        default=None,
        metavar="FILE|NAME",
        help="a TOML file with a trial config, or a shipped one by name (paper: the paper's experiment (ii))",
    )
    p.add_argument(
        "--duration", type=float, default=None, metavar="S", help="trial length in seconds (default: the robot's, 10)"
    )
    p.add_argument(
        "--sensors",
        choices=SENSOR_PRESET_NAMES,
        default=None,
        help="sensor preset (default: the robot's: lab for the paper's experiment, ideal with --ideal)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override any config value, e.g. --set controller.D_c=2.0 --set estimator.cutoff_hz=8 (repeatable)",
    )


def _add_view_options(p: argparse.ArgumentParser, *, live: bool) -> None:
    g = p.add_argument_group("viewer (MeshCat, in the browser)")
    if live:
        g.add_argument("--view", action="store_true", help="show the robot(s) moving in a browser while the trial runs")
    g.add_argument(
        "--speed",
        type=float,
        default=1.0,
        metavar="S",
        help="simulated seconds per wall-clock second while viewing; 0: as fast as possible (default: %(default)s)",
    )
    g.add_argument(
        "--host", default="127.0.0.1", help="address the viewer listens on (default: %(default)s; 0.0.0.0: all)"
    )
    g.add_argument(
        "--port",
        type=int,
        default=7000,
        help="first port tried for the viewer; busy ports are skipped (default: %(default)s)",
    )
    g.add_argument("--open", action="store_true", help="open the viewer in the local browser (and wait for it)")


def _config_from(args: argparse.Namespace, **fixed: Any) -> Any:
    """The trial config of the command line: the robot's defaults (:func:`spacebot.sim.config.robot_config`;
    the robot named anywhere: --robot, the file, --set robot=...; the paper's by default: its experiment as
    the paper ran it), then --ideal's :data:`~spacebot.sim.config.IDEAL_OVERRIDES`, then the file's keys,
    the options and ``--set``, the later winning."""
    from spacebot.examples import resolve_example
    from spacebot.sim.config import (
        IDEAL_OVERRIDES,
        flatten,
        parse_override,
        read_config_data,
        robot_config,
        with_overrides,
    )

    data = read_config_data(resolve_example(args.config)) if args.config else {}
    overrides: dict[str, Any] = flatten(data)
    if getattr(args, "robot", None) is not None:
        overrides["robot"] = args.robot
    if getattr(args, "controller", None):
        overrides["controller.kind"] = args.controller
    if args.duration is not None:
        overrides["duration_s"] = args.duration
    if args.sensors:
        overrides["sensors.preset"] = args.sensors
    overrides.update(parse_override(o) for o in args.overrides)
    overrides.update(fixed)
    robot = overrides.get("robot", "")
    config = robot_config(robot if isinstance(robot, str) else "")  # a robot that is not a name: refused below
    if getattr(args, "ideal", False):
        config = with_overrides(config, dict(IDEAL_OVERRIDES))
    return with_overrides(config, overrides)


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


def _save_partial(trial: Any, path: Path) -> str:
    """Save the partial log of a failed trial (see :func:`partial_log_path`); says where, for the message."""
    target = partial_log_path(path)
    trial.save(target)
    where = f"the partial log ({len(trial)} samples) is in {target}"
    if target != path:
        where += f"; the complete log of an earlier run is kept in {path}"
    return where


@contextmanager
def _progress_bar(label: str, quiet: bool, position: int = 0) -> Iterator[Callable[[int, int], None] | None]:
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


def _run_and_save(
    config: Any,
    path: Path,
    label: str,
    quiet: bool,
    *,
    robot: Any = None,
    observer: Callable[[float, Any], None] | None = None,
    position: int = 0,
    engine: str | None = None,
) -> Any:
    """Run one trial on ``engine`` (None: :func:`spacebot.run_trial`'s choice); on Ctrl-C or divergence save what
    was logged, then re-raise."""
    from spacebot.sim.run import run_trial
    from spacebot.sim.trial import TrialDiverged, TrialInterrupted

    start = time.perf_counter()
    with _progress_bar(label, quiet, position) as progress:
        try:
            trial = run_trial(config, engine=engine, robot=robot, progress=progress, observer=observer)
        except TrialInterrupted as exc:
            if exc.trial.complete:  # stopped after its last step: the finished log is saved as it would have been
                exc.trial.save(path)
                print(f"interrupted after the trial finished: its log is in {path}", file=sys.stderr)
            else:
                print(f"interrupted: {_save_partial(exc.trial, path)}", file=sys.stderr)
            raise
        except TrialDiverged as exc:
            raise SpacebotError(f"{exc} ({_save_partial(exc.trial, path)})") from None
    trial.save(path)
    elapsed = time.perf_counter() - start
    speed = real_time_factor_text(config.duration_s, elapsed)
    print(f"{label}: {config.duration_s:g} s simulated in {elapsed:.1f} s ({speed}) -> {path}")
    return trial


def _load_robot(config: Any) -> Any:
    from spacebot.model.registry import get_robot

    return get_robot(config.robot or "paper", root=config.root)


def _cmd_report(args: argparse.Namespace) -> int:
    from spacebot.analysis.report import model_report
    from spacebot.model.registry import get_robot

    name = args.robot or args.urdf or "paper"
    robot = get_robot(str(name), root=args.root)
    print(robot)
    if robot.n_app == 1:
        print(model_report(robot))
        return 0
    # the report's beam figures are the paper's one-joint appendage; for chains print what applies
    from spacebot.dynamics import mode_frequency_hz, null_space_authority

    q0 = robot.initial_configuration()
    rows = robot.task_rows
    print(f"total mass                      {robot.total_mass_kg:.3f} kg")
    for joint, k, d in zip(robot.appendage_joints, robot.stiffness, robot.damping, strict=True):
        print(f"K_f, D_f {joint:22s} {k:.3f} N m/rad, {d:.3e} N m s/rad")
    print(f"lowest free-floating mode       {mode_frequency_hz(robot, q0):.4f} Hz (base free, arm held)")
    print(f"null-space authority γ          {null_space_authority(robot, q0, rows):.4f} for task rows {rows}")
    return 0


def _viewer_warnings() -> Any:
    """Show each :class:`spacebot.viz.errors.ViewerWarning` as one ``spacebot: warning:`` line on stderr."""
    from spacebot.viz.errors import ViewerWarning

    return warnings_as_lines(ViewerWarning)


@contextmanager
def _live_viewer(args: argparse.Namespace, jobs: list[tuple[str, Any, Any]]) -> Iterator[Any]:
    """A live viewer of the plants of ``jobs`` ((name, config, controller's model robot)), or None without --view.

    A viewer that cannot start gives one warning and None: the trials run without it. With --open, a browser
    that cannot be opened (or does not connect within BROWSER_WAIT_S) gives one line with the URL to open by
    hand; the viewer serves it for the whole run all the same.
    """
    if not getattr(args, "view", False):
        yield None
        return
    from spacebot.sim.setup import plant_robot
    from spacebot.viz import live
    from spacebot.viz.live import open_live_viewer
    from spacebot.viz.model import desired_path, view_model_of_robot

    viewer = open_live_viewer(  # the robot drawn is the plant (the beam's chain): the trials report its q
        [(name, view_model_of_robot(plant_robot(config, robot))) for name, config, robot in jobs],
        paths={name: desired_path(config, robot) for name, config, robot in jobs},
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


def _run_concurrently(jobs: list[dict[str, Any]]) -> list[Any]:
    """Run ``_run_and_save(**job)`` for every job in its own thread, in step; Ctrl-C stops them all.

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
            results[i] = _run_and_save(**{**job, "observer": stoppable(job.get("observer"))})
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


def warn(message: str) -> None:
    """One ``spacebot: warning:`` line on stderr."""
    print(f"spacebot: warning: {message}", file=sys.stderr, flush=True)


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


def _warn_about_host(args: argparse.Namespace) -> None:
    message = viewer_host_warning(str(args.host))
    if message is not None:
        warn(message)


def _warn_undefined(label: str, trial: Any, metrics: Any, only: Sequence[str] | None = None) -> None:
    """One warning per reason for the undefined metrics of ``trial`` (those in ``only``, if given): they are
    null / n/a, not numbers."""
    from spacebot.analysis.metrics import undefined_metric_reasons

    by_reason: dict[str, list[str]] = {}
    for name, why in undefined_metric_reasons(trial, metrics).items():
        if only is None or name in only:
            by_reason.setdefault(why, []).append(name)
    for why, names in by_reason.items():
        warn(f"{label}: {', '.join(names)} undefined (null in JSON, n/a in tables): {why}")


def _cmd_trial(args: argparse.Namespace) -> int:
    from spacebot.analysis.formatting import experiment_description, metrics_table
    from spacebot.analysis.metrics import trial_metrics

    config = _config_from(args)
    out = args.out or DEFAULT_OUT / "trial"
    kind = config.controller.kind
    with run_folder(out, tracked_names([f"{kind}.npz"]), {kind: config}):
        if args.view:
            _warn_about_host(args)
        robot = _load_robot(config)
        if not args.quiet:
            print(experiment_description(config, robot), flush=True)
            shaper = _shaper_line(config, robot)
            if shaper:
                print(shaper, flush=True)
        with _viewer_warnings(), _live_viewer(args, [(kind, config, robot)]) as viewer:
            observer = viewer.observer(kind) if viewer is not None else None
            trial = _run_and_save(
                config, out / f"{kind}.npz", kind, args.quiet, robot=robot, observer=observer, engine=args.engine
            )
        if args.quiet:
            return 0  # the metrics are neither printed nor written: nothing to measure or warn about
        metrics = trial_metrics(trial)
        _warn_undefined(kind, trial, metrics)
        print()
        print(metrics_table({kind: metrics}))
        return 0


def parse_controllers(text: str) -> tuple[str, ...]:
    """The controller kinds of ``--controllers KIND,KIND,...``, in the order given.

    Each name must be a ``controller.kind`` (:data:`spacebot.sim.config.ControllerKind`, so a new law is
    accepted as soon as it is added there), none twice, at least one.

    Raises:
        SpacebotError: an empty list, an unknown name (with the closest valid one) or a duplicate.
    """
    from typing import get_args

    from spacebot.sim.config import ControllerKind, did_you_mean

    valid: tuple[str, ...] = get_args(ControllerKind)
    names = [name.strip() for name in text.split(",")]
    if not any(names) or not all(names):
        raise SpacebotError(
            f"--controllers {text!r}: give one or more controllers separated by commas, e.g. rigid,simultaneous; "
            f"choose from {', '.join(valid)}"
        )
    for name in names:
        if name not in valid:
            hint = did_you_mean(name, valid, "{!r}")
            raise SpacebotError(f"--controllers: unknown controller {name!r}{hint}; choose from {', '.join(valid)}")
    twice = sorted({name for name in names if names.count(name) > 1})
    if twice:
        raise SpacebotError(f"--controllers names {', '.join(twice)} twice: give each controller once")
    return tuple(names)


def _cmd_compare(args: argparse.Namespace) -> int:
    if args.controllers is not None:
        return _compare_controllers(args, parse_controllers(args.controllers))
    return _compare_pair(args)


def _run_all(
    args: argparse.Namespace, jobs: list[tuple[str, Any, Path, str]], robot: Any
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run the trials ``jobs`` ((name, config, log path, label)): one after the other with the controller's
    model ``robot``, or, with --view, side by side in the viewer and in step. Returns ({name: trial},
    {name: the controller's model robot})."""
    if not args.view:
        trials = {
            name: _run_and_save(config, path, label, args.quiet, robot=robot, engine=args.engine)
            for name, config, path, label in jobs
        }
        return trials, {name: robot for name, *_ in jobs}
    _warn_about_host(args)
    robots = {name: _load_robot(config) for name, config, *_ in jobs}
    with _viewer_warnings(), _live_viewer(args, [(name, config, robots[name]) for name, config, *_ in jobs]) as viewer:
        work = [
            dict(config=config, path=path, label=label, quiet=args.quiet, robot=robots[name],
                 observer=viewer.observer(name) if viewer is not None else None, position=i, engine=args.engine)
            for i, (name, config, path, label) in enumerate(jobs)
        ]  # fmt: skip
        trials = dict(zip([name for name, *_ in jobs], _run_concurrently(work), strict=True))
    return trials, robots


def _shaper_line(config: Any, robot: Any) -> str | None:
    """The input shaper of a ``shaped`` trial in one line, with where its move ends; None for other laws."""
    from spacebot.sim.shaping import shaper_for

    shaper = shaper_for(config, robot)
    return None if shaper is None else shaper.describe(config.trajectory.duration_s)


def _compare_controllers(args: argparse.Namespace, kinds: tuple[str, ...]) -> int:
    """``compare --controllers``: one trial per controller on the same experiment, one table, one overlay figure,
    one metrics.json; with rigid and simultaneous among them, also the rest trial, Fig. 9 and the claims of
    Sec. IV.D."""
    from spacebot.analysis.claims import claim_results, format_claim, rest_trial_config
    from spacebot.analysis.formatting import (
        REFERENCE_KIND,
        experiment_description,
        law_description,
        metrics_table,
        trial_label,
    )
    from spacebot.analysis.metrics import trial_metrics
    from spacebot.analysis.plots import controllers_figure, fig9

    out = args.out or DEFAULT_OUT / "compare"
    configs = {kind: _config_from(args, **{"controller.kind": kind}) for kind in kinds}
    paper_pair = "rigid" in kinds and "simultaneous" in kinds
    names = [
        *(f"{kind}.npz" for kind in kinds),
        *(["rest.npz", "fig9.png"] if paper_pair else []),
        "controllers.png",
        "metrics.json",
    ]
    with run_folder(out, tracked_names(names), configs):
        robot = _load_robot(configs[kinds[0]])
        experiment = experiment_description(configs[kinds[0]], robot, law=f"{kinds[0]}'s law")  # one plant for all
        print(experiment, flush=True)
        for kind in kinds[1:]:
            print(f"{kind}'s law: {law_description(configs[kind])}", flush=True)
        shapers = {kind: _shaper_line(configs[kind], robot) for kind in kinds}
        for kind, line in shapers.items():
            if line:
                print(f"{kind}: {line}", flush=True)
        trials, _ = _run_all(args, [(kind, configs[kind], out / f"{kind}.npz", kind) for kind in kinds], robot)
        metrics = {kind: trial_metrics(trials[kind]) for kind in kinds}
        for kind in kinds:
            _warn_undefined(kind, trials[kind], metrics[kind])
        claims: list[Any] = []
        if paper_pair:
            rest_label = "rest (ii), end point at rest"
            rest = _run_and_save(
                rest_trial_config(configs["simultaneous"]),
                out / "rest.npz",
                rest_label,
                args.quiet,
                robot=robot,
                engine=args.engine,
            )
            rest_metrics = trial_metrics(rest)
            _warn_undefined(rest_label, rest, rest_metrics, only=("arm_rate_rms_after_radps",))
            claims = list(claim_results(metrics["rigid"], metrics["simultaneous"], rest_metrics))
            fig9(trials["rigid"], trials["simultaneous"], path=out / "fig9.png", subtitle=experiment)
        controllers_figure(trials, path=out / "controllers.png", subtitle=experiment)
        doc: dict[str, Any] = {"experiment": experiment}
        doc.update({kind: metrics[kind].as_json_dict() for kind in kinds})
        doc.update({f"{kind}_shaper": line for kind, line in shapers.items() if line})
        if paper_pair:
            doc["rest"] = rest_metrics.as_json_dict()
        _write_metrics_json(out / "metrics.json", doc, claims)
        if not args.quiet:
            print()
            print(metrics_table({trial_label(k): metrics[k] for k in kinds}, trial_label(REFERENCE_KIND)))
            print()
        if claims:
            print("claims of Sec. IV.D")
            for claim in claims:
                print(format_claim(claim))
        written = ", ".join(str(out / name) for name in names)
        print(f"\nwrote {written}")
        return 0


def _compare_pair(args: argparse.Namespace) -> int:
    from spacebot.analysis.claims import claim_results, format_claim, rest_trial_config
    from spacebot.analysis.clearance import trial_clearance
    from spacebot.analysis.formatting import clearance_line, comparison_table, experiment_description
    from spacebot.analysis.metrics import trial_metrics
    from spacebot.analysis.plots import fig9
    from spacebot.sim.setup import plant_robot

    out = args.out or DEFAULT_OUT / "compare"
    kinds = ("rigid", "simultaneous")
    labels = {"rigid": "(i) rigid", "simultaneous": "(ii) simultaneous", "rest": "rest (ii), end point at rest"}
    configs = {kind: _config_from(args, **{"controller.kind": kind}) for kind in kinds}
    rest_config = rest_trial_config(configs["simultaneous"])
    names = [*(f"{kind}.npz" for kind in (*kinds, "rest")), "fig9.png", "metrics.json"]
    with run_folder(out, tracked_names(names), {**configs, "rest": rest_config}):
        robot = _load_robot(configs["rigid"])
        experiment = experiment_description(configs["simultaneous"], robot, law="law of (ii)")
        print(experiment, flush=True)
        # one after the other; with --view (i) and (ii) side by side, run at the same time so that they move in step
        trials, robots = _run_all(args, [(k, configs[k], out / f"{k}.npz", labels[k]) for k in kinds], robot)
        # the floor of "the arm keeps moving": (ii)'s law with the end point at rest, same plant, sensors, seed
        rest = _run_and_save(rest_config, out / "rest.npz", labels["rest"], args.quiet, robot=robot, engine=args.engine)
        plants = {kind: plant_robot(configs[kind], robots[kind]) for kind in kinds}
        metrics = {kind: trial_metrics(trial) for kind, trial in {**trials, "rest": rest}.items()}
        claims = claim_results(metrics["rigid"], metrics["simultaneous"], metrics["rest"])
        clearances = {kind: trial_clearance(trials[kind], plants[kind]) for kind in kinds}
        for kind in kinds:
            _warn_undefined(labels[kind], trials[kind], metrics[kind])
        # of the rest trial only the arm's rate is read (its appendage is still: an estimator delay is undefined)
        _warn_undefined(labels["rest"], rest, metrics["rest"], only=("arm_rate_rms_after_radps",))
        fig9(trials["rigid"], trials["simultaneous"], path=out / "fig9.png", subtitle=experiment)
        doc: dict[str, Any] = {"experiment": experiment}
        doc.update({kind: m.as_json_dict() for kind, m in metrics.items()})
        for kind, c in clearances.items():
            doc[kind].update(
                min_clearance_m=c.min_clearance_m, min_clearance_pair=list(c.pair), min_clearance_t_s=c.t_s
            )
        _write_metrics_json(out / "metrics.json", doc, claims)
        if not args.quiet:
            print()
            print(comparison_table(metrics["rigid"], metrics["simultaneous"]))
            print()
        print(clearance_line({labels[kind]: c for kind, c in clearances.items()}))
        if any(c.penetrating for c in clearances.values()):
            warn("a body penetrates another: the trial's motion is not physical (see the clearance line)")
        print("claims of Sec. IV.D")
        for claim in claims:
            print(format_claim(claim))
        n_undefined = sum(c.holds is None for c in claims)
        if n_undefined:
            warn(f"{n_undefined} of {len(claims)} claims cannot be evaluated (n/a): they read undefined metrics")
        written = ", ".join(str(out / name) for name in names)
        print(f"\nwrote {written}")
        return 0


def _write_metrics_json(path: Path, doc: dict[str, Any], claims: Sequence[Any]) -> None:
    """``doc`` (the experiment line and each trial's metrics) with the claims when any were evaluated, each with
    its verdict, its figure and its margin, as strict JSON (a non-finite number is null)."""
    if claims:
        doc["claims"] = {c.name: c.holds for c in claims}
        doc["claim_figures"] = {c.name: c.figure for c in claims}
        doc["claim_margins"] = {c.name: _json_number(c.margin) for c in claims}
    write_text_atomic(path, json.dumps(doc, indent=2, allow_nan=False) + "\n")


def _json_number(value: float) -> float | None:
    """``value`` for strict JSON: None when it is not finite."""
    import math

    return value if math.isfinite(value) else None


def _cmd_view(args: argparse.Namespace) -> int:
    from spacebot.sim.trial import load_trial
    from spacebot.viz.html import EXPORT_RATE_HZ, export_html
    from spacebot.viz.replay import replay, replay_viewer
    from spacebot.viz.server import wait_for_browser

    if args.html is not None:
        check_output_folder(args.html.parent, [args.html.name], option="--html")
    trials = [load_trial(path) for path in args.logs]
    if args.html is not None:
        path = export_html(trials, args.html, urdf=args.urdf, repetitions=1000 if args.loop else 1)
        duration = max(float(tr.t[-1]) for tr in trials)
        print(
            f"wrote {path} ({duration:g} s at {EXPORT_RATE_HZ:g} frames/s, {path.stat().st_size / 1e6:.1f} MB): "
            f"open it in a browser, offline; play/pause and the time slider are under Animations; "
            f"{path.name}#t=2.5 opens it paused at t = 2.5 s"
        )
        return 0
    _warn_about_host(args)
    with _viewer_warnings():
        viewer = replay_viewer(trials, urdf=args.urdf, host=args.host, port=args.port)
        try:
            print(viewer.address.describe(), flush=True)
            if args.open:
                import webbrowser

                webbrowser.open(viewer.url, new=2)
            print("waiting for a browser to connect (Ctrl-C to quit) ...", flush=True)
            wait_for_browser(viewer.address, None)
            frames = replay(viewer, trials, speed=args.speed, loop=args.loop)
            print(f"replayed {frames} frames")
        finally:
            viewer.close()
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="spacebot",
        description="Simulate and control a free-flying space robot with a flexible appendage "
        "(virtual joint model). Start with `spacebot compare`: the paper's experiment (i) vs. (ii).",
    )
    from spacebot._version import __version__

    parser.add_argument("--version", action="version", version=f"spacebot {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "compare",
        help="run the paper's experiment: (i) rigid-model vs. (ii) simultaneous control, Fig. 9 and metrics",
        description="Run experiments (i) end-point control on the fully rigid model (eq. 25) and (ii) "
        "simultaneous end-point and vibration-suppression control (eq. 18 with the configured null space: the "
        "experiment's default adds the authority term, gated on the vibration, and builds eq. 17 on the previous "
        "command), and the rest trial ((ii) with the end point at rest: the floor of 'the arm keeps moving'); write "
        "rigid.npz, simultaneous.npz, rest.npz, fig9.png and metrics.json, and print the plant and the law, the "
        "comparison, the bodies' clearance and the claims with their margins. By default the experiment as the paper ran it "
        "(the paper robot's defaults: the beam plant with its four modes, a geared servo's velocity loop, lab "
        "sensors; the controller's model one virtual joint); --ideal: plant = model, ideal servo and sensors. "
        "`spacebot stability` tells whether the loop is stable and by how much. Exit status 0 whether or not the "
        "claims hold (it is a report); 2 for a bad input.",
    )
    _add_trial_options(p, controller=False)
    p.add_argument(
        "--controllers",
        default=None,
        metavar="KIND,KIND,...",
        help="run one trial per controller (a controller.kind each, e.g. rigid,simultaneous,suppression) on the same "
        "experiment (plant, servo, sensors and their seed); write KIND.npz for each, controllers.png (tip deflection, "
        "end-point error, base attitude, joint rates, overlaid), one metrics.json, and print one table (ratios to "
        "rigid when it runs); with rigid and simultaneous among them also rest.npz, "
        "fig9.png and the claims (default: (i) rigid vs. (ii) simultaneous, as described above)",
    )
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser(
        "trial",
        help="run one trial with one controller and save its log",
        description="Run one trial of the paper's experiment and write DIR/<controller>.npz.",
    )
    _add_trial_options(p, controller=True)
    p.set_defaults(func=_cmd_trial)

    p = sub.add_parser(
        "view",
        help="replay saved trials in the browser, or write them as an offline HTML animation",
        description="Replay trial logs (.npz) in a MeshCat viewer, side by side when several are given, "
        "or with --html write a self-contained HTML animation (play/pause, time slider) that opens offline. "
        "The robot is drawn from the URDF the trial was simulated with (kept in the log).",
    )
    p.add_argument("logs", nargs="+", type=Path, metavar="LOG.npz", help="trial log(s), e.g. runs/compare/rigid.npz")
    p.add_argument("--loop", action="store_true", help="replay until Ctrl-C (with --html: the animation repeats)")
    p.add_argument(
        "--html", type=Path, default=None, metavar="OUT.html", help="write an offline HTML animation instead"
    )
    p.add_argument(
        "--urdf", type=Path, default=None, help="check that the log comes from this URDF's robot, and draw it with it"
    )
    _add_view_options(p, live=False)
    p.set_defaults(func=_cmd_view)

    p = sub.add_parser(
        "report",
        help="print a short report of the robot model",
        description="Print masses, K_f, the virtual joint's eigenfrequency and the null-space authority γ.",
    )
    p.add_argument("--robot", default=None, metavar="NAME", help="robot name from `spacebot robots` (default: paper)")
    p.add_argument("--urdf", default=None, help="URDF file (default: the paper's robot)")
    p.add_argument(
        "--root", default="free-flyer", choices=["free-flyer", "planar"], help="root joint (default: %(default)s)"
    )
    p.set_defaults(func=_cmd_report)
    for module in PLUGGED_COMMANDS:
        importlib.import_module(module).add_commands(sub)
    return parser


class _ClosedPipeTolerantStdout(io.TextIOBase):
    """stdout that, once its reader has gone (``spacebot compare | head``), drops what is written to it.

    The command then runs to its end (its files are all written) instead of stopping at the next print.
    """

    def __init__(self, stream: Any) -> None:
        self.stream = stream
        self.broken = False

    def write(self, text: str) -> int:
        if not self.broken:
            try:
                self.stream.write(text)
            except BrokenPipeError:
                self.broken = True
        return len(text)

    def flush(self) -> None:
        if not self.broken:
            try:
                self.stream.flush()
            except BrokenPipeError:
                self.broken = True

    def isatty(self) -> bool:
        return not self.broken and bool(self.stream.isatty())

    def fileno(self) -> int:
        return int(self.stream.fileno())


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``spacebot`` command; returns the exit status (:func:`spacebot.apps.command.run_command`: 0 ok,
    2 a bad input or output, 130 Ctrl-C, 143 SIGTERM)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    stdout = sys.stdout
    tolerant = _ClosedPipeTolerantStdout(stdout)
    sys.stdout = tolerant
    try:
        return run_command(lambda: args.func(args))
    finally:
        sys.stdout = stdout
        real = sys.__stdout__
        if tolerant.broken and real is not None and stdout is real:
            # the interpreter flushes stdout once more at exit: point it at /dev/null, not the closed pipe
            os.dup2(os.open(os.devnull, os.O_WRONLY), real.fileno())


if __name__ == "__main__":
    raise SystemExit(main())
