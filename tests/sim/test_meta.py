"""The trial log's metadata is a typed, frozen TrialMeta: it round-trips through the .npz, an older
log's meta (keys missing or unknown) loads with the documented defaults, a wrong-typed key is refused
naming the key, and marking a trial incomplete makes a new meta instead of changing the old one."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import spacebot
from spacebot.analysis.metrics import trial_mode_frequency_hz, trial_position_rows, trial_t_f
from spacebot.errors import TrialFileError
from spacebot.sim.build import build_trial
from spacebot.sim.config import ControllerConfig, ServoConfig, TrialConfig
from spacebot.sim.meta import MetaError, TrialMeta
from spacebot.sim.trial import ARRAY_FIELDS, Trial, load_trial, meta_json, read_trial_meta


@pytest.fixture(scope="module")
def trial() -> Trial:
    return spacebot.run_trial(TrialConfig(duration_s=0.02))


def _full_meta() -> TrialMeta:
    """A meta with every field away from its default (and an infinite config limit)."""
    config = TrialConfig(
        robot="orbit-panda",
        controller=ControllerConfig(kind="rigid", D_c=2.5),
        servo=ServoConfig(model="lag", rate_limit_radps=math.inf, torque_limit_nm=40.0),
    )
    return TrialMeta(
        config=config,
        urdf="<robot name='x'/>",
        arm_joints=("a1", "a2"),
        appendage_joints=("p1", "p2", "p3"),
        model_appendage_joints=("p",),
        appendage_stiffness=((0.5, 0.1, 0.0), (0.1, 1.5, 0.2), (0.0, 0.2, 2.5)),
        appendage_damping=(0.0, 0.01, 0.02),
        model_rate_map=((0.9, 0.2, -0.1),),
        end_point_frame="hand",
        root="planar",
        mode_frequency_hz=0.42,
        task_rows=(0, 1, 2, 5),
        panels=("panel_left",),
        measured_appendage_joints=("p1",),
        engine="python",
        spacebot_version="9.9.9",
        complete=False,
        error="interrupted",
    )


def _write_log(path: Path, trial: Trial, meta: Any) -> Path:
    """A log of ``trial``'s arrays with ``meta`` (plain data) as its JSON meta, as an older version wrote it."""
    arrays = {name: getattr(trial, name) for name in ARRAY_FIELDS}
    np.savez_compressed(path, **arrays, joint_names=np.array(trial.joint_names), meta=np.array(json.dumps(meta)))
    return path


def test_every_field_round_trips_through_json() -> None:
    meta = _full_meta()
    away = [f.name for f in dataclasses.fields(TrialMeta) if getattr(meta, f.name) != getattr(TrialMeta(), f.name)]
    assert away == [f.name for f in dataclasses.fields(TrialMeta)]  # a new field joins _full_meta
    data = json.loads(meta_json(meta))
    assert set(data) == {f.name for f in dataclasses.fields(TrialMeta)}
    back = TrialMeta.from_json_dict(data)
    assert back == meta
    assert back.config is not None and math.isinf(back.config.servo.rate_limit_radps)


def test_saved_trial_reads_back_with_an_equal_meta(tmp_path: Path, trial: Trial) -> None:
    path = dataclasses.replace(trial, meta=_full_meta()).save(tmp_path / "t.npz")
    assert read_trial_meta(path) == _full_meta()  # (its joints are not the trial's: load_trial refuses the log)
    again = load_trial(trial.save(tmp_path / "u.npz"))
    assert again.meta == trial.meta and again.meta.config == TrialConfig(duration_s=0.02)


def test_the_log_of_a_run_records_its_robot(trial: Trial) -> None:
    robot = spacebot.get_robot("paper")
    meta = trial.meta
    assert meta.urdf == robot.urdf_text and meta.arm_joints == tuple(robot.arm_joints)
    assert meta.appendage_stiffness == tuple(robot.stiffness.tolist()) and meta.root == "free-flyer"
    assert meta.engine in ("compiled", "python") and meta.spacebot_version == spacebot.__version__
    assert meta.mode_frequency_hz is not None and 0.1 < meta.mode_frequency_hz < 10.0
    assert meta.complete and meta.error is None


def test_an_older_log_loads_with_the_documented_defaults(tmp_path: Path, trial: Trial) -> None:
    """A meta of an older version: no engine, task rows, panels, mode or measured joints; an extra key
    that is no longer written; a config with a key this version does not know and sections missing."""
    old = {
        "config": {"duration_s": 0.02, "controller": {"kind": "rigid", "retired_gain": 3.0}},
        "urdf": trial.meta.urdf,
        "arm_joints": list(trial.meta.arm_joints),
        "appendage_joints": ["appendage_joint"],
        "appendage_stiffness": [0.556],
        "tip_lengths": [0.3],
        "complete": True,
    }
    loaded = load_trial(_write_log(tmp_path / "old.npz", trial, old))
    meta = loaded.meta
    assert meta.config == TrialConfig(duration_s=0.02, controller=ControllerConfig(kind="rigid"))
    assert meta.appendage_joints == ("appendage_joint",) and meta.appendage_stiffness == (0.556,)
    assert (meta.engine, meta.mode_frequency_hz, meta.error) == (None, None, None)
    assert (meta.task_rows, meta.panels, meta.measured_appendage_joints, meta.appendage_damping) == ((), (), (), ())
    assert (meta.root, meta.end_point_frame, meta.spacebot_version) == ("free-flyer", "end_point", "")
    assert not hasattr(meta, "tip_lengths")
    # what reads the meta falls back to the paper: x-y rows, 0.8 Hz; t_f from the config's default
    assert trial_position_rows(loaded) == [0, 1] and trial_mode_frequency_hz(loaded) == 0.8
    assert trial_t_f(loaded) == 3.0 and loaded.controller == "rigid"


def test_a_log_without_any_meta_key_loads_as_the_default_meta(tmp_path: Path, trial: Trial) -> None:
    loaded = load_trial(_write_log(tmp_path / "bare.npz", trial, {}))
    assert loaded.meta == TrialMeta() and loaded.complete and loaded.controller == "?"
    assert read_trial_meta(tmp_path / "bare.npz").config is None


WRONG = [
    ("arm_joints", 3, "arm_joints"),
    ("arm_joints", ["a", 2], "2 (int) at index 1"),
    ("complete", "yes", "complete"),
    ("task_rows", [0, 1.5], "1.5 (float) at index 1"),
    ("root", "floating", "root"),
    ("engine", "gpu", "engine"),
    ("mode_frequency_hz", "0.8 Hz", "mode_frequency_hz"),
    ("urdf", None, "urdf"),
    ("error", 7, "error"),
    ("config", [1, 2], "config"),
    ("config", {"controller": {"D_c": "big"}}, "controller.D_c"),
    ("config", {"controller": {"D_c": -5.0}}, "controller.D_c"),
]


@pytest.mark.parametrize(("key", "value", "named"), WRONG)
def test_a_wrong_typed_key_is_refused_naming_it(key: str, value: Any, named: str, tmp_path: Path, trial: Trial) -> None:
    data = {**json.loads(meta_json(trial.meta)), key: value}
    path = _write_log(tmp_path / "bad.npz", trial, data)
    for read in (load_trial, read_trial_meta):
        with pytest.raises(TrialFileError) as info:
            read(path)
        message = str(info.value)
        assert str(path) in message and f"meta key {key!r}" in message and named in message, message


def test_trial_meta_is_frozen_and_holds_tuples() -> None:
    meta = TrialMeta(arm_joints=["a1", "a2"], appendage_stiffness=[1, 2.5])  # type: ignore[arg-type]
    assert meta.arm_joints == ("a1", "a2") and meta.appendage_stiffness == (1.0, 2.5)
    assert all(isinstance(k, float) for k in meta.appendage_stiffness)
    with pytest.raises(dataclasses.FrozenInstanceError):
        meta.complete = False  # type: ignore[misc]
    with pytest.raises(MetaError, match="meta key 'complete'"):
        TrialMeta(complete=1)  # type: ignore[arg-type]
    with pytest.raises(MetaError, match="meta key 'config'"):
        TrialMeta(config={"duration_s": 1.0})  # type: ignore[arg-type]


def test_a_trial_refuses_a_meta_that_is_not_a_trial_meta(trial: Trial) -> None:
    with pytest.raises(TypeError, match=r"Trial\.meta must be a TrialMeta, got dict"):
        dataclasses.replace(trial, meta={"complete": True})


def test_divergence_marks_a_new_meta_and_keeps_the_old() -> None:
    setup = build_trial(TrialConfig(duration_s=0.02))
    before = setup.meta
    error = setup.diverged(3)
    assert before.complete and before.error is None  # the meta handed out before is unchanged
    assert (
        not setup.meta.complete and setup.meta.error is not None and setup.meta.error.startswith("diverged at step 3")
    )
    assert error.trial.meta == setup.meta and not error.trial.complete
    assert dataclasses.replace(setup.meta, complete=True, error=None) == before
