"""Multi-mode appendages: a panel as a chain of N virtual joints, generalising eq. (1)-(3).

Eq. (1)-(3) replace a cantilever by one rigid link on one spring joint whose frequency equals the
beam's first. Here the panel (length l, clamped at its root, a tip mass at its free end) is cut into
N rigid segments of length l/N, each carrying its share m_s/N of the panel's mass (a uniform plate
segment), the last one also the tip mass. A revolute joint at the root of every segment bends the
panel out of its plane; optionally a second joint at the same point twists it about its long axis.

The segments' inertia comes from a fixed-base Pinocchio model of the chain (CRBA at the straight
configuration gives M); the joint stiffnesses are diagonal, K = diag(k_1..k_N), and are *fitted* so
that the generalized eigenproblem K x = ω² M x has the first N bending eigenfrequencies of the
Euler-Bernoulli cantilever with tip mass (:meth:`spacebot.model.appendage.CantileverBeam.fe_frequencies_hz`),
and the first N torsion eigenfrequencies of the panel as a uniform torsion bar (:class:`TorsionBar`).
The fit is a least-squares solve on the logarithm of the frequencies, with the exact derivative of an
eigenvalue with respect to a diagonal stiffness, ∂λ_i/∂k_j = x_ij² (x M-normalised).

N = 1 is eq. (3): one link of inertia I_f = m_s l²/3 + m_t l² about the root (what CRBA returns),
and k_1 = (2π f)² I_f. With the default targets f is the FE frequency of the beam; pass the Rayleigh
frequency of eq. (1) as the target to get the paper's K_f exactly.

Frame of a panel (the "panel frame", at the root): x along the panel, outward; y the panel's normal
(out-of-plane direction); z across its width. Bending joints turn about +z (a positive angle moves
the tip toward +y), torsion joints about +x.

Damping: D = (2ζ / ω_1) K per family (stiffness-proportional), which gives mode 1 the damping ratio ζ
on the fixed-base chain and, for N = 1, D_f = 2ζ √(K_f I_f), the paper robot's formula; higher modes
get ζ ω_i / ω_1, as structural damping tends to.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg
import scipy.optimize
import yourdfpy

from spacebot.errors import ParameterError
from spacebot.model.appendage import CantileverBeam, modal_chain_stiffness, modal_damping, segment_lengths
from spacebot.model.urdf import urdf_xml_text

PANEL_COLOR = (0.15, 0.25, 0.65, 1.0)
TIP_COLOR = (0.75, 0.75, 0.78, 1.0)
FIT_TOLERANCE = 1e-6
"""Largest relative frequency error a fit may leave; beyond it :func:`fit_chain` raises."""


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


@dataclass(frozen=True)
class ChainElements:
    """The URDF pieces of one panel chain and the names that matter.

    Attributes:
        links, joints: yourdfpy elements, to be added to a robot.
        bending_joints, torsion_joints: joint names, root to tip.
        joints_in_chain_order: every passive joint, root to tip (per segment: torsion, then bending).
        tip_link: the link at the panel's tip (the tip mass; its frame is the tip frame).
        joint_positions_m: distance of each segment root from the panel root, (N,).
    """

    links: tuple[yourdfpy.Link, ...]
    joints: tuple[yourdfpy.Joint, ...]
    bending_joints: tuple[str, ...]
    torsion_joints: tuple[str, ...]
    joints_in_chain_order: tuple[str, ...]
    tip_link: str
    joint_positions_m: np.ndarray


def _translation(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def _material(name: str, rgba: tuple[float, float, float, float]) -> yourdfpy.Material:
    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.array(rgba)))


def _box_inertia(mass: float, sx: float, sy: float, sz: float) -> np.ndarray:
    return np.diag([mass * (sy**2 + sz**2) / 12, mass * (sx**2 + sz**2) / 12, mass * (sx**2 + sy**2) / 12])


def _check_layout(n_joints: int, torsion: bool) -> None:
    if isinstance(n_joints, bool) or not isinstance(n_joints, int) or n_joints < 1:
        raise ParameterError(f"a chain needs n_joints >= 1 bending joints, got {n_joints!r}")
    if not isinstance(torsion, bool):
        raise ParameterError(f"torsion must be True or False, got {torsion!r}")


def chain_elements(
    panel: PanelParams,
    n_joints: int,
    *,
    torsion: bool = False,
    prefix: str = "panel",
    parent: str = "panel_root",
    origin: np.ndarray | None = None,
    stiffness: dict[str, float] | None = None,
    damping: dict[str, float] | None = None,
    segment_lengths_m: Sequence[float] | None = None,
) -> ChainElements:
    """The links and joints of a panel as N segments of length l/N, or of ``segment_lengths_m`` (root to tip,
    summing to l; each then carries the plate's mass by its length), see the module docstring.

    ``origin`` places the panel frame in ``parent``'s frame. ``stiffness``/``damping`` by joint name
    only go into each joint's URDF ``<dynamics>`` element as documentation (URDF has no spring; the
    companion file is what spacebot reads).
    """
    _check_layout(n_joints, torsion)
    if segment_lengths_m is None:
        lengths = [panel.length_m / n_joints] * n_joints
        masses = [panel.beam_mass_kg / n_joints] * n_joints
    else:
        lengths = [float(x) for x in segment_lengths_m]
        if (
            len(lengths) != n_joints
            or not all(x > 0 for x in lengths)
            or not math.isclose(sum(lengths), panel.length_m)
        ):
            raise ParameterError(
                f"need {n_joints} positive segment lengths summing to {panel.length_m} m, got {lengths}"
            )
        masses = [panel.beam_mass_kg * x / panel.length_m for x in lengths]
    w, t = panel.width_m, panel.thickness_m
    links: list[yourdfpy.Link] = []
    joints: list[yourdfpy.Joint] = []
    bending, twisting, order = [], [], []
    seg_material, tip_material = _material(f"{prefix}_cells", PANEL_COLOR), _material(f"{prefix}_edge", TIP_COLOR)
    limit = yourdfpy.Limit(effort=1e3, velocity=10.0, lower=-0.5, upper=0.5)
    joint_parent, joint_origin = parent, np.eye(4) if origin is None else np.asarray(origin, dtype=float)

    def dynamics(name: str) -> yourdfpy.Dynamics | None:
        if stiffness is None:
            return None
        return yourdfpy.Dynamics(damping=(damping or {}).get(name, 0.0), friction=0.0)

    for i, (h, m) in enumerate(zip(lengths, masses, strict=True), start=1):
        seg = f"{prefix}_seg{i}"
        if torsion:
            twist_link, twist_joint = f"{seg}_twist", f"{prefix}_twist{i}"
            links.append(yourdfpy.Link(name=twist_link))  # massless: the two joints share a point
            joints.append(
                yourdfpy.Joint(
                    name=twist_joint,
                    type="revolute",
                    parent=joint_parent,
                    child=twist_link,
                    origin=joint_origin,
                    axis=np.array([1.0, 0.0, 0.0]),
                    limit=limit,
                    dynamics=dynamics(twist_joint),
                )
            )
            twisting.append(twist_joint)
            order.append(twist_joint)
            joint_parent, joint_origin = twist_link, np.eye(4)
        bend_joint = f"{prefix}_bend{i}"
        links.append(
            yourdfpy.Link(
                name=seg,
                inertial=yourdfpy.Inertial(origin=_translation(h / 2), mass=m, inertia=_box_inertia(m, h, t, w)),
                visuals=[
                    yourdfpy.Visual(
                        name=f"{seg}_plate",
                        origin=_translation(h / 2),
                        geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([0.98 * h, max(t, 0.005), w]))),
                        material=seg_material,
                    )
                ],
            )
        )
        joints.append(
            yourdfpy.Joint(
                name=bend_joint,
                type="revolute",
                parent=joint_parent,
                child=seg,
                origin=joint_origin,
                axis=np.array([0.0, 0.0, 1.0]),
                limit=limit,
                dynamics=dynamics(bend_joint),
            )
        )
        bending.append(bend_joint)
        order.append(bend_joint)
        joint_parent, joint_origin = seg, _translation(h)
    tip = f"{prefix}_tip"
    mt = panel.tip_mass_kg
    links.append(
        yourdfpy.Link(
            name=tip,
            # a slender bar across the width: no inertia about its own axis (z), m w²/12 about x and y
            inertial=yourdfpy.Inertial(
                origin=np.eye(4), mass=mt, inertia=np.diag([mt * w**2 / 12, mt * w**2 / 12, 0.0])
            )
            if mt > 0
            else None,
            visuals=[
                yourdfpy.Visual(
                    name=f"{tip}_edge",
                    origin=np.eye(4),
                    geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([0.03, 0.03, w]))),
                    material=tip_material,
                )
            ],
        )
    )
    joints.append(
        yourdfpy.Joint(name=f"{tip}_joint", type="fixed", parent=joint_parent, child=tip, origin=joint_origin)
    )
    return ChainElements(
        links=tuple(links),
        joints=tuple(joints),
        bending_joints=tuple(bending),
        torsion_joints=tuple(twisting),
        joints_in_chain_order=tuple(order),
        tip_link=tip,
        joint_positions_m=np.concatenate([[0.0], np.cumsum(lengths)[:-1]]),
    )


def chain_urdf_text(
    panel: PanelParams,
    n_joints: int,
    *,
    torsion: bool = False,
    prefix: str = "panel",
    segment_lengths_m: Sequence[float] | None = None,
) -> str:
    """A URDF of the chain alone, its root link ``<prefix>_root`` fixed (the clamped root)."""
    root = f"{prefix}_root"
    elements = chain_elements(
        panel, n_joints, torsion=torsion, prefix=prefix, parent=root, segment_lengths_m=segment_lengths_m
    )
    robot = yourdfpy.Robot(
        name=f"{prefix}_chain",
        links=[yourdfpy.Link(name=root), *elements.links],
        joints=list(elements.joints),
        materials=[_material(f"{prefix}_cells", PANEL_COLOR), _material(f"{prefix}_edge", TIP_COLOR)],
    )
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
    return urdf_xml_text(urdf)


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
    _check_layout(n_joints, torsion)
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
