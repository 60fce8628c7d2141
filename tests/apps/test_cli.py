"""The command line and the scripts researchers edit: each runs through, with --help and clean errors."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import spacebot
from spacebot.analysis.claims import claim_mark, paper_claims, rest_trial_config
from spacebot.analysis.clearance import trial_clearance
from spacebot.analysis.metrics import trial_metrics
from spacebot.apps.cli import _config_from, build_parser, main
from spacebot.sim.config import IDEAL_OVERRIDES, TrialConfig, robot_config, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.setup import plant_robot
from spacebot.sim.trial import load_trial
from tests.conftest import load_script, png_size


@pytest.mark.parametrize("command", [[], ["compare"], ["trial"], ["report"]])
def test_help(command: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main([*command, "--help"])
    assert info.value.code == 0
    assert "usage: spacebot" in capsys.readouterr().out


def test_report(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report"]) == 0
    out = capsys.readouterr().out
    assert "0.556 N m/rad" in out and "null-space authority" in out


@pytest.mark.slow
def test_compare_writes_everything(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The default ``compare`` is the experiment as the paper ran it: beam plant, a geared servo's velocity loop, lab
    sensors; its first line says so, and the report is the saved logs' metrics and claims, and no target."""
    assert main(["compare", "--duration", "4", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    first = out.splitlines()[0]
    for words in ("plant: beam (N = 4", "velocity-loop", "sensors lab", "control model: 1 virtual joint", "eq. (18)"):
        assert words in first, (words, first)
    assert "(ii)/(i)" in out and "residual_tip_rms" in out
    assert "target" not in out
    for name in ("rigid.npz", "simultaneous.npz", "rest.npz", "fig9.png", "metrics.json"):
        assert (tmp_path / name).stat().st_size > 1000
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert doc.pop("experiment") == first and set(doc.pop("laws")) == {"rigid", "simultaneous"}
    trials = {kind: load_trial(tmp_path / f"{kind}.npz") for kind in ("rigid", "simultaneous", "rest")}
    assert [trials[k].controller for k in trials] == ["rigid", "simultaneous", "simultaneous"]
    for trial in trials.values():
        config = trial.meta.config
        assert (config.plant.appendage, config.servo.model, config.sensors.preset) == ("beam", "velocity-loop", "lab")
        assert trial.meta.model_appendage_joints == ("appendage_joint",) and len(trial.meta.appendage_joints) == 4
    rest_config = trials["rest"].meta.config
    assert (
        rest_config.trajectory.distance_m == 0.0 and rest_config.sensors == trials["simultaneous"].meta.config.sensors
    )
    metrics = {kind: trial_metrics(trial) for kind, trial in trials.items()}
    # the clearances of the plant's bodies (the beam's segments), from the saved logs
    robot = plant_robot(trials["rigid"].meta.config, spacebot.load_robot())
    clearance = {kind: trial_clearance(trials[kind], robot) for kind in ("rigid", "simultaneous")}
    for kind, c in clearance.items():
        assert doc[kind].pop("min_clearance_pair") == list(c.pair)
        assert doc[kind].pop("min_clearance_m") == pytest.approx(c.min_clearance_m)
        assert doc[kind].pop("min_clearance_t_s") == pytest.approx(c.t_s)
    figures, margins = doc.pop("claim_figures"), doc.pop("claim_margins")
    claims = paper_claims(metrics["rigid"], metrics["simultaneous"], metrics["rest"])
    assert doc == {**{kind: pytest.approx(m.as_dict(), nan_ok=True) for kind, m in metrics.items()}, "claims": claims}
    assert set(figures) == set(claims) == set(margins)
    for name, holds in claims.items():  # each claim printed with its mark and its figures
        assert f"{claim_mark(holds)} {name:36s} {figures[name]}" in out
    assert doc["claims"]["velocity_error_during_smaller"] and doc["claims"]["position_error_during_smaller"]
    assert png_size(tmp_path / "fig9.png") == (1800, 1500)


def test_ideal_applies_after_the_robots_defaults_and_before_set() -> None:
    """--ideal sets the idealised case over the robot's defaults; --config, the options and --set still win."""
    parser = build_parser()

    def config(*argv: str) -> TrialConfig:
        return _config_from(parser.parse_args(["trial", *argv]))

    assert config() == robot_config("paper")
    ideal = config("--ideal")
    assert (ideal.plant.appendage, ideal.servo.model, ideal.sensors.preset) == ("virtual-joint", "ideal", "ideal")
    assert ideal == with_overrides(robot_config("paper"), dict(IDEAL_OVERRIDES))
    later = config("--ideal", "--sensors", "lab", "--set", "servo.model=lag", "--set", "plant.appendage=beam")
    assert (later.plant.appendage, later.servo.model, later.sensors.preset) == ("beam", "lag", "lab")
    # the servicers start from their own defaults, idealised the same way
    panda = config("--robot", "orbit-panda", "--ideal")
    assert panda == with_overrides(robot_config("orbit-panda"), dict(IDEAL_OVERRIDES))


@pytest.mark.slow
def test_compare_ideal_names_the_idealised_plant(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", "--ideal", "--duration", "4", "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    first = out.splitlines()[0]
    for words in ("plant: the control model", "servo ideal", "sensors ideal", "eq. (18)"):
        assert words in first, (words, first)
    assert "target" not in out
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert doc["experiment"] == first and "targets" not in doc
    assert load_trial(tmp_path / "rigid.npz").meta.config.plant.appendage == "virtual-joint"


def test_trial_with_overrides(tmp_path: Path) -> None:
    args = ["trial", "--controller", "suppression", "--duration", "1", "--sensors", "lab"]
    assert main([*args, "--set", "controller.D_c=0.5", "--out", str(tmp_path), "--quiet"]) == 0
    tr = load_trial(tmp_path / "suppression.npz")
    assert tr.meta.config.controller.D_c == 0.5 and tr.meta.config.sensors.preset == "lab"
    assert tr.controller == "suppression" and tr.t[-1] == pytest.approx(1.0)


def test_bad_input_is_one_clear_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["trial", "--set", "controller.D_c=-1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("spacebot: error: controller.D_c = -1") and "Traceback" not in err
    assert main(["trial", "--set", "controller.kind=rigd", "--out", str(tmp_path)]) == 2
    assert "did you mean 'rigid'?" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # nothing was run, nothing written
    assert main(["trial", "--config", str(tmp_path / "nope.toml")]) == 2
    assert "config file not found" in capsys.readouterr().err


@pytest.mark.slow
def test_paper_experiment_script_saves_both_trials_and_fig9_and_its_claims(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The script's own settings (10 s, lab sensors): what it writes, and the claims it prints."""
    assert load_script("paper_experiment").main(["--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    trials = {kind: load_trial(tmp_path / f"{kind}.npz") for kind in ("rigid", "simultaneous")}
    for kind, trial in trials.items():
        assert trial.controller == kind and trial.t[-1] == pytest.approx(10.0)
        assert trial.meta.config.sensors.preset == "lab" and trial.meta.config.controller.D_c == 5.0
    assert png_size(tmp_path / "fig9.png") == (1800, 1500)  # Fig. 9's six panels, 12 × 10 in at 150 dpi
    printed = {name: mark for mark, name in re.findall(r"^  \[([x ]|n/a)\]\s+(\w+)$", out, re.MULTILINE)}
    rest = trial_metrics(run_trial(rest_trial_config(trials["simultaneous"].meta.config)))
    claims = paper_claims(*(trial_metrics(trials[k]) for k in ("rigid", "simultaneous")), rest)
    assert printed == {name: "x" if holds else " " for name, holds in claims.items()}  # the saved logs' claims
    # Sec. IV.D with the lab sensors on the idealised plant: every claim holds but the arm's, whose rate after
    # t_f is mostly the white encoder-rate noise entering eq. (16) (its rest trial moves 0.8 times as fast)
    assert {name for name, holds in claims.items() if not holds} <= {"arm_keeps_moving_after_t_f"}, claims


def test_gain_study_script_shows_suppression_growing_with_D_c(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 8 s: the last 3 s of a 6 s trial start at t_f, inside the suppression's transient (there even ideal
    # sensors leave 1.7 of 3.2 mm); the old white encoder-rate noise happened to pass it
    assert load_script("gain_study").main(["--gains", "0", "5", "--duration", "8", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    rows = [
        [float(v) for v in m] for m in re.findall(r"^\s*([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)$", out, re.MULTILINE)
    ]
    assert [r[0] for r in rows] == [0.0, 5.0]
    (_, tip_off, *_), (_, tip_on, *_) = rows
    assert tip_on < 0.5 * tip_off  # eq. (18) with D_c = 5 at least halves the residual tip vibration
    assert all(0 < r[2] < 5.0 for r in rows)  # the end point still follows the path within mm either way
    assert png_size(tmp_path / "gain_study.png") == (1050, 600)  # 7 × 4 in at 150 dpi


def test_authority_script_prints_gamma_and_the_workspace_margin_per_controller(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert load_script("authority_along_path").main(["--duration", "3.2", "--every", "100"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()[1:]]
    assert [r[0] for r in rows] == ["rigid", "simultaneous"]
    for r in rows:
        assert 0.0 <= float(r[1]) <= float(r[3]) <= float(r[2]) <= 1.0  # γ min ≤ γ end ≤ γ max, a ratio of traces
        assert float(r[4]) >= 20.0  # the experiment stays at least 2 cm inside the workspace


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_engine_option_runs_every_trial_of_compare_on_that_engine(engine: str, tmp_path: Path) -> None:
    """`--engine python` runs the Python reference, so an edit of it shows in `compare`; each log records its engine."""
    from spacebot.sim.engine import compiled_available

    if engine == "compiled" and not compiled_available():
        pytest.skip("the compiled engine is not built")
    assert main(["compare", "--engine", engine, "--duration", "0.2", "--quiet", "--out", str(tmp_path)]) == 0
    assert {load_trial(tmp_path / f"{k}.npz").meta.engine for k in ("rigid", "simultaneous", "rest")} == {engine}
    assert main(["trial", "--engine", engine, "--duration", "0.2", "--quiet", "--out", str(tmp_path / "t")]) == 0
    assert load_trial(tmp_path / "t" / "simultaneous.npz").meta.engine == engine


def test_an_edit_of_the_python_reference_shows_with_engine_python(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """What a researcher does first: change the Python law and rerun; the C++ loop would not see the change."""
    import spacebot.sim.loop as loop

    calls: list[int] = []
    step = loop.run_python

    def counted(*args: object, **kwargs: object) -> object:
        calls.append(1)
        return step(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr("spacebot.sim.run.run_python", counted)
    assert main(["trial", "--engine", "python", "--duration", "0.1", "--quiet", "--out", str(tmp_path)]) == 0
    assert calls == [1]


@pytest.mark.parametrize("command", ["compare", "trial", "stability", "report"])
def test_every_command_that_takes_a_robot_takes_it_by_name_or_by_file(
    command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """--robot and --urdf are one choice, spelled alike on every command: the file names the same robot either way,
    and both at once are refused by name."""
    urdf = str(spacebot.get_robot("orbit-ur5").urdf_path)
    by_file = build_parser().parse_args([command, "--urdf", urdf])
    by_name = build_parser().parse_args([command, "--robot", urdf])
    if command != "report":
        assert _config_from(by_file).robot == _config_from(by_name).robot == urdf
    with pytest.raises(SystemExit) as exit_:
        build_parser().parse_args([command, "--robot", "paper", "--urdf", urdf])
    assert exit_.value.code == 2
    assert "--urdf" in capsys.readouterr().err


def test_compare_builds_each_trials_plant_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The builder makes each trial's plant once; the run, the clearance and the viewer read that one."""
    import spacebot.sim.robots as robots
    import spacebot.sim.setup as setup

    built: list[str] = []
    plant_robot = robots.plant_robot

    def counted(config: TrialConfig, model: spacebot.SpaceRobot) -> spacebot.SpaceRobot:
        built.append(config.controller.kind)
        return plant_robot(config, model)

    for module in (robots, setup):  # wherever a caller would take it from
        monkeypatch.setattr(module, "plant_robot", counted)
    assert main(["compare", "--duration", "0.3", "--quiet", "--out", str(tmp_path)]) == 0
    assert sorted(built) == ["rigid", "simultaneous", "simultaneous"]  # (i), (ii) and the rest trial
