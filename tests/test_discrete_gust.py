"""Gust shapes (``gustfmu_physics.discrete_gust``): exact integrals and held step averages."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from gustfmu_physics.discrete_gust import GustShape, OneMinusCosineGust, TabulatedGust, one_minus_cosine


def _quadrature_averages(shape: GustShape, count: int, dt: float) -> np.ndarray:
    points = [] if not isinstance(shape, TabulatedGust) else list(shape.times)
    return np.array([quad(shape.value, k * dt, (k + 1) * dt, points=[p for p in points if k * dt < p < (k + 1) * dt]
                          or None, limit=200, epsabs=1e-14, epsrel=1e-13)[0] / dt for k in range(count)])


@pytest.mark.parametrize("shape", [OneMinusCosineGust(0.37, -1.7),
                                   TabulatedGust([0.0, 0.05, 0.2, 0.21, 0.4], [0.0, 3.0, -1.0, 2.0, 0.5])])
def test_step_averages_are_the_exact_averages(shape):
    """Each held value is (1/dt) int over its step of w, to 1e-12 of the quadrature; the gust's whole
    impulse is the sum of the held values times dt; zero after the gust."""
    dt, count = 0.013, 40
    held = shape.step_averages(count, dt)
    np.testing.assert_allclose(held, _quadrature_averages(shape, count, dt), rtol=0, atol=1e-12)
    assert held.sum() * dt == pytest.approx(float(shape.integral(np.array([shape.duration]))[0]), rel=1e-13)
    assert np.all(held[int(np.ceil(shape.duration / dt)):] == 0.0)


def test_one_minus_cosine_shape_is_eq_44():
    """Peak 2 A at l / 2, energy 1.5 A^2 l (eqs 46, 47), the same samples as one_minus_cosine."""
    g = OneMinusCosineGust(2.0, 0.75)
    t = np.linspace(-1.0, 3.0, 401)
    np.testing.assert_array_equal(g.value(t), one_minus_cosine(t, 2.0, 0.75).value)
    assert g.value(np.array([1.0]))[0] == pytest.approx(1.5) and g.duration == 2.0
    assert quad(lambda s: g.value(np.array([s]))[0] ** 2, 0.0, 2.0)[0] == pytest.approx(1.5 * 0.75**2 * 2.0, rel=1e-12)


def test_a_finely_tabulated_one_minus_cosine_converges_to_it():
    """Linear interpolation: the held values approach the analytic gust's as the table's spacing squared."""
    exact = OneMinusCosineGust(1.0, 1.0)
    errors = []
    for n in (50, 100):
        t = np.linspace(0.0, 1.0, n + 1)
        table = TabulatedGust(t, exact.value(t))
        errors.append(np.max(np.abs(table.step_averages(30, 0.04) - exact.step_averages(30, 0.04))))
    assert errors[1] < 1e-3 and errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)


@pytest.mark.parametrize("times, values, message", [
    ([0.1, 1.0], [0.0, 1.0], "start at 0"),
    ([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], "increase strictly"),
    ([0.0, 1.0], [0.0, np.nan], "`values` must be finite"),
    ([0.0], [0.0], "at least 2"),
])
def test_a_bad_table_is_refused(times, values, message):
    with pytest.raises(ValueError, match=message):
        TabulatedGust(times, values)


def test_bad_one_minus_cosine_and_step():
    with pytest.raises(ValueError, match="`length` = 0.0 must be finite and > 0"):
        OneMinusCosineGust(0.0, 1.0)
    with pytest.raises(ValueError, match="`dt` = -1.0 must be finite and > 0"):
        OneMinusCosineGust(1.0, 1.0).step_averages(3, -1.0)
