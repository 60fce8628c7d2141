"""``spacebot compare --controllers``: one trial per controller on one experiment, one table, one overlay figure."""

from __future__ import annotations

import json
from pathlib import Path
from typing import get_args

import pytest

from spacebot.analysis.metrics import trial_metrics
from spacebot.analysis.plots import controllers_figure
from spacebot.apps.cli import main, parse_controllers
from spacebot.sim.config import ControllerKind
from spacebot.sim.trial import load_trial
from tests.conftest import forbid_simulation, one_error_line, png_size

# short trials: a 1 s move, 2.5 s in all (the move's window ends at 1.5 s, the last 2 s start at 0.5 s)
SHORT = ["--duration", "2.5", "--set", "trajectory.duration_s=1.0"]


def test_every_controller_kind_is_accepted_in_order() -> None:
    kinds = get_args(ControllerKind)
    assert parse_controllers(",".join(reversed(kinds))) == tuple(reversed(kinds))
    assert parse_controllers(" rigid , suppression ") == ("rigid", "suppression")


@pytest.mark.slow
def test_compare_controllers_writes_one_log_each_one_table_one_figure(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    kinds = ("rigid", "simultaneous", "suppression")
    assert main(["compare", "--controllers", ",".join(kinds), *SHORT, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    first = out.splitlines()[0]
    assert first.startswith(
        "plant: beam (N = 4 virtual joints, ζ = 0.5 %), servo velocity-loop"
    )  # the default experiment
    assert "; law of (ii): eq. (18)" in first  # the paper's law on the plant line, the others' below it
    assert "law of (i): eq. (25)" in out and "law of suppression: eq. (17) alone" in out
    trials = {kind: load_trial(tmp_path / f"{kind}.npz") for kind in (*kinds, "rest")}
    assert [trials[k].controller for k in kinds] == list(kinds)
    configs = [trials[k].meta.config for k in kinds]
    for config in configs[1:]:  # the same experiment: plant, servo, sensors and their seed
        assert (config.plant, config.servo, config.sensors) == (configs[0].plant, configs[0].servo, configs[0].sensors)
    # rigid and simultaneous are both run: the rest trial and Fig. 9 too, and the claims
    assert trials["rest"].meta.config.trajectory.distance_m == 0.0
    assert png_size(tmp_path / "fig9.png") == (1800, 1500)
    assert png_size(tmp_path / "controllers.png") == (1800, 1125)  # 12 × 7.5 in at 150 dpi
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert doc.pop("experiment") == first
    metrics = {kind: trial_metrics(trials[kind]) for kind in kinds}
    assert set(doc) == {*kinds, "laws", "rest", "claims", "claim_figures", "claim_margins"}
    for kind in kinds:  # the saved logs' metrics, and each trial's clearance
        clearance = {k: doc[kind].pop(k) for k in ("min_clearance_m", "min_clearance_pair", "min_clearance_t_s")}
        assert isinstance(clearance["min_clearance_m"], float) and len(clearance["min_clearance_pair"]) == 2
        assert doc[kind] == pytest.approx(metrics[kind].as_dict(), nan_ok=True)
    assert "target" not in out
    # one table: a column per controller, the ratios to rigid
    header = next(line for line in out.splitlines() if line.startswith("metric "))
    assert header.split() == [
        "metric",
        "(i)",
        "rigid",
        "(ii)",
        "simultaneous",
        "suppression",
        "(ii)/(i)",
        "suppression/(i)",
    ]
    assert "claims of Sec. IV.D" in out and "tip_rms_during_move [mm]" in out


@pytest.mark.slow
def test_compare_controllers_without_the_pair_runs_no_rest_trial(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["compare", "--controllers", "suppression", *SHORT, "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    written = sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith("."))
    assert written == ["controllers.png", "metrics.json", "run.json", "suppression.npz"]
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert set(doc) == {"experiment", "laws", "suppression"}
    assert "claims" not in out and "target" not in out


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("rigid,rigd", "unknown controller 'rigd' (did you mean 'rigid'?); choose from rigid, simultaneous"),
        ("rigid,simultaneous,rigid", "--controllers names rigid twice"),
        ("", "give one or more controllers"),
        ("rigid,", "give one or more controllers"),
    ],
)
def test_bad_controllers_are_refused_before_anything_runs(
    value: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    forbid_simulation(monkeypatch)
    assert main(["compare", "--controllers", value, "--out", str(tmp_path / "out")]) == 2
    assert message in one_error_line(capsys.readouterr().err)
    assert not (tmp_path / "out").exists()


def test_the_overlay_has_one_line_per_controller_on_each_panel(tmp_path: Path) -> None:
    from tests.conftest import rigid_trial, simultaneous_trial

    trials = {"rigid": rigid_trial(), "simultaneous": simultaneous_trial(), "other": rigid_trial()}
    fig = controllers_figure(trials, tmp_path / "c.png", subtitle="synthetic")
    assert len(fig.axes) == 4
    for ax in fig.axes:
        drawn = [line for line in ax.get_lines() if len(line.get_xdata()) == len(trials["rigid"].t)]
        assert len(drawn) == 3  # and the t_f line
        assert any(list(line.get_xdata()) == [3.0, 3.0] for line in ax.get_lines())
    # (b) is |x_e − x_e^d| in mm over the controlled rows
    error = fig.axes[1].get_lines()[0].get_ydata()
    rigid = trials["rigid"]
    assert error == pytest.approx(1e3 * abs(rigid.x_e[:, 0] - rigid.x_e_des[:, 0]) * (1 + 0.25) ** 0.5)
    assert png_size(tmp_path / "c.png") == (1800, 1125)


def test_ctrl_c_in_the_second_controller_keeps_the_first_log_and_saves_a_partial_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from contextlib import contextmanager
    from typing import Any

    from spacebot.apps.cli import _run

    real_bar = _run.progress_bar

    @contextmanager
    def ctrl_c_in_suppression(label: str, quiet: bool, position: int = 0) -> Any:
        if label != "suppression":
            with real_bar(label, quiet, position) as update:
                yield update
            return

        def update(done: int, total: int) -> None:
            if done > 100:
                raise KeyboardInterrupt

        yield update

    monkeypatch.setattr("spacebot.apps.cli._run.progress_bar", ctrl_c_in_suppression)
    assert main(["compare", "--controllers", "rigid,suppression", *SHORT, "--out", str(tmp_path)]) == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err and "the partial log" in err and str(tmp_path / "suppression.npz") in err
    assert load_trial(tmp_path / "rigid.npz").complete
    assert not load_trial(tmp_path / "suppression.npz").complete
    assert not (tmp_path / "metrics.json").exists()


@pytest.mark.slow
def test_with_view_the_controllers_run_side_by_side_and_without_a_viewer_still_finish(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["compare", "--controllers", "rigid,suppression", *SHORT, "--view", "--host", "256.1.1.1"]
    assert main([*args, "--out", str(tmp_path), "--quiet"]) == 0
    assert "no viewer" in capsys.readouterr().err  # one warning; the trials ran without it
    for kind in ("rigid", "suppression"):
        trial = load_trial(tmp_path / f"{kind}.npz")
        assert trial.complete and trial.controller == kind


def test_the_shaped_law_prints_its_shaper_and_where_its_move_ends(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from spacebot.sim.shaping import shaper_for

    assert main(["compare", "--controllers", "rigid,shaped", *SHORT, "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    config = load_trial(tmp_path / "shaped.npz").meta.config
    shaper = shaper_for(config)
    assert shaper is not None and shaper.kind == config.controller.shaper
    line = next(line for line in out.splitlines() if line.startswith("shaped: ") and "shaper" in line)
    # the move ends one shaper duration (ZVD: a damped period of the model's mode) after t_f
    assert f"t_f + {shaper.duration_s:.4f} = {1.0 + shaper.duration_s:.4f} s" in line
    assert json.loads((tmp_path / "metrics.json").read_text())["shaped_shaper"] == line.removeprefix("shaped: ")
    assert shaper.duration_s == pytest.approx(1 / (shaper.frequency_hz * (1 - shaper.damping_ratio**2) ** 0.5))
