"""The structural degrees of freedom of the section, their springs and their commands: the one table.

Every degree of freedom ``q_i`` of eq (18) names a state and an output (its displacement),
a rate (``q_i_dot``), an aerodynamic generalised force and the strain energy of its spring.
A degree of freedom with a hinge driven by an actuator has a :class:`Command`: the input that
moves the hinge spring's rest angle (the spring acts on ``q_i - command``, module notes of
:mod:`gustfmu_physics.model`). The model, the freeplay, the FMU contract, the native export,
the controller files and the gust-load alleviation read the names, the order and the hinge
from :data:`DEGREES_OF_FREEDOM`; the aerodynamics of each degree of freedom are in
:func:`gustfmu_physics.model.aerodynamic_operators`, its inertia and stiffness in
:class:`gustfmu_physics.parameters.SectionParameters`.

Examples
--------
>>> [d.name for d in degrees_of_freedom(2)], input_names(2), input_names(3)
(['h', 'alpha'], ('w_G',), ('w_G', 'beta_c'))
>>> FLAP.name, FLAP.command.name, FLAP.load, FLAP.energy, dof_index(FLAP)
('beta', 'beta_c', 'M_beta', 'E_beta', 2)
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["GUST_INPUT", "GUST_INPUT_INFO", "Command", "DegreeOfFreedom", "FLAP_COMMAND", "DEGREES_OF_FREEDOM", "FLAP",
           "degrees_of_freedom", "dof_index", "input_names", "check_complete"]

#: The gust input (eqs 29, 33); the inputs of the section are it, then the commands.
GUST_INPUT: str = "w_G"
#: Unit and description of :data:`GUST_INPUT`.
GUST_INPUT_INFO: tuple[str, str] = ("m/s", "vertical gust velocity, positive down (eqs 29, 33)")


@dataclass(frozen=True)
class Command:
    """An actuator in series with a degree of freedom's hinge spring: the spring acts on ``q - name``.

    Attributes
    ----------
    name, unit, description : str
        The input's name, unit and description.
    """

    name: str
    unit: str
    description: str


@dataclass(frozen=True)
class DegreeOfFreedom:
    """One structural degree of freedom of eq (18) and the names that follow from it.

    Attributes
    ----------
    name : str
        The coordinate: a state and an output. Its rate is ``name + "_dot"``.
    unit, rate_unit, acceleration_unit : str
    description, rate_description : str
        Of the coordinate and of its rate (sign convention included).
    load, load_unit, load_description : str
        The aerodynamic generalised force output on it (motion plus gust).
    energy, energy_description : str
        The strain energy output of its spring [J/m].
    command : Command or None
        The actuator input in series with its spring, if it has one.
    """

    name: str
    unit: str
    rate_unit: str
    acceleration_unit: str
    description: str
    rate_description: str
    load: str
    load_unit: str
    load_description: str
    energy: str
    energy_description: str
    command: Command | None = None

    @property
    def rate(self) -> str:
        """The name of the rate (a state and an output)."""
        return f"{self.name}_dot"


#: The control surface's command (the actuator in series with its hinge spring).
FLAP_COMMAND: Command = Command("beta_c", "rad", "commanded control-surface angle, positive trailing edge down: the "
                                                 "hinge spring I_beta omega_beta^2 acts on beta - beta_c")

#: The degrees of freedom of eq (18), in the order of ``q``: plunge, pitch, control surface.
#: The 2-DOF limit (``ModelOptions(dof=2)``) keeps the first two.
DEGREES_OF_FREEDOM: tuple[DegreeOfFreedom, ...] = (
    DegreeOfFreedom("h", "m", "m/s", "m/s2", "plunge of the elastic axis, positive down",
                    "plunge rate of the elastic axis, positive down",
                    "lift", "N/m", "aerodynamic force L^M + L^G of eq (18a) (motion plus gust), positive down",
                    "E_h", "plunge strain energy m_T omega_h^2 h^2 / 2"),
    DegreeOfFreedom("alpha", "rad", "rad/s", "rad/s2", "pitch about the elastic axis, positive nose up",
                    "pitch rate, positive nose up",
                    "M_alpha", "N.m/m", "aerodynamic moment about the elastic axis (motion plus gust), positive nose up",
                    "E_alpha", "pitch strain energy I_alpha omega_alpha^2 alpha^2 / 2"),
    DegreeOfFreedom("beta", "rad", "rad/s", "rad/s2",
                    "control-surface deflection about the hinge, positive trailing edge down",
                    "control-surface rate, positive trailing edge down",
                    "M_beta", "N.m/m", "aerodynamic hinge moment (motion plus gust; not the actuator's torque), "
                                       "positive trailing edge down",
                    "E_beta", "strain energy of the hinge spring I_beta omega_beta^2 (beta - beta_c)^2 / 2",
                    FLAP_COMMAND),
)

#: The control surface: its hinge has the freeplay (:mod:`gustfmu_physics.freeplay`), its command
#: :data:`FLAP_COMMAND` is the gust-load alleviation's (:data:`gustfmu_physics.gla.COMMAND`), and its gust
#: hinge moment is eq (34).
FLAP: DegreeOfFreedom = DEGREES_OF_FREEDOM[2]


def degrees_of_freedom(n: int) -> tuple[DegreeOfFreedom, ...]:
    """The first ``n`` degrees of freedom (``n = ModelOptions.dof``)."""
    return DEGREES_OF_FREEDOM[:n]


def dof_index(dof: DegreeOfFreedom) -> int:
    """The position of ``dof`` in ``q`` (and among the first states, outputs and loads)."""
    return DEGREES_OF_FREEDOM.index(dof)


def input_names(n: int) -> tuple[str, ...]:
    """The inputs of the ``n``-DOF section: the gust, then the commands of its degrees of freedom."""
    return (GUST_INPUT,) + tuple(d.command.name for d in degrees_of_freedom(n) if d.command is not None)


def check_complete(n: int, what: str) -> None:
    """Raise ValueError unless the ``n``-DOF section has every degree of freedom, which ``what`` needs."""
    if n != len(DEGREES_OF_FREEDOM):
        missing = [name for d in DEGREES_OF_FREEDOM[n:] for name in (d.name, d.load)]
        raise ValueError(f"`dof` = {n} is not allowed for {what}: it must be {len(DEGREES_OF_FREEDOM)}, "
                         f"its outputs include {' and '.join(missing)}")
