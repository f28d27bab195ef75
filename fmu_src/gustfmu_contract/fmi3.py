"""The FMI 3.0 model description and build description of an :class:`~gustfmu_contract.interface.FmuInterface`.

The same interface as :mod:`.fmi2`, in FMI 3.0's terms: ``Float64`` and ``Boolean``
variables with the same value references, the independent variable ``time`` at the
first value reference past them, ``ModelStructure`` with ``Output`` dependencies given
as value references, and an ``InitialUnknown`` for every output.
"""

from __future__ import annotations

from collections.abc import Sequence
from xml.etree.ElementTree import Element, SubElement

from .fmi2 import append_units_categories_experiment
from .interface import FmuInterface

__all__ = ["TIME", "time_reference", "model_description", "build_description"]

#: The independent variable.
TIME = "time"


def time_reference(interface: FmuInterface) -> int:
    """The value reference of ``time``: the first one past the interface's variables."""
    return len(interface.variables)


def _number(value: float) -> str:
    return repr(float(value))


def model_description(interface: FmuInterface, header: dict[str, str], cosimulation: dict[str, str]) -> Element:
    """The ``fmiModelDescription`` element (FMI 3.0, co-simulation).

    Parameters
    ----------
    interface : FmuInterface
    header : dict
        Attributes of the root the back-end owns: ``instantiationToken``,
        ``generationTool``, optionally ``generationDateAndTime``.
    cosimulation : dict
        Attributes of ``CoSimulation``: ``modelIdentifier`` and the capability flags.
    """
    root = Element("fmiModelDescription", {
        "fmiVersion": "3.0",
        "modelName": interface.model_name,
        "description": interface.description,
        **header,
        "variableNamingConvention": "structured",
    })
    SubElement(root, "CoSimulation", cosimulation)
    append_units_categories_experiment(root, interface, extra_units=("s",))  # "s": the unit of time
    variables = SubElement(root, "ModelVariables")
    t = time_reference(interface)
    SubElement(variables, "Float64", {"name": TIME, "valueReference": str(t), "causality": "independent",
                                      "variability": "continuous", "description": "simulation time", "unit": "s"})
    for vr, v in enumerate(interface.variables):
        attrs = {"name": v.name, "valueReference": str(vr), "description": v.description,
                 "causality": v.causality, "variability": v.variability}
        if v.initial is not None and v.causality != "input":
            attrs["initial"] = v.initial
        if v.type == "Real":
            attrs["unit"] = v.unit or "1"
            if v.min is not None:
                attrs["min"] = _number(v.min)
            if v.max is not None:
                attrs["max"] = _number(v.max)
            if v.start is not None:
                attrs["start"] = _number(v.start)
            SubElement(variables, "Float64", attrs)
        else:
            if v.start is not None:
                attrs["start"] = "true" if v.start else "false"
            SubElement(variables, "Boolean", attrs)
    structure = SubElement(root, "ModelStructure")
    refs = {v.name: str(vr) for vr, v in enumerate(interface.variables)}
    for v in interface.outputs:
        SubElement(structure, "Output", {"valueReference": refs[v.name],
                                         "dependencies": " ".join(refs[u] for u in v.depends_on)})
    for v in interface.outputs:
        SubElement(structure, "InitialUnknown", {"valueReference": refs[v.name]})
    return root


def build_description(model_identifier: str, source_files: Sequence[str], language: str = "C99") -> Element:
    """``sources/buildDescription.xml``: one build configuration of ``source_files``."""
    root = Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = SubElement(root, "BuildConfiguration", {"modelIdentifier": model_identifier})
    files = SubElement(config, "SourceFileSet", {"language": language})
    for name in source_files:
        SubElement(files, "SourceFile", {"name": name})
    return root
