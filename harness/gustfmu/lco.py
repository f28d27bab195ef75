"""Limit-cycle oscillations of the section with control-surface freeplay: the bifurcation diagram through the FMU.

:func:`lco_sweep` marches the freeplay FMU in time at each airspeed of a sweep, with no input,
starting each airspeed from the last state of the one before (so that the up and the down sweeps
show hysteresis), and classifies the steady motion it settles to (:func:`classify`). Beside it the
describing-function prediction of the physics package
(:func:`gustfmu_physics.lco.describing_function`) and the linear flutter speed.

FMUs. The sweep is handed its FMUs (:class:`gustfmu.fmu_provider.SectionFmus`) and asks for the
one of each airspeed: by default (``section_fmus(choice, freeplay=True)``) the native freeplay
FMU of that airspeed, ``U`` and ``beta_freeplay`` frozen in, exported once per configuration; or
one FMU for all (``--fmu PATH``: the pythonfmu FMU, whose ``U`` and ``beta_freeplay`` are set at
initialisation).

Continuation. Each airspeed runs in an instance of its own FMU; the state moves from the instance
at one airspeed into the next (:mod:`gustfmu.section_state`: the states ``x``, whose aerodynamic
lag states are velocities in m/s, meaningful at any airspeed, and the freeplay regime, carried
through each back-end's documented serialised FMU state). The first airspeed starts at rest with
``initial`` (by state name: ``h, alpha, beta, h_dot, alpha_dot, beta_dot``) put in the same way.
One code path for both back-ends: only the reading and writing of the serialised state differ.

Settling. The motion is recorded in windows of ``window`` seconds. Each window's half
peak-to-peak amplitude of ``h, alpha, beta`` (each extreme refined by a parabola through its
three samples) is compared with the window before; the motion is steady when all three changed
by less than ``tolerance`` (0.1 %) over two successive windows, and a decay when all three shrank
by more than that over three successive windows while ``beta`` stayed inside the freeplay band
(there the section is linear, so a shrinking motion keeps shrinking), or the section is at rest.
The next airspeed continues from a decayed motion's last state, not from rest, so that an
airspeed where rest is unstable shows its limit cycle in the up sweep. After ``time_limit``
seconds, or a growing amplitude beyond ``1e3 delta`` (a divergence), the motion is ``not_settled``.

Cost. Each airspeed takes at most ``time_limit / dt`` FMU steps; the sweep at most that times the
airspeeds (both directions: twice), stated on the progress stream before it starts. The native
FMUs march a sweep some 7 times faster than the pythonfmu FMU (``bench/bench_native_step.py
--lco-only`` times one sweep on each); an instance per airspeed costs some 50 ms to open.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from gustfmu_physics.flutter import find_flutter
from gustfmu_physics.lco import DescribingFunctionPoint, describing_function
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import ModelOptions, SectionParameters

from .configuration import FREEPLAY_NAME, LCO_DEFAULTS
from .document_keys import document_units
from .fmu_provider import SectionFmus
from .fmu_run import FmuSession, check_run_length
from .section_state import SectionState, load, save

__all__ = ["LcoKind", "LcoPoint", "LcoResult", "classify", "lco_sweep"]


LcoKind = Literal["decay", "lco_symmetric", "lco_asymmetric", "lco_period_n", "not_settled"]
Direction = Literal["up", "down"]

#: The outputs recorded: the displacements and, for the phase planes, the flap rate.
RECORDED = ("h", "alpha", "beta", "beta_dot")
DISPLACEMENTS = ("h", "alpha", "beta")
#: The states ``--initial`` may set (the aerodynamic lag states start at 0).
INITIAL_NAMES = ("h", "alpha", "beta", "h_dot", "alpha_dot", "beta_dot")


@dataclass(frozen=True)
class LcoPoint:
    """The steady motion at one airspeed of a sweep.

    Attributes
    ----------
    U : float
        [m/s].
    direction : {"up", "down"}
    kind : {"decay", "lco_symmetric", "lco_asymmetric", "lco_period_n", "not_settled"}
    amplitude, mean : dict of str to float
        Half peak-to-peak and mean of ``h`` [m], ``alpha``, ``beta`` [rad] over the last window.
    frequency : float or None
        Dominant frequency [Hz]: upward crossings of ``beta``'s mean per second (None for a decay
        or fewer than two crossings).
    period : int
        Peaks of ``beta`` per repetition (1, or n of a period-n motion).
    time : float
        Simulated time at this airspeed [s].
    steps : int
        FMU steps taken at this airspeed.
    history : dict of str to ndarray
        The last window: ``time`` and the recorded outputs (for the figures; not in the JSON).
    """

    U: float
    direction: Direction
    kind: LcoKind
    amplitude: dict[str, float]
    mean: dict[str, float]
    frequency: float | None
    period: int
    time: float
    steps: int
    history: dict[str, np.ndarray] = field(repr=False, compare=False)

    def to_json(self, delta: float) -> dict:
        """The point as JSON (SI units), with ``beta_over_delta``; a non-finite value (a divergence) is null."""
        def number(value: float | None) -> float | None:
            return value if value is not None and math.isfinite(value) else None

        return {"U": self.U, "direction": self.direction, "kind": self.kind,
                "amplitude": {k: number(v) for k, v in self.amplitude.items()}, "frequency": number(self.frequency),
                "mean": {k: number(v) for k, v in self.mean.items()}, "period": self.period,
                "beta_over_delta": number(self.amplitude["beta"] / delta), "time": self.time, "steps": self.steps}


@dataclass(frozen=True)
class LcoResult:
    """The bifurcation diagram of the freeplay section (:func:`lco_sweep`).

    Attributes
    ----------
    case : str or None
        The named case (``--case``), if any.
    delta : float
        Freeplay half-width [rad].
    params : SectionParameters
    flutter_speed : float or None
        Linear flutter speed (no freeplay) [m/s].
    points : list of LcoPoint
        In the order marched.
    describing_function : list of DescribingFunctionPoint
    runs, steps : int
        FMU runs (one per airspeed) and steps taken.
    seconds : float
        Wall time of the marching, with opening each airspeed's instance (and exporting a native
        FMU not yet in the cache) [s].
    fmu_model : str
        The model identifier of the FMUs marched (``GustSectionNative`` or ``GustSection``).
    fmu_files : list of str
        The FMU files, in the order first used (one per configuration for the native FMUs).
    """

    case: str | None
    delta: float
    params: SectionParameters
    flutter_speed: float | None
    points: list[LcoPoint]
    describing_function: list[DescribingFunctionPoint]
    runs: int
    steps: int
    seconds: float
    fmu_model: str
    fmu_files: list[str]

    def onset(self, direction: Direction) -> float | None:
        """The lowest airspeed of ``direction`` with a limit cycle (any ``lco_*`` kind) [m/s]."""
        speeds = [p.U for p in self.points if p.direction == direction and p.kind.startswith("lco")]
        return min(speeds) if speeds else None

    def to_json(self) -> dict:
        """``{"case", "delta", "flutter_speed", "points", "describing_function", "fmu", ...}`` (SI units, Hz)."""
        return {
            "case": self.case,
            "delta": self.delta,
            "flutter_speed": self.flutter_speed,
            "onset": {d: self.onset(d) for d in ("up", "down") if any(p.direction == d for p in self.points)},
            "points": [p.to_json(self.delta) for p in self.points],
            "describing_function": [p.to_json() for p in self.describing_function],
            "cost": {"runs": self.runs, "steps": self.steps, "seconds": self.seconds},
            "fmu": {"model": self.fmu_model, "files": self.fmu_files},
            "parameters": self.params.as_dict(),
            "units": document_units("lco"),
        }


# ---------------------------------------------------------------------------- the analysis of a window
def _extremes(y: np.ndarray) -> tuple[float, float]:
    """The largest and smallest value of ``y``, each refined by a parabola through its neighbours."""
    out = []
    for k in (int(np.argmax(y)), int(np.argmin(y))):
        value = float(y[k])
        if 0 < k < y.size - 1:
            a, b, c = y[k - 1], y[k], y[k + 1]
            curvature = a - 2.0 * b + c
            if curvature != 0.0:
                value = float(b - 0.125 * (c - a) ** 2 / curvature)
        out.append(value)
    return out[0], out[1]


def _amplitudes(window: Mapping[str, np.ndarray]) -> dict[str, float]:
    top_bottom = {name: _extremes(window[name]) for name in DISPLACEMENTS}
    return {name: 0.5 * (hi - lo) for name, (hi, lo) in top_bottom.items()}


def _crossings(t: np.ndarray, y: np.ndarray, level: float) -> np.ndarray:
    """Times of the upward crossings of ``level`` (linear interpolation)."""
    z = y - level
    k = np.flatnonzero((z[:-1] < 0.0) & (z[1:] >= 0.0))
    return t[k] - z[k] * (t[k + 1] - t[k]) / (z[k + 1] - z[k])


def _average(t: np.ndarray, y: np.ndarray) -> float:
    """The time average of ``y`` over ``t`` (trapezoidal rule)."""
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)) / (t[-1] - t[0]))


def _peaks(y: np.ndarray) -> np.ndarray:
    """Heights of the local maxima of ``y`` (parabola-refined)."""
    k = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])) + 1
    a, b, c = y[k - 1], y[k], y[k + 1]
    curvature = a - 2.0 * b + c
    return np.where(curvature != 0.0, b - 0.125 * (c - a) ** 2 / np.where(curvature != 0.0, curvature, 1.0), b)


def classify(t: np.ndarray, window: Mapping[str, np.ndarray], delta: float,
             tolerance: float = LCO_DEFAULTS["tolerance"]) -> tuple[LcoKind, dict[str, float], dict[str, float],
                                                                    float | None, int]:
    """The kind, amplitudes, means, dominant frequency and period of a steady window of motion.

    The mean is taken over whole cycles (between the first and the last upward crossing of
    ``beta``'s mid-value). A motion whose ``beta`` peaks repeat every ``n`` > 1 peaks (to 1 % of the
    amplitude) is ``lco_period_n``; one whose ``beta`` mean is more than 1 % of its amplitude away
    from zero ``lco_asymmetric``; one whose peaks do not repeat with a period up to 8, or that
    crosses its mid-value fewer than twice, ``not_settled``.

    Returns
    -------
    (kind, amplitude, mean, frequency [Hz], period)
    """
    amplitude = _amplitudes(window)
    beta = window["beta"]
    hi, lo = _extremes(beta)
    up = _crossings(t, beta, 0.5 * (hi + lo))
    if up.size >= 2:
        inside = (t >= up[0]) & (t <= up[-1])
        mean = {name: _average(t[inside], window[name][inside]) for name in DISPLACEMENTS}
        frequency = float((up.size - 1) / (up[-1] - up[0]))
    else:
        mean = {name: float(np.mean(window[name])) for name in DISPLACEMENTS}
        frequency = None
    scale = max(amplitude["beta"], 1e-300)
    peaks = _peaks(beta)
    period = next((n for n in range(1, 9) if peaks.size > n and
                   np.max(np.abs(peaks[n:] - peaks[:-n])) <= 1e-2 * scale), 0)
    if frequency is None or period == 0:
        return "not_settled", amplitude, mean, frequency, period
    if period > 1:
        return "lco_period_n", amplitude, mean, frequency, period
    if abs(mean["beta"]) > 1e-2 * scale:
        return "lco_asymmetric", amplitude, mean, frequency, period
    return "lco_symmetric", amplitude, mean, frequency, period


# ---------------------------------------------------------------------------- one airspeed
def _march(session: FmuSession, U: float, direction: Direction, delta: float, clock: float,
           settings: Mapping[str, float]) -> LcoPoint:
    """March at one airspeed from the current state until the motion is steady, decays, or the limit."""
    dt, tolerance = settings["dt"], settings["tolerance"]
    per_window = max(int(round(settings["window"] / dt)), 8)
    limit = int(settings["time_limit"] / dt)
    zeros = {"w_G": np.zeros(per_window)}
    history: list[dict[str, float]] = []
    steps, kind = 0, None
    while True:
        run = session.advance(zeros, dt, clock)
        clock = float(run.time[-1])
        steps += per_window
        window = {name: run[name] for name in RECORDED}
        history.append(_amplitudes(window))
        amplitudes = history[-1].values()
        growing = len(history) >= 2 and history[-1]["beta"] > history[-2]["beta"]
        if not all(math.isfinite(v) for v in amplitudes) or (history[-1]["beta"] > 1e3 * delta and growing):
            kind = "not_settled"  # diverging
            break
        if not any(amplitudes):
            kind = "decay"  # at rest
            break
        if len(history) >= 3:
            last = history[-3:]
            change = [max(abs(b[n] - a[n]) / max(a[n], 1e-300) for n in DISPLACEMENTS)
                      for a, b in zip(last[:-1], last[1:])]
            if max(change) < tolerance:
                break
        if len(history) >= 4 and np.max(np.abs(window["beta"])) < delta:
            shrinking = all(b[n] < (1.0 - tolerance) * a[n] for a, b in zip(history[-4:-1], history[-3:])
                            for n in DISPLACEMENTS)
            if shrinking:
                kind = "decay"
                break
        if steps >= limit:
            kind = "not_settled"
            break
    t = run.time
    found, amplitude, mean, frequency, period = classify(t, window, delta, tolerance)
    if kind == "decay":
        frequency, period = None, 0
    kind = kind or found
    return LcoPoint(U=float(U), direction=direction, kind=kind, amplitude=amplitude, mean=mean, frequency=frequency,
                    period=period, time=steps * dt, steps=steps,
                    history={"time": t - t[0], **window})


# ---------------------------------------------------------------------------- the sweep
def lco_sweep(
    fmus: SectionFmus,
    params: SectionParameters,
    delta: float,
    speeds: Sequence[float],
    direction: Literal["up", "down", "both"] = "both",
    initial: Mapping[str, float] | None = None,
    case: str | None = None,
    settings: Mapping[str, float] | None = None,
    progress: Callable[[str], None] | None = None,
) -> LcoResult:
    """The bifurcation diagram of the freeplay section through the FMU (module notes).

    Parameters
    ----------
    fmus : SectionFmus
        The section FMUs (:func:`gustfmu.fmu_provider.section_fmus` with ``freeplay=True``): the
        native freeplay FMU of each airspeed, or one FMU with the parameters ``U`` and
        ``beta_freeplay`` (the pythonfmu FMU).
    params : SectionParameters
        The section (its ``U`` is each airspeed's).
    delta : float
        Freeplay half-width [rad], > 0.
    speeds : sequence of float
        Airspeeds [m/s], ascending; "down" marches them in reverse, "both" up then down, the down
        sweep continuing from the up sweep's last state.
    initial : mapping, optional
        The first airspeed's initial state by name (:data:`INITIAL_NAMES`; SI units). Default
        ``beta = 2 delta``, the rest at rest.
    case : str, optional
        The named case, reported.
    settings : mapping, optional
        Overrides of :data:`LCO_DEFAULTS` (``dt``, ``window``, ``time_limit``, ``tolerance``,
        ``df_refinement``).
    progress : callable, optional
        Receives one line per airspeed, and the bound of the cost first.

    Raises
    ------
    ValueError
        For a bad ``delta``, ``direction``, airspeed, initial-state name or setting, or an FMU that
        is not a section FMU with freeplay (or is frozen at another airspeed or freeplay).
    """
    say = progress or (lambda _message: None)
    options = dict(LCO_DEFAULTS)
    unknown = set(settings or {}) - set(options)
    if unknown:
        raise ValueError(f"unknown LCO setting(s) {sorted(unknown)}; valid: {', '.join(options)}")
    options.update(settings or {})
    for name in ("dt", "window", "time_limit", "tolerance"):
        if not (math.isfinite(options[name]) and options[name] > 0.0):
            raise ValueError(f"`{name}` = {options[name]!r} must be finite and > 0")
    if not (math.isfinite(delta) and delta > 0.0):
        raise ValueError(f"`beta_freeplay` = {delta!r} must be finite and > 0 [rad] for limit cycles")
    if direction not in ("up", "down", "both"):
        raise ValueError(f"`direction` = {direction!r} must be up, down or both")
    speeds = [float(U) for U in speeds]
    if not speeds or any(not (math.isfinite(U) and U > 0.0) for U in speeds):
        raise ValueError(f"the airspeeds {speeds} must be finite and > 0 m/s")
    initial = {"beta": 2.0 * delta} if initial is None else dict(initial)
    bad = set(initial) - set(INITIAL_NAMES)
    if bad:
        raise ValueError(f"unknown initial state(s) {sorted(bad)}; valid: {', '.join(INITIAL_NAMES)}")
    states = build_model(params).state_names
    x0 = np.zeros(len(states))
    for name, value in initial.items():
        x0[states.index(name)] = float(value)

    plan: list[tuple[float, Direction]] = []
    if direction in ("up", "both"):
        plan += [(U, "up") for U in speeds]
    if direction in ("down", "both"):
        plan += [(U, "down") for U in reversed(speeds)]
    per_point = check_run_length(options["time_limit"], options["dt"], "--time-limit or --dt")
    say(f"{len(plan)} airspeeds, at most {per_point} FMU steps each ({len(plan) * per_point} in all, "
        f"dt {options['dt']:g} s, time limit {options['time_limit']:g} s each)")

    flutter = find_flutter(params)
    df_speeds = np.union1d(speeds, np.linspace(min(speeds), max(speeds),
                                               max(int(options["df_refinement"]) * len(speeds), 2)))
    say(f"describing function at {df_speeds.size} airspeeds")
    prediction = describing_function(params, df_speeds)

    start = time.perf_counter()
    points: list[LcoPoint] = []
    files: list[str] = []
    clock, state, model = 0.0, SectionState(x0), ""
    for k, (U, way) in enumerate(plan):
        at_U = dataclasses.replace(params, U=U)
        fmu = fmus.section(at_U, ModelOptions(), delta)
        with FmuSession(fmu, outputs=RECORDED) as session:
            if FREEPLAY_NAME not in session.variables:
                raise ValueError(f"{fmu.name} has no parameter {FREEPLAY_NAME}: limit cycles need a freeplay section FMU")
            session.initialize({**at_U.as_dict(), FREEPLAY_NAME: delta})
            load(session, state)
            point = _march(session, U, way, delta, clock, options)
            state = save(session, len(states))
            model = session.model_description.coSimulation.modelIdentifier
        files += [str(fmu)] if str(fmu) not in files else []
        clock += point.time
        points.append(point)
        frequency = f"{point.frequency:.4g} Hz" if point.frequency is not None else "-"
        say(f"[{k + 1}/{len(plan)}] U {U:g} m/s {way} ({fmu.name}): {point.kind}, beta/delta "
            f"{point.amplitude['beta'] / delta:.4g}, {frequency}, {point.time:g} s simulated")
    return LcoResult(case=case, delta=float(delta), params=params, flutter_speed=flutter.flutter_speed, points=points,
                     describing_function=prediction, runs=len(plan), steps=sum(p.steps for p in points),
                     seconds=time.perf_counter() - start, fmu_model=model, fmu_files=files)
