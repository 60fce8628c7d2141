"""A disk that fills during a rerun: one error line, exit status 2, every earlier file intact, no temporary left.

On a real (small) file system: a tmpfs mounted for the test, skipped where mounting is not allowed.
"""

from __future__ import annotations

import json
import os
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from spacebot.apps.cli import main
from spacebot.run_folder import LOCK_FILE, MANIFEST_FILE
from tests.conftest import one_error_line

DISK_BYTES = 8 << 20


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """An 8 MiB tmpfs at a fresh folder."""
    mount_point = tmp_path / "disk"
    mount_point.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={DISK_BYTES}", "tmpfs", str(mount_point)],
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here ({done.stderr.strip() or 'mount failed'})")
    try:
        yield mount_point
    finally:
        subprocess.run(["umount", "-l", str(mount_point)], check=False)


def _fill(folder: Path, leave_bytes: int) -> None:
    """Fill the file system of ``folder`` but ``leave_bytes``."""
    st = os.statvfs(folder)
    free = st.f_bavail * st.f_frsize
    with (folder / "filler").open("wb") as f:
        f.write(b"\0" * max(free - leave_bytes, 0))


@pytest.mark.slow
def test_a_rerun_on_a_full_disk_keeps_every_earlier_file(small_disk: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = small_disk / "compare"
    assert main(["compare", "--duration", "0.2", "--quiet", "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.name not in (MANIFEST_FILE, LOCK_FILE)}
    assert set(before) == {"rigid.npz", "simultaneous.npz", "rest.npz", "fig9.png", "metrics.json"}
    capsys.readouterr()
    _fill(small_disk, leave_bytes=96 << 10)
    status = main(["compare", "--duration", "4", "--quiet", "--out", str(out)])
    line = one_error_line(capsys.readouterr().err)
    assert status == 2 and "No space left on device" in line and str(out) in line
    for name, data in before.items():
        assert (out / name).read_bytes() == data, f"{name} changed"
    left = sorted(p.name for p in out.iterdir())
    assert left == sorted([*before, MANIFEST_FILE, LOCK_FILE]), left  # no temporary, no half-written file
    doc = json.loads((out / MANIFEST_FILE).read_text())
    assert doc["status"] == "failed" and "No space left on device" in doc["reason"]
    assert {f["run"] for f in doc["files"].values()} == {"an earlier run"}
