"""Matched filter theory (eqs 1-17): identities that must hold, in-process."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, signal

from tests.helpers import random_sections
from gustfmu_physics.matched_filter import (
    default_shift,
    design_matched_filter,
    sigma_frequency,
    sigma_impulse,
    sigma_lyapunov,
    truncated_energy,
)
from gustfmu_physics.conventions import CONSISTENT, PAPER
from gustfmu_physics.lti import first_order_hold_response
from gustfmu_physics.parameters import GustParameters, SectionParameters


def _system(params, convention, output=0):
    section = convention.section(params, convention.model_options())
    prefilter = convention.prefilter(GustParameters(), params)
    return section, prefilter, section.series(prefilter).select(output)


@pytest.mark.parametrize("convention", [PAPER, CONSISTENT], ids=lambda c: c.name)
@pytest.mark.parametrize("output", [0, 1, 2])
def test_sigma_three_ways_agree(convention, output):
    _, _, system = _system(SectionParameters(), convention, output)
    exact = sigma_lyapunov(system)
    assert sigma_impulse(system) == pytest.approx(exact, rel=1e-6)
    assert sigma_frequency(system) == pytest.approx(exact, rel=1e-6)


@pytest.mark.parametrize("params", random_sections(4, seed=99), ids=lambda p: f"U{p.U:.0f}")
def test_sigma_three_ways_agree_for_random_sections(params):
    # keep the random sections below their flutter speed
    from gustfmu_physics.flutter import find_flutter

    flutter = find_flutter(params, U_stop=params.U)
    if flutter.status != "none":
        params = params.replace(U=0.5 * (flutter.flutter_speed or 1.0))
    _, _, system = _system(params, PAPER)
    exact = sigma_lyapunov(system)
    assert sigma_impulse(system) == pytest.approx(exact, rel=1e-6)
    assert sigma_frequency(system) == pytest.approx(exact, rel=1e-6)


def test_papers_sigma_and_truncated_K():
    _, _, system = _system(SectionParameters(), PAPER)
    assert sigma_lyapunov(system) == pytest.approx(0.0168902, rel=1e-5)
    # the paper's 0.0167 is K, the energy within tau0 = 80
    assert np.sqrt(truncated_energy(system, 80.0)) == pytest.approx(0.0167483, rel=1e-5)
    assert truncated_energy(system, 1e5) == pytest.approx(sigma_lyapunov(system) ** 2, rel=1e-9)


@pytest.mark.parametrize("convention, tau0, step", [(PAPER, 80.0, 0.025), (CONSISTENT, 60.0, 2e-3)], ids=["paper", "consistent"])
def test_matched_excitation_and_critical_gust(convention, tau0, step):
    section, prefilter, system = _system(SectionParameters(), convention)
    mf = design_matched_filter(section, prefilter, 0, tau0, step, 1.25 * tau0)
    # unit energy of x (eq 8 with K = sigma): trapezoid on the grid
    assert integrate.trapezoid(mf.x**2, dx=step) == pytest.approx(1.0, abs=1e-6)
    assert mf.x[int(round(tau0 / step)) + 1 :].max() == 0.0
    # x is the reversed impulse response: x(tau0 - s) K = h_y(s)
    t = np.arange(200) * step
    _, h_y = signal.impulse((system.A, system.B, system.C, system.D), T=t)
    n0 = int(round(tau0 / step))
    np.testing.assert_allclose(mf.x[n0 - np.arange(200)] * mf.K, h_y, rtol=1e-7, atol=1e-9 * np.max(np.abs(h_y)))
    # the critical gust is G * x: compare with a first-order-hold simulation on a finer grid
    fine = 8
    x_fine = np.interp(np.arange(mf.time.size * fine - fine + 1) * step / fine, mf.time, mf.x)
    w_fine = first_order_hold_response(prefilter, x_fine, step / fine)[::fine, 0]
    assert np.max(np.abs(w_fine - mf.w_g)) <= 1e-3 * np.max(np.abs(mf.w_g))
    # the held values are step averages of w_g (trapezoid of the grid values, to O(step^2))
    np.testing.assert_allclose(mf.w_g_held, 0.5 * (mf.w_g[1:] + mf.w_g[:-1]), atol=1e-3 * np.max(np.abs(mf.w_g)))
    # the section's exact response to w_g peaks at tau0 with value K (eqs 7-10)
    y = first_order_hold_response(section.select(0), mf.w_g, step)[:, 0]
    assert np.argmax(y) == n0 and y[n0] == pytest.approx(mf.K, rel=1e-4)


def test_default_shift_keeps_999_per_mille():
    _, _, system = _system(SectionParameters(), CONSISTENT)
    shift = default_shift(system, 0.999, step=1.0)
    sigma2 = sigma_lyapunov(system) ** 2
    assert truncated_energy(system, shift) >= 0.999 * sigma2 > truncated_energy(system, shift - 1.0)
    assert 20.0 < shift < 200.0  # the prefilter's time scale, L/U = 26.6 s


def test_unstable_section_is_refused():
    _, _, system = _system(SectionParameters(U=40.0), CONSISTENT)
    with pytest.raises(ValueError, match="not stable.*flutter speed"):
        sigma_lyapunov(system)


def test_bad_shift_is_refused():
    section, prefilter, _ = _system(SectionParameters(), PAPER)
    with pytest.raises(ValueError, match="`tau0` = 80.01 must be a positive multiple"):
        design_matched_filter(section, prefilter, 0, 80.01, 0.025, 100.0)
    with pytest.raises(ValueError, match="`duration` = 50.0 must be >= `tau0` = 80.0"):
        design_matched_filter(section, prefilter, 0, 80.0, 0.025, 50.0)


def test_exact_spectrum_differs_from_the_rational_fit_by_its_fitting_error():
    """A-bar by quadrature against eq (35) instead of the rational prefilter (consistent)."""
    from gustfmu_physics.vonkarman import von_karman_psd

    params, gust = SectionParameters(), GustParameters()
    section, _, system = _system(params, CONSISTENT)
    fit = sigma_lyapunov(system)
    exact = sigma_frequency(section.select(0), lambda w: 2 * np.pi * von_karman_psd(w, gust, params.U))
    assert exact / fit - 1 == pytest.approx(0.0136, abs=0.002)  # measured +1.36 %
