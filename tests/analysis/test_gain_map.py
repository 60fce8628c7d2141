"""spacebot.analysis.gain_map: the maps of a gain-map sweep's table and their targets, on a table made by hand."""

from __future__ import annotations

import itertools
import math

import pandas as pd
import pytest

from spacebot.analysis.gain_map import gain_map_figure, gain_map_targets, gain_maps


def _table(tip: dict[tuple[str, float, float], tuple[float, float]]) -> pd.DataFrame:
    """Two seeds per cell: (ii)'s tip RMS [m] for seeds 1 and 2 as given; γ and goal fixed except where noted."""
    rows = []
    for (null_space, d_c, d_q), tips in tip.items():
        for seed, value in zip((1, 2), tips, strict=True):
            rows.append(
                {
                    "controller.null_space": null_space,
                    "controller.D_c": d_c,
                    "controller.D_q": d_q,
                    "sensors.seed": seed,
                    "residual_tip_rms_m": value,
                    "min_gamma_after_t_f": 0.01 * seed if null_space == "authority" else 1e-6,
                    "goal_max_distance_after_m": 2e-4 * seed,
                }
            )
    return pd.DataFrame(rows)


def test_maps_average_the_ratio_and_take_the_worst_gamma_and_goal() -> None:
    """The tip map is the mean of (ii)/(i) with each seed's own (i); γ the smallest, the goal the largest, in mm."""
    cells = {
        (ns, d_c, d_q): (1e-4, 4e-4)
        for ns, d_c, d_q in itertools.product(["paper", "authority"], [2.5, 5.0], [0.5, 1.0])
    }
    maps = gain_maps(_table(cells), {1: 1e-3, 2: 2e-3})
    assert maps["tip"].loc[("authority", 2.5), 0.5] == pytest.approx(0.5 * (0.1 + 0.2))
    assert maps["gamma"].loc[("authority", 5.0), 1.0] == pytest.approx(0.01)
    assert maps["goal_mm"].loc[("paper", 5.0), 1.0] == pytest.approx(0.4)
    with pytest.raises(ValueError, match=r"sensors\.seed"):
        gain_maps(_table(cells).drop(columns="sensors.seed"), {1: 1e-3})


def test_targets_name_the_worst_cell() -> None:
    """The tip target fails in its worst cell, which the figure names; γ and goal are judged on their own maps."""
    cells = {("authority", d_c, d_q): (1e-4, 1e-4) for d_c, d_q in itertools.product([2.5, 5.0, 10.0], [0.5, 1.0])}
    cells["authority", 10.0, 0.5] = (1e-3, 1e-3)  # ratio 0.75 there
    cells["authority", 1.0, 0.5] = (5e-3, 5e-3)  # outside the judged D_c: ignored
    maps = gain_maps(_table(cells), {1: 1e-3, 2: 2e-3})
    tip, gamma, goal = gain_map_targets(maps, "authority")
    assert not tip.holds and tip.value == pytest.approx(0.75) and "D_c = 10, D_q = 0.5" in tip.figure
    assert gamma.holds and gamma.value == pytest.approx(0.01)
    assert goal.holds and goal.value == pytest.approx(0.4)
    with pytest.raises(ValueError, match="no cell of null space 'paper'"):
        gain_map_targets(maps, "paper")


def test_a_missing_cell_value_is_not_a_pass() -> None:
    cells = {("authority", d_c, 1.0): (1e-4, 1e-4) for d_c in (2.5, 5.0, 10.0)}
    table = _table(cells)
    table.loc[0, "min_gamma_after_t_f"] = math.nan
    maps = gain_maps(table, {1: 1e-3, 2: 2e-3})
    _, gamma, _ = gain_map_targets(maps, "authority")
    assert gamma.holds is None and math.isnan(gamma.value)


def test_figure_has_a_row_per_null_space() -> None:
    cells = {
        (ns, d_c, d_q): (1e-4, 2e-4)
        for ns, d_c, d_q in itertools.product(["paper", "authority"], [2.5, 5.0], [0.5, 1.0])
    }
    fig = gain_map_figure(gain_maps(_table(cells), {1: 1e-3, 2: 2e-3}))
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles == [
        "paper: mean residual tip vibration (ii)/(i)",
        "paper: smallest γ after t_f",
        "authority: mean residual tip vibration (ii)/(i)",
        "authority: smallest γ after t_f",
    ]
