"""The T-functions checked against physics, not against a copy of their formulas."""

import numpy as np
import pytest

from gustfmu_physics.indicial import WAGNER_JONES
from gustfmu_physics.model import aerodynamic_operators
from gustfmu_physics.parameters import ModelOptions, SectionParameters
from gustfmu_physics.theodorsen import theodorsen_coefficients, theodorsen_function


def test_hinge_at_trailing_edge_leaves_no_flap():
    T = theodorsen_coefficients(1.0, 0.3)
    for name in ("T1", "T3", "T4", "T5", "T7", "T8", "T9", "T10", "T11", "T12", "T13"):
        assert getattr(T, name) == pytest.approx(0.0, abs=1e-14), name


@pytest.mark.parametrize("e", [-0.4, 0.0, 0.35])
def test_hinge_at_leading_edge_is_pitch_about_the_leading_edge(e):
    """With a = -1 the flap is the whole plate pitching about x = -b: its loads must be
    those of eqs (19)-(22) for alpha with the elastic axis at -1."""
    b, rho, U = 1.3, 1.1, 40.0
    flap = aerodynamic_operators(SectionParameters(b=b, e=e, a=-1.0 + 1e-12, rho=rho, U=U, S_beta=0.0), ModelOptions())
    pitch_le = aerodynamic_operators(SectionParameters(b=b, e=-1.0 + 1e-12, a=0.5, rho=rho, U=U, S_beta=0.0), ModelOptions())
    # Lift per beta-motion equals lift per alpha-motion about the leading edge.
    np.testing.assert_allclose(flap.M_a[0, 2], pitch_le.M_a[0, 1], rtol=1e-6)
    np.testing.assert_allclose(flap.D_a[0, 2], pitch_le.D_a[0, 1], rtol=1e-6)
    np.testing.assert_allclose(flap.c_q[2], pitch_le.c_q[1], rtol=1e-6)
    np.testing.assert_allclose(flap.c_qdot[2], pitch_le.c_qdot[1], rtol=1e-6)
    # Hinge moment of the flap equals the pitching moment about the leading edge:
    # apparent inertia (this fixes the sign of T3), damping, stiffness and circulation.
    np.testing.assert_allclose(flap.M_a[2, 2], pitch_le.M_a[1, 1], rtol=1e-6)
    np.testing.assert_allclose(flap.D_a[2, 2], pitch_le.D_a[1, 1], rtol=1e-6)
    np.testing.assert_allclose(flap.K_a[2, 2], 0.0, atol=1e-6 * rho * b * b * U * U)
    np.testing.assert_allclose(flap.s_C[2], pitch_le.s_C[1], rtol=1e-6)


def test_T3_gives_positive_apparent_inertia_of_the_flap():
    for a in np.linspace(-0.99, 0.99, 41):
        T = theodorsen_coefficients(a, 0.0)
        assert -T.T3 / np.pi > 0.0
    # the printed Appendix sign, +(1/8 + a^2) arccos(a)^2, would give a negative one at a = -1
    a = -1.0
    printed = (0.125 + a * a) * np.pi**2 - 0.125 * (1 - a * a) * (5 * a * a + 4)
    assert -printed / np.pi < 0.0


def test_apparent_mass_matrix_is_symmetric_and_positive_definite():
    for a, e in [(0.5, 0.0), (0.8, -0.3), (0.2, 0.1), (-0.3, -0.5)]:
        Ma = aerodynamic_operators(SectionParameters(a=a, e=e, S_beta=0.0), ModelOptions()).M_a
        np.testing.assert_allclose(Ma, Ma.T, rtol=1e-13, atol=0)
        assert np.all(np.linalg.eigvalsh(Ma) > 0)


@pytest.mark.parametrize("a", [0.5, 0.7, -0.2])
def test_loads_do_not_depend_on_the_reference_point(a):
    """Moving the reference point (elastic axis) from e1 to e2 with the same physical
    motion must give the same lift and hinge moment, and M_alpha must shift by the
    moment of the lift. This fixes T9 = (T4 e + sqrt(1-a^2)^3 / 3) / 2 (not a T4)."""
    e1, e2 = -0.3, 0.25
    b = 1.143
    rng = np.random.default_rng(0)
    q1, qd1, qdd1 = rng.normal(size=(3, 3))
    # same motion seen from e2: h2 = h1 + b (e2 - e1) alpha (h down, alpha nose up)
    shift = np.array([[1.0, b * (e2 - e1), 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])

    def loads(e, q, qd, qdd):
        ops = aerodynamic_operators(SectionParameters(e=e, a=a, S_beta=0.0), ModelOptions())
        w = ops.c_q @ q + ops.c_qdot @ qd
        return -ops.M_a @ qdd - ops.D_a @ qd - ops.K_a @ q + ops.s_C * w  # C(k) = 1

    F1 = loads(e1, q1, qd1, qdd1)
    F2 = loads(e2, shift @ q1, shift @ qd1, shift @ qdd1)
    np.testing.assert_allclose(F2[0], F1[0], rtol=1e-12)
    np.testing.assert_allclose(F2[2], F1[2], rtol=1e-12)
    # nose-up moment about x_r of downward forces P_i at x_i: sum P_i (x_i - x_r), so
    # M(e2) = M(e1) - L b (e2 - e1).
    np.testing.assert_allclose(F2[1], F1[1] - b * (e2 - e1) * F1[0], rtol=1e-12)


def test_theodorsen_function_tabulated_values_and_jones_fit():
    # tabulated C(k) (Bisplinghoff, Ashley & Halfman, Table 5-1)
    c = theodorsen_function(np.array([0.1, 0.5, 1.0]))
    np.testing.assert_allclose(c.real, [0.8319, 0.5979, 0.5394], atol=1e-4)
    np.testing.assert_allclose(c.imag, [-0.1723, -0.1507, -0.1003], atol=1e-4)
    k = np.geomspace(1e-3, 10, 200)
    jones = WAGNER_JONES.duhamel_transfer(1j * k)
    assert np.max(np.abs(jones - theodorsen_function(k))) < 0.016
    with pytest.raises(ValueError, match="`k` must be finite and > 0"):
        theodorsen_function(0.0)


def test_hinge_outside_chord_rejected():
    with pytest.raises(ValueError, match="`a` = 1.5 is out of range"):
        theodorsen_coefficients(1.5, 0.0)
