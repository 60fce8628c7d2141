"""The options several commands share, each defined once (spelled, typed and explained alike wherever it appears),
and the trial config they make."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, get_args

from spacebot.apps.arg_types import whole_number
from spacebot.sim.sensors import SENSOR_PRESET_NAMES

DEFAULT_OUT = Path("runs")
"""Where the commands write when no --out is given: ``runs/<command>``."""
ROOTS = ("free-flyer", "planar")
"""The root joints a robot can be loaded with (``--root``)."""
ENGINES = ("compiled", "python")
"""The loops a trial runs on (``--engine``)."""


def add_robot_option(p: argparse.ArgumentParser, default: str) -> None:
    """``--robot NAME|FILE`` or ``--urdf FILE`` (one of them): a robot of the registry or a .urdf file with its
    companion (:func:`robot_name`)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--robot",
        default=None,
        metavar="NAME|FILE",
        help=f"a robot from `spacebot robots` or a .urdf file with its companion (default: {default})",
    )
    add_urdf_option(g, "the robot, as --robot FILE gives it")


def add_urdf_option(p: argparse.ArgumentParser | argparse._MutuallyExclusiveGroup, what: str) -> None:
    """``--urdf FILE``: a robot's URDF file (with its companion beside it); ``what`` says what the command does with it."""
    p.add_argument("--urdf", type=Path, default=None, metavar="FILE", help=f"a robot's .urdf file: {what}")


def robot_name(args: argparse.Namespace) -> str | None:
    """The robot the command line names: ``--robot``, or ``--urdf``'s file; None when neither is given."""
    robot, urdf = getattr(args, "robot", None), getattr(args, "urdf", None)
    return robot if robot is not None else str(urdf) if urdf is not None else None


def add_root_option(p: argparse.ArgumentParser, default: str | None) -> None:
    """``--root free-flyer|planar``: the robot's root joint (None: the config's)."""
    told = default or "the config's, free-flyer"
    p.add_argument(
        "--root",
        default=default,
        choices=ROOTS,
        help=f"the robot's root joint: 6-DoF or on the air bed (default: {told})",
    )


def add_seed_option(p: argparse.ArgumentParser) -> None:
    """``--seed N``: the seed of the sensor noise (``sensors.seed``)."""
    p.add_argument(
        "--seed",
        type=whole_number(0, "a whole number"),
        default=None,
        metavar="N",
        help="seed of the sensor noise, sensors.seed (default: the config's, 0)",
    )


def add_engine_option(p: argparse.ArgumentParser) -> None:
    """``--engine compiled|python``: the loop the trials run on."""
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default=None,
        help="compiled: the C++ loop; python: the reference an edit of spacebot takes effect in "
        "(default: compiled where it supports the trial)",
    )


def add_config_options(p: argparse.ArgumentParser) -> None:
    """The options that make a trial's config (:func:`config_from`): --robot, --root, --ideal, --config, --duration,
    --sensors, --seed, --set."""
    add_robot_option(p, "the config's, paper")
    add_root_option(p, None)
    p.add_argument(
        "--ideal",
        action="store_true",
        help="the idealised case: plant = the controller's model, ideal servo and sensors (default: as the paper ran it)",
    )
    p.add_argument(
        "--config",
        type=Path,
        default=None,
        metavar="FILE|NAME",
        help="a TOML trial config, or a shipped one by name (paper: the paper's experiment (ii))",
    )
    p.add_argument(
        "--duration", type=float, default=None, metavar="S", help="trial length in seconds (default: the robot's)"
    )
    p.add_argument(
        "--sensors",
        choices=SENSOR_PRESET_NAMES,
        default=None,
        help="sensor preset (default: the robot's; with --ideal ideal)",
    )
    add_seed_option(p)
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="set any config value, e.g. --set controller.D_c=2.0 (repeatable; the last word)",
    )


def add_controller_option(p: argparse.ArgumentParser) -> None:
    """``--controller KIND``: the law of a single trial."""
    from spacebot.sim.config import ControllerKind

    p.add_argument(
        "--controller",
        choices=list(get_args(ControllerKind)),
        default=None,
        help="the law: rigid eq. (25), simultaneous eq. (18), suppression eq. (17) alone, shaped, reactionless "
        "(default: the config's, simultaneous)",
    )


def add_view_options(p: argparse.ArgumentParser, *, live: bool) -> None:
    """The viewer's options; ``live``: with --view (the trials shown while they run)."""
    g = p.add_argument_group("viewer (MeshCat, in the browser)")
    if live:
        g.add_argument("--view", action="store_true", help="show the robots moving in a browser while the trials run")
    g.add_argument(
        "--speed",
        type=float,
        default=1.0,
        metavar="S",
        help="simulated seconds per wall-clock second; 0: as fast as possible (default: %(default)s)",
    )
    g.add_argument(
        "--host", default="127.0.0.1", help="address the viewer listens on; 0.0.0.0: all (default: %(default)s)"
    )
    g.add_argument(
        "--port", type=int, default=7000, help="first port tried; busy ports are skipped (default: %(default)s)"
    )
    g.add_argument("--open", action="store_true", help="open the viewer in the local browser")


def add_trial_options(p: argparse.ArgumentParser, command: str) -> None:
    """The options of a command that runs trials (``trial``, ``compare``): the config, the engine, --out, --quiet
    and the live viewer."""
    add_config_options(p)
    add_engine_option(p)
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help=f"output folder (default: runs/{command})")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no metrics table")
    add_view_options(p, live=True)


def config_from(args: argparse.Namespace, **fixed: Any) -> Any:
    """The trial config of the command line: the robot's defaults (:func:`spacebot.sim.config.robot_config`;
    the robot named anywhere: --robot, the file, --set robot=...; the paper's by default: its experiment as
    the paper ran it), then --ideal's :data:`~spacebot.sim.config.IDEAL_OVERRIDES`, then the file's keys,
    the options and ``--set``, the later winning; ``fixed`` last."""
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
    options = {
        "robot": robot_name(args),
        "root": getattr(args, "root", None),
        "controller.kind": getattr(args, "controller", None),
        "duration_s": args.duration,
        "sensors.preset": args.sensors,
        "sensors.seed": getattr(args, "seed", None),
    }
    overrides.update({key: value for key, value in options.items() if value is not None})
    overrides.update(parse_override(o) for o in args.overrides)
    overrides.update(fixed)
    robot = overrides.get("robot", "")
    config = robot_config(robot if isinstance(robot, str) else "")  # a robot that is not a name: refused below
    if getattr(args, "ideal", False):
        config = with_overrides(config, dict(IDEAL_OVERRIDES))
    return with_overrides(config, overrides)


def load_robot(config: Any) -> Any:
    """The controller's model of ``config``: its robot (the paper's when none is named) on its root."""
    from spacebot.model.registry import get_robot

    return get_robot(config.robot or "paper", root=config.root)
