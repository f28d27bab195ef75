"""Fig. 4: the frequency responses of eqs (41) and (42)."""

import numpy as np
import pytest
from scipy.signal import argrelmax

from gustfmu.configuration import CONNER1997
from gustfmu_physics.conventions import CONSISTENT, PAPER, get_convention
from gustfmu_physics.frequency import appendix_matrix, gust_load_vector
from gustfmu_physics.indicial import KUSSNER_JONES, WAGNER_JONES
from gustfmu_physics.parameters import GustParameters, ModelOptions, SectionParameters
from gustfmu_physics.theodorsen import theodorsen_coefficients, theodorsen_function
from tests.helpers import random_sections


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


# --------------------------------------------------------------------------------------------
# The Appendix as printed (corrected entry by entry: gustfmu_physics.frequency's module notes),
# written from eqs (18)-(22), (25), (28)-(34) independently of the aerodynamic operators: the
# oracle of appendix_matrix and gust_load_vector, which are built from those operators.
def _appendix_as_printed(p: np.ndarray, params: SectionParameters, C: np.ndarray) -> np.ndarray:
    b, e, a, rho, U = params.b, params.e, params.a, params.rho, params.U
    T = theodorsen_coefficients(a, e)
    pi = np.pi
    q = U * U / (b * b)  # the structural inertia terms: d^2/dt^2 = (U/b)^2 d^2/dtau^2
    p2 = p * p
    c = params.static_coupling
    rbu2 = rho * b * U * U
    rb2u2 = rho * b * b * U * U
    out = np.empty(p.shape + (3, 3), dtype=complex)
    D_s = np.diag(params.structural_damping_matrix()) * U / b  # d/dt = (U/b) d/dtau
    out[..., 0, 0] = (params.m_T * q * p2 + D_s[0] * p + params.m_T * params.omega_h**2
                      + pi * rho * U * U * (p2 + 2.0 * C * p))
    out[..., 0, 1] = (
        params.S_alpha * q * p2 + pi * rbu2 * (p + 2.0 * C) + pi * rbu2 * ((1.0 - 2.0 * e) * C * p - e * p2)
    )
    # a13: the printed bracket (2 T10 phi_bar - T4) lacks the factor p
    out[..., 0, 2] = params.S_beta * q * p2 + rbu2 * (2.0 * T.T10 * C - T.T4 * p) + rbu2 * (T.T11 * C * p - T.T1 * p2)
    out[..., 1, 0] = params.S_alpha * q * p2 - pi * rbu2 * ((1.0 + 2.0 * e) * C * p + e * p2)
    out[..., 1, 1] = (
        params.I_alpha * q * p2
        + D_s[1] * p
        + params.I_alpha * params.omega_alpha**2
        + pi * rb2u2 * ((0.5 - e) * p - (1.0 + 2.0 * e) * C)
        + pi * rb2u2 * ((0.125 + e * e) * p2 - (0.5 - 2.0 * e * e) * C * p)
    )
    out[..., 1, 2] = (
        c * q * p2
        + rb2u2 * (T.T4 + T.T10)
        + rb2u2 * (-(1.0 + 2.0 * e) * T.T10 * C + (T.T1 - T.T8 - (a - e) * T.T4 + 0.5 * T.T11) * p)
        + rb2u2 * (-(0.5 + e) * T.T11 * C * p - (T.T7 + (a - e) * T.T1) * p2)
    )
    out[..., 2, 0] = params.S_beta * q * p2 + rbu2 * (T.T12 * C * p - T.T1 * p2)
    out[..., 2, 1] = (
        c * q * p2
        + rb2u2 * (T.T12 * C - (2.0 * T.T9 + T.T1 + (0.5 - e) * T.T4) * p)
        + rb2u2 * ((0.5 - e) * T.T12 * C * p + 2.0 * T.T13 * p2)
    )
    # a33: the printed second bracket lacks the factor p, and its last term has T10 where
    # eq (21) with eq (22) gives T11
    out[..., 2, 2] = (
        params.I_beta * q * p2
        + D_s[2] * p
        + params.I_beta * params.omega_beta**2
        + rb2u2 / pi * (T.T5 - T.T4 * T.T10)
        + rb2u2 / pi * (T.T10 * T.T12 * C - 0.5 * T.T4 * T.T11 * p)
        + rb2u2 / pi * (0.5 * T.T11 * T.T12 * C * p - T.T3 * p2)
    )
    return out


def _gust_vector_as_printed(p: np.ndarray, params: SectionParameters, options: ModelOptions) -> np.ndarray:
    """Eqs (29), (30), (34): b_1 = 2 pi rho b U p psi_bar, b_2 = -/+ (1/2 + e) b b_1, b_3 = rho T12 b^2 U p phi_bar."""
    b, e, rho, U = params.b, params.e, params.rho, params.U
    T = theodorsen_coefficients(params.a, e)
    out = np.zeros(p.shape + (3,), dtype=complex)
    out[..., 0] = 2.0 * np.pi * rho * b * U * KUSSNER_JONES.duhamel_transfer(p)
    out[..., 1] = options.gust_moment_factor * (0.5 + e) * b * out[..., 0]
    if options.hinge_gust_moment:
        out[..., 2] = rho * T.T12 * b * b * U * WAGNER_JONES.duhamel_transfer(p)
    return out


def _relative_deviation(x: np.ndarray, oracle: np.ndarray) -> float:
    """The largest deviation of an entry of ``x`` from the oracle's, relative to the oracle's entry
    (to the largest entry of its row where that entry is zero)."""
    scale = np.maximum(np.abs(oracle), 1e-300 + np.abs(oracle).max(axis=-1, keepdims=True) * (oracle == 0))
    return float(np.max(np.abs(x - oracle) / scale))


_P = np.concatenate([1j * np.geomspace(1e-3, 30.0, 40), [0.05 + 0.3j, -0.02 + 1.1j, 0.4 + 0.05j, 2.0, 0.0]])
_SECTIONS = [SectionParameters(), SectionParameters(zeta_h=0.01, zeta_alpha=0.02, zeta_beta=0.03, U=40.0),
             SectionParameters(**CONNER1997.values)] + random_sections(8, seed=2112)


@pytest.mark.parametrize("params", _SECTIONS, ids=lambda p: f"U{p.U:.3g}-b{p.b:.3g}")
def test_appendix_from_the_operators_equals_the_printed_appendix(params):
    """A(p) and b(p), built from the time-domain model's aerodynamic operators, agree with the
    corrected Appendix written entry by entry to rounding (measured: at most 3.4e-14 entrywise), with Jones'
    C(k) and with the exact one (the Appendix's block: h, alpha, beta)."""
    assert _relative_deviation(appendix_matrix(_P, params)[:, :3, :3], _appendix_as_printed(
        _P, params, WAGNER_JONES.duhamel_transfer(_P))) < 1e-12
    k = np.geomspace(1e-3, 30.0, 40)
    C = theodorsen_function(k)
    assert _relative_deviation(appendix_matrix(1j * k, params, C)[:, :3, :3], _appendix_as_printed(1j * k, params, C)) < 1e-12
    for options in (ModelOptions(), ModelOptions(gust_moment_sign="printed"), ModelOptions(hinge_gust_moment=False)):
        assert _relative_deviation(gust_load_vector(_P, params, options)[:, :3],
                                   _gust_vector_as_printed(_P, params, options)) < 1e-12


def test_printed_appendix_oracle_sees_a_wrong_entry(paper_params):
    """The oracle comparison can fail: the printed a13 (without its factor p) is far from A(p)."""
    p = 1j * np.geomspace(1e-2, 3.0, 20)
    C = WAGNER_JONES.duhamel_transfer(p)
    oracle = _appendix_as_printed(p, paper_params, C)
    T = theodorsen_coefficients(paper_params.a, paper_params.e)
    rbu2 = paper_params.rho * paper_params.b * paper_params.U**2
    oracle[:, 0, 2] += rbu2 * (2.0 * T.T10 * C / p - T.T4) - rbu2 * (2.0 * T.T10 * C - T.T4 * p)
    assert _relative_deviation(appendix_matrix(p, paper_params)[:, :3, :3], oracle) > 0.1
