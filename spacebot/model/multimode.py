"""Multi-mode appendages: a panel's chain of N virtual joints fitted to its first N modes (eq. 1-3 generalised).

The chain (:mod:`spacebot.model.chain_urdf`: N segments, each on a bending joint and optionally a torsion
joint) gets its inertia from a fixed-base Pinocchio model (:mod:`spacebot.model.chain_mechanics`: CRBA at the
straight configuration gives M); the joint stiffnesses are diagonal, K = diag(k_1..k_N), and are *fitted* so
that the generalized eigenproblem K x = ω² M x has the first N bending eigenfrequencies of the
Euler-Bernoulli cantilever with tip mass (:meth:`spacebot.model.appendage.CantileverBeam.fe_frequencies_hz`),
and the first N torsion eigenfrequencies of the panel as a uniform torsion bar
(:class:`spacebot.model.panel_params.TorsionBar`).
The fit is a least-squares solve on the logarithm of the frequencies, with the exact derivative of an
eigenvalue with respect to a diagonal stiffness, ∂λ_i/∂k_j = x_ij² (x M-normalised).

N = 1 is eq. (3): one link of inertia I_f = m_s l²/3 + m_t l² about the root (what CRBA returns),
and k_1 = (2π f)² I_f. With the default targets f is the FE frequency of the beam; pass the Rayleigh
frequency of eq. (1) as the target to get the paper's K_f exactly.

Damping: D = (2ζ / ω_1) K per family (stiffness-proportional), which gives mode 1 the damping ratio ζ
on the fixed-base chain and, for N = 1, D_f = 2ζ √(K_f I_f), the paper robot's formula; higher modes
get ζ ω_i / ω_1, as structural damping tends to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from spacebot.errors import ParameterError
from spacebot.model.appendage import modal_chain_stiffness, modal_damping, segment_lengths
from spacebot.model.chain_mechanics import (
    chain_frequencies_hz,
    chain_mass_matrix,
    chain_model,
    static_tip_stiffness_n_per_m,
)
from spacebot.model.chain_urdf import (  # the chain's URDF names are importable from here too
    PANEL_COLOR,  # noqa: F401
    TIP_COLOR,  # noqa: F401
    ChainElements,
    chain_elements,  # noqa: F401
    chain_urdf_text,  # noqa: F401
    check_chain_layout,
)
from spacebot.model.panel_params import PanelParams, TorsionBar  # noqa: F401

FIT_TOLERANCE = 1e-6
"""Largest relative frequency error a fit may leave; beyond it :func:`fit_chain` raises."""


def fit_diagonal_stiffness(
    mass_matrix: np.ndarray, targets_hz: np.ndarray, initial: np.ndarray | None = None
) -> np.ndarray:
    """Diagonal K > 0 such that the eigenfrequencies of (K, M) are ``targets_hz`` (ascending).

    One joint: k = (2π f)² M (eq. 3). More: least squares on log f over log k, with the exact
    eigenvalue derivative ∂ log λ_i / ∂ log k_j = k_j x_ij² / λ_i (x M-normalised).

    Raises:
        ParameterError: the targets are not ascending and positive, or no diagonal K reaches them
            (the chain's mass distribution cannot carry that spectrum; try another N).
    """
    M = np.asarray(mass_matrix, dtype=float)
    f = np.asarray(targets_hz, dtype=float)
    n = M.shape[0]
    if f.shape != (n,) or not np.all(f > 0) or np.any(np.diff(f) <= 0):
        raise ParameterError(f"need {n} positive, strictly ascending target frequencies, got {f.tolist()}")
    lam_target = (2.0 * math.pi * f) ** 2
    if n == 1:
        return np.array([lam_target[0] * M[0, 0]])
    log_target = np.log(lam_target)

    def solve(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lam, x = scipy.linalg.eigh(np.diag(np.exp(p)), M)
        return lam, x

    def residual(p: np.ndarray) -> np.ndarray:
        return np.log(np.maximum(solve(p)[0], 1e-300)) - log_target

    def jacobian(p: np.ndarray) -> np.ndarray:
        lam, x = solve(p)
        return (x.T**2) * np.exp(p)[None, :] / lam[:, None]

    if initial is None:
        initial = lam_target * np.diag(M)
    result = scipy.optimize.least_squares(
        residual, np.log(np.asarray(initial, dtype=float)), jac=jacobian, method="lm", xtol=1e-15, ftol=1e-15
    )
    k = np.exp(result.x)
    achieved = chain_frequencies_hz(M, k)
    worst = float(np.max(np.abs(achieved / f - 1.0)))
    if worst > FIT_TOLERANCE:
        raise ParameterError(
            f"no diagonal stiffness gives the chain the frequencies {f.tolist()} Hz (best: {achieved.tolist()}, "
            f"worst relative error {worst:.2e}); the segments' inertia cannot carry that spectrum, try another N"
        )
    return k


@dataclass(frozen=True, eq=False)
class FittedChain:
    """A panel chain with its fitted joint stiffnesses (see :func:`fit_chain`).

    Attributes:
        panel: the panel.
        n_joints: N, the number of bending joints (and of torsion joints, if ``torsion``).
        torsion: whether every segment also has a torsion joint.
        bending_stiffness_nm_per_rad, bending_damping_nms_per_rad: k, d of the bending joints, root to tip.
        torsion_stiffness_nm_per_rad, torsion_damping_nms_per_rad: the same for the torsion joints (or empty).
        bending_targets_hz, bending_frequencies_hz: beam FE targets and the fitted chain's frequencies.
        torsion_targets_hz, torsion_frequencies_hz: torsion-bar targets and the chain's (or empty).
        mass_matrix: CRBA M at the straight configuration, bending joints then torsion joints.
        total_mass_kg: the chain model's mass (Pinocchio).
        elements: the URDF elements of the standalone chain (joint names with prefix ``panel``).
        bending_stiffness_matrix, bending_damping_matrix: K and D over the bending joints: diagonal for the
            frequency fit, coupled for the modal one (``modal``), whose diagonals the per-joint fields hold.
        modal: the bending family fitted mode by mode (:func:`spacebot.model.appendage.modal_chain_stiffness`, on
            tapered segments, every mode damped by the panel's ζ) rather than by a diagonal K.
    """

    panel: PanelParams
    n_joints: int
    torsion: bool
    bending_stiffness_nm_per_rad: np.ndarray
    bending_damping_nms_per_rad: np.ndarray
    torsion_stiffness_nm_per_rad: np.ndarray
    torsion_damping_nms_per_rad: np.ndarray
    bending_targets_hz: np.ndarray
    bending_frequencies_hz: np.ndarray
    torsion_targets_hz: np.ndarray
    torsion_frequencies_hz: np.ndarray
    mass_matrix: np.ndarray
    total_mass_kg: float
    elements: ChainElements
    bending_stiffness_matrix: np.ndarray | None = None
    bending_damping_matrix: np.ndarray | None = None
    modal: bool = False

    def __post_init__(self) -> None:
        if self.bending_stiffness_matrix is None:
            object.__setattr__(self, "bending_stiffness_matrix", np.diag(self.bending_stiffness_nm_per_rad))
        if self.bending_damping_matrix is None:
            object.__setattr__(self, "bending_damping_matrix", np.diag(self.bending_damping_nms_per_rad))

    @property
    def static_tip_stiffness_n_per_m(self) -> float:
        """The chain's tip force / tip deflection (compare with the beam's 3 EI / l³)."""
        return static_tip_stiffness_n_per_m(
            self.bending_stiffness_nm_per_rad, self.elements.joint_positions_m, self.panel.length_m
        )

    def passive_joints(self, prefix: str) -> dict[str, tuple[float, float]]:
        """(stiffness [N m/rad], damping [N m s/rad]) by joint name, for a chain built with ``prefix``."""
        out: dict[str, tuple[float, float]] = {}
        for i in range(self.n_joints):
            if self.torsion:
                out[f"{prefix}_twist{i + 1}"] = (
                    float(self.torsion_stiffness_nm_per_rad[i]),
                    float(self.torsion_damping_nms_per_rad[i]),
                )
            out[f"{prefix}_bend{i + 1}"] = (
                float(self.bending_stiffness_nm_per_rad[i]),
                float(self.bending_damping_nms_per_rad[i]),
            )
        return out


def fit_chain(
    panel: PanelParams,
    n_joints: int = 1,
    *,
    torsion: bool = False,
    bending_targets_hz: np.ndarray | None = None,
    torsion_targets_hz: np.ndarray | None = None,
    n_elements: int = 100,
    modal: bool = False,
) -> FittedChain:
    """Fit the chain's joint stiffnesses to the panel's first N bending (and torsion) modes.

    Default targets: the beam's FE frequencies (``n_elements`` Hermite elements) and the torsion bar's
    exact ones. The straight chain's bending and torsion are decoupled (M has no cross terms: every
    segment's centre of mass is on the panel axis), so each family is fitted on its own block of M.

    ``modal``: the bending family as the paper robot's beam plant is fitted (:mod:`spacebot.model.beam`): tapered
    segments (:func:`spacebot.model.appendage.segment_lengths`), the coupled K that gives the chain the beam's first
    N exact frequencies and modes (:func:`~spacebot.model.appendage.modal_chain_stiffness`), every mode damped by
    the panel's ζ (:func:`~spacebot.model.appendage.modal_damping`); bending only.
    """
    check_chain_layout(n_joints, torsion)
    if modal and (torsion or bending_targets_hz is not None):
        raise ParameterError("the modal fit covers the bending joints at the beam's own modes: no torsion, no targets")
    lengths = segment_lengths(panel.length_m, n_joints).tolist() if modal and n_joints > 1 else None
    model, elements = chain_model(panel, n_joints, torsion=torsion, segment_lengths_m=lengths)
    names = elements.bending_joints + elements.torsion_joints
    M = chain_mass_matrix(model, names)
    nb = len(elements.bending_joints)
    Mb, Mt, Mbt = M[:nb, :nb], M[nb:, nb:], M[:nb, nb:]
    if Mbt.size and np.abs(Mbt).max() > 1e-12 * np.abs(M).max():
        raise ParameterError("bending and torsion of the straight chain are coupled in M; the panel is not symmetric")
    fb = (
        panel.beam().fe_frequencies_hz(n_joints, n_elements)
        if bending_targets_hz is None
        else np.atleast_1d(np.asarray(bending_targets_hz, dtype=float))
    )
    h = panel.length_m / n_joints
    zeta = panel.damping_ratio
    Kb = Db = None
    if modal:
        beam = panel.beam()
        fb = beam.frequencies_hz(n_joints)
        Kb, _ = modal_chain_stiffness(beam, segment_lengths(panel.length_m, n_joints), Mb)
        Db = modal_damping(Mb, Kb, zeta)
        kb, db = np.diag(Kb).copy(), np.diag(Db).copy()
    else:
        kb = fit_diagonal_stiffness(Mb, fb, initial=np.full(nb, panel.bending_stiffness_nm2 / h))
        db = 2.0 * zeta / (2.0 * math.pi * float(fb[0])) * kb
    ft = np.zeros(0)
    kt = dt = np.zeros(0)
    if torsion:
        ft = (
            panel.torsion_bar().frequencies_hz(n_joints)
            if torsion_targets_hz is None
            else np.atleast_1d(np.asarray(torsion_targets_hz, dtype=float))
        )
        kt = fit_diagonal_stiffness(Mt, ft, initial=np.full(n_joints, panel.torsional_stiffness_nm2 / h))
        dt = 2.0 * zeta / (2.0 * math.pi * float(ft[0])) * kt
    return FittedChain(
        panel=panel,
        n_joints=n_joints,
        torsion=torsion,
        bending_stiffness_nm_per_rad=kb,
        bending_damping_nms_per_rad=db,
        torsion_stiffness_nm_per_rad=kt,
        torsion_damping_nms_per_rad=dt,
        bending_targets_hz=fb,
        bending_frequencies_hz=(
            np.sqrt(scipy.linalg.eigh(Kb, Mb, eigvals_only=True)) / (2.0 * math.pi)
            if Kb is not None
            else chain_frequencies_hz(Mb, kb)
        ),
        torsion_targets_hz=ft,
        torsion_frequencies_hz=chain_frequencies_hz(Mt, kt) if torsion else np.zeros(0),
        mass_matrix=M,
        total_mass_kg=float(sum(inertia.mass for inertia in model.inertias)),
        elements=elements,
        bending_stiffness_matrix=Kb,
        bending_damping_matrix=Db,
        modal=modal,
    )
