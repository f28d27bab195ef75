r"""The certification gusts of CS-25.341, from the rule's text: discrete gusts and continuous turbulence.

SI units throughout (1 ft = 0.3048 m exactly, so 350 ft = 106.68 m). Speeds of the
discrete gust's reference table are equivalent airspeeds (EAS), those of continuous
turbulence true airspeeds (TAS); altitudes are pressure altitudes of the International
Standard Atmosphere (the ``ambiance`` package, ICAO 1993).

CS-25.341(a), discrete gust
---------------------------
(a)(2): ``U = (U_ds / 2) (1 - cos(pi s / H))`` for ``0 <= s <= 2H``, where ``s`` is the
distance penetrated into the gust and ``H`` the gust gradient distance.
(a)(3): ``H`` between 30 ft and 350 ft (9.144 m to 106.68 m).
(a)(4): ``U_ds = U_ref F_g (H / 350 ft)^(1/6)``.
(a)(5): ``U_ref`` (EAS) 56 ft/s (17.07 m/s) at sea level, reduced linearly to 44 ft/s
(13.41 m/s) at 15 000 ft (4572 m), then linearly to 20.86 ft/s (6.36 m/s) at 60 000 ft
(18 288 m); half these values at ``V_D``.
(a)(6): the flight profile alleviation factor ``F_g``: at sea level
``F_g = (F_gz + F_gm) / 2`` with ``F_gz = 1 - Z_mo / 250 000 ft`` (76 200 m) and
``F_gm = sqrt(R2 tan(pi R1 / 4))``, ``R1 = MLW / MTOW``, ``R2 = MZFW / MTOW``; it
increases linearly to 1 at the maximum operating altitude ``Z_mo``.

CS-25.341(b), continuous turbulence
-----------------------------------
The design value of a load is ``P = P_1g +/- U_sigma A_bar``, ``A_bar`` the ratio of the
RMS load to the RMS gust velocity; ``U_sigma = U_sigma_ref F_g`` with ``U_sigma_ref``
(TAS) 90 ft/s (27.43 m/s) at sea level, reduced linearly to 79 ft/s (24.08 m/s) at
24 000 ft (7315 m) and constant above; half at ``V_D``. The von Karman spectrum has the
scale of turbulence ``L = 2500 ft`` (762 m).

The metric values the rule prints (17.07, 13.41, 6.36, 27.43, 24.08 m/s) are its feet
values times 0.3048, rounded; this module uses the feet values converted exactly, and
the tests check them against the printed ones to their last digit.
"""

from __future__ import annotations

import functools
import math

import numpy as np

__all__ = [
    "FT",
    "H_RANGE",
    "ALTITUDE_RANGE",
    "TURBULENCE_SCALE",
    "isa_density",
    "isa_speed_of_sound",
    "tas_from_eas",
    "reference_gust_velocity",
    "flight_profile_alleviation_factor",
    "design_gust_velocity",
    "discrete_gust_profile",
    "turbulence_intensity",
]

#: One foot [m].
FT = 0.3048
#: CS-25.341(a)(3): the gust gradient distances [m], 30 ft to 350 ft.
H_RANGE: tuple[float, float] = (30 * FT, 350 * FT)
#: The altitudes the rule's tables cover [m]: sea level to 60 000 ft.
ALTITUDE_RANGE: tuple[float, float] = (0.0, 60_000 * FT)
#: CS-25.341(b): the scale of turbulence [m], 2500 ft.
TURBULENCE_SCALE = 2500 * FT
#: CS-25.341(a)(6): the altitude of F_gz [m], 250 000 ft.
_F_GZ_ALTITUDE = 250_000 * FT
#: CS-25.341(a)(5): U_ref [m/s EAS] at its break points [m].
_U_REF = ((0.0, 56 * FT), (15_000 * FT, 44 * FT), (60_000 * FT, 20.86 * FT))
#: CS-25.341(b)(3): U_sigma_ref [m/s TAS] at its break points [m]; constant above the last.
_U_SIGMA_REF = ((0.0, 90 * FT), (24_000 * FT, 79 * FT))


def _check_altitude(altitude: float) -> float:
    low, high = ALTITUDE_RANGE
    h = float(altitude)
    if not (math.isfinite(h) and low <= h <= high):
        raise ValueError(f"`altitude` = {altitude!r} m is out of range: it must be in [{low:g}, {high:g}] m "
                         "(sea level to 60 000 ft, the range of CS-25.341)")
    return h


def _interpolate(table: tuple[tuple[float, float], ...], altitude: float) -> float:
    heights, values = zip(*table)
    return float(np.interp(altitude, heights, values))


def isa_density(altitude: float) -> float:
    """Air density of the International Standard Atmosphere at the pressure altitude ``altitude`` [kg/m^3].

    ``ambiance`` (ICAO 1993) takes geometric heights; the pressure altitude is the
    geopotential one, converted first. Kept for the last altitudes asked: a flight point's
    gusts ask for the sea-level density at each of their hundreds of gusts (0.1 ms a call).

    Examples
    --------
    >>> round(isa_density(0.0), 4)
    1.225
    """
    return _isa_density(_check_altitude(altitude))


@functools.lru_cache(maxsize=256)
def _isa_density(altitude: float) -> float:
    from ambiance import Atmosphere

    geometric = Atmosphere.geop2geom_height(altitude)  # pressure altitudes are geopotential
    return float(Atmosphere(geometric).density[0])


def isa_speed_of_sound(altitude: float) -> float:
    """Speed of sound of the International Standard Atmosphere at the pressure altitude ``altitude`` [m/s].

    Examples
    --------
    >>> round(isa_speed_of_sound(0.0), 2)
    340.29
    """
    from ambiance import Atmosphere

    return float(Atmosphere(Atmosphere.geop2geom_height(_check_altitude(altitude))).speed_of_sound[0])


def tas_from_eas(eas: float, altitude: float) -> float:
    """True airspeed of the equivalent airspeed ``eas`` at ``altitude``: ``EAS sqrt(rho_0 / rho)``."""
    from ambiance import Atmosphere

    return float(eas) * math.sqrt(float(Atmosphere(0.0).density[0]) / isa_density(altitude))


def reference_gust_velocity(altitude: float, at_VD: bool = False) -> float:
    """CS-25.341(a)(5): ``U_ref`` [m/s EAS] at ``altitude`` [m]; half at ``V_D``.

    Examples
    --------
    >>> round(reference_gust_velocity(0.0), 2), round(reference_gust_velocity(4572.0), 2)
    (17.07, 13.41)
    """
    value = _interpolate(_U_REF, _check_altitude(altitude))
    return 0.5 * value if at_VD else value


def flight_profile_alleviation_factor(altitude: float, Z_mo: float, R1: float, R2: float) -> float:
    """CS-25.341(a)(6): ``F_g`` at ``altitude`` for the maximum operating altitude ``Z_mo`` [m]
    and the mass ratios ``R1 = MLW/MTOW``, ``R2 = MZFW/MTOW``.

    ``F_g = (F_gz + F_gm) / 2`` at sea level, increasing linearly to 1 at ``Z_mo`` (and 1 above).

    Examples
    --------
    >>> round(flight_profile_alleviation_factor(0.0, 12_000.0, 0.8, 0.7), 4)
    0.7778
    """
    for name, value, low, high in (("Z_mo", Z_mo, 0.0, _F_GZ_ALTITUDE), ("R1", R1, 0.0, 1.0), ("R2", R2, 0.0, 1.0)):
        if not (math.isfinite(value) and low < value <= high):
            raise ValueError(f"`{name}` = {value!r} is out of range: it must be in ({low:g}, {high:g}]")
    h = _check_altitude(altitude)
    F_gz = 1.0 - Z_mo / _F_GZ_ALTITUDE
    F_gm = math.sqrt(R2 * math.tan(math.pi * R1 / 4.0))
    sea_level = 0.5 * (F_gz + F_gm)
    return 1.0 if h >= Z_mo else sea_level + (1.0 - sea_level) * h / Z_mo


def _check_Fg(F_g: float) -> float:
    if not (math.isfinite(F_g) and 0.0 < F_g <= 1.0):
        raise ValueError(f"`F_g` = {F_g!r} is out of range: it must be in (0, 1]")
    return float(F_g)


def design_gust_velocity(H: float | np.ndarray, altitude: float, F_g: float, at_VD: bool = False) -> np.ndarray | float:
    """CS-25.341(a)(4): ``U_ds = U_ref F_g (H / 350 ft)^(1/6)`` [m/s EAS].

    Parameters
    ----------
    H : float or array_like
        Gust gradient distance(s) [m], in :data:`H_RANGE`.
    altitude : float
        [m].
    F_g : float
        Flight profile alleviation factor, in (0, 1].
    at_VD : bool
        Half ``U_ref`` (at the design dive speed).

    Examples
    --------
    >>> round(float(design_gust_velocity(106.68, 0.0, 1.0)), 4)   # = U_ref at 350 ft
    17.0688
    """
    H = np.asarray(H, dtype=float)
    low, high = H_RANGE
    if not np.all(np.isfinite(H) & (H >= low * (1 - 1e-12)) & (H <= high * (1 + 1e-12))):
        raise ValueError(f"`H` = {H.tolist()!r} is out of range: every gust gradient distance must be in "
                         f"[{low:g}, {high:g}] m (30 to 350 ft, CS-25.341(a)(3))")
    value = reference_gust_velocity(altitude, at_VD) * _check_Fg(F_g) * (H / high) ** (1.0 / 6.0)
    return float(value) if value.ndim == 0 else value


def discrete_gust_profile(s: np.ndarray, H: float, U_ds: float) -> np.ndarray:
    """CS-25.341(a)(2): ``(U_ds / 2)(1 - cos(pi s / H))`` for ``0 <= s <= 2H``, zero elsewhere."""
    s = np.asarray(s, dtype=float)
    inside = (s >= 0.0) & (s <= 2.0 * H)
    return np.where(inside, 0.5 * U_ds * (1.0 - np.cos(np.pi * s / H)), 0.0)


def turbulence_intensity(altitude: float, F_g: float, at_VD: bool = False) -> float:
    """CS-25.341(b)(3): ``U_sigma = U_sigma_ref F_g`` [m/s TAS]; half at ``V_D``.

    Examples
    --------
    >>> round(turbulence_intensity(0.0, 1.0), 2), round(turbulence_intensity(9000.0, 1.0), 2)
    (27.43, 24.08)
    """
    h = _check_altitude(altitude)
    value = _interpolate(_U_SIGMA_REF, h) * _check_Fg(F_g)  # np.interp holds the last value above 24 000 ft
    return 0.5 * value if at_VD else value
