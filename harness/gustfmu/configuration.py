"""Parse command-line style settings (``NAME=VALUE``, ``NAME=START:STOP:STEP``) into parameters,
and the named cases (``--case``) they apply on top of.

The one named case, ``conner1997`` (:data:`CONNER1997`), is the freeplay benchmark of Conner,
Tang, Dowell & Virgin (J. Fluids Struct. 11, 1997). Its paper's table was not reachable: the
values are those of public code that names Conner et al. as its source (each value's origin is
written beside it); the springs are converted to this package's uncoupled frequencies.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from gustfmu_physics.parameters import (
    GUST_PARAMETER_INFO,
    PARAMETER_INFO,
    GustParameters,
    SectionParameters,
    check_limit,
)

__all__ = [
    "ALL_PARAMETER_NAMES", "FREEPLAY_NAME", "NamedCase", "CASES", "parse_number", "parse_settings",
    "apply_settings", "parse_sweep", "LCO_DEFAULTS", "SSB_DEFAULTS",
]

#: Defaults of the limit-cycle marching (:mod:`gustfmu.lco`): communication step and window [s],
#: time limit per airspeed [s], the relative settling tolerance; the describing function is
#: computed at the sweep's airspeeds and at ``df_refinement`` times as many evenly between them.
#: Here, light on imports, for the command line's parser.
LCO_DEFAULTS: dict[str, float] = {"dt": 2e-3, "window": 2.0, "time_limit": 60.0, "tolerance": 1e-3,
                                  "df_refinement": 2}

#: Defaults of worst-case's stochastic search (``--search ssb``, :func:`gustfmu.worst_case.ssb_search`): the
#: records, their length [s] and the seed; their RMS gust velocity is the design intensity
#: (:data:`gustfmu.worst_case.DESIGN_INTENSITY`). Here, light on imports, for the command line's parser.
SSB_DEFAULTS: dict[str, float] = {"records": 10, "record_length": 60.0, "seed": 0}

#: Every name ``--set`` accepts: the section/flow parameters, then the gust's.
ALL_PARAMETER_NAMES: tuple[str, ...] = tuple(PARAMETER_INFO) + tuple(GUST_PARAMETER_INFO)

#: The freeplay half-width [rad]: a parameter of the freeplay FMU, not of the linear section.
FREEPLAY_NAME = "beta_freeplay"


@dataclass(frozen=True)
class NamedCase:
    """A named configuration (``--case NAME``): ``--set`` values, and the freeplay where a command models it.

    Attributes
    ----------
    name : str
    description : str
        Where the values come from.
    values : dict of str to float
        ``--set`` names (SI) and their values.
    beta_freeplay : float
        Freeplay half-width [rad] of the hinge spring (``|beta - beta_c| <= beta_freeplay`` free).
    """

    name: str
    description: str
    values: dict[str, float]
    beta_freeplay: float


#: Conner et al. (1997), as public code citing it gives them: the springs K_h [N/m^2], K_alpha, K_beta [N],
#: converted below to this package's uncoupled frequencies, each with the inertia its degree of freedom has in
#: eq (18), and the inertias [kg/m, kg m].
_CONNER_SPRINGS = {"K_h": 2818.8, "K_alpha": 37.34, "K_beta": 3.9}
_CONNER_MASSES = {"m_T": 3.39298, "I_alpha": 0.01347, "I_beta": 0.0003264}

CONNER1997 = NamedCase(
    "conner1997",
    "The typical section with control-surface freeplay of Conner, Tang, Dowell & Virgin, \"Nonlinear behavior "
    "of a typical airfoil section with control surface freeplay\", J. Fluids Struct. 11 (1997), the benchmark of "
    "every freeplay study (linear flutter speed 23.9 m/s). The paper's own table was not reachable here: the "
    "values are those of public code that names Conner et al. as its source (as quoted in gustfmu's issue 20), "
    "not checked against the paper. Conner's elastic axis a = -0.5 is this package's `e`, his hinge line "
    "c = 0.5 this package's `a` (both in half-chords aft of mid-chord). The springs K_h, K_alpha, K_beta are "
    "converted to omega_h = sqrt(K_h / m_T) (the plunge spring carries the plunge mass m_T, the section with "
    "its supports), omega_alpha = sqrt(K_alpha / I_alpha) and omega_beta = sqrt(K_beta / I_beta).",
    {  # every value: Conner et al. (1997) as public code citing it gives it (the description)
        "b": 0.127,  # half-chord [m]
        "e": -0.5,  # elastic axis (Conner's a)
        "a": 0.5,  # hinge line (Conner's c)
        "m": 1.5666,  # section mass [kg/m]
        "m_T": _CONNER_MASSES["m_T"],  # plunge mass, with the supports [kg/m]
        "I_alpha": _CONNER_MASSES["I_alpha"],  # [kg m]
        "I_beta": _CONNER_MASSES["I_beta"],  # [kg m]
        "S_alpha": 0.08587,  # [kg]
        "S_beta": 0.00395,  # [kg]
        "omega_h": math.sqrt(_CONNER_SPRINGS["K_h"] / _CONNER_MASSES["m_T"]),  # 28.82 rad/s
        "omega_alpha": math.sqrt(_CONNER_SPRINGS["K_alpha"] / _CONNER_MASSES["I_alpha"]),  # 52.65 rad/s
        "omega_beta": math.sqrt(_CONNER_SPRINGS["K_beta"] / _CONNER_MASSES["I_beta"]),  # 109.3 rad/s
        "zeta_h": 0.0113,  # damping ratios of the uncoupled modes
        "zeta_alpha": 0.01626,
        "zeta_beta": 0.0115,
        "rho": 1.225,  # [kg/m^3]
    },
    math.radians(2.12),  # freeplay half-width 2.12 deg
)

#: The named cases of ``--case``.
CASES: dict[str, NamedCase] = {CONNER1997.name: CONNER1997}


def _check_name(name: str) -> None:
    if name not in ALL_PARAMETER_NAMES:
        raise ValueError(f"unknown parameter {name!r}; valid names: {', '.join(ALL_PARAMETER_NAMES)}")


def parse_number(name: str, text: str) -> float:
    """``text`` as a number; Python's digit separators (``1_0``) are not numbers here."""
    try:
        if "_" in text:
            raise ValueError
        return float(text)
    except ValueError:
        raise ValueError(f"`{name}`: {text!r} is not a number") from None


def parse_settings(
    items: Iterable[str], known_names: bool = True, case: str | None = None, freeplay: bool = False
) -> dict[str, float]:
    """``["U=30", "omega_beta=50"]`` -> ``{"U": 30.0, "omega_beta": 50.0}``, on top of a named case.

    Parameters
    ----------
    items : iterable of str
        ``NAME=VALUE`` settings; a later one wins.
    known_names : bool
        False accepts any name (the parameters of an FMU the project does not know; the
        FMU session checks them).
    case : str, optional
        A name of :data:`CASES`: its values come first, ``items`` are applied on top.
    freeplay : bool
        The command models freeplay: :data:`FREEPLAY_NAME` is a valid name, and the case's
        freeplay is one of the values (a linear command leaves it out, as a case's freeplay
        does not apply to it). With ``known_names=False`` the case's freeplay is included too.

    Raises
    ------
    ValueError
        For an unknown case, an item without ``=``, an unknown name (the message lists the
        valid ones) or a value that is not a number.

    Examples
    --------
    >>> parse_settings(["U=30", "L=500"])
    {'U': 30.0, 'L': 500.0}
    >>> parse_settings(["U=12"], case="conner1997")["U"], parse_settings([], case="conner1997")["b"]
    (12.0, 0.127)
    """
    out: dict[str, float] = {}
    if case is not None:
        if case not in CASES:
            raise ValueError(f"unknown case {case!r}; the named cases are {', '.join(CASES)}")
        out.update(CASES[case].values)
        if freeplay or not known_names:
            out[FREEPLAY_NAME] = CASES[case].beta_freeplay
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep:
            raise ValueError(f"setting {item!r} is not of the form NAME=VALUE")
        if known_names and not (freeplay and name == FREEPLAY_NAME):
            _check_name(name)
        out[name] = parse_number(name, value.strip())
    return out


def apply_settings(
    settings: dict[str, float],
    params: SectionParameters | None = None,
    gust: GustParameters | None = None,
) -> tuple[SectionParameters, GustParameters]:
    """Apply parsed settings to the section and gust parameters (validated)."""
    params = SectionParameters() if params is None else params
    gust = GustParameters() if gust is None else gust
    section = {k: v for k, v in settings.items() if k in PARAMETER_INFO}
    gust_changes = {k: v for k, v in settings.items() if k in GUST_PARAMETER_INFO}
    return params.replace(**section), gust.replace(**gust_changes)


def parse_sweep(text: str) -> tuple[str, np.ndarray]:
    """``"omega_beta=5:120:5"`` -> ``("omega_beta", array([5, 10, ..., 120]))`` (STOP included).

    Examples
    --------
    >>> name, values = parse_sweep("omega_beta=5:20:5")
    >>> name, values.tolist()
    ('omega_beta', [5.0, 10.0, 15.0, 20.0])
    """
    name, sep, spec = text.partition("=")
    name = name.strip()
    parts = spec.split(":")
    if not sep or len(parts) != 3:
        raise ValueError(f"sweep {text!r} is not of the form NAME=START:STOP:STEP")
    _check_name(name)
    start, stop, step = (parse_number(name, part) for part in parts)
    for label, value in (("START", start), ("STOP", stop)):
        if not np.isfinite(value):
            raise ValueError(f"sweep of `{name}`: {label} = {value!r} must be finite")
    if not (np.isfinite(step) and step > 0):
        raise ValueError(f"sweep of `{name}`: STEP = {step!r} must be finite and > 0")
    if not stop >= start:
        raise ValueError(f"sweep of `{name}`: STOP = {stop!r} must be >= START = {start!r}")
    points = float(np.floor((stop - start) / step + 1e-9) + 1)
    count = int(check_limit("flutter_sweep_points", points, "--sweep points"))
    return name, start + step * np.arange(count)
