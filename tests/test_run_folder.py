"""An output folder is held by one run at a time and its manifest ``run.json`` says which files are whose."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

from spacebot.apps.cli import main
from spacebot.errors import OutputPathError
from spacebot.run_folder import LOCK_FILE, MANIFEST_FILE, config_hash, folder_lock, run_folder
from spacebot.sim.config import TrialConfig
from spacebot.sim.trial import load_trial
from tests.conftest import one_error_line

SHORT = ["--duration", "0.2", "--quiet"]


def _manifest(folder: Path) -> dict[str, Any]:
    return dict(json.loads((folder / MANIFEST_FILE).read_text()))


def test_a_complete_run_lists_its_files_with_their_hashes(tmp_path: Path) -> None:
    assert main(["trial", *SHORT, "--out", str(tmp_path)]) == 0
    doc = _manifest(tmp_path)
    assert doc["status"] == "complete" and doc["pid"] == os.getpid()
    assert doc["config_sha256"] == config_hash({"simultaneous": load_trial(tmp_path / "simultaneous.npz").meta.config})
    import hashlib

    entry = doc["files"]["simultaneous.npz"]
    data = (tmp_path / "simultaneous.npz").read_bytes()
    assert entry == {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest(), "run": "this run"}
    assert set(doc["files"]) == {"simultaneous.npz"}  # no partial log was written


def test_the_config_hash_tells_configs_apart() -> None:
    a, b = TrialConfig(), TrialConfig(duration_s=2.0)
    assert config_hash({"x": a}) == config_hash({"x": TrialConfig()})
    assert config_hash({"x": a}) != config_hash({"x": b}) != config_hash({"y": b})


def test_a_rerun_that_fails_part_way_marks_the_earlier_runs_files(tmp_path: Path) -> None:
    """The first run writes a and b; the rerun rewrites a, then fails: run.json says a is its, b the earlier run's."""
    with run_folder(tmp_path, ["a.txt", "b.txt"]):
        (tmp_path / "a.txt").write_text("first a")
        (tmp_path / "b.txt").write_text("first b")
    with pytest.raises(RuntimeError), run_folder(tmp_path, ["a.txt", "b.txt"]):
        os.replace(_written(tmp_path / ".a.new", "second a"), tmp_path / "a.txt")
        raise RuntimeError("the disk went away")
    doc = _manifest(tmp_path)
    assert doc["status"] == "failed" and doc["reason"] == "the disk went away"
    assert {name: f["run"] for name, f in doc["files"].items()} == {"a.txt": "this run", "b.txt": "an earlier run"}


def _written(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_while_running_the_manifest_says_so(tmp_path: Path) -> None:
    with run_folder(tmp_path, ["a.txt"]):
        assert _manifest(tmp_path)["status"] == "running"
    assert _manifest(tmp_path)["status"] == "complete"


@pytest.mark.slow
def test_a_folder_in_use_is_refused_naming_the_other_process(tmp_path: Path) -> None:
    """Another process holds the folder: the second run is refused at once with its pid; once it ends, the lock
    is free (however it ended: here it is killed)."""
    code = (
        "import sys, time; from pathlib import Path; from spacebot.run_folder import folder_lock\n"
        "with folder_lock(Path(sys.argv[1])):\n    print('held', flush=True); time.sleep(60)"
    )
    holder = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        with pytest.raises(OutputPathError, match=rf"in use by another run \(pid {holder.pid}, .*wait for it to end"):
            with folder_lock(tmp_path):
                pass
    finally:
        holder.kill()
        holder.wait()
    with folder_lock(tmp_path):  # SIGKILL released it
        assert (tmp_path / LOCK_FILE).is_file()


@pytest.mark.slow
def test_two_trials_into_one_folder_one_is_refused_the_other_leaves_readable_logs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """While a ``trial`` simulates into the folder, a second ``trial`` into it exits 2 before simulating; SIGTERM
    then stops the first with its partial log saved, status 143 and one line."""
    cmd = [sys.executable, "-c", "import sys; from spacebot.apps.cli import main; raise SystemExit(main(sys.argv[1:]))"]
    first = subprocess.Popen(
        [*cmd, "trial", "--duration", "3600", "--out", str(tmp_path)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    try:
        err = _stderr_until(first, b"step/s")  # its progress bar: the trial is simulating
        status = main(["trial", *SHORT, "--out", str(tmp_path)])
        line = one_error_line(capsys.readouterr().err)
        assert status == 2 and f"pid {first.pid}" in line and "in use by another run" in line
        first.send_signal(signal.SIGTERM)
        assert first.stderr is not None
        err += first.stderr.read()
        first.wait(timeout=120)
    finally:
        first.kill()
    text = err.decode()
    assert first.returncode == 128 + signal.SIGTERM, text
    assert text.strip().splitlines()[-1] == "spacebot: stopped by SIGTERM" and "Traceback" not in text
    partial = load_trial(tmp_path / "simultaneous.npz")
    assert not partial.complete and len(partial) > 0
    doc = _manifest(tmp_path)
    assert doc["status"] == "interrupted" and doc["reason"] == "stopped by SIGTERM"
    assert doc["files"]["simultaneous.npz"]["run"] == "this run"


def _stderr_until(process: subprocess.Popen[bytes], marker: bytes) -> bytes:
    """What ``process`` wrote on stderr up to ``marker``."""
    assert process.stderr is not None
    seen = b""
    while marker not in seen:
        chunk = os.read(process.stderr.fileno(), 4096)
        assert chunk, f"the first run ended before simulating: {seen.decode()}"
        seen += chunk
    return seen


def test_sigterm_during_a_trial_saves_its_partial_log_and_exits_143(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    @contextmanager
    def terminated_bar(label: str, quiet: bool, position: int = 0) -> Any:
        def update(done: int, total: int) -> None:
            if done > 100:
                os.kill(os.getpid(), signal.SIGTERM)

        yield update

    monkeypatch.setattr("spacebot.apps.cli._run.progress_bar", terminated_bar)
    assert main(["trial", "--duration", "2", "--out", str(tmp_path)]) == 143
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "spacebot: stopped by SIGTERM"
    assert not load_trial(tmp_path / "simultaneous.npz").complete
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the command's handler is gone
