"""The one source of numbers: Table I of the paper and every value we had to assume.

Values marked *paper* come from Table I; everything else is an assumption documented in the
README ("assumed vs. from the paper"). The URDF in ``urdf/`` and its passive-joint companion file
are generated from :data:`PAPER_ROBOT` by ``scripts/make_urdf.py``.

Frames: the robot moves in the world x-y plane; every joint turns about +z. The base frame is at
the centre of the base box. Angles are in radians unless a name says ``_deg``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any


@dataclass(frozen=True)
class BaseParams:
    """The robot base (the air-floating body), a uniform box."""

    mass_kg: float = 8.170  # paper, m0
    size_x_m: float = 0.30  # assumed
    size_y_m: float = 0.30  # assumed
    size_z_m: float = 0.20  # assumed (only enters the out-of-plane inertia)


@dataclass(frozen=True)
class LinkParams:
    """A rigid manipulator link: a slender box from its joint to the next joint."""

    length_m: float
    mass_kg: float
    width_m: float = 0.04  # assumed cross-section edge, for inertia and visuals
    com_fraction: float = 0.5  # assumed: centre of mass at mid-length


@dataclass(frozen=True)
class ArmParams:
    """The 3-joint planar manipulator (joints about z), mounted on the base.

    The shoulder stands 5 cm off the base's -y face, on a bracket plate along the base's bottom (well below
    the links' plane) and a column up to joint 1's motor housing, so the links sweep over the bracket. With a
    2 cm standoff (the housing's radius) the null-space motion of experiment (ii) turned link 1 11 mm into the
    base's corner; with 5 cm, (i) and (ii) stay clear (README, "On which plant").
    """

    links: tuple[LinkParams, ...] = (
        LinkParams(length_m=0.120, mass_kg=0.555),  # paper, l1, m1
        LinkParams(length_m=0.120, mass_kg=0.621),  # paper, l2, m2
        LinkParams(length_m=0.067, mass_kg=0.267),  # paper, l3, m3
    )
    mount_xy_m: tuple[float, float] = (0.10, -0.20)  # assumed: shoulder on a 5 cm standoff, -y face
    mount_bracket_thickness_m: float = 0.02  # assumed: the standoff's plate, along the base's bottom
    mount_yaw_rad: float = math.pi  # assumed: joint-1 zero along the base's -x (φ1 = 90° points out, -y)
    initial_angles_deg: tuple[float, ...] = (90.0, -45.0, -45.0)  # paper, Sec. IV.C
    joint_limit_rad: float = math.radians(270.0)  # assumed: the null-space motion turns joint 1 past 180°

    @property
    def reach_m(self) -> float:
        """Sum of the link lengths: the radius of the (disk-shaped) position workspace."""
        return sum(link.length_m for link in self.links)


@dataclass(frozen=True)
class AppendageParams:
    """The flexible appendage: a cantilever with a tip mass, as one virtual joint (eq. 1-3).

    The virtual link is rigid, of length ``length_m``; its mass is the beam's (uniform) plus the
    tip mass at its end. ``stiffness_nm_per_rad`` is the paper's K_f; the beam's bending stiffness
    EI follows from it by inverting eq. (3) (see :mod:`spacebot.model.appendage`).
    """

    length_m: float = 0.300  # paper, l_f
    tip_mass_kg: float = 0.320  # paper, m_t
    stiffness_nm_per_rad: float = 0.556  # paper, K_f
    beam_mass_kg: float = 0.035  # assumed: 0.5 mm x 30 mm spring-steel strip, 0.3 m long
    beam_width_m: float = 0.030  # assumed (visual)
    damping_ratio: float = 0.005  # assumed structural damping ratio of the mode
    mount_xy_m: tuple[float, float] = (0.15, 0.0)  # assumed: root on the +x face, opposite the arm
    mount_yaw_rad: float = 0.0  # assumed: the appendage points along the base's +x
    tip_size_m: float = 0.04  # assumed edge of the tip-mass cube (visual and inertia)
    joint_limit_rad: float = 1.0  # assumed: far beyond any deflection the model is valid for

    @property
    def link_inertia_kg_m2(self) -> float:
        """I_f of eq. (2): the virtual link's moment of inertia about its joint (fixed base)."""
        lf = self.length_m
        return self.beam_mass_kg * lf**2 / 3.0 + self.tip_mass_kg * lf**2

    @property
    def tip_rotary_inertia_kg_m2(self) -> float:
        """J_t of the tip cube about its centre: m_t a² / 6 for a cube of edge a (the cube sits centred on
        the strip's end, so its centre is the beam's free end)."""
        return self.tip_mass_kg * self.tip_size_m**2 / 6.0

    @property
    def damping_nms_per_rad(self) -> float:
        """D_f of eq. (5), from the damping ratio on the fixed-base mode: 2 ζ sqrt(K_f I_f)."""
        return 2.0 * self.damping_ratio * math.sqrt(self.stiffness_nm_per_rad * self.link_inertia_kg_m2)


@dataclass(frozen=True)
class RobotParams:
    """Everything that defines the paper's robot (Fig. 3, Table I)."""

    name: str = "paper_robot"
    base: BaseParams = field(default_factory=BaseParams)
    arm: ArmParams = field(default_factory=ArmParams)
    appendage: AppendageParams = field(default_factory=AppendageParams)


BEAM_DAMPING_RATIO = 0.005
"""ζ of every mode of the beam plant (``plant.beam_damping_ratio``): a clamped spring-steel strip in air.
Adams and Askenazi, *Building Better Products with Finite Element Analysis* (OnWord Press, 1999), give
ζ < 0.01 for metals in their elastic range; the steel alone loses less (Cremer and Heckl,
*Structure-Borne Sound*, Springer, 1988: a flexural loss factor of 0.2-3 × 10⁻⁴, ζ = η/2), the clamp and
the air the rest. 0.005 is also the one-joint model's ζ (:attr:`AppendageParams.damping_ratio`)."""

BEAM_SEGMENT_TAPER = 4.0
"""The beam plant's chain: the first segment's length over the last's (lengths falling linearly from root to
tip; :func:`spacebot.model.beam.segment_lengths`). Short segments near the tip follow the bending that the
tip cube's rotation puts there in the higher modes, so that the chain's root moment per tip deflection follows
the beam's mode by mode."""

PAPER_ROBOT = RobotParams()
"""The robot of the paper's experiment, with our documented assumptions."""

PAPER_TRIAL_DEFAULTS: Mapping[str, Any] = MappingProxyType(
    {
        # the appendage is a real beam (a chain of virtual joints fitted to its first modes), while the
        # controller and the estimator keep the single virtual joint of eq. (1)-(3) as their model
        "plant.appendage": "beam",
        # the paper's lab: a small F/T sensor and quantised encoders (spacebot.sim.sensors)
        "sensors.preset": "lab",
        # the servos of a small geared arm: a PI velocity loop on each joint, motor and gear inertia,
        # torque and rate limits (spacebot.sim.config.ServoConfig's velocity-loop defaults)
        "servo.model": "velocity-loop",
        # on this plant eq. (18)'s null-space motion alone settles, for most sensor seeds, at the algorithmic
        # singularity where γ = 0 and the suppression vanishes: the authority term keeps γ away from zero
        # (spacebot.control.authority_acceleration); controller.null_space = "paper" is the literal eq. (18)
        "controller.null_space": "authority",
        # the beam's second mode (12 Hz) reaches the F/T sensor too: eq. (19)'s filter at 2 Hz passes 3 % of it
        # (5 Hz: 17 %), whose feedback with its phase otherwise undamps that mode (`spacebot stability`); the paper
        # "experimentally regulated the filtering level" (Sec. IV.D)
        "estimator.cutoff_hz": 2.0,
        # the suppression loop's rate γ D_c / Ĥ_f held to 0.3 Hz, well inside that filter's band, so that its lag
        # leaves the first mode well damped and the self-motion it commands stays small
        "controller.authority_bandwidth_hz": 0.3,
    }
)
"""The paper's experiment as the paper ran it (Sec. IV): dotted trial-config keys that differ from
:class:`~spacebot.sim.config.TrialConfig`'s idealised defaults (plant = the controller's model, ideal servo,
ideal sensors): the paper robot's experiment (:data:`spacebot.model.registry.ROBOTS`), so ``spacebot compare`` and
:func:`spacebot.sim.experiments.paper_experiment` start from them; ``--ideal`` sets the idealised case back."""


ORBIT_TRIAL_DEFAULTS: Mapping[str, Any] = MappingProxyType(
    {
        # the servicer as flown: each panel in the plant is the panel beam with its edge frame as four virtual
        # joints carrying its first four modes (0.60, 4.35, 12.9 and 26.2 Hz), damped 0.5 % each, while the
        # controller and the estimator keep one virtual joint per panel (eq. 3's fit of the first mode)
        "plant.appendage": "beam",
        # each arm joint's velocity loop with its drive's rotor inertia and limits (the companion's arm_drives)
        "servo.model": "velocity-loop",
        # the flight sensors: joint encoders, the gyro and star tracker, strain gauges at each panel root (the
        # F/T of eq. 19) and relative navigation for the pose (spacebot.sim.sensors)
        "sensors.preset": "servicer",
        # the panel's second and third modes reach the root moment too: eq. (19)'s derivative filtered by a first
        # order low-pass at 1 Hz keeps them damped (`spacebot stability`: least ζ 0.0044 on the Panda, 0.0021 on
        # the UR5, the third mode's); the Butterworth's extra lag at the second mode (4.4 Hz) undamps it
        "estimator.order": 1,
        "estimator.cutoff_hz": 1.0,
        # D_c acts through the null space: the damping eq. (18) adds to the panels' two low modes (0.6 Hz, both
        # panels in phase; 0.9 Hz, against the bus's roll) grows with it; 150 N m s/rad leaves (ii) 0.6 % (Panda) and
        # 2 % (UR5) of (i)'s residual vibration, the arms' rates under 0.8 rad/s (their limits: 2.2-3.2 rad/s)
        "controller.D_c": 150.0,
        "controller.D_q": 1.0,
        # 0.15 m along the panels' normal (world +z at t = 0) in 1.2 s: the hand lifts toward a client above
        # the bus's arm face (peak 0.23 m/s). The bus recoils along -z, which drives the panels' symmetric
        # first bending mode (0.6 Hz) head on: (i) leaves about 3 mm (Panda) and 2 mm (UR5) RMS of panel-tip
        # vibration after the move. The hand stays well inside the arms' reach (about 0.85 m).
        "trajectory.direction": (0.0, 0.0, 1.0),
        "trajectory.distance_m": 0.15,
        "trajectory.duration_s": 1.2,
        "duration_s": 12.0,
    }
)
"""Trial defaults of the orbital servicers (dotted config keys; assumed, tuned on the beam plant with
``spacebot stability`` and ``spacebot compare``; ``scripts/robustness.py`` varies them). The experiment of
``orbit-panda`` and ``orbit-ur5`` (:data:`spacebot.model.registry.ROBOTS`)."""
