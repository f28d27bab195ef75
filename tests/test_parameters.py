import math

import numpy as np
import pytest

from gustfmu_physics.parameters import GustParameters, ModelOptions, SectionParameters


def test_defaults_are_the_papers(paper_params):
    p = paper_params
    assert (p.b, p.e, p.a, p.m, p.S_alpha) == (1.143, 0.0, 0.5, 35.21, 0.0)
    assert (p.omega_h, p.omega_alpha, p.omega_beta, p.rho, p.U) == (29.09, 80.0, 60.0, 1.2256, 28.6)
    assert p.I_alpha == pytest.approx(1.143**2 * 35.21 / 3, rel=1e-15)
    assert p.I_beta == pytest.approx(1.143**2 * 35.21 / 48, rel=1e-15)
    assert p.S_beta == pytest.approx(1.143 * 35.21 / 16, rel=1e-15)
    g = GustParameters()
    assert (g.L, g.sigma_g) == (762.0, 1.0)


def test_derived_defaults_follow_b_and_m_unless_explicit(paper_params):
    q = paper_params.replace(b=2.0, m=10.0)
    assert (q.I_alpha, q.I_beta, q.S_beta) == pytest.approx((40 / 3, 40 / 48, 20 / 16))
    explicit = SectionParameters(I_alpha=30.0).replace(m=70.0)
    assert explicit.I_alpha == 30.0
    assert explicit.I_beta == pytest.approx(1.143**2 * 70.0 / 48)
    assert paper_params.replace(I_beta=0.5).replace(b=1.0).I_beta == 0.5


@pytest.mark.parametrize(
    "name, value, fragment",
    [
        ("b", 0.0, "`b` = 0.0 is out of range: it must be in (0, 100)"),
        ("m", -1.0, "`m` = -1.0 is out of range: it must be in (0, 1e+06)"),
        ("U", math.nan, "`U` = nan is out of range"),
        ("rho", math.inf, "`rho` = inf is out of range"),
        ("omega_beta", 0.0, "`omega_beta` = 0.0 is out of range: it must be in (0, 1e+07)"),
        ("I_alpha", -2.0, "`I_alpha` = -2.0 is out of range"),
        ("a", 1.0, "`a` = 1.0 is out of range: it must be in (-1, 1)"),
        ("a", -1.2, "`a` = -1.2 is out of range: it must be in (-1, 1)"),
        ("e", 1.5, "`e` = 1.5 is out of range: it must be in (-1, 1)"),
        ("S_beta", math.nan, "`S_beta` = nan is out of range: it must be in (-1e+09, 1e+09)"),
    ],
)
def test_bad_values_name_parameter_value_and_range(name, value, fragment):
    with pytest.raises(ValueError) as info:
        SectionParameters(**{name: value})
    assert fragment in str(info.value)


def test_non_numbers_and_unknown_names_are_rejected(paper_params):
    with pytest.raises(ValueError, match="`U` must be a real number, got 'fast'"):
        SectionParameters(U="fast")
    with pytest.raises(ValueError, match="unknown section parameter.*'speed'.*valid: b, e, a"):
        paper_params.replace(speed=3.0)
    with pytest.raises(ValueError, match="`L` = -5.0 is out of range"):
        GustParameters(L=-5.0)


def test_mass_matrix_must_be_positive_definite():
    with pytest.raises(ValueError, match="not positive definite.*`S_alpha` = 40"):
        SectionParameters(S_alpha=40.0)
    assert np.all(np.linalg.eigvalsh(SectionParameters().structural_mass_matrix()) > 0)


def test_model_options_are_checked():
    with pytest.raises(ValueError, match="`dof` = 4 is not allowed"):
        ModelOptions(dof=4)
    with pytest.raises(ValueError, match="`gust_moment_sign` = 'plus'"):
        ModelOptions(gust_moment_sign="plus")
    assert ModelOptions().gust_moment_factor == -1.0
    assert ModelOptions(gust_moment_sign="printed").gust_moment_factor == 1.0
