"""Fig. 9 (Sec. IV.D) and the time-series helper, rendered headless with the Agg canvas."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from spacebot.analysis.plots import fig9, time_series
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
