"""The loop benchmark: µs per control step of every engine on the same trial, and how it scales.

``spacebot bench`` (and ``scripts/bench.py``) times, in one run and on the same trial (the paper's
simultaneous-control experiment as ``spacebot compare`` runs it by default, :func:`spacebot.sim.config.robot_config`
of the paper robot: the beam plant, the velocity-loop servo, the lab sensors; 10 s at 500 Hz by default):

- ``compiled``: the C++ loop called from Python, 100 steps per call (``compiled_1``: 1 step per call);
- ``compiled_run_trial``: :func:`spacebot.sim.run.run_trial` on the compiled engine end to end, setup
  (models, noise table, log buffers) and the :class:`~spacebot.sim.trial.Trial` it returns included;
- ``python``: the readable reference loop of :mod:`spacebot.sim.loop`;
- ``cpp``: a standalone C++ executable of the same loop (``spacebot/sim/_loop/bench_main.cpp`` around
  the same ``loop.hpp``), built here with CMake into a build folder against the same headers, fed
  the same trial (models, gains, noise table) through a spec file.

Each figure is the median over repeats of a whole trial's wall time divided by its control steps
(setup excluded, except for ``compiled_run_trial``: the models, the noise table and the log buffers are
made before the clock starts).
The repeats are rounds in which every engine runs once, the standalone loop just before and just
after the others; the ratios to the C++ loop are the medians of each round's ratio, so that a
shared machine's drifting speed (which moves all engines alike within a second or two) cancels.
It also reports the real-time factor (of the loop and of ``run_trial`` end to end, and their ratio), where
the end-to-end time goes (:func:`run_trial_parts`), the phase breakdown (sense, dynamics, control law, plant)
of the C++ loop and of the Python loop, and the cost for robots whose appendage is a chain of
1, 2 and 4 virtual joints (:func:`spacebot.model.urdf.chain_robot`).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spacebot.analysis.metrics import experiment_description
from spacebot.errors import SpacebotError
from spacebot.files import write_text_atomic
from spacebot.model.robot import SpaceRobot, load_robot
from spacebot.model.urdf import chain_robot
from spacebot.model.urdf import chain_stiffness_factor as chain_stiffness_factor  # re-exported
from spacebot.sim.config import TrialConfig, idealised_paper_law, robot_config, with_overrides
from spacebot.sim.setup import plant_robot

LOOP_SOURCES = Path(__file__).resolve().parents[1] / "sim" / "_loop"
"""The C++ sources of the compiled loop (and its CMake project)."""

PHASES = ("sense", "dynamics", "law", "plant")
"""The phases of one control step: kinematics for the log + sensors + estimator; the controller's
model (H, c, J, Schur complement, eq. 6-11); the control law (eq. 17, 18, 25); the plant (RK4, eq. 4-5)."""


# --------------------------------------------------------------------------------------------------
# Timing


def _median(values: list[float]) -> float:
    return float(statistics.median(values))


def time_python(config: TrialConfig, robot: SpaceRobot, repeats: int) -> list[float]:
    """µs per control step of the Python engine, one value per repeat of the whole trial."""
    from spacebot.sim.build import build_trial
    from spacebot.sim.loop import run_python

    out = []
    for _ in range(repeats):
        s = build_trial(config, robot, "python")
        start = time.perf_counter()
        run_python(s, None, None)
        out.append((time.perf_counter() - start) * 1e6 / config.n_steps)
    return out


def time_compiled(config: TrialConfig, robot: SpaceRobot, repeats: int, steps_per_call: int) -> list[float]:
    """µs per control step of the compiled engine called from Python, ``steps_per_call`` steps per call."""
    from spacebot.sim.build import build_trial
    from spacebot.sim.engine import CompiledLoop

    s = build_trial(config, robot, "compiled")
    loop = CompiledLoop(s)
    n = s.n_rows
    out = []
    for _ in range(repeats):
        loop.reset()
        run = loop.run
        start = time.perf_counter()
        if steps_per_call == 1:
            for k in range(1, n + 1):
                run(k)
        else:
            k = 0
            while k < n:
                k = run(k + steps_per_call)
        out.append((time.perf_counter() - start) * 1e6 / config.n_steps)
        if loop.diverged_at >= 0:
            raise SpacebotError(f"the benchmark trial diverged at step {loop.diverged_at}")
    return out


def time_run_trial(config: TrialConfig, robot: SpaceRobot, repeats: int) -> list[float]:
    """µs per control step of ``run_trial(engine="compiled")`` end to end: the setup, the loop and the returned trial."""
    from spacebot.sim.run import run_trial

    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        run_trial(config, engine="compiled", robot=robot)
        out.append((time.perf_counter() - start) * 1e6 / config.n_steps)
    return out


def run_trial_parts(config: TrialConfig, robot: SpaceRobot) -> dict[str, float]:
    """Where one ``run_trial(engine="compiled")`` spends its time [ms], the steps it takes timed one by one: ``setup``
    (:func:`~spacebot.sim.build.build_trial`), ``loop`` (:func:`~spacebot.sim.engine.run_compiled`: the spec, the
    C++ loop) and ``trial`` (the :class:`~spacebot.sim.trial.Trial` made from the log)."""
    from spacebot.sim.build import build_trial
    from spacebot.sim.engine import run_compiled

    times = [time.perf_counter()]
    s = build_trial(config, robot, "compiled")
    times.append(time.perf_counter())
    run_compiled(s, None, None)
    times.append(time.perf_counter())
    s.trial()
    times.append(time.perf_counter())
    return {name: (b - a) * 1e3 for name, a, b in zip(("setup", "loop", "trial"), times, times[1:], strict=False)}


def compiled_phases(config: TrialConfig, robot: SpaceRobot) -> dict[str, float]:
    """µs per control step of each phase of the compiled loop (one profiled trial)."""
    from spacebot.sim.build import build_trial
    from spacebot.sim.engine import CompiledLoop

    s = build_trial(config, robot, "compiled")
    loop = CompiledLoop(s)
    loop.profile = True
    loop.run(s.n_rows)
    return {name: ns / 1e3 / config.n_steps for name, ns in loop.phase_ns.items()}


@contextmanager
def _timed_methods(targets: dict[str, tuple[Any, str]], totals: dict[str, float]) -> Iterator[None]:
    """Wrap ``getattr(obj, name)`` for each phase to add its wall time to ``totals[phase]`` [s]."""
    saved = []
    for phase, (obj, name) in targets.items():
        original = getattr(obj, name)

        def timed(*args: Any, _f: Callable[..., Any] = original, _p: str = phase, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return _f(*args, **kwargs)
            finally:
                totals[_p] += time.perf_counter() - start

        setattr(obj, name, timed)
        saved.append((obj, name))
    try:
        yield
    finally:
        for obj, name in saved:
            delattr(obj, name)  # back to the class's method


def python_phases(config: TrialConfig, robot: SpaceRobot) -> dict[str, float]:
    """µs per control step of each phase of the Python loop (one trial with timed calls).

    ``sense`` is the remainder: the loop's own work (kinematics for the log, sensors, estimator,
    logging) — the trial's time minus the three timed calls.
    """
    from spacebot.sim.build import build_trial
    from spacebot.sim.loop import run_python

    s = build_trial(config, robot, "python")
    totals = dict.fromkeys(PHASES, 0.0)
    targets = {
        "dynamics": (s.controller, "dynamics"),
        "law": (s.controller, "law"),
        "plant": (s.plant, "step"),
    }
    with _timed_methods(targets, totals):
        start = time.perf_counter()
        run_python(s, None, None)
        total = time.perf_counter() - start
    totals["sense"] = total - totals["dynamics"] - totals["law"] - totals["plant"]
    return {name: seconds * 1e6 / config.n_steps for name, seconds in totals.items()}


# --------------------------------------------------------------------------------------------------
# The standalone executable


def _cmeel_prefix() -> str:
    out = subprocess.run([sys.executable, "-m", "cmeel", "cmake"], capture_output=True, text=True, check=False)
    return out.stdout.strip()


def build_standalone(build_dir: Path, log: Callable[[str], None] = print) -> Path:
    """Configure and build ``spacebot_loop_bench`` from :data:`LOOP_SOURCES` with CMake into ``build_dir``.

    Incremental: a second call only rebuilds what changed. Needs cmake, a C++17 compiler and the
    headers (Pinocchio from the pin wheel, Eigen from ``cmeel-eigen``).
    """
    cmake = shutil.which("cmake")
    if cmake is None:
        raise SpacebotError("cmake is not on PATH; install it (pip install cmake, or the system's package)")
    build_dir.mkdir(parents=True, exist_ok=True)
    exe = build_dir / "spacebot_loop_bench"
    configure = [
        cmake,
        "-S",
        str(LOOP_SOURCES),
        "-B",
        str(build_dir),
        "-DCMAKE_BUILD_TYPE=Release",
        "-DSPACEBOT_BUILD_MODULE=OFF",
        "-DSPACEBOT_BUILD_BENCH=ON",
        f"-DPython_EXECUTABLE={sys.executable}",
    ]
    if shutil.which("ninja") and not (build_dir / "CMakeCache.txt").exists():
        configure += ["-G", "Ninja"]
    steps = [configure, [cmake, "--build", str(build_dir), "--parallel", str(os.cpu_count() or 1)]]
    for i, command in enumerate(steps):
        if i == 1 and not exe.exists():
            log(f"building the standalone C++ loop in {build_dir} (about 1-2 minutes) ...")
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            tail = "\n".join((done.stdout + done.stderr).strip().splitlines()[-15:])
            hint = ""
            if "Eigen3" in tail:
                hint = " (the Eigen headers are missing: pip install cmeel-eigen)"
            raise SpacebotError(f"building the standalone loop failed{hint}:\n{tail}")
    if not exe.exists():
        raise SpacebotError(f"the build in {build_dir} made no {exe.name}")
    return exe


def write_spec(spec: Any, path: Path) -> Path:
    """A ``TrialSpec`` in the text form the executable reads (``spec.hpp``: one field a line, round-trip exact)."""
    write_text_atomic(path, spec.to_text())
    return path


def standalone_spec(config: TrialConfig, robot: SpaceRobot, folder: Path) -> Path:
    """Write the trial's spec (the same :func:`spacebot.sim.engine.loop_spec` as the compiled engine's) for the executable."""
    from spacebot.sim.build import build_trial
    from spacebot.sim.engine import loop_spec

    return write_spec(loop_spec(build_trial(config, robot, "compiled")), folder / "spec.txt")


def run_standalone(exe: Path, spec: Path, repeats: int, profile: bool = False) -> dict[str, Any]:
    """Run the executable ``repeats`` times over the trial of ``spec``: its JSON (µs per step per run, phases, final q)."""
    done = subprocess.run(
        [str(exe), str(spec), str(repeats), *(["--profile"] if profile else [])], capture_output=True, text=True
    )
    if done.returncode != 0:
        raise SpacebotError(f"{exe.name} failed: {done.stderr.strip()}")
    result: dict[str, Any] = json.loads(done.stdout)
    if result["diverged_at"] >= 0:
        raise SpacebotError(f"the benchmark trial diverged at step {result['diverged_at']} in {exe.name}")
    return result


# --------------------------------------------------------------------------------------------------
# The benchmark


@dataclass(frozen=True)
class BenchOptions:
    """What ``spacebot bench`` runs.

    Attributes:
        duration_s: the timed trial's length [s] (the paper: 10 s).
        repeats: whole-trial repeats per figure (the median is reported).
        scaling_duration_s: trial length for the virtual-joint scaling [s].
        chain_joints: the numbers of virtual joints of the scaling robots.
        cpp: build and time the standalone executable.
        build_dir: where CMake builds it (kept between runs: a rebuild is incremental).
    """

    duration_s: float = 10.0
    repeats: int = 11
    scaling_duration_s: float = 2.0
    chain_joints: tuple[int, ...] = (1, 2, 4)
    cpp: bool = True
    build_dir: Path = field(default_factory=lambda: Path("build") / "bench")


QUICK = BenchOptions(duration_s=0.2, repeats=1, scaling_duration_s=0.1)
"""A run-through in a few seconds (``--quick``): the same keys, figures not meaningful."""


def _trial_config(duration_s: float) -> TrialConfig:
    """The paper's experiment (``spacebot compare``'s default), ``duration_s`` long."""
    return with_overrides(robot_config("paper"), {"duration_s": duration_s})


def run_bench(options: BenchOptions = BenchOptions(), log: Callable[[str], None] = print) -> dict[str, Any]:
    """Time every engine on the same trial; the figures as a JSON-ready document."""
    from spacebot.sim.engine import compiled_available, load_core

    if not compiled_available():
        load_core()  # raises, saying how to build it
    core = load_core()
    robot = load_robot()
    config = _trial_config(options.duration_s)
    reps = options.repeats
    exe, cpp_error = None, None
    if options.cpp:
        try:
            exe = build_standalone(options.build_dir, log)
        except SpacebotError as exc:
            cpp_error = str(exc)
            log(f"standalone C++ loop unavailable: {exc}")
    compiled_100: list[float] = []
    compiled_1: list[float] = []
    run_trial_runs: list[float] = []
    python: list[float] = []
    cpp_runs: list[float] = []
    cpp: dict[str, Any] | None = None
    inner = 3  # trials per round for the fast engines (their median); the Python engine runs one
    # the first trial of a process warms the imports and caches: not timed
    time_python(_trial_config(0.1), robot, 1)
    log(f"timing the engines in {reps} interleaved rounds on a {options.duration_s:g} s trial ...")
    with tempfile.TemporaryDirectory() as tmp:
        spec = standalone_spec(config, robot, Path(tmp)) if exe else None
        for _ in range(reps):
            # the standalone loop is timed just before and just after the others: on a shared machine
            # the speed drifts, and a round's ratios compare engines timed within a second or two
            before = _median(run_standalone(exe, spec, inner)["us_per_step"]) if exe and spec else math.nan
            compiled_100.append(_median(time_compiled(config, robot, inner, 100)))
            compiled_1.append(_median(time_compiled(config, robot, inner, 1)))
            run_trial_runs.append(_median(time_run_trial(config, robot, inner)))
            python += time_python(config, robot, 1)
            if exe and spec:
                after = _median(run_standalone(exe, spec, inner)["us_per_step"])
                cpp_runs.append(0.5 * (before + after))
        if exe and spec:
            profiled = run_standalone(exe, spec, 1, profile=True)
            cpp = {
                "us_per_step": cpp_runs,
                "phases": profiled["phase_us_per_step"],
                "final_q": profiled["final_q"],
                "source_hash": profiled["source_hash"],
            }
    us_compiled, us_compiled_1, us_python = _median(compiled_100), _median(compiled_1), _median(python)
    us_run_trial = _median(run_trial_runs)
    us_cpp = _median(cpp["us_per_step"]) if cpp else None
    us: dict[str, float | None] = {
        "compiled": us_compiled,
        "compiled_1": us_compiled_1,
        "compiled_run_trial": us_run_trial,
        "python": us_python,
        "cpp": us_cpp,
    }
    dt_us = config.control_period_s * 1e6
    parts = [run_trial_parts(config, robot) for _ in range(max(1, min(reps, 5)))]
    end_to_end_ms = {name: _median([p[name] for p in parts]) for name in parts[0]}
    phases = {"compiled": compiled_phases(config, robot), "python": python_phases(config, robot)}
    if cpp:
        phases["cpp"] = cpp["phases"]
    log("timing the scaling with the number of virtual joints ...")
    scaling = _scaling(options, robot)
    ratios: dict[str, float | None] = {  # the median over rounds of each round's ratio (see above)
        "compiled/cpp": _round_ratio(compiled_100, cpp_runs),
        "compiled_1/cpp": _round_ratio(compiled_1, cpp_runs),
        "compiled_run_trial/cpp": _round_ratio(run_trial_runs, cpp_runs),
        "python/cpp": _round_ratio(python, cpp_runs),
        "python/compiled": _round_ratio(python, compiled_100),
        "compiled_run_trial/compiled": _round_ratio(run_trial_runs, compiled_100),
    }
    return {
        "trial": {
            "controller": config.controller.kind,
            "duration_s": config.duration_s,
            "control_period_s": config.control_period_s,
            "n_steps": config.n_steps,
            "nv": plant_robot(config, robot).model.nv,
            "experiment": experiment_description(config, robot),
            "integrator": f"RK4 on the manifold, {config.substeps} step(s) per period",
        },
        "repeats": reps,
        "us_per_step": us,
        "us_per_step_all": {
            "compiled": compiled_100,
            "compiled_1": compiled_1,
            "compiled_run_trial": run_trial_runs,
            "python": python,
        }
        | ({"cpp": cpp["us_per_step"]} if cpp else {}),
        "ratios": ratios,
        "realtime_factor": {
            "compiled": dt_us / us_compiled,
            "python": dt_us / us_python,
            "cpp": dt_us / us_cpp if us_cpp else None,
            "compiled_run_trial": dt_us / us_run_trial,
        },
        "run_trial_ms": end_to_end_ms,
        "phases_us_per_step": phases,
        "scaling": scaling,
        "cpp_error": cpp_error,
        "cpp_final_state_matches": (
            bool(np.allclose(cpp["final_q"], _final_q(config, robot), rtol=0, atol=1e-9)) if cpp else None
        ),
        "cpp_built_from_the_extension_sources": cpp["source_hash"] == core.SOURCE_HASH if cpp else None,
        "cores": os.cpu_count(),
        "machine": {
            "python": sys.version.split()[0],
            "pinocchio_headers": core.PINOCCHIO_VERSION,
            "eigen": core.EIGEN_VERSION,
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        },
    }


def _round_ratio(numerator: list[float], denominator: list[float]) -> float | None:
    """The median over rounds of numerator[i] / denominator[i] (None without a denominator)."""
    if not denominator:
        return None
    return _median([a / b for a, b in zip(numerator, denominator, strict=True)])


def _final_q(config: TrialConfig, robot: SpaceRobot) -> np.ndarray:
    from spacebot.sim.run import run_trial

    return run_trial(config, engine="compiled", robot=robot).q[-1]


def _scaling(options: BenchOptions, paper: SpaceRobot) -> list[dict[str, Any]]:
    # each robot is its own plant here (the idealised case): the chains' cost grows with their joints
    config = with_overrides(idealised_paper_law(), {"duration_s": options.scaling_duration_s})
    reps = max(1, min(options.repeats, 3))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        robots = [("paper robot", paper)] + [
            (f"{n} virtual joint{'s' if n > 1 else ''}", chain_robot(n, Path(tmp))) for n in options.chain_joints
        ]
        for label, robot in robots:
            rows.append(
                {
                    "robot": label,
                    "n_app": robot.n_app,
                    "nv": robot.model.nv,
                    "compiled": _median(time_compiled(config, robot, reps, 100)),
                    "python": _median(time_python(config, robot, reps)),
                }
            )
    return rows


def format_report(doc: dict[str, Any]) -> str:
    """The benchmark as the tables ``spacebot bench`` prints."""
    us, ratio = doc["us_per_step"], doc["ratios"]
    cpp = us["cpp"]
    trial = doc["trial"]

    def x(value: float | None) -> str:
        return f"{value:.2f}" if value is not None and math.isfinite(value) else "-"

    lines = [
        f"spacebot bench: {trial['controller']} trial, {trial['duration_s']:g} s at "
        f"{1 / trial['control_period_s']:g} Hz ({trial['n_steps']} steps), nv = {trial['nv']}, "
        f"{trial['integrator']}; median of {doc['repeats']} trials; {doc['cores']} cores",
        trial.get("experiment", ""),
        "",
        "| implementation | µs per control step | × the C++ loop | real time × |",
        "|---|---|---|---|",
    ]
    dt_us = trial["control_period_s"] * 1e6
    rows = [
        ("standalone C++ executable (same loop.hpp)", cpp, 1.0 if cpp else None),
        ("compiled engine from Python, 100 steps per call", us["compiled"], ratio["compiled/cpp"]),
        ("compiled engine from Python, 1 step per call", us["compiled_1"], ratio["compiled_1/cpp"]),
        ("run_trial(engine='compiled') end to end", us["compiled_run_trial"], ratio["compiled_run_trial/cpp"]),
        ("Python engine (the reference)", us["python"], ratio["python/cpp"]),
    ]
    for label, value, times_cpp in rows:
        if value is None:
            lines.append(f"| {label} | (not built: {doc['cpp_error'] or 'skipped'}) | - | - |")
            continue
        lines.append(f"| {label} | {value:.1f} | {x(times_cpp)} | {dt_us / value:.0f} |")
    lines += ["", "(× the C++ loop: the median over rounds of each round's ratio; a round times the standalone "
              "loop just before and after the others)"]  # fmt: skip
    rt, loop_rt = doc["realtime_factor"]["compiled_run_trial"], doc["realtime_factor"]["compiled"]
    per_step = ratio["compiled_run_trial/compiled"]
    parts = ", ".join(f"{name} {ms:.1f} ms" for name, ms in doc["run_trial_ms"].items())
    lines += [
        "",
        f"run_trial(engine='compiled') end to end: {rt:.0f}x real time, the loop alone {loop_rt:.0f}x: end to end "
        f"runs at {100 / per_step:.0f} % of the loop's speed (the median over rounds of each round's ratio)",
        f"one run_trial: {parts}",
        "",
    ]
    lines += ["phases, µs per control step:", "", "| engine | " + " | ".join(PHASES) + " |", "|---" * 5 + "|"]
    for engine, phases in doc["phases_us_per_step"].items():
        lines.append(f"| {engine} | " + " | ".join(f"{phases[p]:.1f}" for p in PHASES) + " |")
    lines += ["", "scaling with the virtual joints (µs per control step):", ""]
    lines += ["| robot | nv | compiled | python | python/compiled |", "|---|---|---|---|---|"]
    for row in doc["scaling"]:
        lines.append(
            f"| {row['robot']} | {row['nv']} | {row['compiled']:.1f} | {row['python']:.1f} | "
            f"{row['python'] / row['compiled']:.1f} |"
        )
    return "\n".join(lines)
