"""The section's FMU interface, built from the physics package's tables and its model.

:func:`section_interface` is the contract every back-end of the typical section
follows: inputs ``w_G`` and ``beta_c``; the model's outputs and the strain energies,
with dependencies read off the feedthrough matrix; every section/flow parameter and
the Boolean model options. :func:`reference_result` is the reference experiment of the
cross-check files, computed by the physics package's exact stepping.
"""

from __future__ import annotations

import math

import numpy as np

from gustfmu_physics.discrete_gust import OneMinusCosineGust
from gustfmu_physics.dof import DEGREES_OF_FREEDOM, FLAP_COMMAND, GUST_INPUT, check_complete, input_names
from gustfmu_physics.lti import HeldInputStepper
from gustfmu_physics.model import INPUT_INFO, OUTPUT_INFO, STATE_INFO, SectionModel
from gustfmu_physics.parameters import (
    CLOSED_BELOW,
    DERIVED_DEFAULTS,
    PARAMETER_INFO,
    PARAMETER_RANGES,
    ModelOptions,
    SectionParameters,
)

from .interface import DefaultExperiment, FmuInterface, Variable

__all__ = [
    "OPTION_INFO",
    "FREEPLAY",
    "SECTION_DESCRIPTION",
    "DEFAULT_EXPERIMENT",
    "REFERENCE",
    "model_options",
    "fmu_start_values",
    "state_name",
    "section_interface",
    "reference_inputs",
    "reference_result",
]

#: The Boolean model options, FMU parameters: FMI name -> (default, description).
OPTION_INFO: dict[str, tuple[bool, str]] = {
    "hinge_gust_moment": (True, "include the gust hinge moment M_beta^G of eq (34)"),
    "printed_gust_moment_sign": (
        False,
        "eq (30) as printed, M_alpha^G = +(1/2 + e) b L^G (the paper's numbers need it); "
        "false: -(1/2 + e) b L^G, consistent with eqs (19), (20), (29), (33), (34)",
    ),
}

SECTION_DESCRIPTION = (
    "3-DOF typical section (plunge h, pitch alpha, control surface beta) in a vertical gust w_G, with a "
    "commanded control-surface angle beta_c; Theodorsen aerodynamics with R.T. Jones' Wagner and the Kussner "
    "lags; exact stepping for inputs held over each communication step"
)

DEFAULT_EXPERIMENT = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

#: The reference experiment: a 1-cos gust of 1 m/s peak over 0.5 s, then a 1-cos
#: command of the control surface of 0.02 rad peak over 0.3 s, then free response.
REFERENCE: dict[str, float] = {
    "stop_time": 2.0, "step_size": 1e-3,
    "gust_start": 0.1, "gust_length": 0.5, "gust_peak": 1.0,
    "command_start": 1.0, "command_length": 0.3, "command_peak": 0.02,
    "rel_tol": 1e-10,
    # a model-exchange entry's: the solver's relative tolerance (the states' nominals are 1, and
    # fmpy's CVode then meets the reference to 1e-7 on states of 1e-4 at 1e-12)
    "me_rel_tol": 1e-12,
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


def _inclusive(name: str) -> tuple[float | None, float | None]:
    """FMI's min/max are inclusive, the physical ranges open (but below for :data:`CLOSED_BELOW`):
    the nearest doubles inside."""
    low, high = PARAMETER_RANGES[name]
    if name in CLOSED_BELOW:
        return low, math.nextafter(high, -math.inf) if math.isfinite(high) else None
    return (math.nextafter(low, math.inf) if math.isfinite(low) else None,
            math.nextafter(high, -math.inf) if math.isfinite(high) else None)


#: The control-surface freeplay parameter of the nonlinear back-end (:mod:`gustfmu_physics.freeplay`).
FREEPLAY = Variable(
    "beta_freeplay", "parameter", "fixed", "Real",
    "control-surface freeplay: the hinge spring exerts no moment while |beta - beta_c| <= beta_freeplay, and acts "
    "on the excess outside; 0: linear (a native FMU has it frozen at export)", "rad",
    start=0.0, min=0.0, initial="exact",
)


def state_name(name: str) -> str:
    """The FMI name of the model's state ``name`` (``x.h``); its derivative is ``der(x.h)``."""
    return f"x.{name}"


def _depends(row_x: np.ndarray, row_u: np.ndarray, model: SectionModel, with_states: bool) -> tuple[str, ...]:
    """The knowns a linear combination ``row_x x + row_u u`` depends on: its non-zero entries."""
    states = tuple(state_name(n) for n, c in zip(model.state_names, row_x) if c != 0.0) if with_states else ()
    return tuple(u for u, d in zip(model.input_names, row_u) if d != 0.0) + states


def section_interface(model: SectionModel, freeplay: bool = False, model_exchange: bool = False) -> FmuInterface:
    """The FMU interface of the section whose state space is ``model`` (3-DOF).

    ``freeplay``: with the parameter :data:`FREEPLAY` last, past every other value
    reference (the pythonfmu back-end, and a native export with freeplay, where it is frozen).
    ``model_exchange``: with the continuous states (``x.h``, ..., local, starting at rest)
    and their derivatives (``der(x.h)``, ...) last, past every other value reference,
    and the outputs' dependencies on the states.

    Outputs depend on an input exactly where the model's direct feedthrough is
    non-zero (``D`` for the linear outputs; for a strain energy, the input in its
    spring's deflection, :meth:`SectionModel.spring_deflections`), and on a state where
    ``C`` (the deflection's ``C_d``) is; a state derivative on the non-zero entries of
    its rows of ``A`` and ``B``. Parameters start at ``model.params``' values.

    Examples
    --------
    >>> from gustfmu_physics.model import build_model
    >>> contract = section_interface(build_model())
    >>> [v.name for v in contract.inputs]
    ['w_G', 'beta_c']
    >>> contract["h"].depends_on, contract["h_ddot"].depends_on, contract["E_beta"].depends_on
    ((), ('w_G', 'beta_c'), ('beta_c',))
    >>> me = section_interface(build_model(), model_exchange=True)
    >>> len(me.states), me["h"].depends_on, me["der(x.h)"].depends_on
    (12, ('x.h',), ('x.h_dot',))
    """
    check_complete(model.n_dof, "the FMU")
    if freeplay and model_exchange:
        raise ValueError("`freeplay` and `model_exchange` exclude each other: the freeplay back-end is co-simulation")
    variables: list[Variable] = []
    for name in model.input_names:
        unit, text = INPUT_INFO[name]
        variables.append(Variable(name, "input", "continuous", "Real", text, unit, start=0.0))
    _, C_d, D_d = model.spring_deflections()
    rows = list(zip(model.output_names, model.C, model.D)) + list(zip(model.energy_names, C_d, D_d))
    for name, row_x, row_u in rows:
        unit, text = OUTPUT_INFO[name]
        variables.append(Variable(name, "output", "continuous", "Real", text, unit, initial="calculated",
                                  depends_on=_depends(row_x, row_u, model, model_exchange)))
    for name, (unit, text) in PARAMETER_INFO.items():
        if name in DERIVED_DEFAULTS:
            text += f" (default follows b and m: {DERIVED_DEFAULTS[name]})"
        low, high = _inclusive(name)
        variables.append(Variable(name, "parameter", "fixed", "Real", text, unit, start=getattr(model.params, name),
                                  min=low, max=high, initial="exact"))
    flags = fmu_start_values(model.params, model.options)
    for name, (_, text) in OPTION_INFO.items():
        variables.append(Variable(name, "parameter", "fixed", "Boolean", text, start=bool(flags[name]), initial="exact"))
    if freeplay:
        variables.append(FREEPLAY)
    if model_exchange:
        for name in model.state_names:
            unit, _, text = STATE_INFO[name]
            variables.append(Variable(state_name(name), "local", "continuous", "Real", f"continuous state: {text}", unit,
                                      start=0.0, initial="exact"))
        for name, row_x, row_u in zip(model.state_names, model.A, model.B):
            _, unit, _ = STATE_INFO[name]
            variables.append(Variable(f"der({state_name(name)})", "local", "continuous", "Real",
                                      f"time derivative of {state_name(name)}", unit, initial="calculated",
                                      depends_on=_depends(row_x, row_u, model, True), derivative_of=state_name(name)))
    return FmuInterface("GustSection", SECTION_DESCRIPTION, tuple(variables), DEFAULT_EXPERIMENT)


def reference_inputs() -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """``(time, {input: samples})`` of the reference experiment (:data:`REFERENCE`): a gust, then a
    command of the flap; any other command of :data:`gustfmu_physics.dof.DEGREES_OF_FREEDOM` rests at 0.

    ``samples[k]`` is held from ``time[k]`` to ``time[k + 1]``.
    """
    r = REFERENCE
    t = np.arange(int(round(r["stop_time"] / r["step_size"])) + 1) * r["step_size"]
    samples = {name: np.zeros_like(t) for name in input_names(len(DEGREES_OF_FREEDOM))}
    samples[GUST_INPUT] = OneMinusCosineGust(r["gust_length"], 0.5 * r["gust_peak"]).value(t - r["gust_start"])
    samples[FLAP_COMMAND.name] = OneMinusCosineGust(r["command_length"], 0.5 * r["command_peak"]).value(
        t - r["command_start"])
    return t, samples


def reference_result(model: SectionModel) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The reference experiment through ``model``'s exact stepping.

    Returns ``(time, inputs, outputs)``: every output of the FMU (the strain energies
    included) at each time, with the inputs held from each time to the next.
    """
    t, inputs = reference_inputs()
    u = np.column_stack([inputs[name] for name in model.input_names])
    x, y = HeldInputStepper(model).simulate(u[:-1], REFERENCE["step_size"])
    held = np.vstack([np.zeros(model.n_inputs), u[:-1]])
    energies = model.strain_energies(x, held)
    outputs = dict(zip(model.output_names, y.T)) | dict(zip(model.energy_names, energies.T))
    return t, inputs, outputs
