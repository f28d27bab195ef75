"""The FMI 2.0 model description of an :class:`~gustfmu_contract.interface.FmuInterface`.

:func:`model_description` writes the whole ``fmiModelDescription`` element: the header
and the ``ModelExchange`` and ``CoSimulation`` attributes are the back-end's (its GUID,
generation tool, capabilities, source files); everything else comes from the interface:
units, log categories, the default experiment, the variables (a state derivative with
its ``derivative`` attribute), and ``ModelStructure`` with exact dependencies of the
outputs and state derivatives and complete ``InitialUnknowns``.
"""

from __future__ import annotations

from collections.abc import Sequence
from xml.dom import minidom
from xml.etree.ElementTree import Element, SubElement, tostring

from .interface import UNIT_DEFINITIONS, FmuInterface, Variable

__all__ = ["LOG_CATEGORIES", "append_units_categories_experiment", "model_description", "to_bytes"]

#: The log categories every back-end uses.
LOG_CATEGORIES: dict[str, str] = {
    "logStatusWarning": "warnings",
    "logStatusDiscard": "discarded steps",
    "logStatusError": "errors",
    "logStatusFatal": "fatal errors",
    "logAll": "everything",
}


def _number(value: float) -> str:
    return repr(float(value))


def _scalar_variable(parent: Element, vr: int, v: Variable, index: dict[str, str]) -> None:
    attrs = {"name": v.name, "valueReference": str(vr), "description": v.description,
             "causality": v.causality, "variability": v.variability}
    if v.initial is not None:
        attrs["initial"] = v.initial
    sv = SubElement(parent, "ScalarVariable", attrs)
    typed: dict[str, str] = {}
    if v.type == "Real":
        typed["unit"] = v.unit or "1"
        if v.min is not None:
            typed["min"] = _number(v.min)
        if v.max is not None:
            typed["max"] = _number(v.max)
        if v.start is not None:
            typed["start"] = _number(v.start)
        if v.derivative_of is not None:
            typed["derivative"] = index[v.derivative_of]
    elif v.start is not None:
        typed["start"] = "true" if v.start else "false"
    SubElement(sv, v.type, typed)


def append_units_categories_experiment(root: Element, interface: FmuInterface, extra_units: Sequence[str] = ()) -> None:
    """Append ``UnitDefinitions`` (the units in use), ``LogCategories`` and ``DefaultExperiment``
    (the elements FMI 2.0 and 3.0 write alike, in this order)."""
    units = SubElement(root, "UnitDefinitions")
    used = {v.unit for v in interface.variables if v.type == "Real"} | set(extra_units)
    for name, exponents in UNIT_DEFINITIONS.items():
        if name in used:
            SubElement(SubElement(units, "Unit", {"name": name}), "BaseUnit", {k: str(e) for k, e in exponents.items()})
    categories = SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES.items():
        SubElement(categories, "Category", {"name": name, "description": text})
    ex = interface.default_experiment
    SubElement(root, "DefaultExperiment", {"startTime": _number(ex.start_time), "stopTime": _number(ex.stop_time),
                                           "stepSize": _number(ex.step_size)})


def model_description(
    interface: FmuInterface,
    header: dict[str, str],
    cosimulation: dict[str, str] | None,
    source_files: Sequence[str] = (),
    model_exchange: dict[str, str] | None = None,
) -> Element:
    """The ``fmiModelDescription`` element (FMI 2.0: co-simulation, model exchange or both).

    Parameters
    ----------
    interface : FmuInterface
        With state derivatives when ``model_exchange`` is given.
    header : dict
        Attributes of the root the back-end owns: ``guid``, ``generationTool``, and
        optionally ``generationDateAndTime``, ``author``, ``version``.
    cosimulation, model_exchange : dict or None
        Attributes of ``CoSimulation`` and ``ModelExchange`` (``modelIdentifier`` and the
        capability flags); None: not that interface. At least one is needed.
    source_files : sequence of str
        The C files of a source FMU (``SourceFiles`` of each interface).
    """
    if cosimulation is None and model_exchange is None:
        raise ValueError("an FMU needs `cosimulation` or `model_exchange`, or both")
    if model_exchange is not None and not interface.derivatives:
        raise ValueError("model exchange needs an interface with continuous states and their derivatives")
    root = Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": interface.model_name,
        "description": interface.description,
        **header,
        "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0",
    })
    for tag, attributes in (("ModelExchange", model_exchange), ("CoSimulation", cosimulation)):
        if attributes is None:
            continue
        element = SubElement(root, tag, attributes)
        if source_files:
            files = SubElement(element, "SourceFiles")
            for name in source_files:
                SubElement(files, "File", {"name": name})
    append_units_categories_experiment(root, interface)
    # indices are 1-based positions in ModelVariables
    index = {v.name: str(i + 1) for i, v in enumerate(interface.variables)}
    variables = SubElement(root, "ModelVariables")
    for vr, v in enumerate(interface.variables):
        _scalar_variable(variables, vr, v, index)
    structure = SubElement(root, "ModelStructure")

    def unknowns(tag: str, listed: Sequence[Variable], exact: bool = True) -> None:
        if listed:
            element = SubElement(structure, tag)
            for v in listed:
                attrs = {"index": index[v.name]}
                if exact:
                    attrs["dependencies"] = " ".join(index[u] for u in v.depends_on)
                SubElement(element, "Unknown", attrs)

    unknowns("Outputs", interface.outputs)
    unknowns("Derivatives", interface.derivatives)
    unknowns("InitialUnknowns", interface.outputs + interface.derivatives, exact=not interface.parameters)
    return root


def to_bytes(root: Element) -> bytes:
    """The element as an indented UTF-8 document."""
    return minidom.parseString(tostring(root, "UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")
