import numpy as np
import pytest
from scipy.integrate import quad
from scipy.linalg import solve_continuous_lyapunov

from gustfmu_physics.parameters import GustParameters
from gustfmu_physics.vonkarman import prefilter_gain, von_karman_prefilter, von_karman_psd


def test_psd_two_sided_integrates_to_variance():
    for L, sigma, U in [(762.0, 1.0, 28.6), (300.0, 2.5, 100.0)]:
        g = GustParameters(L=L, sigma_g=sigma)
        total = 2.0 * sum(quad(von_karman_psd, lo, hi, args=(g, U), limit=200)[0] for lo, hi in [(0, U / L), (U / L, np.inf)])
        assert total == pytest.approx(sigma**2, rel=2e-5)


def test_prefilter_matches_spectrum_for_unit_intensity_noise():
    g, U = GustParameters(), 28.6
    G = von_karman_prefilter(g, U)
    w = np.geomspace(1e-4, 20.0, 200) * U / g.L
    fit = np.abs(G.transfer(1j * w)[:, 0]) ** 2 / (2 * np.pi)
    np.testing.assert_allclose(fit, von_karman_psd(w, g, U), rtol=0.06)
    # far above omega L / U ~ 20 the fit (|G|^2 ~ omega^-2) falls below the spectrum
    # (~ omega^-5/3): at the plunge frequency (omega L / U = 720) it has a third of it
    w_high = np.array([100.0, 720.0]) * U / g.L
    ratio = np.abs(G.transfer(1j * w_high)[:, 0]) ** 2 / (2 * np.pi) / von_karman_psd(w_high, g, U)
    assert 0.55 < ratio[0] < 0.7 and 0.3 < ratio[1] < 0.36
    # variance of unit-intensity white noise through G (Lyapunov): 0.962 sigma_g^2, the fit's error
    P = solve_continuous_lyapunov(G.A, -G.B @ G.B.T)
    assert (G.C @ P @ G.C.T)[0, 0] == pytest.approx(0.9624, abs=1e-3)


def test_printed_gain_is_for_one_sided_unit_density():
    g, U = GustParameters(sigma_g=2.0), 50.0
    assert prefilter_gain(g, U, "unit_intensity") / prefilter_gain(g, U, "printed") == pytest.approx(np.sqrt(np.pi))
    with pytest.raises(ValueError, match="`gain` = 'x'"):
        prefilter_gain(g, U, "x")
    with pytest.raises(ValueError, match="`U` = -1"):
        von_karman_prefilter(g, -1.0)


def test_the_ninth_order_fit_follows_the_spectrum_over_eight_decades():
    """rational9: |G|^2 within 0.6 % of eq (35) for omega L / U in [1e-3, 1e5] (eq 36: 86 % low at 1e4), its
    variance 1.0014 sigma_g^2 by a Lyapunov equation that stays well-conditioned at any airspeed."""
    g = GustParameters(sigma_g=1.0)
    for U in (5.0, 28.6, 250.0, 1000.0):
        G = von_karman_prefilter(g, U, fit="rational9")
        w = np.geomspace(1e-3, 1e5, 2000) * U / g.L
        ratio = np.abs(G.transfer(1j * w)[:, 0]) ** 2 / (2 * np.pi) / von_karman_psd(w, g, U)
        assert np.max(np.abs(ratio - 1)) < 6e-3, U
        P = solve_continuous_lyapunov(G.A, -G.B @ G.B.T)
        assert (G.C @ P @ G.C.T)[0, 0] == pytest.approx(1.0014, abs=1e-4), U
    eq36 = von_karman_prefilter(g, 28.6)
    w = np.array([1e4 * 28.6 / g.L])
    assert np.abs(eq36.transfer(1j * w)[0, 0]) ** 2 / (2 * np.pi) / von_karman_psd(w, g, 28.6)[0] == pytest.approx(
        0.138, abs=1e-3)
    with pytest.raises(ValueError, match="`fit` = 'x' is not allowed"):
        von_karman_prefilter(g, 28.6, fit="x")
