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
