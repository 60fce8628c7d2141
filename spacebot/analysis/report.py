"""A short model report: the robot's masses, the virtual joint, and the null-space authority γ."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from spacebot.dynamics import coupled_dynamics, null_space_authority
from spacebot.errors import SpacebotError
from spacebot.model.appendage import beam_from_params, virtual_joint_frequency_hz
from spacebot.model.params import PAPER_ROBOT, RobotParams
from spacebot.model.robot import SpaceRobot


@dataclass(frozen=True)
class ModelReport:
    """Figures that characterise a robot model at its initial configuration."""

    total_mass_kg: float
    link_masses_kg: dict[str, float]
    stiffness_nm_per_rad: float
    damping_nms_per_rad: float
    fixed_base_frequency_hz: float
    free_floating_frequency_hz: float
    rayleigh_frequency_hz: float
    fe_frequency_hz: float
    gamma_initial: float
    H_hat_f: float

    def __str__(self) -> str:
        masses = ", ".join(f"{k} {v:.3f}" for k, v in self.link_masses_kg.items())
        return "\n".join(
            [
                f"total mass                      {self.total_mass_kg:.3f} kg  ({masses})",
                f"K_f, D_f (eq. 5)                {self.stiffness_nm_per_rad:.3f} N m/rad, {self.damping_nms_per_rad:.2e} N m s/rad",
                f"beam f_b: Rayleigh eq. (1) / FE {self.rayleigh_frequency_hz:.4f} Hz / {self.fe_frequency_hz:.4f} Hz",
                f"virtual joint f_j, eq. (2)      {self.fixed_base_frequency_hz:.4f} Hz (base fixed, I_f)",
                f"free-floating mode              {self.free_floating_frequency_hz:.4f} Hz (base free, arm held; Ĥ_f = {self.H_hat_f:.4f} kg m²)",
                f"null-space authority γ          {self.gamma_initial:.4f} at φ_m = initial",
            ]
        )


def _body_name(robot: SpaceRobot, joint_id: int) -> str:
    """The URDF link a joint carries (the base for the root joint)."""
    for frame in robot.model.frames:
        if frame.parentJoint == joint_id and frame.type == pin.FrameType.BODY:
            return str(frame.name)
    return str(robot.model.names[joint_id])


def model_report(robot: SpaceRobot, params: RobotParams = PAPER_ROBOT) -> ModelReport:
    """Compute the :class:`ModelReport` of ``robot`` (whose beam data come from ``params``).

    The report is the paper's: one virtual joint. Chains of virtual joints (the servicers) have
    their own summary in ``spacebot report --robot NAME``.
    """
    if robot.n_app != 1:
        raise SpacebotError(
            f"model_report describes a one-joint appendage (eq. 1-3); {robot} has {robot.n_app} virtual joints: "
            "use `spacebot report --robot NAME` or spacebot.model.multimode.fit_chain for chains"
        )
    model = robot.model
    q0 = robot.initial_configuration()
    dyn = coupled_dynamics(robot, q0, np.zeros(model.nv))
    k = float(robot.stiffness[0])
    beam = beam_from_params(params.appendage)
    H_f = float(dyn.H_hat_f[0, 0])
    return ModelReport(
        total_mass_kg=robot.total_mass_kg,
        link_masses_kg={_body_name(robot, i): model.inertias[i].mass for i in range(1, model.njoints)},
        stiffness_nm_per_rad=k,
        damping_nms_per_rad=float(robot.damping[0]),
        fixed_base_frequency_hz=virtual_joint_frequency_hz(k, params.appendage.link_inertia_kg_m2),
        free_floating_frequency_hz=math.sqrt(k / H_f) / (2 * math.pi),
        rayleigh_frequency_hz=beam.rayleigh_frequency_hz(),
        fe_frequency_hz=float(beam.fe_frequencies_hz(1)[0]),
        gamma_initial=null_space_authority(robot, q0),
        H_hat_f=H_f,
    )
