"""The state space of eqs (18)-(34) against the corrected Appendix, A(p)^-1 b."""

import numpy as np
import pytest

from tests.helpers import random_sections
from gustfmu_physics.frequency import appendix_matrix, gust_load_vector, transfer_function
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import ModelOptions, SectionParameters

OPTIONS = [
    ModelOptions(),
    ModelOptions(gust_moment_sign="printed"),
    ModelOptions(hinge_gust_moment=False),
    ModelOptions(dof=2),
]


def _p_values() -> np.ndarray:
    """60 reduced frequencies on the imaginary axis and 10 points off it."""
    k = np.geomspace(1e-3, 30.0, 60)
    off = np.array([0.05 + 0.3j, -0.02 + 1.1j, 0.4 + 0.05j, 1.0 + 2.0j, 0.01 + 0.01j, -0.01 + 0.2j, 2 + 0j, 0.3 + 0.7j, 3j + 0.2, 0.1])
    return np.concatenate([1j * k, off])


def _max_rel_error(params: SectionParameters, options: ModelOptions) -> float:
    p = _p_values()
    H = transfer_function(p, params, options)
    G = build_model(params, options).transfer(p * params.U / params.b)[:, : options.dof]
    return float(np.max(np.abs(G - H) / np.abs(H)))


@pytest.mark.parametrize("options", OPTIONS, ids=lambda o: f"dof{o.dof}-{o.gust_moment_sign}-hinge{o.hinge_gust_moment}")
def test_state_space_equals_appendix_transfer_for_paper_set(paper_params, options):
    assert _max_rel_error(paper_params, options) <= 1e-9


@pytest.mark.parametrize("params", random_sections(24, seed=20261212), ids=lambda p: f"U{p.U:.0f}")
def test_state_space_equals_appendix_transfer_for_random_sets(params):
    for options in OPTIONS:
        assert _max_rel_error(params, options) <= 1e-9


def test_printed_appendix_entries_would_break_the_identity(paper_params):
    """The deviations written in frequency.py matter: a13 without the factor p breaks
    H = A^-1 b against the state space (this is what the identity test would see)."""
    p = 1j * np.geomspace(1e-2, 3.0, 20)
    A = appendix_matrix(p, paper_params)
    b = gust_load_vector(p, paper_params)
    from gustfmu_physics.theodorsen import theodorsen_coefficients

    T = theodorsen_coefficients(paper_params.a, paper_params.e)
    rbu2 = paper_params.rho * paper_params.b * paper_params.U**2
    C = 1.0 - 0.165 * p / (p + 0.0455) - 0.335 * p / (p + 0.3)
    A_printed = A.copy()
    A_printed[:, 0, 2] += rbu2 * (2 * T.T10 * C / p - T.T4) - rbu2 * (2 * T.T10 * C - T.T4 * p)
    H_printed = np.linalg.solve(A_printed, b[..., None])[..., 0]
    G = build_model(paper_params).transfer(p * paper_params.U / paper_params.b)[:, :3]
    assert np.max(np.abs(G - H_printed) / np.abs(G)) > 0.1


def test_low_airspeed_is_stable_and_mass_matrix_positive_definite(paper_params):
    for U in (0.5, 1.0, 2.0):
        for options in OPTIONS:
            model = build_model(paper_params.replace(U=U), options)
            assert np.all(model.eigenvalues.real < 0), (U, options)
            assert np.all(np.linalg.eigvalsh(0.5 * (model.M + model.M.T)) > 0)
            np.testing.assert_allclose(model.M, model.M.T, rtol=1e-14)


def test_two_dof_is_the_limit_of_stiff_hinge(paper_params):
    p = 1j * np.geomspace(1e-2, 5.0, 40)
    H2 = transfer_function(p, paper_params, ModelOptions(dof=2))
    H3 = transfer_function(p, paper_params.replace(omega_beta=1e5), ModelOptions())
    np.testing.assert_allclose(H3[:, :2], H2, rtol=2e-4)
    assert np.max(np.abs(H3[:, 2])) < 1e-5 * np.max(np.abs(H3[:, 1]))


def test_gust_moment_sign_flips_only_b2(paper_params):
    p = np.array([0.3j])
    b_c = gust_load_vector(p, paper_params, ModelOptions())
    b_p = gust_load_vector(p, paper_params, ModelOptions(gust_moment_sign="printed"))
    np.testing.assert_allclose(b_c[:, [0, 2]], b_p[:, [0, 2]], rtol=0)
    np.testing.assert_allclose(b_c[:, 1], -b_p[:, 1], rtol=0)
    # consistent: the gust lift acts at the quarter chord, (1/2 + e) b ahead of the axis
    assert b_c[0, 1] / b_c[0, 0] == pytest.approx(-(0.5 + paper_params.e) * paper_params.b)


def test_hinge_gust_moment_hardly_matters_for_plunge(paper_params):
    """The paper: leaving out M_beta^G leaves the results virtually unchanged."""
    p = 1j * np.geomspace(1e-3, 10.0, 400)
    with_m = np.abs(transfer_function(p, paper_params, ModelOptions()))
    without = np.abs(transfer_function(p, paper_params, ModelOptions(hinge_gust_moment=False)))
    change_h = np.max(np.abs(with_m[:, 0] - without[:, 0])) / np.max(with_m[:, 0])
    change_beta = np.max(np.abs(with_m[:, 2] - without[:, 2])) / np.max(with_m[:, 2])
    # measured: |H_h| changes by 2.0 % of its peak, |H_beta| by 24 %
    assert 1e-3 < change_h < 0.03
    assert change_beta > 5 * change_h  # it acts on the flap first


def test_gust_loads_of_a_clamped_section(paper_params):
    """With the structure clamped (stiff, so q ~ 0) the load outputs at steady state are the
    gust loads alone: L^G = 2 pi rho b U w_G (eq 29, Kussner's final value 1),
    M_alpha^G = -(1/2 + e) b L^G (consistent eq 30) and M_beta^G = rho T12 b^2 U w_G (eq 34)."""
    from gustfmu_physics.theodorsen import theodorsen_coefficients

    p = paper_params.replace(omega_h=1e6, omega_alpha=1e6, omega_beta=1e6, e=0.2)
    Y = build_model(p).transfer(np.array([1e-7]))[0]
    assert np.max(np.abs(Y[:3])) < 1e-9
    lift = 2 * np.pi * p.rho * p.b * p.U
    T12 = theodorsen_coefficients(p.a, p.e).T12
    np.testing.assert_allclose(Y[3:].real, [lift, -(0.5 + p.e) * p.b * lift, p.rho * T12 * p.b**2 * p.U], rtol=1e-5)
    printed = build_model(p, ModelOptions(gust_moment_sign="printed")).transfer(np.array([1e-7]))[0]
    assert printed[4].real == pytest.approx(+(0.5 + p.e) * p.b * lift, rel=1e-5)


def test_model_sizes_and_names(paper_params):
    model = build_model(paper_params)
    assert model.output_names == ("h", "alpha", "beta", "lift", "M_alpha", "M_beta")
    assert model.n_states == 12
    assert build_model(paper_params, ModelOptions(dof=2)).n_states == 8
    assert build_model(paper_params, ModelOptions(hinge_gust_moment=False)).n_states == 10


def test_strain_energies(paper_params):
    model = build_model(paper_params)
    E = model.strain_energies(np.array([0.01, 0.002, 0.003, 99.0, 99.0, 99.0]))
    p = paper_params
    expected = [0.5 * p.m * p.omega_h**2 * 1e-4, 0.5 * p.I_alpha * p.omega_alpha**2 * 4e-6, 0.5 * p.I_beta * p.omega_beta**2 * 9e-6]
    np.testing.assert_allclose(E, expected, rtol=1e-14)
