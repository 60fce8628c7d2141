"""The scripts refuse a bad argument as ``spacebot`` does: exit status 2 and one ``<script>: error:`` line (after
argparse's usage for a value argparse itself rejects), no traceback, and no trial run, no cluster started, nothing
written before the refusal.

Each script runs as ``python scripts/<name>.py`` would run it (its ``__main__`` block, through
:func:`runpy.run_path`), with every way a trial, a sweep, a benchmark or a pool of workers could start replaced by
one that fails the test.
"""

from __future__ import annotations

import runpy
import sys
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import SCRIPTS, forbid_simulation

ROBOTS = "paper, orbit-panda, orbit-ur5"
"""The registry's names, as an unknown robot's error lists them."""


def _refuse(*args: Any, **kwargs: Any) -> Any:
    raise AssertionError("work started before the bad input was refused")


def forbid_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make any trial (either engine), sweep, benchmark, process pool or Dask cluster fail the test. The scripts
    import these by name when they run, so replacing them where they are defined reaches the scripts too."""
    forbid_simulation(monkeypatch)
    for target in (
        "spacebot.sim.run.run_python",
        "spacebot.sim.run.run_compiled",
        "spacebot.analysis.gain_map.run_trial",
        "spacebot.analysis.sweep.run_sweep",
        "spacebot.apps.bench.run_bench",
        "concurrent.futures.ProcessPoolExecutor",
        "distributed.LocalCluster",
    ):
        monkeypatch.setattr(target, _refuse)


def run_script(name: str, args: list[str], monkeypatch: pytest.MonkeyPatch) -> int:
    """Run ``scripts/<name>.py args`` as its ``__main__`` block does, in this process; its exit status."""
    path = SCRIPTS / f"{name}.py"
    monkeypatch.setattr(sys, "argv", [str(path), *args])
    with pytest.raises(SystemExit) as info:
        runpy.run_path(str(path), run_name="__main__")
    code = info.value.code
    assert isinstance(code, int), code
    return code


def error_line(err: str, prog: str) -> str:
    """The one ``PROG: error: ...`` line of ``err``: alone, or after argparse's usage; no traceback."""
    assert "Traceback" not in err, err
    lines = err.splitlines()
    errors = [line for line in lines if "error:" in line]
    assert len(errors) == 1 and errors[0].startswith(f"{prog}: error: "), err
    usage = lines[: lines.index(errors[0])]
    assert lines[-1] == errors[0], err
    assert not usage or (usage[0].startswith(f"usage: {prog} ") and all(line[:1] == " " for line in usage[1:])), err
    return errors[0]


@pytest.fixture
def paths(tmp_path: Path) -> dict[str, str]:
    """``{out}``: a folder not yet made; ``{file}``: an existing regular file; ``{dir}``: an existing folder."""
    (tmp_path / "file.txt").write_text("kept\n")
    (tmp_path / "dir").mkdir()
    return {"out": str(tmp_path / "out"), "file": str(tmp_path / "file.txt"), "dir": str(tmp_path / "dir")}


CASES = [
    # robustness: the robots, the model error, the gains, the length, the folder of its table and plot
    ("robustness", ["--robots", "paper", "nobot", "--out", "{out}"], ["unknown robot 'nobot'", ROBOTS]),
    ("robustness", ["--robots", "paper", "--error", "nan", "--out", "{out}"], ["--error", "nan"]),
    ("robustness", ["--robots", "paper", "--error", "-0.2", "--out", "{out}"], ["--error", "-0.2"]),
    ("robustness", ["--robots", "paper", "--error", "0.95", "--out", "{out}"], ["model_error.stiffness = -0.95"]),
    (
        "robustness",
        ["--robots", "paper", "--position-gain", "0", "nan", "--out", "{out}"],
        ["position_gain_per_s = nan"],
    ),
    ("robustness", ["--robots", "orbit-panda", "--duration", "inf", "--out", "{out}"], ["duration_s = inf"]),
    ("robustness", ["--robots", "paper", "--out", "{file}"], ["--out", "existing file, not a folder"]),
    ("robustness", ["--robots", "paper", "--out", "{file}/rob"], ["--out", "cannot create the folder"]),
    # gain_map: the workers of its sweep, its results folder
    ("gain_map", ["--workers", "0", "--out", "{out}"], ["--workers", "0"]),
    ("gain_map", ["--workers", "nan", "--out", "{out}"], ["--workers", "nan"]),
    ("gain_map", ["--out", "{file}"], ["--out", "existing file, not a folder"]),
    # gain_study: the gains, the length, the plot's folder
    ("gain_study", ["--gains", "1", "nan", "--out", "{out}"], ["controller.D_c = nan"]),
    ("gain_study", ["--gains", "-1", "--out", "{out}"], ["controller.D_c = -1"]),
    ("gain_study", ["--duration", "nan", "--out", "{out}"], ["duration_s = nan"]),
    ("gain_study", ["--out", "{file}"], ["--out", "existing file, not a folder"]),
    # seed_pass: the seeds, the workers, the overrides, the table's file
    ("seed_pass", ["--workers", "0"], ["--workers", "0"]),
    ("seed_pass", ["--seeds", "0"], ["--seeds", "0"]),
    ("seed_pass", ["--seeds", "nan"], ["--seeds", "nan"]),
    ("seed_pass", ["--seeds", "2", "--set", "controller.D_c=nan"], ["controller.D_c = nan"]),
    ("seed_pass", ["--seeds", "2", "--set", "controller.D_x=1"], ["unknown key controller.D_x"]),
    ("seed_pass", ["--seeds", "2", "--csv", "{file}/rows.csv"], ["--csv", "existing file, not a folder"]),
    ("seed_pass", ["--seeds", "2", "--csv", "{dir}"], ["--csv", "is a folder"]),
    # servo_lag: the time constants, the length, the engine, the plot's file
    ("servo_lag", ["--lags-ms", "0", "nan", "--out", "{out}/lag.png"], ["--lags-ms", "nan"]),
    ("servo_lag", ["--lags-ms", "-5", "--out", "{out}/lag.png"], ["--lags-ms", "-5"]),
    ("servo_lag", ["--duration", "inf", "--out", "{out}/lag.png"], ["duration_s = inf"]),
    ("servo_lag", ["--out", "{file}/lag.png"], ["--out", "existing file, not a folder"]),
    ("servo_lag", ["--out", "{dir}"], ["--out", "is a folder"]),
    # beam_convergence: the chain lengths, the length
    ("beam_convergence", ["--max-joints", "0"], ["--max-joints", "1 … 8"]),
    ("beam_convergence", ["--max-joints", "9"], ["--max-joints", "1 … 8"]),
    ("beam_convergence", ["--duration", "nan"], ["--duration", "longer than the move"]),
    ("beam_convergence", ["--duration", "inf"], ["duration_s = inf"]),
    # authority_along_path: the length, the stride
    ("authority_along_path", ["--every", "0"], ["--every", "0"]),
    ("authority_along_path", ["--every", "-3"], ["--every", "-3"]),
    ("authority_along_path", ["--duration", "nan"], ["duration_s = nan"]),
    # sweep_scale: the counts, the cluster sizes, the length
    ("sweep_scale", ["--workers", "1", "0"], ["--workers", "0"]),
    ("sweep_scale", ["--trials", "0"], ["--trials", "0"]),
    ("sweep_scale", ["--trivial", "-1"], ["--trivial", "-1"]),
    ("sweep_scale", ["--duration", "nan"], ["duration_s = nan"]),
    # paper_experiment: the overrides, the length, the folder of its logs and figure
    ("paper_experiment", ["--set", "controller.D_c=-1", "--out", "{out}"], ["controller.D_c = -1"]),
    ("paper_experiment", ["--set", "controller.D_c", "--out", "{out}"], ["--set expects KEY=VALUE"]),
    ("paper_experiment", ["--duration", "nan", "--out", "{out}"], ["duration_s = nan"]),
    ("paper_experiment", ["--out", "{file}"], ["--out", "existing file, not a folder"]),
    # bench: the timed trial's length, the JSON's file
    ("bench", ["--quick", "--duration", "nan", "--json", "{out}/b.json"], ["duration_s = nan"]),
    ("bench", ["--quick", "--json", "{file}/b.json"], ["--json", "existing file, not a folder"]),
    ("bench", ["--quick", "--json", "{dir}"], ["--json", "is a folder"]),
    # make_orbit_urdf: its output folder
    ("make_orbit_urdf", ["--out", "{file}"], ["--out", "existing file, not a folder"]),
]


@pytest.mark.parametrize(
    ("script", "args", "words"), CASES, ids=[f"{c[0]}:{' '.join(c[1]).replace('/', '_')}" for c in CASES]
)
def test_a_bad_argument_is_one_error_line_before_anything_runs(
    script: str,
    args: list[str],
    words: list[str],
    paths: dict[str, str],
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    forbid_work(monkeypatch)
    assert run_script(script, [a.format(**paths) for a in args], monkeypatch) == 2
    captured = capsys.readouterr()
    line = error_line(captured.err, script)
    assert all(w in line for w in words), line
    assert not Path(paths["out"]).exists()  # nothing was written
    assert Path(paths["file"]).read_text() == "kept\n" and not list(Path(paths["dir"]).iterdir())


OUTPUT_NAMES = [
    ("robustness", ["--robots", "paper", "--out", "{out}"], "robustness.png"),
    ("gain_map", ["--out", "{out}"], "gain_map.png"),
    ("gain_study", ["--out", "{out}"], "gain_study.png"),
    ("paper_experiment", ["--out", "{out}"], "simultaneous.npz"),
    ("servo_lag", ["--out", "{out}/lag.png"], "lag.png"),
    ("seed_pass", ["--seeds", "2", "--csv", "{out}/rows.csv"], "rows.csv"),
    ("bench", ["--quick", "--json", "{out}/b.json"], "b.json"),
    ("make_orbit_urdf", ["--out", "{out}"], "beam/orbit_ur5_beam3.urdf"),
]


@pytest.mark.parametrize(("script", "args", "name"), OUTPUT_NAMES, ids=[c[0] for c in OUTPUT_NAMES])
def test_a_folder_where_an_output_file_goes_is_refused_before_anything_runs(
    script: str,
    args: list[str],
    name: str,
    paths: dict[str, str],
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """An output file's name taken by a folder in the output folder is found before the first trial, not when the
    results are written after the last."""
    forbid_work(monkeypatch)
    clash = Path(paths["out"]) / name
    clash.mkdir(parents=True)
    assert run_script(script, [a.format(**paths) for a in args], monkeypatch) == 2
    line = error_line(capsys.readouterr().err, script)
    assert f"{clash} is a folder" in line, line
    assert not list(clash.iterdir()) and sorted(p.name for p in clash.parent.iterdir()) == [clash.name]


def test_a_script_keeps_its_own_exit_status(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A script that runs through returns its own status through the error wrapper: the committed URDFs are fresh."""
    assert run_script("make_urdf", ["--check"], monkeypatch) == 0
    assert capsys.readouterr().err == ""
