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
    model = build_model(p)
    Y = dict(zip(model.output_names, model.transfer(np.array([1e-7]), "w_G")[0]))
    assert max(abs(Y[n]) for n in ("h", "alpha", "beta")) < 1e-9
    lift = 2 * np.pi * p.rho * p.b * p.U
    T12 = theodorsen_coefficients(p.a, p.e).T12
    np.testing.assert_allclose([Y["lift"].real, Y["M_alpha"].real, Y["M_beta"].real],
                               [lift, -(0.5 + p.e) * p.b * lift, p.rho * T12 * p.b**2 * p.U], rtol=1e-5)
    printed = build_model(p, ModelOptions(gust_moment_sign="printed"))
    assert printed.transfer(np.array([1e-7]))[0, printed.output_names.index("M_alpha")].real == pytest.approx(
        +(0.5 + p.e) * p.b * lift, rel=1e-5)


def test_model_sizes_and_names(paper_params):
    model = build_model(paper_params)
    assert model.input_names == ("w_G", "beta_c")
    assert model.output_names == ("h", "alpha", "beta", "h_dot", "alpha_dot", "beta_dot", "h_ddot",
                                  "lift", "M_alpha", "M_beta")
    assert model.n_states == 12
    two = build_model(paper_params, ModelOptions(dof=2))
    assert two.n_states == 8 and two.input_names == ("w_G",)
    assert two.output_names == ("h", "alpha", "h_dot", "alpha_dot", "h_ddot", "lift", "M_alpha")
    assert build_model(paper_params, ModelOptions(hinge_gust_moment=False)).n_states == 10


def test_strain_energies_act_on_the_springs_deflections(paper_params):
    model = build_model(paper_params)
    x = np.zeros(model.n_states)
    x[:3] = [0.01, 0.002, 0.003]
    p = paper_params
    expected = [0.5 * p.m * p.omega_h**2 * 1e-4, 0.5 * p.I_alpha * p.omega_alpha**2 * 4e-6,
                0.5 * p.I_beta * p.omega_beta**2 * 9e-6]
    np.testing.assert_allclose(model.strain_energies(x, np.array([5.0, 0.0])), expected, rtol=1e-14)
    # the hinge spring acts on beta - beta_c: no energy when the flap sits at the command
    np.testing.assert_allclose(model.strain_energies(x, np.array([0.0, 0.003])), expected[:2] + [0.0], rtol=1e-14)


# ------------------------------------------------------------------- beta_c
def test_constant_command_in_near_vacuum_sets_the_flap_alone(paper_params):
    """Static check: with rho tiny, a constant beta_c gives a steady beta = beta_c and h = alpha = 0
    (the actuator's torque is internal to the section: no force on h or alpha)."""
    model = build_model(paper_params.replace(rho=1e-12))
    steady = dict(zip(model.output_names, model.transfer(np.array([1e-9]), "beta_c")[0].real))
    assert steady["beta"] == pytest.approx(1.0, abs=1e-12)
    assert abs(steady["h"]) < 1e-12 and abs(steady["alpha"]) < 1e-12
    assert max(abs(steady[n]) for n in ("lift", "M_alpha", "M_beta")) < 1e-8


@pytest.mark.parametrize("params", [SectionParameters()] + random_sections(6, seed=88), ids=lambda p: f"U{p.U:.0f}")
def test_command_response_equals_appendix_with_the_actuator_load(params):
    """H_beta_c(p) = A(p)^-1 (0, 0, I_beta omega_beta^2): the actuator's generalised force on eq (18c)
    through the corrected Appendix matrix, against the state space."""
    p = _p_values()
    A = appendix_matrix(p, params)
    rhs = np.array([0.0, 0.0, params.I_beta * params.omega_beta**2])
    H = np.linalg.solve(A, np.broadcast_to(rhs, A.shape[:2])[..., None])[..., 0]
    G = build_model(params).transfer(p * params.U / params.b, "beta_c")[:, :3]
    assert float(np.max(np.abs(G - H) / np.abs(H))) <= 1e-9


@pytest.mark.parametrize("options", OPTIONS[:3], ids=["consistent", "printed", "no-hinge-gust"])
def test_loads_balance_the_structure_and_equal_the_aerodynamic_operators(paper_params, options):
    """Loads identity, two ways, for random states and inputs: the load outputs equal
    M_s q_ddot + K_s q - F_act (eq 18 with the actuator's torque F_act = (0, 0, K_beta beta_c)),
    and the aerodynamic forces of eqs (19)-(34) computed from the operators directly."""
    from gustfmu_physics.indicial import KUSSNER_JONES, WAGNER_JONES
    from gustfmu_physics.model import aerodynamic_operators

    model = build_model(paper_params, options)
    rng = np.random.default_rng(4)
    x, u = rng.normal(size=(50, model.n_states)), rng.normal(size=(50, 2)) * [1.0, 0.05]
    y = x @ model.C.T + u @ model.D.T
    loads = y[:, [model.output_names.index(n) for n in ("lift", "M_alpha", "M_beta")]]
    qddot = x @ model.A[3:6].T + u @ model.B[3:6].T
    q, qdot = x[:, :3], x[:, 3:6]
    K = paper_params.structural_stiffness_matrix()
    F_act = np.outer(u[:, 1], [0.0, 0.0, K[2, 2]])
    structural = qddot @ paper_params.structural_mass_matrix().T + q @ K.T - F_act
    np.testing.assert_allclose(loads, structural, rtol=1e-9, atol=1e-9 * np.max(np.abs(loads)))
    aero = aerodynamic_operators(paper_params, options)
    s = dict(zip(model.state_names, x.T))
    rbu = paper_params.rho * paper_params.b * paper_params.U
    w34 = q @ aero.c_q + qdot @ aero.c_qdot
    wagner = WAGNER_JONES.initial_value * w34 + np.column_stack([s["wagner_1"], s["wagner_2"]]) @ WAGNER_JONES.b
    kussner = KUSSNER_JONES.initial_value * u[:, 0] + np.column_stack([s["kussner_1"], s["kussner_2"]]) @ KUSSNER_JONES.b
    F = -qddot @ aero.M_a.T - qdot @ aero.D_a.T - q @ aero.K_a.T + rbu * np.outer(wagner, aero.s_C)
    F += rbu * np.outer(kussner, aero.g_K)
    if options.hinge_gust_moment:
        hinge = WAGNER_JONES.initial_value * u[:, 0] + np.column_stack([s["hinge_gust_1"], s["hinge_gust_2"]]) @ WAGNER_JONES.b
        F += rbu * np.outer(hinge, aero.g_W)
    np.testing.assert_allclose(loads, F, rtol=1e-9, atol=1e-9 * np.max(np.abs(loads)))


def test_sensor_outputs_and_the_feedthrough_structure(paper_params):
    model = build_model(paper_params)
    rng = np.random.default_rng(5)
    x, u = rng.normal(size=model.n_states), rng.normal(size=2)
    y = dict(zip(model.output_names, model.C @ x + model.D @ u))
    xdot = model.A @ x + model.B @ u
    assert (y["h_dot"], y["alpha_dot"], y["beta_dot"]) == tuple(x[3:6])
    assert y["h_ddot"] == pytest.approx(xdot[3], rel=1e-14)  # d/dt h_dot
    through = model.feedthrough()
    assert all(through[n] == () for n in ("h", "alpha", "beta", "h_dot", "alpha_dot", "beta_dot"))
    # the spring acts on beta - beta_c at once; the apparent mass carries it into every load
    assert all(through[n] == ("w_G", "beta_c") for n in ("h_ddot", "lift", "M_alpha", "M_beta"))


def test_zero_command_leaves_the_gust_response_unchanged_to_the_bit(paper_params):
    """An input held at zero changes nothing in the others' results, to the last bit
    (each input's column of Gamma comes from its own exponential)."""
    from gustfmu_physics.lti import HeldInputStepper

    model = build_model(paper_params)
    w = np.random.default_rng(6).normal(size=300)
    x2, y2 = HeldInputStepper(model).simulate(np.column_stack([w, np.zeros_like(w)]), 1e-3)
    x1, y1 = HeldInputStepper(model.select(inputs="w_G")).simulate(w, 1e-3)
    assert np.array_equal(x1, x2) and np.array_equal(y1, y2)
