"""``spacebot compare``: the paper's experiment, (i) rigid against (ii) simultaneous with the rest trial, or any set of
controllers on one experiment (``--controllers``): one pipeline, one table, one metrics.json."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import spacebot.apps.cli._run as _run
from spacebot.apps.cli._options import DEFAULT_OUT, add_trial_options, config_from, load_robot
from spacebot.apps.cli._output import json_number, warn, warn_undefined, write_json
from spacebot.apps.cli._run import shaper_line, tracked_names
from spacebot.errors import SpacebotError
from spacebot.run_folder import run_folder

PAPER_PAIR = ("rigid", "simultaneous")
"""The paper's experiments (i) and (ii) (Sec. IV.C), by ``controller.kind``: what ``compare`` runs by default."""
REST_LABEL = "rest (ii), end point at rest"
"""The rest trial's name in the output: (ii)'s law with the end point commanded to stay, the floor of "the arm keeps
moving after t_f"."""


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


def run(args: argparse.Namespace) -> int:
    """Run the trials of ``compare`` and report them (:func:`compare`)."""
    kinds = PAPER_PAIR if args.controllers is None else parse_controllers(args.controllers)
    return compare(args, kinds, overlay=args.controllers is not None)


def compare(args: argparse.Namespace, kinds: tuple[str, ...], *, overlay: bool) -> int:
    """One trial per controller of ``kinds`` on the experiment of the command line; with rigid and simultaneous
    among them also the rest trial, Fig. 9 and the claims of Sec. IV.D; with ``overlay`` the controllers' figure.
    Prints the plant and the laws, the table, the clearance and the claims; writes the logs, the figures and
    metrics.json."""
    from spacebot.analysis.claims import claim_results, format_claim, rest_trial_config
    from spacebot.analysis.clearance import trial_clearance
    from spacebot.analysis.formatting import (
        REFERENCE_KIND,
        clearance_line,
        experiment_description,
        law_description,
        metrics_table,
        short_label,
        trial_label,
    )
    from spacebot.analysis.metrics import trial_metrics

    out = args.out or DEFAULT_OUT / "compare"
    configs = {kind: config_from(args, **{"controller.kind": kind}) for kind in kinds}
    paper = all(kind in kinds for kind in PAPER_PAIR)
    rest_config = rest_trial_config(configs["simultaneous"]) if paper else None
    names = [
        *(f"{kind}.npz" for kind in kinds),
        *(["rest.npz", "fig9.png"] if paper else []),
        *(["controllers.png"] if overlay else []),
        "metrics.json",
    ]
    with run_folder(out, tracked_names(names), {**configs, **({"rest": rest_config} if paper else {})}):
        robot = load_robot(configs[kinds[0]])  # one experiment: the same robot, plant, servo and sensors for all
        primary = "simultaneous" if "simultaneous" in kinds else kinds[0]
        experiment = experiment_description(configs[primary], robot, law=f"law of {short_label(primary)}")
        print(experiment, flush=True)
        laws = {kind: law_description(configs[kind]) for kind in kinds}
        for kind in kinds:
            if kind != primary:
                print(f"law of {short_label(kind)}: {laws[kind]}", flush=True)
        shapers = {kind: line for kind in kinds if (line := shaper_line(configs[kind], robot))}
        for kind, line in shapers.items():
            print(f"{kind}: {line}", flush=True)
        # one after the other; with --view side by side, run at the same time so that they move in step
        jobs = [(kind, configs[kind], out / f"{kind}.npz", trial_label(kind)) for kind in kinds]
        trials, robots = _run.run_all(args, jobs, robot)
        metrics = {kind: trial_metrics(trials[kind]) for kind in kinds}
        for kind in kinds:
            warn_undefined(trial_label(kind), trials[kind], metrics[kind])
        claims: tuple[Any, ...] = ()
        if rest_config is not None:
            rest = _run.run_and_save(
                rest_config, out / "rest.npz", REST_LABEL, args.quiet, robot=robot, engine=args.engine
            )
            metrics["rest"] = trial_metrics(rest)
            # of the rest trial only the arm's rate is read (its appendage is still: an estimator delay is undefined)
            warn_undefined(REST_LABEL, rest, metrics["rest"], only=("arm_rate_rms_after_radps",))
            claims = claim_results(metrics["rigid"], metrics["simultaneous"], metrics["rest"])
        clearances = {kind: trial_clearance(trials[kind], robots[kind].plant) for kind in kinds}
        _write_figures(out, trials, experiment, paper=paper, overlay=overlay)
        doc: dict[str, Any] = {"experiment": experiment, "laws": laws}
        for name, m in metrics.items():
            doc[name] = m.as_json_dict()
        for kind, c in clearances.items():
            doc[kind].update(
                min_clearance_m=c.min_clearance_m, min_clearance_pair=list(c.pair), min_clearance_t_s=c.t_s
            )
        doc.update({f"{kind}_shaper": line for kind, line in shapers.items()})
        if claims:
            doc["claims"] = {c.name: c.holds for c in claims}
            doc["claim_figures"] = {c.name: c.figure for c in claims}
            doc["claim_margins"] = {c.name: json_number(c.margin) for c in claims}
        write_json(out / "metrics.json", doc)
        if not args.quiet:
            print()
            print(metrics_table({trial_label(k): metrics[k] for k in kinds}, trial_label(REFERENCE_KIND)))
            print()
        print(clearance_line({trial_label(kind): c for kind, c in clearances.items()}))
        if any(c.penetrating for c in clearances.values()):
            warn("a body penetrates another: that motion is not physical (see the clearance line)")
        if claims:
            print("claims of Sec. IV.D")
            for claim in claims:
                print(format_claim(claim))
            n_undefined = sum(c.holds is None for c in claims)
            if n_undefined:
                warn(f"{n_undefined} of {len(claims)} claims cannot be evaluated (n/a): they read undefined metrics")
        print(f"\nwrote {', '.join(str(out / name) for name in names)}")
        return 0


def _write_figures(out: Path, trials: dict[str, Any], experiment: str, *, paper: bool, overlay: bool) -> None:
    """Fig. 9 of (i) and (ii) (``paper``), and the controllers overlaid (``overlay``), subtitled with the experiment."""
    from spacebot.analysis.plots import controllers_figure, fig9

    if paper:
        fig9(trials["rigid"], trials["simultaneous"], path=out / "fig9.png", subtitle=experiment)
    if overlay:
        controllers_figure(trials, path=out / "controllers.png", subtitle=experiment)


def add_command(sub: argparse._SubParsersAction) -> None:
    """Add ``spacebot compare``."""
    p = sub.add_parser(
        "compare",
        help="the paper's experiment: (i) rigid-model vs. (ii) simultaneous control, Fig. 9, metrics and claims",
        description="Run (i) end-point control on the fully rigid model (eq. 25), (ii) simultaneous end-point and "
        "vibration-suppression control (eq. 18) and the rest trial ((ii) with the end point at rest: the floor of "
        "'the arm keeps moving'); write rigid.npz, simultaneous.npz, rest.npz, fig9.png and metrics.json; print the "
        "plant and the laws, the metrics, the bodies' clearance and the claims of Sec. IV.D with their margins. By "
        "default the experiment as the paper ran it (the beam plant, a geared servo's velocity loop, lab sensors; "
        "the controller's model one virtual joint); --ideal: plant = model, ideal servo and sensors. Exit status 0 "
        "whether or not the claims hold (it is a report); 2 for a bad input.",
    )
    add_trial_options(p, "compare")
    p.add_argument(
        "--controllers",
        default=None,
        metavar="KIND,KIND,...",
        help="one trial per controller.kind on the same experiment, overlaid in controllers.png "
        "(default: rigid,simultaneous, not overlaid)",
    )
    p.set_defaults(func=run)
