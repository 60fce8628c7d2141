"""The style and frame shared by the figures: the line styles of experiments (i) and (ii) and the colours
of the paper's Fig. 9 (Sec. IV.D), the legends that name them, the t_f mark, and saving.

Figures are built on :class:`matplotlib.figure.Figure` with an Agg canvas, without pyplot, so they
work headless and leave no global state.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Literal

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.transforms import Bbox
from matplotlib.typing import LineStyleType

from spacebot.files import write_atomic
from spacebot.sim.trial import Trial

_LegendLoc = Literal[
    "best", "upper right", "upper left", "upper center", "lower right", "lower left", "center right", "center left"
]

RIGID_STYLE: LineStyleType = ":"
"""Line style of experiment (i), end-point control on the fully-rigid model (Sec. IV.C)."""
SIMULTANEOUS_STYLE: LineStyleType = "-"
"""Line style of experiment (ii), simultaneous control on the virtual-joint model."""
RIGID_LABEL = "(i) rigid"
SIMULTANEOUS_LABEL = "(ii) simultaneous"
DESIRED_COLOURS = ("green", "black")
"""The desired x and y paths, as the paper draws them (Sec. IV.D)."""
AXIS_COLOURS = ("tab:blue", "tab:orange")
"""Actual x and y."""
SINGLE_COLOURS = ("0.35", "tab:blue")
"""(i) and (ii) on panels with one quantity."""
ESTIMATE_COLOUR = "red"
"""The estimated virtual-joint rate of (ii), eq. (19)."""
DESIRED_WIDTH = 0.6
"""The desired paths are thin lines drawn over the actual ones."""
DPI = 150


def _new_figure(figsize: tuple[float, float]) -> Figure:
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | Path, *, dpi: int = DPI) -> Path:
    """Save ``fig`` to ``path`` (format from the suffix, PNG by default), creating the folder; written whole or not
    at all (:func:`spacebot.files.write_atomic`)."""
    return write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=dpi))


STYLE_KEY_COLOUR = "0.2"
"""The colour of the line-style entries (i), (ii) on panels where colour tells the joints or the axes apart."""


def _style_legend(
    ax: Axes,
    extra: Sequence[Line2D] = (),
    *,
    colours: tuple[str, str] = (STYLE_KEY_COLOUR, STYLE_KEY_COLOUR),
    loc: _LegendLoc = "best",
    anchor: tuple[float, float] | None = None,
    ncols: int | None = None,
) -> None:
    """A legend that names the two experiments by their line style, drawn in ``colours`` ((i), (ii): the curves'
    own where each experiment has one colour), plus ``extra`` entries."""
    handles = [
        Line2D([], [], color=colours[0], linestyle=RIGID_STYLE, label=RIGID_LABEL),
        Line2D([], [], color=colours[1], linestyle=SIMULTANEOUS_STYLE, label=SIMULTANEOUS_LABEL),
        *extra,
    ]
    ncols = (2 if len(handles) > 3 else 1) if ncols is None else ncols
    ax.legend(handles=handles, loc=loc, bbox_to_anchor=anchor, fontsize="x-small", ncols=ncols)


def _colour_entry(colour: str, label: str, *, linewidth: float = 1.5) -> Line2D:
    return Line2D([], [], color=colour, linestyle="-", linewidth=linewidth, label=label)


def _root_figure(ax: Axes) -> Figure:
    """The top-level figure that holds ``ax`` (through any subfigures)."""
    owner = ax.figure
    while not isinstance(owner, Figure):
        owner = owner.figure
    return owner


SUBTITLE_WIDTH = 150
"""Characters per line of a figure's subtitle (the experiment: plant, servo, sensors, model, law)."""


def _wrapped(text: str) -> str:
    """``text`` broken into lines of at most :data:`SUBTITLE_WIDTH` characters, at spaces."""
    return textwrap.fill(text, SUBTITLE_WIDTH)


T_F_LABEL = "$t_f$"
"""The name of the end of the motion under the time axis, at the dashed line that marks it on every panel."""
T_F_COLOUR = "0.5"


def _finish_panels(
    fig: Figure,
    axes: np.ndarray,
    trials: Sequence[Trial],
    t_f: float,
    path: str | Path | None,
    *,
    clear_legends: Sequence[Axes] = (),
) -> Figure:
    """Common to the Fig. 9 layouts and the controllers' overlay: t_f marked (a dashed line on every panel, labelled
    under the time axis), grids, a time axis shared by ``trials``, the legends of ``clear_legends`` kept off their
    curves (:func:`_clear_legends`); saved if ``path``."""
    t_end = max(float(tr.t[-1]) for tr in trials)
    t_start = min(float(tr.t[0]) for tr in trials)
    for ax in axes.flat:
        ax.axvline(t_f, color=T_F_COLOUR, linestyle="--", linewidth=0.8, label="t_f, end of the motion")
        ax.grid(True, linewidth=0.3, alpha=0.5)
        ax.set_xlim(t_start, t_end)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
        if math.isfinite(t_f):  # a minor tick of the shared time axis: its label shows on the bottom row only
            ax.set_xticks([t_f], labels=[T_F_LABEL], minor=True)
            ax.tick_params(axis="x", which="minor", labelcolor=T_F_COLOUR, length=6, color=T_F_COLOUR)
    _clear_legends(fig, clear_legends)
    if path is not None:
        save_figure(fig, path)
    return fig


LEGEND_GAP = 0.02
"""Space kept between a legend and the curves beside it, as a fraction of the axes' height."""


def _clear_legends(fig: Figure, axes: Sequence[Axes]) -> None:
    """Widen the y-range of each of ``axes`` so that its legend covers none of its curves.

    A legend in the upper half of its axes gets headroom above the curves under it, one in the lower half
    room below them. Measured on the laid-out figure, so it holds whatever the figure's size; the y-limits
    are then fixed. It costs one layout of the figure (the new tick labels move the axes by a few pixels at
    most, which :data:`LEGEND_GAP` absorbs).
    """
    if not axes:
        return
    engine = fig.get_layout_engine()
    if engine is not None:
        engine.execute(fig)
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    for ax in axes:
        legend = ax.get_legend()
        if legend is not None and ax.get_yscale() == "linear":
            _make_room(ax, legend.get_window_extent(renderer).transformed(ax.transAxes.inverted()))


def _make_room(ax: Axes, box: Bbox) -> None:
    """Widen ``ax``'s y-limits so that its data curves pass :data:`LEGEND_GAP` clear of ``box`` (axes fraction)."""
    to_axes = ax.transAxes.inverted()
    under = [
        pts[(pts[:, 0] >= box.x0) & (pts[:, 0] <= box.x1), 1]
        for line in ax.lines
        if line.get_transform() == ax.transData  # not the t_f line (x in data, y in axes fraction)
        for pts in [to_axes.transform(ax.transData.transform(np.asarray(line.get_xydata(), dtype=float)))]
    ]
    ys = np.concatenate(under) if under else np.empty(0)
    ys = ys[np.isfinite(ys)]
    if not ys.size:
        return
    lo, hi = ax.get_ylim()
    if box.y0 + box.y1 > 1.0:  # the legend at the top: the curves stay below box.y0 − gap
        room = box.y0 - LEGEND_GAP
        top = float(ys.max())
        if top > room > 0.2:
            ax.set_ylim(lo, lo + top * (hi - lo) / room)
    else:  # at the bottom: above box.y1 + gap
        room = 1.0 - box.y1 - LEGEND_GAP
        bottom = float(ys.min())
        if 1.0 - bottom > room > 0.2:
            ax.set_ylim(hi - (1.0 - bottom) * (hi - lo) / room, hi)
