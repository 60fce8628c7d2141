"""A flexible solar panel's parameters: a uniform plate clamped at its root with a tip mass, its out-of-plane
bending as an Euler-Bernoulli cantilever and its twist as a uniform torsion bar (the fits' targets)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from spacebot.errors import ParameterError
from spacebot.model.appendage import CantileverBeam


@dataclass(frozen=True)
class TorsionBar:
    """A uniform bar clamped at its root and free at its tip, in torsion (Saint-Venant), with a tip inertia.

    Attributes:
        torsional_stiffness_nm2: GJ [N m²].
        length_m: l [m].
        polar_inertia_kg_m2: J_s, the whole bar's mass moment of inertia about its axis [kg m²].
        tip_polar_inertia_kg_m2: J_t, a rigid body at the tip, about the same axis [kg m²].
    """

    torsional_stiffness_nm2: float
    length_m: float
    polar_inertia_kg_m2: float
    tip_polar_inertia_kg_m2: float = 0.0

    def __post_init__(self) -> None:
        if not (self.torsional_stiffness_nm2 > 0 and self.length_m > 0 and self.polar_inertia_kg_m2 > 0):
            raise ParameterError(
                f"GJ, length and J_s must be > 0, got {self.torsional_stiffness_nm2}, {self.length_m}, "
                f"{self.polar_inertia_kg_m2}"
            )
        if not self.tip_polar_inertia_kg_m2 >= 0:
            raise ParameterError(f"tip polar inertia must be >= 0, got {self.tip_polar_inertia_kg_m2}")

    def frequencies_hz(self, n_modes: int = 1) -> np.ndarray:
        """The first ``n_modes`` torsion eigenfrequencies, exactly.

        With θ(x) = sin(κx), the tip condition GJ θ'(l) = J_t ω² θ(l) gives β tan β = J_s / J_t,
        β = κ l, and ω = β √(GJ / (l J_s)); for J_t = 0, β = (2k − 1) π / 2.
        """
        if n_modes < 1:
            raise ParameterError(f"n_modes must be >= 1, got {n_modes}")
        js, jt = self.polar_inertia_kg_m2, self.tip_polar_inertia_kg_m2
        if jt == 0.0:
            beta = (np.arange(n_modes) + 0.5) * math.pi
        else:

            def f(b: float) -> float:
                return js * math.cos(b) - jt * b * math.sin(b)

            beta = np.array(
                [scipy.optimize.brentq(f, k * math.pi, (k + 0.5) * math.pi, xtol=1e-15) for k in range(n_modes)]
            )
        omega = beta * math.sqrt(self.torsional_stiffness_nm2 / (self.length_m * js))
        return omega / (2.0 * math.pi)


@dataclass(frozen=True)
class PanelParams:
    """A flexible panel: a uniform plate clamped at its root, with a tip mass along its outer edge.

    The tip mass is a slender bar across the width at the free end (an edge stiffener or a hinge
    bracket): a point mass for out-of-plane bending, m_t w²/12 about the panel's long axis.

    Attributes:
        length_m: l [m], root to tip.
        width_m: w [m].
        thickness_m: t [m] (inertia and visuals; 0 is allowed, a plate of no thickness).
        beam_mass_kg: m_s [kg], uniform over the plate.
        tip_mass_kg: m_t [kg].
        bending_stiffness_nm2: out-of-plane EI [N m²].
        torsional_stiffness_nm2: GJ [N m²] (used when the chain has torsion joints).
        damping_ratio: ζ of the first mode of each family (bending, torsion).
    """

    length_m: float
    width_m: float
    thickness_m: float
    beam_mass_kg: float
    tip_mass_kg: float
    bending_stiffness_nm2: float
    torsional_stiffness_nm2: float
    damping_ratio: float = 0.005

    def __post_init__(self) -> None:
        for name in ("length_m", "width_m", "beam_mass_kg", "bending_stiffness_nm2", "torsional_stiffness_nm2"):
            if not getattr(self, name) > 0:
                raise ParameterError(f"PanelParams.{name} must be > 0, got {getattr(self, name)}")
        for name in ("thickness_m", "tip_mass_kg", "damping_ratio"):
            if not getattr(self, name) >= 0:
                raise ParameterError(f"PanelParams.{name} must be >= 0, got {getattr(self, name)}")

    @property
    def mass_kg(self) -> float:
        """m_s + m_t."""
        return self.beam_mass_kg + self.tip_mass_kg

    def beam(self) -> CantileverBeam:
        """The Euler-Bernoulli cantilever of the out-of-plane bending (the FE targets)."""
        return CantileverBeam(self.bending_stiffness_nm2, self.length_m, self.beam_mass_kg, self.tip_mass_kg)

    def torsion_bar(self) -> TorsionBar:
        """The torsion bar of the panel: J_s = m_s (w² + t²) / 12, J_t = m_t w² / 12."""
        w, t = self.width_m, self.thickness_m
        return TorsionBar(
            self.torsional_stiffness_nm2,
            self.length_m,
            self.beam_mass_kg * (w**2 + t**2) / 12.0,
            self.tip_mass_kg * w**2 / 12.0,
        )
