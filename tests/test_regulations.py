"""CS-25.341's numbers against the paragraphs' own values, and the ISA."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gustfmu_physics.regulations import (
    FT,
    H_RANGE,
    TURBULENCE_SCALE,
    design_gust_velocity,
    discrete_gust_profile,
    flight_profile_alleviation_factor,
    isa_density,
    reference_gust_velocity,
    tas_from_eas,
    turbulence_intensity,
)


def test_the_rules_lengths_in_si():
    assert H_RANGE == (pytest.approx(9.144, abs=1e-12), pytest.approx(106.68, abs=1e-12))
    assert TURBULENCE_SCALE == pytest.approx(762.0, abs=1e-12) and FT == 0.3048


@pytest.mark.parametrize("altitude, printed", [(0.0, 17.07), (4572.0, 13.41), (18288.0, 6.36)])
def test_reference_gust_velocity_at_the_break_points(altitude, printed):
    """CS-25.341(a)(5): the metric values the paragraph prints, to their last digit."""
    assert round(reference_gust_velocity(altitude), 2) == printed
    assert reference_gust_velocity(altitude, at_VD=True) == pytest.approx(0.5 * reference_gust_velocity(altitude))


def test_reference_gust_velocity_is_linear_between_the_break_points():
    assert reference_gust_velocity(2286.0) == pytest.approx(0.5 * (56 + 44) * FT, rel=1e-12)
    assert reference_gust_velocity(0.5 * (4572 + 18288)) == pytest.approx(0.5 * (44 + 20.86) * FT, rel=1e-12)


@pytest.mark.parametrize("altitude, printed", [(0.0, 27.43), (7315.2, 24.08), (12000.0, 24.08), (18288.0, 24.08)])
def test_turbulence_intensity_at_the_break_points_and_constant_above(altitude, printed):
    """CS-25.341(b)(3): U_sigma_ref 90 ft/s at sea level, linear to 79 ft/s at 24 000 ft, constant above."""
    assert round(turbulence_intensity(altitude, 1.0), 2) == printed
    assert turbulence_intensity(altitude, 0.8, at_VD=True) == pytest.approx(0.5 * 0.8 * turbulence_intensity(altitude, 1.0))


def test_flight_profile_alleviation_factor():
    """CS-25.341(a)(6): (F_gz + F_gm)/2 at sea level, linear to 1 at Z_mo, 1 above."""
    Z_mo, R1, R2 = 12_000.0, 0.8, 0.7
    F_gz = 1 - Z_mo / 76200.0
    F_gm = math.sqrt(R2 * math.tan(math.pi * R1 / 4))
    sea = flight_profile_alleviation_factor(0.0, Z_mo, R1, R2)
    assert sea == pytest.approx(0.5 * (F_gz + F_gm), rel=1e-14)
    assert flight_profile_alleviation_factor(Z_mo / 2, Z_mo, R1, R2) == pytest.approx(0.5 * (sea + 1.0), rel=1e-14)
    assert flight_profile_alleviation_factor(Z_mo, Z_mo, R1, R2) == 1.0
    assert flight_profile_alleviation_factor(15_000.0, Z_mo, R1, R2) == 1.0
    with pytest.raises(ValueError, match=r"`R1` = 1.5 is out of range: it must be in \(0, 1\]"):
        flight_profile_alleviation_factor(0.0, Z_mo, 1.5, R2)


def test_design_gust_velocity():
    """CS-25.341(a)(4): U_ds(350 ft) = U_ref F_g, and U_ds grows with H as H^(1/6)."""
    for altitude in (0.0, 3000.0, 10000.0):
        assert design_gust_velocity(350 * FT, altitude, 0.85) == pytest.approx(0.85 * reference_gust_velocity(altitude),
                                                                               rel=1e-14)
    H = np.linspace(*H_RANGE, 50)
    U = design_gust_velocity(H, 0.0, 1.0)
    assert np.all(np.diff(U) > 0)
    assert U[0] / U[-1] == pytest.approx((30 / 350) ** (1 / 6), rel=1e-12)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: design_gust_velocity(5.0, 0.0, 1.0), r"`H` = 5.0 is out of range: every gust gradient distance must be in \[9.144, 106.68\] m"),
        (lambda: design_gust_velocity(50.0, 0.0, 1.5), r"`F_g` = 1.5 is out of range: it must be in \(0, 1\]"),
        (lambda: reference_gust_velocity(20000.0), r"`altitude` = 20000.0 m is out of range: it must be in \[0, 18288\] m"),
        (lambda: turbulence_intensity(float("nan"), 1.0), r"`altitude` = nan m is out of range"),
    ],
)
def test_values_outside_the_rule_are_refused(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_the_discrete_gust_shape():
    s = np.array([-1.0, 0.0, 25.0, 50.0, 100.0, 101.0])
    np.testing.assert_allclose(discrete_gust_profile(s, 50.0, 10.0), [0.0, 0.0, 5.0, 10.0, 0.0, 0.0], atol=1e-12)


def test_the_standard_atmosphere():
    assert isa_density(0.0) == pytest.approx(1.225, rel=1e-6)
    assert isa_density(11000.0) == pytest.approx(0.36392, rel=1e-4)  # the tropopause, ICAO
    assert tas_from_eas(100.0, 0.0) == pytest.approx(100.0, rel=1e-12)
    assert tas_from_eas(100.0, 11000.0) == pytest.approx(100.0 * math.sqrt(1.225 / 0.36392), rel=1e-4)
