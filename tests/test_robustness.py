"""scripts/robustness.py runs through: every case, both robots, both null spaces, its table, JSON and plot."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from tests.conftest import load_script


def test_cases_vary_one_parameter_at_a_time() -> None:
    cases = load_script("robustness").cases(0.2)
    assert cases[0] == ("none", 0.0) and len(cases) == 7
    assert {p for p, _ in cases[1:]} == {"stiffness", "appendage_mass", "base_inertia"}
    assert sorted(e for _, e in cases[1:]) == pytest.approx([-0.2] * 3 + [0.2] * 3)


def test_runs_through(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    script = load_script("robustness")
    out = tmp_path / "rob"
    assert script.main(["--robots", "paper", "orbit-panda", "--duration", "0.6", "--out", str(out)]) == 0
    doc = json.loads((out / "robustness.json").read_text())
    assert len(doc) == 28 and {row["robot"] for row in doc} == {"paper", "orbit-panda"}
    assert {row["null_space"] for row in doc} == {"paper", "authority"}
    assert all(math.isfinite(row["ratio"]) and row["rigid_tip_rms_m"] > 0.0 for row in doc)
    # the wrong model changes the controller's trial, never the plant of the rigid baseline's nominal case
    nominal = {(row["robot"], row["null_space"]): row for row in doc if row["case"] == "nominal"}
    wrong = [row for row in doc if row["case"] != "nominal"]
    key = ("robot", "null_space")
    assert all(
        row["simultaneous_tip_rms_m"] != nominal[tuple(row[k] for k in key)]["simultaneous_tip_rms_m"] for row in wrong
    )
    # (i) is run once per case: both null spaces read the same rigid baseline
    rigid = {(row["robot"], row["case"]): set() for row in doc}
    for row in doc:
        rigid[row["robot"], row["case"]].add(row["rigid_tip_rms_m"])
    assert all(len(values) == 1 for values in rigid.values())
    assert (out / "robustness.png").stat().st_size > 0
    assert "stiffness +20%" in capsys.readouterr().out
