r"""The flight point of a loads analysis: the section at a true airspeed and an altitude, CS-25.341's gusts there.

The section's ``rho`` is the ISA density of the pressure altitude (:func:`~gustfmu_physics.regulations.isa_density`)
unless it is set; the discrete gust's reference velocities, equivalent airspeeds, are converted to true
ones with that density, so that the gust and the aerodynamics agree.

The airspeed is given as one of three (:func:`flight_point`): the true airspeed ``U`` (TAS), the
equivalent airspeed ``EAS = U sqrt(rho / rho_0)`` (with the section's ``rho``, as the gusts'), or the
Mach number ``M = U / a`` (``a`` the ISA speed of sound of the altitude); a flight point reports all
three (:attr:`FlightPoint.EAS`, :attr:`FlightPoint.Mach`). The aerodynamics is incompressible
(Theodorsen): ``M`` is a way to name the airspeed, not a compressibility correction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .discrete_gust import OneMinusCosineGust
from .parameters import ModelOptions, SectionParameters
from .regulations import (
    design_gust_velocity,
    flight_profile_alleviation_factor,
    isa_density,
    isa_speed_of_sound,
    turbulence_intensity,
)

__all__ = ["FLIGHT_POINT_UNITS", "FlightPoint", "flight_point"]

#: The units of :meth:`FlightPoint.to_json`'s values.
FLIGHT_POINT_UNITS: dict[str, str] = {"altitude": "m", "rho": "kg/m^3", "F_g": "1", "at_VD": "1", "U": "m/s TAS",
                                      "EAS": "m/s EAS", "Mach": "1", "U_sigma": "m/s TAS"}


@dataclass(frozen=True)
class FlightPoint:
    """Where the loads are computed.

    Attributes
    ----------
    params : SectionParameters
        ``U`` the true airspeed; ``rho`` the ISA density of ``altitude`` unless it was set.
    options : ModelOptions
    altitude : float
        [m].
    F_g : float
        Flight profile alleviation factor.
    at_VD : bool
        The design dive speed (half the reference gust velocities).
    """

    params: SectionParameters
    options: ModelOptions
    altitude: float
    F_g: float
    at_VD: bool

    @property
    def EAS(self) -> float:
        """The equivalent airspeed ``U sqrt(rho / rho_0)`` [m/s], with the section's ``rho`` (module notes)."""
        return self.params.U * math.sqrt(self.params.rho / isa_density(0.0))

    @property
    def Mach(self) -> float:
        """The Mach number ``U / a`` (``a`` the ISA speed of sound of the altitude)."""
        return self.params.U / isa_speed_of_sound(self.altitude)

    @property
    def U_sigma(self) -> float:
        """CS-25.341(b): the design RMS gust velocity [m/s TAS]."""
        return turbulence_intensity(self.altitude, self.F_g, self.at_VD)

    def U_ds(self, H: np.ndarray | float) -> np.ndarray | float:
        """CS-25.341(a)(4): the design gust velocity at ``H`` [m/s TAS].

        EAS to TAS with the section's density, ``sqrt(rho_0 / rho)``: the ISA density of
        the altitude, or the one the user set (the gust and the aerodynamics agree).
        """
        tas_per_eas = math.sqrt(isa_density(0.0) / self.params.rho)
        return tas_per_eas * design_gust_velocity(H, self.altitude, self.F_g, self.at_VD)

    def to_json(self) -> dict[str, float | bool]:
        """The point's altitude, density, ``F_g``, the airspeed three ways and ``U_sigma`` (:data:`FLIGHT_POINT_UNITS`)."""
        return {"altitude": self.altitude, "rho": self.params.rho, "F_g": self.F_g, "at_VD": self.at_VD,
                "U": self.params.U, "EAS": self.EAS, "Mach": self.Mach, "U_sigma": self.U_sigma}

    def discrete_gust(self, H: float, sign: float = 1.0) -> OneMinusCosineGust:
        """CS-25.341(a)(2) in time [s]: the 1-cos gust of ``H``, ``2 H / U`` long, of peak ``sign U_ds(H)``."""
        return OneMinusCosineGust(2.0 * H / self.params.U, sign * 0.5 * float(self.U_ds(H)))


def flight_point(
    settings: dict[str, float],
    altitude: float = 0.0,
    F_g: float | None = None,
    Z_mo: float | None = None,
    R1: float | None = None,
    R2: float | None = None,
    at_VD: bool = False,
    options: ModelOptions | None = None,
    EAS: float | None = None,
    Mach: float | None = None,
) -> FlightPoint:
    """The flight point of ``settings`` (``--set`` values) at ``altitude``.

    ``F_g`` is given, or computed from ``Z_mo``, ``R1``, ``R2`` (CS-25.341(a)(6)); with
    neither it is 1. ``rho`` follows ``altitude`` unless ``settings`` has it. The airspeed is
    ``settings``' ``U`` (TAS), or ``EAS``, or ``Mach`` (module notes); at most one of them.

    Raises
    ------
    ValueError
        For an altitude outside 0..18288 m, ``F_g`` outside (0, 1], both ``F_g`` and
        ``Z_mo/R1/R2``, an incomplete ``Z_mo/R1/R2``, two airspeeds, ``EAS`` not > 0 or
        ``Mach`` outside (0, 1).

    Examples
    --------
    >>> p = flight_point({}, altitude=9000.0, Mach=0.5)
    >>> round(p.params.U, 2), round(p.Mach, 12), round(p.EAS, 2)
    (151.9, 0.5, 93.72)
    """
    profile = (Z_mo, R1, R2)
    if F_g is not None and any(v is not None for v in profile):
        raise ValueError("give `F_g` or `Z_mo`, `R1`, `R2`, not both")
    if any(v is not None for v in profile):
        if any(v is None for v in profile):
            raise ValueError("`Z_mo`, `R1` and `R2` go together (CS-25.341(a)(6))")
        F_g = flight_profile_alleviation_factor(altitude, Z_mo, R1, R2)
    F_g = 1.0 if F_g is None else float(F_g)
    if not (math.isfinite(F_g) and 0.0 < F_g <= 1.0):
        raise ValueError(f"`F_g` = {F_g!r} is out of range: it must be in (0, 1]")
    section = {k: v for k, v in settings.items() if k in SectionParameters.__dataclass_fields__}
    section.setdefault("rho", isa_density(altitude))  # also checks the altitude
    given = [name for name, value in (("U", settings.get("U")), ("EAS", EAS), ("Mach", Mach)) if value is not None]
    if len(given) > 1:
        raise ValueError(f"give one airspeed, not {' and '.join(given)}: U (TAS), EAS or Mach")
    if EAS is not None:
        if not (math.isfinite(EAS) and EAS > 0):
            raise ValueError(f"`EAS` = {EAS!r} m/s is out of range: it must be finite and > 0")
        section["U"] = EAS * math.sqrt(isa_density(0.0) / section["rho"])
    if Mach is not None:
        if not (math.isfinite(Mach) and 0 < Mach < 1):
            raise ValueError(f"`Mach` = {Mach!r} is out of range: it must be in (0, 1) (the aerodynamics is "
                             "incompressible)")
        section["U"] = Mach * isa_speed_of_sound(altitude)
    return FlightPoint(SectionParameters().replace(**section), options or ModelOptions(), float(altitude), F_g, at_VD)
