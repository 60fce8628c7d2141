"""``spacebot trial``: one trial with one law, its log saved, its metrics printed."""

from __future__ import annotations

import argparse

import spacebot.apps.cli._run as _run
from spacebot.apps.cli._options import DEFAULT_OUT, add_controller_option, add_trial_options, config_from, load_robot
from spacebot.apps.cli._output import warn_undefined
from spacebot.apps.cli._run import (
    live_viewer,
    shaper_line,
    tracked_names,
    viewer_warnings,
    warn_about_host,
)
from spacebot.run_folder import run_folder


def run(args: argparse.Namespace) -> int:
    """Run the trial, save DIR/<controller>.npz and print its metrics (as ``compare`` prints them)."""
    from spacebot.analysis.formatting import experiment_description, metrics_table
    from spacebot.analysis.metrics import trial_metrics
    from spacebot.sim.robots import trial_robots

    config = config_from(args)
    out = args.out or DEFAULT_OUT / "trial"
    kind = config.controller.kind
    with run_folder(out, tracked_names([f"{kind}.npz"]), {kind: config}):
        if args.view:
            warn_about_host(args)
        robot = load_robot(config)
        if not args.quiet:
            print(experiment_description(config, robot), flush=True)
            shaper = shaper_line(config, robot)
            if shaper:
                print(shaper, flush=True)
        robots = trial_robots(config, robot)  # built once: the viewer draws the plant the trial runs
        with viewer_warnings(), live_viewer(args, [(kind, config, robots)]) as viewer:
            observer = viewer.observer(kind) if viewer is not None else None
            trial = _run.run_and_save(
                config, out / f"{kind}.npz", kind, args.quiet, robots=robots, observer=observer, engine=args.engine
            )
        if args.quiet:
            return 0  # the metrics are neither printed nor written: nothing to measure or warn about
        metrics = trial_metrics(trial)
        warn_undefined(kind, trial, metrics)
        print()
        print(metrics_table({kind: metrics}))
        return 0


def add_command(sub: argparse._SubParsersAction) -> None:
    """Add ``spacebot trial``."""
    p = sub.add_parser(
        "trial",
        help="run one trial with one law and save its log",
        description="Run one trial of the experiment the options make and write DIR/<controller>.npz; print the "
        "plant and the law, and the trial's metrics in the units `spacebot compare` prints them in.",
    )
    add_controller_option(p)
    add_trial_options(p, "trial")
    p.set_defaults(func=run)
