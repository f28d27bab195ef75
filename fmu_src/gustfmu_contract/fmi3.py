"""The FMI 3.0 model description and build description of an :class:`~gustfmu_contract.interface.FmuInterface`.

The same interface as :mod:`.fmi2`, in FMI 3.0's terms: ``Float64`` and ``Boolean``
variables with the same value references, the independent variable ``time`` at the
first value reference past them, ``ModelStructure`` with the dependencies of every
``Output`` and ``ContinuousStateDerivative`` given as value references, and an
``InitialUnknown`` for each of them.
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


def model_description(interface: FmuInterface, header: dict[str, str], cosimulation: dict[str, str] | None,
                      model_exchange: dict[str, str] | None = None) -> Element:
    """The ``fmiModelDescription`` element (FMI 3.0: co-simulation, model exchange or both).

    Parameters
    ----------
    interface : FmuInterface
        With state derivatives when ``model_exchange`` is given.
    header : dict
        Attributes of the root the back-end owns: ``instantiationToken``,
        ``generationTool``, optionally ``generationDateAndTime``.
    cosimulation, model_exchange : dict or None
        Attributes of ``CoSimulation`` and ``ModelExchange`` (``modelIdentifier`` and the
        capability flags); None: not that interface. At least one is needed.
    """
    if cosimulation is None and model_exchange is None:
        raise ValueError("an FMU needs `cosimulation` or `model_exchange`, or both")
    if model_exchange is not None and not interface.derivatives:
        raise ValueError("model exchange needs an interface with continuous states and their derivatives")
    root = Element("fmiModelDescription", {
        "fmiVersion": "3.0",
        "modelName": interface.model_name,
        "description": interface.description,
        **header,
        "variableNamingConvention": "structured",
    })
    for tag, attributes in (("ModelExchange", model_exchange), ("CoSimulation", cosimulation)):
        if attributes is not None:
            SubElement(root, tag, attributes)
    append_units_categories_experiment(root, interface, extra_units=("s",))  # "s": the unit of time
    variables = SubElement(root, "ModelVariables")
    t = time_reference(interface)
    SubElement(variables, "Float64", {"name": TIME, "valueReference": str(t), "causality": "independent",
                                      "variability": "continuous", "description": "simulation time", "unit": "s"})
    refs = {v.name: str(vr) for vr, v in enumerate(interface.variables)}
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
            if v.derivative_of is not None:
                attrs["derivative"] = refs[v.derivative_of]
            SubElement(variables, "Float64", attrs)
        else:
            if v.start is not None:
                attrs["start"] = "true" if v.start else "false"
            SubElement(variables, "Boolean", attrs)
    structure = SubElement(root, "ModelStructure")
    exact_initially = not interface.parameters  # as in FMI 2.0 (:func:`.fmi2.model_description`)
    for tag, listed, exact in (("Output", interface.outputs, True),
                               ("ContinuousStateDerivative", interface.derivatives, True),
                               ("InitialUnknown", interface.outputs + interface.derivatives, exact_initially)):
        for v in listed:
            attrs = {"valueReference": refs[v.name]}
            if exact:
                attrs["dependencies"] = " ".join(refs[u] for u in v.depends_on)
            SubElement(structure, tag, attrs)
    return root


def build_description(model_identifier: str, source_files: Sequence[str], language: str = "C99") -> Element:
    """``sources/buildDescription.xml``: one build configuration of ``source_files``."""
    root = Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = SubElement(root, "BuildConfiguration", {"modelIdentifier": model_identifier})
    files = SubElement(config, "SourceFileSet", {"language": language})
    for name in source_files:
        SubElement(files, "SourceFile", {"name": name})
    return root
