"""An orbital servicer's parameters (all assumed): the bus, which arm, both solar panels and how they are fitted,
its trial defaults, and the servicers composed by name.

A servicer is a spacecraft bus (:class:`BusParams`, a uniform box), a real arm from example-robot-data
(:class:`spacebot.model.orbit_arms.ArmSpec`) on the bus's +x face, and two solar panels
(:class:`spacebot.model.panel_params.PanelParams`) on its ±y faces, each a chain of N virtual joints
(:func:`spacebot.model.multimode.fit_chain`); :mod:`spacebot.model.orbit_composition` composes them into one URDF.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from spacebot.errors import ParameterError
from spacebot.model.orbit_arms import PANDA, UR5, ArmSpec
from spacebot.model.panel_params import PanelParams
from spacebot.model.params import ORBIT_TRIAL_DEFAULTS  # noqa: F401  (where the servicers' parameters were)
from spacebot.model.registry import SERVICER_BEAM_JOINTS


@dataclass(frozen=True)
class BusParams:
    """The spacecraft bus: a uniform box (assumed values, a small servicer of a few hundred kg).

    Attributes:
        mass_kg: bus mass [kg] (structure, tanks, avionics, everything but the arm and the panels).
        size_x_m, size_y_m, size_z_m: box edges [m]; the arm's face is +x, the panels' faces ±y.
    """

    mass_kg: float = 300.0
    size_x_m: float = 1.2
    size_y_m: float = 1.0
    size_z_m: float = 1.0

    def __post_init__(self) -> None:
        for name in ("mass_kg", "size_x_m", "size_y_m", "size_z_m"):
            if not getattr(self, name) > 0:
                raise ParameterError(f"BusParams.{name} must be > 0, got {getattr(self, name)}")

    @property
    def inertia_kg_m2(self) -> np.ndarray:
        """Principal inertia of the uniform box about its centre, diag [kg m²] (50, 61, 61 by default)."""
        m, x, y, z = self.mass_kg, self.size_x_m, self.size_y_m, self.size_z_m
        return np.diag([m * (y**2 + z**2) / 12, m * (x**2 + z**2) / 12, m * (x**2 + y**2) / 12])


DEFAULT_PANEL = PanelParams(
    length_m=2.0,
    width_m=0.9,
    thickness_m=0.025,
    beam_mass_kg=8.0,
    tip_mass_kg=2.0,
    bending_stiffness_nm2=150.0,
    torsional_stiffness_nm2=60.0,
    damping_ratio=0.005,
)
"""A 2 m × 0.9 m panel of 8 kg (4.4 kg/m²) with a 2 kg outer edge frame. EI and GJ are the effective
values of the deployed wing, hinge and yoke compliance included: first bending 0.60 Hz, first torsion
1.5 Hz (large deployed arrays sit at 0.1-1 Hz)."""


@dataclass(frozen=True)
class OrbitParams:
    """Everything that defines an orbital servicer (all values assumed; see the module docstring).

    Attributes:
        name: robot (and URDF file) name.
        bus: the bus.
        arm: which manipulator.
        arm_mount_m: the arm's root in the bus frame [m] (centre of the +x face).
        panel: both panels' parameters.
        panel_joints: N, bending joints per panel.
        panel_torsion: whether every panel segment also twists.
        panel_standoff_m: gap between a ±y face and its panel's root (the yoke) [m].
        panel_modal: the panels fitted mode by mode, as the paper robot's beam plant (``fit_chain(modal=True)``:
            tapered segments, a coupled stiffness with the beam's first N modes, modal damping): the servicers'
            beam plants; else the diagonal fit of the first N frequencies (the controller's model, N = 1).
    """

    name: str = "orbit_panda"
    bus: BusParams = field(default_factory=BusParams)
    arm: ArmSpec = PANDA
    arm_mount_m: tuple[float, float, float] = (0.6, 0.0, 0.0)
    panel: PanelParams = DEFAULT_PANEL
    panel_joints: int = 1
    panel_torsion: bool = False
    panel_standoff_m: float = 0.1
    panel_modal: bool = False

    def __post_init__(self) -> None:
        if not self.panel_standoff_m >= 0:
            raise ParameterError(f"panel_standoff_m must be >= 0, got {self.panel_standoff_m}")

    @property
    def description(self) -> str:
        """One line for ``spacebot robots``."""
        torsion = " and torsion" if self.panel_torsion else ""
        task = "6-D" if len(self.arm.task_rows) == 6 else "3-D position"
        joints = f"{self.panel_joints} bending{torsion} joint{'s' if self.panel_joints > 1 or torsion else ''}"
        fit = (
            f" (the first {self.panel_joints} modes: a beam plant)"
            if self.panel_modal
            else f" (the controllers' model; in the beam plant {min(SERVICER_BEAM_JOINTS)}-{max(SERVICER_BEAM_JOINTS)} modes each)"
        )
        return (
            f"orbital servicer: {self.bus.mass_kg:g} kg bus, {self.arm.description or self.arm.name}, two "
            f"{self.panel.length_m:g} m solar panels of {joints} each{fit}; redundant for a {task} end-point task"
        )


ORBIT_PANDA = OrbitParams()
ORBIT_UR5 = OrbitParams(name="orbit_ur5", arm=UR5)
COMPOSED: dict[str, OrbitParams] = {params.name: params for params in (ORBIT_PANDA, ORBIT_UR5)}
"""The servicers composed here, by URDF file name (``urdf/<name>.urdf``): the controllers' models, each panel one
virtual joint with its first mode (eq. 3's fit)."""


def beam_plant_params(params: OrbitParams, n_joints: int) -> OrbitParams:
    """The beam plant of a servicer: each panel as N virtual joints with the panel beam's first N modes
    (``panel_modal``), written as ``urdf/beam/<name>_beam<N>.urdf``."""
    if n_joints not in SERVICER_BEAM_JOINTS:
        raise ParameterError(f"the servicers' beam plants have {SERVICER_BEAM_JOINTS} joints per panel, not {n_joints}")
    return replace(params, name=f"{params.name}_beam{n_joints}", panel_joints=n_joints, panel_modal=True)


def with_panels(params: OrbitParams, n_joints: int, torsion: bool = False) -> OrbitParams:
    """A copy of ``params`` with N bending joints per panel (and torsion joints)."""
    return replace(params, panel_joints=n_joints, panel_torsion=torsion)
