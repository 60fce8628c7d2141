"""spacebot: a free-flying space robot with a flexible appendage, modelled with the virtual joint
model, simulated on Pinocchio, and controlled for end-point motion and vibration suppression."""

from spacebot._version import __version__
from spacebot.analysis.metrics import TrialMetrics, paper_claims, trial_metrics
from spacebot.analysis.sweep import SweepSpec, load_spec, read_results, run_sweep, sweep_plot
from spacebot.dynamics import CoupledDynamics, coupled_dynamics, null_space_authority, null_space_projector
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
from spacebot.model.multimode import PanelParams, fit_chain
from spacebot.model.params import PAPER_ROBOT, AppendageParams, ArmParams, BaseParams, LinkParams, RobotParams
from spacebot.model.registry import get_robot, list_robots
from spacebot.model.robot import SpaceRobot, load_robot
from spacebot.observer import ModalObserver, ObserverParams
from spacebot.sim.config import TrialConfig, load_config, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.trajectory import QuinticProfile
from spacebot.sim.trial import Trial, TrialDiverged, TrialInterrupted, load_trial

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
    "TrialMetrics",
    "URDFError",
    "__version__",
    "beam_from_params",
    "coupled_dynamics",
    "fit_chain",
    "get_robot",
    "joint_stiffness",
    "list_robots",
    "load_config",
    "load_robot",
    "load_spec",
    "load_trial",
    "null_space_authority",
    "null_space_projector",
    "paper_claims",
    "read_results",
    "run_sweep",
    "run_trial",
    "sweep_plot",
    "trial_metrics",
    "virtual_joint_frequency_hz",
    "with_overrides",
]
