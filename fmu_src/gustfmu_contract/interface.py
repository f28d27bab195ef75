"""The generic description of an FMU's interface: variables, units, dependencies, experiment.

An :class:`FmuInterface` lists its variables in value-reference order: the value
reference of a variable is its position in :attr:`FmuInterface.variables` (one
counter for all types, as pythonfmu numbers them; FMI 2.0 needs only uniqueness
within a type). Output dependencies name inputs (and, in an interface with continuous
states for model exchange, states); a back-end writes them as indices. A state
derivative names its state (:attr:`Variable.derivative_of`) and has dependencies too.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

__all__ = ["MAX_STEP_SIZE", "UNIT_DEFINITIONS", "Variable", "DefaultExperiment", "FmuInterface"]

#: The longest communication step every FMU of the contract takes [s] (11.6 days). A longer one, or
#: one that is not positive, is discarded with the state kept. (Beyond about 1e30 s the section's
#: matrix exponential overflows in scipy; the native core, which computes it in C, defines the same
#: bound as ``LTI_MAX_STEP`` in ``gustfmu_native/lti_core.h``.)
MAX_STEP_SIZE = 1e6

#: FMI units: name -> exponents of the SI base units (kg, m, s, rad).
UNIT_DEFINITIONS: dict[str, dict[str, int]] = {
    "1": {},
    "s": {"s": 1},
    "m": {"m": 1},
    "rad": {"rad": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "kg": {"kg": 1},
    "kg/m": {"kg": 1, "m": -1},
    "kg.m": {"kg": 1, "m": 1},
    "kg/m3": {"kg": 1, "m": -3},
    "N/m": {"kg": 1, "s": -2},
    "N.m/m": {"kg": 1, "m": 1, "s": -2},
    "J/m": {"kg": 1, "m": 1, "s": -2},
}

Causality = Literal["input", "output", "parameter", "local"]
Variability = Literal["continuous", "fixed", "tunable", "constant"]


@dataclass(frozen=True)
class Variable:
    """One variable of an FMU.

    Attributes
    ----------
    name : str
    causality : {"input", "output", "parameter", "local"}
    variability : {"continuous", "fixed", "tunable", "constant"}
    type : {"Real", "Boolean"}
    description : str
    unit : str or None
        A key of :data:`UNIT_DEFINITIONS` (Real only).
    start : float or bool or None
    min, max : float or None
        Inclusive bounds (Real only).
    initial : {"exact", "calculated"} or None
    depends_on : tuple of str or None
        Outputs and state derivatives only: the inputs (and states) the variable depends
        on at once; ``()`` for none.
    derivative_of : str or None
        A state derivative: the name of its state (a continuous state of model exchange).
    """

    name: str
    causality: Causality
    variability: Variability
    type: Literal["Real", "Boolean"]
    description: str
    unit: str | None = None
    start: float | bool | None = None
    min: float | None = None
    max: float | None = None
    initial: Literal["exact", "calculated"] | None = None
    depends_on: tuple[str, ...] | None = None
    derivative_of: str | None = None

    def __post_init__(self) -> None:
        if self.type == "Real" and self.unit not in UNIT_DEFINITIONS:
            raise ValueError(f"variable {self.name!r}: unit {self.unit!r} is not in UNIT_DEFINITIONS")
        if (self.causality == "output" or self.derivative_of is not None) != (self.depends_on is not None):
            raise ValueError(f"variable {self.name!r}: `depends_on` is for outputs and state derivatives, "
                             "and each of them needs it")


@dataclass(frozen=True)
class DefaultExperiment:
    """The default experiment [s]."""

    start_time: float
    stop_time: float
    step_size: float


@dataclass(frozen=True)
class FmuInterface:
    """What an FMU presents to its host.

    Attributes
    ----------
    model_name : str
    description : str
    variables : tuple of Variable
        In value-reference order.
    default_experiment : DefaultExperiment
    """

    model_name: str
    description: str
    variables: tuple[Variable, ...]
    default_experiment: DefaultExperiment

    def __post_init__(self) -> None:
        names = [v.name for v in self.variables]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate variable names in {names}")
        by_name = {v.name: v for v in self.variables}
        for v in self.derivatives:
            state = by_name.get(v.derivative_of)
            if state is None or state.type != "Real" or state.variability != "continuous":
                raise ValueError(f"derivative {v.name!r}: its state {v.derivative_of!r} is not a continuous Real variable")
        knowns = {v.name for v in self.inputs} | {v.name for v in self.states}
        for v in self.outputs + self.derivatives:
            unknown = set(v.depends_on or ()) - knowns
            if unknown:
                raise ValueError(f"{v.name!r} depends on {sorted(unknown)}, which are neither inputs nor states")

    def _with(self, causality: str) -> tuple[Variable, ...]:
        return tuple(v for v in self.variables if v.causality == causality)

    @property
    def inputs(self) -> tuple[Variable, ...]:
        """The inputs, in order."""
        return self._with("input")

    @property
    def outputs(self) -> tuple[Variable, ...]:
        """The outputs, in order."""
        return self._with("output")

    @property
    def derivatives(self) -> tuple[Variable, ...]:
        """The state derivatives, in order (empty: no model exchange)."""
        return tuple(v for v in self.variables if v.derivative_of is not None)

    @property
    def states(self) -> tuple[Variable, ...]:
        """The continuous states, in the order of their derivatives."""
        return tuple(self[v.derivative_of] for v in self.derivatives)

    @property
    def parameters(self) -> tuple[Variable, ...]:
        """The parameters, in order."""
        return self._with("parameter")

    def value_reference(self, name: str) -> int:
        """The value reference of ``name``: its position in :attr:`variables`."""
        for vr, v in enumerate(self.variables):
            if v.name == name:
                return vr
        raise KeyError(f"no variable {name!r}; the FMU has {', '.join(v.name for v in self.variables)}")

    def __getitem__(self, name: str) -> Variable:
        return self.variables[self.value_reference(name)]

    def frozen(self, values: dict[str, float | bool], note: str) -> FmuInterface:
        """The same interface with every parameter frozen: a ``local`` ``constant`` at ``values[name]``.

        A back-end fact of exports whose configuration is compiled in (the native FMU);
        ``note`` is appended to each frozen variable's description.
        """
        missing = [v.name for v in self.parameters if v.name not in values]
        if missing:
            raise ValueError(f"no frozen value for parameter(s) {missing}")
        variables = tuple(
            dataclasses.replace(v, causality="local", variability="constant", initial="exact",
                                start=values[v.name], description=f"{v.description} ({note})")
            if v.causality == "parameter" else v
            for v in self.variables
        )
        return dataclasses.replace(self, variables=variables)
