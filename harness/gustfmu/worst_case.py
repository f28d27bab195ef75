r"""Worst-case gust for any FMU: matched filter theory through a black box, and searches for nonlinear ones.

The analysis knows nothing of the FMU's insides. It needs a co-simulation FMU (FMI 2.0
or 3.0) with a Real input, and it holds that input over each communication step (as
every co-simulation master does). For a linear FMU, a pulse of height ``a`` over the
first step then gives the exact sampled impulse response ``g_k = o_k / a``: the outputs
read at the end of each step. Matched filter theory needs nothing else
(:mod:`gustfmu_physics.discrete_mft`).

1. **Length.** At the starting step the impulse response is measured over a doubling
   duration until the energy beyond it, estimated as the square of its last half's share
   (an exponential decay loses as much again), is below :data:`WORST_CASE_DEFAULTS`
   ``tail`` (the slowest mode has decayed).
2. **Step.** The step is halved until ``sigma`` of every output (the ``consistent`` von
   Karman prefilter of the airspeed ahead of the FMU, step-averaged, :mod:`gustfmu.gla`)
   agrees with the previous step's to ``step_rtol`` after Richardson's estimate of its
   error (``sigma`` converges as ``dt^2``): the step follows the response, not a fixed
   number.
3. **Linearity.** Scaling (``r(2 u) = 2 r(u)``) and superposition
   (``r(u_1 + u_2) = r(u_1) + r(u_2)``) on two test inputs, a seeded band-limited random
   gust of RMS ``a`` and the identification pulse, to ``linearity_rtol`` of the largest
   response.
4. **Design and check.** The cascade's impulse response is the convolution of the
   prefilter's and the FMU's; the matched excitation of each output
   (:func:`~gustfmu_physics.discrete_mft.matched_excitation`), turned into a gust by the
   prefilter, runs through the FMU, whose output at the end of the excitation must equal
   the designed ``K`` to ``peak_rtol``, or the analysis fails.

A **nonlinear** FMU fails step 3; the exact MFT is then refused, and two searches are
offered that need no formula:

* ``mfb`` (matched-filter-based, after Scott, Pototzky and Perry, NASA TM-109010, 1993):
  the matched gust designed on the small-amplitude impulse response is scaled through a
  range of intensities (its energy at each design intensity), and the largest nonlinear
  response per unit intensity is the worst case;
* ``ssb`` (stochastic simulation): seeded records of von Karman turbulence of the given
  intensity, and the statistics of their peaks.

Both compare the nonlinear response with the linear prediction at the same energy:
``s K`` for the matched gust of intensity ``s``, ``s sigma`` for the RMS of turbulence.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import read_model_description

from gustfmu_physics.discrete_mft import matched_excitation
from gustfmu_physics.identification import cascade_impulse, cascade_statistics, richardson
from gustfmu_physics.lti import DiscreteStateSpace
from gustfmu_physics.vonkarman import sampled_prefilter

from .fmu_run import MAX_COMMUNICATION_STEPS, FmuSession

__all__ = ["WORST_CASE_DEFAULTS", "NonlinearFmuError", "OutputWorstCase", "WorstCaseResult", "SearchResult",
           "BlackBox", "worst_case", "mfb_search", "ssb_search"]

#: Defaults of the black-box analysis (module notes).
WORST_CASE_DEFAULTS: dict[str, float] = {
    "dt_start": 0.01, "duration_start": 20.0, "tail": 1e-9, "step_rtol": 5e-4, "dt_min": 1e-4,
    "linearity_rtol": 1e-9, "peak_rtol": 1e-6, "energy_fraction": 0.999, "amplitude": 1.0,
    "max_doublings": 8,
}

Progress = Callable[[str], None]


def _quiet(_: str) -> None:
    pass


class NonlinearFmuError(ValueError):
    """The FMU fails the linearity check: the exact MFT does not apply (use a search)."""


class BlackBox:
    """An FMU seen only through one Real input and some Real outputs, held over each step.

    Parameters
    ----------
    fmu : path
    input : str
    outputs : sequence of str
    start_values : dict
        Parameters set before each run.
    """

    def __init__(self, fmu: str | Path, input: str, outputs: Sequence[str], start_values: dict[str, float]) -> None:
        self.fmu = Path(fmu)
        md = read_model_description(str(self.fmu))
        variables = {v.name: v for v in md.modelVariables}
        real = ("Real", "Float64")
        inputs = [v.name for v in md.modelVariables if v.causality == "input" and v.type in real]
        if input not in inputs:
            raise ValueError(f"`--input` {input!r} is not a Real input of {self.fmu.name}; it has "
                             f"{', '.join(inputs) or 'none'}")
        for name in outputs:
            if name not in variables or variables[name].causality != "output" or variables[name].type not in real:
                valid = [v.name for v in md.modelVariables if v.causality == "output" and v.type in real]
                raise ValueError(f"`--output` {name!r} is not a Real output of {self.fmu.name}; it has {', '.join(valid)}")
        self.input, self.outputs, self.start_values = input, tuple(outputs), dict(start_values)
        self.variables = variables
        self.runs = 0
        self.steps = 0
        self._session = FmuSession(self.fmu, outputs=self.outputs)

    def run(self, u: np.ndarray, dt: float) -> np.ndarray:
        """Outputs ``o_k`` at the end of each step (shape (N, outputs)) for ``u_k`` held over step ``k``."""
        if u.size > MAX_COMMUNICATION_STEPS:
            raise ValueError(f"a run of {u.size} steps exceeds the limit of {MAX_COMMUNICATION_STEPS}: "
                             "raise --dt or shorten --duration")
        result = self._session.simulate({self.input: u}, dt, self.start_values)
        self.runs += 1
        self.steps += u.size
        return np.column_stack([result.outputs[n][1:] for n in self.outputs])

    def close(self) -> None:
        """Free the FMU."""
        self._session.close()

    def __enter__(self) -> BlackBox:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class OutputWorstCase:
    """The matched-filter worst case of one output (unit RMS gust velocity)."""

    sigma: float
    K: float
    peak: float
    t_peak: float
    excitation: np.ndarray = field(repr=False)
    gust: np.ndarray = field(repr=False)
    response: np.ndarray = field(repr=False)


@dataclass
class SearchResult:
    """A nonlinear search: ``mfb`` or ``ssb`` (module notes), per output."""

    method: str
    table: dict[str, Any]


@dataclass
class WorstCaseResult:
    """Result of :func:`worst_case`; :meth:`to_json` is the one schema."""

    linear: bool
    dt: float
    duration: float
    impulse_response_length: int
    U: float
    outputs: dict[str, OutputWorstCase]
    checks: dict[str, Any]
    runs: int
    steps: int
    search: SearchResult | None = None

    def to_json(self) -> dict[str, Any]:
        """``{"linear", "sigma", "K", "peak", "t_peak", "dt", "impulse_response_length", "checks", ...}``
        (``sigma``, ``K``, ``peak``, ``t_peak`` by output)."""
        per = {key: {y: getattr(o, key) for y, o in self.outputs.items()} for key in ("sigma", "K", "peak", "t_peak")}
        doc: dict[str, Any] = {"linear": self.linear, **per, "dt": self.dt, "duration": self.duration,
                               "impulse_response_length": self.impulse_response_length, "U": self.U,
                               "checks": self.checks, "fmu_runs": self.runs, "fmu_steps": self.steps}
        if self.search is not None:
            doc["search"] = {"method": self.search.method, **self.search.table}
        return doc


def _impulse(box: BlackBox, dt: float, duration: float, amplitude: float) -> np.ndarray:
    u = np.zeros(int(round(duration / dt)))
    u[0] = amplitude
    return box.run(u, dt) / amplitude


def _test_gust(count: int, dt: float, amplitude: float) -> np.ndarray:
    """A seeded band-limited random gust of RMS ``amplitude`` over the first fifth of the record."""
    rng = np.random.default_rng(20260101)
    n = max(count // 5, 2)
    width = max(int(round(0.05 / dt)), 1)
    raw = np.convolve(rng.standard_normal(n), np.ones(width) / width, "same")
    out = np.zeros(count)
    out[:n] = amplitude * raw / np.sqrt(np.mean(raw * raw))
    return out


def _airspeed(box: BlackBox, U: float | None) -> float:
    if U is not None:
        if not (np.isfinite(U) and U > 0):
            raise ValueError(f"`--U` = {U!r} must be finite and > 0 [m/s]")
        return float(U)
    if "U" in box.start_values:
        return float(box.start_values["U"])
    variable = box.variables.get("U")  # a parameter, or a constant frozen into the FMU
    if variable is not None and variable.start is not None and variable.type in ("Real", "Float64"):
        return float(variable.start)
    raise ValueError(f"{box.fmu.name} has no variable `U`: give the airspeed that scales the prefilter with --U")


def worst_case(
    fmu: str | Path,
    input: str,
    outputs: Sequence[str],
    start_values: dict[str, float] | None = None,
    U: float | None = None,
    dt: float | None = None,
    duration: float | None = None,
    amplitude: float = WORST_CASE_DEFAULTS["amplitude"],
    energy_fraction: float = WORST_CASE_DEFAULTS["energy_fraction"],
    search: str | None = None,
    search_options: dict[str, Any] | None = None,
    progress: Progress = _quiet,
) -> WorstCaseResult:
    """The worst-case gust of ``outputs`` of any FMU (module notes).

    Parameters
    ----------
    fmu : path
    input : str
        The gust input [m/s].
    outputs : sequence of str
    start_values : dict, optional
        FMU parameters.
    U : float, optional
        Airspeed of the prefilter [m/s] (default the FMU's ``U``).
    dt : float, optional
        Communication step (default: chosen from the response, module notes).
    duration : float, optional
        Length of the impulse response [s] (default: measured).
    amplitude : float
        Height of the identification pulse and RMS of the test gust, in the input's unit.
    energy_fraction : float
        Of each matched excitation.
    search : {"mfb", "ssb"}, optional
        For a nonlinear FMU (it runs for a linear one too).
    search_options : dict, optional
        :func:`mfb_search` / :func:`ssb_search` keyword arguments.

    Raises
    ------
    NonlinearFmuError
        If the FMU is not linear and no ``search`` is given.
    RuntimeError
        If an FMU's peak is not the designed ``K`` (a self-check).
    """
    d = WORST_CASE_DEFAULTS
    if not (np.isfinite(amplitude) and amplitude > 0):
        raise ValueError(f"`--amplitude` = {amplitude!r} must be finite and > 0")
    if not 0.0 < energy_fraction < 1.0:
        raise ValueError(f"`--energy-fraction` = {energy_fraction!r} must be in (0, 1)")
    if search not in (None, "mfb", "ssb"):
        raise ValueError(f"`--search` = {search!r} must be 'mfb' or 'ssb'")
    for name, value in (("--dt", dt), ("--duration", duration)):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise ValueError(f"`{name}` = {value!r} must be finite and > 0 [s]")
    checks: dict[str, Any] = {"tolerances": {"linearity": d["linearity_rtol"], "peak_vs_K": d["peak_rtol"],
                                             "step": d["step_rtol"], "tail": d["tail"]}}
    with BlackBox(fmu, input, outputs, start_values or {}) as box:
        U = _airspeed(box, U)
        # 1. the length, at a coarse step
        probe = d["dt_start"] if dt is None else dt
        if duration is None:
            duration = d["duration_start"]
            for _ in range(int(d["max_doublings"])):
                g = _impulse(box, probe, duration, amplitude)
                energy = np.sum(g * g, axis=0)
                late = np.sum(g[g.shape[0] // 2:] ** 2, axis=0)
                # a decaying response loses as much again beyond the record as over its last half:
                # the energy left out is about the square of the last half's share
                tail = float(np.max(late / np.maximum(energy, 1e-300))) ** 2
                progress(f"impulse response over {duration:g} s at dt {probe:g} s: energy beyond it about {tail:.2e}")
                if tail < d["tail"]:
                    break
                duration *= 2
            else:
                raise ValueError(f"the impulse response has not decayed after {duration:g} s (about {tail:.2e} of its "
                                 "energy beyond it): the FMU is unstable or very lightly damped; give --duration")
            checks["tail_energy"] = tail
        # 2. the step
        if dt is None:
            step, previous = probe, None
            while True:
                g = _impulse(box, step, duration, amplitude)
                sigma = cascade_statistics(cascade_impulse(sampled_prefilter(U, step), g), step).A_bar
                if previous is not None:
                    error = float(np.max(richardson(previous, sigma)[1]))
                    progress(f"dt {step:g} s: sigma changed by {3 * error:.2e} from dt {2 * step:g} s")
                    if error < d["step_rtol"]:
                        checks["step"] = {"dt": step, "estimated_sigma_error": error}
                        break
                if step / 2 < d["dt_min"]:
                    raise ValueError(f"sigma has not converged at dt = {step:g} s (limit {d['dt_min']:g} s): give --dt")
                previous, step = sigma, step / 2
            dt = step
        else:
            g = _impulse(box, dt, duration, amplitude)
        # 3. linearity
        count = g.shape[0]
        pulse = np.zeros(count)
        pulse[0] = amplitude
        test = _test_gust(count, dt, amplitude)
        r_test, r_double = box.run(test, dt), box.run(2.0 * test, dt)
        r_sum = box.run(test + pulse, dt)
        scale = np.maximum(np.max(np.abs(r_double), axis=0), 1e-300)
        scaling = float(np.max(np.max(np.abs(r_double - 2.0 * r_test), axis=0) / scale))
        superposition = float(np.max(np.max(np.abs(r_sum - r_test - amplitude * g), axis=0) /
                                     np.maximum(np.max(np.abs(r_sum), axis=0), 1e-300)))
        linear = scaling <= d["linearity_rtol"] and superposition <= d["linearity_rtol"]
        checks["linearity"] = {"scaling": scaling, "superposition": superposition, "passed": linear}
        progress(f"linearity: scaling {scaling:.2e}, superposition {superposition:.2e} (tolerance {d['linearity_rtol']:g})")
        if not linear and search is None:
            raise NonlinearFmuError(
                f"{box.fmu.name} is not linear (scaling deviates by {scaling:.3g}, superposition by {superposition:.3g}, "
                f"tolerance {d['linearity_rtol']:g}): the exact MFT needs a linear model; use --search mfb or --search ssb")
        # 4. design and check
        prefilter = sampled_prefilter(U, dt)
        c = cascade_impulse(prefilter, g)
        results: dict[str, OutputWorstCase] = {}
        peak_checks: dict[str, float] = {}
        for i, y in enumerate(box.outputs):
            energy = np.cumsum(c[:, i] ** 2)
            N = int(np.searchsorted(energy, energy_fraction * energy[-1]) + 1)
            mft = matched_excitation(c[:N, i], dt)
            gust = prefilter.simulate(mft.u)[:, 0]
            response = box.run(gust, dt)[:, i]
            peak = float(response[N - 1])
            sigma_y = float(np.sqrt(energy[-1] / dt))
            results[y] = OutputWorstCase(sigma_y, mft.K, peak, mft.t_peak, mft.u, gust, response)
            peak_checks[y] = abs(peak - mft.K) / mft.K
            progress(f"{y}: sigma {sigma_y:.6g}, K {mft.K:.6g}, FMU peak {peak:.6g} at {mft.t_peak:g} s")
        checks["peak_vs_K"] = peak_checks
        if linear:
            bad = {y: v for y, v in peak_checks.items() if v > d["peak_rtol"]}
            if bad:
                raise RuntimeError(f"self-check failed: the FMU's peak differs from the designed K by {bad} "
                                   f"(tolerance {d['peak_rtol']:g})")
        result = WorstCaseResult(linear, float(dt), float(duration), count, U, results, checks, 0, 0)
        if search == "mfb":
            result.search = mfb_search(box, result, **(search_options or {}))
        elif search == "ssb":
            result.search = ssb_search(box, result, prefilter, **(search_options or {}))
        result.runs, result.steps = box.runs, box.steps
    return result


def mfb_search(box: BlackBox, result: WorstCaseResult, levels: Sequence[float] | None = None) -> SearchResult:
    """The matched-filter-based 1-D search: each output's matched gust at the intensities ``levels`` [m/s].

    Returns, per output, the largest ``|y|`` at each level, its ratio to the linear prediction
    ``s K`` at the same energy, and the worst case per unit intensity.
    """
    levels = np.geomspace(0.1, 10.0, 9) if levels is None else np.asarray(levels, dtype=float)
    if levels.ndim != 1 or levels.size == 0 or not np.all(np.isfinite(levels) & (levels > 0)):
        raise ValueError(f"`levels` = {levels!r} must be finite intensities > 0 [m/s]")
    table: dict[str, Any] = {"levels": levels.tolist(), "outputs": {}}
    for i, (y, o) in enumerate(result.outputs.items()):
        peaks = [float(np.max(np.abs(box.run(s * o.gust, result.dt)[:, i]))) for s in levels]
        ratio = [p / (s * o.K) for p, s in zip(peaks, levels)]
        worst = int(np.argmax(ratio))
        table["outputs"][y] = {"peak": peaks, "ratio_to_linear": ratio, "worst_level": float(levels[worst]),
                               "worst_peak_per_unit_intensity": peaks[worst] / float(levels[worst]),
                               "linear_K": o.K}
    return SearchResult("mfb", table)


def ssb_search(box: BlackBox, result: WorstCaseResult, prefilter: DiscreteStateSpace, records: int = 10,
               record_length: float = 60.0, intensity: float = 1.0, seed: int = 0, percentile: float = 99.0) -> SearchResult:
    """Stochastic simulation: ``records`` seeded von Karman records of RMS ``intensity`` [m/s] and
    ``record_length`` [s]; per output the largest peak, the ``percentile`` of ``|y|``, the RMS and
    the peak-to-RMS ratio, beside the linear ``intensity * sigma``."""
    if records < 1 or not (np.isfinite(record_length) and record_length > 0) or not (intensity > 0):
        raise ValueError(f"`records` = {records!r} (>= 1), `record_length` = {record_length!r} s and "
                         f"`intensity` = {intensity!r} m/s (> 0) are needed")
    count = int(round(record_length / result.dt))
    rng = np.random.default_rng(seed)
    runs = []
    for _ in range(records):
        white = rng.standard_normal(count) / np.sqrt(result.dt)  # unit intensity, held
        runs.append(box.run(intensity * prefilter.simulate(white)[:, 0], result.dt))
    table: dict[str, Any] = {"records": records, "record_length": record_length, "intensity": intensity,
                             "seed": seed, "outputs": {}}
    for i, (y, o) in enumerate(result.outputs.items()):
        values = np.concatenate([r[:, i] for r in runs])
        rms = float(np.sqrt(np.mean(values * values)))
        peak = float(np.max(np.abs(values)))
        table["outputs"][y] = {"largest_peak": peak, f"percentile_{percentile:g}": float(np.percentile(np.abs(values), percentile)),
                               "rms": rms, "peak_to_rms": peak / rms if rms > 0 else None,
                               "linear_rms": intensity * o.sigma, "rms_ratio_to_linear": rms / (intensity * o.sigma),
                               "linear_mft_peak": intensity * o.K, "peak_ratio_to_linear_mft": peak / (intensity * o.K)}
    return SearchResult("ssb", table)
