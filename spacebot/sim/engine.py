"""The compiled engine: the 500 Hz loop of :mod:`spacebot.sim.loop` in C++, on Pinocchio's C++ API.

``run_trial(config, engine="compiled")`` runs the same trial as the Python reference loop — the
plant (RK4 on the manifold, prescribed arm acceleration, the passive joint of eq. 5, the servo
with its rate and torque limits), the sensors, the eq. (19) estimator or the model-based observer,
the three control laws (eq. 17, 18, 25) on the controller's own model (model error included), and
the log — in the extension ``spacebot.sim._loop._core`` (sources in ``spacebot/sim/_loop/``, built by
``pip install``).

It runs the paper's robot and the 3-D servicers of :mod:`spacebot.model.registry` alike: the end-point task
is the trial's ``task_rows`` (x, y for the paper; all six rows for the Panda, its angular rows
commanded to zero; the position for the UR5), its damped pseudo-inverse in closed form for one or
two rows and by Cholesky of J Jᵀ + λ² I for more; the F/T sensors read the ``measured`` joints (one
per panel chain, its root), eq. (19) estimates those and the other joints are fed back as zero.
With ``estimator.kind = "observer"`` the C++ loop runs :class:`spacebot.observer.ModalObserver`'s
update (the Kalman filter with the F/T bias state, Ĥ_fm and ĉ_f of the last step as its input, Ĥ_f
re-discretised every step by the matrix exponential), starting from the matrices Python built.
The extension lists what it runs beyond the paper's eq. (19) trial in ``FEATURES``
(:data:`FEATURES`); one built from older sources lacks them, and a trial that needs them runs in
Python until the extension is rebuilt (:func:`compiled_unsupported`).

Python sets the trial up (:func:`spacebot.sim.setup.prepare_trial`): the models, the gains, the filter
coefficients, the desired end-point velocities and the sensor noise table, drawn up front from the
seed (:meth:`spacebot.sim.sensors.SensorSuite.noise_table`), so that both engines consume the very same
noise. :func:`loop_spec` flattens all of it into named float arrays; the C++ loop rebuilds the
Pinocchio models joint by joint from them (same joint order, placements and inertias) and writes
the log rows straight into the log's numpy arrays.

The C++ loop runs :data:`CHUNK_STEPS` steps per call; between calls Python checks for divergence
and Ctrl-C and calls ``progress`` and ``observer`` — the observer once per chunk, with the latest
state (a live viewer only needs its display rate).
"""

from __future__ import annotations

import importlib
import math
import re
from collections.abc import Callable
from types import ModuleType
from typing import Any

import numpy as np

from spacebot.dynamics import POSITION_ROWS
from spacebot.errors import SpacebotError
from spacebot.model.robot import SpaceRobot
from spacebot.sim.setup import TrialSetup
from spacebot.sim.trial import ARRAY_FIELDS, Trial

ENGINES: tuple[str, ...] = ("compiled", "python")
"""The loop engines: the compiled C++ loop and the readable Python reference."""

CHUNK_STEPS = 50
"""Control steps per call into the compiled loop (0.1 s of a 500 Hz trial): progress, observer,
divergence and Ctrl-C are handled between chunks."""

JOINT_KINDS: dict[str, int] = {
    "JointModelFreeFlyer": 0,
    "JointModelPlanar": 1,
    "JointModelRX": 2,
    "JointModelRY": 3,
    "JointModelRZ": 4,
    "JointModelRevoluteUnaligned": 5,
}
"""Pinocchio joint types the compiled loop knows, numbered as in ``spacebot/sim/_loop/loop.hpp``."""

CONTROLLER_KINDS: dict[str, int] = {"rigid": 0, "suppression": 1, "simultaneous": 2}

FEATURES: dict[str, str] = {
    "task-rows": "end-point task rows other than the paper's x, y",
    "ft-subset": "F/T sensors on a subset of the appendage joints (one per panel chain)",
    "observer": "the model-based observer (estimator.kind = 'observer')",
}
"""What the compiled loop runs beyond the paper's trial, by the names ``spacebot.sim._loop._core.FEATURES``
lists; an extension built from older sources lacks some, and trials that need them run in Python."""

BUILD_HINT = (
    "build it with `pip install -e .` (or `pip install .`) from the repository root: pip compiles "
    "spacebot/sim/_loop with CMake, about 1-2 minutes on 2 cores"
)

_core: ModuleType | None = None


def load_core() -> ModuleType:
    """The extension module ``spacebot.sim._loop._core``; :class:`SpacebotError` saying how to build it if absent."""
    global _core
    if _core is None:
        try:
            _core = importlib.import_module("spacebot.sim._loop._core")
        except ImportError as exc:
            raise SpacebotError(f"the compiled engine is not built ({exc}); {BUILD_HINT}") from None
    return _core


def compiled_available() -> bool:
    """True when the compiled loop can be imported."""
    try:
        load_core()
    except SpacebotError:
        return False
    return True


def default_engine() -> str:
    """``"compiled"`` where the extension is built, else ``"python"``."""
    return "compiled" if compiled_available() else "python"


def compiled_features() -> frozenset[str]:
    """The :data:`FEATURES` the built extension has (all of them when it is not built: nothing runs there)."""
    if not compiled_available():
        return frozenset(FEATURES)
    return frozenset(getattr(load_core(), "FEATURES", ()))


def resolve_engine(engine: str | None) -> str:
    """The engine to run: ``engine`` checked, or the default for ``None``."""
    if engine is None:
        return default_engine()
    if engine not in ENGINES:
        raise SpacebotError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
    if engine == "compiled":
        load_core()
    return engine


def compiled_unsupported(s: TrialSetup) -> str | None:
    """Why the compiled loop cannot run trial ``s`` (None when it can).

    The C++ loop runs any task rows of the 6-D end-point velocity and F/T sensors on any subset of
    the appendage joints (the paper's robot and the 3-D servicers alike), with the eq. (19)
    estimator or the model-based observer, on joints of :data:`JOINT_KINDS`, when the built
    extension has the :data:`FEATURES` the trial needs.
    """
    needed = []
    if s.observer is not None:
        needed.append("observer")
    if tuple(s.controller.task_rows) != tuple(POSITION_ROWS):
        needed.append("task-rows")
    if len(s.measured) != s.robot.n_app or np.any(s.measured != np.arange(s.robot.n_app)):
        needed.append("ft-subset")
    built = compiled_features()
    missing = [name for name in needed if name not in built]
    if missing:
        what = " and ".join(FEATURES[name] for name in missing)
        return f"the built extension predates {what}: rebuild it; {BUILD_HINT}"
    for robot in (s.robot, s.controller.model_robot):
        for i in range(1, robot.model.njoints):
            if robot.model.joints[i].shortname() not in JOINT_KINDS:
                return f"joint {robot.model.names[i]!r} is a {robot.model.joints[i].shortname()}"
    return None


def _floats(values: Any) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(values, dtype=np.float64).ravel())


def model_spec(robot: SpaceRobot, prefix: str) -> dict[str, np.ndarray]:
    """The robot's Pinocchio model as arrays: joint kinds, parents, placements, axes, inertias, end-point frame.

    Placements are 12 numbers (rotation row by row, translation); inertias 13 (mass, lever,
    rotational inertia at the centre of mass row by row).
    """
    model = robot.model
    kinds, parents, placements, axes, inertias = [], [], [], [], []
    for i in range(1, model.njoints):
        joint = model.joints[i]
        name = joint.shortname()
        if name not in JOINT_KINDS:
            raise SpacebotError(
                f"the compiled engine cannot model joint {model.names[i]!r} of type {name}; it supports "
                f"{', '.join(JOINT_KINDS)} (use engine='python')"
            )
        kinds.append(JOINT_KINDS[name])
        parents.append(model.parents[i])
        M = model.jointPlacements[i]
        placements += [*M.rotation.ravel(), *M.translation]
        axes += list(joint.extract().axis) if name == "JointModelRevoluteUnaligned" else [0.0, 0.0, 0.0]
        Y = model.inertias[i]
        inertias += [Y.mass, *Y.lever, *Y.inertia.ravel()]
    frame = model.frames[robot.end_point_frame_id]
    return {
        prefix + "joint_kind": _floats(kinds),
        prefix + "joint_parent": _floats(parents),
        prefix + "joint_placement": _floats(placements),
        prefix + "joint_axis": _floats(axes),
        prefix + "inertia": _floats(inertias),
        prefix + "armature": _floats(model.armature),
        prefix + "frame": _floats([frame.parentJoint, *frame.placement.rotation.ravel(), *frame.placement.translation]),
    }


def loop_spec(s: TrialSetup) -> dict[str, np.ndarray]:
    """Everything the compiled loop needs for trial ``s``, as named flat float64 arrays."""
    config, robot, plant, estimator = s.config, s.robot, s.plant, s.estimator
    ctrl, servo = config.controller, config.servo
    model_robot = s.controller.model_robot
    params = s.sensors.params
    channels = (params.encoder_angle, params.encoder_rate, params.gyro_angle, params.gyro_rate, params.ft_torque)
    spec: dict[str, Any] = {
        "n_rows": s.n_rows,
        "dt": config.control_period_s,
        "substeps": config.substeps,
        "servo.lag": servo.model == "lag",
        "servo.time_constant_s": servo.time_constant_s,
        "servo.rate_limit_radps": servo.rate_limit_radps,
        "servo.torque_limit_nm": servo.torque_limit_nm,
        "plant.q0": plant.q,
        "plant.v0": plant.v,
        "plant.arm_q": robot.arm_q,
        "plant.arm_v": robot.arm_v,
        "plant.app_q": robot.app_q,
        "plant.app_v": robot.app_v,
        "plant.stiffness": robot.stiffness,
        "plant.damping": robot.damping,
        "plant.n_base": robot.n_base,
        "control.q0": model_robot.initial_configuration(),
        "control.arm_q": model_robot.arm_q,
        "control.arm_v": model_robot.arm_v,
        "control.app_v": model_robot.app_v,
        "control.planar": model_robot.root == "planar",
        "control.n_base": model_robot.n_base,
        "controller.kind": CONTROLLER_KINDS[ctrl.kind],
        "controller.D_c": ctrl.D_c,
        "controller.D_q": ctrl.D_q,
        "controller.singular_value_threshold": ctrl.singular_value_threshold,
        "controller.max_damping": ctrl.max_damping,
        "controller.relaxation": ctrl.relaxation,
        "controller.relaxation_gamma": ctrl.relaxation_gamma,
        "controller.max_command_radps": ctrl.max_command_radps,
        "controller.task_rows": list(s.controller.task_rows),
        "controller.feedback_true": ctrl.feedback == "true",
        "estimator.measured": s.measured,
        "estimator.inv_stiffness": 1.0 / estimator.stiffness_nm_per_rad,
        "estimator.order": estimator.order,
        "estimator.b": estimator.b,
        "estimator.a": np.asarray(estimator.a)[1:],
        "estimator.inv_dt": 1.0 / estimator.control_period_s,
        "sensors.offset": [c.offset for c in channels],
        "sensors.quantum": [c.quantum for c in channels],
        "sensors.noisy": [c.std > 0.0 for c in channels],
        "sensors.noise": s.noise,
        "trajectory.xdot_des_next": s.xdot_des_next,
        "log.tip_lengths": s.log.tip_lengths,
    }
    spec.update(_observer_spec(s))
    out = {key: _floats(value) for key, value in spec.items()}
    out.update(model_spec(robot, "plant."))
    out.update(model_spec(model_robot, "control."))
    return out


def _observer_spec(s: TrialSetup) -> dict[str, Any]:
    """The observer's matrices at the start of the trial (its discretisation, prior, initial Ĥ_fm), if it runs."""
    obs = s.observer
    if obs is None:
        return {"observer.on": False}
    p = obs.params
    qc = np.concatenate([np.full(obs.n, p.disturbance_nm_per_sqrt_hz**2), np.full(obs.m, p.bias_walk_nm_per_sqrt_s**2)])
    if obs.coupling is None or tuple(obs.measured) != tuple(int(i) for i in s.measured):
        raise SpacebotError("the compiled loop needs the observer of prepare_trial (from the robot, on the F/T joints)")
    return {
        "observer.on": True,
        "observer.F": obs.F,
        "observer.G": obs.G,
        "observer.Q": obs.Q,
        "observer.H": obs.H,
        "observer.R": obs.R,
        "observer.P0": obs.P0,
        "observer.coupling": obs.coupling,
        "observer.stiffness": obs.stiffness_nm_per_rad,
        "observer.damping": obs.damping_nms_per_rad,
        "observer.qc": qc,  # the diagonal of Qc, as ModalObserver.set_inertia makes it
    }


class CompiledLoop:
    """The C++ loop of one trial, writing into the trial's log arrays.

    ``run(k_stop)`` advances to control instant ``k_stop`` (exclusive) and returns the new k;
    ``diverged_at`` is the step of a divergence (else −1); ``q`` the plant's configuration now.
    """

    def __init__(self, s: TrialSetup) -> None:
        core = load_core()
        self._loop = core.Loop(loop_spec(s))
        for name in core.LOG_FIELDS:
            self._loop.bind(name, s.log.arrays[name])

    def run(self, k_stop: int) -> int:
        return int(self._loop.run(k_stop))

    def reset(self) -> None:
        """Back to the initial state (k = 0); the next run overwrites the log."""
        self._loop.reset()

    @property
    def diverged_at(self) -> int:
        return int(self._loop.diverged_at)

    @property
    def q(self) -> np.ndarray:
        return np.asarray(self._loop.q)

    @property
    def profile(self) -> bool:
        return bool(self._loop.profile)

    @profile.setter
    def profile(self, on: bool) -> None:
        self._loop.profile = on

    @property
    def phase_ns(self) -> dict[str, float]:
        """Time spent per phase since the last reset [ns]: sense, dynamics, law, plant."""
        return dict(zip(("sense", "dynamics", "law", "plant"), self._loop.phase_ns, strict=True))


def run_compiled(
    s: TrialSetup,
    progress: Callable[[int, int], None] | None,
    observer: Callable[[float, np.ndarray], None] | None,
    chunk_steps: int = CHUNK_STEPS,
) -> None:
    """Run trial ``s`` in the compiled loop, ``chunk_steps`` steps per call (see the module docstring)."""
    loop = CompiledLoop(s)
    n, dt = s.n_rows, s.config.control_period_s
    k, reported, observed = 0, 0, 0
    while k < n:
        k = loop.run(min(k + chunk_steps, n))
        s.log.n = k
        if loop.diverged_at >= 0:
            raise s.diverged(loop.diverged_at)
        steps = min(k, n - 1)  # plant steps done: the last instant is logged, not stepped
        if observer is not None and steps > observed:
            observed = steps
            observer(steps * dt, loop.q)
        if progress is not None and steps // 250 > reported:
            reported = steps // 250
            progress(steps, n - 1)


def log_differences(a: Trial, b: Trial) -> dict[str, float]:
    """How far log ``a`` is from log ``b``, per array: the norm-wise relative difference |a − b|_F / |b|_F.

    The momentum of a free-floating trial that starts at rest is zero up to round-off, so it is
    measured against its physical scale instead: the robot's mass (from the URDF in ``b.meta``)
    times |ẋ_e|_F of ``b``, in kg m/s. Arrays of different shapes give ``inf``.
    """
    mass_kg = sum(float(m) for m in re.findall(r'<mass\s+value="([^"]+)"', str(b.meta.get("urdf", ""))))
    out: dict[str, float] = {}
    for name in ARRAY_FIELDS:
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        if x.shape != y.shape:
            out[name] = math.inf
            continue
        scale = float(np.linalg.norm(y))
        if name == "momentum":
            scale = max(mass_kg, 1.0) * float(np.linalg.norm(b.xdot_e))
        diff = float(np.linalg.norm(x - y))
        out[name] = diff / scale if scale > 0.0 else diff
    return out
