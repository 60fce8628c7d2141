"""The paper robot's appendage as the cantilever it stands for: a chain of N virtual joints fitted to the
beam's first N modes, the plant of ``plant.appendage = "beam"`` (the controller keeps eq. 1-3's one joint).

The chain is :func:`spacebot.model.urdf.build_urdf`'s: N equal segments, each carrying 1/N of the strip's
mass, the tip mass on the last. Its mass matrix M is the appendage block of CRBA (the appendage's own
inertia about its joints, which neither the base nor the arm changes: the fixed-base chain); the
diagonal joint stiffness K is fitted so that K x = ω² M x has the first N eigenfrequencies of the
Euler-Bernoulli cantilever with its tip mass (:meth:`spacebot.model.appendage.CantileverBeam.fe_frequencies_hz`
on :func:`spacebot.model.appendage.beam_from_params`, the beam whose Rayleigh frequency, eq. 1, gives the
paper's K_f) — the fit of the servicers' panels (:func:`spacebot.model.multimode.fit_diagonal_stiffness`:
least squares on the logarithm of the frequencies). The paper's strip is light against its tip mass
(35 g against 320 g), and for some N (3, 5 …) no diagonal K of equal segments reaches every mode
exactly; the least-squares K is then scaled so that the first mode is exact (scaling K scales every ω²),
and the higher ones stay within a few per cent (:attr:`BeamFit.frequencies_hz`).
Damping is stiffness-proportional, D = (2ζ / ω_1) K, so mode 1 keeps the paper's damping ratio ζ.
The F/T sensor reads the root joint.

The descriptions for N = 1 … :data:`BEAM_JOINTS_MAX` are committed in ``urdf/beam/`` (written by
``scripts/make_urdf.py``), so that running a trial needs no URDF writer:
:func:`spacebot.model.registry.beam_robot` loads them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin
import scipy.linalg
import scipy.optimize

from spacebot.errors import ParameterError
from spacebot.model.appendage import beam_from_params
from spacebot.model.companion import Companion, PassiveJoint
from spacebot.model.multimode import chain_frequencies_hz, fit_diagonal_stiffness
from spacebot.model.params import PAPER_ROBOT, RobotParams
from spacebot.model.registry import BEAM_JOINTS_MAX, beam_urdf_path
from spacebot.model.robot import SpaceRobot
from spacebot.model.urdf import appendage_joint_names, chain_stiffness_factor, companion, urdf_text

FIT_REGULARISATION = 1e-3
"""Weight of log k − log(EI / h) beside the log-frequency errors, where no diagonal K is exact."""

__all__ = ["BEAM_JOINTS_MAX", "BeamFit", "beam_files", "fit_beam"]


@dataclass(frozen=True, eq=False)
class BeamFit:
    """A fitted beam chain.

    Attributes:
        n_joints: N.
        mass_matrix: M, the fixed-base chain's inertia about its joints [kg m²].
        stiffness_nm_per_rad, damping_nms_per_rad: k_i and d_i of the joints, root to tip (eq. 5 per joint).
        targets_hz: the first N eigenfrequencies of the FE cantilever with its tip mass.
        frequencies_hz: the fitted chain's, on a fixed base.
        urdf_text, companion: the robot's description (the companion has the fitted joints and the
            F/T sensor on the root joint).
    """

    n_joints: int
    mass_matrix: np.ndarray
    stiffness_nm_per_rad: np.ndarray
    damping_nms_per_rad: np.ndarray
    targets_hz: np.ndarray
    frequencies_hz: np.ndarray
    urdf_text: str
    companion: Companion


def _beam_ei(params: RobotParams) -> float:
    return beam_from_params(params.appendage).bending_stiffness_nm2


def fit_stiffness(mass_matrix: np.ndarray, targets_hz: np.ndarray, initial: np.ndarray) -> np.ndarray:
    """Diagonal K whose first eigenfrequency with M is ``targets_hz[0]`` exactly and whose others are the
    targets' in the least-squares sense on log ω² (exactly, where a diagonal K reaches them).

    :func:`spacebot.model.multimode.fit_diagonal_stiffness` first; where no diagonal K reaches every target,
    the least-squares K from ``initial`` scaled by (ω_1^target / ω_1)².
    """
    try:
        return fit_diagonal_stiffness(mass_matrix, targets_hz, initial=initial)
    except ParameterError:
        pass
    log_target = np.log((2.0 * math.pi * np.asarray(targets_hz)) ** 2)

    p0 = np.log(initial)

    def residual(p: np.ndarray) -> np.ndarray:
        lam = scipy.linalg.eigh(np.diag(np.exp(p)), mass_matrix, eigvals_only=True)
        # a faint pull towards EI / h makes the optimum unique (its valley is flat) and so reproducible
        return np.concatenate([np.log(lam) - log_target, FIT_REGULARISATION * (p - p0)])

    best = scipy.optimize.least_squares(residual, p0, xtol=1e-14, ftol=1e-14, gtol=1e-14)
    # the valley stays flat to about 1e-5 across BLAS builds and thread counts: keep 3 digits of the
    # shape, then make mode 1 exact (a well-conditioned scale), so the result is the same everywhere
    k = np.array([float(f"{x:.3g}") for x in np.exp(best.x)])
    return k * (targets_hz[0] / chain_frequencies_hz(mass_matrix, k)[0]) ** 2


def fit_beam(n_joints: int, params: RobotParams = PAPER_ROBOT) -> BeamFit:
    """Fit the N-joint chain of the robot's appendage to the cantilever's first N modes (see the module docstring)."""
    chain_stiffness_factor(n_joints)  # checks the count
    text = urdf_text(params, n_joints)
    sketch = SpaceRobot.from_description(text, companion(params, n_joints))
    H = pin.crba(sketch.model, sketch.model.createData(), sketch.initial_configuration())
    M = H[np.ix_(sketch.app_v, sketch.app_v)]
    M = 0.5 * (M + M.T)
    targets = beam_from_params(params.appendage).fe_frequencies_hz(n_joints)
    segment_stiffness = _beam_ei(params) * n_joints / params.appendage.length_m  # EI / h
    k = fit_stiffness(M, targets, initial=np.full(n_joints, segment_stiffness))
    d = 2.0 * params.appendage.damping_ratio / (2.0 * math.pi * float(targets[0])) * k
    names = appendage_joint_names(n_joints)
    # to 6 significant digits: where no K is exact the least-squares optimum is flat, and its last digits
    # depend on the eigen-solver's round-off; the files stay the same everywhere
    k, d = (np.array([float(f"{x:.6g}") for x in values]) for values in (k, d))
    passive = {name: PassiveJoint(float(ki), float(di)) for name, ki, di in zip(names, k, d, strict=True)}
    described = replace(
        companion(params, n_joints),
        passive_joints=passive,
        ft_joints=names[:1],
        description=f"the paper's robot, its appendage the cantilever as {n_joints} fitted virtual joints (the beam plant)",
    )
    return BeamFit(n_joints, M, k, d, targets, chain_frequencies_hz(M, k), text, described)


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
