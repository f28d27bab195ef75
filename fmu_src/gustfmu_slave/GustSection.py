"""FMI 2.0 co-simulation slave ``GustSection``: the typical section in a gust.

This module only maps FMI variables to :mod:`gustfmu_physics`, which the FMU bundles
in its resources. It is built into ``dist/GustSection.fmu`` by ``build_fmu.py``.

Semantics
---------
* Input ``w_G`` is held over each communication step (sample and hold); the state
  is advanced exactly for that held input, ``x+ = Phi x + Gamma w_G``
  (:class:`gustfmu_physics.lti.HeldInputStepper`).
* Outputs at a communication point are those of the state there with the input of
  the step that ended there.
* Parameters are ``fixed``: set them before ``fmi2ExitInitializationMode``, where the
  model is built and checked. ``I_alpha``, ``I_beta`` and ``S_beta`` follow ``b`` and
  ``m`` (``b^2 m/3``, ``b^2 m/48``, ``b m/16``) unless the host sets them.

Faults (pythonfmu 0.7.0 can answer a callback only with fmi2OK, fmi2Discard from
``do_step``, or fmi2Fatal for an escaping exception, after which freeing the instance
is a use-after-free; so no exception leaves this module's callbacks):

* parameters out of range at initialisation: an error is logged naming the parameter,
  its value and the allowed range, and every ``fmi2DoStep`` returns fmi2Discard with
  that message;
* a non-finite ``w_G``: the step returns fmi2Discard, logs the value and time, and
  keeps the state, so a later step with a valid input continues from it;
* an airspeed at or above the flutter speed: a warning at initialisation.
"""

from __future__ import annotations

import json
import math
import traceback
from typing import Any
from xml.etree.ElementTree import Element, SubElement

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status
from pythonfmu.default_experiment import DefaultExperiment

from gustfmu_physics.flutter import FLUTTER_DEFAULTS, find_flutter, stability_margin
from gustfmu_physics.lti import HeldInputStepper
from gustfmu_physics.model import INPUT_INFO, OUTPUT_INFO, build_model
from gustfmu_physics.fmi_metadata import OPTION_INFO, model_options, unit_definitions_element
from gustfmu_physics.parameters import DERIVED_DEFAULTS, PARAMETER_INFO, PARAMETER_RANGES, ModelOptions, SectionParameters



def add_model_description_details(root: Element) -> Element:
    """Add what pythonfmu 0.7.0 leaves out: units, min/max, ``InitialUnknowns``.

    Runs at build time (from ``to_xml``).
    """
    root.insert(list(root).index(root.find("CoSimulation")) + 1, unit_definitions_element())

    info = {**INPUT_INFO, **OUTPUT_INFO, **PARAMETER_INFO}
    for sv in root.find("ModelVariables"):
        name = sv.get("name")
        real = sv.find("Real")
        if real is None:
            continue
        real.set("unit", info[name][0])
        low, high = PARAMETER_RANGES[name] if name in PARAMETER_INFO else (-math.inf, math.inf)
        # FMI's min/max are inclusive, the physical ranges open: the nearest doubles inside
        if math.isfinite(low):
            real.set("min", repr(math.nextafter(low, math.inf)))
        if math.isfinite(high):
            real.set("max", repr(math.nextafter(high, -math.inf)))
        if name in DERIVED_DEFAULTS:
            sv.set("description", sv.get("description") + f" (default follows b and m: {DERIVED_DEFAULTS[name]})")

    structure = root.find("ModelStructure")
    initial = SubElement(structure, "InitialUnknowns")
    for node in structure.find("Outputs"):
        SubElement(initial, "Unknown", {"index": node.get("index")})
    return root


def register_variables(slave: Fmi2Slave, output_getter, parameter_setter) -> None:
    """Register the FMU's variables on ``slave``, with their defaults as attributes.

    ``output_getter(i)`` returns the getter of output number ``i`` (in the order of
    ``OUTPUT_INFO``); ``parameter_setter(name)`` the setter of a parameter. The
    benchmark's do-nothing slave registers the same variables through this function.
    """
    defaults = SectionParameters()
    name, (_, text) = next(iter(INPUT_INFO.items()))
    slave.w_G = 0.0
    slave.register_variable(
        Real(name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous, description=text, start=0.0)
    )
    for i, (name, (_, text)) in enumerate(OUTPUT_INFO.items()):
        slave.register_variable(
            Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                 initial=Fmi2Initial.calculated, description=text, getter=output_getter(i))
        )
    for name, (_, text) in PARAMETER_INFO.items():
        setattr(slave, name, getattr(defaults, name))
        slave.register_variable(
            Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                 initial=Fmi2Initial.exact, description=text, start=getattr(defaults, name),
                 setter=parameter_setter(name))
        )
    for name, (value, text) in OPTION_INFO.items():
        setattr(slave, name, value)
        slave.register_variable(
            Boolean(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                    initial=Fmi2Initial.exact, description=text, start=value, setter=parameter_setter(name))
        )


class GustSection(Fmi2Slave):
    """The typical section with control surface (paper Fig. 2) as an FMI 2.0 slave."""

    author = "gustfmu"
    description = (
        "3-DOF typical section (plunge h, pitch alpha, control surface beta) in a vertical gust w_G; "
        "Theodorsen aerodynamics with R.T. Jones' Wagner and the Kussner lags; exact stepping for an "
        "input held over each communication step"
    )
    version = "0.1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._explicit: set[str] = set()
        self._parameters_changed = False
        self._fault: str | None = None
        self._stepper: HeldInputStepper | None = None
        self._params: SectionParameters | None = None
        self._ready = False  # built, no fault, parameters unchanged: do_step's fast path
        self._n = 0
        self._dt = math.nan
        self._M = np.zeros((0, 0))
        # Two buffers [x; u; y] that the step matrix maps into each other; _cur is the
        # one holding the current communication point.
        self._bufs = (np.zeros(len(OUTPUT_INFO) - 2), np.zeros(len(OUTPUT_INFO) - 2))
        self._heads = (self._bufs[0][:1], self._bufs[1][:1])
        self._tails = (self._bufs[0][1:], self._bufs[1][1:])
        self._cur = 0
        self._values = [0.0] * (len(OUTPUT_INFO) - 3)  # linear outputs at the current point, as floats
        self._k = np.zeros(3)  # stiffnesses of the strain energies

        register_variables(self, self._output_getter, self._parameter_setter)

    # ------------------------------------------------------------ variable plumbing
    def _output_getter(self, i: int):
        n_linear = len(self._values)
        if i < n_linear:
            return lambda: self._values[i]
        j = i - n_linear  # strain energy of degree of freedom j
        return lambda: 0.5 * self._k[j] * self._values[j] ** 2

    def _parameter_setter(self, name: str):
        def setter(value: Any) -> None:
            setattr(self, name, value)
            self._explicit.add(name)
            self._parameters_changed = True
            self._ready = False

        return setter

    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:  # noqa: B006 (pythonfmu's signature)
        return add_model_description_details(super().to_xml(model_options))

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
        size = n + 1 + model.C.shape[0]
        self._bufs = (np.zeros(size), np.zeros(size))  # at rest: x = 0, u = 0, y = 0
        self._heads = (self._bufs[0][: n + 1], self._bufs[1][: n + 1])
        self._tails = (self._bufs[0][n + 1 :], self._bufs[1][n + 1 :])
        self._cur = 0
        self._values = self._tails[0].tolist()
        self._dt = math.nan
        self._k = np.diag(params.structural_stiffness_matrix()).copy()
        self._parameters_changed = False
        if params.U > FLUTTER_DEFAULTS["U_start"]:
            flutter = find_flutter(params, ModelOptions(dof=3), U_stop=params.U)
            unstable = flutter.status != "none"
            speed = "below 0.1 m/s" if flutter.flutter_speed is None else f"{flutter.flutter_speed:.6g} m/s"
        else:
            unstable, speed = stability_margin(params) >= 0.0, f"below {params.U:g} m/s"
        if unstable:
            self.log(
                f"airspeed U = {params.U:g} m/s is at or above the flutter speed {speed} of these parameters: "
                "the response will grow",
                Fmi2Status.warning,
            )

    def exit_initialization_mode(self) -> None:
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
            u = self.w_G
            if not (self._ready and math.isfinite(u) and step_size == self._dt):
                if not self._check_step(current_time, step_size, u):
                    return False
            c = self._cur
            self._bufs[c][self._n] = u
            c = self._cur = 1 - c
            np.dot(self._M, self._heads[1 - c], out=self._bufs[c])
            self._values = self._tails[c].tolist()
            return True
        except Exception:  # never let an exception reach the binary
            self.log("internal error in do_step: " + traceback.format_exc(limit=3), Fmi2Status.error)
            return False

    def _check_step(self, current_time: float, step_size: float, u: float) -> bool:
        """do_step's slow path: refuse a step with a message, or fetch a new step matrix."""
        if self._fault is not None:
            self.log(f"t = {current_time:g} s: step refused: {self._fault}", Fmi2Status.error)
            return False
        if self._parameters_changed:
            self.log(
                f"t = {current_time:g} s: parameters are fixed; set them before fmi2ExitInitializationMode "
                "(or reset the instance)",
                Fmi2Status.error,
            )
            return False
        if self._stepper is None:
            self.log(f"t = {current_time:g} s: step before initialisation", Fmi2Status.error)
            return False
        if not math.isfinite(u):
            self.log(
                f"input w_G = {u!r} at t = {current_time:.17g} s is not finite: step discarded, state kept",
                Fmi2Status.error,
            )
            return False
        if not (step_size > 0.0 and math.isfinite(step_size)):
            self.log(f"communication step size {step_size!r} at t = {current_time:g} s must be > 0", Fmi2Status.error)
            return False
        self._M = self._stepper.step_matrix(step_size)
        self._dt = step_size
        self._ready = True
        return True

    # --------------------------------------------------------------------- state
    def _get_fmu_state(self) -> dict[str, Any]:
        try:
            state = {n: getattr(self, n) for n in (*INPUT_INFO, *PARAMETER_INFO, *OPTION_INFO)}
            state.update(
                _point=self._bufs[self._cur].tolist(), _explicit=sorted(self._explicit),
                _fault=self._fault, _changed=self._parameters_changed,
            )
            return state
        except Exception:
            self.log("internal error in get FMU state: " + traceback.format_exc(limit=3), Fmi2Status.error)
            return {}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        try:
            for name in (*INPUT_INFO, *PARAMETER_INFO, *OPTION_INFO):
                setattr(self, name, state[name])
            self._explicit = set(state["_explicit"])
            if state["_fault"] is None and (self._stepper is None or self._rebuild_needed()):
                self._build()
            self._fault = state["_fault"]
            self._parameters_changed = state["_changed"]
            point = np.array(state["_point"], dtype=float)
            if point.size != self._bufs[0].size:
                raise ValueError(f"the saved state has {point.size} values; this instance needs {self._bufs[0].size}")
            self._bufs[self._cur][:] = point
            self._values = self._tails[self._cur].tolist()
            self._ready = self._stepper is not None and self._fault is None and not self._parameters_changed
            self._dt = math.nan
        except Exception:
            self._fault = "could not restore the FMU state: " + traceback.format_exc(limit=3)
            self.log(self._fault, Fmi2Status.error)

    def _rebuild_needed(self) -> bool:
        """Whether the restored parameters differ from those the matrices were built with."""
        built = self._params
        options = model_options(self.hinge_gust_moment, self.printed_gust_moment_sign)
        same = all(getattr(built, n) == getattr(self, n) for n in PARAMETER_INFO)
        return not same or self._stepper.system.options != options

    @staticmethod
    def _fmu_state_to_bytes(state: dict[str, Any]) -> bytes:
        return json.dumps(state).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict[str, Any]:
        return json.loads(state.decode("utf-8"))
