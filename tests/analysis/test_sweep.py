"""Sweeps on Dask: the spec is validated before anything runs, every trial lands exactly once (through
Ctrl-C, reruns and a killed worker), and the metrics do not depend on how many workers ran them."""

from __future__ import annotations

import json
import logging
import math
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from spacebot._version import __version__
from spacebot.analysis.metrics import trial_metrics
from spacebot.analysis.sweep import (
    METRIC_NAMES,
    PartWriter,
    load_spec,
    parse_spec,
    read_results,
    robot_fingerprint,
    run_sweep,
    run_trial_task,
    sweep_plot,
    trial_hash,
)
from spacebot.apps.cli import main
from spacebot.errors import OutputPathError, ParameterError
from spacebot.examples import EXAMPLES
from spacebot.sim.config import to_dict, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.trial import load_trial
from tests.conftest import ideal_config

distributed = pytest.importorskip("distributed")

METRICS = ["residual_tip_rms_m", "estimator_rms_error_radps", "position_max_error_during_m"]
# 2 gains × 2 cutoffs × 2 noise seeds of a 0.3 s trial with noisy sensors: the seeds change the metrics.
SPEC: dict[str, Any] = {
    "name": "tiny",
    "base": {"duration_s": 0.3, "sensors": {"preset": "lab"}},
    "grid": {"controller": {"D_c": [1.0, 5.0]}, "estimator": {"cutoff_hz": [2.0, 5.0]}},
    "random": {"seed": 7, "sensors": {"seed": {"random": 2}}},
    "metrics": METRICS,
}
DIVERGES = {"controller.D_c": 1e5, "controller.max_command_radps": 1e9, "duration_s": 0.3, "servo.model": "ideal"}
"""A gain far too high with the rate bound lifted (and the ideal servo, which has no motor limits): the loop
raises TrialDiverged within 0.1 s (on the paper's null space: the authority one bounds the gain)."""


def _spec(**changes: Any) -> dict[str, Any]:
    data = json.loads(json.dumps(SPEC))
    data.update(changes)
    return data


def _metrics(table: pd.DataFrame) -> pd.DataFrame:
    return table.sort_values("hash")[["hash", *METRICS]].reset_index(drop=True)


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    """An in-process LocalCluster: 2 worker processes, one thread each (the sweep's default shape)."""
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.ERROR
        ) as cluster,
        distributed.Client(cluster) as c,
    ):
        yield c


@pytest.fixture(scope="module")
def two_worker_run(client: Any, tmp_path_factory: pytest.TempPathFactory) -> tuple[pd.DataFrame, Path]:
    out = tmp_path_factory.mktemp("two_workers")
    return run_sweep(SPEC, out, client=client, csv=True, progress=False), out


# ---------------------------------------------------------------------------------------------------
# The spec: validated before anything runs


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"grid": {"controller": {"Dc": [1.0]}}}, ["grid.controller", "controller.Dc", "D_c, D_q"]),
        ({"grid": {"controller": {"D_c": [1.0, -1.0]}}}, ["grid.controller.D_c", "-1", "out of range"]),
        ({"grid": {"controller": {"D_c": [1.0, 1]}}}, ["grid.controller.D_c", "twice"]),
        ({"grid": {"controller": {"D_c": 1.0}}}, ["grid.controller.D_c", "list"]),
        ({"random": {"sensors": {"seed": {"random": 0}}}}, ["random.sensors.seed", ">= 1"]),
        ({"random": {"sensors": {"seeds": {"random": 3}}}}, ["sensors.seeds", "seed"]),
        ({"random": {"controller": {"D_c": {"random": 3}}}}, ["random.controller.D_c", "integer"]),
        ({"random": {"substeps": {"random": 3}}}, ["random.substeps", "out of range"]),
        ({"random": {"samples": 4, "model_error": {"stiffness": {"uniform": [0.2, -0.2]}}}}, ["stiffness", "lo < hi"]),
        (
            {"random": {"samples": 4, "model_error": {"stiffness": {"uniform": [-0.95, 0.2]}}}},
            ["random.model_error.stiffness", "-0.95", "out of range"],
        ),
        ({"random": {"samples": 4, "model_error": {"stifness": {"uniform": [0.0, 0.1]}}}}, ["model_error.stifness"]),
        ({"random": {"samples": 4, "estimator": {"cutoff_hz": {"normal": [5.0, 0.0]}}}}, ["cutoff_hz", "sigma > 0"]),
        ({"random": {"samples": 0, "estimator": {"cutoff_hz": {"uniform": [2.0, 5.0]}}}}, ["random.samples", ">= 1"]),
        ({"random": {"estimator": {"cutoff_hz": {"uniform": [2.0, 5.0]}}}}, ["samples", "estimator.cutoff_hz"]),
        ({"random": {"samples": 2, "servo": {"model": {"choice": ["ideal", "laggy"]}}}}, ["servo.model", "laggy"]),
        ({"random": {"samples": 2, "servo": {"model": {"pick": ["ideal"]}}}}, ["random.servo.model", "uniform"]),
        ({"metrics": ["residual_tip"]}, ["residual_tip", "did you mean residual_tip_rms_m"]),
        ({"gird": {}}, ["gird", "did you mean grid"]),
        ({"base": {"controller": {"D_c": -2.0}}}, ["[base]", "controller.D_c"]),
        ({"plot": {"x": "controller.D_q", "metric": METRICS[0]}}, ["plot.x", "controller.D_q"]),
    ],
)
def test_a_bad_spec_is_rejected_naming_the_field(change: dict[str, Any], words: list[str], tmp_path: Path) -> None:
    out = tmp_path / "out"
    with pytest.raises(ParameterError) as info:
        run_sweep(_spec(**change), out, progress=False)
    for word in words:
        assert word in str(info.value), (word, str(info.value))
    assert not out.exists()  # nothing ran, nothing was written


def test_normal_draws_outside_the_field_are_rejected_before_anything_runs(tmp_path: Path) -> None:
    wide = {"samples": 50, "model_error": {"stiffness": {"normal": [0.0, 1.0]}}}
    with pytest.raises(ParameterError, match=r"random\.model_error\.stiffness.*clip"):
        run_sweep(_spec(random=wide), tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()
    clipped = {"samples": 50, "model_error": {"stiffness": {"normal": [0.0, 1.0], "clip": [-0.5, 0.5]}}}
    values = [p.params["model_error.stiffness"] for p in parse_spec(_spec(random=clipped)).points()]
    assert min(values) == -0.5 and max(values) == 0.5  # a unit sigma reaches both bounds in 50 draws


def test_cli_rejects_a_bad_spec_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text("[grid]\ncontroller.D_c = [1.0]\nestimator.cutof_hz = [2.0]\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("spacebot: error: sweep spec grid.estimator.cutof_hz") and "cutoff_hz" in err
    assert "Traceback" not in err and not (tmp_path / "out").exists()


# ---------------------------------------------------------------------------------------------------
# The trials a spec expands to


def test_grid_times_seeds_times_samples() -> None:
    data = _spec(random={"seed": 3, "samples": 5, "sensors": {"seed": {"random": 3}}, "model_error": {
        "stiffness": {"uniform": [-0.2, 0.2]}, "base_inertia": {"choice": [0.0, 0.1]}}})  # fmt: skip
    spec = parse_spec(data)
    points = spec.points()
    assert spec.n_trials == len(points) == 2 * 2 * 3 * 5
    assert spec.axes == ("controller.D_c", "estimator.cutoff_hz", "sensors.seed", "model_error.stiffness",
                         "model_error.base_inertia")  # fmt: skip
    assert len({p.hash for p in points}) == len(points)
    assert [p.trial for p in points] == list(range(len(points)))
    seeds = {p.params["sensors.seed"] for p in points}
    assert len(seeds) == 3 and all(isinstance(s, int) and s >= 0 for s in seeds)
    stiffness = [p.params["model_error.stiffness"] for p in points]
    assert all(-0.2 <= s < 0.2 for s in stiffness) and len(set(stiffness)) == 5
    # Common random numbers: every grid point sees the same draws of the sampled axes.
    by_grid: dict[tuple[float, float], list[tuple[Any, ...]]] = {}
    for p in points:
        key = (p.params["controller.D_c"], p.params["estimator.cutoff_hz"])
        by_grid.setdefault(key, []).append(tuple(p.params[k] for k in spec.axes[2:]))
    assert len(by_grid) == 4 and len({tuple(v) for v in by_grid.values()}) == 1
    # Each config is the base with the axis values set, validated.
    p = points[7]
    assert p.config == with_overrides(spec.base, p.params)
    assert p.config.sensors.preset == "lab" and p.config.duration_s == 0.3


def test_every_point_is_its_config_and_its_hash() -> None:
    spec = parse_spec(_spec(
        grid={"controller": {"D_c": [1, 2.5]}, "trajectory": {"direction": [[1, 0, 0], [0, 1, 0]]}},
        random={"seed": 5, "samples": 3, "sensors": {"seed": {"random": 2}},
                "servo": {"model": {"choice": ["ideal", "lag"]}},
                "model_error": {"stiffness": {"uniform": [-0.1, 0.1]}}},
    ))  # fmt: skip
    points = spec.points()
    assert len(points) == 2 * 2 * 2 * 3
    for p in points:
        assert p.config == with_overrides(spec.base, p.params)  # the assembled data is a valid config
        assert trial_hash(p.config) == p.hash and to_dict(p.config) == p.config_data
    assert {type(p.params["controller.D_c"]) for p in points} == {float}  # as the config holds it
    assert {tuple(p.params["trajectory.direction"]) for p in points} == {(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)}


def test_identical_draws_are_one_trial() -> None:
    spec = parse_spec(_spec(grid={}, random={"samples": 20, "servo": {"model": {"choice": ["ideal", "lag"]}}}))
    assert spec.n_trials == 20
    assert sorted(p.params["servo.model"] for p in spec.points()) == ["ideal", "lag"]


def test_draws_depend_on_the_sampler_seed_and_their_own_axis_only() -> None:
    one = {"seed": 11, "samples": 4, "model_error": {"stiffness": {"uniform": [-0.2, 0.2]}}}
    two = {**one, "model_error": {**one["model_error"], "appendage_mass": {"normal": [0.0, 0.05]}}}  # type: ignore[dict-item]
    draws_one = [p.params["model_error.stiffness"] for p in parse_spec(_spec(random=one)).points()]
    draws_two = [p.params["model_error.stiffness"] for p in parse_spec(_spec(random=two)).points()]
    assert draws_one == draws_two  # adding an axis leaves the others' draws alone
    again = [p.params["model_error.stiffness"] for p in parse_spec(_spec(random=one)).points()]
    other = [p.params["model_error.stiffness"] for p in parse_spec(_spec(random={**one, "seed": 12})).points()]
    assert again == draws_one and other != draws_one


def test_trial_hash_is_the_sha256_of_the_config_the_robot_files_the_version_and_the_sources() -> None:
    import hashlib

    from spacebot._provenance import source_hash

    a = with_overrides(ideal_config(), {"controller.D_c": 2, "estimator.cutoff_hz": 8})
    b = with_overrides(ideal_config(), {"estimator.cutoff_hz": 8.0, "controller.D_c": 2.0})
    assert trial_hash(a) == trial_hash(b)
    key = {
        "config": to_dict(a),
        "engine": None,
        "robot_files": robot_fingerprint(""),
        "spacebot": __version__,
        "sources": source_hash(),
    }
    text = json.dumps(key, sort_keys=True, separators=(",", ":"))
    assert trial_hash(a) == hashlib.sha256(text.encode()).hexdigest()
    assert trial_hash(with_overrides(a, {"sensors.seed": 1})) != trial_hash(a)
    # the engine is part of the key: a sweep rerun on the other loop runs every trial again
    assert len({trial_hash(a), trial_hash(a, "python"), trial_hash(a, "compiled")}) == 3


def test_the_engine_option_runs_the_sweeps_trials_on_that_loop(tmp_path: Path) -> None:
    """``spacebot sweep --engine python``: every trial on the Python reference, keyed apart from the compiled ones."""
    from spacebot.sim.trial import load_trial

    task = run_trial_task(to_dict(with_overrides(ideal_config(), {"duration_s": 0.1})), METRICS, True, "python")
    log = tmp_path / "trial.npz"
    log.write_bytes(task["log_npz"])
    assert task["status"] == "ok" and load_trial(log).meta.engine == "python"
    spec = parse_spec(ONE)
    assert {p.hash for p in spec.points("python")}.isdisjoint(p.hash for p in spec.points())
    assert [p.config_data for p in spec.points("python")] == [p.config_data for p in spec.points()]


def test_base_config_is_read_relative_to_the_spec_file(tmp_path: Path) -> None:
    (tmp_path / "conf").mkdir()
    (tmp_path / "conf" / "base.toml").write_text("duration_s = 4.0\n[sensors]\npreset = 'lab'\n")
    (tmp_path / "study.toml").write_text(
        'base_config = "conf/base.toml"\n[base]\ncontroller.kind = "rigid"\n[grid]\ncontroller.D_q = [0.5, 2]\n'
    )
    spec = load_spec(tmp_path / "study.toml")
    assert (spec.name, spec.base.duration_s, spec.base.sensors.preset) == ("study", 4.0, "lab")
    assert spec.base.controller.kind == "rigid" and spec.metrics == METRIC_NAMES
    assert [p.params["controller.D_q"] for p in spec.points()] == [0.5, 2.0]
    assert spec.plot is not None and (spec.plot.x, spec.plot.y) == ("controller.D_q", None)


# ---------------------------------------------------------------------------------------------------
# The task and the table


def test_a_trial_that_raises_or_diverges_is_a_failed_row() -> None:
    ok = run_trial_task(to_dict(with_overrides(ideal_config(), {"duration_s": 0.3})), METRICS)
    assert ok["status"] == "ok" and ok["error"] is None and np.isfinite(ok[METRICS[0]])
    diverged = run_trial_task(to_dict(with_overrides(ideal_config(), DIVERGES)), METRICS, keep_log=True)
    assert diverged["status"] == "failed" and diverged["error"].startswith("TrialDiverged: ")
    assert all(np.isnan(diverged[m]) for m in METRICS)
    assert diverged["log_npz"] and diverged["wall_s"] > 0
    missing = run_trial_task({**to_dict(ideal_config()), "robot": "no/such/robot.urdf"}, METRICS)
    assert (
        missing["status"] == "failed" and "URDFError" in missing["error"] and "no/such/robot.urdf" in missing["error"]
    )


def test_rows_are_written_once_and_the_latest_row_of_a_hash_wins(tmp_path: Path) -> None:
    def row(h: str, status: str) -> dict[str, Any]:
        return {"trial": 0, "hash": h, "status": status, "error": None if status == "ok" else "boom"}

    first = PartWriter(tmp_path, set(), flush_s=3600.0)
    assert first.add(row("a", "failed")) and not first.add(row("a", "failed"))  # a hash once per run
    first.flush()
    assert list(read_results(tmp_path)["status"]) == ["failed"]
    PartWriter(tmp_path, set(), flush_s=0.0).add(row("a", "ok"))  # a retry, written at once (flush_s = 0)
    assert list(read_results(tmp_path)["status"]) == ["ok"]


# ---------------------------------------------------------------------------------------------------
# On a cluster


@pytest.mark.slow
def test_a_small_sweep_on_two_workers(two_worker_run: tuple[pd.DataFrame, Path]) -> None:
    table, out = two_worker_run
    assert len(table) == 8 and table["hash"].is_unique and (table["status"] == "ok").all()
    assert list(table["trial"]) == list(range(8)) and table.attrs["ran"] == 8 and table.attrs["skipped"] == 0
    assert table["worker"].nunique() == 2 and (table["wall_s"] > 0).all()
    assert {"controller.D_c", "estimator.cutoff_hz", "sensors.seed", *METRICS} <= set(table.columns)
    assert table.groupby("sensors.seed")[METRICS[1]].mean().nunique() == 2  # the noise seed matters
    # A row is what the trial gives when run here, directly, from the row's parameters.
    row = table.iloc[5]
    params = {k: row[k].item() if hasattr(row[k], "item") else row[k] for k in parse_spec(SPEC).axes}
    config = with_overrides(parse_spec(SPEC).base, params)
    assert trial_hash(config) == row["hash"]
    direct = trial_metrics(run_trial(config)).as_dict()
    assert [direct[m] for m in METRICS] == [row[m] for m in METRICS]
    # On disk: the consolidated table, the CSV and the spec.
    pd.testing.assert_frame_equal(read_results(out), table, check_like=True)
    assert len(pd.read_csv(out / "results.csv")) == 8 and json.loads((out / "spec.json").read_text())["n_trials"] == 8
    assert not list((out / "results").glob("*.parquet"))  # parts were merged


@pytest.mark.slow
def test_same_metrics_with_one_worker_as_with_two(two_worker_run: tuple[pd.DataFrame, Path], tmp_path: Path) -> None:
    one = run_sweep(SPEC, tmp_path, workers=1, progress=False)  # the default path: a LocalCluster of its own
    assert one["worker"].nunique() == 1
    pd.testing.assert_frame_equal(_metrics(one), _metrics(two_worker_run[0]))


@pytest.mark.slow
def test_resume_after_an_interrupted_run(client: Any, tmp_path: Path) -> None:
    finished: list[dict[str, Any]] = []

    def ctrl_c_after_three(row: dict[str, Any]) -> None:
        finished.append(row)
        if len(finished) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(SPEC, tmp_path, client=client, progress=False, flush_s=3600.0, on_result=ctrl_c_after_three)
    on_disk = read_results(tmp_path)
    assert sorted(on_disk["hash"]) == sorted(r["hash"] for r in finished)  # every finished row, only those

    def appended_as_finished(row: dict[str, Any]) -> None:
        assert row["hash"] in set(read_results(tmp_path)["hash"])  # flush_s = 0: on disk at once

    table = run_sweep(SPEC, tmp_path, client=client, progress=False, flush_s=0.0, on_result=appended_as_finished)
    assert (table.attrs["skipped"], table.attrs["ran"], len(table)) == (3, 5, 8)
    assert table["hash"].is_unique and (table["status"] == "ok").all()
    before = on_disk.set_index("hash")["finished_at"]
    assert (table.set_index("hash").loc[before.index, "finished_at"] == before).all()  # not rerun
    again = run_sweep(SPEC, tmp_path, client=client, progress=False)
    assert (again.attrs["ran"], again.attrs["skipped"]) == (0, 8)


@pytest.mark.slow
def test_failed_rows_are_kept_and_retried_on_request(client: Any, tmp_path: Path) -> None:
    spec = _spec(grid={"controller": {"D_c": [1.0, DIVERGES["controller.D_c"]]}},
                 base={"duration_s": 0.3, "controller": {"max_command_radps": 1e9, "null_space": "paper"},
                       "servo": {"model": "ideal"}},
                 random={}, keep_logs=True)  # fmt: skip
    table = run_sweep(spec, tmp_path, client=client, progress=False)
    assert list(table["status"]) == ["ok", "failed"] and table.attrs["failed"] == 1
    assert table.loc[1, "error"].startswith("TrialDiverged") and np.isnan(table.loc[1, METRICS[0]])
    assert (
        not load_trial(tmp_path / table.loc[1, "log"]).complete and load_trial(tmp_path / table.loc[0, "log"]).complete
    )
    assert run_sweep(spec, tmp_path, client=client, progress=False).attrs["ran"] == 0
    retried = run_sweep(spec, tmp_path, client=client, progress=False, retry_failed=True)
    assert (retried.attrs["ran"], len(retried), retried["hash"].is_unique) == (1, 2, True)


def test_sweep_plot_heat_map_and_line(two_worker_run: tuple[pd.DataFrame, Path], tmp_path: Path) -> None:
    table, out = two_worker_run
    fig = sweep_plot(out, x="controller.D_c", y="estimator.cutoff_hz", metric=METRICS[1])
    cells = fig.axes[0].images[0].get_array()
    means = table.groupby(["estimator.cutoff_hz", "controller.D_c"])[METRICS[1]].mean()
    assert cells.shape == (2, 2)
    assert np.allclose(cells, means.unstack().to_numpy())  # rows: cutoff ascending, columns: D_c ascending
    logged = sweep_plot(table, x="controller.D_c", y="estimator.cutoff_hz", metric=METRICS[1], log=True)
    assert type(logged.axes[0].images[0].norm).__name__ == "LogNorm"
    png = tmp_path / "heat.png"
    args = ["sweep-plot", str(out), "--x", "controller.D_c", "--y", "estimator.cutoff_hz", "--metric", METRICS[1]]
    assert main([*args, "--out", str(png)]) == 0 and png.stat().st_size > 5000
    assert main(["sweep-plot", str(out), "--x", "estimator.cutoff_hz", "--metric", METRICS[0]]) == 0
    assert (out / f"{METRICS[0]}_vs_estimator.cutoff_hz.png").stat().st_size > 5000
    line = sweep_plot(table, x="estimator.cutoff_hz", metric=METRICS[0])
    assert np.allclose(line.axes[0].lines[-1].get_ydata(), table.groupby("estimator.cutoff_hz")[METRICS[0]].mean())


def test_sweep_plot_names_the_columns_that_exist(two_worker_run: tuple[pd.DataFrame, Path], capsys: Any) -> None:
    assert main(["sweep-plot", str(two_worker_run[1]), "--x", "controller.Dc", "--metric", METRICS[0]]) == 2
    err = capsys.readouterr().err
    assert "controller.Dc" in err and "did you mean controller.D_c" in err


@pytest.mark.slow
def test_a_worker_killed_mid_sweep_costs_no_row(client: Any, tmp_path: Path) -> None:
    # 32 trials, enough that many are still queued when the first row arrives, whichever engine runs them.
    spec = _spec(base={"duration_s": 1.0, "sensors": {"preset": "lab"}},
                 random={"seed": 1, "sensors": {"seed": {"random": 8}}})  # fmt: skip
    pids = client.run(os.getpid)  # {worker address: its process id}
    before = set(pids)
    killed: list[str] = []
    in_flight: list[str] = []  # the hashes (16 hex digits) of the trials on the killed worker

    def kill_a_busy_worker(row: dict[str, Any]) -> None:
        if killed:
            return
        busy = {addr: keys for addr, keys in client.processing().items() if keys}
        assert busy, "no trial was running when the test meant to kill its worker"
        addr, keys = next(iter(busy.items()))
        os.kill(pids[addr], signal.SIGKILL)  # the worker process dies mid-trial
        killed.append(addr)
        in_flight.extend(key.split("-")[2] for key in keys)

    table = run_sweep(spec, tmp_path, client=client, progress=False, on_result=kill_a_busy_worker)
    assert killed and killed[0] in before
    assert len(table) == 32 and table["hash"].is_unique and (table["status"] == "ok").all()
    assert len(read_results(tmp_path)) == 32
    assert killed[0] not in client.scheduler_info()["workers"]
    rerun = table[table["hash"].str[:16].isin(in_flight)]
    assert len(rerun) == len(in_flight) >= 1 and (rerun["worker"] != killed[0]).any()  # rescheduled elsewhere


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.slow
def test_sweep_against_a_separately_started_cluster(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    address = f"tcp://127.0.0.1:{_free_port()}"
    spec = tmp_path / "tiny.toml"
    spec.write_text(
        'metrics = ["residual_tip_rms_m"]\n[base]\nduration_s = 0.2\n'
        "[grid]\ncontroller.D_c = [1.0, 5.0]\nestimator.cutoff_hz = [2.0, 5.0]\n"
    )
    dask = [sys.executable, "-m", "dask"]
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                               "--no-dashboard"], **quiet)]  # fmt: skip
    try:
        procs.append(subprocess.Popen([*dask, "worker", address, "--nthreads", "1", "--no-dashboard"], **quiet))
        with distributed.Client(address, timeout=30) as c:
            c.wait_for_workers(1, timeout=60)
            workers = set(c.scheduler_info()["workers"])
        out = tmp_path / "out"
        assert main(["sweep", str(spec), "--out", str(out), "--scheduler", address, "--quiet"]) == 0
        table = read_results(out)
        assert len(table) == 4 and (table["status"] == "ok").all() and set(table["worker"]) == workers
        assert (out / "residual_tip_rms_m_vs_controller.D_c_estimator.cutoff_hz.png").stat().st_size > 5000
        assert "ran 4 trial(s) (0 failed)" in capsys.readouterr().out
    finally:
        for proc in reversed(procs):
            proc.terminate()
        deadline = time.monotonic() + 20
        for proc in reversed(procs):
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def test_shipped_study_is_a_hundred_paper_trials(capsys: pytest.CaptureFixture[str]) -> None:
    path = EXAMPLES / "gains_sweep.toml"
    spec = load_spec(path)
    assert spec.n_trials == 100 and spec.base.duration_s == 10.0 and spec.plot is not None
    assert main(["sweep", str(path), "--dry-run"]) == 0
    assert "valid: 100 distinct trials" in capsys.readouterr().out


@pytest.mark.parametrize("command", ["sweep", "sweep-plot"])
def test_help(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    assert info.value.code == 0 and "usage: spacebot" in capsys.readouterr().out


def test_base_starts_from_the_robots_defaults() -> None:
    """A sweep over a servicer starts from that robot's own gains and path, then the spec's keys."""
    from spacebot.analysis.sweep import parse_spec
    from spacebot.sim.setup import default_config

    spec = parse_spec({"base": {"robot": "orbit-panda", "duration_s": 2.0}, "grid": {"controller.D_q": [0.5, 1.0]}})
    expected = with_overrides(default_config("orbit-panda"), {"duration_s": 2.0})
    assert spec.base == expected
    assert spec.base.controller.D_c != ideal_config().controller.D_c  # the servicer's gain, not the paper's


# ---------------------------------------------------------------------------------------------------
# Resume trusts contents, not names

ONE = {"name": "one", "base": {"duration_s": 0.3}, "grid": {"controller.D_c": [2.0]}, "metrics": METRICS}
"""One 0.3 s trial of the paper's robot."""


def _robot_copy(tmp_path: Path) -> Path:
    from spacebot.model.registry import robot_path

    urdf = robot_path("paper")
    for f in (urdf, urdf.with_name("paper_robot.spacebot.json")):
        (tmp_path / f.name).write_bytes(f.read_bytes())
    return tmp_path / urdf.name


def _set_stiffness(urdf: Path, k: float) -> None:
    companion = urdf.with_name("paper_robot.spacebot.json")
    doc = json.loads(companion.read_text())
    doc["passive_joints"]["appendage_joint"]["stiffness_nm_per_rad"] = k
    companion.write_text(json.dumps(doc, indent=2))


def _no_cluster(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("a cluster was started: the check should have come first")

    monkeypatch.setattr("spacebot.analysis.sweep.runner.dask_client", refuse)


def test_the_key_changes_with_the_robot_files_and_the_version(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    urdf = _robot_copy(tmp_path)
    spec = {**ONE, "base": {**ONE["base"], "robot": str(urdf)}}
    before = [p.hash for p in parse_spec(spec).points()]
    _set_stiffness(urdf, 0.6)
    edited_companion = [p.hash for p in parse_spec(spec).points()]
    _set_stiffness(urdf, 0.556)
    urdf.write_text(urdf.read_text().replace('mass value="', 'mass  value="', 1))  # one byte more
    edited_urdf = [p.hash for p in parse_spec(spec).points()]
    monkeypatch.setattr("spacebot.analysis.sweep.spec.__version__", "0.0.0+other")
    other_version = [p.hash for p in parse_spec(spec).points()]
    assert len({before[0], edited_companion[0], edited_urdf[0], other_version[0]}) == 4


def test_a_rerun_after_editing_the_robot_runs_its_trials_again(client: Any, tmp_path: Path) -> None:
    urdf = _robot_copy(tmp_path)
    spec = {**ONE, "base": {**ONE["base"], "robot": str(urdf)}}
    first = run_sweep(spec, tmp_path / "out", client=client, progress=False)
    assert run_sweep(spec, tmp_path / "out", client=client, progress=False).attrs["skipped"] == 1
    _set_stiffness(urdf, 2 * 0.556)  # a stiffer appendage: another trial
    again = run_sweep(spec, tmp_path / "out", client=client, progress=False)
    assert (again.attrs["ran"], again.attrs["skipped"], len(again)) == (1, 0, 1)
    assert again.loc[0, "hash"] != first.loc[0, "hash"]
    assert again.loc[0, METRICS[0]] != first.loc[0, METRICS[0]]  # and it moves differently


def test_another_spec_into_the_same_folder_is_refused_and_force_sets_the_old_aside(
    client: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    first = run_sweep(ONE, tmp_path, client=client, progress=False)
    other = {**ONE, "name": "other", "grid": {"controller.D_c": [3.0]}}
    with monkeypatch.context() as m:
        _no_cluster(m)
        with pytest.raises(OutputPathError, match=r"another sweep spec \('one'; it differs in .*grid") as info:
            run_sweep(other, tmp_path, progress=False)
        assert "--out" in str(info.value) and "--force" in str(info.value)
    pd.testing.assert_frame_equal(read_results(tmp_path), first)  # untouched
    assert json.loads((tmp_path / "spec.json").read_text())["name"] == "one"
    forced = run_sweep(other, tmp_path, client=client, progress=False, force=True)
    assert list(forced["controller.D_c"]) == [3.0] and list(read_results(tmp_path)["controller.D_c"]) == [3.0]
    (aside,) = tmp_path.glob("previous-*")
    assert list(read_results(aside)["hash"]) == list(first["hash"])  # set aside, not lost
    assert json.loads((aside / "spec.json").read_text())["name"] == "one"


def test_a_corrupt_table_or_part_is_skipped_with_a_warning_and_its_trials_rerun(
    client: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from spacebot.analysis.sweep import SweepWarning

    spec = {**ONE, "grid": {"controller.D_c": [1.0, 2.0]}}
    first = run_sweep(spec, tmp_path, client=client, progress=False)
    table = tmp_path / "results.parquet"
    table.write_bytes(table.read_bytes()[:100])  # truncated
    (tmp_path / "results" / "part-0-junk.parquet").write_bytes(b"not parquet")
    with pytest.warns(SweepWarning) as caught:
        assert len(read_results(tmp_path)) == 0
    assert {Path(str(w.message).split(" cannot be read")[0]).name for w in caught} == {
        "results.parquet",
        "part-0-junk.parquet",
    }
    assert main(["sweep-plot", str(tmp_path), "--x", "controller.D_c", "--metric", METRICS[0]]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "ArrowInvalid" not in err.split("spacebot: error:")[-1]
    assert err.count("spacebot: warning:") == 2 and "results table is empty" in err
    with pytest.warns(SweepWarning) as rerun:
        again = run_sweep(spec, tmp_path, client=client, progress=False)
    assert len(rerun) == 2  # once per damaged file
    assert (again.attrs["ran"], again.attrs["skipped"]) == (2, 0)
    pd.testing.assert_frame_equal(_metrics(again), _metrics(first))
    assert (tmp_path / "results.parquet.corrupt").is_file()  # kept for a look, no longer read
    assert (tmp_path / "results" / "part-0-junk.parquet.corrupt").is_file()


def test_sigterm_keeps_every_finished_row(client: Any, tmp_path: Path) -> None:
    finished: list[dict[str, Any]] = []

    def terminated_after_two(row: dict[str, Any]) -> None:
        finished.append(row)
        if len(finished) == 2:
            os.kill(os.getpid(), signal.SIGTERM)

    with pytest.raises(KeyboardInterrupt):
        run_sweep(SPEC, tmp_path, client=client, progress=False, flush_s=3600.0, on_result=terminated_after_two)
    assert sorted(read_results(tmp_path)["hash"]) == sorted(r["hash"] for r in finished)
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the sweep's handler is gone


def test_a_read_only_results_folder_is_refused_before_any_trial(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The probe file decides (as root, chmod does not make a folder read-only)."""
    import tempfile

    real = tempfile.NamedTemporaryFile

    def read_only_results(*args: Any, dir: Any = None, **kwargs: Any) -> Any:
        if Path(dir).name == "results":
            raise PermissionError(13, "Permission denied")
        return real(*args, dir=dir, **kwargs)

    _no_cluster(monkeypatch)
    monkeypatch.setattr("spacebot.analysis.sweep.store.tempfile.NamedTemporaryFile", read_only_results)
    spec_file = tmp_path / "one.toml"
    spec_file.write_text('[base]\nduration_s = 0.3\n[grid]\n"controller.D_c" = [2.0]\n')
    assert main(["sweep", str(spec_file), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    (line,) = [x for x in err.splitlines() if x.startswith("spacebot: error:")]
    assert "Traceback" not in err and str(tmp_path / "out" / "results") in line and "Permission denied" in line


def test_a_row_with_an_undefined_requested_metric_says_so() -> None:
    """A trial shorter than t_f has no 'after t_f' metrics: its row is not ok, and says which and why."""
    config = with_overrides(ideal_config(), {"duration_s": 0.5})
    assert config.trajectory.duration_s > config.duration_s
    row = run_trial_task(to_dict(config), ["residual_tip_rms_m", "goal_max_distance_after_m"])
    assert row["status"] == "undefined" and np.isnan(row["goal_max_distance_after_m"])
    assert np.isfinite(row["residual_tip_rms_m"])
    assert "goal_max_distance_after_m undefined" in row["error"] and "residual_tip_rms_m" not in row["error"]
    assert run_trial_task(to_dict(config), ["residual_tip_rms_m"])["status"] == "ok"  # only what was asked


def test_the_plot_uses_every_trial_with_a_value_of_its_metric() -> None:
    """A row 'undefined' for another metric still has this one; a failed row or a NaN value is left out."""
    table = pd.DataFrame(
        {
            "trial": [0, 1, 2, 3],
            "hash": ["a", "b", "c", "d"],
            "controller.D_c": [1.0, 1.0, 2.0, 2.0],
            "m": [1.0, 3.0, 5.0, math.nan],
            "status": ["ok", "undefined", "failed", "undefined"],
            "error": [None, "other undefined", "boom", "m undefined"],
        }
    )
    fig = sweep_plot(table, x="controller.D_c", metric="m")
    trials, mean = fig.axes[0].lines  # the trials' dots, then the line of their means
    assert sorted(trials.get_ydata()) == [1.0, 3.0]
    assert list(mean.get_xdata()) == [1.0, 2.0]
    assert mean.get_ydata()[0] == 2.0 and math.isnan(mean.get_ydata()[1])  # mean of 1 and 3; none at D_c = 2
    assert "1 failed, 1 undefined" in fig.axes[0].get_title()
