"""The null-space authority γ along a trial: how much of eq. (16)'s suppression eq. (18) could still apply.

γ(φ_m) = |Ĥ_fm P|² / |Ĥ_fm|² (:func:`spacebot.dynamics.null_space_gamma`, P the exact projector of the
end-point task) depends on the arm's configuration alone, so it can be read off a logged trial after the
fact: the controller's model (the robot of the trial's config, with its ``model_error``) set to the logged
arm angles and base attitude, φ_f = 0 as the controller assumes (eq. 20-21). γ near 0 after t_f means the
self-motion has settled where the null space cannot reach the appendage (an algorithmic singularity).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from spacebot.analysis.metrics import trial_t_f
from spacebot.dynamics import null_space_authority
from spacebot.model.robot import SpaceRobot
from spacebot.sim.config import TrialConfig
from spacebot.sim.robots import trial_robots
from spacebot.sim.trial import Trial

GAMMA_STRIDE = 5
"""Every this many control samples γ is evaluated (10 ms at the paper's 2 ms period: the self-motion,
about 1 rad/s at most after t_f, moves the arm by 0.01 rad in between)."""

AUTHORITY_METRIC_NAMES: tuple[str, ...] = ("min_gamma_after_t_f",)
"""The metrics of this module a sweep may keep (:func:`authority_metrics`)."""


def controller_model(config: TrialConfig, robot: SpaceRobot | None = None) -> SpaceRobot:
    """The model the controller of ``config`` believes (:attr:`spacebot.sim.robots.TrialRobots.believed`): the
    config's robot (``robot``: already loaded) with the config's ``model_error`` applied."""
    return trial_robots(config, robot).believed


def gamma_along(
    trial: Trial, model: SpaceRobot, *, t_from: float = -math.inf, stride: int = GAMMA_STRIDE
) -> tuple[np.ndarray, np.ndarray]:
    """(t, γ) at every ``stride``-th logged sample from ``t_from`` on: γ of
    :func:`spacebot.dynamics.null_space_authority` on ``model`` at the logged arm angles and base attitude
    (φ_f = 0, v = 0; the task rows of the trial's meta, else the model's)."""
    if stride < 1:
        raise ValueError(f"stride must be at least 1, got {stride}")
    rows = tuple(trial.meta.task_rows) or tuple(model.task_rows)
    data = model.model.createData()
    q = model.initial_configuration()
    samples = np.flatnonzero(trial.t >= t_from)[::stride]
    gamma = np.empty(samples.size)
    for i, k in enumerate(samples):
        q[model.arm_q] = trial.phi_m[k]
        attitude = np.asarray(trial.base_attitude[k], dtype=float)
        if model.root == "planar":
            q[2], q[3] = math.cos(attitude[2]), math.sin(attitude[2])
        else:
            q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(attitude)).coeffs()
        gamma[i] = null_space_authority(model, q, rows, data=data)
    return trial.t[samples], gamma


def min_gamma_after_t_f(trial: Trial, model: SpaceRobot | None = None, *, stride: int = GAMMA_STRIDE) -> float:
    """The smallest γ after t_f (the end of the motion, eq. 22) along ``trial``; ``model``: the controller's
    model (default: :func:`controller_model` of the trial's config). NaN when no sample is at or after t_f."""
    if model is None:
        if trial.meta.config is None:
            raise ValueError("the trial's meta has no config: pass the controller's model")
        model = controller_model(trial.meta.config)
    _, gamma = gamma_along(trial, model, t_from=trial_t_f(trial), stride=stride)
    return float(gamma.min()) if gamma.size else math.nan


def authority_metrics(trial: Trial, model: SpaceRobot | None = None) -> dict[str, float]:
    """``{name: value}`` of :data:`AUTHORITY_METRIC_NAMES` for ``trial``."""
    return {"min_gamma_after_t_f": min_gamma_after_t_f(trial, model)}
