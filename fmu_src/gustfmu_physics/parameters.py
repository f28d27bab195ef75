"""Parameters of the typical section, the flow, the gust and the model options.

All quantities are SI and per unit span. Names follow the paper; where the paper's
names differ from Theodorsen's (NACA Report 496), the paper's are used:

============  ==========================  ===================================
paper         Theodorsen (NACA 496)       meaning
============  ==========================  ===================================
``b``         ``b``                       half-chord [m]
``e``         ``a``                       elastic axis, half-chords aft of mid-chord
``a``         ``c``                       hinge line, half-chords aft of mid-chord
============  ==========================  ===================================

The defaults are the paper's values (section "Flutter Characteristics" and
"Matched-Filter-Theory Approach"). ``I_alpha``, ``I_beta`` and ``S_beta`` default to
``b**2 m / 3``, ``b**2 m / 48`` and ``b m / 16``, the plunge mass ``m_T`` to ``m``; they
follow ``b`` and ``m`` unless they are given explicitly, also through
:meth:`SectionParameters.replace`.

Two additions to the paper's section, both neutral at their defaults (the paper's
matrices bit for bit):

* ``m_T``, the plunge mass: the inertia of ``h`` in eq (18a), which in a wind-tunnel
  model includes the supports that plunge with the section but do not pitch (Conner et
  al. 1997). It replaces ``m`` in the mass matrix's ``(h, h)`` entry and in the plunge
  spring ``K_h = m_T omega_h^2``; the static moments ``S_alpha``, ``S_beta`` and the
  derived defaults stay those of the section's own mass ``m``.
* ``zeta_h``, ``zeta_alpha``, ``zeta_beta``: viscous structural damping on the
  uncoupled modes. Each is a dashpot on its own degree of freedom, ``2 zeta omega``
  times that degree of freedom's generalised mass: the structural damping matrix is
  ``D_s = diag(2 zeta_h omega_h m_T, 2 zeta_alpha omega_alpha I_alpha,
  2 zeta_beta omega_beta I_beta)`` (:meth:`SectionParameters.structural_damping_matrix`),
  and eq (18) becomes ``M_s q'' + D_s q' + K_s q = F``. An uncoupled mode in vacuo (the
  other degrees of freedom held) then decays as ``exp(-zeta omega t)``. The hinge's
  dashpot acts on ``beta_dot``, the flap's rate relative to the section (``beta_c`` is
  held over each step, so the actuator adds no rate term).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .dof import DEGREES_OF_FREEDOM

__all__ = [
    "SectionParameters",
    "GustParameters",
    "ModelOptions",
    "DOF_CHOICES",
    "PARAMETER_INFO",
    "GUST_PARAMETER_INFO",
    "PARAMETER_RANGES",
    "ANALYSIS_LIMITS",
    "check_limit",
    "DERIVED_DEFAULTS",
    "CLOSED_BELOW",
    "FLUTTER_DEFAULTS",
    "CONVENTION_NAMES",
    "ACTUATOR_LIMITS",
]

#: Defaults of the flutter search [m/s] (:mod:`gustfmu_physics.flutter`): the grid starts at
#: ``U_start`` (small, where every mode is damped for all but a near-coincidence of two natural
#: frequencies), ends at ``U_stop``, and brackets crossings with steps of at most ``U_step``
#: (geometric below ``U_step``, so that crossings at very low speed are found too). Here, beside
#: :data:`CONVENTION_NAMES`, so that the command line's parser needs neither scipy nor the model.
FLUTTER_DEFAULTS: dict[str, float] = {"U_start": 0.1, "U_stop": 400.0, "U_step": 0.5, "rtol": 1e-9}

#: The names of the two readings of the paper (:data:`gustfmu_physics.conventions.CONVENTIONS`), default first.
CONVENTION_NAMES: tuple[str, ...] = ("consistent", "paper")

#: The flap actuator's limits a closed loop is checked against (:mod:`gustfmu_physics.gla`):
#: deflection [rad] (10 deg) and rate [rad/s] (60 deg/s), typical of a transport aircraft's
#: control-surface actuator; give your actuator's (``gustfmu gla --beta-limit --beta-rate-limit``).
#: Here, as :data:`FLUTTER_DEFAULTS`, for the command line's parser.
ACTUATOR_LIMITS: dict[str, float] = {"beta_limit": float(np.radians(10.0)), "beta_rate_limit": float(np.radians(60.0))}

#: Unit and description of every section/flow parameter, in the dataclass's order.
PARAMETER_INFO: dict[str, tuple[str, str]] = {
    "b": ("m", "half-chord"),
    "e": ("1", "elastic axis, half-chords aft of mid-chord (Theodorsen's a)"),
    "a": ("1", "control-surface hinge line, half-chords aft of mid-chord (Theodorsen's c)"),
    "m": ("kg/m", "section mass per unit span"),
    "I_alpha": ("kg.m", "pitch moment of inertia about the elastic axis, per unit span"),
    "I_beta": ("kg.m", "control-surface moment of inertia about the hinge, per unit span"),
    "S_alpha": ("kg", "static moment of the section about the elastic axis (positive: c.g. aft)"),
    "S_beta": ("kg", "static moment of the control surface about the hinge (positive: c.g. aft)"),
    "omega_h": ("rad/s", "uncoupled plunge natural frequency sqrt(K_h/m_T)"),
    "omega_alpha": ("rad/s", "uncoupled pitch natural frequency sqrt(K_alpha/I_alpha)"),
    "omega_beta": ("rad/s", "uncoupled control-surface natural frequency sqrt(K_beta/I_beta)"),
    "rho": ("kg/m3", "air density"),
    "U": ("m/s", "airspeed"),
    "m_T": ("kg/m", "plunge mass per unit span: the section with its supports, the inertia of h in eq (18a)"),
    "zeta_h": ("1", "viscous damping ratio of the uncoupled plunge mode: damping 2 zeta_h omega_h m_T"),
    "zeta_alpha": ("1", "viscous damping ratio of the uncoupled pitch mode: damping 2 zeta_alpha omega_alpha I_alpha"),
    "zeta_beta": ("1", "viscous damping ratio of the uncoupled control-surface mode: damping "
                       "2 zeta_beta omega_beta I_beta"),
}

#: Unit and description of the gust parameters.
GUST_PARAMETER_INFO: dict[str, tuple[str, str]] = {
    "L": ("m", "von Karman scale of turbulence"),
    "sigma_g": ("m/s", "RMS gust velocity"),
}

#: Allowed interval ``(low, high)`` of each parameter: open, but for the names in
#: :data:`CLOSED_BELOW`. The upper limits are far beyond any airfoil section (a half-chord
#: of 100 m, Mach 3, a 1.6 MHz mode, critical damping ten times over) and keep every product
#: the model forms (``m omega^2``, ``rho U^2 b^2``) finite, and every analysis's size
#: affordable (the flutter search runs to at least ``U``).
PARAMETER_RANGES: dict[str, tuple[float, float]] = {
    "b": (0.0, 100.0),
    "e": (-1.0, 1.0),
    "a": (-1.0, 1.0),
    "m": (0.0, 1e6),
    "I_alpha": (0.0, 1e12),
    "I_beta": (0.0, 1e12),
    "S_alpha": (-1e9, 1e9),
    "S_beta": (-1e9, 1e9),
    "omega_h": (0.0, 1e7),
    "omega_alpha": (0.0, 1e7),
    "omega_beta": (0.0, 1e7),
    "rho": (0.0, 2000.0),
    "U": (0.0, 1000.0),
    "m_T": (0.0, 1e6),
    "zeta_h": (0.0, 10.0),
    "zeta_alpha": (0.0, 10.0),
    "zeta_beta": (0.0, 10.0),
    "L": (0.0, 1e5),
    "sigma_g": (0.0, 100.0),
}

#: The parameters whose range includes its lower end (the damping ratios may be 0).
CLOSED_BELOW: frozenset[str] = frozenset({"zeta_h", "zeta_alpha", "zeta_beta"})

#: The bounds of the analyses' sizes and options, inclusive ``(low, high)``, with what each
#: bounds and why: every argument that sets one is refused outside it before any work
#: (:func:`check_limit`). The README lists them.
ANALYSIS_LIMITS: dict[str, tuple[float, float, str]] = {
    "communication_steps": (1, 2_000_000, "steps of one FMU run (about a minute of pythonfmu steps, 200 MB of "
                                          "outputs): a gust file's rows - 1, worst-case --duration / --dt, "
                                          "--record-length / --dt"),
    "flutter_U_stop": (0.0, PARAMETER_RANGES["U"][1], "flutter --U-stop [m/s]: the range of U"),
    "flutter_grid_points": (1, 100_000, "flutter search grid, (--U-stop - --U-start) / --U-step: about 5 s"),
    "flutter_sweep_points": (1, 1000, "flutter --sweep points: about 0.1 s each"),
    "H_points": (2, 1000, "--H-points of loads, gla and sweep: two FMU runs each"),
    "frequency_points": (2, 20_000, "frequency-response --points"),
    "controller_states": (0, 4096, "states of a controller file: the native C core's limit (lti_core.c)"),
    "communication_step": (1e-6, 10.0, "--step of loads and sweep, worst-case --dt [s]"),
    "workers": (1, 64, "worker processes of the local Dask cluster (sweep --workers, paper --jobs), some 150 MB each"),
    "energy_fraction": (0.5, 0.999999, "--energy-fraction of gla and worst-case, of each matched excitation"),
    "pulse_amplitude": (1e-9, 1e6, "worst-case --amplitude, the identification pulse [the input's unit]"),
    "records": (1, 1000, "worst-case --records of the ssb search"),
    "lqr_weight": (0.0, 1e9, "design-gla --weight W (outputs normalised by their open-loop A_bar; beta_c in 1/rad^2)"),
    "sensor_noise": (1e-9, 1e3, "design-gla --sensor-noise, a fraction of each sensor's A_bar"),
    "gradient_chords": (0.01, 1000.0, "one-minus-cosine --n, the gradient distance in chords"),
    "gust_velocity": (-100.0, 100.0, "one-minus-cosine --peak-velocity, worst-case --levels and --intensity [m/s]"),
    "fmu_expansion": (0.0, 100.0, "an FMU's unpacked size / its file's size (a zip bomb; 100 MiB always allowed)"),
}


def check_limit(name: str, value: float, argument: str | None = None) -> float:
    """``value`` if it lies within ``ANALYSIS_LIMITS[name]``, else a one-line ValueError.

    ``argument`` is what the user gave (for example ``"--H-points"``; default ``name``); the
    message names it, the value and the allowed range.

    Examples
    --------
    >>> check_limit("H_points", 20, "--H-points")
    20
    >>> check_limit("H_points", 10**7, "--H-points")
    Traceback (most recent call last):
    ...
    ValueError: `--H-points` = 10000000 is out of range: it must be in [2, 1000] (--H-points of loads, gla and sweep: two FMU runs each)
    """
    low, high, what = ANALYSIS_LIMITS[name]
    try:
        inside = low <= value <= high
    except TypeError:
        inside = False
    if not inside:  # NaN compares False too
        raise ValueError(f"`{argument or name}` = {value!r} is out of range: it must be in [{low:g}, {high:g}] ({what})")
    return value


#: The parameters whose defaults follow ``b`` and ``m`` unless they are given: the rule.
DERIVED_DEFAULTS: dict[str, str] = {"I_alpha": "b^2 m / 3", "I_beta": "b^2 m / 48", "S_beta": "b m / 16", "m_T": "m"}


def _check_range(name: str, value: Any) -> float:
    """Return ``value`` as a float, or raise ValueError naming ``name`` and its range."""
    low, high = PARAMETER_RANGES[name]
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"`{name}` must be a real number, got {value!r}") from None
    closed = name in CLOSED_BELOW
    if not (math.isfinite(x) and (low <= x if closed else low < x) and x < high):
        raise ValueError(f"`{name}` = {value!r} is out of range: it must be in {'[' if closed else '('}{low:g}, {high:g})")
    return x


@dataclass(frozen=True)
class SectionParameters:
    """The typical section with control surface and its flow (paper, Fig. 2).

    Parameters
    ----------
    b : float
        Half-chord [m].
    e : float
        Elastic axis, in half-chords aft of mid-chord (Theodorsen's ``a``); ``|e| < 1``.
    a : float
        Hinge line, in half-chords aft of mid-chord (Theodorsen's ``c``); ``|a| < 1``.
    m : float
        Mass per unit span [kg/m].
    I_alpha, I_beta : float, optional
        Moments of inertia about the elastic axis and about the hinge [kg m]. Default
        ``b**2 m / 3`` and ``b**2 m / 48``.
    S_alpha : float
        Static moment about the elastic axis [kg].
    S_beta : float, optional
        Static moment of the control surface about the hinge [kg]. Default ``b m / 16``.
    omega_h, omega_alpha, omega_beta : float
        Uncoupled natural frequencies [rad/s].
    rho : float
        Air density [kg/m^3].
    U : float
        Airspeed [m/s].
    m_T : float, optional
        Plunge mass per unit span [kg/m], the inertia of ``h`` (module notes). Default ``m``.
    zeta_h, zeta_alpha, zeta_beta : float
        Viscous damping ratios of the uncoupled modes, >= 0 (module notes). Default 0.

    Raises
    ------
    ValueError
        If a value is not finite or outside its physical range, or if the structural
        mass matrix of eq (18) is not positive definite.

    Examples
    --------
    >>> p = SectionParameters()
    >>> round(p.I_alpha, 4)
    15.3334
    >>> round(p.replace(m=70.42).I_alpha, 4)   # derived defaults follow m
    30.6667
    """

    b: float = 1.143
    e: float = 0.0
    a: float = 0.5
    m: float = 35.21
    I_alpha: float | None = None
    I_beta: float | None = None
    S_alpha: float = 0.0
    S_beta: float | None = None
    omega_h: float = 29.09
    omega_alpha: float = 80.0
    omega_beta: float = 60.0
    rho: float = 1.2256
    U: float = 28.6
    m_T: float | None = None
    zeta_h: float = 0.0
    zeta_alpha: float = 0.0
    zeta_beta: float = 0.0
    _derived: frozenset[str] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("b", "m"):
            set_(self, name, _check_range(name, getattr(self, name)))
        derived_values = {
            "I_alpha": self.b**2 * self.m / 3.0,
            "I_beta": self.b**2 * self.m / 48.0,
            "S_beta": self.b * self.m / 16.0,
            "m_T": self.m,
        }
        derived = set()
        for name in DERIVED_DEFAULTS:
            if getattr(self, name) is None:
                set_(self, name, derived_values[name])
                derived.add(name)
        set_(self, "_derived", frozenset(derived))
        for name in PARAMETER_INFO:
            set_(self, name, _check_range(name, getattr(self, name)))
        eig = np.linalg.eigvalsh(self.structural_mass_matrix())
        if eig.min() <= 0.0:
            raise ValueError(
                "the structural mass matrix of eq (18) is not positive definite: "
                f"`S_alpha` = {self.S_alpha!r} and `S_beta` = {self.S_beta!r} are too large for "
                f"`m_T` = {self.m_T!r}, `I_alpha` = {self.I_alpha!r}, `I_beta` = {self.I_beta!r} "
                f"(hinge offset b(a-e) = {self.b * (self.a - self.e):g} m)"
            )

    # ------------------------------------------------------------------ helpers
    @classmethod
    def from_values(cls, values: dict[str, float], explicit: set[str] | frozenset[str]) -> SectionParameters:
        """Build from a full set of values, deriving the :data:`DERIVED_DEFAULTS` not in ``explicit``."""
        return cls(**{n: v for n, v in values.items() if n not in DERIVED_DEFAULTS or n in explicit})

    def replace(self, **changes: float) -> SectionParameters:
        """Return a copy with ``changes`` applied.

        Derived defaults (``I_alpha``, ``I_beta``, ``S_beta``, ``m_T``) that were not given
        explicitly are derived again from the new ``b`` and ``m``.

        Raises
        ------
        ValueError
            If a name is not a parameter, or a value is out of range.
        """
        unknown = set(changes) - set(PARAMETER_INFO)
        if unknown:
            raise ValueError(
                f"unknown section parameter(s) {sorted(unknown)}; valid: {', '.join(PARAMETER_INFO)}"
            )
        values = {
            name: getattr(self, name)
            for name in PARAMETER_INFO
            if name not in self._derived or name in changes
        }
        values.update(changes)
        return SectionParameters(**values)

    def as_dict(self) -> dict[str, float]:
        """The parameters as a plain ``{name: value}`` dict (SI units)."""
        return {name: getattr(self, name) for name in PARAMETER_INFO}

    @property
    def static_coupling(self) -> float:
        """Pitch/flap inertia coupling ``I_beta + b (a - e) S_beta`` of eq (18b, c) [kg m]."""
        return self.I_beta + self.b * (self.a - self.e) * self.S_beta

    def structural_mass_matrix(self) -> np.ndarray:
        """Structural mass matrix of eq (18) for q = (h, alpha, beta), with the plunge mass ``m_T``."""
        c = self.static_coupling
        return np.array(
            [
                [self.m_T, self.S_alpha, self.S_beta],
                [self.S_alpha, self.I_alpha, c],
                [self.S_beta, c, self.I_beta],
            ]
        )

    def structural_stiffness_matrix(self) -> np.ndarray:
        """Structural stiffness matrix of eq (18): diag(m_T w_h^2, I_a w_a^2, I_b w_b^2)."""
        return np.diag(
            [
                self.m_T * self.omega_h**2,
                self.I_alpha * self.omega_alpha**2,
                self.I_beta * self.omega_beta**2,
            ]
        )

    def structural_damping_matrix(self) -> np.ndarray:
        """Viscous structural damping on the uncoupled modes (module notes):
        diag(2 zeta_h w_h m_T, 2 zeta_a w_a I_a, 2 zeta_b w_b I_b)."""
        return np.diag(
            [
                2.0 * self.zeta_h * self.omega_h * self.m_T,
                2.0 * self.zeta_alpha * self.omega_alpha * self.I_alpha,
                2.0 * self.zeta_beta * self.omega_beta * self.I_beta,
            ]
        )


@dataclass(frozen=True)
class GustParameters:
    """The von Karman gust model of eqs (35) and (36).

    Parameters
    ----------
    L : float
        Scale of turbulence [m], > 0. Default 762 m (2500 ft).
    sigma_g : float
        RMS gust velocity [m/s], > 0. Default 1 m/s.
    """

    L: float = 762.0
    sigma_g: float = 1.0

    def __post_init__(self) -> None:
        for name in GUST_PARAMETER_INFO:
            object.__setattr__(self, name, _check_range(name, getattr(self, name)))

    def replace(self, **changes: float) -> GustParameters:
        """Return a copy with ``changes`` applied (validated)."""
        unknown = set(changes) - set(GUST_PARAMETER_INFO)
        if unknown:
            raise ValueError(
                f"unknown gust parameter(s) {sorted(unknown)}; valid: {', '.join(GUST_PARAMETER_INFO)}"
            )
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        """The parameters as a plain ``{name: value}`` dict (SI units)."""
        return {name: getattr(self, name) for name in GUST_PARAMETER_INFO}


GustMomentSign = Literal["consistent", "printed"]
#: The allowed ``ModelOptions.dof``: the leading degrees of freedom of :data:`gustfmu_physics.dof.DEGREES_OF_FREEDOM`,
#: from plunge and pitch (the 2-DOF limit) to all of them.
DOF_CHOICES: tuple[int, ...] = tuple(range(2, len(DEGREES_OF_FREEDOM) + 1))


@dataclass(frozen=True)
class ModelOptions:
    """Options of the aeroelastic model.

    Parameters
    ----------
    dof : {3, 2}
        3: plunge, pitch and control surface (default). 2: the limit
        ``omega_beta -> infinity`` of the paper: beta and eq (18c) removed.
    hinge_gust_moment : bool
        Include the gust hinge moment M_beta^G of eq (34) (default True, as in the
        paper; the paper says leaving it out hardly changes the results).
    gust_moment_sign : {"consistent", "printed"}
        Sign of the gust pitching moment, eq (30). "consistent" (default):
        ``M_alpha^G = -(1/2 + e) b L^G``, the sign eqs (19), (20), (29), (33) and (34)
        imply. "printed": ``+(1/2 + e) b L^G`` as eq (30) is printed; the paper's
        published numbers need it.
    """

    dof: Literal[2, 3] = 3
    hinge_gust_moment: bool = True
    gust_moment_sign: GustMomentSign = "consistent"

    def __post_init__(self) -> None:
        if self.dof not in DOF_CHOICES:
            raise ValueError(f"`dof` = {self.dof!r} is not allowed: it must be {' or '.join(map(str, DOF_CHOICES))}")
        if not isinstance(self.hinge_gust_moment, bool):
            raise ValueError(f"`hinge_gust_moment` must be True or False, got {self.hinge_gust_moment!r}")
        if self.gust_moment_sign not in ("consistent", "printed"):
            raise ValueError(
                f"`gust_moment_sign` = {self.gust_moment_sign!r} is not allowed: "
                "it must be 'consistent' or 'printed'"
            )

    @property
    def gust_moment_factor(self) -> float:
        """-1 for the consistent sign of eq (30), +1 for the printed one."""
        return -1.0 if self.gust_moment_sign == "consistent" else 1.0
