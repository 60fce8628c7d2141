"""A panel chain's mechanics, its root clamped: the Pinocchio model, the mass matrix M (CRBA at the straight
configuration), the eigenfrequencies of (K, M) and the static tip stiffness of its bending springs."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
import scipy.linalg

from spacebot.model.chain_urdf import ChainElements, chain_elements, chain_urdf_text
from spacebot.model.panel_params import PanelParams


def chain_model(
    panel: PanelParams, n_joints: int, *, torsion: bool = False, segment_lengths_m: Sequence[float] | None = None
) -> tuple[pin.Model, ChainElements]:
    """The fixed-base Pinocchio model of the chain (root clamped), and its elements."""
    elements = chain_elements(panel, n_joints, torsion=torsion, segment_lengths_m=segment_lengths_m)
    model = pin.buildModelFromXML(
        chain_urdf_text(panel, n_joints, torsion=torsion, segment_lengths_m=segment_lengths_m)
    )
    model.gravity.setZero()
    return model, elements


def chain_mass_matrix(model: pin.Model, joint_names: tuple[str, ...]) -> np.ndarray:
    """M of the chain at the straight configuration (CRBA), rows/columns in ``joint_names`` order."""
    data = model.createData()
    M = pin.crba(model, data, pin.neutral(model))
    M = np.triu(M) + np.triu(M, 1).T
    idx = [model.joints[model.getJointId(name)].idx_v for name in joint_names]
    return M[np.ix_(idx, idx)]


def chain_frequencies_hz(mass_matrix: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
    """Eigenfrequencies of M ẍ + diag(k) x = 0, ascending [Hz]."""
    lam = scipy.linalg.eigh(np.diag(stiffness), mass_matrix, eigvals_only=True)
    return np.sqrt(lam) / (2.0 * math.pi)


def static_tip_stiffness_n_per_m(
    bending_stiffness: np.ndarray, joint_positions_m: np.ndarray, length_m: float
) -> float:
    """Tip force over tip deflection of a chain of bending springs: 1 / Σ (l − x_i)² / k_i."""
    arm = length_m - np.asarray(joint_positions_m)
    return float(1.0 / np.sum(arm**2 / np.asarray(bending_stiffness)))
