"""spacebot: a free-flying space robot with a flexible appendage, modelled with the virtual joint
model, simulated on Pinocchio, and controlled for end-point motion and vibration suppression.

``import spacebot`` loads the core only (model, dynamics, control, simulation, metrics): the sweep API
(Dask, pandas, pyarrow, matplotlib) and the multi-mode panel fit (yourdfpy, lxml) are imported on first
use of their names here (PEP 562), or directly from :mod:`spacebot.analysis.sweep` and
:mod:`spacebot.model.multimode`.
"""

import importlib
from typing import Any

from spacebot._version import __version__
from spacebot.analysis.metrics import TrialMetrics, paper_claims, trial_metrics
from spacebot.dynamics import (
    CoupledDynamics,
    coupled_dynamics,
    null_space_authority,
    null_space_gamma_gradient,
    null_space_projector,
)
from spacebot.errors import (
    FrameNotFound,
    JointNotFound,
    ParameterError,
    SpacebotError,
    StateError,
    URDFError,
)
from spacebot.model.appendage import (
    CantileverBeam,
    beam_from_params,
    joint_stiffness,
    virtual_joint_frequency_hz,
)
from spacebot.model.params import PAPER_ROBOT, AppendageParams, ArmParams, BaseParams, LinkParams, RobotParams
from spacebot.model.registry import get_robot, list_robots
from spacebot.model.robot import SpaceRobot, load_robot
from spacebot.observer import ModalObserver, ObserverParams
from spacebot.sim.config import TrialConfig, load_config, with_overrides
from spacebot.sim.experiments import experiment, idealised, paper_experiment
from spacebot.sim.meta import TrialMeta
from spacebot.sim.run import run_trial
from spacebot.sim.trajectory import QuinticProfile
from spacebot.sim.trial import Trial, TrialDiverged, TrialInterrupted, load_trial

_LAZY = {
    "PanelParams": "spacebot.model.multimode",
    "SweepSpec": "spacebot.analysis.sweep",
    "fit_chain": "spacebot.model.multimode",
    "load_spec": "spacebot.analysis.sweep",
    "read_results": "spacebot.analysis.sweep",
    "run_sweep": "spacebot.analysis.sweep",
    "sweep_plot": "spacebot.analysis.sweep",
}
"""Public names whose modules import heavy libraries, by the module that defines them."""


def __getattr__(name: str) -> Any:
    """The names of :data:`_LAZY`, imported when first used (``spacebot.run_sweep``)."""
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'spacebot' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "PAPER_ROBOT",
    "AppendageParams",
    "ArmParams",
    "BaseParams",
    "CantileverBeam",
    "CoupledDynamics",
    "FrameNotFound",
    "JointNotFound",
    "LinkParams",
    "ModalObserver",
    "ObserverParams",
    "PanelParams",
    "ParameterError",
    "QuinticProfile",
    "RobotParams",
    "SpaceRobot",
    "SpacebotError",
    "StateError",
    "SweepSpec",
    "Trial",
    "TrialConfig",
    "TrialDiverged",
    "TrialInterrupted",
    "TrialMeta",
    "TrialMetrics",
    "URDFError",
    "__version__",
    "beam_from_params",
    "coupled_dynamics",
    "experiment",
    "fit_chain",
    "get_robot",
    "idealised",
    "joint_stiffness",
    "list_robots",
    "load_config",
    "load_robot",
    "load_spec",
    "load_trial",
    "null_space_authority",
    "null_space_gamma_gradient",
    "null_space_projector",
    "paper_claims",
    "paper_experiment",
    "read_results",
    "run_sweep",
    "run_trial",
    "sweep_plot",
    "trial_metrics",
    "virtual_joint_frequency_hz",
    "with_overrides",
]
