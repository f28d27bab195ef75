"""Continuous turbulence (gustfmu_physics.turbulence): A_bar is the RMS response to the prefiltered
white noise (checked by quadrature of the frequency response), N0 is Rice's rate, the correlations
are those of a stationary process, and an unstable system is refused."""

from __future__ import annotations

import numpy as np
import pytest

from gustfmu_physics.matched_filter import sigma_frequency
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import GustParameters, SectionParameters
from gustfmu_physics.regulations import TURBULENCE_SCALE
from gustfmu_physics.turbulence import turbulence_covariance, turbulence_response
from gustfmu_physics.vonkarman import von_karman_prefilter


@pytest.fixture(scope="module")
def response():
    return turbulence_response(SectionParameters())


def test_A_bar_is_the_rms_response_to_the_prefiltered_noise(response):
    """The Lyapunov A_bar equals (1/pi) int |H F|^2 dw by quadrature for a displacement and a load,
    and the covariance is turbulence_covariance's of the same section."""
    params = SectionParameters()
    section = build_model(params).select(inputs="w_G")
    prefilter = von_karman_prefilter(GustParameters(L=TURBULENCE_SCALE, sigma_g=1.0), params.U, fit="eq36")
    for y in ("h", "beta", "lift", "M_alpha"):
        assert response.A_bar[y] == pytest.approx(sigma_frequency(section.select(y).series(prefilter)), rel=1e-7), y
    np.testing.assert_allclose(response.covariance, turbulence_covariance(section, params.U), rtol=1e-12, atol=0)
    assert response.outputs == section.output_names


def test_zero_crossings_and_correlations_of_a_stationary_process(response):
    """N0_h is Rice's sigma_hdot / (2 pi sigma_h) with h_dot an output of its own; a displacement is
    uncorrelated with its own rate; an output with feedthrough of the gust has no finite N0."""
    A, rho = response.A_bar, response.correlation
    assert response.N0["h"] == pytest.approx(A["h_dot"] / (2 * np.pi * A["h"]), rel=1e-9)
    assert response.N0["alpha"] == pytest.approx(A["alpha_dot"] / (2 * np.pi * A["alpha"]), rel=1e-9)
    assert all(response.N0[y] is None for y in ("h_ddot", "lift", "M_alpha", "M_beta"))
    assert abs(rho["h"]["h_dot"]) < 1e-9 and abs(rho["beta"]["beta_dot"]) < 1e-9
    for y in response.outputs:
        assert rho[y][y] == pytest.approx(1.0, rel=1e-12)
        for z in response.outputs:
            assert rho[y][z] == pytest.approx(rho[z][y], rel=1e-12, abs=1e-15) and abs(rho[y][z]) <= 1.0 + 1e-12


def test_an_unstable_section_has_no_stationary_response():
    """At 40 m/s, above the flutter speed (36.59 m/s), both functions refuse in one line."""
    params = SectionParameters(U=40.0)
    with pytest.raises(ValueError, match=r"^the section is unstable at U = 40 m/s \(at or above its flutter speed\)"):
        turbulence_response(params)
    with pytest.raises(ValueError, match="^the system is unstable: continuous turbulence has no stationary response$"):
        turbulence_covariance(build_model(params).select(inputs="w_G"), params.U)
