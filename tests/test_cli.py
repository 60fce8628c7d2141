"""The command line and the scripts researchers edit: each runs through, with --help and clean errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from spacebot.apps.cli import main
from spacebot.sim.trial import load_trial
from tests.conftest import load_script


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


def test_compare_writes_everything(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", "--duration", "4", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "(ii)/(i)" in out and "residual_tip_rms" in out
    for name in ("rigid.npz", "simultaneous.npz", "fig9.png", "metrics.json"):
        assert (tmp_path / name).stat().st_size > 1000
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert set(doc) == {"rigid", "simultaneous", "claims"}
    assert load_trial(tmp_path / "rigid.npz").controller == "rigid"


def test_trial_with_overrides(tmp_path: Path) -> None:
    args = ["trial", "--controller", "suppression", "--duration", "1", "--sensors", "lab"]
    assert main([*args, "--set", "controller.D_c=0.5", "--out", str(tmp_path), "--quiet"]) == 0
    tr = load_trial(tmp_path / "suppression.npz")
    assert tr.meta["config"]["controller"]["D_c"] == 0.5 and tr.meta["config"]["sensors"]["preset"] == "lab"


def test_bad_input_is_one_clear_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["trial", "--set", "controller.D_c=-1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("spacebot: error: controller.D_c = -1") and "Traceback" not in err
    assert main(["trial", "--config", str(tmp_path / "nope.toml")]) == 2
    assert "config file not found" in capsys.readouterr().err


def test_paper_experimentload_script(tmp_path: Path) -> None:
    assert load_script("paper_experiment").main(["--duration", "3.5", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "fig9.png").exists()


def test_gain_studyload_script(tmp_path: Path) -> None:
    assert load_script("gain_study").main(["--gains", "0", "5", "--duration", "3.5", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "gain_study.png").exists()


def test_authorityload_script(capsys: pytest.CaptureFixture[str]) -> None:
    assert load_script("authority_along_path").main(["--duration", "3.2", "--every", "100"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()[1:]]
    assert [r[0] for r in rows] == ["rigid", "simultaneous"]
    for r in rows:
        assert 0.0 <= float(r[1]) <= float(r[2]) <= 1.0
        assert float(r[4]) >= 20.0  # the experiment stays at least 2 cm inside the workspace
