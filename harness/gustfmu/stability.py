"""The flutter and frequency-response analyses of ``gustfmu flutter`` and ``frequency-response``.

In-process physics (:mod:`gustfmu_physics.flutter`, :mod:`gustfmu_physics.frequency`), no FMU:
each analysis returns a typed result whose ``to_json()`` is the command's JSON document (its
keys are stable, regression scripts parse them), and draws its figure (``plot``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import optimize
from scipy.signal import argrelmax

from gustfmu_physics.conventions import Convention
from gustfmu_physics.dof import DEGREES_OF_FREEDOM, degrees_of_freedom
from gustfmu_physics.flutter import FlutterResult, find_flutter, flutter_exact_theodorsen, flutter_sweep, modal_branches
from gustfmu_physics.frequency import frequency_response
from gustfmu_physics.model import INPUT_INFO, OUTPUT_INFO
from gustfmu_physics.parameters import PARAMETER_INFO, GustParameters, ModelOptions, SectionParameters

from .document_keys import document_units

__all__ = ["FlutterAnalysis", "FlutterSweepAnalysis", "FrequencyResponseAnalysis", "analyse_flutter",
           "analyse_flutter_sweep", "analyse_frequency_response", "local_peaks"]

#: The flutter mode's entries: the plunge per half-chord (as the flutter search scales it), then the angles.
_MODE_NAMES = (f"{DEGREES_OF_FREEDOM[0].name}_over_b", *(d.name for d in DEGREES_OF_FREEDOM[1:]))


def _mode_json(mode: np.ndarray | None) -> dict[str, list[float]] | None:
    if mode is None:
        return None
    return {name: [float(v.real), float(v.imag)] for name, v in zip(_MODE_NAMES, mode)}


@dataclass(frozen=True)
class FlutterAnalysis:
    """The flutter speed at one configuration, with Theodorsen's exact ``C(k)`` beside it.

    Attributes
    ----------
    result, exact : FlutterResult
        R.T. Jones' Wagner approximation; the k-method with the exact ``C(k)``.
    params, options, search
        The configuration and the search range (``U_start``, ``U_stop``, ``U_step`` [m/s]).
    """

    result: FlutterResult
    exact: FlutterResult
    params: SectionParameters
    options: ModelOptions
    search: dict[str, float]

    def to_json(self) -> dict[str, Any]:
        """The JSON document of ``gustfmu flutter --json``."""
        r = self.result
        return {
            "flutter_speed": r.flutter_speed,
            "flutter_frequency": r.flutter_frequency,
            "status": r.status,
            "message": r.describe(),
            "mode": _mode_json(r.mode),
            "exact_theodorsen": {"flutter_speed": self.exact.flutter_speed,
                                 "flutter_frequency": self.exact.flutter_frequency},
            "dof": self.options.dof,
            "search": self.search,
            "parameters": self.params.as_dict(),
            "units": document_units("flutter"),
        }

    def plot(self, path: str | Path) -> Path:
        """Fig 3b: the modes against airspeed, to 1.25 times the flutter speed (else to ``U_stop``)."""
        from .figures import plot_modal_branches, save

        top = self.result.flutter_speed * 1.25 if self.result.flutter_speed else self.search["U_stop"]
        U = np.linspace(self.search["U_start"], top, 400)
        title = f"{self.options.dof}-DOF, omega_beta = {self.params.omega_beta:g} rad/s"
        return save(plot_modal_branches(modal_branches(self.params, U, self.options), self.result, title), path)


def analyse_flutter(params: SectionParameters, options: ModelOptions, search: dict[str, float]) -> FlutterAnalysis:
    """The flutter speed of ``params`` over ``search`` (``U_start``, ``U_stop``, ``U_step``), and the exact ``C(k)``'s."""
    result = find_flutter(params, options, **search)
    return FlutterAnalysis(result, flutter_exact_theodorsen(params, options, result), params, options, dict(search))


@dataclass(frozen=True)
class FlutterSweepAnalysis:
    """The flutter speed against one section parameter ``name`` (Fig 3a)."""

    name: str
    values: np.ndarray
    results: list[FlutterResult]
    params: SectionParameters
    options: ModelOptions
    search: dict[str, float]

    def to_json(self) -> dict[str, Any]:
        """The JSON document of ``gustfmu flutter --sweep --json``."""
        return {
            self.name: self.values.tolist(),
            "flutter_speed": [r.flutter_speed for r in self.results],
            "flutter_frequency": [r.flutter_frequency for r in self.results],
            "status": [r.status for r in self.results],
            "dof": self.options.dof,
            "search": self.search,
            "parameters": self.params.as_dict(),
            "units": document_units("flutter", **{self.name: PARAMETER_INFO[self.name][0]}),
        }

    def plot(self, path: str | Path) -> Path:
        """Fig 3a, with the 2-DOF flutter speed as the reference line."""
        from .figures import plot_flutter_sweep, save

        two_dof = find_flutter(self.params, ModelOptions(dof=2), **self.search)
        return save(plot_flutter_sweep(self.name, self.values, self.results, two_dof.flutter_speed), path)


def analyse_flutter_sweep(params: SectionParameters, name: str, values: np.ndarray, options: ModelOptions,
                          search: dict[str, float]) -> FlutterSweepAnalysis:
    """The flutter speed of ``params`` with ``name`` at each of ``values``."""
    results = flutter_sweep(params, name, values, options, **search)
    return FlutterSweepAnalysis(name, values, results, params, options, dict(search))


def local_peaks(magnitude: Callable[[float], float], omega: np.ndarray, values: np.ndarray) -> list[list[float]]:
    """``[omega, value]`` of each local maximum of ``values``, refined by bounded Brent on ``magnitude(w)``."""
    peaks = []
    for i in argrelmax(values)[0]:
        res = optimize.minimize_scalar(lambda w: -magnitude(w), bounds=(omega[i - 1], omega[i + 1]), method="bounded",
                                       options={"xatol": 1e-9 * omega[i]})
        peaks.append([float(res.x), float(-res.fun)])
    return peaks


@dataclass(frozen=True)
class FrequencyResponseAnalysis:
    """``H`` of eq (41) for one input, and for the gust ``G H`` of eq (42), with their local peaks.

    Attributes
    ----------
    omega : ndarray
        [rad/s].
    input : str
        ``w_G`` or ``beta_c``.
    H : dict
        Complex responses of every output of :func:`gustfmu_physics.frequency.frequency_response`.
    H_peaks, GH_peaks : dict
        ``[omega, |value|]`` of the local maxima of the degrees of freedom; ``GH_peaks`` None
        for ``beta_c``.
    H_q, GH : ndarray or None
        The convention's gust responses (:meth:`Convention.frequency_responses`), ``w_G`` only.
    """

    omega: np.ndarray
    input: str
    H: dict[str, np.ndarray]
    H_peaks: dict[str, list[list[float]]]
    H_q: np.ndarray | None
    GH: np.ndarray | None
    GH_peaks: dict[str, list[list[float]]] | None
    convention: Convention
    options: ModelOptions
    params: SectionParameters
    gust: GustParameters

    @property
    def names(self) -> tuple[str, ...]:
        """The degrees of freedom."""
        return tuple(d.name for d in degrees_of_freedom(self.options.dof))

    @property
    def peaks(self) -> tuple[dict[str, list[list[float]]], str]:
        """The peaks the command reports, and their name: ``|G H|`` for the gust, else ``|H|``."""
        return (self.GH_peaks, "|G H|") if self.GH_peaks is not None else (self.H_peaks, "|H|")

    def to_json(self) -> dict[str, Any]:
        """The JSON document of ``gustfmu frequency-response --json``."""
        return {
            "omega": self.omega.tolist(),
            "input": self.input,
            "H": {name: np.abs(v).tolist() for name, v in self.H.items()},
            "phase_deg": {name: np.degrees(np.angle(v)).tolist() for name, v in self.H.items()},
            "H_peaks": self.H_peaks,
            "GH": None if self.GH is None else {name: np.abs(self.GH[:, j]).tolist() for j, name in enumerate(self.names)},
            "GH_peaks": self.GH_peaks,
            "convention": self.convention.name,
            "dof": self.options.dof,
            "parameters": self.params.as_dict(),
            "gust": self.gust.as_dict(),
            "units": document_units("frequency-response", {name: OUTPUT_INFO[name][0] for name in self.H},
                                    input=INPUT_INFO[self.input][0]),
        }

    def plot(self, path: str | Path) -> Path:
        """Fig 4 (the gust), or the response to ``beta_c``: magnitudes and phases, loads included."""
        from .figures import gust_response_curves, plot_frequency_response, save

        gust = self.input == "w_G"
        per = "m/s" if gust else "rad"
        loads = [n for n in ("h_ddot", "lift", "M_alpha", "M_beta") if n in self.H]
        curves = (gust_response_curves(self.H_q, self.GH) if gust
                  else {f"|{n}| [{OUTPUT_INFO[n][0]} per rad]": self.H[n] for n in self.names})
        curves.update({f"|{n}| [{OUTPUT_INFO[n][0]} per {per}]": self.H[n] for n in loads})
        phase = {n: np.degrees(np.angle(self.H[n])) for n in (*self.names, *loads)}
        title = (f"Frequency responses, {self.convention.name} convention (paper Fig. 4)" if gust
                 else "Response to the control-surface command beta_c")
        ylabel = {} if gust else {"ylabel": "magnitude per rad of beta_c (units in the legend)"}
        return save(plot_frequency_response(self.omega, curves, self.params.omega_h, title, phase=phase, **ylabel), path)


def analyse_frequency_response(params: SectionParameters, gust: GustParameters, convention: Convention, dof: int,
                               input_name: str, omega: np.ndarray) -> FrequencyResponseAnalysis:
    """The frequency responses of ``params`` to ``input_name`` (``w_G``, or ``beta_c`` with ``dof`` 3) at
    ``omega`` under ``convention``."""
    options = convention.model_options(dof=dof)
    H = frequency_response(omega, params, input_name, options)
    names = tuple(d.name for d in degrees_of_freedom(dof))
    H_peaks = {name: local_peaks(lambda w, n=name: abs(frequency_response(w, params, input_name, options)[n][0]),
                                 omega, np.abs(H[name])) for name in names}
    H_q = GH = GH_peaks = None
    if input_name == "w_G":  # the von Karman-filtered gust response of eq (42)
        H_q, GH = convention.frequency_responses(params, gust, omega, options)
        GH_peaks = {name: local_peaks(
            lambda w, j=j: abs(convention.frequency_responses(params, gust, np.array([w]), options)[1][0, j]),
            omega, np.abs(GH[:, j])) for j, name in enumerate(names)}
    return FrequencyResponseAnalysis(omega, input_name, H, H_peaks, H_q, GH, GH_peaks, convention, options, params, gust)
