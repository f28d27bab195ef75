r"""One name and one unit per quantity in the commands' JSON documents, and the deprecated keys.

Every JSON document a command prints or writes (``--json``, ``loads.json``, ``gla.json``,
``worst_case.json``, ``lco.json``, the paper job's ``results.json``) carries a ``units`` map
(:func:`document_units`) and, for one release, the deprecated keys of :data:`DEPRECATED_KEYS`
beside their canonical ones (:func:`with_deprecated_keys`, the one place that writes them).

Names
-----
* ``A_bar``: the RMS response per unit RMS gust velocity, CS-25.341(b)'s A-bar, in every
  document (``loads``, ``gla``, the sweep's columns, ``mft``; ``worst-case``'s ``sigma``
  before). ``mft``'s ``sigma_hy`` is not that quantity but ``A_bar sigma_g``: the RMS response
  at the gust model's ``sigma_g`` (the paper's sigma_{h_v} of eq 17), the bound of ``K`` and
  of the FMU's peak, which are at ``sigma_g`` too. It keeps its name (and equals ``A_bar`` at
  the default ``sigma_g`` = 1 m/s only); an alias carries the canonical number, and
  ``sigma_hy`` could not.
* Times: the paper's nomenclature has "arbitrary time shift t_0, tau_0": ``t`` is physical
  time and ``tau = U t / b`` reduced time. So ``t0`` (the shift of eq 4) and ``t_peak`` are
  seconds in every document and convention, as ``loads``' and ``worst-case``'s ``t_peak``.
  ``tau0`` and ``tau_peak`` are the reduced times of the ``paper`` convention, whose working
  time they are (its ``tau0`` = 80 is the paper's). Under ``consistent`` the working time is
  seconds and ``tau0``, ``tau_peak`` held seconds: there they are deprecated aliases of
  ``t0`` and ``t_peak``.
* ``F_g``: ``flight_point``'s; ``loads``' top-level ``Fg`` is its deprecated alias.

Units
-----
A unit is a string: SI (``m``, ``rad``, ``N/m``, ``m/s TAS``), ``1`` for a ratio or a count,
``output unit`` for the unit of the output a value belongs to (``units["outputs"]`` gives
each output's unit, as the FMU declares it), ``tau`` for reduced time. The map *covers* a
number of the document at the key path ``k1, ..., kn`` (list indices left out) when
:func:`unit_of` finds its unit: first in the scopes on the path (``units[k]`` a map, for the
path below ``k``: ``flight_point``, ``parameters``, a convention of ``results.json``, the
deepest scope first), then, from ``kn`` up, the first ``k`` with a string ``units[k]``.
``units["outputs"]`` is no scope. Booleans, strings and nulls are not numbers.

The tables below are the one place of every unit: the physics' tables for the parameters, the
gust model and the flight point, the FMU's model description (or the contract's
:data:`~gustfmu_physics.model.OUTPUT_INFO`) for the outputs, and :data:`_DOCUMENT_UNITS` for
each document's own values.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from gustfmu_physics.dof import DEGREES_OF_FREEDOM
from gustfmu_physics.flight_point import FLIGHT_POINT_UNITS
from gustfmu_physics.model import OUTPUT_INFO
from gustfmu_physics.parameters import GUST_PARAMETER_INFO, PARAMETER_INFO

__all__ = ["DeprecatedKey", "DEPRECATED_KEYS", "DOCUMENTS", "with_deprecated_keys", "document_units", "unit_of",
           "numbers", "uncovered"]


@dataclass(frozen=True)
class DeprecatedKey:
    """A key kept one release beside its canonical key, carrying the same number.

    Attributes
    ----------
    document : str
        The document (:data:`_DOCUMENT_UNITS`' names).
    old, new : str
        The deprecated key and its canonical key (a path ``a.b`` names a key of a sub-document).
    convention : str or None
        Only in the documents of this convention (None: in all).
    """

    document: str
    old: str
    new: str
    convention: str | None = None


#: Every deprecated key (module notes); the README's "Deprecated keys" table lists the same rows.
DEPRECATED_KEYS: tuple[DeprecatedKey, ...] = (
    DeprecatedKey("loads", "Fg", "flight_point.F_g"),
    DeprecatedKey("mft", "tau0", "t0", "consistent"),
    DeprecatedKey("mft", "tau_peak", "t_peak", "consistent"),
    DeprecatedKey("one-minus-cosine", "tau_peak", "t_peak", "consistent"),
    DeprecatedKey("worst-case", "sigma", "A_bar"),
    DeprecatedKey("paper mft", "tau0", "t0", "consistent"),
    DeprecatedKey("paper mft", "tau_peak", "t_peak", "consistent"),
    DeprecatedKey("paper one-minus-cosine", "tau_peak", "t_peak", "consistent"),
    DeprecatedKey("paper energy row", "tau0", "t0", "consistent"),
    DeprecatedKey("paper energy row", "tau_peak", "t_peak", "consistent"),
)


def _get(doc: Mapping[str, Any], path: str) -> Any:
    for key in path.split("."):
        doc = doc[key]
    return doc


def with_deprecated_keys(document: str, doc: dict[str, Any], convention: str | None = None) -> dict[str, Any]:
    """``doc`` with the deprecated keys of ``document`` (:data:`DEPRECATED_KEYS`) beside their canonical
    keys, each carrying the canonical key's value; ``convention`` the document's."""
    for d in DEPRECATED_KEYS:
        if d.document == document and d.convention in (None, convention):
            doc[d.old] = _get(doc, d.new)
    return doc


# ----------------------------------------------------------------------------- units
#: Per unit RMS gust velocity (true airspeed).
_PER_GUST = "output unit per m/s TAS"
#: The identification's checks (:func:`gustfmu.identification.identify`): relative deviations
#: and tolerances, the linearity records' length.
_CHECKS = {"checks": {"record": "s", "tolerances": "1", "linearity": "1", "reference_linearity": "1",
                      "tail_energy": "1", "peak_vs_K": "1", "step": {"dt": "s", "estimated_sigma_error": "1"},
                      "realization": {"order": "1", "dt": "s", "record": "s", "error": "1"}}}
#: The discrete gusts' largest gust angle and pitch (:func:`gustfmu_physics.model.linear_validity`).
_VALIDITY = {"linear_validity": {"gust_angle_max": "rad", "alpha_max": "rad", "limit": "rad"}}
#: The degrees of freedom and their rates, as the contract declares them (:data:`~gustfmu_physics.model.OUTPUT_INFO`).
_MOTIONS = {name: OUTPUT_INFO[name][0] for d in DEGREES_OF_FREEDOM for name in (d.name, d.rate)}
#: Values of every document that has them, under the same name.
_COMMON: dict[str, Any] = {
    "t0": "s", "t_peak": "s", "t_max": "s", "t_min": "s", "dt": "s", "duration": "s", "elapsed_seconds": "s",
    "H": "m", "H_max": "m", "H_min": "m", "altitude": "m", "rho": "kg/m^3", "F_g": "1",
    "U": "m/s TAS", "U_ds": "m/s TAS", "U_sigma": "m/s TAS", "flutter_speed": "m/s TAS",
    "flutter_frequency": "rad/s", "omega": "rad/s", "energy": "J/m", "energy_fraction": "1", "dof": "1",
    "fmu_runs": "1", "fmu_steps": "1", "max_runs": "1", "impulse_response_length": "1",
}
#: The shared part of ``mft`` and ``one-minus-cosine``: the gust energy's root ``R`` (eq 45) and
#: the working time (:attr:`gustfmu_physics.conventions.Convention.time_unit`).
_STUDY = {"R": "m/s time_unit^0.5", "tau0": "time_unit", "tau_peak": "time_unit"}
#: Each document's own values (module notes): where a name's unit depends on the document.
_DOCUMENT_UNITS: dict[str, dict[str, Any]] = {
    "flutter": {"mode": {"h_over_b": "1", "alpha": "rad", "beta": "rad"},
                "search": "m/s TAS"},
    "frequency-response": {"H": "output unit per input unit", "phase_deg": "deg",
                           "H_peaks": "[rad/s, output unit per input unit]",
                           "GH": "output unit per unit-intensity white noise",
                           "GH_peaks": "[rad/s, output unit per unit-intensity white noise]"},
    "mft": {"A_bar": _PER_GUST, "sigma_hy": "output unit", "K": "output unit", "peak": "output unit", **_STUDY},
    "one-minus-cosine": {"peak": "output unit", "peak_per_unit_x_prime": "output unit", "x_prime_energy": "1",
                         "peak_velocity": "m/s TAS", "peak_gust_velocity": "m/s TAS", "n": "chords",
                         "n_tuned": "chords", **_STUDY},
    "loads": {"A_bar": _PER_GUST, "A_bar_exact_spectrum": _PER_GUST, "N0": "1/s", "design": "output unit",
              "correlation": "1", "estimated_error": "1", "max": "output unit", "min": "output unit",
              "peak": _PER_GUST, "K": _PER_GUST, "correlated": _PER_GUST, "mft_peak": _PER_GUST,
              "fmu_check": {"dt": "s", "K": _PER_GUST, "fmu_peak": _PER_GUST},
              "identification_runs": "1", "identification_steps": "1", **_CHECKS, **_VALIDITY},
    "gla": {"A_bar": _PER_GUST, "mft_K": _PER_GUST, "mft_peak": _PER_GUST, "mft_t_peak": "s",
            "discrete_max": "output unit", "discrete_H": "m", "beta_c_max": "rad", "beta_max": "rad",
            "beta_rate_max": "rad/s", "reduction_percent": "%", "cosim": "1", "controller": {"states": "1"},
            "actuator": {"beta": "rad", "beta_rate": "rad/s"},
            "convergence": {"A_bar_sampled": _PER_GUST, "mft_K": _PER_GUST, "A_bar_deviation": "1"}, **_VALIDITY},
    "worst-case": {"A_bar": _PER_GUST, "K": _PER_GUST, "peak": _PER_GUST, "planned_runs": "1", **_CHECKS,
                   "search": {"levels": "m/s TAS", "design_intensity": "m/s TAS", "intensity": "m/s TAS",
                              "record_length": "s", "records": "1", "seed": "1", "runs": "1", "steps": "1",
                              "peak": "output unit", "ratio_to_linear": "1", "worst_level": "m/s TAS",
                              "worst_peak_per_unit_intensity": _PER_GUST, "linear_K": _PER_GUST,
                              "largest_peak": "output unit", "percentile_99": "output unit", "rms": "output unit",
                              "peak_to_rms": "1", "linear_rms": "output unit", "rms_ratio_to_linear": "1",
                              "linear_mft_peak": "output unit", "peak_ratio_to_linear_mft": "1",
                              "linear_rms_same_records": "output unit", "rms_ratio_to_linear_same_records": "1",
                              "linear_largest_peak_same_records": "output unit",
                              "peak_ratio_to_linear_same_records": "1"}},
    "lco": {"delta": "rad", "onset": "m/s TAS", "amplitude": _MOTIONS, "mean": _MOTIONS, "frequency": "Hz",
            "period": "1", "beta_over_delta": "1", "kappa": "1", "branch": "1", "time": "s", "steps": "1",
            "cost": {"runs": "1", "steps": "1", "seconds": "s"}},
    "controller": {"A": "1/s", "B": "state unit per input unit s", "C": "output unit per state unit",
                   "D": "output unit per input unit",
                   "design": {"weights": "1 (beta_c: 1/rad^2)", "sensor_noise": "1"}},
    # results.json: per convention the study's values (document_units), the published statements
    "paper": {
        "flutter": {"omega_beta": "rad/s", "lowest_flutter_omega_beta": "rad/s", "lowest_flutter_speed": "m/s TAS",
                    "flutter_free_above_omega_beta": "rad/s"},
        "published": {"flutter_speed_2dof": "m/s TAS", "lowest_flutter_omega_beta": "rad/s",
                      "flutter_free_above_omega_beta": "rad/s", "mft_peak": "m", "tau0": "tau", "n_tuned": "chords",
                      "energy_ratio_h": "1"},
        "conventions": {"omega_beta": "rad/s", "energy_ratio_h": "1", "n_tuned": "chords", "mft_energy": "J/m",
                        "cos_energy": "J/m", "mft_peak": "m", "cos_peak": "m", "K": "m", "sigma_hy": "m",
                        "sigma_exact_spectrum": "m", "peak": "m", "peak_per_unit_x_prime": "m",
                        "gust_energy": "m^2/s^2 time_unit", "step": "time_unit",
                        "n_sweep": {"n": "chords", "peak": "m"}},
    },
}
#: The documents of :func:`document_units`.
DOCUMENTS: tuple[str, ...] = tuple(_DOCUMENT_UNITS)


def _time(units: Any, time_unit: str) -> Any:
    """``units`` with the working time's unit for ``time_unit`` (``tau``: reduced time ``U t / b``)."""
    if isinstance(units, dict):
        return {k: _time(v, time_unit) for k, v in units.items()}
    return units.replace("time_unit", time_unit)


def document_units(document: str, outputs: Mapping[str, str] | None = None, time_unit: str | None = None,
                   **named: str) -> dict[str, Any]:
    """The ``units`` map of ``document`` (module notes).

    Parameters
    ----------
    document : str
        ``"flutter"``, ``"frequency-response"``, ``"mft"``, ``"one-minus-cosine"``, ``"loads"``, ``"gla"``,
        ``"worst-case"``, ``"lco"``, ``"controller"`` (the controller file) or ``"paper"`` (``results.json``).
    outputs : mapping, optional
        Each output's unit, as the FMU declares it (``units["outputs"]``).
    time_unit : str, optional
        The working time's unit of the study documents (``"s"`` or ``"tau"``); for ``"paper"``, its
        conventions' units are given per convention.
    named : str
        Units of further keys (a swept parameter).
    """
    own = _DOCUMENT_UNITS[document]
    if document == "paper":
        study = {**_DOCUMENT_UNITS["mft"], **_DOCUMENT_UNITS["one-minus-cosine"], **own["conventions"]}
        own = {**own, "conventions": {name: _time(study, unit)
                                      for name, unit in (("consistent", "s"), ("paper", "tau"))}}
    elif time_unit is not None:
        own = _time(own, time_unit)
    units: dict[str, Any] = {**_COMMON, **own, **named,
                             "parameters": {name: unit for name, (unit, _) in PARAMETER_INFO.items()},
                             "gust": {name: unit for name, (unit, _) in GUST_PARAMETER_INFO.items()},
                             "flight_point": dict(FLIGHT_POINT_UNITS)}
    if outputs is not None:
        units["outputs"] = dict(outputs)
    for d in DEPRECATED_KEYS:  # an alias has its canonical key's unit
        if d.document == document:
            units.setdefault(d.old, unit_of(units, tuple(d.new.split("."))))
    return units


def unit_of(units: Mapping[str, Any], path: tuple[str, ...]) -> str | None:
    """The unit that ``units`` gives the value at the key ``path`` (module notes), or None."""
    for i, key in enumerate(path):
        scope = units.get(key)
        if key != "outputs" and isinstance(scope, Mapping) and i + 1 < len(path):
            found = unit_of(scope, path[i + 1:])
            if found is not None:
                return found
    for key in reversed(path):
        unit = units.get(key)
        if isinstance(unit, str):
            return unit
    return None


def numbers(doc: Any, path: tuple[str, ...] = ()) -> Iterator[tuple[str, ...]]:
    """The key path of every number in ``doc`` (list indices left out, the ``units`` map itself too)."""
    if isinstance(doc, Mapping):
        for key, value in doc.items():
            if not (path == () and key == "units"):
                yield from numbers(value, (*path, str(key)))
    elif isinstance(doc, (list, tuple)):
        for value in doc:
            yield from numbers(value, path)
    elif isinstance(doc, (int, float)) and not isinstance(doc, bool):
        yield path


def uncovered(doc: Mapping[str, Any]) -> list[str]:
    """The key paths (``a/b/c``) of the numbers of ``doc`` that its ``units`` map does not cover."""
    units = doc["units"]
    return sorted({"/".join(p) for p in numbers(doc) if unit_of(units, p) is None})
