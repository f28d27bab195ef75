"""Flutter (eq 40) against the paper's statements, and the root finder's accuracy."""

import numpy as np
import pytest

from gustfmu_physics.flutter import (
    find_flutter,
    flutter_exact_theodorsen,
    flutter_sweep,
    modal_branches,
    stability_margin,
)
from gustfmu_physics.parameters import ModelOptions

TWO_DOF = ModelOptions(dof=2)


def test_two_dof_flutter_speed_is_about_137(paper_params):
    r = find_flutter(paper_params, TWO_DOF)
    assert r.status == "flutter"
    assert r.flutter_speed == pytest.approx(137.0, rel=0.01)
    assert r.flutter_speed == pytest.approx(136.580, abs=0.01)  # regression value
    assert 40.0 < r.flutter_frequency < 80.0  # between omega_h and omega_alpha: bending-torsion


def test_flutter_speed_is_a_root_to_1e_6(paper_params):
    for options in (TWO_DOF, ModelOptions()):
        U_f = find_flutter(paper_params, options).flutter_speed
        assert stability_margin(paper_params.replace(U=U_f * (1 - 1e-6)), options) < 0
        assert stability_margin(paper_params.replace(U=U_f * (1 + 1e-6)), options) > 0


def test_lowest_flutter_speed_near_omega_beta_20(paper_params):
    values = np.arange(5.0, 121.0, 5.0)
    speeds = np.array([r.flutter_speed for r in flutter_sweep(paper_params, "omega_beta", values)])
    assert values[np.argmin(speeds)] == 20.0
    # and the asymptote: the 3-DOF flutter speed approaches the 2-DOF one
    two = find_flutter(paper_params, TWO_DOF).flutter_speed
    assert speeds[-1] == pytest.approx(two, rel=0.03)


def test_flutter_free_above_omega_beta_55_at_28_6(paper_params):
    assert paper_params.U == 28.6
    values = np.arange(55.5, 121.0, 2.5)
    for r in flutter_sweep(paper_params, "omega_beta", values):
        assert r.flutter_speed > 28.6
    # the boundary: flutter speed equals 28.6 m/s at omega_beta within 1 rad/s of 55
    from scipy.optimize import brentq

    boundary = brentq(lambda w: find_flutter(paper_params.replace(omega_beta=w)).flutter_speed - 28.6, 45.0, 65.0, xtol=1e-4)
    assert boundary == pytest.approx(55.0, abs=1.0)


def test_exact_theodorsen_moves_two_dof_flutter_by_about_one_percent(paper_params):
    jones = find_flutter(paper_params, TWO_DOF)
    exact = flutter_exact_theodorsen(paper_params, TWO_DOF, jones)
    assert exact.flutter_speed == pytest.approx(135.166, abs=0.01)
    assert 0.002 < abs(exact.flutter_speed / jones.flutter_speed - 1) < 0.03
    assert exact.flutter_frequency == pytest.approx(jones.flutter_frequency, rel=0.03)


def test_no_flutter_and_unstable_start(paper_params):
    none = find_flutter(paper_params, TWO_DOF, U_stop=100.0)
    assert none.status == "none" and none.flutter_speed is None
    assert "no flutter between U = 0.1 and 100 m/s" in none.describe()
    start = find_flutter(paper_params.replace(omega_beta=60.0), U_start=40.0, U_stop=60.0)
    assert start.status == "unstable_at_start" and start.flutter_speed is None


@pytest.mark.parametrize(
    "kwargs, message",
    [({"U_start": 0.0}, "`U_start` = 0.0"), ({"U_stop": 0.05}, "`U_stop` = 0.05"), ({"U_step": -1.0}, "`U_step` = -1.0")],
)
def test_bad_search_range(paper_params, kwargs, message):
    with pytest.raises(ValueError, match=message):
        find_flutter(paper_params, **kwargs)


def test_modal_branches_cross_zero_damping_at_flutter(paper_params):
    r = find_flutter(paper_params)
    U = np.array([r.flutter_speed * 0.99, r.flutter_speed * 1.01])
    br = modal_branches(paper_params, U)
    assert br.frequency.shape == (2, 3)
    j = np.argmin(np.abs(br.frequency[0] - r.flutter_frequency))
    assert br.damping_ratio[0, j] > 0 > br.damping_ratio[1, j]


@pytest.mark.parametrize("omega_beta, jones, exact", [(60.0, 36.5886, 35.7602), (20.0, 0.29742, 0.32541), (110.0, 133.887, 132.554)])
def test_exact_theodorsen_three_dof(paper_params, omega_beta, jones, exact):
    p = paper_params.replace(omega_beta=omega_beta)
    r = find_flutter(p)
    e = flutter_exact_theodorsen(p, initial=r)
    assert r.flutter_speed == pytest.approx(jones, rel=1e-4) and e.flutter_speed == pytest.approx(exact, rel=1e-4)
    # at the exact flutter point the corrected Appendix matrix with C(k) is singular (eq 40)
    from gustfmu_physics.frequency import appendix_matrix
    from gustfmu_physics.theodorsen import theodorsen_function

    k = e.flutter_frequency * p.b / e.flutter_speed
    A = appendix_matrix(1j * k, p.replace(U=e.flutter_speed), theodorsen_function(k))[0]
    s = np.linalg.svd(A, compute_uv=False)
    assert s[-1] / s[0] < 1e-9
