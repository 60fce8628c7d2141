"""Values that size arrays or ranges are capped where they enter: a frame rate, the viewer's port, a sweep's count."""

from __future__ import annotations

import socket
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from spacebot.apps.cli import main
from spacebot.errors import ParameterError
from spacebot.sim.sensors import MAX_MOCAP_RATE_HZ, ChannelNoise, MocapParams, SensorParams, SensorSuite
from spacebot.viz.errors import ViewerError
from spacebot.viz.server import MeshcatServer


def _suite(mocap: MocapParams, dt: float = 0.002) -> SensorSuite:
    return SensorSuite(SensorParams(mocap=mocap), seed=1, control_period_s=dt)


def test_a_frame_rate_above_the_fastest_loop_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"rate_hz = 1e\+12 Hz is above 100000 Hz"):
        MocapParams(rate_hz=1e12)
    assert MocapParams(rate_hz=MAX_MOCAP_RATE_HZ).rate_hz == MAX_MOCAP_RATE_HZ


def test_the_frame_table_has_at_most_one_row_per_read() -> None:
    """At the highest rate (200 frames per 2 ms period) the table still holds one row per read, not per frame."""
    table = _suite(MocapParams(position=_noisy(), rate_hz=MAX_MOCAP_RATE_HZ)).mocap_table(1000)
    assert table.noise.shape == (1000, 6)
    assert len(np.unique(table.noise[:, 0])) == 1000  # every read a frame of its own


def test_below_the_control_rate_every_frame_is_held_for_its_reads() -> None:
    """100 Hz on a 500 Hz loop: each of frames 0..199 is read 5 times running, every one drawn."""
    rows = _suite(MocapParams(position=_noisy(), rate_hz=100.0)).mocap_table(1000).noise[:, 0]
    held = rows.reshape(200, 5)
    assert np.all(held == held[:, :1]) and len(np.unique(held[:, 0])) == 200


def _noisy() -> ChannelNoise:
    return ChannelNoise(std=1e-3)


@pytest.fixture
def busy_last_port() -> Iterator[int]:
    sock = socket.socket()
    try:
        sock.bind(("127.0.0.1", 65535))
    except OSError:
        sock.close()
        pytest.skip("port 65535 is already in use here")
    sock.listen()
    try:
        yield 65535
    finally:
        sock.close()


def test_a_busy_last_port_is_an_error_not_a_random_port(busy_last_port: int) -> None:
    with pytest.raises(ViewerError, match=r"port 65535 on 127\.0\.0\.1 is busy"):
        MeshcatServer(port=busy_last_port)


def test_a_very_large_sweep_warns_before_it_expands(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "big.toml"
    spec.write_text('[grid]\n"controller.D_c" = [1.0, 2.0, 3.0]\n"controller.D_q" = [1.0, 2.0]\n')
    monkeypatch.setattr("spacebot.apps.cli.sweep.LARGE_SWEEP_TRIALS", 5)
    assert main(["sweep", str(spec), "--dry-run"]) == 0
    err = capsys.readouterr().err
    assert "spacebot: warning: big expands to 6 trials" in err
    monkeypatch.setattr("spacebot.apps.cli.sweep.LARGE_SWEEP_TRIALS", 6)
    assert main(["sweep", str(spec), "--dry-run"]) == 0
    assert "warning" not in capsys.readouterr().err
