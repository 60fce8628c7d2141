"""The paper robot's appendage as the cantilever it stands for: a chain of N virtual joints with the beam's
first N modes, the plant of ``plant.appendage = "beam"`` (the controller keeps eq. 1-3's one joint).

The reference is the Euler-Bernoulli cantilever of :func:`spacebot.model.appendage.beam_from_params`: the
strip whose Rayleigh frequency (eq. 1) gives the paper's K_f, with the declared tip cube, its mass and its
rotary inertia (:class:`spacebot.model.appendage.CantileverBeam`, exact modes).

The chain (:func:`spacebot.model.urdf.build_urdf`): N rigid segments whose lengths fall linearly from root to
tip (:func:`segment_lengths`, the first :data:`~spacebot.model.params.BEAM_SEGMENT_TAPER` times the last),
each carrying the strip's mass by length, the tip cube on the last. Its mass matrix M is the appendage block
of CRBA at φ_f = 0 (the chain on a fixed base, :meth:`~spacebot.model.robot.SpaceRobot.fixed_base_appendage_inertia`). Its stiffness is the one matrix that gives the chain the
beam's first N frequencies *and* modes as close to the beam's as the chain can hold them:

1. each beam mode W_i is projected on the chain in the kinetic-energy metric, the joint angles φ_i whose
   motion best matches W_i mass element by mass element: M φ_i = ∫ g(x) W_i(x) dm + J_t g_tip W_i'(l_f),
   g the chain's lever arms (this keeps the root moment of each mode's inertia forces, what the F/T reads);
2. the φ_i are made M-orthonormal in order (Gram-Schmidt: mode 1 stays as projected), Φ;
3. K = M Φ diag(ω_i²) Φᵀ M, whose generalized eigenproblem K x = ω² M x has exactly the ω_i and Φ.

K is symmetric positive definite and couples neighbouring joints (a bent strip's curvature is shared by
neighbouring segments). Damping is modal, D = M Φ diag(2 ζ_i ω_i) Φᵀ M
(:func:`spacebot.model.appendage.modal_damping`, the plant's
``plant.beam_damping_ratio``). The F/T sensor reads the root joint: its moment is (K φ_f + D φ̇_f)₁.

The descriptions for N = 1 … :data:`BEAM_JOINTS_MAX` are committed in ``urdf/beam/`` (written by
``scripts/make_urdf.py``, with the default ζ), so that running a trial needs no URDF writer:
:func:`spacebot.model.registry.beam_robot` loads them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg

from spacebot.model.appendage import (
    CantileverBeam,
    beam_from_params,
    modal_chain_stiffness,
    modal_damping,
    segment_lengths,
)
from spacebot.model.companion import Companion, PassiveJoint
from spacebot.model.params import BEAM_DAMPING_RATIO, PAPER_ROBOT, RobotParams
from spacebot.model.registry import BEAM_JOINTS_MAX, beam_urdf_path
from spacebot.model.robot import SpaceRobot
from spacebot.model.urdf import appendage_joint_names, companion, urdf_text

__all__ = ["BEAM_JOINTS_MAX", "BeamFit", "beam_files", "fit_beam", "segment_lengths"]


@dataclass(frozen=True, eq=False)
class BeamFit:
    """A chain fitted to the beam.

    Attributes:
        n_joints: N.
        beam: the Euler-Bernoulli reference.
        segment_lengths_m: the chain's segments, root to tip [m].
        joint_positions_m: each joint's distance from the root [m].
        mass_matrix: M, the fixed-base chain's inertia about its joints [kg m²].
        modes: Φ, the M-orthonormal joint-angle modes, one column per mode.
        stiffness_matrix, damping_matrix: K and D of eq. (5) over the chain's joints (D for ζ = :data:`BEAM_DAMPING_RATIO`).
        targets_hz: the beam's first N eigenfrequencies; frequencies_hz: the chain's, on a fixed base.
        urdf_text, companion: the robot's description (the companion has the matrices and the F/T sensor on
            the root joint).
    """

    n_joints: int
    beam: CantileverBeam
    segment_lengths_m: np.ndarray
    joint_positions_m: np.ndarray
    mass_matrix: np.ndarray
    modes: np.ndarray
    stiffness_matrix: np.ndarray
    damping_matrix: np.ndarray
    targets_hz: np.ndarray
    frequencies_hz: np.ndarray
    urdf_text: str
    companion: Companion

    def tip_deflection(self, phi: np.ndarray) -> float:
        """The chain's tip deflection for small joint angles ``phi`` [m]: Σ φ_j (l_f − x_j)."""
        return float(np.asarray(phi) @ (self.beam.length_m - self.joint_positions_m))

    def root_moment_per_tip_deflection(self) -> np.ndarray:
        """(K φ_i)₁ / tip deflection of φ_i for each chain mode i [N m/m], to compare with the beam's
        :meth:`~spacebot.model.appendage.CantileverBeam.root_moment_per_tip_deflection`."""
        moments = self.stiffness_matrix[0] @ self.modes
        return np.array([m / self.tip_deflection(self.modes[:, i]) for i, m in enumerate(moments)])


def fit_beam(n_joints: int, params: RobotParams = PAPER_ROBOT) -> BeamFit:
    """The N-joint chain of the robot's appendage with the beam's first N modes (see the module docstring)."""
    beam = beam_from_params(params.appendage)
    lengths = segment_lengths(params.appendage.length_m, n_joints)
    text = urdf_text(params, n_joints, lengths.tolist() if n_joints > 1 else None)
    sketch = SpaceRobot.from_description(text, companion(params, n_joints))
    M = sketch.fixed_base_appendage_inertia()
    targets = beam.frequencies_hz(n_joints)
    K, modes = modal_chain_stiffness(beam, lengths, M)
    # 9 significant digits: the files are the same on every machine (the last digits of an eigen-solver's
    # round-off differ across BLAS builds), and symmetric to the bit
    K = _rounded(0.5 * (K + K.T))
    D = _rounded(modal_damping(M, K, BEAM_DAMPING_RATIO))
    names = appendage_joint_names(n_joints)
    passive = {name: PassiveJoint(float(K[i, i]), float(D[i, i])) for i, name in enumerate(names)}
    described = replace(
        companion(params, n_joints),
        passive_joints=passive,
        stiffness_matrix=tuple(tuple(float(x) for x in row) for row in K) if n_joints > 1 else (),
        damping_matrix=tuple(tuple(float(x) for x in row) for row in D) if n_joints > 1 else (),
        ft_joints=names[:1],
        description=f"the paper's robot, its appendage the cantilever as {n_joints} virtual joints with its first "
        f"{n_joints} modes (the beam plant)",
    )
    lam, fitted = scipy.linalg.eigh(K, M)
    return BeamFit(
        n_joints=n_joints,
        beam=beam,
        segment_lengths_m=lengths,
        joint_positions_m=np.concatenate([[0.0], np.cumsum(lengths)[:-1]]),
        mass_matrix=M,
        modes=fitted * np.sign(np.sum(modes * (M @ fitted), axis=0)),  # each the sign of its beam mode
        stiffness_matrix=K,
        damping_matrix=D,
        targets_hz=targets,
        frequencies_hz=np.sqrt(lam) / (2.0 * math.pi),
        urdf_text=text,
        companion=described,
    )


def _rounded(matrix: np.ndarray) -> np.ndarray:
    return np.array([[float(f"{x:.9g}") for x in row] for row in matrix])


def beam_files() -> dict[str, str]:
    """The committed beam-plant descriptions, N = 1 … :data:`BEAM_JOINTS_MAX`: file path relative to
    ``urdf/`` → text (the URDF and its companion)."""
    out: dict[str, str] = {}
    for n in range(1, BEAM_JOINTS_MAX + 1):
        fit, path = fit_beam(n), beam_urdf_path(n)
        out[str(path.relative_to(path.parents[1]))] = fit.urdf_text
        companion_path = path.with_name(path.stem + ".spacebot.json")
        out[str(companion_path.relative_to(path.parents[1]))] = fit.companion.to_json()
    return out
