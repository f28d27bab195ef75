"""The FMI 2.0 co-simulation slave ``GustSection``: the typical section in a gust, with a flap command.

``GustSection.py`` (the script pythonfmu builds the FMU from) returns an instance of
:class:`SectionSlave` when it is constructed; this module is imported once per process.
It only maps FMI variables to :mod:`gustfmu_physics`; its variables and its
model description come from the contract :mod:`gustfmu_contract` (both packages are
bundled in the FMU's resources). It is built into ``dist/GustSection.fmu`` by
``build_fmu.py``.

Semantics
---------
* Inputs ``w_G`` and ``beta_c`` are held over each communication step (sample and
  hold); the state is advanced exactly for them, ``x+ = Phi x + Gamma u``
  (:class:`gustfmu_physics.lti.HeldInputStepper`).
* Outputs are ``y = C x + D u`` of the state at the communication point and the inputs
  in force: an output with direct feedthrough shows a newly set input at once, with no
  step in between (FMI's live feedthrough).
* Parameters are ``fixed``: set them before ``fmi2ExitInitializationMode``, where the
  model is built and checked. ``I_alpha``, ``I_beta`` and ``S_beta`` follow ``b`` and
  ``m`` (``b^2 m/3``, ``b^2 m/48``, ``b m/16``) unless the host sets them.

Faults (pythonfmu 0.7.0 can answer a callback only with fmi2OK, fmi2Discard from
``do_step``, or fmi2Fatal for an escaping exception, after which freeing the instance
is a use-after-free; so no exception leaves this module's callbacks):

* parameters out of range at initialisation: an error is logged naming the parameter,
  its value and the allowed range, and every ``fmi2DoStep`` returns fmi2Discard with
  that message;
* a non-finite input: the step returns fmi2Discard, logs the input, its value and the
  time, and keeps the state, so a later step with valid inputs continues from it;
* a step size that is not in ``(0, MAX_STEP_SIZE]`` (1e6 s, :mod:`gustfmu_contract.interface`),
  or whose state transition is not finite (an unstable section over a long step): the
  same, fmi2Discard and the state kept;
* an airspeed at or above the flutter speed: a warning at initialisation.

FMU state: get/set FMU state saves the parameters, the point ``[x; u; y]``, the inputs and the
freeplay regime; serialised, it is JSON, with ``_point`` (``x`` first, in the model's state
order) and ``_regime`` (-1, 0, +1). ``gustfmu.section_state`` relies on these two keys to move
the state into another instance (``gustfmu.lco``: the section at the next airspeed): it puts
``x`` and the regime into that instance's own serialised state and restores it; the outputs
are then computed again from ``x``.

Freeplay: ``beta_freeplay > 0`` makes the hinge spring a dead zone
(:class:`gustfmu_physics.freeplay.FreeplayStepper`, piecewise-linear and integrated
exactly, with each switch located inside the step); every step then takes that path
and the outputs are those of the regime of the current point. ``beta_freeplay = 0``
(the default) is the linear section, computed exactly as without the parameter.
"""

from __future__ import annotations

import json
import math
import traceback
import weakref
from collections.abc import Callable
from typing import Any
from xml.etree.ElementTree import Element

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

from gustfmu_contract import fmi2
from gustfmu_contract.interface import MAX_STEP_SIZE, Variable
from gustfmu_contract.section import OPTION_INFO, model_options, section_interface
from gustfmu_physics.dof import FLAP
from gustfmu_physics.flutter import stability_warning
from gustfmu_physics.freeplay import FreeplayStepper
from gustfmu_physics.lti import HeldInputStepper
from gustfmu_physics.model import ENERGY_NAMES, build_model
from gustfmu_physics.parameters import DERIVED_DEFAULTS, PARAMETER_INFO, SectionParameters

#: The FMU's interface: the contract at the default configuration.
CONTRACT = section_interface(build_model(), freeplay=True)
INPUTS = tuple(v.name for v in CONTRACT.inputs)


def register_variables(
    slave: Fmi2Slave,
    getter: Callable[[Variable], Callable[[], Any] | None],
    setter: Callable[[Variable], Callable[[Any], None] | None],
) -> None:
    """Register the contract's variables on ``slave``, in value-reference order.

    ``getter(variable)`` and ``setter(variable)`` return the callbacks of a variable
    (None: pythonfmu's default, the attribute of the same name, which is set to the
    start value). The benchmark's do-nothing slave registers the same variables
    through this function.
    """
    for v in CONTRACT.variables:
        if v.causality != "output":
            setattr(slave, v.name, v.start)
        kind = Real if v.type == "Real" else Boolean
        slave.register_variable(kind(
            v.name,
            causality=Fmi2Causality[v.causality],
            variability=Fmi2Variability[v.variability],
            initial=None if v.causality == "input" else Fmi2Initial[v.initial],
            description=v.description,
            start=v.start,
            getter=getter(v),
            setter=setter(v),
        ))


class SectionSlave(Fmi2Slave):
    """The typical section with control surface (paper Fig. 2) as an FMI 2.0 slave (module notes)."""

    author = "gustfmu"
    description = CONTRACT.description
    version = "0.2.0"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.modelName = "GustSection"  # the model identifier, whatever the class's name
        self._explicit: set[str] = set()
        self._initialized = False  # after fmi2ExitInitializationMode: the parameters are fixed
        self._terminated = False
        self._fault: str | None = None
        self._stepper: HeldInputStepper | None = None
        self._freeplay: FreeplayStepper | None = None
        self._regime = 0  # of the current point, with freeplay
        self._params: SectionParameters | None = None
        self._ready = False  # built, no fault, parameters unchanged: do_step's fast path
        self._n = 0
        self._m = len(INPUTS)
        self._dt = math.nan
        self._M = np.zeros((0, 0))  # the step matrix's columns of x and of the first input (the gust)
        self._M_inputs: list[np.ndarray] = []  # its column of each further input (the flap command)
        self._u = [float(v.start) for v in CONTRACT.inputs]  # the inputs in force
        self._inputs_finite = True
        # Two buffers [x; u; y] that the step matrix maps into each other; _cur is the
        # one holding the current communication point, whose y saw the inputs _held.
        self._bufs = (np.zeros(self._m), np.zeros(self._m))
        self._heads = self._tails = self._bufs  # views: [x; w_G] (the product's operand) and y
        self._cur = 0
        self._held = list(self._u)
        self._feed: list[tuple[int, list[int], list[float]]] = []  # (input, output rows, their entries of D)
        self._springs: list[tuple[int, float, list[tuple[int, float]]]] = []  # (output, k, [(input, D_d)])
        self._values: list[float] = [0.0] * (len(CONTRACT.outputs) - len(ENERGY_NAMES))  # linear outputs
        self._energies: list[float] | None = None  # of the current point, once read
        self._stale = False  # the outputs need recomputing (a step, or an input set)
        register_variables(self, self._getter, self._setter)
        # the callbacks of the Real variables by value reference: get_real's and set_real's fast path
        self._real_getters = {vr: var.getter for vr, var in self.vars.items() if isinstance(var, Real)}
        self._real_setters = {vr: var.setter for vr, var in self.vars.items()
                              if isinstance(var, Real) and var.setter is not None}

    # ------------------------------------------------------------ variable plumbing
    # The callbacks hold the slave weakly: with strong references the slave and its
    # variables form cycles (about 300 objects an instance), which fmi2FreeInstance
    # cannot free and which wait for the cyclic garbage collector; so a host that
    # instantiates many times grew by megabytes between collections.
    def _getter(self, v: Variable) -> Callable[[], Any]:
        me = weakref.proxy(self)
        if v.causality == "input":
            j = INPUTS.index(v.name)
            return lambda: me._u[j]
        if v.causality == "output":
            i = [o.name for o in CONTRACT.outputs].index(v.name)
            p = len(CONTRACT.outputs) - len(ENERGY_NAMES)
            return (lambda: me._output(i)) if i < p else (lambda: me._energy(i - p))
        name = v.name
        return lambda: getattr(me, name)

    def _setter(self, v: Variable) -> Callable[[Any], None] | None:
        if v.causality == "output":
            return None  # not settable: set_real refuses it
        me = weakref.proxy(self)
        if v.causality == "input":
            j = INPUTS.index(v.name)

            def set_input(value: Any) -> None:
                me._u[j] = float(value)
                me._inputs_finite = all(map(math.isfinite, me._u))
                me._stale = True

            return set_input

        name = v.name

        def set_parameter(value: Any) -> None:
            if me._initialized:
                me.log(f"parameter {name} is fixed: set it before fmi2ExitInitializationMode (or reset the "
                       f"instance); the value {value!r} is ignored", Fmi2Status.error)
                return
            setattr(me, name, value)
            me._explicit.add(name)

        return set_parameter

    # ------------------------------------------------------ host mistakes
    # pythonfmu 0.7.0 answers an escaping exception with fmi2Fatal (and a later free
    # crashes the host), and cannot answer fmi2Error from these calls: a call that FMI
    # forbids is logged as an error naming the value reference, and ignored.
    def _variable(self, call: str, vr: int, kind: type) -> Any:
        var = self.vars.get(vr)
        if var is None or not isinstance(var, kind):
            self.log(f"{call} is not allowed for value reference {vr}: it is not a {kind.__name__} variable of "
                     f"this FMU", Fmi2Status.error)
            return None
        return var

    def _set(self, call: str, kind: type, vrs: list[int], values: list[Any]) -> None:
        try:
            for vr, value in zip(vrs, values):
                var = self._variable(call, vr, kind)
                if var is None:
                    continue
                if var.setter is None:
                    self.log(f"{call} is not allowed for value reference {vr}: {var.name} is an output",
                             Fmi2Status.error)
                    continue
                var.setter(value)
        except Exception:
            self.log(f"internal error in {call}: " + traceback.format_exc(limit=3), Fmi2Status.error)

    def _get(self, call: str, kind: type, vrs: list[int], convert: Callable[[Any], Any], missing: Any) -> list[Any]:
        try:
            out = []
            for vr in vrs:
                var = self._variable(call, vr, kind)
                out.append(missing if var is None else convert(var.getter()))
            return out
        except Exception:
            self.log(f"internal error in {call}: " + traceback.format_exc(limit=3), Fmi2Status.error)
            return [missing] * len(vrs)

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        setters = self._real_setters
        try:
            for vr, value in zip(vrs, values):
                setters[vr](value)
        except Exception:  # a reference that is not a settable Real (or an internal error): named and logged
            self._set("fmi2SetReal", Real, vrs, values)

    def get_real(self, vrs: list[int]) -> list[float]:
        getters = self._real_getters
        try:
            return [float(getters[vr]()) for vr in vrs]
        except Exception:  # as set_real
            return self._get("fmi2GetReal", Real, vrs, float, math.nan)

    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        self._set("fmi2SetBoolean", Boolean, vrs, values)

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        return self._get("fmi2GetBoolean", Boolean, vrs, bool, False)

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        self._set("fmi2SetInteger", Integer, vrs, values)

    def get_integer(self, vrs: list[int]) -> list[int]:
        return self._get("fmi2GetInteger", Integer, vrs, int, 0)

    def set_string(self, vrs: list[int], values: list[str]) -> None:
        self._set("fmi2SetString", String, vrs, values)

    def get_string(self, vrs: list[int]) -> list[str]:
        return self._get("fmi2GetString", String, vrs, str, "")

    def terminate(self) -> None:
        self._terminated = True
        self._ready = False

    def _output(self, i: int) -> float:
        if self._stale:
            self._refresh()
        return self._values[i]

    def _energy(self, i: int) -> float:
        """Strain energy of spring ``i`` at the current point (all three are computed at the first read)."""
        if self._stale:
            self._refresh()
        if self._energies is None:
            self._energies = self._strain_energies()
        return self._energies[i]

    def _strain_energies(self) -> list[float]:
        """``k d^2 / 2`` of each spring's deflection (its output plus its inputs' terms)."""
        if not self._springs:
            return [0.0] * len(ENERGY_NAMES)
        u, values = self._u, self._values
        energies = []
        for output, k, terms in self._springs:
            deflection = values[output] + sum(d * u[j] for j, d in terms) if terms else values[output]
            energies.append(0.5 * k * deflection**2)
        if self._freeplay is not None:
            x, u_point = self._point()
            energies[ENERGY_NAMES.index(FLAP.energy)] = self._freeplay.hinge_energy(x, u_point)
        return energies

    def _refresh(self) -> None:
        """Linear outputs of the current point with the inputs in force.

        ``y`` of the step saw the inputs held over it; an input set since then adds
        ``D (u - u_held)`` to the outputs that depend on it, and to no other (an output
        that does not depend on an input stays finite when that input is NaN).
        """
        n = self._n
        if not n:
            self._stale = False
            return
        if self._freeplay is not None:
            x, u = self._point()
            self._values = self._freeplay.outputs(x, u, self._freeplay.regime(x, u, self._regime)).tolist()
            self._energies = None
            self._stale = False
            return
        values = self._tails[self._cur].tolist()
        u, held = self._u, self._held
        if u != held:
            for j, rows, column in self._feed:
                if u[j] != held[j]:
                    change = u[j] - held[j]
                    for r, d in zip(rows, column):
                        values[r] += d * change
        self._values = values
        self._energies = None
        self._stale = False

    def _point(self) -> tuple[np.ndarray, np.ndarray]:
        """The state of the current point and the inputs in force."""
        return self._bufs[self._cur][: self._n], np.array(self._u)

    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:  # noqa: B006 (pythonfmu's signature)
        """The model description from the contract; pythonfmu's own gives the header only (build time)."""
        own = super().to_xml(model_options)
        registered = [var.name for var in self.vars.values()]
        if registered != [v.name for v in CONTRACT.variables]:
            raise RuntimeError("the registered variables are not the contract's, in its order")
        header = {k: own.get(k) for k in ("guid", "generationTool", "generationDateAndTime", "author", "version")
                  if own.get(k) is not None}
        return fmi2.model_description(CONTRACT, header, dict(own.find("CoSimulation").attrib))

    # ----------------------------------------------------------------- the model
    def _build(self) -> None:
        """Build the model from the current parameter values (raises ValueError)."""
        params = SectionParameters.from_values({n: getattr(self, n) for n in PARAMETER_INFO}, self._explicit)
        for name in DERIVED_DEFAULTS:
            setattr(self, name, getattr(params, name))
        model = build_model(params, model_options(self.hinge_gust_moment, self.printed_gust_moment_sign))
        self._params = params
        self._stepper = HeldInputStepper(model)
        n = self._n = model.n_states
        size = n + self._m + model.n_outputs
        self._bufs = (np.zeros(size), np.zeros(size))  # at rest: x = 0, u = 0, y = 0
        self._heads = tuple(b[: n + 1] for b in self._bufs)
        self._tails = tuple(b[n + self._m :] for b in self._bufs)
        self._cur = 0
        self._held = [0.0] * self._m
        self._feed = [(j, rows.tolist(), model.D[rows, j].tolist())
                      for j in range(self._m) if (rows := np.flatnonzero(model.D[:, j])).size]
        k, C_d, D_d = model.spring_deflections()
        # each spring's deflection: one displacement output plus its inputs' terms
        outputs = list(model.output_names)
        self._springs = [(outputs.index(model.state_names[int(np.flatnonzero(C_d[i])[0])]), float(k[i]),
                          [(int(j), float(D_d[i, j])) for j in np.flatnonzero(D_d[i])]) for i in range(k.size)]
        delta = float(self.beta_freeplay)
        if not (math.isfinite(delta) and delta >= 0.0):
            raise ValueError(f"`beta_freeplay` = {self.beta_freeplay!r} is out of range: it must be finite and >= 0 [rad]")
        self._freeplay = FreeplayStepper(model, delta) if delta > 0.0 else None
        self._regime = 0
        self._stale = True
        self._dt = math.nan
        warning = stability_warning(params)
        if warning:
            self.log(warning, Fmi2Status.warning)

    def exit_initialization_mode(self) -> None:
        self._initialized = True
        try:
            self._fault = None
            self._build()
            self._ready = True
        except ValueError as exc:
            self._fault = f"invalid parameters: {exc}"
            self.log(self._fault, Fmi2Status.error)
        except Exception:  # never let an exception reach the binary (fmi2Fatal, then a use-after-free)
            self._fault = "internal error at initialisation: " + traceback.format_exc(limit=3)
            self.log(self._fault, Fmi2Status.error)

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            if self._freeplay is not None:
                return self._freeplay_step(current_time, step_size)
            if not (self._ready and self._inputs_finite and step_size == self._dt):
                if not self._check_step(current_time, step_size):
                    return False
            u = self._u
            head = self._heads[self._cur]
            head[-1] = u[0]
            self._held = u.copy()
            c = self._cur = 1 - self._cur
            # the product with [x; w_G], then each further input's column where it is not zero:
            # with beta_c = 0 the arithmetic is the gust-only FMU's, to the last bit (the held
            # inputs' rows of the product give 0 for them, then their columns add them)
            out = self._bufs[c]
            np.dot(self._M, head, out=out)
            if any(u[1:]):
                for column, value in zip(self._M_inputs, u[1:]):
                    if value != 0.0:
                        out += column * value
            self._stale = True
            return True
        except Exception:  # never let an exception reach the binary
            self.log("internal error in do_step: " + traceback.format_exc(limit=3), Fmi2Status.error)
            return False

    def _freeplay_step(self, current_time: float, step_size: float) -> bool:
        """One exact step of the piecewise-linear section (module notes)."""
        if not (self._ready and self._inputs_finite and step_size == self._dt):
            if not self._check_step(current_time, step_size):
                return False
        x, u = self._point()
        x_new, self._regime = self._freeplay.step(x, u, step_size, self._regime)
        n, m = self._n, self._m
        out = self._bufs[1 - self._cur]
        out[:n], out[n : n + m] = x_new, u
        out[n + m :] = self._freeplay.outputs(x_new, u, self._regime)
        self._held = list(self._u)
        self._cur = 1 - self._cur
        self._stale = True
        return True

    def _check_step(self, current_time: float, step_size: float) -> bool:
        """do_step's slow path: refuse a step with a message, or fetch a new step matrix."""
        if self._terminated:
            self.log(f"t = {current_time:g} s: fmi2DoStep is not allowed after fmi2Terminate (reset the instance)",
                     Fmi2Status.error)
            return False
        if self._fault is not None:
            self.log(f"t = {current_time:g} s: step refused: {self._fault}", Fmi2Status.error)
            return False
        if self._stepper is None:
            self.log(f"t = {current_time:g} s: step before initialisation", Fmi2Status.error)
            return False
        if not self._inputs_finite:
            bad = next(f"{name} = {float(u):g}" for name, u in zip(INPUTS, self._u) if not math.isfinite(u))
            self.log(f"input {bad} at t = {current_time:.17g} s is not finite: step discarded, state kept",
                     Fmi2Status.discard)
            return False
        if not 0.0 < step_size <= MAX_STEP_SIZE:  # NaN too
            self.log(f"communication step size {step_size:g} at t = {current_time:g} s must be > 0 and at most "
                     f"{MAX_STEP_SIZE:g} s", Fmi2Status.discard)
            return False
        M = self._stepper.step_matrix(step_size)
        if not np.isfinite(M).all():  # an unstable section's exponential overflowing within the bound
            self.log(f"communication step size {step_size:g} at t = {current_time:g} s is too long: its state "
                     "transition is not finite; step discarded, state kept", Fmi2Status.discard)
            return False
        n = self._n
        self._M = np.ascontiguousarray(M[:, : n + 1])
        self._M_inputs = [M[:, j].copy() for j in range(n + 1, n + self._m)]
        self._dt = step_size
        self._ready = True
        return True

    # --------------------------------------------------------------------- state
    _SAVED = (*PARAMETER_INFO, "beta_freeplay", *OPTION_INFO)

    def _get_fmu_state(self) -> dict[str, Any]:
        try:
            state = {n: getattr(self, n) for n in self._SAVED}
            state.update(
                _inputs=list(self._u), _held=list(self._held), _point=self._bufs[self._cur].tolist(),
                _explicit=sorted(self._explicit), _fault=self._fault, _initialized=self._initialized,
                _terminated=self._terminated, _regime=self._regime,
            )
            return state
        except Exception:
            self.log("internal error in get FMU state: " + traceback.format_exc(limit=3), Fmi2Status.error)
            return {}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        try:
            for name in self._SAVED:
                setattr(self, name, state[name])
            self._explicit = set(state["_explicit"])
            if state["_fault"] is None and (self._stepper is None or self._rebuild_needed()):
                self._build()
            self._fault = state["_fault"]
            self._initialized, self._terminated = state["_initialized"], state["_terminated"]
            point = np.array(state["_point"], dtype=float)
            if point.size != self._bufs[0].size:
                raise ValueError(f"the saved state has {point.size} values; this instance needs {self._bufs[0].size}")
            self._bufs[self._cur][:] = point
            self._u = [float(v) for v in state["_inputs"]]
            self._held = [float(v) for v in state["_held"]]
            self._regime = int(state["_regime"])
            self._inputs_finite = all(map(math.isfinite, self._u))
            self._stale = True
            self._ready = self._stepper is not None and self._fault is None and not self._terminated
            self._dt = math.nan
        except Exception:
            self._fault = "could not restore the FMU state: " + traceback.format_exc(limit=3)
            self.log(self._fault, Fmi2Status.error)

    def _rebuild_needed(self) -> bool:
        """Whether the restored parameters differ from those the matrices were built with."""
        built = self._params
        options = model_options(self.hinge_gust_moment, self.printed_gust_moment_sign)
        same = all(getattr(built, n) == getattr(self, n) for n in PARAMETER_INFO)
        delta = self._freeplay.delta if self._freeplay is not None else 0.0
        return not same or self._stepper.system.options != options or float(self.beta_freeplay) != delta

    @staticmethod
    def _fmu_state_to_bytes(state: dict[str, Any]) -> bytes:
        return json.dumps(state).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict[str, Any]:
        return json.loads(state.decode("utf-8"))
