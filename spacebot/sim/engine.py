"""The compiled engine: the 500 Hz loop of :mod:`spacebot.sim.loop` in C++, on Pinocchio's C++ API.

``run_trial(config, engine="compiled")`` runs the same trial as the Python reference loop — the
plant (RK4 on the manifold, prescribed arm acceleration, the passive joint of eq. 5, the servo
with its rate and torque limits), the sensors, the eq. (19) estimator or the model-based observer,
the control laws (eq. 17, 18, 25 and the reaction null-space law) on the controller's own model (model error included), and
the log — in the extension ``spacebot.sim._loop._core`` (sources in ``spacebot/sim/_loop/``, built by
``pip install``).

It runs the paper's robot and the 3-D servicers of :mod:`spacebot.model.registry` alike: any task
rows of the 6-D end-point velocity, F/T sensors on any subset of the appendage joints (eq. 19 on
those, the others fed back as zero), and :class:`spacebot.observer.ModalObserver` (started from the
matrices Python built, Ĥ_f re-discretised every step).

**The boundary.** Python sets the trial up (:func:`spacebot.sim.build.build_trial`): the models, the
gains, the filter coefficients, the desired end-point velocities and positions, the sensor noise table
and the motion capture's held frames, drawn up front from the seed
(:meth:`spacebot.sim.sensors.SensorSuite.noise_table`, :meth:`~spacebot.sim.sensors.SensorSuite.mocap_table`),
so that both engines consume the very same noise. :func:`loop_spec` copies all of it into the typed structs of
``spacebot/sim/_loop/spec.hpp`` (``TrialSpec`` and its parts, bound with nanobind: a missing, unknown
or mistyped field is a ``TypeError`` naming it), from public attributes only. The kinds (the law, the null space,
the servo, the estimator, the feedback, the rate reference, the root and the joint types) cross as the extension's
enums (``LawKind``, ``NullSpace``, ``ServoKind``, ...): the config keeps its strings and :func:`enum_of` converts
them, so a kind the compiled loop does not know is refused by name here, not deep inside the loop. The constants the two
engines share (:data:`spacebot.sim.setup.DIVERGENCE_RATE`, :data:`spacebot.control.ROW_PINV_EPS`,
:data:`spacebot.control.CHAIN_DAMPING_FRACTION`, :data:`spacebot.control.AUTHORITY_GRADIENT_FLOOR`,
:data:`spacebot.dynamics.GAMMA_GRADIENT_STEP`) travel in it. The C++ loop rebuilds the Pinocchio
models joint by joint (same joint order, placements and inertias) and writes the log rows straight
into the arrays of :class:`spacebot.sim.log.TrialLog`, one keyword per logged array
(:data:`spacebot.sim.log.ENGINE_FIELDS`).

**The build stamp.** The extension carries the hash of the C++ sources it was built from; loading it
(:mod:`spacebot.sim.extension`) refuses a stale build, saying how to rebuild it.

The C++ loop runs :data:`CHUNK_STEPS` steps per call; between calls Python checks for divergence
and Ctrl-C and calls ``progress`` and ``observer`` — the observer once per chunk, with the latest
state (a live viewer only needs its display rate).
"""

from __future__ import annotations

import contextlib
import enum
import math
import re
from collections.abc import Callable
from types import ModuleType
from typing import Any, TypeVar

import numpy as np

from spacebot.control import AUTHORITY_GRADIENT_FLOOR, CHAIN_DAMPING_FRACTION, ROW_PINV_EPS
from spacebot.dynamics import GAMMA_GRADIENT_STEP
from spacebot.errors import SpacebotError
from spacebot.estimator import AppendageEstimator
from spacebot.model.robot import SpaceRobot
from spacebot.sim.config import ControllerConfig
from spacebot.sim.extension import (  # noqa: F401  (the extension's build and loading, also importable here)
    BUILD_COMMAND,
    BUILD_HINT,
    ENGINES,
    LOOP_SOURCES,
    StaleBuildError,
    compiled_available,
    default_engine,
    load_core,
    resolve_engine,
    source_files,
    source_hash,
)
from spacebot.sim.log import ENGINE_FIELDS
from spacebot.sim.sensors import CHANNELS, ChannelNoise, noise_columns
from spacebot.sim.setup import DIVERGENCE_RATE, TrialSetup
from spacebot.sim.trial import ARRAY_FIELDS, Trial

# The extension's classes, typed by its stub (spacebot/sim/_loop/_core.pyi), for the spec builders' annotations.
# A real import, as every import here is; without a build the annotations (strings) need nothing at run time,
# and load_core() says how to build it.
with contextlib.suppress(ImportError):
    from spacebot.sim._loop._core import (
        ChannelSpec,
        ControlSpec,
        EstimatorSpec,
        LawSpec,
        Loop,
        ModelSpec,
        ObserverSpec,
        PlantSpec,
        SensorSpec,
        TipSpec,
        TrialSpec,
    )

CHUNK_STEPS = 50
"""Control steps per call into the compiled loop (0.1 s of a 500 Hz trial): progress, observer,
divergence and Ctrl-C are handled between chunks."""

COMPILED_JOINTS: frozenset[str] = frozenset(
    {
        "JointModelFreeFlyer",
        "JointModelPlanar",
        "JointModelRX",
        "JointModelRY",
        "JointModelRZ",
        "JointModelRevoluteUnaligned",
    }
)
"""The Pinocchio joint types the compiled loop builds (``build_model`` in ``spacebot/sim/_loop/model.hpp``), the
names of its enum ``JointType``."""


def compiled_unsupported(s: TrialSetup) -> str | None:
    """Why the compiled loop cannot run trial ``s`` (None when it can): a joint outside :data:`COMPILED_JOINTS`."""
    for robot in (s.robot, s.controller.model_robot):
        for i in range(1, robot.model.njoints):
            kind = robot.model.joints[i].shortname()
            if kind not in COMPILED_JOINTS:
                return f"joint {robot.model.names[i]!r} is a {kind}, which the compiled loop does not build"
    return None


E = TypeVar("E", bound=enum.Enum)


def enum_of(kinds: type[E], value: str) -> E:
    """The value of the compiled loop's enum ``kinds`` that a config string names (``"velocity-loop"``:
    ``velocity_loop``); the config keeps its strings, the boundary takes enums (``spacebot/sim/_loop/spec.hpp``)."""
    try:
        return kinds[value.replace("-", "_")]
    except KeyError:
        known = ", ".join(kinds.__members__)
        raise SpacebotError(f"the compiled loop has no {kinds.__name__} {value!r}; it knows {known}") from None


def _floats(values: Any) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(values, dtype=np.float64))


def _ints(values: Any) -> list[int]:
    return np.asarray(values).ravel().astype(np.int64).tolist()  # one call, not one int() per row


def model_spec(robot: SpaceRobot) -> ModelSpec:
    """The robot's Pinocchio model as a ``ModelSpec``: joint types, parents, placements, axes, inertias, end-point frame.

    Placements are 12 numbers (rotation row by row, translation); inertias 13 (mass, lever,
    rotational inertia at the centre of mass row by row).
    """
    core = load_core()
    model = robot.model
    types, parents, placements, axes, inertias = [], [], [], [], []
    for i in range(1, model.njoints):
        joint = model.joints[i]
        name = joint.shortname()
        if name not in COMPILED_JOINTS:
            raise SpacebotError(
                f"the compiled engine cannot model joint {model.names[i]!r} of type {name}; it builds "
                f"{', '.join(sorted(COMPILED_JOINTS))} (use engine='python')"
            )
        types.append(enum_of(core.JointType, name))
        parents.append(int(model.parents[i]))
        M = model.jointPlacements[i]
        placements.append([*M.rotation.ravel(), *M.translation])
        axes.append(list(joint.extract().axis) if name == "JointModelRevoluteUnaligned" else [0.0, 0.0, 0.0])
        Y = model.inertias[i]
        inertias.append([Y.mass, *Y.lever, *Y.inertia.ravel()])
    frame = model.frames[robot.end_point_frame_id]
    nj = model.njoints - 1
    return core.ModelSpec(
        joint_type=types,
        joint_parent=parents,
        joint_placement=_floats(placements).reshape(nj, 12),
        joint_axis=_floats(axes).reshape(nj, 3),
        inertia=_floats(inertias).reshape(nj, 13),
        armature=_floats(model.armature),
        frame_parent=int(frame.parentJoint),
        frame_placement=_floats([*frame.placement.rotation.ravel(), *frame.placement.translation]),
    )


def _channel(core: ModuleType, noise: ChannelNoise, drawn: np.ndarray, increments: np.ndarray) -> ChannelSpec:
    return core.ChannelSpec(
        offset=float(noise.offset),
        quantum=float(noise.quantum),
        noisy=bool(noise.std > 0.0),
        noise=_floats(drawn),
        drifts=bool(noise.drift_per_sqrt_s > 0.0),
        drift=_floats(increments),
    )


def loop_spec(s: TrialSetup) -> TrialSpec:
    """Everything the compiled loop needs for trial ``s``, as a ``TrialSpec`` (see the module docstring)."""
    core = load_core()
    return core.TrialSpec(
        n_rows=int(s.n_rows),
        control_period_s=float(s.config.control_period_s),
        divergence_rate=float(DIVERGENCE_RATE),
        plant=plant_spec(s),
        control=control_spec(s),
        estimator_kind=enum_of(core.EstimatorKind, s.config.estimator.kind),
        estimator=estimator_spec(s.estimator, s.measured),
        observer=observer_spec(s),
        sensors=sensor_spec(s),
        tip=tip_spec(s),
        xdot_des_next=_floats(s.xdot_des_next).reshape(s.n_rows, len(s.controller.task_rows)),
        x_des_next=_floats(s.x_des_next).reshape(s.n_rows, 3),
        moving=_ints(s.moving),
    )


def plant_spec(s: TrialSetup) -> PlantSpec:
    """The plant of trial ``s`` (its robot, initial state and servo) as a ``PlantSpec``.

    The model is the plant's own (with the velocity-loop servo, the copy whose arm joints carry the
    armature); the servo's limits are the effective ones, per arm joint (the robot's drives, else
    :attr:`~spacebot.sim.config.ServoConfig.joint_torque_limit_nm`).
    """
    core = load_core()
    plant, servo = s.plant, s.config.servo
    robot = plant.robot
    gains = plant.gains if plant.gains is not None else (np.zeros(robot.n_arm), np.zeros(robot.n_arm))
    return core.PlantSpec(
        model=model_spec(robot),
        q0=_floats(plant.q),
        v0=_floats(plant.v),
        arm_q=_ints(robot.arm_q),
        arm_v=_ints(robot.arm_v),
        app_q=_ints(robot.app_q),
        app_v=_ints(robot.app_v),
        stiffness=_floats(robot.stiffness_matrix),
        damping=_floats(robot.damping_matrix),
        n_base=int(robot.n_base),
        substeps=int(s.plant.substeps),
        flow_step=_floats(plant.flow.step),
        flow_half_step=_floats(plant.flow.half_step),
        flow_gain=_floats(plant.flow.gain),
        servo=core.ServoSpec(
            kind=enum_of(core.ServoKind, servo.model),
            time_constant_s=float(servo.time_constant_s),
            rate_limit_radps=_floats(plant.rate_limit_radps),
            torque_limit_nm=_floats(plant.torque_limit_nm),
            k_p=_floats(gains[0]),
            k_i=_floats(gains[1]),
        ),
        base_force_n=_floats(plant.base_force_n),
        base_torque_nm=_floats(plant.base_torque_nm),
    )


def control_spec(s: TrialSetup) -> ControlSpec:
    """The controller of trial ``s`` (its own model, task rows and law) as a ``ControlSpec``."""
    model_robot, cfg = s.controller.model_robot, s.config.controller
    core = load_core()
    return core.ControlSpec(
        model=model_spec(model_robot),
        q0=_floats(model_robot.initial_configuration()),
        arm_q=_ints(model_robot.arm_q),
        arm_v=_ints(model_robot.arm_v),
        app_v=_ints(model_robot.app_v),
        root=enum_of(core.RootJoint, model_robot.root),
        n_base=int(model_robot.n_base),
        task_rows=_ints(s.controller.task_rows),
        feedback=enum_of(core.Feedback, cfg.feedback),
        feedback_joints=_ints(s.feedback_joints),
        true_feedback=_floats(s.true_feedback),
        rate_reference=enum_of(core.RateReference, cfg.rate_reference),
        law=law_spec(cfg),
        position_gain_per_s=float(cfg.position_gain_per_s),
    )


def estimator_spec(estimator: AppendageEstimator, measured: Any) -> EstimatorSpec:
    """An :class:`~spacebot.estimator.AppendageEstimator` over the F/T-read joints ``measured`` as an ``EstimatorSpec``."""
    return load_core().EstimatorSpec(
        measured=_ints(measured),
        stiffness_nm_per_rad=_floats(estimator.stiffness_nm_per_rad),
        control_period_s=float(estimator.control_period_s),
        order=int(estimator.order),
        b=_floats(estimator.b),
        a=_floats(estimator.a),
    )


def sensor_spec(s: TrialSetup) -> SensorSpec:
    """The sensors of trial ``s``, each channel with its columns of the noise table (white noise and the
    walk's increments), the encoder rate's difference window and the motion capture's held frames, as a
    ``SensorSpec``."""
    core = load_core()
    columns = noise_columns(s.robot.n_arm, len(s.measured))
    params = s.sensors.params
    channels = {
        name: _channel(core, getattr(params, name), s.noise[:, columns[name]], s.noise[:, columns[f"{name}_drift"]])
        for name in CHANNELS
    }
    mocap, empty = params.mocap, np.zeros((0, 0))
    return core.SensorSpec(
        **channels,
        encoder_rate_window=int(params.encoder_rate_window),
        mocap_position=_channel(core, mocap.position, s.mocap.noise[:, :3], empty),
        mocap_attitude=_channel(core, mocap.attitude, s.mocap.noise[:, 3:], empty),
        mocap_source=_ints(s.mocap.source),
    )


def tip_spec(s: TrialSetup) -> TipSpec:
    """The tip deflection the compiled loop logs, as a ``TipSpec``: the trial log's
    :class:`~spacebot.sim.log.TipGeometry` with the frames it reads (the chain's tip frame; each panel's root
    and tip frames) copied joint and placement."""
    core = load_core()
    tip, model = s.log.tip, s.robot.model
    frames = (
        [tip.chain_tip_frame]
        if tip.kind == "chain"
        else [f for p in tip.panels for f in (p.root_frame_id, p.tip_frame_id)]
    )
    placements = [model.frames[f].placement for f in frames]
    return core.TipSpec(
        kind=enum_of(core.TipKind, tip.kind),
        lengths_m=_floats(tip.lengths_m),
        chain_root=int(tip.chain_root),
        frame_parent=[int(model.frames[f].parentJoint) for f in frames],
        frame_placement=_floats([[*M.rotation.ravel(), *M.translation] for M in placements]).reshape(len(frames), 12),
        normal_index=[int(p.normal_index) for p in tip.panels],
    )


def law_spec(cfg: ControllerConfig) -> LawSpec:
    """The law of a :class:`spacebot.sim.config.ControllerConfig`, with the constants of :mod:`spacebot.control`."""
    core = load_core()
    law = "rigid" if cfg.kind == "shaped" else cfg.kind  # shaped: eq. (25), the shaping in the ẋ_e^d table
    return core.LawSpec(
        kind=enum_of(core.LawKind, law),
        D_c=float(cfg.D_c),
        D_q=float(cfg.D_q),
        singular_value_threshold=float(cfg.singular_value_threshold),
        max_damping=float(cfg.max_damping),
        relaxation=bool(cfg.relaxation),
        relaxation_gamma=float(cfg.relaxation_gamma),
        max_command_radps=float(cfg.max_command_radps),
        null_space=enum_of(core.NullSpace, cfg.null_space),
        authority_gain_radps2=float(cfg.authority_gain_radps2),
        authority_gamma=float(cfg.authority_gamma),
        authority_gradient_floor=float(AUTHORITY_GRADIENT_FLOOR),
        authority_update_steps=int(cfg.authority_update_steps),
        authority_gamma_floor=float(cfg.authority_gamma_floor),
        authority_damper_time_s=float(cfg.authority_damper_time_s),
        authority_damper_max_radps=float(cfg.authority_damper_max_radps),
        authority_gate_radps=float(cfg.authority_gate_radps),
        authority_gate_time_s=float(cfg.authority_gate_time_s),
        authority_bandwidth_hz=float(cfg.authority_bandwidth_hz),
        gamma_gradient_step=float(GAMMA_GRADIENT_STEP),
        row_pinv_eps=float(ROW_PINV_EPS),
        chain_damping_fraction=float(CHAIN_DAMPING_FRACTION),
    )


def observer_spec(s: TrialSetup) -> ObserverSpec:
    """The observer's matrices at the start of the trial (its discretisation, prior, initial Ĥ_fm), if it runs."""
    core = load_core()
    obs = s.observer
    if obs is None:
        empty = np.zeros((0, 0))
        return core.ObserverSpec(
            F=empty, G=empty, Q=empty, H=empty, R=empty, P0=empty, coupling=empty,
            stiffness_nm_per_rad=np.zeros(0), damping_nms_per_rad=np.zeros(0), qc=np.zeros(0),
        )  # fmt: skip
    p = obs.params
    qc = np.concatenate([np.full(obs.n, p.disturbance_nm_per_sqrt_hz**2), np.full(obs.m, p.bias_walk_nm_per_sqrt_s**2)])
    if obs.coupling is None or tuple(obs.measured) != tuple(int(i) for i in s.measured):
        raise SpacebotError("the compiled loop needs the observer of build_trial (from the robot, on the F/T joints)")
    return core.ObserverSpec(
        F=_floats(obs.F),
        G=_floats(obs.G),
        Q=_floats(obs.Q),
        H=_floats(obs.H),
        R=_floats(obs.R),
        P0=_floats(obs.P0),
        coupling=_floats(obs.coupling),
        stiffness_nm_per_rad=_floats(obs.stiffness_nm_per_rad),
        damping_nms_per_rad=_floats(obs.damping_nms_per_rad),
        qc=_floats(qc),  # the diagonal of Qc, as ModalObserver.set_inertia makes it
    )


class CompiledLoop:
    """The C++ loop of one trial, writing into the trial's log arrays.

    ``run(k_stop)`` advances to control instant ``k_stop`` (exclusive) and returns the new k;
    ``diverged_at`` is the step of a divergence (else −1); ``q`` the plant's configuration now.
    """

    def __init__(self, s: TrialSetup) -> None:
        self._loop: Loop = load_core().Loop(loop_spec(s))
        self._loop.bind(**{name: s.log.arrays[name] for name in ENGINE_FIELDS})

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
        return dict(zip(load_core().PHASES, self._loop.phase_ns, strict=True))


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
    mass_kg = sum(float(m) for m in re.findall(r'<mass\s+value="([^"]+)"', b.meta.urdf))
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
