"""SIGTERM and SIGHUP stop a run as Ctrl-C does, and a save holds every stop signal until it is done."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from spacebot.apps.command import run_command
from spacebot.errors import ParameterError
from spacebot.signals import Terminated, signals_deferred, stop_signal_of, stop_signals_as_interrupt
from tests.conftest import ideal_config


def test_sigterm_raises_terminated_inside_and_nothing_is_left_installed() -> None:
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Terminated) as info, stop_signals_as_interrupt():
        os.kill(os.getpid(), signal.SIGTERM)
    assert info.value.signum == signal.SIGTERM and isinstance(info.value, KeyboardInterrupt)
    assert signal.getsignal(signal.SIGTERM) is before


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_deferred_block_finishes_then_the_signal_arrives(sig: signal.Signals) -> None:
    done = []
    with pytest.raises(KeyboardInterrupt) as info, stop_signals_as_interrupt():
        with signals_deferred():
            os.kill(os.getpid(), sig)
            os.kill(os.getpid(), signal.SIGINT)  # a second one is held too; the first is delivered
            done.append("the save")
    assert done == ["the save"]
    assert stop_signal_of(info.value) == sig


def test_the_signal_is_found_behind_the_exception_that_wraps_it() -> None:
    class Wrapped(KeyboardInterrupt):
        pass

    try:
        try:
            raise Terminated(signal.SIGTERM)
        except KeyboardInterrupt:
            raise Wrapped from None
    except Wrapped as exc:
        assert stop_signal_of(exc) == signal.SIGTERM
    assert stop_signal_of(KeyboardInterrupt()) == signal.SIGINT


def _raise(exc: BaseException) -> int:
    raise exc


@pytest.mark.parametrize(
    ("exc", "status", "line"),
    [
        (ParameterError("D_c must be >= 0, got -1"), 2, "prog: error: D_c must be >= 0, got -1"),
        (
            FileNotFoundError(2, "No such file or directory", "x.toml"),
            2,
            "prog: error: x.toml: No such file or directory",
        ),
        (KeyboardInterrupt(), 130, "prog: interrupted"),
        (Terminated(signal.SIGTERM), 143, "prog: stopped by SIGTERM"),
        (Terminated(signal.SIGHUP), 129, "prog: stopped by SIGHUP"),
    ],
)
def test_a_command_ends_with_one_line_and_its_status(
    exc: BaseException, status: int, line: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert run_command(lambda: _raise(exc), prog="prog") == status
    assert capsys.readouterr().err == line + "\n"


def test_a_bug_keeps_its_traceback() -> None:
    with pytest.raises(ZeroDivisionError):
        run_command(lambda: 1 // 0)
    with pytest.raises(OSError, match="no file named"):
        run_command(lambda: _raise(OSError("no file named")))


def test_view_stops_on_sigterm_with_one_line_and_its_server_gone(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """SIGTERM while the replay waits for a browser: status 143, one line, the MeshCat server process ended."""
    import spacebot
    from spacebot.apps.cli import main

    log = spacebot.run_trial(ideal_config(duration_s=0.1)).save(tmp_path / "t.npz")
    servers = []

    def terminated_while_waiting(address: object, timeout: object) -> None:
        import gc

        from spacebot.viz.server import MeshcatServer

        servers.extend(o for o in gc.get_objects() if isinstance(o, MeshcatServer))
        os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr("spacebot.viz.server.wait_for_browser", terminated_while_waiting)
    assert main(["view", str(log), "--port", "7300"]) == 143
    assert capsys.readouterr().err.strip().splitlines()[-1] == "spacebot: stopped by SIGTERM"
    assert servers and all(server.process.poll() is not None for server in servers)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_during_the_save_of_a_finished_trial_waits_for_the_log(
    sig: signal.Signals, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The signal arrives half-way through writing the log: the log is written whole, then the command stops
    with the signal's status and one line."""
    import numpy as np

    from spacebot.apps.cli import main
    from spacebot.sim.trial import load_trial

    savez = np.savez_compressed

    def interrupted_half_way(file: object, **arrays: object) -> None:
        os.kill(os.getpid(), sig)
        savez(file, **arrays)  # type: ignore[arg-type]

    monkeypatch.setattr(np, "savez_compressed", interrupted_half_way)
    status = main(["trial", "--duration", "0.2", "--quiet", "--out", str(tmp_path)])
    assert status == 128 + sig
    assert capsys.readouterr().err.strip().splitlines()[-1] in (
        "spacebot: interrupted",
        f"spacebot: stopped by {sig.name}",
    )
    log = load_trial(tmp_path / "simultaneous.npz")
    assert log.complete and len(log) == 101
    assert [p.name for p in tmp_path.iterdir() if ".tmp" in p.name] == []


def test_a_signal_after_the_last_step_still_saves_the_finished_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """SIGTERM while the finished trial's log is assembled (after its last step, before the save): the complete log
    is saved, then the command stops with 143."""
    from spacebot.apps.cli import main
    from spacebot.sim.setup import TrialSetup
    from spacebot.sim.trial import load_trial

    assemble = TrialSetup.trial
    calls = []

    def signalled_once(self: TrialSetup) -> object:
        if not calls:
            calls.append(1)
            os.kill(os.getpid(), signal.SIGTERM)
        return assemble(self)

    monkeypatch.setattr(TrialSetup, "trial", signalled_once)
    assert main(["trial", "--duration", "0.2", "--quiet", "--out", str(tmp_path)]) == 143
    err = capsys.readouterr().err
    assert (
        "interrupted after the trial finished" in err and err.strip().splitlines()[-1] == "spacebot: stopped by SIGTERM"
    )
    log = load_trial(tmp_path / "simultaneous.npz")
    assert log.complete and len(log) == 101
