"""Multi-mode appendages: the chain of N virtual joints against the Euler-Bernoulli beam and eq. (3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spacebot.errors import ParameterError
from spacebot.model.appendage import beam_from_params, joint_stiffness
from spacebot.model.multimode import (
    PanelParams,
    TorsionBar,
    chain_frequencies_hz,
    chain_model,
    fit_chain,
    fit_diagonal_stiffness,
)
from spacebot.model.orbit import DEFAULT_PANEL
from spacebot.model.params import PAPER_ROBOT

PAPER = PAPER_ROBOT.appendage
PAPER_BEAM = beam_from_params(PAPER)
# The paper's appendage as a panel: a strip of no thickness, so that I_f is eq. (2)'s m_s l²/3 + m_t l².
PAPER_PANEL = PanelParams(
    length_m=PAPER.length_m,
    width_m=PAPER.beam_width_m,
    thickness_m=0.0,
    beam_mass_kg=PAPER.beam_mass_kg,
    tip_mass_kg=PAPER.tip_mass_kg,
    bending_stiffness_nm2=PAPER_BEAM.bending_stiffness_nm2,
    torsional_stiffness_nm2=1.0,
    damping_ratio=PAPER.damping_ratio,
)


def reference_mass_matrix(panel: PanelParams, n: int) -> np.ndarray:
    """The straight planar chain's M from its kinetic energy, by hand (slow, obvious reference).

    Segment k (mass m, centre x_k, inertia m(h² + t²)/12) and the tip point mass at l move, for joint
    rates φ̇_j, j ≤ k, at v = Σ φ̇_j (x − x_j) and ω = Σ φ̇_j: M_ij = Σ_{k ≥ max(i,j)} m (x_k − x_i)(x_k − x_j) + I_k.
    """
    h, m, t = panel.length_m / n, panel.beam_mass_kg / n, panel.thickness_m
    x_joint = np.arange(n) * h
    M = np.zeros((n, n))
    for k in range(n):
        xc = x_joint[k] + h / 2
        for i in range(k + 1):
            for j in range(k + 1):
                M[i, j] += m * (xc - x_joint[i]) * (xc - x_joint[j]) + m * (h**2 + t**2) / 12
    arm = panel.length_m - x_joint
    return M + panel.tip_mass_kg * np.outer(arm, arm)


@pytest.mark.parametrize("panel", [DEFAULT_PANEL, PAPER_PANEL], ids=["orbit", "paper"])
@pytest.mark.parametrize("n", [1, 2, 3])
def test_pinocchio_mass_matrix_is_the_kinetic_energy(panel: PanelParams, n: int) -> None:
    fitted = fit_chain(panel, n)
    np.testing.assert_allclose(fitted.mass_matrix, reference_mass_matrix(panel, n), rtol=1e-12, atol=1e-14)
    assert fitted.total_mass_kg == pytest.approx(panel.beam_mass_kg + panel.tip_mass_kg, rel=1e-14)


@pytest.mark.parametrize("panel", [DEFAULT_PANEL, PAPER_PANEL], ids=["orbit", "paper"])
@pytest.mark.parametrize("n", [1, 2, 3])
def test_fitted_frequencies_match_the_beam(panel: PanelParams, n: int) -> None:
    fitted = fit_chain(panel, n)
    beam = panel.beam().fe_frequencies_hz(n, 200)  # a finer FE mesh than the fit's own targets
    np.testing.assert_allclose(fitted.bending_frequencies_hz, beam, rtol=0.01)
    np.testing.assert_allclose(fitted.bending_frequencies_hz, fitted.bending_targets_hz, rtol=1e-9)
    # recomputed independently: the hand-built M with the fitted stiffness
    again = chain_frequencies_hz(reference_mass_matrix(panel, n), fitted.bending_stiffness_nm_per_rad)
    np.testing.assert_allclose(again, beam, rtol=0.01)
    assert np.all(fitted.bending_stiffness_nm_per_rad > 0)


def test_one_joint_is_eq3() -> None:
    """N = 1 is eq. (3): I_f from CRBA is m_s l²/3 + m_t l², K_f = (2π f)² I_f for f Rayleigh or FE."""
    rayleigh = fit_chain(PAPER_PANEL, 1, bending_targets_hz=np.array([PAPER_BEAM.rayleigh_frequency_hz()]))
    I_f = rayleigh.mass_matrix[0, 0]
    assert I_f == pytest.approx(PAPER.link_inertia_kg_m2, rel=1e-14)
    k = rayleigh.bending_stiffness_nm_per_rad[0]
    assert k == pytest.approx(joint_stiffness(PAPER_BEAM, I_f), rel=1e-14)
    assert k == pytest.approx(PAPER.stiffness_nm_per_rad, rel=1e-12)  # the paper's K_f, Table I
    assert rayleigh.bending_damping_nms_per_rad[0] == pytest.approx(PAPER.damping_nms_per_rad, rel=1e-12)
    fe = fit_chain(PAPER_PANEL, 1)  # the default target: the FE beam's first frequency (a panel's tip: a point mass)
    f_fe = PAPER_PANEL.beam().fe_frequencies_hz(1)[0]
    assert fe.bending_stiffness_nm_per_rad[0] == pytest.approx((2 * math.pi * f_fe) ** 2 * I_f, rel=1e-14)
    # Rayleigh's eq. (1) is an upper bound of the true first frequency, and close to it with a heavy tip
    assert f_fe < PAPER_PANEL.beam().rayleigh_frequency_hz() < 1.001 * f_fe


@pytest.mark.parametrize("panel", [DEFAULT_PANEL, PAPER_PANEL], ids=["orbit", "paper"])
def test_static_tip_stiffness_approaches_the_beam(panel: PanelParams) -> None:
    """Fitted to the dynamics, the chain is also about as stiff as the beam statically, and more so with N."""
    beam_k = panel.beam().tip_stiffness_n_per_m  # 3 EI / l³
    errors = [abs(fit_chain(panel, n).static_tip_stiffness_n_per_m / beam_k - 1) for n in (1, 2, 3)]
    assert errors[0] < 0.25
    assert errors[0] > errors[1] > errors[2]


def test_torsion_bar_frequencies() -> None:
    bar = TorsionBar(60.0, 2.0, 0.54, 0.0)
    c = math.sqrt(60.0 / (2.0 * 0.54))
    np.testing.assert_allclose(bar.frequencies_hz(3), (np.arange(3) + 0.5) * math.pi * c / (2 * math.pi), rtol=1e-14)
    # with a tip inertia: against linear finite elements (slow reference)
    bar = TorsionBar(60.0, 2.0, 0.54, 0.135)
    n = 400
    h, j = 2.0 / n, 0.54 / 2.0
    K, M = np.zeros((n + 1, n + 1)), np.zeros((n + 1, n + 1))
    for e in range(n):
        K[e : e + 2, e : e + 2] += 60.0 / h * np.array([[1, -1], [-1, 1]])
        M[e : e + 2, e : e + 2] += j * h / 6 * np.array([[2, 1], [1, 2]])
    M[-1, -1] += 0.135
    import scipy.linalg

    fe = np.sqrt(scipy.linalg.eigh(K[1:, 1:], M[1:, 1:], eigvals_only=True)[:3]) / (2 * math.pi)
    np.testing.assert_allclose(bar.frequencies_hz(3), fe, rtol=1e-4)
    assert bar.frequencies_hz(1)[0] < TorsionBar(60.0, 2.0, 0.54, 0.0).frequencies_hz(1)[0]  # the tip slows it


@pytest.mark.parametrize("n", [1, 2, 3])
def test_torsion_joints_fit_and_decouple(n: int) -> None:
    fitted = fit_chain(DEFAULT_PANEL, n, torsion=True)
    np.testing.assert_allclose(fitted.torsion_frequencies_hz, DEFAULT_PANEL.torsion_bar().frequencies_hz(n), rtol=0.01)
    # bending and torsion share no inertia at the straight configuration: the full chain's spectrum is the union
    k = np.concatenate([fitted.bending_stiffness_nm_per_rad, fitted.torsion_stiffness_nm_per_rad])
    both = np.sort(np.concatenate([fitted.bending_frequencies_hz, fitted.torsion_frequencies_hz]))
    np.testing.assert_allclose(chain_frequencies_hz(fitted.mass_matrix, k), both, rtol=1e-10)
    model, elements = chain_model(DEFAULT_PANEL, n, torsion=True)
    assert model.nv == 2 * n
    assert elements.joints_in_chain_order[0] == "panel_twist1"


def test_damping_gives_the_first_mode_its_ratio() -> None:
    fitted = fit_chain(DEFAULT_PANEL, 3)
    M, K, D = (
        fitted.mass_matrix,
        np.diag(fitted.bending_stiffness_nm_per_rad),
        np.diag(fitted.bending_damping_nms_per_rad),
    )
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    poles = np.linalg.eigvals(A)
    first = poles[np.argmin(np.abs(poles))]
    assert -first.real / abs(first) == pytest.approx(DEFAULT_PANEL.damping_ratio, rel=1e-6)


def test_frequency_table(capsys: pytest.CaptureFixture[str]) -> None:
    """Prints fitted vs. beam frequencies for N = 1, 2, 3 (`pytest tests/model/test_multimode.py -k table -s`)."""
    rows = []
    for panel, label in ((DEFAULT_PANEL, "orbit panel"), (PAPER_PANEL, "paper strip")):
        beam = panel.beam()
        for n in (1, 2, 3):
            fitted = fit_chain(panel, n)
            rows.append((label, n, fitted, beam.fe_frequencies_hz(n, 200), beam.rayleigh_frequency_hz(), beam))
    with capsys.disabled():
        print(
            "\n panel         N  chain f [Hz]                  beam FE f [Hz]                max err   k_tip/(3EI/l³)"
        )
        for label, n, fitted, fe, _, beam in rows:
            chain = " ".join(f"{f:8.4f}" for f in fitted.bending_frequencies_hz)
            target = " ".join(f"{f:8.4f}" for f in fe)
            err = np.max(np.abs(fitted.bending_frequencies_hz / fe - 1))
            ratio = fitted.static_tip_stiffness_n_per_m / beam.tip_stiffness_n_per_m
            print(f" {label:12s} {n:2d}  {chain:28s}  {target:28s}  {err:.1e}   {ratio:.3f}")
        print(f" Rayleigh eq. (1): orbit {rows[0][4]:.4f} Hz, paper {rows[3][4]:.4f} Hz")
    for _, _, fitted, fe, _, _ in rows:
        assert np.max(np.abs(fitted.bending_frequencies_hz / fe - 1)) < 0.01


def test_errors() -> None:
    with pytest.raises(ParameterError, match="n_joints"):
        fit_chain(DEFAULT_PANEL, 0)
    M = fit_chain(DEFAULT_PANEL, 2).mass_matrix
    with pytest.raises(ParameterError, match="ascending"):
        fit_diagonal_stiffness(M, np.array([2.0, 1.0]))
    with pytest.raises(ParameterError, match="no diagonal stiffness"):
        fit_diagonal_stiffness(M, np.array([1.0, 1.01]))  # two modes this close: no chain of this mass has them
    with pytest.raises(ParameterError, match="length_m"):
        PanelParams(0.0, 1.0, 0.01, 1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ParameterError, match="tip_mass_kg"):
        PanelParams(1.0, 1.0, 0.01, 1.0, -1.0, 1.0, 1.0)
    with pytest.raises(ParameterError, match="GJ"):
        TorsionBar(0.0, 1.0, 1.0)
