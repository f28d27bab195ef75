"""Fig. 4: the frequency responses of eqs (41) and (42)."""

import numpy as np
import pytest
from scipy.signal import argrelmax

from gustfmu_physics.conventions import CONSISTENT, PAPER, get_convention
from gustfmu_physics.parameters import GustParameters


def _responses(params, convention):
    omega = np.geomspace(1.0, 300.0, 6000)
    H, GH = convention.frequency_responses(params, GustParameters(), omega, convention.model_options())
    return omega, H, GH


def test_plunge_response_peaks_near_omega_h_under_paper(paper_params):
    """The paper: |H_h| (eq 42, with the prefilter) has its peak near omega_h. In this
    model it has a second, very narrow one at 130 rad/s: the flap-pitch mode that
    flutters at 36.6 m/s has a damping ratio of 3e-4 at 28.6 m/s. The plunge peak
    carries most of the response energy."""
    omega, _, Hy = _responses(paper_params, PAPER)
    mag = np.abs(Hy[:, 0])
    below = omega < 100.0
    peak = omega[below][np.argmax(mag[below])]
    assert peak == pytest.approx(paper_params.omega_h, rel=0.10)  # measured 27.2 rad/s
    assert omega[argrelmax(mag)[0]].size >= 2
    band = (omega > 0.7 * paper_params.omega_h) & (omega < 1.3 * paper_params.omega_h)
    energy = mag**2 * np.gradient(omega)
    assert energy[band].sum() / energy.sum() > 0.5  # measured 0.67


def test_plunge_mode_is_a_local_peak_under_consistent(paper_params):
    omega, H, Hy = _responses(paper_params, CONSISTENT)
    for curve in (np.abs(H[:, 0]), np.abs(Hy[:, 0])):
        peaks = omega[argrelmax(curve)[0]]
        assert np.min(np.abs(peaks / paper_params.omega_h - 1)) < 0.10
    # with the prefilter in physical time the response falls from the lowest frequencies:
    # the global maximum of |G H_h| lies at the low end
    assert np.argmax(np.abs(Hy[:, 0])) == 0


def test_conventions_by_name():
    assert get_convention("paper") is PAPER and get_convention(CONSISTENT) is CONSISTENT
    with pytest.raises(ValueError, match="`convention` = 'x' is not known"):
        get_convention("x")
    assert PAPER.seconds_per_unit(__import__("gustfmu_physics.parameters").parameters.SectionParameters()) == pytest.approx(1.143 / 28.6)
