r"""Worst-case gust for any FMU: matched filter theory through a black box, and searches for nonlinear ones.

The analysis knows nothing of the FMU's insides. It needs a co-simulation FMU (FMI 2.0
or 3.0) with a Real input, and it holds that input over each communication step (as
every co-simulation master does). For a linear FMU, a pulse of height ``a`` over the
first step then gives the exact sampled impulse response ``g_k = o_k / a``: the outputs
read at the end of each step. Matched filter theory needs nothing else
(:mod:`gustfmu_physics.discrete_mft`).

The sampled impulse responses come from the one identification
(:func:`gustfmu.identification.identify`: linearity on short records first, then an
exact realization of a short record, checked at the final step, and the length and the step
from its responses). Then the **design and check**: the cascade's
impulse response is the convolution of the prefilter's and the FMU's; the matched
excitation of each output (:func:`~gustfmu_physics.discrete_mft.matched_excitation`),
turned into a gust by the prefilter, runs through the FMU, whose output at the end of the
excitation must equal the designed ``K`` to ``peak_rtol``, or the analysis fails.

A **nonlinear** FMU fails the linearity check; the exact MFT is then refused, and two searches are
offered that need no formula:

* ``mfb`` (matched-filter-based, after Scott, Pototzky and Perry, NASA TM-109010, 1993):
  the matched gust designed on a linear reference is scaled through a range of intensities
  ``s`` (its energy at each design intensity), and the largest nonlinear response per unit
  intensity is the worst case (:func:`mfb_search`, whose docstring gives the default levels);
* ``ssb`` (stochastic simulation): seeded records of von Karman turbulence of the given
  intensity, and the statistics of their peaks.

Both compare the nonlinear response with the linear prediction at the same energy:
``s K`` for the matched gust of intensity ``s``, ``s A_bar`` for the RMS of turbulence.

**The linear reference of a search** must be a decaying linear system, identified within a
stated number of runs. For the section's FMUs with freeplay (the pythonfmu FMU with
``beta_freeplay`` > 0, the native freeplay FMU) it is the **linear section**, the same
configuration with ``beta_freeplay`` = 0 (:func:`gustfmu.fmu_provider.linear_reference`: the
same pythonfmu FMU, or the native FMU without freeplay). The two alternatives fail on the
freeplay section: its small-amplitude response is the section with a free flap (no hinge
spring inside the band), which at the airspeeds of interest is itself past its flutter speed
(below the linear 24.03 m/s of the Conner case, the free-flap section flutters, which is why
limit cycles exist there): an impulse response measured inside the band grows into the limit
cycle, and one measured at an amplitude large against the band decays into the band and then
into the same limit cycle. Neither decays, at any duration (measured on the Conner case at
18 m/s: with a pulse of 1 m/s over 10 ms a quarter of the energy lies beyond every doubling up to
2560 s; with 1000 m/s the share beyond grows with each doubling, 6e-5 at 20 s to 3e-3 at 160 s),
so neither can be the reference of a matched gust, and capping the length would design on a
limit cycle. The linear section is what the linear gust analysis designs on,
and the search then says what the freeplay does to that design. Any other nonlinear FMU is
identified as it is, at ``amplitude`` (its impulse response must decay within the doublings of
the identification, otherwise one line says to give ``--duration``, the cap the design is then
made within).

**Cost.** Every run is counted against one budget (``max_runs``, ``--max-runs``,
:class:`gustfmu.identification.RunBudget`). Before the first run the analysis states the most
runs it will take (:func:`planned_runs`: the identification's bound, one design check per output,
the search's runs), and refuses in one line if that exceeds the budget; each search run is one
progress line.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from gustfmu_physics.discrete_mft import matched_excitation
from gustfmu_physics.identification import convolve_held, energy_horizons
from gustfmu_physics.parameters import check_limit
from gustfmu_physics.regulations import turbulence_intensity

from .configuration import SSB_DEFAULTS
from .document_keys import document_units, with_deprecated_keys
from .file_text import file_stem, write_csv
from .fmu_provider import linear_reference
from .fmu_run import SelfCheckError, check_run_length
from .identification import (
    IDENTIFICATION_DEFAULTS,
    BlackBox,
    NonlinearFmuError,
    RunBudget,
    check_airspeed,
    check_linearity,
    covering,
    identify,
)
from .output_files import ensure_folder, write_output

__all__ = ["WORST_CASE_DEFAULTS", "DESIGN_INTENSITY", "MFB_LEVELS", "NonlinearFmuError", "OutputWorstCase",
           "WorstCaseResult", "SearchResult", "BlackBox", "planned_runs", "worst_case", "mfb_search", "ssb_search",
           "write_worst_case"]

#: Defaults of the black-box analysis (module notes; the identification's in
#: :data:`gustfmu.identification.IDENTIFICATION_DEFAULTS`): ``max_runs`` is the budget of FMU runs,
#: ``covering_rounds`` how often the impulse response is measured again to cover the matched excitations.
WORST_CASE_DEFAULTS: dict[str, float] = {"peak_rtol": 1e-6, "energy_fraction": 0.999,
                                         "amplitude": IDENTIFICATION_DEFAULTS["amplitude"], "max_runs": 200,
                                         "covering_rounds": 2}

#: The design turbulence intensity U_sigma of CS-25.341(b)(3) at sea level, F_g = 1 [m/s TAS]: the
#: largest (it holds up to 24 000 ft); a black box has no altitude. mfb's levels are scaled by it, and ssb's
#: records have it as their RMS, unless told otherwise.
DESIGN_INTENSITY = turbulence_intensity(0.0, 1.0)

#: mfb's default intensities [m/s] (:func:`mfb_search`): U_sigma times these.
MFB_LEVELS = (0.01, 0.03, 0.1, 0.3, 1.0, 2.0)

Progress = Callable[[str], None]


def _quiet(_: str) -> None:
    pass


@dataclass
class OutputWorstCase:
    """The matched-filter worst case of one output (unit RMS gust velocity): ``A_bar``, the RMS response."""

    A_bar: float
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
    #: The linear reference FMU the design was made on (None: the FMU itself).
    reference: str | None = None
    #: :func:`planned_runs`, and the budget.
    planned_runs: dict[str, int] | None = None
    max_runs: int | None = None
    #: Each output's unit, as the FMU declares it.
    output_units: dict[str, str] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """``{"linear", "A_bar", "K", "peak", "t_peak", "dt", "impulse_response_length", "checks", ...,
        "reference", "planned_runs", "max_runs", "units"}`` (``A_bar``, ``K``, ``peak``, ``t_peak`` by output:
        of the design, the linear reference's where there is one; ``sigma``, deprecated, is ``A_bar``)."""
        per = {key: {y: getattr(o, key) for y, o in self.outputs.items()} for key in ("A_bar", "K", "peak", "t_peak")}
        doc: dict[str, Any] = {"linear": self.linear, **per, "dt": self.dt, "duration": self.duration,
                               "impulse_response_length": self.impulse_response_length, "U": self.U,
                               "checks": self.checks, "fmu_runs": self.runs, "fmu_steps": self.steps,
                               "reference": self.reference, "planned_runs": self.planned_runs,
                               "max_runs": self.max_runs}
        if self.search is not None:
            doc["search"] = {"method": self.search.method, **self.search.table}
        return {**with_deprecated_keys("worst-case", doc), "units": document_units("worst-case", self.output_units)}


def _ssb_options(options: dict[str, Any]) -> dict[str, Any]:
    """ssb's options with their defaults (:data:`~gustfmu.configuration.SSB_DEFAULTS`, the design intensity)."""
    return {**SSB_DEFAULTS, "intensity": DESIGN_INTENSITY, **options}


def _search_runs(search: str | None, outputs: int, options: dict[str, Any]) -> int:
    """The runs of a search (its options checked, before any run)."""
    if search == "mfb":
        return len(_levels(options.get("levels"))) * outputs
    if search == "ssb":
        options = _ssb_options(options)
        check_limit("records", options["records"], "--records")
        check_limit("gust_velocity", options["intensity"], "--intensity")
        if int(options["seed"]) < 0:
            raise ValueError(f"`--seed` = {options['seed']!r} is out of range: it must be an integer >= 0")
        return int(options["records"])
    return 0


def planned_runs(outputs: int, dt: float | None, duration: float | None, search: str | None = None,
                 search_options: dict[str, Any] | None = None, reference: bool = False) -> dict[str, int]:
    """The most FMU runs :func:`worst_case` takes (module notes, *Cost*).

    Parameters
    ----------
    outputs : int
        The number of outputs.
    dt, duration : float, optional
        As given (None: chosen by the identification).
    search, search_options
        As :func:`worst_case`'s.
    reference : bool
        Whether the design is made on a linear reference (then the FMU's own linearity check comes first).

    Returns
    -------
    dict
        ``{"identification", "design", "search", "total"}``: the identification's bound (the
        linearity checks, the realization's record and check, the length's doublings, the step's halvings, the re-measurements that
        cover the excitations), one design check per output, the search's runs.
    """
    i = IDENTIFICATION_DEFAULTS
    linearity = 4 * (2 if reference else 1)
    length = 0 if duration is not None else int(i["max_doublings"])
    step = 2 if dt is not None else int(np.floor(np.log2(i["dt_start"] / i["dt_min"]))) + 1
    realization = 2  # its record, and its check at the final step (measured instead where either fails)
    identification = linearity + realization + length + step + 2 * int(WORST_CASE_DEFAULTS["covering_rounds"])
    searched = _search_runs(search, outputs, search_options or {})
    return {"identification": identification, "design": outputs, "search": searched,
            "total": identification + outputs + searched}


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
    max_runs: int = int(WORST_CASE_DEFAULTS["max_runs"]),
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
    max_runs : int
        The budget of FMU runs (module notes, *Cost*).

    Raises
    ------
    NonlinearFmuError
        If the FMU is not linear and no ``search`` is given.
    SelfCheckError
        If an FMU's peak is not the designed ``K``.
    ValueError
        For bad arguments, and a budget below the runs the analysis may take.
    """
    d = WORST_CASE_DEFAULTS
    options = dict(search_options or {})
    check_limit("energy_fraction", energy_fraction, "--energy-fraction")
    check_limit("pulse_amplitude", amplitude, "--amplitude")
    if U is not None:
        check_airspeed(U)
    if search not in (None, "mfb", "ssb"):
        raise ValueError(f"`--search` = {search!r} must be 'mfb' or 'ssb'")
    for name, value in (("--dt", dt), ("--duration", duration)):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise ValueError(f"`{name}` = {value!r} must be finite and > 0 [s]")
    if dt is not None:
        check_limit("communication_step", dt, "--dt")
    i = IDENTIFICATION_DEFAULTS
    probe, length = i["dt_start"] if dt is None else dt, i["duration_start"] if duration is None else duration
    if length / probe < 2:
        raise ValueError(f"`--duration` = {length!r} s must cover at least two steps of {probe:g} s (--dt)")
    check_run_length(length, probe, "--duration or --dt")
    if search == "ssb":
        options = _ssb_options(options)
        check_run_length(options["record_length"], probe, "--record-length or --dt")
    budget = RunBudget(max_runs)
    _search_runs(search, len(outputs), options)  # the search's options, before the reference is made
    reference = linear_reference(fmu, start_values or {}) if search else None
    plan = planned_runs(len(outputs), dt, duration, search, options, reference is not None)
    if plan["total"] > max_runs:
        raise ValueError(f"`--max-runs` = {max_runs} is below the {plan['total']} FMU runs the analysis may take "
                         f"({plan['identification']} identification, {plan['design']} design, {plan['search']} search)")
    what = "the FMU" if reference is None else f"its linear reference {reference[0].name} (beta_freeplay = 0)"
    remedy = None if search else "the exact MFT needs a linear model; use --search mfb or --search ssb"
    with ExitStack() as stack:
        # the FMU and its start values are checked here: a bad one is the one line, before any progress
        box = stack.enter_context(BlackBox(fmu, input, outputs, start_values or {}, budget=budget))
        progress(f"at most {plan['total']} FMU runs (budget {max_runs}): {plan['identification']} to identify {what}, "
                 f"{plan['design']} to check the design" + (f", {plan['search']} for the {search} search" if search else ""))
        design = box
        linearity = None
        if reference is not None:  # the FMU's own linearity, then the design on the linear section
            linearity = check_linearity(box, probe, amplitude, None)
            progress(f"{box.fmu.name}: linearity on {linearity['record']:g} s: scaling {linearity['scaling']:.2e}, "
                     f"superposition {linearity['superposition']:.2e}")
            design = stack.enter_context(BlackBox(reference[0], input, outputs, reference[1], budget=budget))
        ident = identify(design, U, dt, duration, amplitude, remedy, progress)
        U, dt, duration, checks = ident.U, ident.dt, ident.duration, ident.checks
        if linearity is not None:
            checks["reference_linearity"], checks["linearity"] = checks["linearity"], linearity
        linear = bool(checks["linearity"]["passed"])
        checks["tolerances"]["peak_vs_K"] = d["peak_rtol"]
        count = ident.g.shape[0]
        # design and check: the design's g must reach the end of each excitation (for a linear design,
        # whose peak must equal K; a nonlinear FMU identified as it is gives its design as it is)
        for _ in range(int(d["covering_rounds"])):
            needed = max(energy_horizons(ident.cascade(), energy_fraction))
            if not ident.linear or needed <= count:
                break
            ident = covering(ident, design, needed, amplitude, progress)
            duration, count = ident.duration, ident.g.shape[0]
        c, f = ident.cascade(), ident.prefilter_impulse()
        results: dict[str, OutputWorstCase] = {}
        peak_checks: dict[str, float] = {}
        for i, (y, N) in enumerate(zip(box.outputs, energy_horizons(c, energy_fraction))):
            energy = np.cumsum(c[:, i] ** 2)
            mft = matched_excitation(c[:N, i], dt)
            gust = convolve_held(mft.u, f, N)
            response = design.run(gust, dt)[:, i]
            peak = float(response[N - 1])
            A_bar = float(np.sqrt(energy[-1] / dt))
            results[y] = OutputWorstCase(A_bar, mft.K, peak, mft.t_peak, mft.u, gust, response)
            peak_checks[y] = abs(peak - mft.K) / mft.K
            progress(f"{y}: A_bar {A_bar:.6g}, K {mft.K:.6g}, FMU peak {peak:.6g} at {mft.t_peak:g} s")
        checks["peak_vs_K"] = peak_checks
        if ident.linear:
            bad = {y: v for y, v in peak_checks.items() if v > d["peak_rtol"]}
            if bad:
                raise SelfCheckError(f"self-check failed: the FMU's peak differs from the designed K by {bad} "
                                   f"(tolerance {d['peak_rtol']:g})")
        result = WorstCaseResult(linear, float(dt), float(duration), count, U, results, checks, 0, 0,
                                 reference=None if reference is None else reference[0].name, planned_runs=plan,
                                 max_runs=max_runs, output_units=box.units)
        if search == "mfb":
            result.search = mfb_search(box, result, progress=progress, **options)
        elif search == "ssb":
            result.search = ssb_search(box, result, f, progress=progress, impulse=ident.g, **options)
        result.runs, result.steps = budget.runs, budget.steps
    return result


def _levels(levels: Sequence[float] | None) -> np.ndarray:
    """mfb's intensities (default :data:`MFB_LEVELS` of :data:`DESIGN_INTENSITY`), checked."""
    values = DESIGN_INTENSITY * np.asarray(MFB_LEVELS) if levels is None else np.asarray(levels, dtype=float)
    if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values) & (values > 0)):
        raise ValueError(f"`--levels` = {levels!r} must be finite intensities > 0 [m/s], comma-separated")
    for value in values:
        check_limit("gust_velocity", float(value), "--levels")
    return values


def mfb_search(box: BlackBox, result: WorstCaseResult, levels: Sequence[float] | None = None,
               progress: Progress = _quiet) -> SearchResult:
    """The matched-filter-based 1-D search: each output's matched gust at the intensities ``levels`` [m/s].

    The default levels are the design intensity ``U_sigma`` (:data:`DESIGN_INTENSITY`, 27.43 m/s)
    times 0.01, 0.03, 0.1, 0.3, 1 and 2 (:data:`MFB_LEVELS`): a loads engineer wants the response at
    the design intensity itself, and the trend around it: from gusts whose response is of the
    size of the freeplay (where it matters most) through the design level to twice it (where a
    freeplay is negligible and the ratio should have come to 1, a check of the search itself).
    Six levels, one run of the matched excitation each per output.

    Returns, per output, the largest ``|y|`` at each level, its ratio to the linear prediction
    ``s K`` at the same energy, and the worst case per unit intensity; ``runs`` and ``steps``
    of the search.
    """
    levels = _levels(levels)
    table: dict[str, Any] = {"levels": levels.tolist(), "design_intensity": DESIGN_INTENSITY, "outputs": {}}
    runs, steps, total = box.runs, box.steps, levels.size * len(result.outputs)
    for i, (y, o) in enumerate(result.outputs.items()):
        peaks = []
        for s in levels:
            peaks.append(float(np.max(np.abs(box.run(s * o.gust, result.dt)[:, i]))))
            progress(f"mfb run {box.runs - runs}/{total}: {y} at {s:.4g} m/s: peak {peaks[-1]:.6g}, "
                     f"{peaks[-1] / (s * o.K):.4g} times linear")
        ratio = [p / (s * o.K) for p, s in zip(peaks, levels)]
        worst = int(np.argmax(ratio))
        table["outputs"][y] = {"peak": peaks, "ratio_to_linear": ratio, "worst_level": float(levels[worst]),
                               "worst_peak_per_unit_intensity": peaks[worst] / float(levels[worst]),
                               "linear_K": o.K}
    table.update(runs=box.runs - runs, steps=box.steps - steps)
    return SearchResult("mfb", table)


def ssb_search(box: BlackBox, result: WorstCaseResult, prefilter: np.ndarray,
               records: int = int(SSB_DEFAULTS["records"]), record_length: float = SSB_DEFAULTS["record_length"],
               intensity: float = DESIGN_INTENSITY, seed: int = int(SSB_DEFAULTS["seed"]), percentile: float = 99.0,
               progress: Progress = _quiet, impulse: np.ndarray | None = None) -> SearchResult:
    """Stochastic simulation: ``records`` seeded von Karman records of RMS ``intensity`` [m/s] (default the
    design intensity, 27.43 m/s, as mfb's levels) and ``record_length`` [s]; per output the largest peak,
    the ``percentile`` of ``|y|``, the RMS and the peak-to-RMS ratio, beside the linear ``intensity * A_bar`` (stationary) and ``intensity * K``;
    ``runs`` and ``steps`` of the search.

    ``prefilter`` is the sampled prefilter's impulse response
    (:meth:`gustfmu.identification.Identification.prefilter_impulse`). With ``impulse``, the design's
    sampled impulse responses (shape (N, outputs): the linear reference's, where there is one), the
    linear response to the same records comes by convolution, without a run, and the table adds
    ``linear_rms_same_records``, ``linear_largest_peak_same_records`` and their ratios. They are the
    fair comparison: each record starts from rest, and the prefilter's time constant ``L / U`` (42 s
    at 18 m/s) is not short against a record, so a record's RMS is below the stationary ``A_bar``
    for the linear system too.
    """
    check_limit("records", records, "--records")
    if not (np.isfinite(record_length) and record_length > 0) or not (intensity > 0):
        raise ValueError(f"`record_length` = {record_length!r} s and `intensity` = {intensity!r} m/s must be > 0")
    check_run_length(record_length, result.dt, "--record-length or --dt")
    count = int(round(record_length / result.dt))
    rng = np.random.default_rng(seed)
    runs: list[np.ndarray] = []
    linear: list[np.ndarray] = []
    first, steps = box.runs, box.steps
    for k in range(records):
        white = rng.standard_normal(count) / np.sqrt(result.dt)  # unit intensity, held
        gust = intensity * convolve_held(white, prefilter, count)
        runs.append(box.run(gust, result.dt))
        if impulse is not None:
            linear.append(convolve_held(gust, impulse, count))
        progress(f"ssb record {k + 1}/{records}: {count} steps, largest |{box.outputs[0]}| "
                 f"{float(np.max(np.abs(runs[-1][:, 0]))):.6g}")
    table: dict[str, Any] = {"records": records, "record_length": record_length, "intensity": intensity,
                             "seed": seed, "runs": box.runs - first, "steps": box.steps - steps, "outputs": {}}
    for i, (y, o) in enumerate(result.outputs.items()):
        values = np.concatenate([r[:, i] for r in runs])
        rms = float(np.sqrt(np.mean(values * values)))
        peak = float(np.max(np.abs(values)))
        row = {"largest_peak": peak, f"percentile_{percentile:g}": float(np.percentile(np.abs(values), percentile)),
               "rms": rms, "peak_to_rms": peak / rms if rms > 0 else None,
               "linear_rms": intensity * o.A_bar, "rms_ratio_to_linear": rms / (intensity * o.A_bar),
               "linear_mft_peak": intensity * o.K, "peak_ratio_to_linear_mft": peak / (intensity * o.K)}
        if linear:
            same = np.concatenate([r[:, i] for r in linear])
            same_rms, same_peak = float(np.sqrt(np.mean(same * same))), float(np.max(np.abs(same)))
            row.update(linear_rms_same_records=same_rms, rms_ratio_to_linear_same_records=rms / same_rms,
                       linear_largest_peak_same_records=same_peak, peak_ratio_to_linear_same_records=peak / same_peak)
        table["outputs"][y] = row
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
