"""The full 6-axis F/T wrench at each solar-panel root over a logged trial (the loop's sensor reads one moment)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from spacebot.errors import SpacebotError
from spacebot.model.panels import panel_layouts, panel_root_wrenches
from spacebot.model.robot import SpaceRobot
from spacebot.sim.config import ServoConfig
from spacebot.sim.plant import Plant, logged_servo_integral
from spacebot.sim.trial import Trial


def panel_root_wrench_log(trial: Trial, robot: SpaceRobot) -> np.ndarray:
    """The 6-axis F/T reading at every panel root over a logged trial, (N, n_panels, 6) [N; N m].

    The loop's sensor reads one moment per panel (about the first joint axis); this recovers the
    full wrench of :func:`spacebot.model.panels.panel_root_wrenches` at each control instant from the log:
    the plant's acceleration at t_k for the arm acceleration the servo applies over the period that
    starts there ((φ̇_m^d − φ̇_m) / Δt for the ideal servo, (φ̇_m^d − φ̇_m) / T for the lag; the velocity
    loop's torque and forward dynamics, its integral from the log), then
    RNEA. Rows are [force; moment] in each panel's root frame (x along the panel, y its normal). The
    last instant, which starts no period, repeats the one before. Rate and torque limits are those of
    the trial's config.
    """
    layouts = panel_layouts(robot)
    if not layouts:
        raise SpacebotError(f"{robot} has no solar panels (panel_root_wrench_log is for the 3-D servicers)")
    servo = ServoConfig() if trial.meta.config is None else trial.meta.config.servo
    dt = trial.control_period_s
    plant = Plant(robot, servo, dt)
    model, data = robot.model, robot.model.createData()
    n = len(trial.t)
    out = np.empty((n, len(layouts), 6))
    held = np.clip(trial.qdot_m_cmd, -plant.rate_limit_radps, plant.rate_limit_radps)
    integral = logged_servo_integral(trial.phi_m, held, dt) if plant.velocity_loop else None
    for k in range(n):
        j = min(k, n - 2)
        q, v = trial.q[k], trial.v[k]
        cmd = held[j]
        if integral is not None:  # the velocity loop: its torque, then forward dynamics
            a = plant.forward_dynamics(q, v, plant.servo_torque(v, integral[k], cmd)[0])
        else:
            scale = servo.time_constant_s if servo.model == "lag" else dt
            a, _ = plant.accelerations(q, v, (cmd - v[robot.arm_v]) / scale)
        pin.rnea(model, data, q, v, a)
        out[k] = panel_root_wrenches(robot, data, layouts)
    return out
