"""Trial configs: TOML files, dotted overrides, and errors that name the key and the range."""

from __future__ import annotations

from pathlib import Path

import pytest

from spacebot.errors import ParameterError
from spacebot.sim.config import TrialConfig, from_dict, load_config, parse_override, to_dict, with_overrides
from tests.conftest import SCRIPTS


def test_defaults_are_the_paper() -> None:
    c = TrialConfig()
    assert (c.controller.D_c, c.controller.D_q, c.control_period_s) == (5.0, 1.0, 0.002)
    assert (c.trajectory.distance_m, c.trajectory.duration_s) == (0.2, 3.0)
    assert c.n_steps == 5000


def test_round_trip_and_shipped_toml() -> None:
    c = TrialConfig()
    assert from_dict(TrialConfig, to_dict(c)) == c
    shipped = load_config(SCRIPTS / "paper.toml")
    assert shipped.sensors.preset == "lab" and shipped.controller.kind == "simultaneous"


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"controller": {"Dc": 1.0}}, r"unknown key controller\.Dc; valid keys in controller: D_c, D_q"),
        ({"colour": 1}, r"unknown key colour; valid keys: control_period_s"),
        ({"controller": {"D_c": -1.0}}, r"controller\.D_c = -1\.0 is out of range; allowed: \[0, inf\]"),
        ({"duration_s": 0}, r"duration_s = 0\.0 is out of range; allowed: \(0, 3600\]"),
        ({"sensors": {"preset": "noisy"}}, r"sensors\.preset = 'noisy' is not allowed; choose one of ideal, lab"),
        ({"substeps": 1.5}, r"substeps must be an integer"),
        ({"controller": {"D_c": "big"}}, r"controller\.D_c must be a number"),
        ({"controller": 3}, r"controller must be a table"),
        ({"trajectory": {"direction": [1, 0]}}, r"trajectory\.direction must be a list of 3 numbers"),
    ],
)
def test_bad_configs_name_the_key(data: dict, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        from_dict(TrialConfig, data)


def test_bad_toml(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[controller\nD_c = 1")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_config(path)
    with pytest.raises(ParameterError, match="not found"):
        load_config(tmp_path / "missing.toml")


def test_overrides() -> None:
    c = with_overrides(
        TrialConfig(), dict([parse_override("controller.D_c=2.5"), parse_override("sensors.preset=lab")])
    )
    assert c.controller.D_c == 2.5 and c.sensors.preset == "lab"
    assert parse_override('controller.kind="rigid"') == ("controller.kind", "rigid")
    with pytest.raises(ParameterError, match=r"unknown key controller\.gain"):
        with_overrides(TrialConfig(), {"controller.gain": 1})
    with pytest.raises(ParameterError, match="KEY=VALUE"):
        parse_override("controller.D_c")
