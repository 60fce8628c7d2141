"""Figures of trials with matplotlib: the overlay of several controllers (:func:`controllers_figure`,
``spacebot compare --controllers``) and one array field against time (:func:`time_series`).

The paper's Fig. 9 is :mod:`spacebot.analysis.fig9`, the style the figures share
:mod:`spacebot.analysis.figure_style`; their names are importable from here too. Figures are built on
:class:`matplotlib.figure.Figure` with an Agg canvas, without pyplot, so they work headless and leave no global
state; show one in a notebook by leaving it as the cell's value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.typing import LineStyleType

from spacebot.analysis.fig9 import (  # Fig. 9's names are importable from here too, and so are the style's
    fig9,  # noqa: F401
    fig9_3d,  # noqa: F401
    is_3d,
)
from spacebot.analysis.figure_style import (
    AXIS_COLOURS,  # noqa: F401
    DESIRED_COLOURS,  # noqa: F401
    DESIRED_WIDTH,  # noqa: F401
    DPI,  # noqa: F401
    ESTIMATE_COLOUR,  # noqa: F401
    LEGEND_GAP,  # noqa: F401
    RIGID_LABEL,  # noqa: F401
    RIGID_STYLE,  # noqa: F401
    SIMULTANEOUS_LABEL,  # noqa: F401
    SIMULTANEOUS_STYLE,  # noqa: F401
    SINGLE_COLOURS,  # noqa: F401
    STYLE_KEY_COLOUR,  # noqa: F401
    SUBTITLE_WIDTH,  # noqa: F401
    T_F_COLOUR,  # noqa: F401
    T_F_LABEL,  # noqa: F401
    _finish_panels,
    _new_figure,
    _root_figure,
    _wrapped,
    save_figure,
)
from spacebot.analysis.metrics import trial_position_rows, trial_t_f
from spacebot.errors import SpacebotError
from spacebot.sim.trial import ARRAY_FIELDS, Trial


def time_series(
    trials: dict[str, Trial],
    field: str,
    path: str | Path | None = None,
    *,
    columns: Sequence[int] | None = None,
    scale: float = 1.0,
    ylabel: str | None = None,
    t_f: float | None = None,
    ax: Axes | None = None,
) -> Figure:
    """Plot one array field of several trials against time (labels from the dict keys).

    Args:
        trials: ``{label: trial}``; each trial gets its own line style, each column its colour.
        field: a :class:`~spacebot.sim.trial.Trial` array, e.g. ``"tip_deflection"`` or ``"phidot_m"``.
        path: if given, the figure is saved there (creating the folder).
        columns: the columns of an N × k field to plot; default: all.
        scale: factor applied to the values (e.g. 1e3 for mm, 180/π for degrees).
        ylabel: y-axis label; default: the field name.
        t_f: if given, a dashed line marks it.
        ax: draw into this axes instead of a new figure.
    """
    if field not in ARRAY_FIELDS or field == "t":
        raise SpacebotError(f"unknown trial field {field!r}; choose one of {', '.join(ARRAY_FIELDS[1:])}")
    if not trials:
        raise SpacebotError("time_series needs at least one trial")
    if ax is None:
        fig = _new_figure((8.0, 4.0))
        ax = fig.add_subplot()
    owner = _root_figure(ax)
    styles: tuple[LineStyleType, ...] = ("-", ":", "--", "-.")
    for i, (label, trial) in enumerate(trials.items()):
        values = scale * np.asarray(getattr(trial, field), dtype=float).reshape(len(trial.t), -1)
        cols = range(values.shape[1]) if columns is None else columns
        for j in cols:
            if not 0 <= j < values.shape[1]:
                raise SpacebotError(f"{field} has {values.shape[1]} column(s); column {j} does not exist")
            name = label if values.shape[1] == 1 else f"{label} [{j}]"
            ax.plot(trial.t, values[:, j], color=f"C{j}", linestyle=styles[i % len(styles)], label=name)
    if t_f is not None and math.isfinite(t_f):
        ax.axvline(t_f, color="0.5", linestyle="--", linewidth=0.8)
    ax.set(xlabel="t [s]", ylabel=ylabel or field, title=field)
    ax.grid(True, linewidth=0.3, alpha=0.5)
    ax.legend(fontsize="small", loc="upper right")
    if path is not None:
        save_figure(owner, path)
    return owner


def controllers_figure(
    trials: Mapping[str, Trial],
    path: str | Path | None = None,
    *,
    t_f: float | None = None,
    figsize: tuple[float, float] = (12.0, 7.5),
    subtitle: str = "",
) -> Figure:
    """Several controllers on one experiment, overlaid: one line (colour) per controller.

    Panels: (a) tip deflection (the signed one for a single appendage column, else the norm over the
    columns), (b) end-point error |x_e − x_e^d| over the controlled rows (eq. 22's path), (c) base attitude
    from t = 0 (the yaw for a planar task, else the norm of the roll-pitch-yaw change), (d) the norm of
    the arm's joint rates |φ̇_m|. A dashed line marks t_f on every panel.

    Args:
        trials: ``{label: trial}``, e.g. ``{"rigid": ..., "simultaneous": ...}``, drawn in that order.
        path: if given, the figure is saved there (PNG, 150 dpi), creating the folder.
        t_f: end of the motion [s]; default: the first trial's meta, else 3 s.
        figsize: figure size [inch].
        subtitle: a second title line, e.g. the plant the trials ran on.
    """
    if not trials:
        raise SpacebotError("controllers_figure needs at least one trial")
    first = next(iter(trials.values()))
    t_f = trial_t_f(first) if t_f is None else float(t_f)
    fig = _new_figure(figsize)
    title = f"{len(trials)} controller(s) on one experiment: {', '.join(trials)}"
    fig.suptitle(f"{title}\n{_wrapped(subtitle)}" if subtitle else title, fontsize="medium")
    axes = fig.subplots(2, 2, sharex=True)
    (ax_a, ax_b), (ax_c, ax_d) = axes
    planar = not is_3d(first)
    for i, (label, trial) in enumerate(trials.items()):
        colour = f"C{i}"
        t = np.asarray(trial.t, dtype=float)
        tip = np.asarray(trial.tip_deflection, dtype=float).reshape(len(t), -1)
        ax_a.plot(t, 1e3 * (tip[:, 0] if tip.shape[1] == 1 else np.linalg.norm(tip, axis=1)), color=colour, label=label)
        rows = trial_position_rows(trial)
        err = np.asarray(trial.x_e, dtype=float)[:, rows] - np.asarray(trial.x_e_des, dtype=float)[:, rows]
        ax_b.plot(t, 1e3 * np.linalg.norm(err, axis=1), color=colour, label=label)
        att = np.unwrap(np.asarray(trial.base_attitude, dtype=float), axis=0)
        change = att - att[0]
        ax_c.plot(t, np.degrees(change[:, 2] if planar else np.linalg.norm(change, axis=1)), color=colour, label=label)
        rates = np.asarray(trial.phidot_m, dtype=float).reshape(len(t), -1)
        ax_d.plot(t, np.linalg.norm(rates, axis=1), color=colour, label=label)
    ax_a.set(title="(a) tip deflection", ylabel="tip deflection [mm]" if planar else "|tip deflection| [mm]")
    ax_b.set(title="(b) end-point error", ylabel="|x_e − x_e^d| [mm]", yscale="log")  # laws apart by decades
    ax_c.set(title="(c) base attitude", ylabel="base yaw from t = 0 [deg]" if planar else "attitude change [deg]")
    ax_d.set(title="(d) joint rates", ylabel="|φ̇_m| [rad/s]")
    ax_a.legend(fontsize="x-small", loc="best")
    return _finish_panels(fig, axes, list(trials.values()), t_f, path)
