"""The FMU interface of a gust-load alleviation controller (:mod:`gustfmu_physics.gla`).

A controller FMU reads the section's sensor outputs under their own names, units and
descriptions, and commands ``beta_c``: connected by name, the two FMUs close the loop
(:func:`gustfmu_physics.gla.closed_loop`). It has no parameters: its matrices are its
configuration, frozen at export like the native section's.
"""

from __future__ import annotations

from gustfmu_physics.gla import COMMAND
from gustfmu_physics.lti import StateSpace
from gustfmu_physics.model import INPUT_INFO, OUTPUT_INFO

from .interface import FmuInterface, Variable
from .section import DEFAULT_EXPERIMENT

__all__ = ["CONTROLLER_TEXT", "controller_interface"]

#: The controller's model text and reference paragraph for the documentation page (HTML).
CONTROLLER_TEXT: tuple[str, str] = (
    """<p>A linear controller for gust-load alleviation of the gustfmu typical section:
<code>dx/dt = A x + B y</code>, <code>beta_c = C x + D y</code>, where <code>y</code> are the
section's sensor outputs of the same names. Connect each input to the section FMU's output of
that name and <code>beta_c</code> to the section's input <code>beta_c</code> (the SSP file
written by <code>gustfmu gla --out</code> holds these connections).</p>""",
    """<h2>Reference result</h2>
<p>None: the controller's response is that of its matrices; the closed loop is checked
against the exact sampled-data loop by <code>gustfmu gla</code>.</p>""",
)


def controller_interface(controller: StateSpace, name: str = "GustController") -> FmuInterface:
    """The FMU interface of ``controller``: its sensor inputs, then ``beta_c``.

    Examples
    --------
    >>> import numpy as np
    >>> gain = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[-0.01]]),
    ...                   ("alpha_dot",), ("beta_c",))
    >>> contract = controller_interface(gain)
    >>> [(v.name, v.causality, v.unit) for v in contract.variables]
    [('alpha_dot', 'input', 'rad/s'), ('beta_c', 'output', 'rad')]
    >>> contract["beta_c"].depends_on
    ('alpha_dot',)
    """
    if tuple(controller.output_names) != (COMMAND,):
        raise ValueError(f"controller `outputs` = {list(controller.output_names)}: it must be [{COMMAND!r}]")
    unknown = [n for n in controller.input_names if n not in OUTPUT_INFO]
    if unknown:
        raise ValueError(f"controller `inputs` {unknown} are not outputs of the section")
    variables = [Variable(n, "input", "continuous", "Real", f"sensor: {OUTPUT_INFO[n][1]}", OUTPUT_INFO[n][0], start=0.0)
                 for n in controller.input_names]
    unit, text = INPUT_INFO[COMMAND]
    depends = tuple(n for n, d in zip(controller.input_names, controller.D[0]) if d != 0.0)
    variables.append(Variable(COMMAND, "output", "continuous", "Real", text, unit, initial="calculated",
                              depends_on=depends))
    description = (f"gust-load alleviation controller of the gustfmu section: {controller.n_states} states, "
                   f"sensors {', '.join(controller.input_names)}, command {COMMAND}")
    return FmuInterface(name, description, tuple(variables), DEFAULT_EXPERIMENT)
