"""The paper's Fig. 9 (Sec. IV.D): (i) the rigid-model control dotted, (ii) the simultaneous one solid, on six
panels; :func:`fig9_3d` is its layout for a 3-D servicer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.typing import LineStyleType

from spacebot.analysis.figure_style import (
    AXIS_COLOURS,
    DESIRED_COLOURS,
    DESIRED_WIDTH,
    ESTIMATE_COLOUR,
    RIGID_STYLE,
    SIMULTANEOUS_STYLE,
    SINGLE_COLOURS,
    _colour_entry,
    _finish_panels,
    _new_figure,
    _style_legend,
    _wrapped,
)
from spacebot.analysis.metrics import trial_position_rows, trial_t_f
from spacebot.sim.trial import Trial


def _arm_joint_labels(trial: Trial) -> list[str]:
    n = np.asarray(trial.phi_m).reshape(len(trial.t), -1).shape[1]
    names = trial.meta.arm_joints
    if len(names) == n:
        return list(names)
    return [f"φ_m{j + 1}" for j in range(n)]


def _pair_t_f(rigid: Trial, simultaneous: Trial, t_f: float | None) -> float:
    return trial_t_f(rigid if simultaneous.meta.config is None else simultaneous) if t_f is None else float(t_f)


def fig9(
    rigid: Trial,
    simultaneous: Trial,
    path: str | Path | None = None,
    *,
    t_f: float | None = None,
    inset_start_s: float | None = None,
    figsize: tuple[float, float] = (12.0, 10.0),
    subtitle: str = "",
) -> Figure:
    """Fig. 9 of the paper: (i) ``rigid`` dotted and (ii) ``simultaneous`` solid (Sec. IV.D).

    Panels: (a) arm joint angles, (b) tip deflection, (c) end-point velocities with the desired
    ones (eq. 22; x green, y black), (d) virtual-joint rate, true and estimated (eq. 19, red),
    (e) end-point position from the start of the desired path, with an inset on x near the goal,
    (f) base yaw. A dashed line marks t_f, the end of the motion, on every panel; it is named under the time
    axis. On panels with one colour per experiment the legend draws (i) and (ii) in their curves' colours; the
    legends are kept off the curves (the y-range widened to make room).

    Args:
        rigid: the trial of experiment (i).
        simultaneous: the trial of experiment (ii).
        path: if given, the figure is saved there (PNG, 150 dpi), creating the folder.
        t_f: end of the motion [s]; default: the trials' meta, else 3 s.
        inset_start_s: first time shown in the inset of (e); default t_f − 0.5 s.
        figsize: figure size [inch].
        subtitle: a second title line, e.g. the plant the trials ran on.

    Trials of a 3-D robot (a task with z, or several panels) get :func:`fig9_3d` instead.
    """
    if is_3d(simultaneous) or is_3d(rigid):
        return fig9_3d(rigid, simultaneous, path, t_f=t_f, figsize=figsize, subtitle=subtitle)
    t_f = _pair_t_f(rigid, simultaneous, t_f)
    fig, axes, pairs = _six_panels(rigid, simultaneous, "Fig. 9", figsize, subtitle)
    (ax_a, ax_b), (ax_c, ax_d), (ax_e, ax_f) = axes

    _plot_joint_angles(ax_a, pairs, simultaneous)  # (a) manipulator joint angles, one colour per joint

    # (b) tip deflection.
    for (trial, style), colour in zip(pairs, SINGLE_COLOURS, strict=True):
        tip = 1e3 * np.asarray(trial.tip_deflection, dtype=float).reshape(len(trial.t), -1)
        ax_b.plot(trial.t, tip, color=colour, linestyle=style)
    ax_b.set(title="(b) tip deflection", ylabel="tip deflection [mm]")
    _style_legend(ax_b, colours=SINGLE_COLOURS, loc="upper right")

    # (c) end-point velocities and the desired ones (eq. 22).
    for trial, style in pairs:
        xdot = np.asarray(trial.xdot_e, dtype=float)
        for k in range(2):
            ax_c.plot(trial.t, xdot[:, k], color=AXIS_COLOURS[k], linestyle=style)
    xdot_des = np.asarray(simultaneous.xdot_e_des, dtype=float)
    for k in range(2):
        ax_c.plot(simultaneous.t, xdot_des[:, k], color=DESIRED_COLOURS[k], linewidth=DESIRED_WIDTH)
    ax_c.set(title="(c) end-point velocities", ylabel="ẋ_e [m/s]")
    _style_legend(ax_c, _axis_entries(), loc="upper right")

    # (d) virtual-joint rate: true (i), true (ii), estimate of (ii), in the model's coordinates (on the beam plant
    # the chain's equivalent one-joint rate, its root spring moment's rate over K_f, which eq. 19 estimates)
    for (trial, style), colour in zip(pairs, SINGLE_COLOURS, strict=True):
        ax_d.plot(trial.t, trial.phidot_f_model[:, 0], color=colour, linestyle=style)
    ax_d.plot(
        simultaneous.t,
        simultaneous.phidot_f_est_model[:, 0],
        color=ESTIMATE_COLOUR,
        linewidth=0.7,
        alpha=0.8,
        zorder=1.5,  # under the true rates, which stay readable through the noise
    )
    chain = len(simultaneous.meta.appendage_joints) > len(simultaneous.meta.model_appendage_joints) > 0
    ax_d.set(
        title="(d) virtual-joint rate" + (" (the beam's root moment / K_f)" if chain else ""), ylabel="φ̇_f [rad/s]"
    )
    _style_legend(
        ax_d,
        [_colour_entry(ESTIMATE_COLOUR, "(ii) estimate, eq. (19)", linewidth=0.8)],
        colours=SINGLE_COLOURS,
        loc="lower right",
    )

    # (e) end-point position from the start of the desired path, with the desired path.
    for trial, style in pairs:
        rel = _relative_position(trial)
        for k in range(2):
            ax_e.plot(trial.t, rel[:, k], color=AXIS_COLOURS[k], linestyle=style)
    des = np.asarray(simultaneous.x_e_des, dtype=float)
    des_rel = des - des[0]
    for k in range(2):
        ax_e.plot(simultaneous.t, des_rel[:, k], color=DESIRED_COLOURS[k], linewidth=DESIRED_WIDTH)
    ax_e.set(title="(e) end-point position", ylabel="x_e − x_e(0) [m]")
    # between the goal line and the inset ("best" does not see the inset)
    _style_legend(ax_e, _axis_entries(), loc="upper right", anchor=(0.99, 0.87), ncols=3)
    _position_inset(ax_e, pairs, des_rel, simultaneous.t, t_f, inset_start_s)

    # (f) base attitude (yaw).
    for (trial, style), colour in zip(pairs, SINGLE_COLOURS, strict=True):
        yaw = np.degrees(np.unwrap(np.asarray(trial.base_attitude, dtype=float)[:, 2]))
        ax_f.plot(trial.t, yaw, color=colour, linestyle=style)
    ax_f.set(title="(f) base attitude", ylabel="base yaw [deg]")
    _style_legend(ax_f, colours=SINGLE_COLOURS, loc="upper right")

    clear = (ax_a, ax_b, ax_c, ax_d, ax_f)  # (e): its legend sits between the goal line and the inset
    return _finish_panels(fig, axes, [rigid, simultaneous], t_f, path, clear_legends=clear)


def _six_panels(
    rigid: Trial, simultaneous: Trial, title: str, figsize: tuple[float, float], subtitle: str = ""
) -> tuple[Figure, np.ndarray, tuple[tuple[Trial, LineStyleType], ...]]:
    """The 3 × 2 figure of Fig. 9 and its 3-D layout, titled (``subtitle`` on a second line), and the
    (trial, line style) pairs (i), (ii)."""
    fig = _new_figure(figsize)
    text = f"{title}: (i) end-point control on the rigid model, (ii) simultaneous control"
    fig.suptitle(f"{text}\n{_wrapped(subtitle)}" if subtitle else text, fontsize="medium")
    axes = fig.subplots(3, 2, sharex=True)
    return fig, axes, ((rigid, RIGID_STYLE), (simultaneous, SIMULTANEOUS_STYLE))


def _plot_joint_angles(ax: Axes, pairs: tuple[tuple[Trial, LineStyleType], ...], simultaneous: Trial) -> None:
    """Panel (a) of both Fig. 9 layouts: the arm's joint angles, one colour per joint, (i) dotted."""
    joint_labels = _arm_joint_labels(simultaneous)
    joint_colours = [f"C{j}" for j in range(len(joint_labels))]
    for trial, style in pairs:
        phi = np.degrees(np.asarray(trial.phi_m, dtype=float).reshape(len(trial.t), -1))
        for j in range(phi.shape[1]):
            ax.plot(trial.t, phi[:, j], color=joint_colours[j % len(joint_colours)], linestyle=style)
    ax.set(title="(a) joint angles", ylabel="φ_m [deg]")
    entries = [_colour_entry(c, n) for c, n in zip(joint_colours, joint_labels, strict=True)]
    # across the top, in one row (three for a long arm); _clear_legends then keeps the curves below it
    n = 2 + len(entries)
    _style_legend(ax, entries, loc="upper center", ncols=n if n <= 5 else math.ceil(n / 3))


def is_3d(trial: Trial) -> bool:
    """True for a trial of a 3-D servicer: its task controls z, or its log has panels."""
    return 2 in trial_position_rows(trial) or bool(trial.meta.panels)


def fig9_3d(
    rigid: Trial,
    simultaneous: Trial,
    path: str | Path | None = None,
    *,
    t_f: float | None = None,
    figsize: tuple[float, float] = (12.0, 10.0),
    subtitle: str = "",
) -> Figure:
    """Fig. 9 for a 3-D servicer: (i) ``rigid`` dotted, (ii) ``simultaneous`` solid, one colour per panel.

    Panels: (a) arm joint angles, (b) each panel's tip deflection along its normal, (c) end-point
    speed and the desired one (eq. 22), (d) each panel's root-joint rate, true, and estimated in (ii)
    (red), (e) end-point position error |x_e − x_e^d| over the controlled rows, (f) base attitude
    (roll, pitch, yaw) from its initial value.
    """
    t_f = _pair_t_f(rigid, simultaneous, t_f)
    fig, axes, pairs = _six_panels(rigid, simultaneous, "3-D servicer", figsize, subtitle)
    (ax_a, ax_b), (ax_c, ax_d), (ax_e, ax_f) = axes
    panels = list(simultaneous.meta.panels)

    _plot_joint_angles(ax_a, pairs, simultaneous)

    n_tip = np.asarray(simultaneous.tip_deflection).reshape(len(simultaneous.t), -1).shape[1]
    names = panels if len(panels) == n_tip else [f"appendage {i + 1}" for i in range(n_tip)]
    colours = [f"C{i}" for i in range(n_tip)]
    for trial, style in pairs:
        tip = 1e3 * np.asarray(trial.tip_deflection, dtype=float).reshape(len(trial.t), -1)
        for i in range(tip.shape[1]):
            ax_b.plot(trial.t, tip[:, i], color=colours[i % len(colours)], linestyle=style)
    ax_b.set(title="(b) panel tip deflection", ylabel="along the normal [mm]")
    _style_legend(ax_b, [_colour_entry(c, n) for c, n in zip(colours, names, strict=True)], loc="upper right")

    for (trial, style), colour in zip(pairs, SINGLE_COLOURS, strict=True):
        rows = trial_position_rows(trial)
        ax_c.plot(trial.t, np.linalg.norm(np.asarray(trial.xdot_e)[:, rows], axis=1), color=colour, linestyle=style)
    rows = trial_position_rows(simultaneous)
    speed_des = np.linalg.norm(np.asarray(simultaneous.xdot_e_des)[:, rows], axis=1)
    ax_c.plot(simultaneous.t, speed_des, color=DESIRED_COLOURS[0], linewidth=DESIRED_WIDTH)
    ax_c.set(title="(c) end-point speed", ylabel="|ẋ_e| [m/s]")
    desired = [_colour_entry(DESIRED_COLOURS[0], "desired", linewidth=DESIRED_WIDTH)]
    _style_legend(ax_c, desired, colours=SINGLE_COLOURS, loc="upper right")

    measured, joints = simultaneous.meta.measured_appendage_joints, simultaneous.meta.appendage_joints
    roots = [joints.index(j) for j in measured if j in joints] or [0]
    for trial, style in pairs:
        rate = np.asarray(trial.phidot_f, dtype=float).reshape(len(trial.t), -1)
        for i, col in enumerate(roots):
            ax_d.plot(trial.t, rate[:, col], color=colours[i % len(colours)], linestyle=style)
    estimate = np.asarray(simultaneous.phidot_f_est, dtype=float).reshape(len(simultaneous.t), -1)
    for col in roots:
        ax_d.plot(simultaneous.t, estimate[:, col], color=ESTIMATE_COLOUR, linewidth=0.7, alpha=0.8, zorder=1.5)
    ax_d.set(title="(d) panel root-joint rate", ylabel="φ̇_f [rad/s]")
    _style_legend(ax_d, [_colour_entry(ESTIMATE_COLOUR, "(ii) estimate", linewidth=0.8)], loc="upper right")

    for (trial, style), colour in zip(pairs, SINGLE_COLOURS, strict=True):
        rows = trial_position_rows(trial)
        err = np.asarray(trial.x_e)[:, rows] - np.asarray(trial.x_e_des)[:, rows]
        ax_e.plot(trial.t, 1e3 * np.linalg.norm(err, axis=1), color=colour, linestyle=style)
    ax_e.set(title="(e) end-point position error", ylabel="|x_e − x_e^d| [mm]")
    _style_legend(ax_e, colours=SINGLE_COLOURS, loc="upper right")

    for trial, style in pairs:
        att = np.degrees(np.unwrap(np.asarray(trial.base_attitude, dtype=float), axis=0))
        for k, label_colour in enumerate(("tab:red", "tab:green", "tab:blue")):
            ax_f.plot(trial.t, att[:, k] - att[0, k], color=label_colour, linestyle=style)
    ax_f.set(title="(f) base attitude", ylabel="from t = 0 [deg]")
    _style_legend(
        ax_f,
        [
            _colour_entry(c, n)
            for c, n in zip(("tab:red", "tab:green", "tab:blue"), ("roll", "pitch", "yaw"), strict=True)
        ],
        loc="upper right",
    )

    return _finish_panels(fig, axes, [rigid, simultaneous], t_f, path, clear_legends=tuple(axes.flat))


def _axis_entries() -> list[Line2D]:
    return [
        _colour_entry(AXIS_COLOURS[0], "x"),
        _colour_entry(AXIS_COLOURS[1], "y"),
        _colour_entry(DESIRED_COLOURS[0], "x desired", linewidth=DESIRED_WIDTH),
        _colour_entry(DESIRED_COLOURS[1], "y desired", linewidth=DESIRED_WIDTH),
    ]


def _relative_position(trial: Trial) -> np.ndarray:
    """x_e measured from the start of the trial's desired path, N × 3 [m]."""
    return np.asarray(trial.x_e, dtype=float) - np.asarray(trial.x_e_des, dtype=float)[0]


def _position_inset(
    ax: Axes,
    pairs: Sequence[tuple[Trial, LineStyleType]],
    des_rel: np.ndarray,
    t_des: np.ndarray,
    t_f: float,
    inset_start_s: float | None,
) -> Axes:
    """The enlarged view of x near the goal in Fig. 9(e), in mm from the goal."""
    t0 = t_f - 0.5 if inset_start_s is None else float(inset_start_s)
    goal = float(des_rel[-1, 0])
    inset = ax.inset_axes((0.42, 0.13, 0.55, 0.5))
    lo, hi = -1.0, 1.0  # at least ±1 mm shown
    for trial, style in pairs:
        x = 1e3 * (_relative_position(trial)[:, 0] - goal)
        inset.plot(trial.t, x, color=AXIS_COLOURS[0], linestyle=style, linewidth=1.0)
        shown = x[np.asarray(trial.t) >= t_f]  # the hold; the approach may run off the bottom
        if shown.size:
            lo, hi = min(lo, float(shown.min())), max(hi, float(shown.max()))
    inset.plot(t_des, 1e3 * (des_rel[:, 0] - goal), color=DESIRED_COLOURS[0], linewidth=DESIRED_WIDTH, zorder=1.5)
    inset.axvline(t_f, color="0.5", linestyle="--", linewidth=0.8)
    margin = 0.15 * (hi - lo)
    inset.set_xlim(t0, float(t_des[-1]))
    inset.set_ylim(lo - margin, hi + margin)
    inset.set_ylabel("x − goal [mm]", fontsize="x-small")
    inset.set_title("x near the goal", fontsize="x-small", pad=2)
    inset.tick_params(labelsize="x-small")
    inset.set_facecolor("white")
    inset.grid(True, linewidth=0.3, alpha=0.5)
    return inset
