"""The plant's sections of a trial config (``[plant]``, ``[servo]``): what the simulated robot is, as against the
controller's model of it, and how its joint servos realise the commanded rates; beside the plant that reads them
(:mod:`spacebot.sim.plant`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from spacebot.config_fields import INF, Validated, num
from spacebot.model.params import BEAM_DAMPING_RATIO
from spacebot.model.registry import BEAM_JOINTS_MAX

ServoModel = Literal["ideal", "lag", "velocity-loop"]
"""``ideal``: each command reached within the period; ``lag``: a first-order lag; ``velocity-loop``: the torque
of a geared motor's PI velocity loop, with the motor's inertia on the joint (:class:`ServoConfig`)."""
PlantAppendage = Literal["virtual-joint", "beam"]
"""The plant's appendage: the paper's single virtual joint (eq. 1-3, the controller's own model), or the
cantilever beam as a chain of virtual joints fitted to its first modes (:func:`spacebot.model.registry.beam_robot`)."""

BEAM_JOINTS_DEFAULT = 4
"""The beam plant's default N: the beam's first four modes, 0.68-77 Hz. ``python scripts/beam_convergence.py`` runs
the default experiment on N = 1 … 8: from N = 2 (modes to 12 Hz) its figures are within 5 % of N = 8's and its loop's
least damping ratio within 10 % (one joint cannot show the spillover into the second mode at all); 4 keeps twice
that, so that a faster loop (a higher cutoff, larger gains) still finds the modes it could reach in the plant."""


@dataclass(frozen=True)
class ServoConfig(Validated):
    """How the joint servos realise the commanded rates (the plant side).

    The ``velocity-loop`` servo is that of a small geared arm like the paper's air-bed arm: a DC motor
    with a planetary gearhead on each joint, a PI loop on the joint rate in the driver. Its defaults are
    datasheet-like figures of a 20 W, 25 mm graphite-brush DC motor with a 100:1 planetary gearhead:

    - rotor inertia 1.08 g cm² plus about 0.1 g cm² of the gearhead's input stage, at the motor shaft:
      ``rotor_inertia_kg_m2`` = 1.2e-6; on the joint it is n² J = 0.012 kg m² (Pinocchio's ``armature``),
      of the order of the link inertia each joint moves (0.005-0.03 kg m² at the initial configuration);
    - continuous (nominal) torque 28 mN m: ``motor_torque_nm``; × n gives 2.8 N m at the joint;
    - no-load speed about 10 000 rpm = 1050 rad/s: ``motor_speed_radps``; / n gives 10.5 rad/s at the joint;
    - the driver's velocity loop closed at ``bandwidth_hz`` = 20 Hz with damping ratio 0.7, the range a
      current-controlled driver reaches on a geared joint read by a 2 ms encoder (a few tens of Hz).

    The joint's limits are the motor's (n × motor torque, no-load speed / n) and ``torque_limit_nm`` /
    ``rate_limit_radps``, whichever is tighter (:attr:`joint_torque_limit_nm`, :attr:`joint_rate_limit_radps`);
    the ``ideal`` and ``lag`` servos have no motor and use the two limits alone.
    """

    SECTION: ClassVar[str] = "servo"

    model: ServoModel = "ideal"
    """``ideal``: the commanded rate is reached at the end of each period (constant acceleration);
    ``lag``: a first-order velocity loop, φ̈_m = (φ̇_m^d − φ̇_m) / time_constant_s; ``velocity-loop``:
    the joints are torque-driven by τ_m = sat(K_P e + K_I ∫e), e = φ̇_m^d − φ̇_m, with the rotor inertia
    n² J_rotor on each joint (:func:`spacebot.sim.plant.velocity_loop_gains`)."""
    time_constant_s: float = num(0.01, 0.0, lo_open=True, doc="time constant of the lag servo [s]")
    rate_limit_radps: float = num(
        INF, 0.0, lo_open=True, hi_open=False, doc="joint-rate limit applied to commands [rad/s] (inf: none)"
    )
    torque_limit_nm: float = num(
        INF, 0.0, lo_open=True, hi_open=False, doc="joint-torque limit of the servos [N m] (inf: none)"
    )
    gear_ratio: float = num(
        100.0, 1.0, doc="gear ratio n of the velocity-loop servo's gearhead (motor turns per joint turn)"
    )
    rotor_inertia_kg_m2: float = num(
        1.2e-6, 0.0, doc="motor rotor and gearhead inertia at the motor shaft [kg m²]; the joint sees n² times it"
    )
    motor_torque_nm: float = num(
        0.028,
        0.0,
        lo_open=True,
        hi_open=False,
        doc="the motor's continuous torque [N m]; the joint's limit is n times it",
    )
    motor_speed_radps: float = num(
        1050.0,
        0.0,
        lo_open=True,
        hi_open=False,
        doc="the motor's no-load speed [rad/s]; the joint's rate limit is it / n",
    )
    bandwidth_hz: float = num(
        20.0, 0.0, lo_open=True, doc="natural frequency of the velocity loop's closed-loop poles [Hz]"
    )
    loop_damping_ratio: float = num(
        0.7, 0.0, lo_open=True, doc="damping ratio of the velocity loop's closed-loop poles"
    )

    @property
    def armature_kg_m2(self) -> float:
        """n² J_rotor: the rotor's inertia seen at the joint (velocity-loop servo; 0 for the others) [kg m²]."""
        return self.gear_ratio**2 * self.rotor_inertia_kg_m2 if self.model == "velocity-loop" else 0.0

    @property
    def joint_torque_limit_nm(self) -> float:
        """The torque bound the plant applies [N m]: ``torque_limit_nm``, and n × the motor's torque for the velocity loop."""
        if self.model == "velocity-loop":
            return min(self.torque_limit_nm, self.gear_ratio * self.motor_torque_nm)
        return self.torque_limit_nm

    @property
    def joint_rate_limit_radps(self) -> float:
        """The bound on the commanded rates [rad/s]: ``rate_limit_radps``, and no-load speed / n for the velocity loop."""
        if self.model == "velocity-loop":
            return min(self.rate_limit_radps, self.motor_speed_radps / self.gear_ratio)
        return self.rate_limit_radps


@dataclass(frozen=True)
class PlantConfig(Validated):
    """What the simulated robot is, as against the controller's and the estimator's model of it.

    With ``appendage = "beam"`` the paper robot's appendage in the plant is a chain of ``beam_joints``
    virtual joints with the first ``beam_joints`` modes of the Euler-Bernoulli cantilever with its tip cube
    (its mass and rotary inertia; :mod:`spacebot.model.beam`), each mode damped by ``beam_damping_ratio``;
    the controller and the estimator keep the single virtual joint of eq. (1)-(3) as their model. On a
    servicer each solar panel is such a chain, the panel beam with its edge frame
    (:func:`spacebot.model.orbit.beam_plant_params`), and the model keeps one joint per panel.
    """

    SECTION: ClassVar[str] = "plant"

    appendage: PlantAppendage = "virtual-joint"
    beam_joints: int = num(
        BEAM_JOINTS_DEFAULT,
        1,
        BEAM_JOINTS_MAX,
        doc="N, the chain's joints and the beam modes it carries, per appendage (appendage = beam): 1-8 on the "
        f"paper robot, 2-4 per panel on a servicer; {BEAM_JOINTS_DEFAULT}: twice the N that converges against "
        "N = 8 (scripts/beam_convergence.py)",
    )
    beam_damping_ratio: float | tuple[float, ...] = num(
        BEAM_DAMPING_RATIO,
        0.0,
        1.0,
        hi_open=True,
        doc="ζ of every mode of the beam plant, or one per mode (appendage = beam), realised as the damping "
        "matrix with exactly those modal ratios; the default is a spring-steel strip's (spacebot.model.params)",
    )
    base_force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """A constant force on the base, world axes [N], at the base frame's origin: the air bearing's drift on
    a floor that is not level (m g sin θ: 8 kg on a 1e-4 rad slope is 8e-3 N). Off (zero) by default."""
    base_torque_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """A constant torque on the base, world axes [N m] (e.g. the air film's drag on a spinning base). Off by
    default. With the planar root only the x, y force and the z torque act."""
