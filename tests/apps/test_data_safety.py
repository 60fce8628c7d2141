"""Bad files and outputs give one clear error, and nothing computed is lost.

Output folders are checked before any simulation; junk trial logs give a TrialFileError naming the
file; undefined metrics are null / n/a with a warning, and the claims that read them are n/a; a
failed rerun keeps the complete log it would replace; a closed pipe ends a command quietly.
"""

from __future__ import annotations

import io
import json
import math
import os
import subprocess
import sys
import zipfile
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import spacebot
from spacebot.analysis.metrics import (
    TrialMetrics,
    comparison_table,
    paper_claims,
    trial_metrics,
    undefined_metric_reasons,
)
from spacebot.apps.cli import check_output_folder, main, partial_log_path, viewer_host_warning
from spacebot.errors import OutputPathError, SpacebotError, TrialFileError
from spacebot.sim.config import TrialConfig
from spacebot.sim.trial import ARRAY_FIELDS, Trial, load_trial, meta_json, read_trial_meta
from tests.conftest import forbid_simulation, one_error_line

SHORT = ["--duration", "0.2", "--quiet"]
"""A trial long enough to log a few samples, short enough for many CLI runs."""
DIVERGING = [
    "--controller", "suppression", "--duration", "2", "--quiet",
    "--set", "controller.D_c=1e5", "--set", "controller.max_command_radps=1e12",
    "--set", "initial_appendage_rad=0.05", "--set", "servo.model=ideal",
]  # fmt: skip
"""A trial that diverges within its first second (an absurd suppression gain, no rate limit, the ideal servo
without the motor's limits)."""
RUNNING_AS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


@pytest.fixture(scope="module")
def trial() -> Trial:
    return spacebot.run_trial(TrialConfig(duration_s=0.1))


@pytest.fixture(scope="module")
def log_bytes(trial: Trial, tmp_path_factory: pytest.TempPathFactory) -> bytes:
    return trial.save(tmp_path_factory.mktemp("log") / "t.npz").read_bytes()


# --- item 1: output locations are checked before any simulation -------------------------------------


@pytest.mark.parametrize("command", ["trial", "compare"])
def test_out_that_is_a_file_is_refused_before_simulating(
    command: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    forbid_simulation(monkeypatch)
    out = tmp_path / "results"
    out.write_text("not a folder\n")
    assert main([command, *SHORT, "--out", str(out)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert str(out) in line and "existing file, not a folder" in line
    assert out.read_text() == "not a folder\n"


def test_out_under_a_file_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    forbid_simulation(monkeypatch)
    (tmp_path / "file").write_text("x")
    out = tmp_path / "file" / "sub"
    assert main(["trial", *SHORT, "--out", str(out)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert str(out) in line and "cannot create the folder" in line


def test_output_file_name_taken_by_a_folder_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    forbid_simulation(monkeypatch)
    (tmp_path / "metrics.json").mkdir()
    assert main(["compare", *SHORT, "--out", str(tmp_path)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert str(tmp_path / "metrics.json") in line and "is a folder" in line


@pytest.fixture
def read_only_folder(tmp_path: Path) -> Iterator[Path]:
    """A folder nobody can write in: a chmod 555 folder, or for root (whom chmod does not stop) sysfs's root."""
    if RUNNING_AS_ROOT:
        if not Path("/sys").is_dir():
            pytest.skip("running as root without sysfs: no folder that root cannot write in")
        yield Path("/sys")
        return
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o555)
    yield out
    out.chmod(0o755)
    assert list(out.iterdir()) == []  # not even the probe file is left


@pytest.mark.parametrize("command", ["trial", "compare"])
def test_read_only_out_is_refused_before_simulating(
    command: str, read_only_folder: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    forbid_simulation(monkeypatch)
    assert main([command, *SHORT, "--out", str(read_only_folder)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert str(read_only_folder) in line and "cannot write in this folder" in line


def test_the_probe_file_decides_not_only_the_permission_bits(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A folder whose mode bits allow writing (as they always do for root) but where creating a file
    fails, as on a read-only mount or a full disk, is refused too."""

    def no_file(*args: Any, **kwargs: Any) -> Any:
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr("tempfile.NamedTemporaryFile", no_file)
    with pytest.raises(OutputPathError, match="cannot write in this folder \\(Read-only file system\\)"):
        check_output_folder(tmp_path, ["rigid.npz"])


def test_a_missing_out_folder_is_created_and_left_clean(tmp_path: Path) -> None:
    out = check_output_folder(tmp_path / "a" / "b", ["rigid.npz"])
    assert out.is_dir() and list(out.iterdir()) == []


# --- item 2: junk logs give a TrialFileError naming the file --------------------------------------


def _member_data_offset(data: bytes, member: str) -> tuple[int, int]:
    """(offset, size) of a member's compressed bytes inside the zip ``data``."""
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        info = archive.getinfo(member)
    name_length = int.from_bytes(data[info.header_offset + 26 : info.header_offset + 28], "little")
    extra_length = int.from_bytes(data[info.header_offset + 28 : info.header_offset + 30], "little")
    return info.header_offset + 30 + name_length + extra_length, info.compress_size


def _savez(path: Path, trial: Trial, **replaced: Any) -> Path:
    """An .npz laid out like a trial log, with some members replaced (e.g. a meta that is not a dict)."""
    arrays: dict[str, Any] = {name: getattr(trial, name) for name in ARRAY_FIELDS}
    arrays.update(joint_names=np.array(trial.joint_names), meta=np.array(meta_json(trial.meta)))
    arrays.update(replaced)
    np.savez_compressed(path, **arrays)
    return path


def _junk(kind: str, path: Path, trial: Trial, good: bytes) -> str:
    """Write junk of ``kind`` to ``path``; returns the words the error must contain."""
    if kind == "truncated":
        path.write_bytes(good[: len(good) // 2])
        return "truncated or corrupt"
    if kind == "empty":
        path.write_bytes(b"")
        return "empty"
    if kind == "npy":
        np.save(path.with_suffix(".npy"), trial.q)
        path.with_suffix(".npy").rename(path)
        return "single NumPy array (.npy)"
    if kind == "corrupt member":
        offset, size = _member_data_offset(good, "q.npy")
        data = bytearray(good)
        for i in range(offset + size // 3, offset + size // 3 + 8):
            data[i] ^= 0xFF
        path.write_bytes(bytes(data))
        return "array 'q' is corrupt"
    if kind == "meta not a dict":
        _savez(path, trial, meta=np.array(json.dumps([1, 2, 3])))
        return "meta is JSON list, not an object"
    if kind == "meta not JSON":
        _savez(path, trial, meta=np.array("{config: none"))
        return "meta is not valid JSON"
    if kind == "zero samples":
        _savez(path, trial, **{name: getattr(trial, name)[:0] for name in ARRAY_FIELDS})
        return "zero samples"
    if kind == "text":
        path.write_text("t,q\n0.0,1.0\n")
        return "text file"
    if kind == "missing arrays":
        np.savez(path, t=trial.t)
        return "missing q, v"
    if kind == "ragged":
        _savez(path, trial, q=trial.q[:-1])
        return "'q' has shape"
    raise AssertionError(kind)


JUNK = ["truncated", "empty", "npy", "corrupt member", "meta not a dict", "meta not JSON", "zero samples", "text",
        "missing arrays", "ragged"]  # fmt: skip


@pytest.mark.parametrize("kind", JUNK)
def test_junk_log_gives_a_trial_file_error(kind: str, tmp_path: Path, trial: Trial, log_bytes: bytes) -> None:
    path = tmp_path / "junk.npz"
    words = _junk(kind, path, trial, log_bytes)
    with pytest.raises(TrialFileError) as info:
        spacebot.load_trial(path)
    assert str(path) in str(info.value) and words in str(info.value), str(info.value)
    assert isinstance(info.value, SpacebotError)


@pytest.mark.parametrize("kind", ["truncated", "npy", "text", "zero samples"])
def test_view_reports_a_junk_log_in_one_line(
    kind: str, tmp_path: Path, trial: Trial, log_bytes: bytes, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "junk.npz"
    words = _junk(kind, path, trial, log_bytes)
    assert main(["view", str(path), "--html", str(tmp_path / "x.html")]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert str(path) in line and words in line
    assert not (tmp_path / "x.html").exists()


def test_a_saved_log_reads_back_exactly(tmp_path: Path, trial: Trial) -> None:
    again = load_trial(trial.save(tmp_path / "t.npz"))
    for name in ARRAY_FIELDS:
        a, b = getattr(trial, name), getattr(again, name)
        assert a.dtype == b.dtype and a.shape == b.shape
        assert np.array_equal(a, b, equal_nan=True), name
    assert again.joint_names == trial.joint_names and again.meta == trial.meta
    assert read_trial_meta(tmp_path / "t.npz") == trial.meta


def test_meta_is_strict_json(tmp_path: Path, trial: Trial) -> None:
    """A non-finite float in meta (JSON cannot hold it) is written as null, not as a bare NaN."""
    odd = replace(trial, meta=replace(trial.meta, mode_frequency_hz=math.nan, appendage_damping=(1.0, math.inf)))
    path = odd.save(tmp_path / "t.npz")
    with zipfile.ZipFile(path) as archive:
        text = str(np.load(io.BytesIO(archive.read("meta.npy"))))

    def refuse(constant: str) -> float:
        raise AssertionError(f"{constant} in meta")

    meta = json.loads(text, parse_constant=refuse)
    assert meta["mode_frequency_hz"] is None and meta["appendage_damping"] == [1.0, None]
    assert meta["config"]["servo"]["rate_limit_radps"] == "inf"  # the config's "no limit", read back as inf
    back = read_trial_meta(path)
    assert back.mode_frequency_hz is None and back.appendage_damping[0] == 1.0 and math.isnan(back.appendage_damping[1])
    assert back.config == trial.meta.config and math.isinf(back.config.servo.rate_limit_radps)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_corrupted_log_bytes_give_a_trial_or_a_trial_file_error(
    data: st.DataObject, log_bytes: bytes, tmp_path: Path
) -> None:
    """Truncation and byte flips anywhere (headers, compressed members, the central directory)."""
    blob = bytearray(log_bytes)
    if data.draw(st.booleans(), label="truncate"):
        blob = blob[: data.draw(st.integers(0, len(blob) - 1), label="length")]
    flips = data.draw(st.lists(st.tuples(st.integers(0, 1 << 30), st.integers(1, 255)), max_size=6), label="flips")
    for position, mask in flips:
        if blob:
            blob[position % len(blob)] ^= mask
    path = tmp_path / "corrupt.npz"
    path.write_bytes(bytes(blob))
    try:
        result = load_trial(path)
    except TrialFileError as exc:
        assert str(path) in str(exc)
        return
    assert isinstance(result, Trial) and len(result) >= 1
    assert all(getattr(result, name).shape[0] == len(result) for name in ARRAY_FIELDS)


# --- item 5: undefined metrics are null / n/a, with a warning; their claims are n/a -----------------


@pytest.mark.slow
def test_compare_shorter_than_t_f(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The paper's t_f is 3 s: a 1 s trial has no 'after t_f' samples."""
    assert main(["compare", "--duration", "1", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()

    def refuse(constant: str) -> float:
        raise AssertionError(f"{constant} in metrics.json")

    doc = json.loads((tmp_path / "metrics.json").read_text(), parse_constant=refuse)
    after = ("velocity_rms_error_after_mps", "position_oscillation_after_m", "goal_max_distance_after_m",
             "arm_rate_rms_after_radps")  # fmt: skip
    for kind in ("rigid", "simultaneous"):
        assert all(doc[kind][name] is None for name in after), doc[kind]
        assert isinstance(doc[kind]["velocity_rms_error_during_mps"], float)
    claims = doc["claims"]
    # a trial that ends before t_f leaves every claim about the motion n/a, those on figures it has too
    assert all(claims[claim] is None for claim in claims), claims
    row = next(line for line in captured.out.splitlines() if line.startswith("velocity_rms_error_after"))
    assert row.split()[-3:] == ["n/a", "n/a", "n/a"]
    assert "[n/a] arm_keeps_moving_after_t_f" in captured.out
    assert "before t_f = 3 s" in captured.err and "spacebot: warning:" in captured.err
    assert "claims cannot be evaluated" in captured.err


def _metrics_of(values: dict[str, float]) -> TrialMetrics:
    base = dict.fromkeys(TrialMetrics.__dataclass_fields__, 1.0)
    return TrialMetrics(**{**base, **values})


def test_a_claim_on_an_undefined_metric_is_neither_held_nor_failed() -> None:
    rigid = _metrics_of({"residual_tip_rms_m": 0.01, "velocity_rms_error_during_mps": 0.002})
    simultaneous = _metrics_of({"residual_tip_rms_m": math.nan, "velocity_rms_error_during_mps": 0.003})
    claims = paper_claims(rigid, simultaneous)
    assert claims["tip_vibration_halved"] is None
    assert claims["velocity_error_during_smaller"] is False  # defined and failed stays failed
    # a metric only (i)'s claims read does not touch a claim about (ii) alone
    rigid_nan = _metrics_of({"arm_rate_rms_after_radps": math.nan})
    still = _metrics_of({"arm_rate_rms_after_radps": 0.0})  # the rest trial
    assert paper_claims(rigid_nan, _metrics_of({"arm_rate_rms_after_radps": 0.01}), still)["arm_keeps_moving_after_t_f"]
    table = comparison_table(rigid, simultaneous)
    row = next(line for line in table.splitlines() if line.startswith("residual_tip_rms"))
    assert row.split()[-3:] == ["10", "n/a", "n/a"]
    assert simultaneous.as_json_dict()["residual_tip_rms_m"] is None
    json.dumps(simultaneous.as_json_dict(), allow_nan=False)


def test_undefined_metrics_say_why(trial: Trial) -> None:
    """A 0.1 s trial: after-t_f metrics (t_f = 3 s), the base attitude (one 0.8 Hz period) and the
    estimator's lag (0.1 s start-up, then a single sample) are undefined, each for its own reason."""
    metrics = trial_metrics(trial)
    reasons = undefined_metric_reasons(trial, metrics)
    assert set(reasons) == set(metrics.undefined())
    assert "before t_f = 3 s" in reasons["velocity_rms_error_after_mps"]
    assert "shorter than one appendage period" in reasons["base_attitude_oscillation_rad"]
    assert "1 sample(s) after the estimator's 0.1 s start-up" in reasons["estimator_delay_s"]
    assert math.isfinite(metrics.position_max_error_during_m) and "position_max_error_during_m" not in reasons


# --- item 8: a failed rerun keeps the complete log; --quiet; closed pipes; exposed viewer ----------


def test_a_diverged_rerun_keeps_the_complete_log(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["trial", "--controller", "suppression", *SHORT, "--out", str(tmp_path)]) == 0
    log = tmp_path / "suppression.npz"
    before = log.read_bytes()
    capsys.readouterr()
    assert main(["trial", *DIVERGING, "--out", str(tmp_path)]) == 2
    line = one_error_line(capsys.readouterr().err)
    partial = tmp_path / "suppression.partial.npz"
    assert "diverged" in line and str(partial) in line and f"earlier run is kept in {log}" in line
    assert log.read_bytes() == before and load_trial(log).complete
    assert not load_trial(partial).complete
    # a second failure overwrites the partial log beside it, still not the complete one
    assert partial_log_path(log) == partial
    assert main(["trial", *DIVERGING, "--out", str(tmp_path)]) == 2
    assert log.read_bytes() == before


def test_a_diverged_run_over_an_incomplete_log_replaces_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["trial", *DIVERGING, "--out", str(tmp_path)]) == 2
    log = tmp_path / "suppression.npz"
    assert not load_trial(log).complete and partial_log_path(log) == log
    capsys.readouterr()
    assert main(["trial", *DIVERGING, "--out", str(tmp_path)]) == 2
    assert not (tmp_path / "suppression.partial.npz").exists()
    assert "partial log" in one_error_line(capsys.readouterr().err)


def test_an_interrupted_rerun_keeps_the_complete_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["trial", *SHORT, "--out", str(tmp_path)]) == 0
    log = tmp_path / "simultaneous.npz"
    before = log.read_bytes()
    from contextlib import contextmanager

    @contextmanager
    def ctrl_c_bar(label: str, quiet: bool, position: int = 0) -> Any:
        def update(done: int, total: int) -> None:
            raise KeyboardInterrupt

        yield update

    monkeypatch.setattr("spacebot.apps.cli._run.progress_bar", ctrl_c_bar)
    assert main(["trial", "--duration", "2", "--out", str(tmp_path)]) == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err and str(tmp_path / "simultaneous.partial.npz") in err
    assert log.read_bytes() == before
    assert not load_trial(tmp_path / "simultaneous.partial.npz").complete


def test_quiet_prints_no_metrics_table_and_the_table_shows_n_a(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["trial", *SHORT, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "residual_tip_rms" not in out and len(out.splitlines()) == 1 and str(tmp_path) in out
    assert "spacebot: warning:" not in capsys.readouterr().err  # nothing shown is undefined
    assert main(["trial", "--duration", "0.2", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert "residual_tip_rms [mm]" in captured.out
    row = next(line for line in captured.out.splitlines() if "velocity_rms_error_after" in line)
    assert row.split()[-1] == "n/a" and "before t_f = 3 s" in captured.err


class _ClosedPipe(io.TextIOBase):
    def write(self, text: str) -> int:
        raise BrokenPipeError(32, "Broken pipe")

    def flush(self) -> None:
        raise BrokenPipeError(32, "Broken pipe")


@pytest.mark.slow
def test_a_closed_stdout_does_not_stop_the_command(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Every file is still written when nobody reads the output any more."""
    monkeypatch.setattr(sys, "stdout", _ClosedPipe())
    assert main(["compare", "--duration", "0.2", "--out", str(tmp_path)]) == 0
    assert "Traceback" not in capsys.readouterr().err
    for name in ("rigid.npz", "simultaneous.npz", "fig9.png", "metrics.json"):
        assert (tmp_path / name).is_file(), name


@pytest.mark.slow
def test_compare_into_a_closed_pipe_ends_without_traceback(tmp_path: Path) -> None:
    """``spacebot compare | head -c 0``: the reader is gone before the first line."""
    code = "import sys; from spacebot.apps.cli import main; raise SystemExit(main(sys.argv[1:]))"
    process = subprocess.Popen(
        [sys.executable, "-c", code, "compare", "--duration", "0.2", "--out", str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert process.stdout is not None and process.stderr is not None
    process.stdout.close()
    err = process.stderr.read().decode()
    assert process.wait(timeout=300) == 0, err
    assert "Traceback" not in err and "BrokenPipeError" not in err and "Exception ignored" not in err
    assert (tmp_path / "metrics.json").is_file()


@pytest.mark.parametrize(
    ("host", "exposed"),
    [("127.0.0.1", False), ("127.0.0.2", False), ("::1", False), ("localhost", False), ("0.0.0.0", True),
     ("::", True), ("192.168.1.20", True), ("256.1.1.1", False)],
)  # fmt: skip
def test_a_viewer_on_a_non_loopback_host_warns(host: str, exposed: bool) -> None:
    """256.1.1.1 is no address (the viewer cannot start there and says so): nothing to warn about."""
    message = viewer_host_warning(host)
    assert (message is not None) == exposed
    if message is not None:
        assert host in message and "no authentication" in message


def test_a_live_viewer_on_all_interfaces_warns_before_starting(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The warning comes before the viewer starts (here it cannot: no such port), and the trial runs."""
    args = ["trial", *SHORT, "--out", str(tmp_path), "--view", "--host", "0.0.0.0", "--port", "70000"]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert err.startswith("spacebot: warning: the viewer listens on 0.0.0.0") and "no authentication" in err
    assert load_trial(tmp_path / "simultaneous.npz").complete
