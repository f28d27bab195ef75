r"""Worst-case gust for any FMU: matched filter theory through a black box, and searches for nonlinear ones.

The analysis knows nothing of the FMU's insides. It needs a co-simulation FMU (FMI 2.0
or 3.0) with a Real input, and it holds that input over each communication step (as
every co-simulation master does). For a linear FMU, a pulse of height ``a`` over the
first step then gives the exact sampled impulse response ``g_k = o_k / a``: the outputs
read at the end of each step. Matched filter theory needs nothing else
(:mod:`gustfmu_physics.discrete_mft`).

The sampled impulse responses come from the one identification
(:func:`gustfmu.identification.identify`: linearity on short records first, then the
length and the step from the response). Then the **design and check**: the cascade's
impulse response is the convolution of the prefilter's and the FMU's; the matched
excitation of each output (:func:`~gustfmu_physics.discrete_mft.matched_excitation`),
turned into a gust by the prefilter, runs through the FMU, whose output at the end of the
excitation must equal the designed ``K`` to ``peak_rtol``, or the analysis fails.

A **nonlinear** FMU fails the linearity check; the exact MFT is then refused, and two searches are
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

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from gustfmu_physics.discrete_mft import matched_excitation
from gustfmu_physics.identification import convolve_held, energy_horizons
from gustfmu_physics.parameters import check_limit

from .file_text import file_stem, write_csv
from .fmu_run import SelfCheckError, check_run_length
from .identification import IDENTIFICATION_DEFAULTS, BlackBox, NonlinearFmuError, covering, identify
from .output_files import ensure_folder, write_output

__all__ = ["WORST_CASE_DEFAULTS", "NonlinearFmuError", "OutputWorstCase", "WorstCaseResult", "SearchResult",
           "BlackBox", "worst_case", "mfb_search", "ssb_search", "write_worst_case"]

#: Defaults of the black-box analysis (module notes; the identification's in
#: :data:`gustfmu.identification.IDENTIFICATION_DEFAULTS`).
WORST_CASE_DEFAULTS: dict[str, float] = {"peak_rtol": 1e-6, "energy_fraction": 0.999,
                                         "amplitude": IDENTIFICATION_DEFAULTS["amplitude"]}

Progress = Callable[[str], None]


def _quiet(_: str) -> None:
    pass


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
    SelfCheckError
        If an FMU's peak is not the designed ``K``.
    """
    d = WORST_CASE_DEFAULTS
    if not 0.0 < energy_fraction < 1.0:
        raise ValueError(f"`--energy-fraction` = {energy_fraction!r} must be in (0, 1)")
    if search not in (None, "mfb", "ssb"):
        raise ValueError(f"`--search` = {search!r} must be 'mfb' or 'ssb'")
    for name, value in (("--dt", dt), ("--duration", duration)):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise ValueError(f"`{name}` = {value!r} must be finite and > 0 [s]")
    if dt is not None:
        check_limit("worst_case_dt", dt, "--dt")
    i = IDENTIFICATION_DEFAULTS
    probe, length = i["dt_start"] if dt is None else dt, i["duration_start"] if duration is None else duration
    if length / probe < 2:
        raise ValueError(f"`--duration` = {length!r} s must cover at least two steps of {probe:g} s (--dt)")
    check_run_length(length, probe, "--duration or --dt")
    if search == "ssb":
        options = search_options or {}
        check_limit("records", options.get("records", 10), "--records")
        check_run_length(options.get("record_length", 60.0), probe, "--record-length or --dt")
    remedy = None if search else "the exact MFT needs a linear model; use --search mfb or --search ssb"
    with BlackBox(fmu, input, outputs, start_values or {}) as box:
        ident = identify(box, U, dt, duration, amplitude, remedy, progress)
        U, dt, duration, linear, checks = ident.U, ident.dt, ident.duration, ident.linear, ident.checks
        checks["tolerances"]["peak_vs_K"] = d["peak_rtol"]
        count = ident.g.shape[0]
        # design and check: the FMU's g must reach the end of each excitation (for a linear FMU, whose peak
        # must equal K; a nonlinear one's search takes the design as it is)
        while linear and max(energy_horizons(ident.cascade(), energy_fraction)) > count:
            ident = covering(ident, box, max(energy_horizons(ident.cascade(), energy_fraction)), amplitude, progress)
            duration, count = ident.duration, ident.g.shape[0]
        c, f = ident.cascade(), ident.prefilter_impulse()
        results: dict[str, OutputWorstCase] = {}
        peak_checks: dict[str, float] = {}
        for i, (y, N) in enumerate(zip(box.outputs, energy_horizons(c, energy_fraction))):
            energy = np.cumsum(c[:, i] ** 2)
            mft = matched_excitation(c[:N, i], dt)
            gust = convolve_held(mft.u, f, N)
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
                raise SelfCheckError(f"self-check failed: the FMU's peak differs from the designed K by {bad} "
                                   f"(tolerance {d['peak_rtol']:g})")
        result = WorstCaseResult(linear, float(dt), float(duration), count, U, results, checks, 0, 0)
        if search == "mfb":
            result.search = mfb_search(box, result, **(search_options or {}))
        elif search == "ssb":
            result.search = ssb_search(box, result, f, **(search_options or {}))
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


def ssb_search(box: BlackBox, result: WorstCaseResult, prefilter: np.ndarray, records: int = 10,
               record_length: float = 60.0, intensity: float = 1.0, seed: int = 0, percentile: float = 99.0) -> SearchResult:
    """Stochastic simulation: ``records`` seeded von Karman records of RMS ``intensity`` [m/s] and
    ``record_length`` [s]; per output the largest peak, the ``percentile`` of ``|y|``, the RMS and
    the peak-to-RMS ratio, beside the linear ``intensity * sigma``. ``prefilter`` is the sampled
    prefilter's impulse response (:meth:`gustfmu.identification.Identification.prefilter_impulse`)."""
    check_limit("records", records, "--records")
    if not (np.isfinite(record_length) and record_length > 0) or not (intensity > 0):
        raise ValueError(f"`record_length` = {record_length!r} s and `intensity` = {intensity!r} m/s must be > 0")
    check_run_length(record_length, result.dt, "--record-length or --dt")
    count = int(round(record_length / result.dt))
    rng = np.random.default_rng(seed)
    runs = []
    for _ in range(records):
        white = rng.standard_normal(count) / np.sqrt(result.dt)  # unit intensity, held
        runs.append(box.run(intensity * convolve_held(white, prefilter, count), result.dt))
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


def write_worst_case(result: WorstCaseResult, input: str, folder: str | Path) -> list[Path]:
    """Write ``worst_case.json`` and, per output ``y``, ``gust_<y>.csv`` (columns ``time``, the
    excitation and the gust ``input``) into ``folder``; returns the paths.

    The output's name enters the file name through :func:`gustfmu.file_text.file_stem`: an
    FMU's name such as ``../x`` or ``a/b`` stays one file in ``folder``.
    """
    folder = ensure_folder(folder)
    paths = []
    for y, o in result.outputs.items():
        rows = ((k * result.dt, e, w) for k, (e, w) in enumerate(zip(o.excitation, o.gust)))
        paths.append(write_csv(folder / f"gust_{file_stem(y)}.csv", ["time", "excitation", input], rows))
    return [write_output(folder / "worst_case.json", json.dumps(result.to_json(), indent=1)), *paths]
