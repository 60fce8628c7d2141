"""Pictures of a sweep: a heat map of a metric over two axes, or a line over one."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib as mpl
import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from spacebot.analysis.sweep._worker import STATUS_FAILED
from spacebot.analysis.sweep.spec import unknown_name
from spacebot.analysis.sweep.store import META_COLUMNS, read_results
from spacebot.errors import SpacebotError


def _labels(values: Sequence[Any]) -> list[str]:
    return [f"{v:g}" if isinstance(v, int | float) and not isinstance(v, bool) else str(v) for v in values]


def _sorted_unique(series: pd.Series) -> list[Any]:
    values = list(dict.fromkeys(series.tolist()))
    try:
        return sorted(values)
    except TypeError:
        return values


LOG_SPAN = 20.0
"""A picture's colour (or y) scale is logarithmic by default when its values span more than this ratio."""


def _use_log(log: bool | None, values: np.ndarray) -> bool:
    values = values[np.isfinite(values)]
    if log is not None:
        if log and values.size and values.min() <= 0:
            raise SpacebotError("a logarithmic scale needs positive values; leave out --log")
        return log
    return bool(values.size) and values.min() > 0 and values.max() / values.min() > LOG_SPAN


def sweep_plot(
    results: pd.DataFrame | str | Path,
    *,
    x: str,
    metric: str,
    y: str | None = None,
    agg: str = "mean",
    log: bool | None = None,
) -> Figure:
    """A heat map of ``metric`` over axes ``x`` and ``y``, or a line plot over ``x`` alone.

    Each cell (or point) aggregates (``agg``: mean, median, min or max) the trials that share its axis
    values and have a value of ``metric`` (status ``ok``, or ``undefined`` for another metric), i.e. over
    the other axes (seeds, Monte Carlo samples); cells with none are grey. ``results`` is a table from :func:`run_sweep` or a results folder. ``log``: a
    logarithmic colour (or y) scale; default: when the values are positive and span more than
    :data:`LOG_SPAN` (residual vibration often spans decades across a gain grid).
    """
    table = results if isinstance(results, pd.DataFrame) else read_results(results)
    if not len(table):
        raise SpacebotError("the results table is empty: run the sweep first")
    if agg not in ("mean", "median", "min", "max"):
        raise SpacebotError(f"unknown aggregate {agg!r}; choose one of mean, median, min, max")
    skip = {"trial", "hash", *META_COLUMNS}
    columns = [c for c in table.columns if c not in skip]
    for name, what in ((x, "axis"), (y, "axis"), (metric, "metric")):
        if name is not None and name not in table.columns:
            raise SpacebotError(unknown_name(f"{what} column", name, columns))
    # every trial that ran and has this metric: a row 'undefined' for another metric still counts
    ran = table[table["status"] != STATUS_FAILED]
    ok = ran[np.isfinite(ran[metric].to_numpy(dtype=float))]
    n_failed, n_undefined = len(table) - len(ran), len(ran) - len(ok)
    fig = Figure(figsize=(7.0, 5.0) if y else (7.0, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    xs = _sorted_unique(table[x])
    failed_note = (f", {n_failed} failed" if n_failed else "") + (f", {n_undefined} undefined" if n_undefined else "")
    if y is None:
        grouped = ok.groupby(x)[metric]
        stat = grouped.agg(agg).reindex(xs)
        numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in xs)
        pos = np.asarray(xs, dtype=float) if numeric else np.arange(len(xs), dtype=float)
        counts = grouped.size().reindex(xs).fillna(0).astype(int)
        if counts.max() > 1:
            lo, hi = grouped.min().reindex(xs), grouped.max().reindex(xs)
            ax.fill_between(pos, lo.to_numpy(float), hi.to_numpy(float), alpha=0.2, label="min-max")
            where = {v: p for v, p in zip(xs, pos, strict=True)}
            ax.plot(ok[x].map(where), ok[metric], ".", color="0.5", markersize=3, label="trials")
        ax.plot(pos, stat.to_numpy(float), "o-", label=agg)
        if _use_log(log, ok[metric].to_numpy(float)):
            ax.set_yscale("log")
        if not numeric:
            ax.set_xticks(pos, _labels(xs))
        ax.set(
            xlabel=x, ylabel=metric, title=f"{metric}: {agg} over {int(counts.max())} trial(s) per point{failed_note}"
        )
        ax.grid(True, alpha=0.3)
        ax.legend()
        return fig
    ys = _sorted_unique(table[y])
    pivot = ok.pivot_table(index=y, columns=x, values=metric, aggfunc=agg).reindex(index=ys, columns=xs)
    counts = ok.groupby([y, x]).size()
    tried = set(table.groupby([y, x]).size().index)
    values = pivot.to_numpy(dtype=float)
    missing = ~np.isfinite(values)
    cmap = mpl.colormaps["viridis"].with_extremes(bad="0.8")
    norm = LogNorm() if _use_log(log, values[~missing]) else None
    image = ax.imshow(np.ma.masked_array(values, missing), origin="lower", aspect="auto", cmap=cmap, norm=norm)
    ax.set_xticks(range(len(xs)), _labels(xs))
    ax.set_yticks(range(len(ys)), _labels(ys))
    if len(xs) * len(ys) <= 144:
        finite = values[~missing]
        lo, hi = (finite.min(), finite.max()) if finite.size else (0.0, 0.0)
        threshold = math.sqrt(lo * hi) if norm is not None else (lo + hi) / 2
        for i, j in itertools.product(range(len(ys)), range(len(xs))):
            if missing[i, j]:
                text, colour = ("failed" if (ys[i], xs[j]) in tried else ""), "black"
            else:
                text, colour = f"{values[i, j]:.3g}", "black" if values[i, j] > threshold else "white"
            ax.text(j, i, text, ha="center", va="center", fontsize=8, color=colour)
    fig.colorbar(image, ax=ax, label=f"{metric}{' (log scale)' if norm is not None else ''}")
    per_cell = int(counts.max()) if len(counts) else 0
    ax.set(xlabel=x, ylabel=y, title=f"{metric}: {agg} over {per_cell} trial(s) per cell{failed_note}")
    return fig


def plot_path(out: str | Path, *, x: str, metric: str, y: str | None = None) -> Path:
    """The default file of a sweep picture in DIR: ``<metric>_vs_<x>[_<y>].png``."""
    return Path(out) / f"{metric}_vs_{x}{'_' + y if y else ''}.png"
