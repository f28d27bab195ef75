"""Co-simulation of connected FMUs: an fmpy master, and OSP libcosim from an SSP file.

Both masters connect the FMUs **by name** (an input reads the output of that name of
another FMU; :func:`gustfmu_physics.gla.jacobi_loop` is the same rule) and step them
with a fixed communication step in **Jacobi** order:

1. at ``t_k`` every FMU's connected inputs are set from the outputs read at the end of
   the previous step (for ``k = 0``: after initialisation), and its external inputs
   (the gust ``w_G``) from their histories;
2. every FMU steps from ``t_k`` to ``t_{k+1}``; no FMU goes first, so the order of the
   FMUs does not matter;
3. every output is read.

A connected signal therefore reaches its reader one step after it was computed, and
the loop equals :func:`~gustfmu_physics.gla.jacobi_loop` exactly. This is the ordering
of libcosim's ``fixed_step_algorithm`` (outputs transferred after each step), so the
two masters agree to rounding.

:func:`write_ssp` writes the system as an SSP 1.0 archive (``SystemStructure.ssd`` with
the components, their connectors and connections, the fixed step as OSP's annotation,
and the section's parameter values as an ``.ssv`` binding; the FMUs in ``resources/``).
The gust ``w_G`` is left an open input of the section: libcosim connects components
only, and a host feeds ``w_G`` itself.
"""

from __future__ import annotations

import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement

import numpy as np

from gustfmu_contract.fmi2 import to_bytes

from .fmu_file import read_fmu_description
from .fmu_run import FmuSession, FmuSimulationError, check_run_length
from .interrupts import deferring, deliver_pending, signals_deferred
from .output_files import staged_output

__all__ = ["CosimResult", "Component", "connections", "cosimulate", "write_ssp", "cosimulate_libcosim"]


@dataclass(frozen=True)
class Component:
    """One FMU of a system: its instance name, its file and its parameter values."""

    name: str
    fmu: Path
    start_values: Mapping[str, float | bool]


@dataclass(frozen=True)
class CosimResult:
    """Outputs of every component at ``time[k]`` (``k = 0``: after initialisation), by output name."""

    time: np.ndarray
    outputs: dict[str, np.ndarray]


def _ports(fmu: Path) -> tuple[list[tuple[str, str]], list[str], list[str]]:
    md = read_fmu_description(fmu)
    real = ("Real", "Float64")
    inputs = [(v.name, v.unit or "") for v in md.modelVariables if v.causality == "input" and v.type in real]
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type in real]
    parameters = [v.name for v in md.modelVariables if v.causality == "parameter"]
    return inputs, outputs, parameters


def connections(components: Sequence[Component]) -> list[tuple[str, str, str]]:
    """``(from component, signal, to component)`` for every input named like another component's output.

    Raises
    ------
    ValueError
        If two components have an output of the same name.
    """
    produced: dict[str, str] = {}
    ports = {c.name: _ports(c.fmu) for c in components}
    for c in components:
        for name in ports[c.name][1]:
            if name in produced:
                raise ValueError(f"output {name!r} of {c.name!r} and of {produced[name]!r}: connect by name needs one")
            produced[name] = c.name
    return [(produced[name], name, c.name) for c in components for name, _ in ports[c.name][0]
            if name in produced and produced[name] != c.name]


def cosimulate(components: Sequence[Component], external: Mapping[str, np.ndarray], dt: float,
               record: Sequence[str] | None = None) -> CosimResult:
    """Run ``components`` under the fmpy Jacobi master (module notes).

    Parameters
    ----------
    components : sequence of Component
    external : mapping of str to ndarray, each shape (N,)
        Histories of the unconnected inputs, by name, held over each step.
    dt : float
        The communication step [s].
    record : sequence of str, optional
        Outputs to keep (default every output of every component).

    Returns
    -------
    CosimResult
        N + 1 points.
    """
    links = connections(components)
    histories = {k: np.asarray(v, dtype=float) for k, v in external.items()}
    lengths = {v.shape for v in histories.values()}
    if not histories or len(lengths) != 1 or len(next(iter(lengths))) != 1:
        raise ValueError(f"`external` must hold 1-D histories of one length; got {dict((k, v.shape) for k, v in histories.items())}")
    count = next(iter(histories.values())).size
    check_run_length(count * dt, dt, "the co-simulation's length and step")
    sessions: dict[str, FmuSession] = {}
    with signals_deferred():  # a signal is taken between two communication steps (gustfmu.fmu_run's notes)
        try:
            for c in components:
                _, outputs, _ = _ports(c.fmu)
                sessions[c.name] = FmuSession(c.fmu, outputs=tuple(outputs))
            owners = {name: c for c, s in sessions.items() for name in s.output_names}
            record = list(owners) if record is None else list(record)
            unknown = [r for r in record if r not in owners]
            if unknown:
                raise ValueError(f"`record` names {unknown}, which no component outputs")
            for c in components:
                sessions[c.name].initialize(dict(c.start_values))
            read = {c: dict(zip(s.output_names, s.outputs())) for c, s in sessions.items()}
            plan = {c: ([(signal, source) for source, signal, target in links if target == c],
                        [name for name in sessions[c].input_names if name in histories]) for c in sessions}
            out = np.empty((count + 1, len(record)))
            out[0] = [read[owners[r]][r] for r in record]
            for k in range(count):
                deliver_pending()
                for c, session in sessions.items():
                    linked, ext = plan[c]
                    values = {signal: read[source][signal] for signal, source in linked}
                    values.update({name: histories[name][k] for name in ext})
                    if values:
                        session.set_inputs(values)
                for session in sessions.values():
                    session.step(k * dt, dt)
                read = {c: dict(zip(s.output_names, s.outputs())) for c, s in sessions.items()}
                out[k + 1] = [read[owners[r]][r] for r in record]
            for session in sessions.values():
                session.fmu.terminate()
        finally:
            for session in sessions.values():
                session.close()
    return CosimResult(np.arange(count + 1) * dt, dict(zip(record, out.T)))


_SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
_SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
_SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
_OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"


def _parameter_set(component: Component) -> bytes:
    root = Element("ssv:ParameterSet", {"xmlns:ssv": _SSV, "version": "1.0", "name": f"{component.name}_parameters"})
    parameters = SubElement(root, "ssv:Parameters")
    for name, value in component.start_values.items():
        p = SubElement(parameters, "ssv:Parameter", {"name": name})
        if isinstance(value, bool):
            SubElement(p, "ssv:Boolean", {"value": "true" if value else "false"})
        else:
            SubElement(p, "ssv:Real", {"value": repr(float(value))})
    return to_bytes(root)


def write_ssp(path: str | Path, components: Sequence[Component], dt: float, stop_time: float, name: str = "gla") -> Path:
    """Write the system of ``components``, connected by name, as an SSP 1.0 archive (module notes).

    Each component's parameter values that are tunable in its FMU (its ``parameter``
    variables; a native FMU's frozen constants are left out) go into
    ``resources/<name>.ssv``, bound to it.
    """
    root = Element("ssd:SystemStructureDescription", {"xmlns:ssd": _SSD, "xmlns:ssc": _SSC, "xmlns:osp": _OSP,
                                                      "name": name, "version": "1.0"})
    system = SubElement(root, "ssd:System", {"name": name, "description": "gustfmu section and controller, "
                                             "connected by name; w_G is the section's open input"})
    elements = SubElement(system, "ssd:Elements")
    bound: dict[str, Component] = {}
    for c in components:
        inputs, outputs, parameters = _ports(c.fmu)
        element = SubElement(elements, "ssd:Component", {"name": c.name, "source": f"resources/{c.name}.fmu",
                                                         "type": "application/x-fmu-sharedlibrary"})
        connectors = SubElement(element, "ssd:Connectors")
        for port, kind in [(n, "input") for n, _ in inputs] + [(n, "output") for n in outputs]:
            SubElement(SubElement(connectors, "ssd:Connector", {"name": port, "kind": kind}), "ssc:Real")
        tunable = {k: v for k, v in c.start_values.items() if k in parameters}
        if tunable:
            bound[c.name] = Component(c.name, c.fmu, tunable)
            bindings = SubElement(element, "ssd:ParameterBindings")
            SubElement(bindings, "ssd:ParameterBinding", {"source": f"resources/{c.name}.ssv"})
    links = SubElement(system, "ssd:Connections")
    for source, signal, target in connections(components):
        SubElement(links, "ssd:Connection", {"startElement": source, "startConnector": signal,
                                             "endElement": target, "endConnector": signal})
    experiment = SubElement(root, "ssd:DefaultExperiment", {"startTime": "0.0", "stopTime": repr(float(stop_time))})
    annotation = SubElement(SubElement(experiment, "ssd:Annotations"), "ssc:Annotation",
                            {"type": "com.opensimulationplatform"})
    SubElement(SubElement(annotation, "osp:Algorithm"), "osp:FixedStepAlgorithm", {"baseStepSize": repr(float(dt))})
    path = Path(path)
    with staged_output(path) as staged:
        with zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("SystemStructure.ssd", to_bytes(root))
            for c in components:
                z.write(c.fmu, f"resources/{c.name}.fmu")
            for c in bound.values():
                z.writestr(f"resources/{c.name}.ssv", _parameter_set(c))
    return path


@deferring
def cosimulate_libcosim(ssp: str | Path, external: Mapping[str, tuple[str, np.ndarray]], dt: float,
                        record: Mapping[str, Sequence[str]]) -> CosimResult:
    """Run an SSP archive in OSP libcosim (libcosimpy) with the fixed step ``dt``.

    Parameters
    ----------
    ssp : path
        From :func:`write_ssp`.
    external : mapping of str to (str, ndarray)
        Input name -> (component, history of shape (N,)), set through an override
        manipulator before each step (held over it).
    dt : float
    record : mapping of str to sequence of str
        Component -> the outputs to keep.

    Raises
    ------
    FmuSimulationError
        If libcosim cannot load the archive or a step fails.
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    dt_ns = int(round(dt * 1e9))
    if abs(dt_ns - dt * 1e9) > 1e-6 * dt * 1e9:
        raise ValueError(f"`dt` = {dt!r} is not a whole number of nanoseconds (libcosim's time unit)")
    try:
        execution = CosimExecution.from_ssp_file(str(ssp), step_size=dt_ns)
    except AssertionError as exc:
        raise FmuSimulationError(f"libcosim cannot load {ssp}: {exc}", []) from None
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    refs = {c: {v.name.decode(): v.reference for v in execution.slave_variables(index[c])} for c in index}
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator=manipulator)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    count = next(iter(external.values()))[1].size
    columns = [(c, name) for c, names in record.items() for name in names]
    out = np.zeros((count + 1, len(columns)))  # at rest before the first step
    try:
        for k in range(count):
            deliver_pending()  # a signal is taken between two steps
            for name, (component, history) in external.items():
                manipulator.slave_real_values(index[component], [refs[component][name]], [float(history[k])])
            if not execution.step():
                raise FmuSimulationError(f"libcosim: the step at t = {k * dt:.9g} s failed", [])
            row = []
            for c, names in record.items():
                row.extend(observer.last_real_values(index[c], [refs[c][n] for n in names]))
            out[k + 1] = row
    finally:  # libcosim frees its FMUs here, signals still deferred (a traceback would keep them to the end)
        del execution, manipulator, observer
    return CosimResult(np.arange(count + 1) * dt, {name: out[:, i] for i, (_, name) in enumerate(columns)})
