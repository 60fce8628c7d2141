"""Files written whole or not at all (spacebot.files.write_atomic), through every writer: an earlier file survives a
failed write byte for byte, no temporary is left, a link is replaced rather than written through, and two writers
never share a temporary."""

from __future__ import annotations

import errno
import stat
import threading
from pathlib import Path

import numpy as np
import pytest

import spacebot
from spacebot.errors import OutputPathError
from spacebot.files import FILE_MODE, write_atomic, write_text_atomic
from spacebot.run_folder import LOCK_FILE
from tests.conftest import ideal_config


def _leftovers(folder: Path, keep: set[str]) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name not in keep)


def test_a_failed_write_leaves_the_earlier_file_and_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "metrics.json"
    target.write_text("the earlier run\n")

    def half_then_fail(tmp: Path) -> None:
        tmp.write_text("half a fi")
        raise KeyboardInterrupt  # a Ctrl-C in the middle of the write

    with pytest.raises(KeyboardInterrupt):
        write_atomic(target, half_then_fail)
    assert target.read_text() == "the earlier run\n"
    assert _leftovers(tmp_path, {"metrics.json"}) == []


def test_an_oserror_without_a_file_name_is_raised_naming_the_target(tmp_path: Path) -> None:
    def full_disk(tmp: Path) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError, match="No space left on device") as caught:
        write_atomic(tmp_path / "fig9.png", full_disk)
    assert caught.value.filename == str(tmp_path / "fig9.png") and caught.value.errno == errno.ENOSPC
    assert _leftovers(tmp_path, set()) == []


def test_a_link_at_the_target_is_replaced_not_written_through(tmp_path: Path) -> None:
    elsewhere = tmp_path / "elsewhere.txt"
    elsewhere.write_text("not yours")
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").symlink_to(elsewhere)
    write_text_atomic(out / "metrics.json", "{}\n")
    assert elsewhere.read_text() == "not yours"
    assert not (out / "metrics.json").is_symlink() and (out / "metrics.json").read_text() == "{}\n"


def test_the_new_file_has_the_mode_open_would_give_it(tmp_path: Path) -> None:
    path = write_text_atomic(tmp_path / "a.txt", "x")
    assert stat.S_IMODE(path.stat().st_mode) == FILE_MODE
    plain = tmp_path / "b.txt"
    plain.write_text("x")
    assert stat.S_IMODE(plain.stat().st_mode) == FILE_MODE


def test_two_writers_into_one_folder_never_share_a_temporary(tmp_path: Path) -> None:
    """Two threads write the same target at once: each its own temporary, and the target is one of the two
    whole texts, never a mix."""
    texts = {"a": "a" * 200_000, "b": "b" * 200_000}
    seen: list[Path] = []
    barrier = threading.Barrier(2)

    def writer(text: str) -> None:
        def write(tmp: Path) -> None:
            seen.append(tmp)
            barrier.wait()  # both temporaries exist before either is written
            tmp.write_text(text)

        write_atomic(tmp_path / "rigid.npz.txt", write)

    threads = [threading.Thread(target=writer, args=(t,)) for t in texts.values()]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(set(seen)) == 2 and all(p.parent == tmp_path for p in seen)
    assert (tmp_path / "rigid.npz.txt").read_text() in texts.values()
    assert _leftovers(tmp_path, {"rigid.npz.txt"}) == []


def _trial() -> spacebot.Trial:
    return spacebot.run_trial(ideal_config(duration_s=0.02), engine="python")


def test_a_trial_log_is_saved_atomically(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Trial.save: a link planted at the old fixed temporary name is not followed, a log that links elsewhere is
    replaced, and a save that fails (the disk full half-way) keeps the earlier log byte for byte."""
    trial = _trial()
    elsewhere = tmp_path / "elsewhere.npz"
    elsewhere.write_bytes(b"keep me")
    out = tmp_path / "out"
    out.mkdir()
    (out / "rigid.npz.part.npz").symlink_to(elsewhere)  # the name an earlier version wrote through
    (out / "rigid.npz").symlink_to(elsewhere)
    trial.save(out / "rigid.npz")
    assert elsewhere.read_bytes() == b"keep me" and not (out / "rigid.npz").is_symlink()
    loaded = spacebot.load_trial(out / "rigid.npz")
    np.testing.assert_array_equal(loaded.q, trial.q)
    before = (out / "rigid.npz").read_bytes()

    def full_disk(path: Path, **members: object) -> None:
        Path(path).write_bytes(b"PK\x03\x04 half a log")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", full_disk)
    with pytest.raises(OutputPathError, match=r"cannot write the trial log .*No space left on device"):
        trial.save(out / "rigid.npz")
    assert (out / "rigid.npz").read_bytes() == before
    assert _leftovers(out, {"rigid.npz", "rigid.npz.part.npz"}) == []


def test_a_figure_and_html_writer_go_through_the_same_door(tmp_path: Path) -> None:
    from matplotlib.figure import Figure

    from spacebot.analysis.plots import save_figure

    elsewhere = tmp_path / "elsewhere.png"
    elsewhere.write_bytes(b"keep me")
    (tmp_path / "fig9.png").symlink_to(elsewhere)
    path = save_figure(Figure(), tmp_path / "fig9.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and elsewhere.read_bytes() == b"keep me"
    assert _leftovers(tmp_path, {"fig9.png", "elsewhere.png"}) == []


@pytest.mark.slow
def test_compare_on_a_full_disk_says_so_and_keeps_the_earlier_figure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The disk fills while `spacebot compare` writes Fig. 9: one line naming the file, exit status 2, and the
    earlier run's figure byte-identical under its name."""
    from matplotlib.figure import Figure

    from spacebot.apps.cli import main

    out = tmp_path / "cmp"
    out.mkdir()
    (out / "fig9.png").write_bytes(b"the earlier run's figure")

    def full_disk(self: Figure, fname: object, **kwargs: object) -> None:
        Path(str(fname)).write_bytes(b"\x89PNG half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", full_disk)
    status = main(["compare", "--ideal", "--duration", "0.2", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()  # a 0.2 s trial also warns of metrics it cannot measure
    assert status == 2 and err[-1] == f"spacebot: error: {out / 'fig9.png'}: No space left on device"
    assert sum(line.startswith("spacebot: error") for line in err) == 1 and "Traceback" not in "".join(err)
    assert (out / "fig9.png").read_bytes() == b"the earlier run's figure"
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == [LOCK_FILE]  # no temporary left
