"""Drive an FMI 2.0 or 3.0 co-simulation FMU with named inputs and outputs (the GustSection FMUs) with fmpy.

:class:`FmuSession` holds one FMU instance (fmpy's ``FMU2Slave``) and runs any number
of simulations on it, resetting it between runs: parameters are set before
initialisation, the inputs (by name; those left out stay at their start values) are
held over each communication step, every status and log message is checked. :func:`simulate_fmu_checked` is fmpy's ``simulate_fmu``
with the checks a plain call lacks: a result that ends before its stop time (the FMU
discarded a step) raises :class:`FmuSimulationError` with the FMU's messages.

**Interrupts.** Every call into the FMU runs with SIGINT and SIGTERM deferred
(:mod:`gustfmu.interrupts`): a pythonfmu FMU runs its slave in this process's interpreter,
and a ``KeyboardInterrupt`` raised inside its ``do_step`` is ``fmi2Fatal``. The loops of
:meth:`FmuSession.simulate` and :func:`gustfmu.cosim.cosimulate` take a noted signal between
two steps (``KeyboardInterrupt`` for SIGINT), from the host's own code; the instance is
then whole, and :meth:`FmuSession.close` frees it.
"""

from __future__ import annotations

import ctypes
import math
import os
import shutil
import tempfile
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Iterable
from typing import Any

import numpy as np
from fmpy import calloc, free, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2Boolean,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Real,
    fmi2True,
    fmi2ValueReference,
    fmi2Warning,
)
from fmpy.fmi3 import FMU3Slave

from gustfmu_physics.parameters import ANALYSIS_LIMITS

from . import interrupts
from .fmu_file import FmuFileError, extract_fmu, read_fmu_description
from .interrupts import deferring, deliver_pending, signals_deferred

__all__ = [
    "MAX_COMMUNICATION_STEPS", "check_run_length", "LogMessage", "FmuSimulationError", "SelfCheckError", "FmuWarning",
    "FmuResult", "FmuSession", "variable_units", "simulate_fmu_checked",
]

#: The longest FMU run any analysis starts (``ANALYSIS_LIMITS["communication_steps"]``: about a
#: minute of pythonfmu steps, and some 200 MB of recorded outputs). Longer work is refused before
#: anything is allocated.
MAX_COMMUNICATION_STEPS = int(ANALYSIS_LIMITS["communication_steps"][1])


def check_run_length(duration: float, step: float, arguments: str) -> int:
    """The number of steps of a run of ``duration`` at ``step``; one-line ValueError beyond the limit.

    ``arguments`` names what sets the length (for example ``"--n"`` or ``"`U` (the MFT shift
    follows L / U)"``).
    """
    count = duration / step
    if not (math.isfinite(count) and count <= MAX_COMMUNICATION_STEPS):
        raise ValueError(f"the run would take {count:.3g} communication steps of {step:g} (duration {duration:.4g}); "
                         f"at most {MAX_COMMUNICATION_STEPS} are allowed: change {arguments}")
    return int(math.ceil(count))

_STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]


@dataclass(frozen=True)
class LogMessage:
    """One message the FMU logged."""

    status: str
    category: str
    message: str

    def __str__(self) -> str:
        return f"[{self.status}] {self.message}"


class FmuWarning(UserWarning):
    """A warning the FMU logged at initialisation (for example an airspeed above the flutter
    speed): raised as a Python warning, so that it reaches users who do not read the log."""


class SelfCheckError(RuntimeError):
    """An identity an analysis rests on does not hold through the FMU (its peak is not the designed
    ``K``, its response not the convolution's): the analysis stops; the command line exits 1."""


class FmuSimulationError(RuntimeError):
    """The FMU refused a call or stopped early; ``messages`` holds what it logged."""

    def __init__(self, what: str, messages: list[LogMessage]) -> None:
        errors = [m.message for m in messages if m.status in ("error", "fatal", "discard")]
        super().__init__(what + (": " + "; ".join(errors) if errors else ""))
        self.messages = messages


@dataclass(frozen=True)
class FmuResult:
    """Outputs at the communication points ``time`` (``time[0]`` = start)."""

    time: np.ndarray
    outputs: dict[str, np.ndarray]
    messages: list[LogMessage] = field(default_factory=list)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.outputs[name]


def _record(sink: list[LogMessage], status: int, category: bytes | None, message: bytes | None) -> None:
    label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
    sink.append(LogMessage(label, (category or b"").decode(errors="replace"), (message or b"").decode(errors="replace")))


def _make_logger(sink: list[LogMessage]):
    """A logger callback that records into ``sink``: FMI 2.0's arguments (environment, instance name,
    status, category, message) or FMI 3.0's (no instance name), as fmpy calls it for either."""
    def log(_env: Any, *args: Any) -> None:
        _record(sink, *args[-3:])

    return log


def variable_units(fmu: str | Path, causality: str = "output") -> dict[str, str]:
    """The FMU's variables of ``causality`` (``output``, ``input``, ...) in the model description's
    order, each with its unit (``""`` where it declares none)."""
    variables = read_fmu_description(fmu).modelVariables
    return {v.name: v.unit or (v.declaredType.unit if v.declaredType else None) or "" for v in variables
            if v.causality == causality}


class FmuSession:
    """One instance of an FMU with named Real inputs, driven step by step.

    Parameters
    ----------
    fmu : path
        The FMU file.
    outputs : sequence of str
        Outputs to record (default ``h, alpha, beta``).

    Attributes
    ----------
    input_names : tuple of str
        The FMU's Real inputs, in the model description's order.
    input_starts : dict
        Their start values.

    Examples
    --------
    A step gust of 1 m/s for one second at 20 m/s, the control surface held::

        with FmuSession(ensure_fmu()) as fmu:
            result = fmu.simulate({"w_G": np.ones(1000)}, 1e-3, {"U": 20.0})
        result["h"][-1]
    """

    def __init__(self, fmu: str | Path, outputs: tuple[str, ...] = ("h", "alpha", "beta")) -> None:
        self.path = Path(fmu)
        self.model_description = read_fmu_description(self.path)
        self.variables = {v.name: v for v in self.model_description.modelVariables}
        unknown = [name for name in outputs if name not in self.variables]
        if unknown:
            raise ValueError(f"unknown output(s) {unknown}; the FMU has {list(self.variables)}")
        self.output_names = tuple(outputs)
        inputs = [v for v in self.model_description.modelVariables if v.causality == "input" and v.type in ("Real", "Float64")]
        self.input_names = tuple(v.name for v in inputs)
        self.input_starts = {v.name: float(v.start or 0.0) for v in inputs}
        self._tmp = tempfile.mkdtemp(prefix="gustfmu_")  # plain ASCII path (non-ASCII crashes instantiate)
        self._fmu: FMU2Slave | FMU3Slave | None = None  # set once instantiated
        try:  # a bad FMU (not a zip, no binary, a failed instantiation) or an interrupt leaves no unzipped folder
            self._unzipdir = str(extract_fmu(self.path, self._tmp, self.model_description))
            self.messages: list[LogMessage] = []
            cs = self.model_description.coSimulation
            self.fmi_version = int(self.model_description.fmiVersion[0])
            cwd = os.getcwd()  # fmpy loads the binary from its folder and does not come back when that fails
            try:  # fmpy raises a bare Exception for a binary it cannot load or an instantiation that fails
                with signals_deferred():  # pythonfmu's instantiation imports the slave in this interpreter
                    if self.fmi_version == 2:
                        self._callbacks = fmi2CallbackFunctions()
                        self._callbacks.logger = fmi2CallbackLoggerTYPE(_make_logger(self.messages))
                        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
                        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
                        instance = FMU2Slave(guid=self.model_description.guid, unzipDirectory=self._unzipdir,
                                             modelIdentifier=cs.modelIdentifier, instanceName="gustfmu")
                        instance.instantiate(callbacks=self._callbacks, loggingOn=True)
                        self._get_real, self._set_real = instance.getReal, instance.setReal
                    else:
                        instance = FMU3Slave(guid=self.model_description.guid, unzipDirectory=self._unzipdir,
                                             modelIdentifier=cs.modelIdentifier, instanceName="gustfmu")
                        instance.instantiate(loggingOn=True, logMessage=lambda _env, status, category, message:
                                             _record(self.messages, status, category, message))
                        self._get_real, self._set_real = instance.getFloat64, instance.setFloat64
                    self._fmu = instance
            except Exception as exc:
                reasons = [(str(exc).splitlines() or [type(exc).__name__])[0]]
                reasons += [m.message for m in self.messages if m.status in ("error", "fatal")]
                raise FmuFileError(f"{self.path}: the FMU cannot be loaded or instantiated ({'; '.join(reasons)})") from None
            finally:  # else the process would work in the unzipped folder, which close() removes
                os.chdir(cwd)
        except BaseException:  # a signal noted while instantiating arrives here, with the instance made
            self.close()
            raise
        self._fresh = True
        self._vr_outputs = [self.variables[n].valueReference for n in self.output_names]

    # ----------------------------------------------------------------- plumbing
    @property
    def fmu(self) -> FMU2Slave | FMU3Slave:
        """The underlying fmpy instance (for low-level calls; hold signals back around them with
        :class:`gustfmu.interrupts.signals_deferred`)."""
        return self._fmu

    @deferring
    def get_real(self, names: Iterable[str]) -> list[float]:
        """Current values of Real (Float64) variables by name."""
        return self._get_real([self.variables[n].valueReference for n in names])

    # FMU state, the same calls for FMI 2.0 and 3.0
    @deferring
    def get_state(self) -> Any:
        """Save the FMU state (free it with :meth:`free_state`)."""
        return self._fmu.getFMUstate() if self.fmi_version == 2 else self._fmu.getFMUState()

    @deferring
    def set_state(self, state: Any) -> None:
        """Restore a saved FMU state."""
        self._fmu.setFMUstate(state) if self.fmi_version == 2 else self._fmu.setFMUState(state)

    @deferring
    def free_state(self, state: Any) -> None:
        """Free a saved FMU state."""
        self._fmu.freeFMUstate(state) if self.fmi_version == 2 else self._fmu.freeFMUState(state)

    @deferring
    def serialize_state(self, state: Any) -> bytes:
        """A saved FMU state as bytes."""
        return bytes(self._fmu.serializeFMUstate(state) if self.fmi_version == 2 else self._fmu.serializeFMUState(state))

    @deferring
    def deserialize_state(self, blob: bytes) -> Any:
        """A saved FMU state from :meth:`serialize_state`'s bytes (free it with :meth:`free_state`)."""
        return self._fmu.deSerializeFMUstate(blob) if self.fmi_version == 2 else self._fmu.deserializeFMUState(blob)

    def _parameter(self, name: str, value: Any) -> Any:
        """The variable that ``name`` sets, or None for a constant that already has ``value``; a
        name that is not a parameter, or another value of a constant, is a one-line ValueError."""
        var = self.variables.get(name)
        if var is not None and var.variability == "constant":
            frozen = (var.start == "true") if var.type == "Boolean" else float(var.start)
            same = frozen == bool(value) if var.type == "Boolean" else math.isclose(frozen, float(value), rel_tol=1e-12)
            if not same:
                raise ValueError(
                    f"parameter {name!r} is frozen at {frozen!r} in {self.path.name} (requested {value!r}); "
                    f"export a native FMU with --set {name}={value}"
                )
            return None
        if var is None or var.causality != "parameter":
            valid = [v.name for v in self.model_description.modelVariables if v.causality == "parameter"]
            raise ValueError(f"unknown parameter {name!r}; valid names: {', '.join(valid)}")
        return var

    def check_start_values(self, start_values: dict[str, Any]) -> None:
        """Refuse, before any run, what :meth:`simulate` would: a name that is not a parameter, a
        change of a constant; and a value outside the variable's ``min``/``max`` (one ValueError)."""
        for name, value in start_values.items():
            var = self._parameter(name, value)
            if var is not None and var.type != "Boolean":
                low = float(var.min) if var.min is not None else -math.inf
                high = float(var.max) if var.max is not None else math.inf
                if not low <= float(value) <= high:
                    raise ValueError(f"`{name}` = {value!r} is out of range: {self.path.name} allows "
                                     f"[{low:.6g}, {high:.6g}]")

    def _apply(self, start_values: dict[str, Any]) -> None:
        """Set parameters (a constant is not set; the FMU itself checks the ranges at initialisation)."""
        for name, value in start_values.items():
            var = self._parameter(name, value)
            if var is None:
                continue
            if var.type == "Boolean":
                self._fmu.setBoolean([var.valueReference], [bool(value)])
            else:
                self._set_real([var.valueReference], [float(value)])

    @deferring
    def initialize(self, start_values: dict[str, Any] | None = None) -> None:
        """Reset (if used before), set parameters, initialise; raises FmuSimulationError on errors."""
        if not self._fresh:
            self._fmu.reset()
        self._fresh = False
        self.messages.clear()
        self._apply(start_values or {})
        if self.fmi_version == 2:
            self._fmu.setupExperiment(startTime=0.0)
            self._fmu.enterInitializationMode()
        else:
            self._fmu.enterInitializationMode(startTime=0.0)
        self._fmu.exitInitializationMode()
        errors = [m for m in self.messages if m.status in ("error", "fatal")]
        if errors:
            raise FmuSimulationError("initialisation failed", list(self.messages))
        for m in self.messages:
            if m.status == "warning":
                warnings.warn(f"{self.path.name}: {m.message}", FmuWarning, stacklevel=2)

    @deferring
    def outputs(self) -> list[float]:
        """Current values of the recorded outputs."""
        return self._get_real(self._vr_outputs)

    def _input_references(self, names: Iterable[str]) -> list[int]:
        unknown = [n for n in names if n not in self.input_names]
        if unknown:
            raise ValueError(f"unknown input(s) {unknown}; the FMU's inputs are {', '.join(self.input_names)}")
        return [self.variables[n].valueReference for n in names]

    @deferring
    def set_inputs(self, values: Mapping[str, float]) -> None:
        """Set inputs by name (outputs with direct feedthrough show them at once)."""
        self._set_real(self._input_references(values), [float(v) for v in values.values()])

    @deferring
    def step(self, time: float, dt: float, inputs: Mapping[str, float] | None = None) -> None:
        """One communication step from ``time`` with ``inputs`` set first and held; raises FmuSimulationError."""
        if inputs:
            self.set_inputs(inputs)
        try:
            self._fmu.doStep(time, dt)
        except FMICallException as exc:
            raise self._refused(time, exc) from None

    def _refused(self, time: float, error: FMICallException) -> FmuSimulationError:
        """The error for a communication step from ``time`` that the FMU refused, with its messages."""
        return FmuSimulationError(f"step at t = {time:.9g} s refused ({error})", list(self.messages))

    @deferring
    def simulate(
        self, inputs: Mapping[str, np.ndarray], dt: float | np.ndarray, start_values: dict[str, Any] | None = None
    ) -> FmuResult:
        """Run from rest with ``inputs[name][k]`` held over step ``k``.

        Parameters
        ----------
        inputs : mapping of str to array_like, each of shape (N,)
            Held history of each input named; an input left out stays at its start value.
        dt : float or array_like of shape (N,)
            Communication step(s) [s].
        start_values : dict, optional
            Parameters to set before initialisation.

        Returns
        -------
        FmuResult
            N + 1 communication points from t = 0.
        """
        run = self._prepare(inputs, dt, 0.0)
        self.initialize(start_values)
        result = self._run(*run)
        self._fmu.terminate()
        return result

    def advance(self, inputs: Mapping[str, np.ndarray], dt: float | np.ndarray, start_time: float = 0.0) -> FmuResult:
        """Continue from the current state (after :meth:`initialize`, or :meth:`set_state`), as :meth:`simulate`.

        Returns
        -------
        FmuResult
            N + 1 communication points from ``start_time``, the first the current one.
        """
        return self._run(*self._prepare(inputs, dt, start_time))

    def _prepare(self, inputs: Mapping[str, np.ndarray], dt: float | np.ndarray,
                 start_time: float) -> tuple[list[int], np.ndarray, np.ndarray, np.ndarray]:
        """The checked ``(input references, held rows, times, steps)`` of a run."""
        if not inputs:
            raise ValueError(f"`inputs` is empty: give the history of at least one of {', '.join(self.input_names)}")
        refs = self._input_references(inputs)
        histories = {name: np.asarray(v, dtype=float) for name, v in inputs.items()}
        shapes = {name: h.shape for name, h in histories.items()}
        if any(len(shape) != 1 for shape in shapes.values()) or len(set(shapes.values())) != 1:
            raise ValueError(f"every input history must be 1-D and of the same length; got shapes {shapes}")
        u = np.column_stack(list(histories.values()))
        count = u.shape[0]
        if np.ndim(dt) == 0:
            steps = np.full(count, float(dt))
            time = np.arange(count + 1) * float(dt)
        else:
            steps = np.asarray(dt, dtype=float)
            if steps.shape != (count,):
                raise ValueError(f"`dt` has shape {steps.shape}; it must be a number or have the inputs' shape, ({count},)")
            time = np.concatenate([[0.0], np.cumsum(steps)])
        if not np.all(np.isfinite(steps) & (steps > 0)):
            raise ValueError("every communication step `dt` must be finite and > 0")
        return refs, u, start_time + time, steps

    def _run(self, refs: list[int], u: np.ndarray, time: np.ndarray, steps: np.ndarray) -> FmuResult:
        """Step from the current state and record the outputs at every communication point."""
        out = np.empty((u.shape[0] + 1, len(self._vr_outputs)))
        out[0] = self.outputs()
        (self._run_fmi2 if self.fmi_version == 2 else self._run_fmi3)(refs, u, time, steps, out)
        return FmuResult(time, dict(zip(self.output_names, out.T)), list(self.messages))

    def _run_fmi2(self, refs: list[int], u: np.ndarray, time: np.ndarray, steps: np.ndarray, out: np.ndarray) -> None:
        """:meth:`simulate`'s loop for FMI 2.0: ``u[k]`` held over step ``k``, outputs into ``out[k + 1]``.

        It calls the binary's functions with ctypes objects made once (and the step's
        time as a ``c_double``), without the argument conversions of fmpy's prototypes,
        and checks every status as fmpy does (an error raises ``FMICallException``; a
        refused step :class:`FmuSimulationError`). ``fmi2SetReal`` reads each input row where
        it lies in a copy of ``u``, and ``fmi2GetReal`` writes each output row into ``out``
        itself (``ctypes.byref`` with the row's offset), so no row is copied in Python. An input
        row equal to the one before is not set again (FMI holds an input until it is set): the
        FMU sees the same values at every step as with a set each step. Measured per step
        against fmpy's own ``setReal``/``doStep``/``getReal``, which build their arrays at every
        call: 14.2 against 8.5 us (pythonfmu), 2.8 against 1.6 us against the prototypes (native).
        The rows in place, against a copy of each row, took :meth:`advance` on the native FMU from
        2.8 to 2.4 us a step for an input that changes every step, and from 3.1 to 1.8 us for a held
        one (same sitting).
        """
        library = ctypes.CDLL(self._fmu.dll._name, handle=self._fmu.dll._handle)  # the loaded library, bare functions
        c_set, c_step, c_get = library.fmi2SetReal, library.fmi2DoStep, library.fmi2GetReal
        for function in (c_set, c_step, c_get):
            function.restype = ctypes.c_int  # fmi2Status
        component = ctypes.c_void_p(self._fmu.component)
        n_in, n_out = ctypes.c_size_t(len(refs)), ctypes.c_size_t(len(self._vr_outputs))
        in_refs = (fmi2ValueReference * len(refs))(*refs)
        out_refs = (fmi2ValueReference * len(self._vr_outputs))(*self._vr_outputs)
        rows = np.array(u, dtype=np.float64, order="C")  # a copy the FMU reads, row by row
        inputs = (fmi2Real * rows.size).from_buffer(rows)
        outputs = (fmi2Real * out.size).from_buffer(out)  # out is C-contiguous float64 (_run)
        in_row, out_row = 8 * len(refs), 8 * len(self._vr_outputs)  # bytes a row
        byref = ctypes.byref
        no_rollback = fmi2Boolean(fmi2True)
        times, sizes = time.tolist(), steps.tolist()
        fixed = fmi2Real(sizes[0]) if len(set(sizes)) == 1 else None  # the usual constant step, made once
        changed = [True, *np.any(u[1:] != u[:-1], axis=1).tolist()]  # NaN != NaN: set again
        noted = interrupts.pending  # a signal noted during a step is taken before the next (module notes)
        for k in range(rows.shape[0]):
            if noted:
                deliver_pending()
            if changed[k]:
                status = c_set(component, in_refs, n_in, byref(inputs, in_row * k))
                if status > fmi2Warning:
                    raise FMICallException(function="fmi2SetReal", status=status)
            status = c_step(component, fmi2Real(times[k]), fmi2Real(sizes[k]) if fixed is None else fixed, no_rollback)
            if status > fmi2Warning:
                raise self._refused(times[k], FMICallException(function="fmi2DoStep", status=status))
            status = c_get(component, out_refs, n_out, byref(outputs, out_row * (k + 1)))
            if status > fmi2Warning:
                raise FMICallException(function="fmi2GetReal", status=status)

    def _run_fmi3(self, refs: list[int], u: np.ndarray, time: np.ndarray, steps: np.ndarray, out: np.ndarray) -> None:
        """:meth:`_run_fmi2` through fmpy's FMI 3.0 calls."""
        for k in range(u.shape[0]):
            deliver_pending()
            self._set_real(refs, u[k].tolist())
            try:
                self._fmu.doStep(time[k], steps[k])
            except FMICallException as exc:
                raise self._refused(float(time[k]), exc) from None
            out[k + 1] = self._get_real(self._vr_outputs)

    @deferring
    def close(self) -> None:
        """Free the instance and remove the extracted files."""
        if self._fmu is not None:
            self._fmu.freeInstance()
            self._fmu = None
        shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self) -> FmuSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def simulate_fmu_checked(
    fmu: str | Path,
    time: np.ndarray,
    inputs: Mapping[str, np.ndarray],
    start_values: dict[str, Any] | None = None,
    outputs: tuple[str, ...] = ("h", "alpha", "beta"),
) -> FmuResult:
    """fmpy's ``simulate_fmu`` over the grid ``time`` with the input table ``(time, inputs...)``.

    fmpy holds, over each step, the inputs interpolated at the step's left end, so
    ``inputs[name][k]`` is held from ``time[k]`` to ``time[k + 1]``. ``time`` must be uniform.

    Raises
    ------
    FmuSimulationError
        If the result ends before ``time[-1]`` (fmpy returns such a result silently).
    """
    time = np.asarray(time, dtype=float)
    steps = np.diff(time)
    if time.size < 2 or not np.allclose(steps, steps[0], rtol=1e-9, atol=0):
        raise ValueError("`time` must hold at least two uniformly spaced points")
    table = np.zeros(time.size, dtype=[("time", float)] + [(name, float) for name in inputs])
    table["time"] = time
    for name, values in inputs.items():
        table[name] = values
    messages: list[LogMessage] = []
    with signals_deferred():  # a noted signal stops fmpy's loop after a step; it arrives when fmpy has freed the FMU
        result = simulate_fmu(
            str(fmu),
            start_time=float(time[0]),
            stop_time=float(time[-1]),
            output_interval=float(steps[0]),
            input=table,
            output=list(outputs),
            start_values=dict(start_values or {}),
            debug_logging=True,
            logger=_make_logger(messages),
            step_finished=lambda _time, _recorder: not interrupts.pending,
        )
    end = float(result["time"][-1])
    if end < time[-1] - 0.5 * steps[0]:
        raise FmuSimulationError(f"the FMU stopped at t = {end:.9g} s before the stop time {time[-1]:.9g} s", messages)
    return FmuResult(np.asarray(result["time"]), {n: np.asarray(result[n]) for n in outputs}, messages)
