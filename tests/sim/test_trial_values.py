"""Values are checked where a log enters: ``load_trial`` refuses a log whose time, values, widths or sizes no trial
writes, naming the file, the array and the sample, before inflating what no log holds; and it reads every log a
trial does write, complete, interrupted or diverged."""

from __future__ import annotations

import dataclasses
import tracemalloc
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

import spacebot
from spacebot.errors import TrialFileError
from spacebot.sim import trial as trial_module
from spacebot.sim.config import TrialConfig, with_overrides
from spacebot.sim.setup import MAX_LOG_VALUES, default_config
from spacebot.sim.trial import (
    ARRAY_FIELDS,
    MAX_ARRAY_BYTES,
    MAX_LOG_BYTES,
    MAX_TEXT_BYTES,
    ROOT_NORM_TOLERANCE,
    TIME_TOLERANCE,
    Trial,
    TrialDiverged,
    TrialInterrupted,
    load_trial,
    read_trial_meta,
)

SHORT = with_overrides(default_config(), {"duration_s": 0.1})
"""51 samples of the paper's experiment as it ran (the beam plant of 4 joints, lab sensors)."""
DIVERGING = {
    "controller.kind": "suppression", "controller.D_c": 1e5, "controller.max_command_radps": 1e12,
    "initial_appendage_rad": 0.05, "servo.model": "ideal", "duration_s": 2.0,
}  # fmt: skip
"""A trial that diverges within its first 0.1 s (an absurd suppression gain, no rate limit, the ideal servo)."""
RERUN = "rerun the trial that wrote it"


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("values")


@pytest.fixture(scope="module")
def complete() -> Trial:
    return spacebot.run_trial(SHORT)


@pytest.fixture(scope="module")
def interrupted() -> Trial:
    def ctrl_c(t: float, q: np.ndarray) -> None:
        if t >= 0.1:
            raise KeyboardInterrupt

    with pytest.raises(TrialInterrupted) as info:
        spacebot.run_trial(with_overrides(SHORT, {"duration_s": 2.0}), observer=ctrl_c)
    return info.value.trial


@pytest.fixture(scope="module")
def diverged() -> Trial:
    with pytest.raises(TrialDiverged) as info:
        spacebot.run_trial(with_overrides(TrialConfig(), DIVERGING))
    return info.value.trial


@pytest.fixture(scope="module")
def panda() -> Trial:
    return spacebot.run_trial(with_overrides(TrialConfig(), {"robot": "orbit-panda", "duration_s": 0.1}))


@pytest.fixture(scope="module")
def planar() -> Trial:
    return spacebot.run_trial(with_overrides(SHORT, {"root": "planar"}))


@pytest.fixture(scope="module")
def observer_1ms() -> Trial:
    """The one-joint plant, the modal observer and a 1 ms control period."""
    overrides = {"plant.appendage": "virtual-joint", "estimator.kind": "observer", "control_period_s": 0.001}
    return spacebot.run_trial(with_overrides(SHORT, overrides))


def _save(trial: Trial, path: Path, meta: Any = None, **arrays: Any) -> Path:
    """``trial`` written as a log with some arrays (and its meta's fields) replaced."""
    changed = dataclasses.replace(trial, **arrays)
    if meta is not None:
        changed = dataclasses.replace(changed, meta=dataclasses.replace(trial.meta, **meta))
    return changed.save(path)


def _config(trial: Trial) -> TrialConfig:
    config = trial.meta.config
    assert config is not None
    return config


def _refused(path: Path, *words: str) -> str:
    """The message of the TrialFileError ``load_trial(path)`` raises: it names the file, the words and what to do."""
    with pytest.raises(TrialFileError) as info:
        load_trial(path)
    message = str(info.value)
    assert str(path) in message and RERUN in message, message
    for word in words:
        assert word in message, message
    return message


def _set(trial: Trial, name: str, index: Any, value: Any) -> np.ndarray:
    """A copy of the array ``name`` of ``trial`` with ``value`` at ``index``."""
    a = np.array(getattr(trial, name), dtype=float)
    a[index] = value
    return a


# --- real logs load ---------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["complete", "interrupted", "diverged", "planar", "panda", "observer_1ms"])
def test_real_logs_load(kind: str, request: pytest.FixtureRequest, folder: Path) -> None:
    trial: Trial = request.getfixturevalue(kind)
    loaded = load_trial(trial.save(folder / f"{kind}.npz"))
    for name in ARRAY_FIELDS:
        assert np.array_equal(getattr(loaded, name), getattr(trial, name), equal_nan=True), name
    assert loaded.meta == trial.meta and loaded.complete == (kind not in ("interrupted", "diverged"))
    if kind == "diverged":  # the state it stopped on: the torque of its last period was never computed
        assert not np.isfinite(loaded.tau_m[-1]).all() and np.isfinite(loaded.q).all()


# --- time -------------------------------------------------------------------------------------------


def test_nan_in_t_is_refused(complete: Trial, folder: Path) -> None:
    path = _save(complete, folder / "t.npz", t=_set(complete, "t", 7, np.nan))
    _refused(path, "time t is nan at sample 7")


def test_an_end_time_of_1e12_s_is_refused(complete: Trial, folder: Path) -> None:
    path = _save(complete, folder / "t.npz", t=_set(complete, "t", -1, 1e12))
    _refused(path, "1e+12 s at sample 50", "not 50 × 0.002 s = 0.1 s")


def test_time_that_goes_back_is_refused(complete: Trial, folder: Path) -> None:
    path = _save(complete, folder / "t.npz", t=_set(complete, "t", [10, 11], complete.t[[11, 10]]))
    _refused(path, "does not increase at sample 11", "t[10] = 0.022 s, t[11] = 0.02 s")


def test_a_step_other_than_the_control_period_is_refused(complete: Trial, folder: Path) -> None:
    path = _save(complete, folder / "t.npz", t=complete.t * 1.5)
    _refused(path, "0.003 s at sample 1", "control_period_s of its config")


def test_time_that_does_not_start_at_zero_is_refused(complete: Trial, folder: Path) -> None:
    _refused(_save(complete, folder / "t.npz", t=complete.t + 0.5), "starts at 0.5 s, not 0")


def test_time_is_held_to_its_tolerance(complete: Trial, folder: Path) -> None:
    dt = _config(complete).control_period_s
    jitter = np.where(np.arange(len(complete)) % 2, 1.0, -1.0) * dt
    jitter[0] = 0.0
    assert load_trial(_save(complete, folder / "t.npz", t=complete.t + 0.5 * TIME_TOLERANCE * jitter))
    _refused(_save(complete, folder / "t.npz", t=complete.t + 2 * TIME_TOLERANCE * jitter), "at sample 1")


def test_a_complete_log_holds_every_sample_of_its_config(complete: Trial, folder: Path) -> None:
    short = {name: getattr(complete, name)[:-1] for name in ARRAY_FIELDS}
    _refused(_save(complete, folder / "short.npz", **short), "50 samples but is marked complete", "has 51")
    loaded = load_trial(
        _save(complete, folder / "short.npz", meta={"complete": False, "error": "interrupted"}, **short)
    )
    assert len(loaded) == 50 and not loaded.complete


def test_an_incomplete_log_holds_no_more_samples_than_its_config(interrupted: Trial, folder: Path) -> None:
    meta = {"config": dataclasses.replace(_config(interrupted), duration_s=0.05)}
    _refused(_save(interrupted, folder / "long.npz", meta=meta), f"{len(interrupted)} samples, more than", "(26:")


def _without_config(trial: Trial, n: int, dt: float) -> dict[str, Any]:
    """The arrays of a log of ``n`` samples ``dt`` apart, each holding ``trial``'s first sample throughout."""
    arrays: dict[str, Any] = {name: np.repeat(getattr(trial, name)[:1], n, axis=0) for name in ARRAY_FIELDS}
    arrays["t"] = np.arange(n) * dt
    return arrays


def test_a_log_without_config_is_held_to_uniform_steps_of_a_control_period(complete: Trial, folder: Path) -> None:
    meta = {"config": None}
    loaded = load_trial(_save(complete, folder / "bare.npz", meta=meta, **_without_config(complete, 20, 0.01)))
    assert loaded.meta.config is None and loaded.control_period_s == 0.01
    _refused(
        _save(complete, folder / "bare.npz", meta=meta, **_without_config(complete, 2, 1e12)), "not a control period"
    )
    uneven = _without_config(complete, 20, 0.01)
    uneven["t"][5:] += 0.003
    _refused(_save(complete, folder / "bare.npz", meta=meta, **uneven), "at sample 5", "its first step")
    longest = _without_config(complete, 36_100, 0.1)  # 3610 s: longer than any trial
    _refused(_save(complete, folder / "bare.npz", meta=meta, **longest), "ends at 3609.9 s, longer than a trial can be")


# --- values -----------------------------------------------------------------------------------------


def test_nan_in_q_of_a_complete_log_is_refused(complete: Trial, folder: Path) -> None:
    path = _save(complete, folder / "q.npz", q=_set(complete, "q", (20, 8), np.nan))
    _refused(path, "array 'q' holds nan at sample 20 (t = 0.04 s), column 8", "a complete log holds finite values only")


@pytest.mark.parametrize("name", [n for n in ARRAY_FIELDS if n != "t"])
def test_inf_in_any_array_of_a_complete_log_is_refused(name: str, complete: Trial, folder: Path) -> None:
    bad = _set(complete, name, (-1, -1), -np.inf)
    _refused(_save(complete, folder / "inf.npz", **{name: bad}), f"array {name!r} holds -inf at sample 50")


def test_an_incomplete_log_may_end_on_non_finite_values(interrupted: Trial, folder: Path) -> None:
    ended = {name: _set(interrupted, name, -1, np.nan) for name in ARRAY_FIELDS if name != "t"}
    ended["tau_m"][-2] = np.inf  # the torque over the period that led to the last sample
    loaded = load_trial(_save(interrupted, folder / "end.npz", **ended))
    assert np.isnan(loaded.q[-1]).all() and np.isinf(loaded.tau_m[-2]).all() and np.isfinite(loaded.q[:-1]).all()
    ended["q"][-2, 0] = np.nan
    _refused(_save(interrupted, folder / "end.npz", **ended), f"'q' holds nan at sample {len(interrupted) - 2}")
    ended["q"][-2, 0] = 0.0
    ended["phi_f"][-2, 0] = np.nan  # only tau_m may hold one in the sample before the last
    _refused(_save(interrupted, folder / "end.npz", **ended), "'phi_f' holds nan", "only in its last sample")


def test_a_tip_deflection_column_nan_throughout_loads(panda: Trial, folder: Path) -> None:
    """An appendage joint whose tip frame the robot's description does not give logs NaN in every sample."""
    no_tip = _set(panda, "tip_deflection", (slice(None), 1), np.nan)
    loaded = load_trial(_save(panda, folder / "tip.npz", tip_deflection=no_tip))
    assert np.isnan(loaded.tip_deflection[:, 1]).all() and np.isfinite(loaded.tip_deflection[:, 0]).all()
    part = _set(panda, "tip_deflection", (slice(1, None), 1), np.nan)
    _refused(_save(panda, folder / "tip.npz", tip_deflection=part), "'tip_deflection' holds nan at sample 1")


def test_the_base_quaternion_has_unit_norm(complete: Trial, folder: Path) -> None:
    near = _set(complete, "q", (5, slice(3, 7)), complete.q[5, 3:7] * (1 + 0.5 * ROOT_NORM_TOLERANCE))
    assert load_trial(_save(complete, folder / "quat.npz", q=near))
    off = _set(complete, "q", (5, slice(3, 7)), complete.q[5, 3:7] * 1.01)
    _refused(_save(complete, folder / "quat.npz", q=off), "quaternion q[3:7]) has norm 1.01 at sample 5")


def test_the_planar_base_heading_has_unit_norm(planar: Trial, folder: Path) -> None:
    off = _set(planar, "q", (9, slice(2, 4)), planar.q[9, 2:4] * 2)
    _refused(_save(planar, folder / "planar.npz", q=off), "planar root's (cos θ, sin θ) q[2:4]) has norm 2 at sample 9")


# --- widths -----------------------------------------------------------------------------------------


def _columns(a: np.ndarray, width: int) -> np.ndarray:
    """``a`` with ``width`` columns: its own, cut or repeated."""
    return np.tile(a, (1, width))[:, :width]


@pytest.mark.parametrize(
    ("name", "width", "words"),
    [
        ("phi_m", 4, "not 3 (one per arm joint its meta lists)"),
        ("tau_m", 2, "not 3 (one per arm joint its meta lists)"),
        ("phi_f_est", 3, "not 4 (one per appendage joint its meta lists)"),
        ("tau_ft", 2, "not 1 (one per joint its meta lists as measured)"),
        ("tip_deflection", 2, "not 1 or 4"),
        ("x_e", 4, "not 3 (x, y, z)"),
        ("base_attitude", 2, "not 3 (roll, pitch, yaw)"),
        ("momentum", 3, "not 6 (linear and angular)"),
        ("q", 13, "not 14 to 56 (a free-flyer root and 7 more joints"),
        ("v", 58, "not 13 to 48"),
    ],
)
def test_widths_that_do_not_fit_the_meta_are_refused(
    name: str, width: int, words: str, complete: Trial, folder: Path
) -> None:
    path = _save(complete, folder / "width.npz", **{name: _columns(getattr(complete, name), width)})
    _refused(path, f"array {name!r} has {width} columns, {words}", "do not fit its meta")


def test_widths_the_meta_allows_load(complete: Trial, folder: Path) -> None:
    """One tip deflection per appendage joint (the first versions' layout), and a q with a joint of two coordinates
    (a URDF 'continuous' joint's cos and sin)."""
    wider = {"tip_deflection": _columns(complete.tip_deflection, 4), "q": _columns(complete.q, 15)}
    loaded = load_trial(_save(complete, folder / "width.npz", **wider))
    assert loaded.tip_deflection.shape == (51, 4) and loaded.q.shape == (51, 15)


def test_panels_give_the_tip_deflection_width(panda: Trial, folder: Path) -> None:
    path = _save(panda, folder / "panels.npz", tip_deflection=_columns(panda.tip_deflection, 3))
    _refused(path, "'tip_deflection' has 3 columns, not 2 (one per panel its meta lists)")


def test_an_older_meta_without_joint_lists_checks_no_joint_widths(complete: Trial, folder: Path) -> None:
    older = {"arm_joints": (), "appendage_joints": (), "measured_appendage_joints": (), "panels": ()}
    odd = {name: _columns(getattr(complete, name), 5) for name in ("phi_m", "phi_f", "tau_ft", "tip_deflection")}
    loaded = load_trial(_save(complete, folder / "older.npz", meta=older, **odd))
    assert loaded.phi_m.shape == loaded.tau_ft.shape == (51, 5)


def test_a_meta_joint_the_log_does_not_have_is_refused(complete: Trial, folder: Path) -> None:
    path = _save(complete, folder / "names.npz", meta={"arm_joints": ("arm_joint1", "arm_joint2", "wrist")})
    _refused(path, "lists the arm joint 'wrist', which is not one of its joints (root_joint, ")


# --- sizes, from the zip header before anything is inflated ----------------------------------------


def test_the_caps_hold_every_log_a_trial_may_write(panda: Trial) -> None:
    """The caps follow the simulator's own limit on a log; the longest trial at the default period fits them."""
    assert trial_module._LOG_VALUES == MAX_LOG_VALUES
    assert 8 * MAX_LOG_VALUES < MAX_ARRAY_BYTES < 8 * MAX_LOG_VALUES + (1 << 20)
    assert MAX_LOG_BYTES >= 2 * 8 * MAX_LOG_VALUES + 2 * MAX_TEXT_BYTES
    rows = TrialConfig(duration_s=3600.0).n_steps + 1
    widest = max(getattr(panda, name).shape[-1] if getattr(panda, name).ndim > 1 else 1 for name in ARRAY_FIELDS)
    assert rows * widest * 8 < MAX_ARRAY_BYTES
    assert len(panda.meta.urdf) * 4 < MAX_TEXT_BYTES / 10


def _declared(src: Path, dst: Path, sizes: dict[str, int]) -> Path:
    """A copy of the log ``src`` whose zip entries say the members in ``sizes`` inflate to that many bytes."""
    with zipfile.ZipFile(src) as a, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as b:
        for info in a.infolist():
            b.writestr(info.filename, a.read(info))
        for info in b.filelist:
            info.file_size = sizes.get(info.filename.removesuffix(".npy"), info.file_size)
    return dst


@pytest.fixture
def opened(monkeypatch: pytest.MonkeyPatch) -> Iterator[dict[str, int]]:
    """The bytes read from each member opened (clear it before the load under test: writing a log opens them too)."""
    counts: dict[str, int] = {}
    original = zipfile.ZipFile.open

    def counting_open(self: zipfile.ZipFile, name: Any, *args: Any, **kwargs: Any) -> Any:
        f = original(self, name, *args, **kwargs)
        member = name if isinstance(name, str) else name.filename
        counts.setdefault(member, 0)
        read = f.read

        def counted(n: int = -1) -> bytes:
            data = read(n)
            counts[member] += len(data)
            return data

        f.read = counted  # type: ignore[method-assign]
        return f

    monkeypatch.setattr(zipfile.ZipFile, "open", counting_open)
    yield counts


def test_a_member_larger_than_the_cap_is_refused_unread(complete: Trial, folder: Path, opened: dict[str, int]) -> None:
    path = _declared(complete.save(folder / "ok.npz"), folder / "huge.npz", {"q": MAX_ARRAY_BYTES + 1})
    opened.clear()
    _refused(path, "array 'q' would inflate to 4.0 GB, more than a trial log holds (4.0 GB at most)")
    assert opened == {}  # refused from the zip entries alone


def test_members_larger_together_than_the_cap_are_refused_unread(
    complete: Trial, folder: Path, opened: dict[str, int]
) -> None:
    sizes = dict.fromkeys(("q", "v", "phi_f"), MAX_ARRAY_BYTES - 1)
    path = _declared(complete.save(folder / "ok.npz"), folder / "huge.npz", sizes)
    opened.clear()
    _refused(path, "would inflate to 12.0 GB together", f"({MAX_LOG_BYTES / 1e9:,.1f} GB at most)")
    assert opened == {}


def test_a_meta_larger_than_the_text_cap_is_refused_unread(
    complete: Trial, folder: Path, opened: dict[str, int]
) -> None:
    path = _declared(complete.save(folder / "ok.npz"), folder / "huge.npz", {"meta": MAX_TEXT_BYTES + 1})
    opened.clear()
    _refused(path, "its 'meta' would inflate to")
    with pytest.raises(TrialFileError, match="its 'meta' would inflate to"):
        read_trial_meta(path)
    assert opened == {}


def test_a_zip_entry_larger_than_its_array_header_is_refused_after_the_header(
    complete: Trial, folder: Path, opened: dict[str, int]
) -> None:
    path = _declared(complete.save(folder / "ok.npz"), folder / "lie.npz", {"q": 300_000_000})
    opened.clear()
    _refused(path, "array 'q' is corrupt", "its header says (51, 14) of float64")
    assert opened["q.npy"] < 1024  # its .npy header only


def _bomb(src: Path, dst: Path, name: str, shape: tuple[int, ...]) -> Path:
    """A copy of the log ``src`` whose ``name`` is a valid array of ``shape`` zeros, compressed as it streams."""
    header = np.lib.format.header_data_from_array_1_0(np.zeros((1, 1)))
    header["shape"] = shape
    chunk = bytes(1 << 20)
    with zipfile.ZipFile(src) as a, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as b:
        for info in a.infolist():
            if info.filename != f"{name}.npy":
                b.writestr(info.filename, a.read(info))
                continue
            with b.open(info.filename, "w", force_zip64=True) as f:
                np.lib.format.write_array_header_1_0(f, header)
                left = int(np.prod(shape)) * 8
                while left > 0:
                    f.write(chunk[: min(left, len(chunk))])
                    left -= len(chunk)
    return dst


def test_a_zip_bomb_is_refused_before_it_inflates(complete: Trial, folder: Path, opened: dict[str, int]) -> None:
    """200 MB of zeros in 1 MB: an array wider than its robot's joints allow, refused from its .npy header."""
    path = _bomb(complete.save(folder / "ok.npz"), folder / "bomb.npz", "q", (51, 500_000))
    assert path.stat().st_size < 2_000_000
    opened.clear()
    tracemalloc.start()
    try:
        _refused(path, "array 'q' has 500000 columns, not 14 to 56")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 5_000_000 and opened["q.npy"] < 1024


def test_a_time_bomb_is_refused_by_its_config(complete: Trial, folder: Path, opened: dict[str, int]) -> None:
    """A t of 12.5 M samples where its config's trial has 51: refused from its .npy header."""
    path = _bomb(complete.save(folder / "ok.npz"), folder / "bomb.npz", "t", (12_500_000,))
    opened.clear()
    _refused(path, "it holds 12,500,000 samples but is marked complete and its config's trial has 51")
    assert opened["t.npy"] < 1024


# --- any damage: a TrialFileError, or a trial that keeps the rules -----------------------------------


def _rows_allowed_non_finite(trial: Trial, name: str) -> set[int]:
    """The samples where the documented rules allow a non-finite value of ``name`` (the plain reading of them)."""
    n = len(trial)
    if name == "t" or trial.meta.complete:
        return set()
    return {n - 1, n - 2} if name == "tau_m" else {n - 1}


def _keeps_the_rules(trial: Trial) -> None:
    n, dt = len(trial), _config(trial).control_period_s
    assert np.all(np.abs(trial.t - np.arange(n) * dt) <= TIME_TOLERANCE * dt)
    for name in ARRAY_FIELDS:
        a = getattr(trial, name).reshape(n, -1)
        rows = {int(k) for k in np.nonzero(~np.isfinite(a).all(axis=1))[0]}
        assert rows <= _rows_allowed_non_finite(trial, name), (name, rows)
    checked = trial.q[: n if trial.complete else n - 1, 3:7]
    assert np.all(np.abs(np.linalg.norm(checked, axis=1) - 1.0) <= ROOT_NORM_TOLERANCE)


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_non_finite_values_anywhere_are_refused_unless_the_rules_allow_them(
    data: st.DataObject, complete: Trial, interrupted: Trial, folder: Path
) -> None:
    base = complete if data.draw(st.booleans(), label="complete") else interrupted
    n = len(base)
    arrays: dict[str, Any] = {name: np.array(getattr(base, name), dtype=float) for name in ARRAY_FIELDS}
    offending = []
    for _ in range(data.draw(st.integers(1, 4), label="values")):
        name = data.draw(st.sampled_from(ARRAY_FIELDS), label="array")
        allowed = _rows_allowed_non_finite(base, name)
        anywhere = st.integers(0, n - 1)
        k = data.draw(st.one_of(st.sampled_from(sorted(allowed)), anywhere) if allowed else anywhere, label="sample")
        a = arrays[name]
        c = data.draw(st.integers(0, a.shape[1] - 1), label="column") if a.ndim == 2 else None
        a[k if c is None else (k, c)] = data.draw(st.sampled_from([np.nan, np.inf, -np.inf]), label="value")
        if k not in allowed:
            offending.append((ARRAY_FIELDS.index(name), k, c or 0, name))
    path = dataclasses.replace(base, **arrays).save(folder / "any.npz")
    event("loads" if not offending else "refused")
    if not offending:
        _keeps_the_rules(load_trial(path))
        return
    _, k, _, name = min(offending)
    message = _refused(path)
    assert (f"time t is {arrays['t'][k]} at sample {k}" if name == "t" else f"array {name!r} holds") in message
    assert f"at sample {k}" in message, message


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_any_time_value_loads_only_on_its_control_instant(data: st.DataObject, complete: Trial, folder: Path) -> None:
    n, dt = len(complete), _config(complete).control_period_s
    k = data.draw(st.integers(1, n - 1), label="sample")
    near = st.floats(-3 * TIME_TOLERANCE, 3 * TIME_TOLERANCE).map(lambda e: (k + e) * dt)
    value = data.draw(st.one_of(st.floats(allow_nan=True, allow_infinity=True), near), label="t_k")
    t = complete.t.copy()
    t[k] = value
    path = _save(complete, folder / "time.npz", t=t)
    following = t[k + 1] if k + 1 < n else np.inf
    event("loads" if abs(value - k * dt) <= TIME_TOLERANCE * dt else "refused")
    if abs(value - k * dt) <= TIME_TOLERANCE * dt:
        _keeps_the_rules(load_trial(path))
    elif not np.isfinite(value):
        _refused(path, f"time t is {value} at sample {k}, not a finite number")
    elif value <= t[k - 1]:
        _refused(path, f"does not increase at sample {k} ")
    elif value >= following:
        _refused(path, f"does not increase at sample {k + 1} ")
    else:
        _refused(path, f"at sample {k}, not {k} × {dt:g} s")
