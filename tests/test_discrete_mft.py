"""Matched filter theory in discrete time (gustfmu_physics.discrete_mft): the matched excitation of a
held section reaches K at its end, and the energy horizon refuses beyond its limit."""

from __future__ import annotations

import numpy as np
import pytest

from gustfmu_physics.discrete_mft import energy_horizon, matched_excitation, sampled_sigma
from gustfmu_physics.lti import held_discretisation
from gustfmu_physics.model import build_model


def test_matched_excitation_peak_is_K_through_the_system():
    section = build_model()
    d = held_discretisation(section.select("M_alpha", "w_G"), 2e-3)
    N = energy_horizon(d, 0, 0.999, 100_000)
    g = d.impulse_response(N)[:, 0]
    mft = matched_excitation(g, d.dt)
    o = d.simulate(mft.u)[:, 0]
    assert o[-1] == pytest.approx(mft.K, rel=1e-12)
    assert np.sum(mft.u ** 2) * d.dt == pytest.approx(1.0, rel=1e-12)
    assert np.max(np.abs(o)) == pytest.approx(mft.K, rel=1e-12)  # the end is the largest value
    # the infinite horizon: sigma; the truncation holds 99.9 % of its square
    assert mft.K ** 2 == pytest.approx(0.999 * sampled_sigma(d, 0) ** 2, rel=2e-3)


def test_energy_horizon_refuses_beyond_its_limit():
    d = held_discretisation(build_model().select("h", "w_G"), 1e-3)
    with pytest.raises(ValueError, match="more than 10 steps"):
        energy_horizon(d, 0, 0.999, 10)
