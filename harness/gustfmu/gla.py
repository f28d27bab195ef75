r"""Gust-load alleviation: open loop against closed loop, through co-simulation of two FMUs.

For a controller (:mod:`gustfmu.controller_file`) and a flight point
(:func:`gustfmu.loads.flight_point`), :func:`run_gla` reports for the open section
and for the closed loop (:mod:`gustfmu_physics.gla`):

* the flutter speed (the closed loop's with the controller fixed while ``U`` varies);
* ``A_bar`` of every output (continuous turbulence, CS-25.341(b), unit RMS), from the
  continuous models;
* the MFT worst case of every output: the matched excitation is designed on the
  **sampled-data** loop that the co-simulation runs (the ``consistent`` von Karman
  prefilter, its output handed over as exact step averages, then the section, or the
  section and the controller under the Jacobi master), which is exact for held inputs
  (:mod:`gustfmu_physics.discrete_mft`); the peak is run through the FMU(s) and must
  equal that loop's ``K`` to 1e-9, or the analysis fails;
* the CS-25.341(a) discrete-gust maxima ``max |y|`` of the loads over the ``H`` grid at
  the design gust velocity (the response is linear: the gust of the other sign gives
  ``-y``), by the exact sampled-data loops, and the largest ``beta_c`` and ``beta``
  they call for (the actuator's limits);
* the reductions in per cent, closed against open; ``null`` with the reason where either
  loop is unstable (an unstable loop carries only its instability, never a number that
  looks like a result);
* the control surface against its actuator's limits: the largest ``|beta|`` and
  ``|d beta / dt|`` over the discrete gusts beside ``beta_limit`` and ``beta_rate_limit``
  (:data:`GLA_RUN_DEFAULTS`), with a warning where the closed loop asks for more;
* the largest induced gust angle and pitch over the discrete gusts against the linear
  aerodynamics' limit (:func:`gustfmu_physics.model.linear_validity`), with a warning beyond it.

The closed loop runs in two masters: the fmpy Jacobi master and OSP libcosim from the
SSP file (:mod:`gustfmu.cosim`); their deviations from the exact sampled-data loop and
from each other are reported for the MFT gust of ``M_alpha``. A closed loop that is
unstable at the flight point is reported (its flutter speed and unstable mode) and not
simulated. The convergence of the sampled-data closed loop to the continuous one is
reported for three steps: ``dt``, ``dt/2``, ``dt/4``.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gustfmu_contract.section import fmu_start_values
from gustfmu_physics.discrete_mft import energy_horizon, matched_excitation, sampled_sigma
from gustfmu_physics.dof import DEGREES_OF_FREEDOM, FLAP, GUST_INPUT
from gustfmu_physics.flight_point import FlightPoint
from gustfmu_physics.flutter import find_flutter
from gustfmu_physics.gla import COMMAND, closed_loop, jacobi_loop
from gustfmu_physics.lti import DiscreteStateSpace, StateSpace, held_discretisation, settling_time
from gustfmu_physics.model import INPUT_INFO, OUTPUT_INFO, build_model, linear_validity
from gustfmu_physics.parameters import ACTUATOR_LIMITS, GustParameters, check_limit
from gustfmu_physics.regulations import H_RANGE, TURBULENCE_SCALE
from gustfmu_physics.turbulence import turbulence_covariance
from gustfmu_physics.vonkarman import sampled_prefilter

from .cosim import Component, cosimulate, cosimulate_libcosim, write_ssp
from .document_keys import document_units
from .fmu_run import FmuSession, SelfCheckError
from .loads import discrete_gust_history

__all__ = ["GLA_RUN_DEFAULTS", "LOADS", "LoopResult", "GlaResult", "run_gla"]

#: Defaults: the communication step [s], the captured energy of each MFT excitation,
#: the H grid, the self-check tolerance of the MFT peaks, and the actuator's limits
#: (:data:`gustfmu_physics.parameters.ACTUATOR_LIMITS`).
GLA_RUN_DEFAULTS: dict[str, float] = {"dt": 5e-3, "energy_fraction": 0.999, "H_points": 20, "mft_rtol": 1e-9,
                                      "max_steps": 200_000, **ACTUATOR_LIMITS}
#: The loads whose discrete-gust maxima and reductions are reported.
LOADS: tuple[str, ...] = tuple(d.load for d in DEGREES_OF_FREEDOM)
#: The gust whose time histories and co-simulation deviations are reported.
FIGURE_OUTPUT = "M_alpha"

Progress = Callable[[str], None]


@dataclass
class LoopResult:
    """One loop: ``"open"`` (the section) or ``"closed"`` (section and controller).

    Attributes
    ----------
    stable : bool
        At the flight point.
    unstable_mode : str or None
        The eigenvalue with the largest real part, where not stable.
    flutter_speed : float or None
        [m/s]; None where none is found below the search limit.
    flutter : str
        The flutter search in plain words.
    A_bar : dict
        Per unit RMS gust velocity (continuous).
    mft_K, mft_peak, mft_t_peak : dict
        The sampled-data loop's ``K``, the co-simulated peak and its time [s], per unit RMS.
    discrete_max, discrete_H : dict
        ``max |y|`` over the CS-25.341(a) gusts of the loads and its ``H`` [m].
    beta_c_max, beta_max : float
        Largest ``|beta_c|`` and ``|beta|`` over those gusts [rad].
    beta_rate_max : float
        Largest ``|d beta / dt|`` over those gusts [rad/s].
    linear_validity : dict or None
        The largest gust angle and pitch over those gusts against the linear aerodynamics'
        limit (:func:`gustfmu_physics.model.linear_validity`).
    histories : dict
        ``"mft"`` and ``"discrete"``: time histories of the gusts of :data:`FIGURE_OUTPUT`.
    """

    stable: bool
    unstable_mode: str | None
    flutter_speed: float | None
    flutter: str
    A_bar: dict[str, float] = field(default_factory=dict)
    mft_K: dict[str, float] = field(default_factory=dict)
    mft_peak: dict[str, float] = field(default_factory=dict)
    mft_t_peak: dict[str, float] = field(default_factory=dict)
    discrete_max: dict[str, float] = field(default_factory=dict)
    discrete_H: dict[str, float] = field(default_factory=dict)
    beta_c_max: float | None = None
    beta_max: float | None = None
    beta_rate_max: float | None = None
    linear_validity: dict[str, Any] | None = None
    histories: dict[str, dict[str, np.ndarray]] = field(default_factory=dict, repr=False)

    def to_json(self) -> dict[str, Any]:
        """The JSON form (without the histories); what an unstable loop did not compute is ``null``."""
        computed = {"A_bar": self.A_bar, "mft_K": self.mft_K, "mft_peak": self.mft_peak, "mft_t_peak": self.mft_t_peak,
                    "discrete_max": self.discrete_max, "discrete_H": self.discrete_H}
        if not self.stable:  # an unstable loop has no response: its instability is the result
            computed = dict.fromkeys(computed)
        return {"stable": self.stable, "unstable_mode": self.unstable_mode, "flutter_speed": self.flutter_speed,
                "flutter": self.flutter, **computed, "beta_c_max": self.beta_c_max, "beta_max": self.beta_max,
                "beta_rate_max": self.beta_rate_max, "linear_validity": self.linear_validity}


@dataclass
class GlaResult:
    """Open loop beside closed loop (module notes); :meth:`to_json` is the one schema."""

    point: FlightPoint
    dt: float
    open: LoopResult
    closed: LoopResult
    cosim: dict[str, float | None]
    controller: dict[str, Any]
    convergence: list[dict[str, Any]]
    files: dict[str, str]
    beta_limit: float = GLA_RUN_DEFAULTS["beta_limit"]
    beta_rate_limit: float = GLA_RUN_DEFAULTS["beta_rate_limit"]

    @property
    def reduction_note(self) -> str | None:
        """Why there are no reductions (an unstable loop), or None."""
        unstable = [f"the {name} loop is unstable ({loop.unstable_mode})"
                    for name, loop in (("open", self.open), ("closed", self.closed)) if not loop.stable]
        return "; ".join(unstable) + ": no reductions" if unstable else None

    @property
    def reduction_percent(self) -> dict[str, dict[str, float]] | None:
        """``100 (1 - closed / open)`` of ``A_bar`` and the discrete maxima of the loads; None
        where either loop is unstable (:attr:`reduction_note`)."""
        if self.reduction_note is not None:
            return None
        out: dict[str, dict[str, float]] = {}
        for key in ("A_bar", "discrete_max", "mft_peak"):
            o, c = getattr(self.open, key), getattr(self.closed, key)
            out[key] = {y: 100.0 * (1.0 - c[y] / o[y]) for y in LOADS if y in o and y in c}
        return out

    @property
    def actuator(self) -> dict[str, dict[str, Any]]:
        """The flap's largest deflection and rate over the discrete gusts beside the limits, per loop."""
        def entry(largest: float | None, limit: float) -> dict[str, Any]:
            return {"largest": largest, "limit": limit, "exceeded": None if largest is None else bool(largest > limit)}

        return {name: {"beta": entry(loop.beta_max, self.beta_limit),
                       "beta_rate": entry(loop.beta_rate_max, self.beta_rate_limit)}
                for name, loop in (("open", self.open), ("closed", self.closed))}

    @property
    def warnings(self) -> list[str]:
        """What a user must be told: the closed loop asks more of the flap than its actuator gives;
        a loop's discrete gusts reach beyond the linear aerodynamics."""
        said = [f"{name} loop: {loop.linear_validity['warning']}" for name, loop in (("open", self.open),
                ("closed", self.closed)) if loop.linear_validity and loop.linear_validity["warning"]]
        for what, unit in (("beta", "rad"), ("beta_rate", "rad/s")):
            a = self.actuator["closed"][what]
            if a["exceeded"]:
                said.append(f"the closed loop's largest |{what}| over the discrete gusts is {a['largest']:.4g} {unit}, "
                            f"beyond the limit {a['limit']:.4g} {unit} (--{what.replace('_', '-')}-limit): the linear "
                            "results assume an actuator that can follow")
        return said

    def to_json(self) -> dict[str, Any]:
        """``{"open", "closed", "cosim", "controller", "reduction_percent", "convergence", ...}``."""
        return {"open": self.open.to_json(), "closed": self.closed.to_json(), "cosim": self.cosim,
                "controller": self.controller, "reduction_percent": self.reduction_percent,
                "reduction_note": self.reduction_note, "actuator": self.actuator, "warnings": self.warnings,
                "convergence": self.convergence, "dt": self.dt, "altitude": self.point.altitude,
                "F_g": self.point.F_g, "U_sigma": self.point.U_sigma, "flight_point": self.point.to_json(),
                "units": document_units("gla", {**{y: OUTPUT_INFO[y][0] for y in (*LOADS, FLAP.name)},
                                                COMMAND: INPUT_INFO[COMMAND][0]}),
                "parameters": self.point.params.as_dict(),
                "files": self.files}


def _quiet(_: str) -> None:
    pass


def _describe_mode(A: np.ndarray) -> str:
    ev = np.linalg.eigvals(A)
    lam = ev[int(np.argmax(ev.real))]
    text = f"eigenvalue {lam.real:.6g} {'+' if lam.imag >= 0 else '-'} {abs(lam.imag):.6g}i 1/s"
    if lam.real > 0:
        text += f" ({abs(lam.imag) / (2 * np.pi):.4g} Hz, amplitude doubling in {np.log(2) / lam.real:.4g} s)"
    return text


def _relative_deviation(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> float:
    """Largest ``max |a - b| / max |b|`` over the outputs both hold."""
    return max(float(np.max(np.abs(a[n] - b[n])) / max(np.max(np.abs(b[n])), 1e-300)) for n in a if n in b)


def _sampled_loop(section: StateSpace, controller: StateSpace | None, dt: float) -> DiscreteStateSpace:
    if controller is None:
        return held_discretisation(section.select(inputs=GUST_INPUT), dt)
    return jacobi_loop([section, controller], dt)


def _cascade(loop: DiscreteStateSpace, U: float) -> tuple[DiscreteStateSpace, DiscreteStateSpace]:
    prefilter = sampled_prefilter(U, loop.dt, GustParameters(L=TURBULENCE_SCALE, sigma_g=1.0))
    return prefilter, loop.series(prefilter)


def _loop_result(point: FlightPoint, controller: StateSpace | None, dt: float, fraction: float, H_points: int,
                 run: Callable[[np.ndarray, tuple[str, ...]], dict[str, np.ndarray]], progress: Progress,
                 label: str, max_steps: int) -> tuple[LoopResult, DiscreteStateSpace | None]:
    params = point.params
    section = build_model(params, point.options)
    continuous = section.select(inputs=GUST_INPUT) if controller is None else closed_loop(section, controller)
    flutter = find_flutter(params, point.options, controller=controller)
    stable = bool(np.max(continuous.eigenvalues.real) < 0.0)
    result = LoopResult(stable, None if stable else _describe_mode(continuous.A), flutter.flutter_speed,
                        flutter.describe())
    if not stable:
        return result, None
    names = continuous.output_names
    cov = turbulence_covariance(continuous, params.U)
    result.A_bar = {n: float(np.sqrt(cov[i, i])) for i, n in enumerate(names)}

    loop = _sampled_loop(section, controller, dt)
    if loop.spectral_radius >= 1.0:  # the co-simulation's one-step delay can destabilise a stable loop
        result.stable = False
        result.unstable_mode = (f"the sampled-data loop at dt = {dt:g} s is unstable (spectral radius "
                                f"{loop.spectral_radius:.6g}): the co-simulation's one-step delay; use a smaller step")
        return result, None
    prefilter, cascade = _cascade(loop, params.U)
    for i, y in enumerate(names):
        N = energy_horizon(cascade, y, fraction, max_steps)
        mft = matched_excitation(cascade.impulse_response(N)[:, i], dt)
        gust = prefilter.simulate(mft.u)[:, 0]
        out = run(gust, names)
        result.mft_K[y], result.mft_peak[y], result.mft_t_peak[y] = mft.K, float(out[y][N]), mft.t_peak
        if abs(out[y][N] - mft.K) > GLA_RUN_DEFAULTS["mft_rtol"] * mft.K:
            raise SelfCheckError(f"{label} loop: the co-simulated MFT peak of {y} is {out[y][N]:.12g}, the "
                                    f"sampled-data loop's K is {mft.K:.12g} (tolerance {GLA_RUN_DEFAULTS['mft_rtol']:g})")
        if y == FIGURE_OUTPUT:
            result.histories["mft"] = {"time": np.arange(N + 1) * dt, GUST_INPUT: np.append(gust, 0.0), **out}
        progress(f"{label} loop: MFT of {y} ({i + 1}/{len(names)}), peak {mft.K:.6g}")

    settle = settling_time(continuous)
    best: dict[str, tuple[float, float, dict[str, np.ndarray]]] = {}
    beta_c = beta = beta_rate = alpha = gust_ratio = 0.0
    for H in np.linspace(*H_RANGE, int(H_points)):
        gust = discrete_gust_history(point, float(H), 1.0, dt, settle)
        o = loop.simulate(gust)
        histories = dict(zip(loop.output_names, o.T))
        for y in LOADS:
            value = float(np.max(np.abs(histories[y])))
            if y not in best or value > best[y][0]:
                best[y] = (value, float(H), {"time": np.arange(1, gust.size + 1) * dt, GUST_INPUT: gust, **histories})
        beta = max(beta, float(np.max(np.abs(histories[FLAP.name]))))
        beta_rate = max(beta_rate, float(np.max(np.abs(histories[FLAP.rate]))))
        alpha = max(alpha, float(np.max(np.abs(histories["alpha"]))))
        gust_ratio = max(gust_ratio, float(np.max(np.abs(gust))) / params.U)
        beta_c = max(beta_c, float(np.max(np.abs(histories[COMMAND])))) if COMMAND in histories else 0.0
    result.discrete_max = {y: v[0] for y, v in best.items()}
    result.discrete_H = {y: v[1] for y, v in best.items()}
    result.histories["discrete"] = best[FIGURE_OUTPUT][2]
    result.beta_c_max, result.beta_max, result.beta_rate_max = beta_c, beta, beta_rate
    result.linear_validity = linear_validity(gust_ratio, alpha)
    progress(f"{label} loop: {int(H_points)} discrete gusts")
    return result, loop


def _convergence(point: FlightPoint, controller: StateSpace, loop: DiscreteStateSpace, fraction: float,
                 A_bar: dict[str, float], max_steps: int) -> list[dict[str, Any]]:
    """The sampled-data closed loop at ``loop``'s step and at half and a quarter of it."""
    section = build_model(point.params, point.options)
    rows = []
    for step in (loop.dt, loop.dt / 2, loop.dt / 4):
        sampled = loop if step == loop.dt else jacobi_loop([section, controller], step)
        _, cascade = _cascade(sampled, point.params.U)
        sigma = {y: sampled_sigma(cascade, y) for y in (*LOADS, COMMAND)}
        K = {}
        for y in (*LOADS, COMMAND):
            N = energy_horizon(cascade, y, fraction, 4 * max_steps)
            K[y] = matched_excitation(cascade.impulse_response(N)[:, cascade.output_names.index(y)], step).K
        rows.append({"dt": step, "A_bar_sampled": sigma, "mft_K": K,
                     "A_bar_deviation": {y: sigma[y] / A_bar[y] - 1.0 for y in sigma}})
    return rows


def run_gla(
    point: FlightPoint,
    controller: StateSpace,
    section_fmu: Path,
    controller_fmu: Path,
    out: Path | None = None,
    dt: float = GLA_RUN_DEFAULTS["dt"],
    energy_fraction: float = GLA_RUN_DEFAULTS["energy_fraction"],
    H_points: int = int(GLA_RUN_DEFAULTS["H_points"]),
    libcosim: bool = True,
    controller_summary: str = "",
    progress: Progress = _quiet,
    beta_limit: float = GLA_RUN_DEFAULTS["beta_limit"],
    beta_rate_limit: float = GLA_RUN_DEFAULTS["beta_rate_limit"],
) -> GlaResult:
    """Open loop against closed loop at ``point`` (module notes).

    Parameters
    ----------
    point : FlightPoint
    controller : StateSpace
        Sensors in, ``beta_c`` out.
    section_fmu : path
        The section FMU (pythonfmu or native) of ``point``'s configuration.
    controller_fmu : path
        ``controller``'s FMU (:func:`gustfmu.fmu_provider.controller_fmu`; in ``out`` when
        ``out`` is given: the results name it there).
    out : path, optional
        Folder for the SSP file (default a temporary folder).
    dt : float
        The communication step [s].
    energy_fraction : float
        Of each MFT excitation.
    H_points : int
        The discrete gusts' ``H`` grid.
    libcosim : bool
        Also run the closed loop in OSP libcosim from the SSP file.
    controller_summary : str
        Where the controller comes from (for the results).
    progress : callable
        Receives one line per finished step.
    beta_limit, beta_rate_limit : float
        The actuator's deflection [rad] and rate [rad/s] limits the results are checked against.

    Raises
    ------
    SelfCheckError
        If a co-simulated MFT peak is not the sampled-data loop's ``K``.
    """
    if not (np.isfinite(dt) and 0.0 < dt <= 0.05):
        raise ValueError(f"`dt` = {dt!r} must be in (0, 0.05] s")
    check_limit("H_points", H_points, "--H-points")
    for name, value in (("beta_limit", beta_limit), ("beta_rate_limit", beta_rate_limit)):
        if not (np.isfinite(value) and value > 0.0):
            raise ValueError(f"`{name}` = {value!r} must be finite and > 0")
    max_steps = int(GLA_RUN_DEFAULTS["max_steps"])
    start = fmu_start_values(point.params, point.options)
    with tempfile.TemporaryDirectory(prefix="gustfmu_gla_") as tmp:
        folder = Path(tmp) if out is None else Path(out)
        components = [Component("section", Path(section_fmu), start), Component("controller", Path(controller_fmu), {})]

        def open_run(gust: np.ndarray, names: tuple[str, ...]) -> dict[str, np.ndarray]:
            with FmuSession(section_fmu, outputs=names) as session:
                return dict(session.simulate({GUST_INPUT: gust}, dt, start).outputs)

        def closed_run(gust: np.ndarray, names: tuple[str, ...]) -> dict[str, np.ndarray]:
            return cosimulate(components, {GUST_INPUT: gust}, dt, record=names).outputs

        opened, _ = _loop_result(point, None, dt, energy_fraction, H_points, open_run, progress, "open", max_steps)
        closed, loop = _loop_result(point, controller, dt, energy_fraction, H_points, closed_run, progress, "closed",
                                    max_steps)
        cosim: dict[str, float | None] = {"fmpy_vs_exact": None, "libcosim_vs_exact": None, "fmpy_vs_libcosim": None}
        convergence: list[dict[str, Any]] = []
        files: dict[str, str] = {}
        if loop is not None:
            history = closed.histories["mft"]
            gust = history[GUST_INPUT][:-1]
            fmpy_run = {n: history[n][1:] for n in loop.output_names}
            exact = dict(zip(loop.output_names, loop.simulate(gust).T))
            cosim["fmpy_vs_exact"] = _relative_deviation(fmpy_run, exact)
            ssp = write_ssp(folder / "gla.ssp", components, dt, gust.size * dt)
            if out is not None:
                files = {"controller_fmu": Path(controller_fmu).name, "ssp": ssp.name}
            if libcosim:
                section_names = [n for n in loop.output_names if n != COMMAND]
                lib = cosimulate_libcosim(ssp, {GUST_INPUT: ("section", gust)}, dt,
                                          {"section": section_names, "controller": [COMMAND]}).outputs
                lib = {n: v[1:] for n, v in lib.items()}
                cosim["libcosim_vs_exact"] = _relative_deviation(lib, exact)
                cosim["fmpy_vs_libcosim"] = _relative_deviation(fmpy_run, lib)
                progress("closed loop: libcosim run from the SSP file")
            convergence = _convergence(point, controller, loop, energy_fraction, closed.A_bar, max_steps)
    info = {"inputs": list(controller.input_names), "outputs": list(controller.output_names),
            "states": controller.n_states, "summary": controller_summary}
    return GlaResult(point, dt, opened, closed, cosim, info, convergence, files, beta_limit, beta_rate_limit)
