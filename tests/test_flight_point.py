"""The flight point (gustfmu_physics.flight_point): the density and the alleviation factor follow the
altitude, the design gust converts from EAS with the section's density, and the airspeed is given
as TAS, EAS or Mach, one of them."""

from __future__ import annotations

import numpy as np
import pytest

from gustfmu_physics.flight_point import flight_point


def test_flight_point_follows_the_altitude(point):
    assert point.params.rho == pytest.approx(1.225, rel=1e-6) and point.F_g == 1.0
    assert flight_point({"rho": 1.2256}).params.rho == 1.2256  # set by the user: kept
    high = flight_point({}, altitude=6000.0, Z_mo=12000.0, R1=0.8, R2=0.7)
    assert high.params.rho == pytest.approx(0.65970, rel=1e-4) and 0.7778 < high.F_g < 1.0  # ICAO table
    U_ref = (44 - (6000 - 4572) / (18288 - 4572) * (44 - 20.86)) * 0.3048  # EAS, CS-25.341(a)(5)
    assert high.U_ds(106.68) == pytest.approx(high.F_g * U_ref * (1.225 / high.params.rho) ** 0.5, rel=1e-6)  # TAS
    with pytest.raises(ValueError, match="give `F_g` or `Z_mo`, `R1`, `R2`, not both"):
        flight_point({}, F_g=0.9, Z_mo=1000.0)


def test_a_set_density_converts_the_gust_with_it():
    """EAS to TAS with the density the aerodynamics use: set rho = 0.4 at sea level and U_ds (TAS)
    grows by sqrt(1.225 / 0.4), as the ISA gives it at the altitude of that density."""
    from gustfmu_physics.regulations import design_gust_velocity

    point = flight_point({"rho": 0.4})
    assert point.U_ds(106.68) == pytest.approx(design_gust_velocity(106.68, 0.0, 1.0) * (1.225 / 0.4) ** 0.5, rel=1e-6)


def test_the_airspeed_as_EAS_or_Mach():
    """EAS and Mach give the same flight point as the TAS they convert to (with the section's rho and the
    ISA's speed of sound); two airspeeds, or a Mach number of 1, are refused in one line."""
    from gustfmu_physics.regulations import isa_speed_of_sound

    point = flight_point({}, altitude=3000.0, EAS=20.0)
    assert point.EAS == pytest.approx(20.0, rel=1e-12) and point.params.U == pytest.approx(20.0 / np.sqrt(
        point.params.rho / 1.225), rel=1e-4)
    mach = flight_point({}, altitude=3000.0, Mach=point.Mach)
    assert mach.params.U == pytest.approx(point.params.U, rel=1e-12)
    assert isa_speed_of_sound(0.0) == pytest.approx(340.294, abs=1e-3)
    with pytest.raises(ValueError, match="give one airspeed, not U and EAS"):
        flight_point({"U": 30.0}, EAS=20.0)
    with pytest.raises(ValueError, match=r"`Mach` = 1.0 is out of range: it must be in \(0, 1\)"):
        flight_point({}, Mach=1.0)
