"""The flexible appendage and its virtual joint model, eq. (1)-(3), with a finite-element check.

A cantilever with a tip mass (Fig. 2a) is replaced by one rigid link on a passive spring joint
(Fig. 2b); the joint stiffness K_f makes the joint's eigenfrequency (eq. 2) equal the beam's first
eigenfrequency from Rayleigh's method (eq. 1). :meth:`CantileverBeam.fe_frequencies_hz` solves the
same beam with Euler-Bernoulli finite elements, as an independent check of eq. (1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from spacebot.errors import ParameterError
from spacebot.model.params import AppendageParams

RAYLEIGH_MASS_FACTOR = 33.0 / 140.0
"""Share of the beam's mass that Rayleigh's method puts at the tip (eq. 1)."""


@dataclass(frozen=True)
class CantileverBeam:
    """A uniform Euler-Bernoulli cantilever with a point tip mass.

    Attributes:
        bending_stiffness_nm2: EI [N m²].
        length_m: l_f [m].
        beam_mass_kg: m_s [kg], spread uniformly along the beam.
        tip_mass_kg: m_t [kg], a point mass at the free end.
    """

    bending_stiffness_nm2: float
    length_m: float
    beam_mass_kg: float
    tip_mass_kg: float

    def __post_init__(self) -> None:
        if self.bending_stiffness_nm2 <= 0 or self.length_m <= 0:
            raise ParameterError(f"EI and length must be positive, got {self.bending_stiffness_nm2}, {self.length_m}")
        if self.beam_mass_kg < 0 or self.tip_mass_kg < 0 or self.beam_mass_kg + self.tip_mass_kg <= 0:
            raise ParameterError(f"masses must be >= 0 and not both zero, got {self.beam_mass_kg}, {self.tip_mass_kg}")

    @property
    def tip_stiffness_n_per_m(self) -> float:
        """Static stiffness at the tip, 3 EI / l_f³."""
        return 3.0 * self.bending_stiffness_nm2 / self.length_m**3

    def rayleigh_frequency_hz(self) -> float:
        """First eigenfrequency f_b from Rayleigh's method, eq. (1)."""
        m_eff = self.tip_mass_kg + RAYLEIGH_MASS_FACTOR * self.beam_mass_kg
        return math.sqrt(self.tip_stiffness_n_per_m / m_eff) / (2.0 * math.pi)

    def fe_frequencies_hz(self, n_modes: int = 1, n_elements: int = 100) -> np.ndarray:
        """The first ``n_modes`` eigenfrequencies from a Hermite-cubic finite-element model.

        Consistent mass matrices, the tip mass lumped on the last translational DoF, the root
        clamped. Solved as the generalized eigenproblem M x = (1/ω²) K x, which stays well posed
        for a massless beam.
        """
        if n_elements < 1 or not 1 <= n_modes <= 2 * n_elements:
            raise ParameterError(f"need n_elements >= 1 and 1 <= n_modes <= 2 n_elements, got {n_modes}, {n_elements}")
        h = self.length_m / n_elements
        EI, mu = self.bending_stiffness_nm2, self.beam_mass_kg / self.length_m
        k = EI / h**3 * np.array(
            [[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
             [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]]
        )  # fmt: skip
        m = mu * h / 420.0 * np.array(
            [[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
             [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]]
        )  # fmt: skip
        n_dof = 2 * (n_elements + 1)
        K, M = np.zeros((n_dof, n_dof)), np.zeros((n_dof, n_dof))
        for e in range(n_elements):
            dofs = slice(2 * e, 2 * e + 4)
            K[dofs, dofs] += k
            M[dofs, dofs] += m
        M[-2, -2] += self.tip_mass_kg
        K, M = K[2:, 2:], M[2:, 2:]  # clamp the root: no deflection, no slope
        inv_omega2 = scipy.linalg.eigh(M, K, eigvals_only=True)[::-1]
        return np.sqrt(1.0 / inv_omega2[:n_modes]) / (2.0 * math.pi)


def virtual_joint_frequency_hz(stiffness_nm_per_rad: float, link_inertia_kg_m2: float) -> float:
    """Eigenfrequency of the virtual joint model, eq. (2): f_j = sqrt(K_f / I_f) / 2π."""
    if stiffness_nm_per_rad <= 0 or link_inertia_kg_m2 <= 0:
        raise ParameterError(f"K_f and I_f must be positive, got {stiffness_nm_per_rad}, {link_inertia_kg_m2}")
    return math.sqrt(stiffness_nm_per_rad / link_inertia_kg_m2) / (2.0 * math.pi)


def joint_stiffness(beam: CantileverBeam, link_inertia_kg_m2: float) -> float:
    """K_f of eq. (3): the stiffness that makes eq. (2) equal eq. (1), K_f = (2π f_b)² I_f."""
    if link_inertia_kg_m2 <= 0:
        raise ParameterError(f"I_f must be positive, got {link_inertia_kg_m2}")
    return (2.0 * math.pi * beam.rayleigh_frequency_hz()) ** 2 * link_inertia_kg_m2


def beam_from_params(app: AppendageParams) -> CantileverBeam:
    """The cantilever consistent with the paper's K_f: EI from eq. (3) solved for EI."""
    m_eff = app.tip_mass_kg + RAYLEIGH_MASS_FACTOR * app.beam_mass_kg
    EI = app.stiffness_nm_per_rad * app.length_m**3 * m_eff / (3.0 * app.link_inertia_kg_m2)
    return CantileverBeam(EI, app.length_m, app.beam_mass_kg, app.tip_mass_kg)
