"""The orbital servicer: a spacecraft bus, a real arm from example-robot-data, two multi-mode solar panels,
composed and loaded as a :class:`~spacebot.model.robot.SpaceRobot` (:func:`build_orbit_robot`).

Its parts, each a module: the arms (:mod:`spacebot.model.orbit_arms`), the parameters of the bus, the panels
and the trials (:mod:`spacebot.model.orbit_params`), and the composition into one URDF and its companion
(:mod:`spacebot.model.orbit_composition`). Their names are importable from here too.
"""

from __future__ import annotations

from spacebot.model.orbit_arms import PANDA, UR5, ArmSpec, arm_mass_kg, load_arm
from spacebot.model.orbit_composition import (
    BUS_LINK,  # noqa: F401
    PANEL_PREFIXES,  # noqa: F401
    MeshPaths,  # noqa: F401
    OrbitComposition,
    compose,
    export_orbit,
    mesh_filenames,
)
from spacebot.model.orbit_params import (
    COMPOSED,
    DEFAULT_PANEL,  # noqa: F401
    ORBIT_PANDA,
    ORBIT_TRIAL_DEFAULTS,
    ORBIT_UR5,
    BusParams,
    OrbitParams,
    beam_plant_params,
    with_panels,
)
from spacebot.model.robot import SpaceRobot


def build_orbit_robot(params: OrbitParams = ORBIT_PANDA) -> SpaceRobot:
    """Compose the servicer from the installed example-robot-data and load it (free-flyer root).

    ``get_robot("orbit-panda")`` loads the committed ``urdf/orbit_panda.urdf`` instead (the same robot,
    while the committed files are not stale: ``scripts/make_orbit_urdf.py --check``).
    """
    composition = compose(params)
    return SpaceRobot.from_description(composition.urdf_text, composition.companion)


__all__ = [
    "COMPOSED",
    "ORBIT_PANDA",
    "ORBIT_TRIAL_DEFAULTS",
    "ORBIT_UR5",
    "PANDA",
    "UR5",
    "ArmSpec",
    "BusParams",
    "OrbitComposition",
    "OrbitParams",
    "arm_mass_kg",
    "beam_plant_params",
    "build_orbit_robot",
    "compose",
    "export_orbit",
    "load_arm",
    "mesh_filenames",
    "with_panels",
]
