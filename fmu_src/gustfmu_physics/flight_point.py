r"""The flight point of a loads analysis: the section at a true airspeed and an altitude, CS-25.341's gusts there.

The section's ``rho`` is the ISA density of the pressure altitude (:func:`~gustfmu_physics.regulations.isa_density`)
unless it is set; the discrete gust's reference velocities, equivalent airspeeds, are converted to true
ones with that density, so that the gust and the aerodynamics agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .discrete_gust import OneMinusCosineGust
from .parameters import ModelOptions, SectionParameters
from .regulations import design_gust_velocity, flight_profile_alleviation_factor, isa_density, turbulence_intensity

__all__ = ["FlightPoint", "flight_point"]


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
) -> FlightPoint:
    """The flight point of ``settings`` (``--set`` values) at ``altitude``.

    ``F_g`` is given, or computed from ``Z_mo``, ``R1``, ``R2`` (CS-25.341(a)(6)); with
    neither it is 1. ``rho`` follows ``altitude`` unless ``settings`` has it.

    Raises
    ------
    ValueError
        For an altitude outside 0..18288 m, ``F_g`` outside (0, 1], both ``F_g`` and
        ``Z_mo/R1/R2``, or an incomplete ``Z_mo/R1/R2``.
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
    return FlightPoint(SectionParameters().replace(**section), options or ModelOptions(), float(altitude), F_g, at_VD)
