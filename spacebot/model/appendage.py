"""The flexible appendage and its virtual joint model, eq. (1)-(3), and the beam it stands for.

A cantilever with a tip mass (Fig. 2a) is replaced by one rigid link on a passive spring joint
(Fig. 2b); the joint stiffness K_f makes the joint's eigenfrequency (eq. 2) equal the beam's first
eigenfrequency from Rayleigh's method (eq. 1).

The beam itself is the Euler-Bernoulli cantilever with a rigid tip body: its mass m_t and its rotary
inertia J_t about its centre, which sits at the free end. Its modes are exact
(:meth:`CantileverBeam.frequencies_hz` and :meth:`CantileverBeam.mode_shape` solve the characteristic
equation); :meth:`CantileverBeam.fe_frequencies_hz` solves the same beam with Hermite finite elements,
an independent check of both. The tip body's rotary inertia barely moves the first mode, where the tip
translates, but lowers the second by a third, where the tip body rocks.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from spacebot.errors import ParameterError
from spacebot.model.params import BEAM_SEGMENT_TAPER, AppendageParams

RAYLEIGH_MASS_FACTOR = 33.0 / 140.0
"""Share of the beam's mass that Rayleigh's method puts at the tip (eq. 1)."""


@dataclass(frozen=True)
class ModeShape:
    """W(x) = a (cosh κx − cos κx) + b (sinh κx − sin κx), a mode of a beam clamped at x = 0.

    Attributes:
        kappa_per_m: κ [1/m].
        a, b: the coefficients (W in the units the mode was scaled to).
    """

    kappa_per_m: float
    a: float
    b: float

    def deflection(self, x: np.ndarray) -> np.ndarray:
        """W(x)."""
        k = self.kappa_per_m * np.asarray(x, dtype=float)
        return self.a * (np.cosh(k) - np.cos(k)) + self.b * (np.sinh(k) - np.sin(k))

    def slope(self, x: np.ndarray) -> np.ndarray:
        """dW/dx."""
        k = self.kappa_per_m * np.asarray(x, dtype=float)
        return self.kappa_per_m * (self.a * (np.sinh(k) + np.sin(k)) + self.b * (np.cosh(k) - np.cos(k)))

    def curvature(self, x: np.ndarray) -> np.ndarray:
        """d²W/dx²."""
        k = self.kappa_per_m * np.asarray(x, dtype=float)
        return self.kappa_per_m**2 * (self.a * (np.cosh(k) + np.cos(k)) + self.b * (np.sinh(k) + np.sin(k)))


@dataclass(frozen=True)
class CantileverBeam:
    """A uniform Euler-Bernoulli cantilever with a rigid body at its free end.

    Attributes:
        bending_stiffness_nm2: EI [N m²].
        length_m: l_f [m].
        beam_mass_kg: m_s [kg], spread uniformly along the beam.
        tip_mass_kg: m_t [kg], the tip body's mass, its centre at the free end.
        tip_rotary_inertia_kg_m2: J_t [kg m²], the tip body's moment of inertia about its centre and the
            bending axis (0: a point mass).
    """

    bending_stiffness_nm2: float
    length_m: float
    beam_mass_kg: float
    tip_mass_kg: float
    tip_rotary_inertia_kg_m2: float = 0.0

    def __post_init__(self) -> None:
        if not (self.bending_stiffness_nm2 > 0 and self.length_m > 0):
            raise ParameterError(f"EI and length must be positive, got {self.bending_stiffness_nm2}, {self.length_m}")
        if not (self.beam_mass_kg >= 0 and self.tip_mass_kg >= 0 and self.beam_mass_kg + self.tip_mass_kg > 0):
            raise ParameterError(f"masses must be >= 0 and not both zero, got {self.beam_mass_kg}, {self.tip_mass_kg}")
        if not self.tip_rotary_inertia_kg_m2 >= 0:
            raise ParameterError(f"the tip body's rotary inertia must be >= 0, got {self.tip_rotary_inertia_kg_m2}")

    @property
    def tip_stiffness_n_per_m(self) -> float:
        """Static stiffness at the tip, 3 EI / l_f³."""
        return 3.0 * self.bending_stiffness_nm2 / self.length_m**3

    def rayleigh_frequency_hz(self) -> float:
        """First eigenfrequency f_b from Rayleigh's method, eq. (1) (the tip body as a point mass)."""
        m_eff = self.tip_mass_kg + RAYLEIGH_MASS_FACTOR * self.beam_mass_kg
        return math.sqrt(self.tip_stiffness_n_per_m / m_eff) / (2.0 * math.pi)

    def _boundary_rows(self, beta: float) -> np.ndarray:
        """The free end's two conditions on (a, b) of :class:`ModeShape` at β = κ l_f, each divided by the
        power of κ it carries: the moment, EI W'' = J_t ω² W', and the shear, EI W''' = −m_t ω² W, with
        ω² = EI κ⁴ / μ, α = m_t / m_s and η = J_t / (m_s l_f²)."""
        alpha = self.tip_mass_kg / self.beam_mass_kg
        eta = self.tip_rotary_inertia_kg_m2 / (self.beam_mass_kg * self.length_m**2)
        ch, sh, c, s = math.cosh(beta), math.sinh(beta), math.cos(beta), math.sin(beta)
        return np.array(
            [
                [(ch + c) - eta * beta**3 * (sh + s), (sh + s) - eta * beta**3 * (ch - c)],
                [(sh - s) + alpha * beta * (ch - c), (ch + c) + alpha * beta * (sh - s)],
            ]
        )

    def characteristic(self, beta: float) -> float:
        """The frequency equation at β = κ l_f: the determinant of the free end's conditions, divided by
        cosh²β (so that it stays of order one); a mode wherever it is zero. Without a tip body it is
        2 (1 + cos β cosh β) / cosh²β, the textbook cantilever's."""
        return float(np.linalg.det(self._boundary_rows(beta))) / math.cosh(beta) ** 2

    def eigenvalues_beta(self, n_modes: int = 1) -> np.ndarray:
        """The first ``n_modes`` roots β_i of :meth:`characteristic`, ascending: bracketed on a grid of 0.01
        (the roots are about π apart), then Brent's method to 1e-14."""
        if isinstance(n_modes, bool) or not isinstance(n_modes, int) or n_modes < 1:
            raise ParameterError(f"n_modes must be an integer >= 1, got {n_modes!r}")
        if not self.beam_mass_kg > 0:
            raise ParameterError("the exact modes need a beam with mass; a massless beam has one mode (eq. 1)")
        roots: list[float] = []
        lo = 1e-6
        f_lo = self.characteristic(lo)
        while len(roots) < n_modes:
            hi = lo + 0.01
            f_hi = self.characteristic(hi)
            if f_lo * f_hi < 0.0:
                roots.append(float(scipy.optimize.brentq(self.characteristic, lo, hi, xtol=1e-14)))
            lo, f_lo = hi, f_hi
        return np.array(roots)

    def frequencies_hz(self, n_modes: int = 1) -> np.ndarray:
        """The first ``n_modes`` eigenfrequencies, exact: f_i = β_i² √(EI / (μ l_f⁴)) / 2π, μ = m_s / l_f."""
        beta = self.eigenvalues_beta(n_modes)
        mu = self.beam_mass_kg / self.length_m
        return beta**2 * math.sqrt(self.bending_stiffness_nm2 / (mu * self.length_m**4)) / (2.0 * math.pi)

    def mode_shape(self, mode: int) -> ModeShape:
        """Mode ``mode`` (1 is the first): max |W| = 1 over the beam, W(l_f) ≥ 0."""
        beta = float(self.eigenvalues_beta(mode)[-1])
        rows = self._boundary_rows(beta)
        a, b = rows[0, 1], -rows[0, 0]  # the moment condition's null vector (the shear's agrees at a root)
        raw = ModeShape(beta / self.length_m, a, b)
        x = np.linspace(0.0, self.length_m, 2001)
        w = raw.deflection(x)
        scale = (1.0 if w[-1] >= 0.0 else -1.0) / float(np.abs(w).max())
        return ModeShape(raw.kappa_per_m, a * scale, b * scale)

    def root_moment_per_tip_deflection(self, mode: int) -> float:
        """EI W''(0) / W(l_f) of mode ``mode`` [N m/m]: the moment an F/T sensor at the root reads per metre
        of tip deflection in that mode."""
        shape = self.mode_shape(mode)
        root, tip = shape.curvature(np.zeros(1))[0], shape.deflection(np.array([self.length_m]))[0]
        return float(self.bending_stiffness_nm2 * root / tip)

    def fe_frequencies_hz(self, n_modes: int = 1, n_elements: int = 100) -> np.ndarray:
        """The first ``n_modes`` eigenfrequencies from a Hermite-cubic finite-element model.

        Consistent mass matrices, the tip body's mass on the last translational DoF and its rotary
        inertia on the last rotation, the root clamped. Solved as the generalized eigenproblem
        M x = (1/ω²) K x, which stays well posed for a massless beam.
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
        M[-1, -1] += self.tip_rotary_inertia_kg_m2
        K, M = K[2:, 2:], M[2:, 2:]  # clamp the root: no deflection, no slope
        inv_omega2 = scipy.linalg.eigh(M, K, eigvals_only=True)[::-1]
        return np.sqrt(1.0 / inv_omega2[:n_modes]) / (2.0 * math.pi)


def segment_lengths(length_m: float, n_joints: int, taper: float = BEAM_SEGMENT_TAPER) -> np.ndarray:
    """The chain's segment lengths, root to tip [m]: falling linearly so that the first is ``taper`` times the
    last, summing to ``length_m`` (one segment: the whole length)."""
    if isinstance(n_joints, bool) or not isinstance(n_joints, int) or n_joints < 1:
        raise ParameterError(f"a chain needs at least one joint, got {n_joints!r}")
    if not (math.isfinite(taper) and taper >= 1.0):
        raise ParameterError(f"the segment taper must be >= 1 (the root segment the longest), got {taper}")
    weights = np.linspace(taper, 1.0, n_joints) if n_joints > 1 else np.ones(1)
    lengths = length_m * weights / weights.sum()
    lengths[-1] = length_m - lengths[:-1].sum()  # the sum exact
    return lengths


QUADRATURE_POINTS = 16
"""Gauss-Legendre points per segment for the projection integrals of :func:`modal_chain_stiffness` (W is smooth)."""


def modal_chain_stiffness(
    beam: CantileverBeam, segment_lengths_m: np.ndarray, mass_matrix: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(K, Φ): the stiffness that gives a chain of rigid segments the beam's first N frequencies exactly and its
    modes as closely as N segments hold them, and those modes (M-orthonormal, one column each).

    The chain: N rigid segments of ``segment_lengths_m`` (root to tip, joint i at the start of segment i), its
    fixed-base inertia about its joints ``mass_matrix`` (M), the beam's mass spread along it and the tip body at
    its end. Three steps:

    1. each beam mode W_i is projected on the chain in the kinetic-energy metric: the joint angles φ_i whose
       motion best matches W_i mass element by mass element, M φ_i = ∫ g(x) W_i(x) dm + J_t W_i'(l) 1, g the
       chain's lever arms (this keeps the moment of each mode's inertia forces about the root, what a root
       F/T sensor reads);
    2. the φ_i are made M-orthonormal in order (Gram-Schmidt: the first keeps its direction), Φ;
    3. K = M Φ diag(ω_i²) Φᵀ M: the generalized eigenproblem K x = ω² M x then has exactly the ω_i and Φ.
    """
    lengths = np.asarray(segment_lengths_m, dtype=float)
    n = len(lengths)
    starts = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    mu = beam.beam_mass_kg / beam.length_m
    nodes, weights = np.polynomial.legendre.leggauss(QUADRATURE_POINTS)
    tip_arm = beam.length_m - starts  # each joint's lever arm at the tip
    end = np.array([beam.length_m])
    projected = np.zeros((n, n))
    for i in range(n):
        shape = beam.mode_shape(i + 1)
        load = beam.tip_mass_kg * tip_arm * float(shape.deflection(end)[0])
        load += beam.tip_rotary_inertia_kg_m2 * float(shape.slope(end)[0])
        for k in range(n):  # segment k moves with joints 0 … k
            x = starts[k] + 0.5 * lengths[k] * (nodes + 1.0)
            w = mu * 0.5 * lengths[k] * weights * shape.deflection(x)
            load[: k + 1] += (x[None, :] - starts[: k + 1, None]) @ w
        projected[:, i] = np.linalg.solve(mass_matrix, load)
    modes = np.zeros_like(projected)
    for i in range(n):
        v = projected[:, i].copy()
        for j in range(i):
            v -= (modes[:, j] @ mass_matrix @ v) * modes[:, j]
        modes[:, i] = v / math.sqrt(v @ mass_matrix @ v)
    omega = 2.0 * math.pi * beam.frequencies_hz(n)
    left = mass_matrix @ modes
    K = left @ np.diag(omega**2) @ left.T
    return 0.5 * (K + K.T), modes


def modal_damping(mass_matrix: np.ndarray, stiffness: np.ndarray, damping_ratio: float | Sequence[float]) -> np.ndarray:
    """D = M Φ diag(2 ζ_i ω_i) Φᵀ M: the damping matrix whose every mode of M ẍ + D ẋ + K x = 0 has the damping
    ratio ζ_i (one ζ for every mode, or one per mode, ascending in frequency), Φ the M-orthonormal modes of
    (K, M) [N m s/rad]. The modes stay those of (K, M) exactly: Φᵀ D Φ is diagonal."""
    lam, phi = scipy.linalg.eigh(stiffness, mass_matrix)
    n = len(lam)
    zeta = np.broadcast_to(np.asarray(damping_ratio, dtype=float), (n,)) if np.ndim(damping_ratio) == 0 else None
    if zeta is None:
        zeta = np.asarray(damping_ratio, dtype=float)
        if zeta.shape != (n,):
            raise ParameterError(f"need one damping ratio, or one per mode ({n}), got {list(zeta)}")
    if not np.all(np.isfinite(zeta)) or np.any(zeta < 0.0):
        raise ParameterError(f"damping ratios must be finite and >= 0, got {zeta.tolist()}")
    left = mass_matrix @ phi
    D = left @ np.diag(2.0 * zeta * np.sqrt(lam)) @ left.T
    return 0.5 * (D + D.T)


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
    """The cantilever the paper's K_f stands for: EI from eq. (3) solved for EI, and the declared tip body,
    its mass and its rotary inertia (:attr:`~spacebot.model.params.AppendageParams.tip_rotary_inertia_kg_m2`)."""
    m_eff = app.tip_mass_kg + RAYLEIGH_MASS_FACTOR * app.beam_mass_kg
    EI = app.stiffness_nm_per_rad * app.length_m**3 * m_eff / (3.0 * app.link_inertia_kg_m2)
    return CantileverBeam(EI, app.length_m, app.beam_mass_kg, app.tip_mass_kg, app.tip_rotary_inertia_kg_m2)
