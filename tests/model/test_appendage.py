"""Eq. (1)-(3) and the finite-element cantilever that checks eq. (1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spacebot.errors import ParameterError
from spacebot.model.appendage import CantileverBeam, beam_from_params, joint_stiffness, virtual_joint_frequency_hz
from spacebot.model.params import PAPER_ROBOT


def test_fe_matches_analytic_cantilever_modes() -> None:
    """Pure beam (no tip mass): ω_n = (β_n l)² sqrt(EI / (μ l⁴)), β₁l = 1.87510, β₂l = 4.69409."""
    beam = CantileverBeam(bending_stiffness_nm2=2.0, length_m=0.7, beam_mass_kg=0.3, tip_mass_kg=0.0)
    f = beam.fe_frequencies_hz(n_modes=2, n_elements=60)
    scale = math.sqrt(2.0 / (0.3 / 0.7 * 0.7**4)) / (2 * math.pi)
    np.testing.assert_allclose(f, [1.875104**2 * scale, 4.694091**2 * scale], rtol=1e-5)


def test_fe_massless_beam_is_exact() -> None:
    beam = CantileverBeam(1.3, 0.4, 0.0, 0.5)
    assert beam.fe_frequencies_hz(1, n_elements=4)[0] == pytest.approx(beam.rayleigh_frequency_hz(), rel=1e-10)


def test_rayleigh_within_one_percent_of_fe(capsys: pytest.CaptureFixture[str]) -> None:
    """Eq. (1) against the FE beam for m_s/m_t from 0 to 1 (where the 33/140 rule holds)."""
    rows = []
    for ratio in np.linspace(0.0, 1.0, 11):
        beam = CantileverBeam(0.055, 0.3, 0.32 * ratio, 0.32)
        f_fe = beam.fe_frequencies_hz(1, n_elements=100)[0]
        rows.append((ratio, beam.rayleigh_frequency_hz(), f_fe, beam.rayleigh_frequency_hz() / f_fe - 1))
    with capsys.disabled():
        print("\n m_s/m_t  Rayleigh [Hz]   FE [Hz]    error")
        for ratio, fr, ff, err in rows:
            print(f"  {ratio:5.2f}   {fr:10.6f}  {ff:10.6f}  {err:+.2e}")
    errors = np.array([abs(r[3]) for r in rows])
    assert errors.max() < 0.01
    assert np.all(np.diff(errors) >= 0), "Rayleigh's error should grow with the beam's share of mass"
    assert errors[-1] > 1e-4, "a 1e-4 error at m_s = m_t shows the FE model is independent of eq. (1)"


def test_eq3_round_trips_through_eq2() -> None:
    beam = CantileverBeam(0.08, 0.3, 0.05, 0.32)
    for I_f in (0.01, 0.0303, 0.5):
        K_f = joint_stiffness(beam, I_f)
        assert virtual_joint_frequency_hz(K_f, I_f) == pytest.approx(beam.rayleigh_frequency_hz(), rel=1e-12)


def test_paper_beam_reproduces_table_one_stiffness() -> None:
    app = PAPER_ROBOT.appendage
    beam = beam_from_params(app)
    assert joint_stiffness(beam, app.link_inertia_kg_m2) == pytest.approx(0.556, rel=1e-12)
    # The assumed steel strip (E = 200 GPa, 30 mm wide) is about 0.5 mm thick: a plausible beam.
    thickness = (12 * beam.bending_stiffness_nm2 / (200e9 * 0.030)) ** (1 / 3)
    assert 0.3e-3 < thickness < 0.8e-3


@pytest.mark.parametrize(
    "args", [(0.0, 0.3, 0.1, 0.3), (1.0, -0.3, 0.1, 0.3), (1.0, 0.3, -0.1, 0.3), (1.0, 0.3, 0.0, 0.0)]
)
def test_bad_beam_rejected(args: tuple[float, float, float, float]) -> None:
    with pytest.raises(ParameterError):
        CantileverBeam(*args)


def test_bad_joint_parameters_rejected() -> None:
    with pytest.raises(ParameterError):
        virtual_joint_frequency_hz(-1.0, 0.1)
    with pytest.raises(ParameterError):
        joint_stiffness(CantileverBeam(1, 1, 1, 1), 0.0)


# --- the Euler-Bernoulli cantilever with a rigid tip body (mass and rotary inertia) --------------------------

PAPER_BEAM = beam_from_params(PAPER_ROBOT.appendage)


def test_characteristic_equation_without_tip_body_is_the_textbook_cantilevers() -> None:
    """No tip body: the roots are 1 + cos β cosh β = 0's, β = 1.875104, 4.694091, 7.854757, 10.995541."""
    bare = CantileverBeam(0.7, 0.45, 0.2, 0.0)
    np.testing.assert_allclose(
        bare.eigenvalues_beta(4), [1.875104069, 4.694091133, 7.854757438, 10.99554073], rtol=1e-9
    )


def test_characteristic_equation_with_a_point_tip_mass(rng: np.random.Generator) -> None:
    """η = 0: the determinant is 2 (1 + cos β cosh β) + 2 α β (cos β sinh β − sin β cosh β), over cosh² β."""
    beam = CantileverBeam(0.055, 0.3, 0.035, 0.32)
    alpha = 0.32 / 0.035
    for beta in rng.uniform(0.1, 12.0, 20):
        c, s, ch, sh = math.cos(beta), math.sin(beta), math.cosh(beta), math.sinh(beta)
        closed = (2 * (1 + c * ch) + 2 * alpha * beta * (c * sh - s * ch)) / ch**2
        assert beam.characteristic(beta) == pytest.approx(closed, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize(
    "beam",
    [PAPER_BEAM, CantileverBeam(2.0, 0.7, 0.3, 0.1, 2e-3), CantileverBeam(0.3, 1.2, 1.0, 0.0, 0.05)],
    ids=["paper strip and cube", "light tip", "rotary inertia only"],
)
def test_exact_modes_agree_with_finite_elements(beam: CantileverBeam) -> None:
    """The characteristic equation's frequencies against the Hermite FE beam (tip mass and rotary inertia
    lumped on the last node), two independent solutions: 1e-5 over the first four modes with 200 elements."""
    np.testing.assert_allclose(beam.frequencies_hz(4), beam.fe_frequencies_hz(4, n_elements=200), rtol=1e-5)


def test_paper_beam_with_its_cube() -> None:
    """The declared strip and cube: the rotary inertia moves mode 1 (the tip translates) by 0.3 % and lowers
    mode 2 by a third (the cube rocks); eq. (1) stays within 0.5 % of the exact first mode."""
    point = CantileverBeam(PAPER_BEAM.bending_stiffness_nm2, 0.3, 0.035, 0.32)
    assert PAPER_BEAM.tip_rotary_inertia_kg_m2 == pytest.approx(0.32 * 0.04**2 / 6)
    f, f_point = PAPER_BEAM.frequencies_hz(4), point.frequencies_hz(4)
    assert f[0] == pytest.approx(f_point[0], rel=5e-3)
    assert 0.6 < f[1] / f_point[1] < 0.7
    assert PAPER_BEAM.rayleigh_frequency_hz() == pytest.approx(f[0], rel=5e-3)


def test_modes_are_orthogonal_in_the_mass_metric() -> None:
    """∫ μ W_i W_j dx + m_t W_i(l) W_j(l) + J_t W_i'(l) W_j'(l) = 0 for i ≠ j: the tip body belongs to the modes."""
    beam = PAPER_BEAM
    x = np.linspace(0.0, beam.length_m, 20001)
    mu = beam.beam_mass_kg / beam.length_m
    shapes = [beam.mode_shape(i) for i in (1, 2, 3, 4)]
    end = np.array([beam.length_m])

    def inner(a: int, b: int) -> float:
        wa, wb = shapes[a], shapes[b]
        body = beam.tip_mass_kg * wa.deflection(end)[0] * wb.deflection(end)[0]
        body += beam.tip_rotary_inertia_kg_m2 * wa.slope(end)[0] * wb.slope(end)[0]
        return float(np.trapezoid(mu * wa.deflection(x) * wb.deflection(x), x)) + body

    for a in range(4):
        for b in range(a + 1, 4):
            assert abs(inner(a, b)) < 1e-6 * math.sqrt(inner(a, a) * inner(b, b))


@pytest.mark.parametrize("mode", [1, 2, 3])
def test_root_moment_is_the_moment_of_the_inertia_forces(mode: int) -> None:
    """Dynamic equilibrium about the root: EI W''(0) = ω² (∫ μ x W dx + m_t l W(l) + J_t W'(l)), the moment an
    F/T sensor at the root reads per unit of the mode."""
    beam = PAPER_BEAM
    omega = 2 * math.pi * beam.frequencies_hz(mode)[-1]
    shape = beam.mode_shape(mode)
    x = np.linspace(0.0, beam.length_m, 20001)
    end = np.array([beam.length_m])
    mu = beam.beam_mass_kg / beam.length_m
    inertia = float(np.trapezoid(mu * x * shape.deflection(x), x))
    inertia += beam.tip_mass_kg * beam.length_m * shape.deflection(end)[0]
    inertia += beam.tip_rotary_inertia_kg_m2 * shape.slope(end)[0]
    root = beam.bending_stiffness_nm2 * shape.curvature(np.zeros(1))[0]
    assert root == pytest.approx(omega**2 * inertia, rel=1e-5)
    assert beam.root_moment_per_tip_deflection(mode) == pytest.approx(root / shape.deflection(end)[0], rel=1e-12)


def test_exact_modes_need_a_beam_with_mass() -> None:
    with pytest.raises(ParameterError, match="massless"):
        CantileverBeam(1.3, 0.4, 0.0, 0.5).frequencies_hz(1)
    with pytest.raises(ParameterError, match="rotary inertia"):
        CantileverBeam(1.3, 0.4, 0.1, 0.5, -1e-3)
