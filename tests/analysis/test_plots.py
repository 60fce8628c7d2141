"""Fig. 9 (Sec. IV.D) and the time-series helper, rendered headless with the Agg canvas."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from spacebot.analysis.plots import STYLE_KEY_COLOUR, fig9, time_series
from spacebot.errors import SpacebotError
from spacebot.sim.trajectory import QuinticProfile
from spacebot.sim.trial import Trial
from tests.conftest import synthetic_meta, synthetic_trial_log

DT = 0.002
N = 5001
F_MODE = 0.8
T_F = 3.0


def make_trial(*, error_m: float, zeta: float, arm_after_radps: float, noise: float = 0.0) -> Trial:
    """A 10 s trial: the quintic path plus a decaying end-point error, a damped appendage, a drifting base."""
    rng = np.random.default_rng(1)
    t = np.arange(N) * DT
    profile = QuinticProfile(duration_s=T_F)
    x_des = profile.position(t, np.array([0.25, 0.05, 0.0]))
    xdot_des = profile.velocity(t)
    w = 2 * math.pi * F_MODE
    decay = np.exp(-zeta * w * t) * np.sin(w * t)
    x_e = x_des + error_m * np.column_stack([decay, -0.6 * decay, np.zeros(N)])
    xdot_e = (
        xdot_des
        + error_m
        * w
        * np.column_stack([np.cos(w * t), -0.6 * np.cos(w * t), np.zeros(N)])
        * np.exp(-zeta * w * t)[:, None]
    )
    phi_f = 0.05 * decay[:, None]
    phidot_f = np.gradient(phi_f, DT, axis=0)
    after = (t >= T_F)[:, None]
    phidot_m = np.where(after, arm_after_radps * np.sin(w * t)[:, None], 0.1 * np.sin(math.pi * t / T_F)[:, None])
    phidot_m = phidot_m * np.array([1.0, -1.5, 0.5])
    phi_m = np.radians([90.0, -45.0, -45.0]) + np.cumsum(phidot_m, axis=0) * DT
    yaw = 0.001 * t + 0.004 * decay
    return synthetic_trial_log(
        t,
        x_e=x_e,
        x_e_des=x_des,
        xdot_e=xdot_e,
        xdot_e_des=xdot_des,
        phi_m=phi_m,
        phidot_m=phidot_m,
        phi_f=phi_f,
        phidot_f=phidot_f,
        phi_f_est=phi_f,
        phidot_f_est=phidot_f + noise * rng.standard_normal((N, 1)),
        tau_ft=0.556 * phi_f,
        tip_deflection=0.3 * np.sin(phi_f),
        base_attitude=np.column_stack([np.zeros(N), np.zeros(N), yaw]),
        qdot_m_cmd=phidot_m,
        meta=synthetic_meta(T_F, F_MODE, arm_joints=("arm_1", "arm_2", "arm_3")),
    )


@pytest.fixture(scope="module")
def trials() -> tuple[Trial, Trial]:
    rigid = make_trial(error_m=4e-3, zeta=0.005, arm_after_radps=0.0)
    simultaneous = make_trial(error_m=4e-4, zeta=0.12, arm_after_radps=0.03, noise=0.01)
    return rigid, simultaneous


@pytest.fixture(scope="module")
def figure(trials: tuple[Trial, Trial], tmp_path_factory: pytest.TempPathFactory) -> tuple[Figure, Path]:
    path = tmp_path_factory.mktemp("plots") / "nested" / "fig9.png"
    return fig9(*trials, path=path), path


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    return width, height


@pytest.mark.slow
def test_fig9_has_six_panels_and_an_inset(figure: tuple[Figure, Path]) -> None:
    fig, _ = figure
    assert isinstance(fig.canvas, FigureCanvasAgg)
    assert len(fig.axes) == 6
    titles = [ax.get_title() for ax in fig.axes]
    assert [title[:3] for title in titles] == ["(a)", "(b)", "(c)", "(d)", "(e)", "(f)"]
    assert titles[0] == "(a) joint angles"
    insets = [child for ax in fig.axes for child in ax.child_axes]
    assert len(insets) == 1 and insets[0] in fig.axes[4].child_axes
    lo, hi = insets[0].get_xlim()
    assert lo == pytest.approx(T_F - 0.5) and hi == pytest.approx(10.0)
    ylo, yhi = insets[0].get_ylim()
    assert -20.0 < ylo < 0.0 < yhi < 20.0  # a few mm around the goal
    assert len(insets[0].lines) >= 3


def test_fig9_saves_a_png(figure: tuple[Figure, Path]) -> None:
    _, path = figure
    assert path.is_file() and path.stat().st_size > 50_000
    width, height = png_size(path)
    assert (width, height) == (1800, 1500)  # 12 × 10 in at 150 dpi


# (panel, curves of (i), curves of (ii) incl. estimates, desired lines); each panel adds the t_f line.
PANEL_LINES = [(0, 3, 3, 0), (1, 1, 1, 0), (2, 2, 2, 2), (3, 1, 2, 0), (4, 2, 2, 2), (5, 1, 1, 0)]


@pytest.mark.parametrize(("panel", "n_rigid", "n_simultaneous", "n_desired"), PANEL_LINES)
def test_fig9_panels_draw_rigid_dotted_and_simultaneous_solid(
    figure: tuple[Figure, Path], panel: int, n_rigid: int, n_simultaneous: int, n_desired: int
) -> None:
    fig, _ = figure
    ax = fig.axes[panel]
    lines = ax.lines
    assert len(lines) == n_rigid + n_simultaneous + n_desired + 1
    assert sum(line.get_linestyle() == ":" for line in lines) == n_rigid
    assert sum(line.get_linestyle() == "--" for line in lines) == 1  # t_f
    t_f_line = next(line for line in lines if line.get_linestyle() == "--")
    assert np.allclose(np.asarray(t_f_line.get_xdata(), dtype=float), T_F)
    assert all(len(line.get_xdata()) == N for line in lines if line.get_linestyle() in (":", "-"))
    legend = ax.get_legend()
    assert legend is not None
    texts = [text.get_text() for text in legend.get_texts()]
    assert "(i) rigid" in texts and "(ii) simultaneous" in texts
    assert "[" in ax.get_ylabel()
    assert ax.get_xlabel() == ("t [s]" if panel >= 4 else "")


def test_fig9_colours_follow_the_paper(figure: tuple[Figure, Path]) -> None:
    fig, _ = figure
    colours = {line.get_color() for line in fig.axes[2].lines if line.get_linewidth() < 1.0}
    assert {"green", "black"} <= colours  # desired x and y velocities
    assert "red" in {line.get_color() for line in fig.axes[3].lines}  # the estimate, eq. (19)


def data_lines(ax: Axes) -> list[Line2D]:
    """The curves of a panel: its lines in data coordinates (not the t_f line, whose y is in axes fraction)."""
    return [line for line in ax.lines if line.get_transform() == ax.transData]


def legend_entries(ax: Axes) -> dict[str, Line2D]:
    legend = ax.get_legend()
    assert legend is not None
    handles = [handle for handle in legend.legend_handles if isinstance(handle, Line2D)]
    return {text.get_text(): handle for text, handle in zip(legend.get_texts(), handles, strict=True)}


@pytest.mark.parametrize("panel", [1, 3, 5])
def test_fig9_style_entries_have_the_colours_of_their_curves(figure: tuple[Figure, Path], panel: int) -> None:
    """(b), (d), (f) draw (i) and (ii) in one colour each: the legend shows each in its curve's colour and style."""
    fig, _ = figure
    ax = fig.axes[panel]
    entries = legend_entries(ax)
    for label, style in (("(i) rigid", ":"), ("(ii) simultaneous", "-")):
        handle = entries[label]
        curves = [line for line in data_lines(ax) if line.get_linestyle() == style and line.get_linewidth() >= 1.0]
        assert curves and handle.get_linestyle() == style
        assert {to_hex(line.get_color()) for line in curves} == {to_hex(handle.get_color())}, label


@pytest.mark.parametrize("panel", [0, 1, 2, 3, 4, 5])
def test_fig9_colour_entries_match_a_curve(figure: tuple[Figure, Path], panel: int) -> None:
    """Every legend entry's colour is the colour of a curve of its panel (the style key of (a), (c), (e) aside:
    there colour tells the joints or the axes apart, and (i), (ii) are told by their line style)."""
    fig, _ = figure
    ax = fig.axes[panel]
    colours = {to_hex(line.get_color()) for line in data_lines(ax)}
    for label, handle in legend_entries(ax).items():
        if panel in (0, 2, 4) and label in ("(i) rigid", "(ii) simultaneous"):
            assert to_hex(handle.get_color()) == to_hex(STYLE_KEY_COLOUR)
        else:
            assert to_hex(handle.get_color()) in colours, label


def test_fig9_labels_t_f(figure: tuple[Figure, Path]) -> None:
    """The dashed line at the end of the motion is labelled on every panel, and named under the time axis."""
    fig, _ = figure
    for ax in fig.axes:
        (t_f_line,) = [line for line in ax.lines if line.get_linestyle() == "--"]
        assert str(t_f_line.get_label()).startswith("t_f")
    for ax in fig.axes[4:]:
        assert list(ax.get_xticks(minor=True)) == [T_F]
        assert [label.get_text() for label in ax.get_xticklabels(minor=True)] == ["$t_f$"]
        assert all(label.get_visible() for label in ax.get_xticklabels(minor=True))


def covered_curves(ax: Axes) -> list[str]:
    """The curves of ``ax`` that pass under its legend on the laid-out figure (display coordinates)."""
    fig = ax.get_figure(root=True)
    assert fig is not None
    legend = ax.get_legend()
    assert legend is not None
    box = legend.get_window_extent(fig.canvas.get_renderer())  # type: ignore[attr-defined]
    return [
        f"{line.get_color()} {line.get_linestyle()}"
        for line in data_lines(ax)
        if line.get_transform().transform_path(line.get_path()).intersects_bbox(box, filled=False)
    ]


def test_fig9_legends_cover_no_curve(figure: tuple[Figure, Path]) -> None:
    fig, _ = figure
    fig.draw_without_rendering()
    covered = {fig.axes[panel].get_title(): covered_curves(fig.axes[panel]) for panel in (0, 1, 2, 3, 5)}
    assert covered == {title: [] for title in covered}


@pytest.mark.slow
@pytest.mark.parametrize("figsize", [(7.0, 6.0), (16.0, 7.0)])
def test_fig9_joint_angle_legend_covers_no_curve_at_any_size(
    trials: tuple[Trial, Trial], figsize: tuple[float, float]
) -> None:
    """(a)'s joints fill the panel from top to bottom: the legend gets room above them, whatever the figure's size."""
    fig = fig9(*trials, figsize=figsize)
    fig.draw_without_rendering()
    assert covered_curves(fig.axes[0]) == []


def test_fig9_units(figure: tuple[Figure, Path], trials: tuple[Trial, Trial]) -> None:
    fig, _ = figure
    rigid, _ = trials
    joint = fig.axes[0].lines[0].get_ydata()
    assert np.allclose(np.asarray(joint, dtype=float), np.degrees(rigid.phi_m[:, 0]))
    tip = fig.axes[1].lines[0].get_ydata()
    assert np.allclose(np.asarray(tip, dtype=float), 1e3 * rigid.tip_deflection[:, 0])
    x = fig.axes[4].lines[0].get_ydata()
    assert np.asarray(x, dtype=float)[0] == pytest.approx(0.0, abs=1e-12)  # from the start


def test_time_series(trials: tuple[Trial, Trial], tmp_path: Path) -> None:
    rigid, simultaneous = trials
    path = tmp_path / "a" / "phidot_m.png"
    fig = time_series({"rigid": rigid, "simultaneous": simultaneous}, "phidot_m", path, columns=[0, 2], t_f=T_F)
    assert path.is_file() and path.stat().st_size > 5_000
    (ax,) = fig.axes
    assert len(ax.lines) == 2 * 2 + 1
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    assert labels == ["rigid [0]", "rigid [2]", "simultaneous [0]", "simultaneous [2]"]
    fig = time_series({"(ii)": simultaneous}, "tip_deflection", scale=1e3, ylabel="tip [mm]")
    (ax,) = fig.axes
    assert [text.get_text() for text in ax.get_legend().get_texts()] == ["(ii)"]
    assert np.allclose(np.asarray(ax.lines[0].get_ydata(), dtype=float), 1e3 * simultaneous.tip_deflection[:, 0])


def test_time_series_into_given_axes_and_errors(trials: tuple[Trial, Trial]) -> None:
    rigid, _ = trials
    fig = Figure()
    ax = fig.add_subplot()
    assert time_series({"r": rigid}, "tip_deflection", ax=ax) is fig
    with pytest.raises(SpacebotError, match="tip_deflection"):
        time_series({"r": rigid}, "tip")
    with pytest.raises(SpacebotError, match="column"):
        time_series({"r": rigid}, "phi_m", columns=[5])
