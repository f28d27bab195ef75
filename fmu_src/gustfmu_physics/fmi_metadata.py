"""Metadata the FMUs share: units, the Boolean options, their mapping to :class:`ModelOptions`.

Both FMUs (the pythonfmu slave and the native export) describe their variables with
the units and descriptions of :data:`~gustfmu_physics.parameters.PARAMETER_INFO`,
:data:`~gustfmu_physics.model.INPUT_INFO`, :data:`~gustfmu_physics.model.OUTPUT_INFO`
and the definitions here, so that they present the same variables.
"""

from __future__ import annotations

from xml.etree.ElementTree import Element, SubElement

from .parameters import ModelOptions, SectionParameters

__all__ = ["UNIT_DEFINITIONS", "OPTION_INFO", "model_options", "fmu_start_values", "unit_definitions_element"]

#: FMI units: name -> exponents of the SI base units (kg, m, s, rad).
UNIT_DEFINITIONS: dict[str, dict[str, int]] = {
    "1": {},
    "m": {"m": 1},
    "rad": {"rad": 1},
    "m/s": {"m": 1, "s": -1},
    "rad/s": {"rad": 1, "s": -1},
    "kg": {"kg": 1},
    "kg/m": {"kg": 1, "m": -1},
    "kg.m": {"kg": 1, "m": 1},
    "kg/m3": {"kg": 1, "m": -3},
    "N/m": {"kg": 1, "s": -2},
    "N.m/m": {"kg": 1, "m": 1, "s": -2},
    "J/m": {"kg": 1, "m": 1, "s": -2},
}

#: The Boolean model options: FMI name -> (default, description).
OPTION_INFO: dict[str, tuple[bool, str]] = {
    "hinge_gust_moment": (True, "include the gust hinge moment M_beta^G of eq (34)"),
    "printed_gust_moment_sign": (
        False,
        "eq (30) as printed, M_alpha^G = +(1/2 + e) b L^G (the paper's numbers need it); "
        "false: -(1/2 + e) b L^G, consistent with eqs (19), (20), (29), (33), (34)",
    ),
}



def model_options(hinge_gust_moment: bool, printed_gust_moment_sign: bool) -> ModelOptions:
    """The physics package's options from the FMUs' Boolean parameters."""
    return ModelOptions(
        hinge_gust_moment=bool(hinge_gust_moment),
        gust_moment_sign="printed" if printed_gust_moment_sign else "consistent",
    )


def fmu_start_values(params: SectionParameters, options: ModelOptions) -> dict[str, float | bool]:
    """The FMUs' parameter values (and Boolean options) of a configuration, by FMI name."""
    values: dict[str, float | bool] = dict(params.as_dict())
    values["hinge_gust_moment"] = options.hinge_gust_moment
    values["printed_gust_moment_sign"] = options.gust_moment_sign == "printed"
    return values


def unit_definitions_element() -> Element:
    """The ``<UnitDefinitions>`` element of :data:`UNIT_DEFINITIONS`."""
    units = Element("UnitDefinitions")
    for name, exponents in UNIT_DEFINITIONS.items():
        unit = SubElement(units, "Unit", {"name": name})
        SubElement(unit, "BaseUnit", {k: str(v) for k, v in exponents.items()})
    return units
