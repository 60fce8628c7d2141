"""The control law's section of a trial config (``[controller]``): which law of Sec. III runs and its gains, beside
the laws that read it (:mod:`spacebot.control`), validated as every section is (:mod:`spacebot.config_fields`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from spacebot.config_fields import Validated, num

__all__ = ["ControllerConfig", "ControllerKind", "Feedback", "NullSpace", "RateReference", "ShaperKind"]

ControllerKind = Literal["rigid", "simultaneous", "suppression", "shaped", "reactionless"]
"""``rigid``: eq. (25), the appendage-locked model; ``suppression``: eq. (17), the appendage damped with no
end-point task; ``simultaneous``: eq. (18), the end-point task with the suppression in its null space;
``shaped``: eq. (25) tracking the end-point profile convolved with an input shaper (:mod:`spacebot.sim.shaping`);
``reactionless``: reaction null-space control (ref. [6], :func:`spacebot.control.reactionless_control`), no
coupling into the appendage joint during the move (the coupling giving way to the task where
γ < ``relaxation_gamma``), then eq. (18) with the configured ``null_space`` to damp the residual vibration."""
ShaperKind = Literal["zvd", "zv"]
"""The input shaper of ``controller.kind = "shaped"`` (Singer & Seering): ``zv``, zero vibration at the model's
mode, T_d / 2 longer; ``zvd``, zero vibration and zero derivative in frequency, T_d longer."""
Feedback = Literal["estimated", "true"]
RateReference = Literal["command", "measured"]
"""The rate φ̇_m that eq. (16)-(17) build on: ``command``, the previous command φ̇_m^d(k−1); ``measured``, the
encoders' rate (the paper's literal form)."""
NullSpace = Literal["paper", "authority"]
"""The null-space term of eq. (18): ``paper``, eq. (17)'s suppression alone; ``authority``, eq. (16)'s acceleration
plus :func:`spacebot.control.authority_acceleration`, which steers the self-motion away from γ = 0."""


@dataclass(frozen=True)
class ControllerConfig(Validated):
    """The control law and its gains (Sec. III, IV.C)."""

    SECTION: ClassVar[str] = "controller"

    kind: ControllerKind = "simultaneous"
    D_c: float = num(5.0, 0.0, doc="vibration-suppression gain D_c of eq. (14) [N m s/rad]")
    D_q: float = num(1.0, 0.0, doc="manipulator joint damping D_q of eq. (16) [1/s]")
    feedback: Feedback = "estimated"
    """Source of φ̇_f in eq. (18): the F/T estimator of eq. (19), or the plant's true value."""
    singular_value_threshold: float = num(
        0.02, 0.0, doc="σ_min of the task Jacobian below which DLS damping starts [m/rad]"
    )
    max_damping: float = num(0.02, 0.0, doc="largest damped-least-squares factor λ, reached at σ_min = 0 [m/rad]")
    relaxation: bool = False
    """Lower-priority relaxation (Sec. III.C): shrink the null-space term near algorithmic singularities."""
    relaxation_gamma: float = num(
        0.01,
        0.0,
        1.0,
        lo_open=True,
        doc="null-space authority γ below which relaxation scales the term by γ / relaxation_gamma",
    )
    max_command_radps: float = num(
        10.0, 0.0, lo_open=True, hi_open=False, doc="bound on every commanded joint rate [rad/s] (inf: none)"
    )
    null_space: NullSpace = "paper"
    """The null-space term of eq. (18) (``simultaneous`` only): ``paper``, the suppression of eq. (17) alone;
    ``authority``, eq. (16)'s φ̈_m^d plus :func:`spacebot.control.authority_acceleration`, a push along ∇γ
    weighted by how close γ is to 0, so the self-motion does not settle where the suppression vanishes."""
    authority_gain_radps2: float = num(
        4.0, 0.0, doc="k_a: the authority term's acceleration at γ = 0 [rad/s²] (null_space = authority)"
    )
    """4: with the bandwidth bound (``authority_bandwidth_hz``) and without the damper γ after t_f stayed above
    0.0078 in every cell of ``spacebot/examples/gain_map.toml`` (2: 0.0044 at D_c = 2.5, D_q = 0.5), but under K_f −20 % the
    self-motion still crossed γ = 0 for some sensor seeds, which the damper (``authority_damper_max_radps``) stops;
    8 keeps the arm moving faster after t_f (γ 0.0015 at D_q = 0.5 without the damper), and a push that switches on
    earlier (γ_0 = 0.1) diverges at D_c = 10."""
    authority_gamma: float = num(
        0.05,
        0.0,
        1.0,
        lo_open=True,
        doc="γ_0: the null-space authority γ above which the authority term is off (null_space = authority)",
    )
    authority_gamma_floor: float = num(
        0.01,
        0.0,
        1.0,
        hi_open=True,
        doc="γ_s: the null-space authority γ the authority damper keeps the self-motion above (null_space = authority)",
    )
    """The damper (:func:`spacebot.control.authority_damper`) bounds γ̇ ≥ −(γ − γ_s)/τ wherever γ < γ_0
    (``authority_gamma``): γ then approaches γ_s no faster than exp(−t/τ) and does not pass it. 0.01 is twice the
    floor of the gain map's target (γ after t_f ≥ 0.005). At or above γ_0 the bound is a climb (γ̇ > 0) wherever
    the damper acts, which lifts γ out of the band below γ_0."""
    authority_damper_time_s: float = num(
        0.2,
        0.0,
        lo_open=True,
        doc="τ: the authority damper's time constant of approach to γ_s [s] (null_space = authority)",
    )
    """0.2 s, about a sixth of the appendage's period: γ after t_f stays at or above 0.0116 in every cell of
    ``spacebot/examples/gain_map.toml`` and under every ±20 % model error of ``scripts/robustness.py``, for five sensor seeds;
    0.5 s lets one of those runs (K_f −20 %, seed 3) settle with 6× the residual vibration."""
    authority_damper_max_radps: float = num(
        1.0,
        0.0,
        doc="bound on the size of the authority damper's null-space rate [rad/s] (0: no damper; null_space = authority)",
    )
    """Where the null space is nearly normal to ∇γ (|P ∇γ| small) the damper's correction, shortfall / |P ∇γ|, would
    be large: it is scaled down to this size and the bound on γ̇ is then met only in part."""
    authority_gate_radps: float = num(
        0.01,
        0.0,
        doc="the RMS of the estimated φ̇_f below which the authority term is off, fully on at twice it [rad/s] "
        "(0: always on; null_space = authority)",
    )
    """The authority term keeps the null space able to suppress: where there is nothing to suppress it only moves
    the arm. Gated on the vibration the estimator sees (:func:`spacebot.control.authority_gate`), it stops with
    the vibration. 0.01 rad/s is 2.5 times the estimate's RMS at rest with the lab sensors and a 2 Hz cutoff
    (0.004 rad/s) and 0.4 times its RMS while the paper's move shakes the appendage (0.026 rad/s)."""
    authority_gate_time_s: float = num(
        0.5,
        0.0,
        lo_open=True,
        doc="time constant of the gate's running mean square of φ̇_f [s] (null_space = authority)",
    )
    authority_update_steps: int = num(
        25,
        1,
        100_000,
        doc="control periods over which the authority term φ̈_a is held between evaluations (null_space = authority)",
    )
    """γ and ∇γ cost six evaluations of eq. (7) and (10); they change with the arm's configuration, slowly
    against the 2 ms period, so φ̈_a is evaluated at the first step and every ``authority_update_steps``
    periods after it (25: every 50 ms, over which the self-motion, at most a few tenths of a rad/s after
    t_f, moves the arm by ~0.01 rad), and held in between."""
    authority_bandwidth_hz: float = num(
        1.0,
        0.0,
        lo_open=True,
        hi_open=False,
        doc="f_s: bound on the suppression loop's rate γ D_c / Ĥ_f in eq. (18)'s null space [Hz] (null_space = "
        "authority; inf: none)",
    )
    """In eq. (18)'s null space eq. (15) becomes Ĥ_f φ̈_f + γ D_c φ̇_f + K_f φ_f = 0 (one joint: Ĥ_fm P Ĥ_fm⁺ = γ):
    the suppression is a loop of rate γ D_c / Ĥ_f, which the estimator's low-pass (eq. 19) and the servo delay.
    Where γ D_c / Ĥ_f passes 2π f_s, D_c is lowered to 2π f_s Ĥ_f / γ (:func:`spacebot.control.bandwidth_limited_gain`).
    1 Hz: at 2 Hz D_c = 10 diverges on the paper's experiment (estimator cutoff 5 Hz), at 1 Hz every gain-map cell
    holds (``spacebot sweep gain_map``)."""
    rate_reference: RateReference = "command"
    """The rate eq. (17) adds Δt φ̈_m^d to, and eq. (16)'s −D_q φ̇_m damps: ``command``, the previous command
    φ̇_m^d(k−1) (the measured rate at the first step, with no previous command); ``measured``, the encoders'
    φ̇_m as the paper writes it. With a servo that lags, the measured rate has not reached the last command
    yet, so the literal form realises only about Δt / T of the suppression; built on the command, the
    suppression accumulates in the commands whatever the lag. The model state (eq. 6-11) keeps the
    measured rates either way. Built on the command, eq. (17) integrates in the controller: where the
    servo cannot follow (a rate limit below ``max_command_radps``, a torque limit held for long) the
    commands wind up to ``max_command_radps``, so keep that bound at or below the servo's rate limit."""
    shaper: ShaperKind = "zvd"
    """The shaper of ``kind = "shaped"``, tuned on the model's mode at the initial configuration. ZVD by default:
    on the paper's move it leaves 0.44 of the rigid law's residual vibration, ZV 0.69 (no better than a slower
    quintic), and its residual grows with the square of a frequency error, ZV's linearly (:mod:`spacebot.sim.shaping`)."""
    position_gain_per_s: float = num(
        0.0,
        0.0,
        1000.0,
        doc="K_p: end-point position feedback, the law is given ẋ_e^d + K_p (x_e^d − x̂_e) [1/s] (0: the paper's ẋ_e^d)",
    )
    """On the linear task rows of any law; x̂_e is the forward kinematics of the controller's model at the motion
    capture's base pose and the encoders' φ_m (:meth:`spacebot.control.Controller.end_point`,
    :class:`spacebot.sim.sensors.MocapParams`); the angular rows of a 6-D task keep ẋ_e^d. The error then decays
    as exp(−K_p t) where the law realises the commanded task velocity (eq. 18 with φ̇_f fed back). Eq. (25)
    does not: its model is the locked robot, so the end point carries the vibration, and the correction,
    chasing that motion with the arm, excites the appendage further."""
    task_rows: tuple[int, ...] = ()
    """The rows of the 6-D end-point twist every law controls (0-2 the position, 3-5 the orientation, in increasing
    order), in place of the robot's own (its companion's ``task_rows``); empty: the robot's. ``[0, 1, 2]`` gives a
    7-joint arm four free joints instead of one. Checked against the robot when the trial is set up: the rows
    must be reachable (the arm's generalized Jacobian over them of full row rank at the initial pose) and no more
    than the arm's joints."""
