"""The ``spacebot sweep`` and ``spacebot sweep-plot`` commands (see :mod:`spacebot.analysis.sweep`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from spacebot.apps._warnings import warnings_as_lines
from spacebot.apps.arg_types import whole_number
from spacebot.apps.cli._options import add_engine_option
from spacebot.apps.cli._output import warn
from spacebot.errors import SpacebotError

MAX_ERRORS_SHOWN = 5
LARGE_SWEEP_TRIALS = 100_000
"""From this many trials on, the sweep warns that listing them takes long before any runs."""


SWEEP_PACKAGES = ("dask", "distributed", "pandas", "pyarrow")
"""What the ``sweep`` extra installs, and the sweep commands import."""


def _sweep_warnings() -> Any:
    """Show each :class:`spacebot.analysis.sweep.SweepWarning` as one ``spacebot: warning:`` line on stderr.

    Raises:
        SpacebotError: the sweep extra is not installed (the message says how to install it).
    """
    try:
        from spacebot.analysis.sweep import SweepWarning
    except ModuleNotFoundError as exc:
        if (exc.name or "").split(".")[0] not in SWEEP_PACKAGES:
            raise
        raise SpacebotError(
            f"sweeps need {exc.name}, which is not installed: pip install 'spacebot[sweep]' (Dask, pandas and pyarrow)"
        ) from None
    return warnings_as_lines(SweepWarning)


def _cmd_sweep(args: argparse.Namespace) -> int:
    with _sweep_warnings():
        return _sweep(args)


def _sweep(args: argparse.Namespace) -> int:
    from spacebot.analysis.sweep import default_out, load_spec, plot_path, run_sweep, sweep_plot
    from spacebot.examples import resolve_example

    spec = load_spec(resolve_example(args.spec, "sweep spec"))
    out = args.out or default_out(spec)
    axes = ", ".join(f"{a.key} ({len(a.values)})" for a in spec.grid)
    randoms = ", ".join(f"{a.key} ({a.kind})" for a in spec.random)
    print(f"{spec.name}: {spec.n_trials} trials; grid: {axes or '-'}; random: {randoms or '-'} -> {out}")
    if spec.n_trials > LARGE_SWEEP_TRIALS:
        warn(
            f"{spec.name} expands to {spec.n_trials} trials: listing them alone takes minutes and gigabytes of "
            "memory before the first one runs; a coarser grid or fewer random samples starts sooner"
        )
    if args.dry_run:
        print(f"valid: {len(spec.points())} distinct trials, nothing run")
        return 0
    table = run_sweep(
        spec,
        out,
        scheduler=args.scheduler,
        workers=args.workers,
        csv=args.csv,
        retry_failed=args.retry_failed,
        progress=not args.quiet,
        force=args.force,
        engine=args.engine,
    )
    ran, skipped, failed, undefined = (table.attrs[k] for k in ("ran", "skipped", "failed", "undefined"))
    with_undefined = f", {undefined} with undefined metrics" if undefined else ""
    print(
        f"ran {ran} trial(s) ({failed} failed{with_undefined}), skipped {skipped} done before; "
        f"table: {out / 'results.parquet'}"
    )
    if table.attrs.get("lost"):
        print(f"{table.attrs['lost']} trial(s) were lost by the cluster: rerun the same command to finish them")
    bad = table[table["status"] != "ok"] if len(table) else table
    for _, row in bad.head(MAX_ERRORS_SHOWN).iterrows():
        params = ", ".join(f"{k}={row[k]}" for k in spec.axes)
        print(f"  {row['status']}: trial {row['trial']} ({params}): {row['error']}")
    if len(bad) > MAX_ERRORS_SHOWN:
        print(f"  ... and {len(bad) - MAX_ERRORS_SHOWN} more (see the error column)")
    if spec.plot and not args.no_plot and len(table) and (table["status"] != "failed").any():
        p = spec.plot
        path = plot_path(out, x=p.x, y=p.y, metric=p.metric)
        from spacebot.analysis.plots import save_figure

        save_figure(sweep_plot(table, x=p.x, y=p.y, metric=p.metric), path)
        print(f"wrote {path}")
    return 0


def _plot_defaults(directory: Path) -> dict[str, Any]:
    spec_file = directory / "spec.json"
    if not spec_file.is_file():
        return {}
    try:
        doc = json.loads(spec_file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SpacebotError(f"{spec_file} cannot be read ({exc}); give --x AXIS and --metric NAME") from None
    plot = doc.get("plot") if isinstance(doc, dict) else None
    return plot if isinstance(plot, dict) else {}


def _cmd_sweep_plot(args: argparse.Namespace) -> int:
    with _sweep_warnings():
        return _sweep_plot(args)


def _sweep_plot(args: argparse.Namespace) -> int:
    from spacebot.analysis.plots import save_figure
    from spacebot.analysis.sweep import plot_path, read_results, sweep_plot

    if not args.dir.is_dir():
        raise SpacebotError(f"results folder not found: {args.dir}")
    defaults = _plot_defaults(args.dir) if args.x is None else {}
    x = args.x or defaults.get("x")
    y = args.y if args.x is not None else defaults.get("y")
    metric = args.metric or defaults.get("metric")
    if not x or not metric:
        raise SpacebotError("give --x AXIS and --metric NAME (the sweep's spec names no plot)")
    fig = sweep_plot(read_results(args.dir), x=x, y=y, metric=metric, agg=args.agg, log=args.log)
    path = save_figure(fig, args.out or plot_path(args.dir, x=x, y=y, metric=metric))
    print(f"wrote {path}")
    return 0


def add_command(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep`` and ``sweep-plot`` to the ``spacebot`` command line."""
    p = sub.add_parser(
        "sweep",
        help="run a parameter sweep or Monte Carlo campaign of trials on Dask",
        description="Run every trial of SPEC (a TOML file: [base], [grid], [random], metrics; or a shipped spec by "
        "name: gains_sweep, gain_map, baselines_duration, baselines_model_error) as Dask tasks, on a local cluster with one worker per core or on an "
        "existing cluster (--scheduler). Rows land in DIR/results/ as trials finish and in "
        "DIR/results.parquet at the end; rerunning into the same DIR skips the trials already done.",
    )
    p.add_argument("spec", type=Path, metavar="SPEC", help="the sweep spec: a TOML file, or a shipped spec's name")
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="results folder (default: runs/sweep/<name>)")
    p.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="use an existing Dask cluster, e.g. tcp://127.0.0.1:8786"
    )
    p.add_argument(
        "--workers",
        type=whole_number(1, "a whole number of worker processes"),
        default=None,
        metavar="N",
        help="local worker processes (default: cores)",
    )
    p.add_argument("--csv", action="store_true", help="also write DIR/results.csv")
    p.add_argument("--retry-failed", action="store_true", help="run again the trials that failed before")
    p.add_argument(
        "--force",
        action="store_true",
        help="DIR holds another spec's results: move them into DIR/previous-<time>/ and start this spec",
    )
    p.add_argument("--dry-run", action="store_true", help="validate the spec and count the trials; run nothing")
    p.add_argument("--no-plot", action="store_true", help="do not draw the spec's [plot] picture")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_engine_option(p)
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser(
        "sweep-plot",
        help="draw a heat map (two axes) or a line plot (one axis) of a sweep's metric",
        description="Aggregate a metric of the ok trials in DIR over the other axes (seeds, samples) and draw "
        "it over --x (line) or --x and --y (heat map); PNG in DIR unless --out. Without --x, the spec's "
        "[plot] picture.",
    )
    p.add_argument("dir", type=Path, metavar="DIR", help="the sweep's results folder")
    p.add_argument("--x", default=None, metavar="AXIS", help="axis along x, e.g. controller.D_c")
    p.add_argument("--y", default=None, metavar="AXIS", help="axis along y (heat map), e.g. estimator.cutoff_hz")
    p.add_argument("--metric", default=None, metavar="NAME", help="metric column, e.g. residual_tip_rms_m")
    p.add_argument("--agg", default="mean", choices=["mean", "median", "min", "max"], help="aggregate per cell")
    p.add_argument(
        "--log",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="logarithmic colour (or y) scale (default: when the values span more than a factor 20)",
    )
    p.add_argument("--out", type=Path, default=None, metavar="PNG", help="image file (default: in DIR)")
    p.set_defaults(func=_cmd_sweep_plot)
