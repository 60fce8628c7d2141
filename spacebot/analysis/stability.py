"""The closed loop's stability: every mode of the linearised 500 Hz loop, as a frequency and a damping ratio.

The loop of :func:`spacebot.sim.loop.control_instant` and the plant's step is a map from one control instant's
state to the next's, x_(k+1) = F(x_k), with x the state of every part that carries one:

- the plant: the base pose and the joint angles (the configuration's tangent at the operating point), every
  velocity, the velocity-loop servo's ∫e;
- the encoders' window of angle readings (the differenced rate, :class:`spacebot.sim.sensors.SensorSuite`);
- eq. (19)'s estimator: the last φ_f and its low-pass filter's delay line;
- eq. (17)'s command memory, the previous φ̇_m^d (``controller.rate_reference = "command"``);
- the authority gate's running mean square of φ̇_f (:meth:`spacebot.control.Controller.vibration_rms`).

Its Jacobian A = ∂F/∂x at an operating point, by central differences of F with the sensor noise off
(:func:`spacebot.sim.sensors.noise_free`: no noise, offset, quantum or drift; the differencing kept), has
eigenvalues z, one per mode; s = ln(z) / Δt gives the mode's frequency |Im s| / 2π and damping ratio
−Re s / |s|, and |z| < 1 for every mode is the loop's stability. The operating points are the arm's pose at
the end of the move (t_f) and at rest at the trial's end, on the trial run with the noise off, each with the
appendage undeflected and every rate, filter and memory at rest (the law then commands zero: an equilibrium).

Modes slower than :data:`NEUTRAL_RATE` are *neutral* and listed apart: the free base's drift, the arm's
self-motion along the null space and the end point's open-loop position (eq. 18 controls its rate only), which
neither grow nor decay. Each mode is named after the part of the state it moves most (rates, and angles
times |s|, so that units compare): on the appendage, after the fixed-base mode it projects on most.

The authority term's direction and its damper's gradient (:func:`spacebot.control.authority_acceleration`,
:func:`~spacebot.control.authority_damper`) are held at their values at the operating point, as the loop
holds them between evaluations; the term's gate (:func:`spacebot.control.authority_gate`) is off at rest with a
zero slope, and the damper's bound is inactive there.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg

from spacebot.errors import ParameterError
from spacebot.model.robot import SpaceRobot
from spacebot.sim.build import build_trial
from spacebot.sim.config import TrialConfig, with_overrides
from spacebot.sim.engine import compiled_available, compiled_unsupported, run_compiled
from spacebot.sim.loop import LoopMemory, control_instant, run_python
from spacebot.sim.sensors import SensorSuite, noise_free
from spacebot.sim.setup import TrialSetup

NEUTRAL_RATE = 0.01
"""|s| [rad/s] below which a mode is neutral (a time constant above 100 s: the drift of a free body or of the
null space, which the loop leaves to itself)."""

STEP = 1e-7
"""The central differences' step, on states scaled to their size at the operating point (rad, rad/s, m)."""


@dataclass(frozen=True)
class Mode:
    """One eigenvalue of the loop's linearisation.

    Attributes:
        frequency_hz: |Im s| / 2π, s = ln(z) / Δt (0 for a real z > 0; the Nyquist frequency for z < 0).
        damping_ratio: −Re s / |s| (1 for z = 0, a pure delay; negative: the mode grows).
        magnitude: |z|, the mode's amplitude ratio over one control period.
        name: the part of the loop it moves most (``beam mode 2``, ``servo``, ``estimator`` ...).
    """

    frequency_hz: float
    damping_ratio: float
    magnitude: float
    name: str

    def as_dict(self) -> dict[str, float | str]:
        return {
            "frequency_hz": self.frequency_hz,
            "damping_ratio": self.damping_ratio,
            "magnitude": self.magnitude,
            "name": self.name,
        }


@dataclass(frozen=True)
class OperatingPoint:
    """The loop's modes at one operating point.

    Attributes:
        label: where it is (``end of the move``, ``at rest``); t_s: the instant of the trial it is taken at.
        modes: every non-neutral mode, one per conjugate pair, by ascending frequency.
        neutral: the number of neutral eigenvalues (:data:`NEUTRAL_RATE`).
        phi_m_rad: the arm's angles there.
    """

    label: str
    t_s: float
    modes: tuple[Mode, ...]
    neutral: int
    phi_m_rad: tuple[float, ...]

    @property
    def least_damped(self) -> Mode:
        """The mode of the smallest damping ratio."""
        return min(self.modes, key=lambda m: m.damping_ratio)

    @property
    def spectral_radius(self) -> float:
        """The largest |z| over the non-neutral modes: below 1, every one decays."""
        return max(m.magnitude for m in self.modes)

    def as_dict(self) -> dict[str, object]:
        least = self.least_damped
        return {
            "label": self.label,
            "t_s": self.t_s,
            "phi_m_deg": [math.degrees(a) for a in self.phi_m_rad],
            "modes": [m.as_dict() for m in self.modes],
            "least_damping_ratio": least.damping_ratio,
            "least_damped": least.as_dict(),
            "spectral_radius": self.spectral_radius,
            "neutral_modes": self.neutral,
        }


@dataclass(frozen=True)
class Stability:
    """The loop's modes at each operating point (:func:`closed_loop_stability`)."""

    points: tuple[OperatingPoint, ...]

    @property
    def worst(self) -> OperatingPoint:
        """The operating point with the least damped mode."""
        return min(self.points, key=lambda p: p.least_damped.damping_ratio)

    @property
    def least_damping_ratio(self) -> float:
        return self.worst.least_damped.damping_ratio

    @property
    def spectral_radius(self) -> float:
        return max(p.spectral_radius for p in self.points)

    def as_dict(self) -> dict[str, object]:
        """JSON-ready: the least damped point's ``modes``, the verdict and every point."""
        worst = self.worst
        return {
            "modes": [m.as_dict() for m in worst.modes],
            "least_damping_ratio": self.least_damping_ratio,
            "least_damped": worst.least_damped.as_dict(),
            "spectral_radius": self.spectral_radius,
            "operating_points": [p.as_dict() for p in self.points],
        }


class PeriodMap:
    """The loop of one trial as the one-period map F over a flat state vector (module docstring), at control
    instant ``k`` (whose desired end-point velocity it uses; a row after the move: zero).

    Attributes:
        blocks: where each part's state lies in the vector (``pose``, ``rate``, ``servo``, ``encoders``,
            ``estimator``, ``command``, ``gate``).
        size: the state's length.
    """

    def __init__(self, s: TrialSetup, k: int) -> None:
        if s.observer is not None:
            raise ParameterError(
                "the stability analysis covers eq. (19)'s estimator; set estimator.kind = 'eq19' (the observer's "
                "model-based prediction is not linearised here)"
            )
        if s.config.controller.position_gain_per_s > 0.0:
            raise ParameterError(
                "the stability analysis covers the paper's open-loop end point (controller.position_gain_per_s = 0): "
                "the motion capture's held, late frames make the loop periodic, not a one-period map"
            )
        self.s, self.k = s, k
        self.robot = s.plant.robot
        self.data = self.robot.model.createData()
        self.memory = LoopMemory.of(s)
        self.q0 = s.plant.q.copy()
        r, n_arm = self.robot, self.robot.n_arm
        self.window = s.sensors.encoder_window().shape[0]
        nv = r.model.nv
        sizes = {
            "pose": nv,
            "rate": nv,
            "servo": n_arm if s.plant.velocity_loop else 0,
            "encoders": self.window * n_arm,
            "estimator": s.estimator.state().size,
            "command": n_arm if s.config.controller.rate_reference == "command" else 0,
            "gate": 1 if _gated(s.config) else 0,
        }
        self.blocks: dict[str, slice] = {}
        start = 0
        for name, size in sizes.items():
            self.blocks[name] = slice(start, start + size)
            start += size
        self.size = start

    def state(self) -> np.ndarray:
        """The loop's state now, flat."""
        s, r = self.s, self.robot
        parts = [
            pin.difference(r.model, self.q0, s.plant.q),
            s.plant.v,
            s.plant.servo_integral if s.plant.velocity_loop else np.zeros(0),
            s.sensors.encoder_window().ravel(),
            s.estimator.state(),
            s.controller.last_command if self.blocks["command"].stop > self.blocks["command"].start else np.zeros(0),
            [s.controller.vibration_ms] if self.blocks["gate"].stop > self.blocks["gate"].start else np.zeros(0),
        ]
        return np.concatenate([np.asarray(p, dtype=float) for p in parts])

    def set_state(self, x: np.ndarray) -> None:
        """Put every part of the loop in the state ``x``."""
        s, r, b = self.s, self.robot, self.blocks
        s.plant.q = pin.integrate(r.model, self.q0, x[b["pose"]])
        s.plant.v = x[b["rate"]].copy()
        if s.plant.velocity_loop:
            s.plant.servo_integral = x[b["servo"]].copy()
        if self.window:
            s.sensors.set_encoder_window(x[b["encoders"]].reshape(self.window, r.n_arm))
        s.estimator.set_state(x[b["estimator"]])
        if b["command"].stop > b["command"].start:
            s.controller.last_command = x[b["command"]].copy()
        if b["gate"].stop > b["gate"].start:
            s.controller.vibration_ms = float(x[b["gate"]][0])

    def step(self, x: np.ndarray) -> np.ndarray:
        """F(x): one control instant and the plant's period."""
        self.set_state(x)
        cmd = control_instant(self.s, self.k, self.memory, self.data)
        self.s.plant.step(cmd)
        return self.state()


def _gated(config: TrialConfig) -> bool:
    """Whether the controller keeps the authority gate's mean square (:meth:`spacebot.control.Controller.vibration_rms`)."""
    return config.controller.null_space == "authority" and config.controller.kind not in ("rigid", "shaped")


def at_rest(s: TrialSetup, q: np.ndarray) -> None:
    """Put the loop of ``s`` at rest at the configuration ``q`` with the appendage undeflected: velocities, ∫e,
    the estimator's and the encoders' memories and the last command consistent with rest (one read primes
    the sensors' and the estimator's shapes)."""
    r = s.plant.robot
    q = q.copy()
    q[r.app_q] = 0.0
    s.plant.q, s.plant.v = q, np.zeros(r.model.nv)
    s.plant.servo_integral = np.zeros(r.n_arm)
    s.sensors.reset()
    zero = np.zeros(len(s.measured))
    s.sensors.read(q[r.arm_q], np.zeros(r.n_arm), np.zeros(3), np.zeros(3), zero, noise=s.noise[0])
    s.estimator.reset()
    s.estimator.update(zero)
    s.controller.last_command = np.zeros(r.n_arm)
    s.controller.vibration_ms = 0.0


MEMORY_SHARE = 0.1
"""A mode is named after a part of the robot (base, arm, appendage, servo) when that part moves at least this
share of the most a memory of the loop (the encoders' window, the estimator, eq. 17's command) moves; else after
that memory: the memories echo the robot's state, so a robot's mode moves them too."""


def _name(vector: np.ndarray, s_rate: complex, loop: PeriodMap, chain: tuple[np.ndarray, np.ndarray]) -> str:
    """The part of the state the eigenvector moves most (rates, and angles times |s|: module docstring)."""
    r, b = loop.robot, loop.blocks
    scale = max(abs(s_rate), 1.0) if math.isfinite(abs(s_rate)) else 1.0 / loop.s.config.control_period_s
    pose, rate = vector[b["pose"]], vector[b["rate"]]
    estimator, n_ft = vector[b["estimator"]], len(loop.s.measured)
    robot_parts = {
        "base": np.concatenate([scale * pose[r.base_v], rate[r.base_v]]),
        "arm": np.concatenate([scale * pose[r.arm_v], rate[r.arm_v]]),
        "appendage": np.concatenate([scale * pose[r.app_v], rate[r.app_v]]),
        "servo": scale * vector[b["servo"]],
    }
    memories = {
        "encoders": scale * vector[b["encoders"]],
        # the last φ_f (an angle), then the filter's delay line (rates)
        "estimator": np.concatenate([scale * estimator[:n_ft], estimator[n_ft:]]),
        "command memory": vector[b["command"]],
        "authority gate": vector[b["gate"]],
    }
    norms = {name: float(np.linalg.norm(v)) for name, v in robot_parts.items() if v.size}
    memory_norms = {name: float(np.linalg.norm(v)) for name, v in memories.items() if v.size}
    name = max(norms, key=norms.__getitem__)
    memory = max(memory_norms, key=memory_norms.__getitem__)
    if norms[name] < MEMORY_SHARE * memory_norms[memory]:
        return memory
    if norms["appendage"] >= MEMORY_SHARE * norms[name]:  # the arm moves most in a suppressed appendage mode
        name = "appendage"
    if name == "appendage" and r.n_app > 1:
        modes, inertia = chain
        modal = np.abs(modes.T @ inertia @ (scale * pose[r.app_v])) + np.abs(modes.T @ inertia @ rate[r.app_v])
        return f"appendage mode {int(np.argmax(modal)) + 1}"
    return "appendage (virtual joint)" if name == "appendage" else name


def _modes(A: np.ndarray, dt: float, loop: PeriodMap) -> tuple[tuple[Mode, ...], int]:
    r = loop.robot
    inertia = r.fixed_base_appendage_inertia()
    _, chain_modes = scipy.linalg.eigh(r.stiffness_matrix, inertia)
    values, vectors = np.linalg.eig(A)
    out: list[Mode] = []
    neutral = 0
    nyquist = 0.5 / dt
    for z, w in zip(values, vectors.T, strict=True):
        if z.imag < -1e-12 * max(abs(z), 1.0):
            continue  # the conjugate of a pair kept once
        if abs(z) == 0.0:
            out.append(Mode(0.0, 1.0, 0.0, _name(w, complex(-math.inf), loop, (chain_modes, inertia))))
            continue
        s_rate = np.log(complex(z)) / dt
        if abs(s_rate) < NEUTRAL_RATE:
            neutral += 1
            continue
        frequency = min(abs(s_rate.imag) / (2.0 * math.pi), nyquist)
        damping = -s_rate.real / abs(s_rate)
        out.append(Mode(frequency, float(damping), float(abs(z)), _name(w, s_rate, loop, (chain_modes, inertia))))
    out.sort(key=lambda m: (m.frequency_hz, m.damping_ratio))
    return tuple(out), neutral


def linearise(s: TrialSetup, k: int) -> tuple[np.ndarray, PeriodMap]:
    """The Jacobian of the one-period map at the state the loop of ``s`` is in, taken at control instant ``k``
    (its desired end-point velocity), by central differences; and the map itself."""
    loop = PeriodMap(s, k)
    x0 = loop.state()
    scale = np.maximum(np.abs(x0), 1.0)
    A = np.zeros((loop.size, loop.size))
    for j in range(loop.size):
        dx = np.zeros(loop.size)
        dx[j] = STEP * scale[j]
        A[:, j] = (loop.step(x0 + dx) - loop.step(x0 - dx)) / (2.0 * dx[j])
    loop.set_state(x0)
    return A, loop


def noise_free_setup(config: TrialConfig, robot: SpaceRobot | None = None) -> TrialSetup:
    """The trial of ``config`` on the Python engine with its sensors' noise off (:func:`noise_free`)."""
    s = build_trial(config, robot, "python")
    s.sensors = SensorSuite(noise_free(s.sensors.params), seed=0, control_period_s=config.control_period_s)
    s.noise = np.zeros_like(s.noise)
    return s


def modes_at_rest(
    config: TrialConfig, q: np.ndarray, label: str = "at rest", t_s: float = math.nan, robot: SpaceRobot | None = None
) -> OperatingPoint:
    """The loop's modes at rest at the configuration ``q`` (the appendage undeflected, every rate, filter and
    memory at rest), at a control instant after the move."""
    s = noise_free_setup(config, robot)
    k = s.n_rows - 1  # a row after the move: ẋ_e^d = 0
    if s.moving[k]:
        raise ParameterError(
            f"duration_s = {config.duration_s:g} s ends inside the move: no instant at rest to linearise"
        )
    at_rest(s, q)
    A, loop = linearise(s, k)
    modes, neutral = _modes(A, config.control_period_s, loop)
    return OperatingPoint(label, t_s, modes, neutral, tuple(q[s.robot.arm_q].tolist()))


def noise_free_poses(
    config: TrialConfig, times_s: tuple[float, ...], robot: SpaceRobot | None = None
) -> list[np.ndarray]:
    """The plant's configuration at each of ``times_s`` on the noise-free trial of ``config`` (the compiled engine
    where it runs the trial, else the Python one)."""
    end = max(max(times_s), config.control_period_s)
    run = noise_free_setup(with_overrides(config, {"duration_s": end}), robot)
    if compiled_available() and not compiled_unsupported(run):
        run_compiled(run, None, None)
    else:
        run_python(run, None, None)
    q = run.trial().q
    dt = config.control_period_s
    return [q[min(round(t / dt), len(q) - 1)].copy() for t in times_s]


def operating_point(config: TrialConfig, t_s: float, label: str, robot: SpaceRobot | None = None) -> OperatingPoint:
    """The loop's modes at rest at the arm pose the noise-free trial of ``config`` reaches at ``t_s``."""
    (q,) = noise_free_poses(config, (t_s,), robot)
    return modes_at_rest(config, q, label, t_s, robot)


def closed_loop_stability(
    config: TrialConfig, robot: SpaceRobot | None = None, progress: Callable[[str], None] | None = None
) -> Stability:
    """The loop's modes at the end of the move (t_f) and at rest at the trial's end (module docstring)."""
    times = (config.trajectory.duration_s, config.duration_s)
    poses = noise_free_poses(config, times, robot)
    points = []
    for q, t, label in zip(poses, times, ("end of the move", "at rest"), strict=True):
        if progress is not None:
            progress(f"linearising the loop {label} (t = {t:g} s)")
        points.append(modes_at_rest(config, q, label, t, robot))
    return Stability(tuple(points))


__all__ = [
    "NEUTRAL_RATE",
    "Mode",
    "OperatingPoint",
    "PeriodMap",
    "Stability",
    "at_rest",
    "closed_loop_stability",
    "linearise",
    "modes_at_rest",
    "noise_free_poses",
    "noise_free_setup",
    "operating_point",
]
