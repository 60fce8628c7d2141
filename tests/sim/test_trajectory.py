"""Eq. (22)-(24): the quintic profile is rest-to-rest and its velocity integrates to its path."""

from __future__ import annotations

import numpy as np
import pytest

from spacebot.errors import ParameterError
from spacebot.sim.trajectory import QuinticProfile


def test_rest_to_rest_and_distance() -> None:
    p = QuinticProfile(distance_m=0.2, duration_s=3.0)
    assert p.distance(3.0) == pytest.approx(0.2)
    assert p.speed(0.0) == 0.0 and p.speed(3.0) == 0.0 and p.speed(5.0) == 0.0
    assert p.speed(1.5) == pytest.approx(15 * 0.2 / (8 * 3.0))  # peak of the minimum-jerk profile
    t = np.linspace(0, 3, 30001)
    np.testing.assert_allclose(np.trapezoid(p.speed(t), t), 0.2, rtol=1e-8)
    # eq. (23) is the derivative of the path: central differences
    h = 1e-6
    for s in (0.3, 1.1, 2.9):
        assert (p.distance(s + h) - p.distance(s - h)) / (2 * h) == pytest.approx(float(p.speed(s)), rel=1e-7)


def test_vector_forms() -> None:
    p = QuinticProfile()
    t = np.array([0.0, 1.5, 4.0])
    assert p.velocity(t).shape == (3, 3)
    np.testing.assert_allclose(p.position(4.0, np.array([1.0, 2.0, 0.0])), [1.2, 2.0, 0.0])
    assert np.all(p.velocity(t)[:, 1:] == 0)


def test_bad_profile() -> None:
    with pytest.raises(ParameterError, match="duration"):
        QuinticProfile(duration_s=0.0)
    with pytest.raises(ParameterError, match="unit"):
        QuinticProfile(direction=(1.0, 1.0, 0.0))
