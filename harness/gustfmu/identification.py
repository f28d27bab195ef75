r"""One identification of any FMU: its sampled impulse responses to the gust input, linearity checked first.

The FMU is a black box (:class:`BlackBox`): a co-simulation FMU (FMI 2.0 or 3.0) with a
Real input, held over each communication step as every co-simulation master holds it.
For a linear FMU a pulse of height ``a`` over the first step gives the exact sampled
impulse response ``g_k = o_k / a`` of every output, and with it the response to any
held input (:mod:`gustfmu_physics.identification`). :func:`identify` measures it, in
this order:

1. **Linearity**, on short records (:data:`IDENTIFICATION_DEFAULTS` ``linearity_record``
   seconds at the starting step): scaling, ``r(2 u) = 2 r(u)``, then superposition,
   ``r(u + p) = r(u) + r(p)``, for a seeded band-limited random gust ``u`` of RMS ``a``
   and the pulse ``p``, each to ``linearity_rtol`` of the largest response. A nonlinear
   FMU is refused here, within seconds, in one line naming what to do instead
   (:class:`NonlinearFmuError`); a search for nonlinear FMUs may go on.
2. **Realization.** The impulse response measured at the starting step over
   ``duration_start`` seconds is realized exactly by a continuous system of low order
   (:func:`gustfmu_physics.identification.realize`: ERA, then the held-input sampling
   inverted). From then on the impulse responses of every step and length are the
   realization's, not the FMU's: a lightly damped section needs 320 s of response at 1 ms
   (320,000 steps at each of two steps) where the realization needs 2,000 steps at 10 ms.
   Before it is used, one record of ``realization_check`` seconds at the final step is
   measured and must equal the realization's to ``realization_rtol`` (a mode beyond the
   starting step's Nyquist frequency would show there). Where either fails (a nonlinear FMU
   identified as it is, a high-order or delayed one) the responses below are measured, as
   the FMU gives them, and the reason is in ``checks["realization"]``.
3. **Length.** At the starting step (or the given one, if coarser) the impulse response is measured over a doubling
   duration until the energy beyond it, estimated as the square of its last half's share
   (an exponential decay loses as much again), is below ``tail``.
4. **Step.** Without a given step it is halved until ``A_bar`` of every output (the
   sampled cascade of the von Karman prefilter of the airspeed, eq 36 or another fit
   (``prefilter``, :data:`~gustfmu_physics.vonkarman.VON_KARMAN_FITS`), and the FMU) agrees with the previous step's to ``step_rtol`` after Richardson's estimate of
   its error: the step follows the response. With a given step the response is also
   measured at twice that step, for the same estimate.
5. **Feedthrough** (``N0``, Rice, is then infinite): as the FMU's ModelStructure declares
   it (the dependencies of each output). Where it declares nothing, from the response:
   ``g_0`` of an output without direct feedthrough vanishes with the step (as ``dt`` or
   faster), with feedthrough it tends to ``D``, so an output whose ``g_0`` shrinks by
   less than a factor 1.5 from twice the step has feedthrough. (The measurement alone can
   miss a small ``D`` beside a steep start: the section's lift at 1 ms.)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from scipy import fft

from gustfmu_physics.identification import (
    CascadeStatistics,
    HeldResponses,
    RealizationError,
    cascade_statistics,
    convolve_held,
    decaying_impulse_response,
    energy_horizons,
    horizon_impulse_response,
    output_indices,
    realize,
    richardson,
    spectral_covariance,
)
from gustfmu_physics.lti import DiscreteStateSpace, StateSpace, held_discretisation
from gustfmu_physics.parameters import PARAMETER_RANGES, GustParameters
from gustfmu_physics.regulations import TURBULENCE_SCALE
from gustfmu_physics.vonkarman import PrefilterFit, sampled_prefilter, von_karman_psd

from .fmu_file import read_fmu_description
from .fmu_run import MAX_COMMUNICATION_STEPS, FmuSession, check_run_length

__all__ = ["IDENTIFICATION_DEFAULTS", "NonlinearFmuError", "RunBudget", "BlackBox", "Identification", "airspeed", "probe_gust",
           "check_airspeed", "check_linearity", "identify", "covering"]

#: Defaults of the identification (module notes).
IDENTIFICATION_DEFAULTS: dict[str, float] = {
    "dt_start": 0.01, "duration_start": 20.0, "tail": 1e-9, "step_rtol": 5e-4, "dt_min": 1e-4,
    "linearity_rtol": 1e-9, "linearity_record": 1.0, "amplitude": 1.0, "max_doublings": 8,
    "realization_check": 2.0, "realization_rtol": 1e-10,
}

Progress = Callable[[str], None]

#: What sets the length of an identification run, for its one-line refusal.
_LENGTH_ARGUMENTS = "the step (--step, --dt) or --duration"


def _quiet(_: str) -> None:
    pass


class NonlinearFmuError(ValueError):
    """The FMU fails the linearity check: superposition does not hold."""


class RunBudget:
    """A budget of FMU runs that black boxes share (``--max-runs``): it counts runs and steps, and
    refuses the run beyond ``limit`` in one line (None: no limit)."""

    def __init__(self, limit: int | None = None) -> None:
        if limit is not None and limit < 1:
            raise ValueError(f"`--max-runs` = {limit!r} must be >= 1")
        self.limit, self.runs, self.steps = limit, 0, 0

    def spend(self, steps: int) -> None:
        """Count a run of ``steps`` steps.

        Raises
        ------
        ValueError
            If the budget is spent.
        """
        if self.limit is not None and self.runs >= self.limit:
            raise ValueError(f"the budget of {self.limit} FMU runs is spent (--max-runs)")
        self.runs += 1
        self.steps += steps


class BlackBox:
    """An FMU seen only through one Real input and some Real outputs, held over each step.

    Parameters
    ----------
    fmu : path
    input : str
    outputs : sequence of str
    start_values : dict
        Parameters set before each run.
    session : FmuSession, optional
        An open session of ``fmu`` recording ``outputs`` (kept open by :meth:`close`); default:
        a new one.
    budget : RunBudget, optional
        Shared with other boxes; default a budget of its own without a limit.
    """

    def __init__(self, fmu: str | Path, input: str, outputs: Sequence[str], start_values: dict[str, float],
                 session: FmuSession | None = None, budget: RunBudget | None = None) -> None:
        self.fmu = Path(fmu)
        md = read_fmu_description(self.fmu, "--fmu")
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
        dependencies = {u.variable.name: u.dependencies for u in md.outputs}
        #: Whether each output depends on the input at once, as the FMU's ModelStructure declares it
        #: (None: not declared).
        self.declared_feedthrough: dict[str, bool | None] = {
            name: None if dependencies.get(name) is None else input in [v.name for v in dependencies[name]]
            for name in self.outputs}
        #: Each output's unit as the FMU declares it ("" where it declares none).
        self.units: dict[str, str] = {name: variables[name].unit or "" for name in self.outputs}
        self.runs = 0
        self.steps = 0
        self.budget = RunBudget() if budget is None else budget
        self._own = session is None
        self._session = FmuSession(self.fmu, outputs=self.outputs) if session is None else session
        missing = [n for n in self.outputs if n not in self._session.output_names]
        if missing:
            raise ValueError(f"the FMU session records {', '.join(self._session.output_names) or 'no output'}, not "
                             f"{', '.join(missing)}: open it with outputs= naming them (for the section's loads, "
                             "gustfmu.loads.LOAD_OUTPUTS)")
        self._session.check_start_values(self.start_values)

    def run(self, u: np.ndarray, dt: float) -> np.ndarray:
        """Outputs ``o_k`` at the end of each step (shape (N, outputs)) for ``u_k`` held over step ``k``."""
        if u.size > MAX_COMMUNICATION_STEPS:
            raise ValueError(f"a run of {u.size} steps exceeds the limit of {MAX_COMMUNICATION_STEPS}: "
                             "raise the step or shorten the duration")
        self.budget.spend(u.size)
        result = self._session.simulate({self.input: u}, dt, self.start_values)
        self.runs += 1
        self.steps += u.size
        return np.column_stack([result.outputs[n][1:] for n in self.outputs])

    def close(self) -> None:
        """Free the FMU (unless the session was given)."""
        if self._own:
            self._session.close()

    def __enter__(self) -> BlackBox:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def check_airspeed(U: float) -> float:
    """``--U``, the airspeed of the prefilter, within the range of the section's ``U``; one-line ValueError."""
    low, high = PARAMETER_RANGES["U"]
    if not (np.isfinite(U) and low < U < high):
        raise ValueError(f"`--U` = {U!r} is out of range: it must be in ({low:g}, {high:g}) [m/s]")
    return float(U)


def airspeed(box: BlackBox, U: float | None) -> float:
    """The airspeed that scales the prefilter: ``U``, else the FMU's parameter or constant ``U``.

    Raises
    ------
    ValueError
        If neither exists (one line naming ``--U``).
    """
    if U is not None:
        return check_airspeed(U)
    if "U" in box.start_values:
        return float(box.start_values["U"])
    variable = box.variables.get("U")  # a parameter, or a constant frozen into the FMU
    if variable is not None and variable.start is not None and variable.type in ("Real", "Float64"):
        return float(variable.start)
    raise ValueError(f"{box.fmu.name} has no variable `U`: give the airspeed that scales the prefilter with --U")


def probe_gust(count: int, dt: float, amplitude: float) -> np.ndarray:
    """A seeded band-limited random gust of RMS ``amplitude`` over the first fifth of the record."""
    rng = np.random.default_rng(20260101)
    n = max(count // 5, 2)
    width = max(int(round(0.05 / dt)), 1)
    raw = np.convolve(rng.standard_normal(n), np.ones(width) / width, "same")
    out = np.zeros(count)
    out[:n] = amplitude * raw / np.sqrt(np.mean(raw * raw))
    return out


def _deviation(error: np.ndarray, reference: np.ndarray) -> float:
    """The largest deviation of any output relative to that output's largest response."""
    return float(np.max(np.max(np.abs(error), axis=0) / np.maximum(np.max(np.abs(reference), axis=0), 1e-300)))


def check_linearity(box: BlackBox, dt: float, amplitude: float, remedy: str | None) -> dict[str, Any]:
    """Scaling, then superposition, on short records (module notes, step 1).

    Parameters
    ----------
    remedy : str, optional
        What to use instead: with it a nonlinear FMU raises :class:`NonlinearFmuError` at the
        first failed check; without it the checks are reported.

    Returns
    -------
    dict
        ``{"scaling", "superposition", "passed", "record"}`` (deviations relative to the largest response).
    """
    tolerance = IDENTIFICATION_DEFAULTS["linearity_rtol"]
    count = max(int(round(IDENTIFICATION_DEFAULTS["linearity_record"] / dt)), 10)
    check_run_length(count * dt, dt, _LENGTH_ARGUMENTS)
    test = probe_gust(count, dt, amplitude)

    def refuse(what: str, value: float) -> None:
        if remedy is not None:
            raise NonlinearFmuError(f"{box.fmu.name} is not linear ({what} deviates by {value:.3g}, tolerance "
                                    f"{tolerance:g}, within {count * dt:g} s): {remedy}")

    r_test, r_double = box.run(test, dt), box.run(2.0 * test, dt)
    scaling = _deviation(r_double - 2.0 * r_test, r_double)
    if scaling > tolerance:
        refuse("scaling", scaling)
    pulse = np.zeros(count)
    pulse[0] = amplitude
    r_pulse, r_sum = box.run(pulse, dt), box.run(test + pulse, dt)
    superposition = _deviation(r_sum - r_test - r_pulse, r_sum)
    if superposition > tolerance:
        refuse("superposition", superposition)
    return {"scaling": scaling, "superposition": superposition,
            "passed": scaling <= tolerance and superposition <= tolerance, "record": count * dt}


def _impulse(box: BlackBox, dt: float, duration: float, amplitude: float) -> np.ndarray:
    check_run_length(duration, dt, _LENGTH_ARGUMENTS)  # before the input is made: at 1e-9 s it would not fit
    u = np.zeros(int(round(duration / dt)))
    u[0] = amplitude
    return box.run(u, dt) / amplitude


@dataclass
class Identification:
    """The sampled impulse responses of an FMU's outputs to its gust input (module notes).

    Attributes
    ----------
    outputs : tuple of str
    U : float
        Airspeed of the prefilter [m/s].
    dt, duration : float
        The step and the length of the impulse responses [s].
    g, g_coarse : ndarray, shape (N, p) and (N / 2, p)
        At ``dt`` and at ``2 dt``.
    feedthrough : ndarray of bool, shape (p,)
    linear : bool
    checks : dict
        ``linearity``, ``tail_energy`` (when measured), ``step`` (when chosen), ``tolerances``.
    prefilter : {"eq36", "rational9"}
        The rational fit of the von Karman spectrum in the cascade (MFT, ``A_bar``).
    realization : StateSpace or None
        The continuous system whose sampling gives ``g`` (module notes, step 2); None where the
        responses were measured.
    """

    outputs: tuple[str, ...]
    U: float
    dt: float
    duration: float
    g: np.ndarray = field(repr=False)
    g_coarse: np.ndarray = field(repr=False)
    feedthrough: np.ndarray
    linear: bool
    checks: dict[str, Any]
    prefilter: PrefilterFit = "eq36"
    realization: StateSpace | None = None
    _transforms: dict[tuple[int, int], np.ndarray] = field(default_factory=dict, repr=False)
    _responses: tuple[tuple[float, int], HeldResponses] | None = field(default=None, repr=False)
    _derived: dict[tuple[str, bool], np.ndarray] = field(default_factory=dict, repr=False)

    def index(self, output: str) -> int:
        """The column of ``output``."""
        return self.outputs.index(output)

    def prefilter_impulse(self, coarse: bool = False) -> np.ndarray:
        """The sampled prefilter's impulse response (unit RMS, L = 762 m), until its energy has gone."""
        if ("prefilter", coarse) not in self._derived:
            dt = 2 * self.dt if coarse else self.dt
            self._derived["prefilter", coarse] = decaying_impulse_response(sampled_prefilter(self.U, dt,
                                                                                             fit=self.prefilter))
        return self._derived["prefilter", coarse]

    def cascade(self, coarse: bool = False) -> np.ndarray:
        """Impulse responses of the prefilter then the FMU, shape (M, p): the convolution of the two (each cut
        where its energy has gone), or the realization's cascade in state space over as many steps (the
        same samples but for that cut's tail, without the FFT of M steps)."""
        if ("cascade", coarse) not in self._derived:
            prefilter, g = self.prefilter_impulse(coarse), self.g_coarse if coarse else self.g
            if self.realization is None:
                c = convolve_held(prefilter, g)
            else:
                c = self._cascade_system(2 * self.dt if coarse else self.dt).impulse_response(prefilter.size
                                                                                            + g.shape[0] - 1)
            self._derived["cascade", coarse] = c
        return self._derived["cascade", coarse]

    def cascade_horizons(self, fraction: float) -> tuple[np.ndarray, list[int]]:
        """The cascade's impulse responses (at ``dt``) as far as every output holds ``fraction`` of its
        energy, and each output's horizon: from the realization's state space, only as far as needed
        (:func:`~gustfmu_physics.identification.horizon_impulse_response`), else cut from :meth:`cascade`."""
        if self.realization is not None:
            return horizon_impulse_response(self._cascade_system(self.dt), fraction)
        horizons = energy_horizons(self.cascade(), fraction)
        return self.cascade()[:max(horizons)], horizons

    def _cascade_system(self, dt: float) -> DiscreteStateSpace:
        """The sampled prefilter, then the realization's held-input sampling, at ``dt``."""
        return held_discretisation(self.realization, dt).series(sampled_prefilter(self.U, dt, fit=self.prefilter))

    @cached_property
    def statistics(self) -> tuple[CascadeStatistics, CascadeStatistics]:
        """The cascade's statistics at ``dt`` and at ``2 dt`` (:func:`~gustfmu_physics.identification.cascade_statistics`)."""
        return cascade_statistics(self.cascade(), self.dt), cascade_statistics(self.cascade(True), 2 * self.dt)

    @cached_property
    def exact_spectrum_covariance(self) -> tuple[np.ndarray, np.ndarray]:
        """The output covariance for the von Karman spectrum itself (eq 35, unit RMS, L = 762 m), at
        ``dt`` and at ``2 dt`` (:func:`~gustfmu_physics.identification.spectral_covariance`)."""
        gust = GustParameters(L=TURBULENCE_SCALE, sigma_g=1.0)
        corner = self.U / (1.339 * TURBULENCE_SCALE)
        return tuple(spectral_covariance(g, dt, lambda w: von_karman_psd(w, gust, self.U), corner)
                     for g, dt in ((self.g, self.dt), (self.g_coarse, 2 * self.dt)))

    def resampled(self, dt: float) -> Identification:
        """The same identification at the step ``dt``, from the realization (no FMU run).

        Raises
        ------
        ValueError
            Without a realization (measured responses exist at their own step only).
        """
        if self.realization is None:
            raise ValueError("only an identification with a realization can be resampled to another step")
        return Identification(self.outputs, self.U, float(dt), self.duration,
                              _realized(self.realization, dt, self.duration),
                              _realized(self.realization, 2 * dt, self.duration), self.feedthrough, self.linear,
                              self.checks, self.prefilter, self.realization)

    def peak_magnitudes(self, u: np.ndarray, longest: int, count: int | None = None,
                        outputs: Sequence[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The largest magnitude of every output (or of ``outputs``, their indices) over the whole response to
        the held input ``u``, and its step: from the realization to the end of time
        (:class:`~gustfmu_physics.identification.HeldResponses`, for inputs of up to ``longest`` steps), else
        by convolution over ``count`` steps (default the impulse responses' whole length)."""
        if self.realization is None:
            o = np.abs(self.predict(u, count))
            o = o if outputs is None else o[:, output_indices(outputs, o.shape[1])]
            return np.max(o, axis=0), np.argmax(o, axis=0)
        key = (self.dt, int(longest))
        if self._responses is None or self._responses[0] != key:
            self._responses = (key, HeldResponses(self.realization, self.dt, int(longest)))
        return self._responses[1].peak_magnitudes(u, outputs=outputs)

    def predict(self, u: np.ndarray, count: int | None = None) -> np.ndarray:
        """Every output (shape (count, p)) for the held input ``u`` (shape (n,)), by convolution.

        The transforms of ``g`` (cut to ``count``) are kept for the next inputs of the same
        transform length: a refinement evaluates many gusts over one record.
        """
        u = np.asarray(u, dtype=float)
        count = u.size + self.g.shape[0] - 1 if count is None else int(count)
        g = self.g[:count]  # o_k needs g_j for j <= k only
        length = fft.next_fast_len(max(min(u.size, count) + g.shape[0] - 1, count), real=True)
        key = (length, g.shape[0])
        if key not in self._transforms:
            while len(self._transforms) >= 4:
                self._transforms.pop(next(iter(self._transforms)))
            self._transforms[key] = fft.rfft(g, length, axis=0)
        return fft.irfft(fft.rfft(u[:count], length)[:, None] * self._transforms[key], length, axis=0)[:count]


def covering(ident: Identification, box: BlackBox, count: int, amplitude: float = IDENTIFICATION_DEFAULTS["amplitude"],
             progress: Progress = _quiet) -> Identification:
    """``ident``, or its impulse responses measured again over at least ``count`` steps: a response at
    step ``count - 1`` is exact by convolution only if ``g`` reaches that far (a matched excitation
    longer than the decay of the FMU's own response needs it)."""
    if count <= ident.g.shape[0]:
        return ident
    duration = ident.duration * 2 ** int(np.ceil(np.log2(count / ident.g.shape[0])))
    impulse = _impulse_source(box, amplitude, ident.realization)
    progress(f"impulse response over {duration:g} s, to cover {count} steps"
             + (" (the realization's)" if ident.realization is not None else ""))
    g, g_coarse = impulse(ident.dt, duration), impulse(2 * ident.dt, duration)
    return Identification(ident.outputs, ident.U, ident.dt, float(duration), g, g_coarse, ident.feedthrough,
                          ident.linear, ident.checks, ident.prefilter, ident.realization)


Impulse = Callable[[float, float], np.ndarray]


def _impulse_source(box: BlackBox, amplitude: float, realization: StateSpace | None) -> Impulse:
    """``impulse(dt, duration)``: the impulse responses at a step over a duration, the realization's
    (module notes, step 2) or, without one, measured through the FMU."""
    if realization is None:
        return lambda dt, duration: _impulse(box, dt, duration, amplitude)
    return lambda dt, duration: _realized(realization, dt, duration)


def _realized(realization: StateSpace, dt: float, duration: float) -> np.ndarray:
    """The realization's sampled impulse responses at ``dt`` over ``duration`` (as long as a run may be)."""
    check_run_length(duration, dt, _LENGTH_ARGUMENTS)
    return held_discretisation(realization, dt).impulse_response(int(round(duration / dt)))


def _realization(box: BlackBox, dt: float, amplitude: float, progress: Progress) -> tuple[StateSpace | None,
                                                                                          dict[str, Any]]:
    """The realization of the impulse response measured at ``dt`` over ``duration_start`` (module notes,
    step 2), or None and the reason."""
    duration = IDENTIFICATION_DEFAULTS["duration_start"]
    try:
        system = realize(_impulse(box, dt, duration, amplitude), dt, box.outputs, box.input)
    except RealizationError as exc:
        progress(f"no exact realization ({exc}): the impulse responses are measured")
        return None, {"used": False, "reason": str(exc)}
    progress(f"realization of order {system.n_states} from {duration:g} s at dt {dt:g} s")
    return system, {"used": True, "order": system.n_states, "dt": dt, "record": duration}


def _check_realization(box: BlackBox, realization: StateSpace, dt: float, amplitude: float,
                       progress: Progress) -> tuple[bool, dict[str, Any]]:
    """Whether the FMU's impulse response over ``realization_check`` seconds at ``dt`` is the realization's."""
    d = IDENTIFICATION_DEFAULTS
    record = max(int(round(d["realization_check"] / dt)), 10) * dt
    measured = _impulse(box, dt, record, amplitude)
    error = _deviation(measured - _realized(realization, dt, record), measured)
    progress(f"realization checked at dt {dt:g} s over {record:g} s: {error:.2e} (tolerance {d['realization_rtol']:g})")
    return error <= d["realization_rtol"], {"dt": dt, "record": record, "error": error}


def _length(impulse: Impulse, dt: float, progress: Progress) -> tuple[float, float]:
    """The doubling duration of step 3 (module notes) and the energy estimated beyond it."""
    d = IDENTIFICATION_DEFAULTS
    duration = d["duration_start"]
    for _ in range(int(d["max_doublings"])):
        g = impulse(dt, duration)
        energy = np.sum(g * g, axis=0)
        late = np.sum(g[g.shape[0] // 2:] ** 2, axis=0)
        tail = float(np.max(late / np.maximum(energy, 1e-300))) ** 2
        progress(f"impulse response over {duration:g} s at dt {dt:g} s: energy beyond it about {tail:.2e}")
        if tail < d["tail"]:
            return duration, tail
        duration *= 2
    raise ValueError(f"the impulse response has not decayed after {duration / 2:g} s (about {tail:.2e} of its "
                     "energy beyond it): the FMU is unstable or very lightly damped; give --duration")


def identify(
    box: BlackBox,
    U: float | None = None,
    dt: float | None = None,
    duration: float | None = None,
    amplitude: float = IDENTIFICATION_DEFAULTS["amplitude"],
    remedy: str | None = "superposition does not hold",
    progress: Progress = _quiet,
    prefilter: PrefilterFit = "eq36",
) -> Identification:
    """Identify ``box`` (module notes).

    Parameters
    ----------
    box : BlackBox
    U : float, optional
        Airspeed of the prefilter [m/s] (default the FMU's ``U``, :func:`airspeed`).
    dt : float, optional
        The step (default: halved from :data:`IDENTIFICATION_DEFAULTS` ``dt_start`` until ``A_bar`` converges).
    duration : float, optional
        Length of the impulse responses [s] (default: measured).
    amplitude : float
        Height of the pulse and RMS of the test gust, in the input's unit.
    remedy : str, optional
        The end of the one-line refusal of a nonlinear FMU; None: identify it anyway.
    prefilter : {"eq36", "rational9"}
        The fit of the von Karman spectrum in the cascade (:attr:`Identification.prefilter`).

    Raises
    ------
    NonlinearFmuError
        If the FMU is not linear and ``remedy`` is given.
    ValueError
        For bad arguments, an impulse response that does not decay, or a step that does not converge.
    """
    d = IDENTIFICATION_DEFAULTS
    if not (np.isfinite(amplitude) and amplitude > 0):
        raise ValueError(f"`--amplitude` = {amplitude!r} must be finite and > 0")
    for name, value in (("--dt", dt), ("--duration", duration)):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise ValueError(f"`{name}` = {value!r} must be finite and > 0 [s]")
    U = airspeed(box, U)
    checks: dict[str, Any] = {"tolerances": {"linearity": d["linearity_rtol"], "step": d["step_rtol"],
                                             "tail": d["tail"]}}
    probe = d["dt_start"] if dt is None else dt
    linearity = check_linearity(box, probe, amplitude, remedy)
    checks["linearity"] = linearity
    progress(f"linearity on {linearity['record']:g} s: scaling {linearity['scaling']:.2e}, superposition "
             f"{linearity['superposition']:.2e} (tolerance {d['linearity_rtol']:g})")
    measured_step = max(probe, d["dt_start"])
    realization, checks["realization"] = (_realization(box, measured_step, amplitude, progress) if linearity["passed"]
                                          else (None, {"used": False, "reason": "the FMU is not linear"}))
    impulse = _impulse_source(box, amplitude, realization)
    if duration is None:  # at the coarse starting step: the decay does not depend on it
        duration, checks["tail_energy"] = _length(impulse, measured_step, progress)
    if dt is None:
        step, previous = probe, None
        while True:
            g = impulse(step, duration)
            prefilter_impulse = decaying_impulse_response(sampled_prefilter(U, step, fit=prefilter))
            A_bar = cascade_statistics(convolve_held(prefilter_impulse, g), step).A_bar
            if previous is not None:
                error = float(np.max(richardson(previous[1], A_bar)[1]))
                progress(f"dt {step:g} s: A_bar changed by {3 * error:.2e} from dt {2 * step:g} s")
                if error < d["step_rtol"]:
                    checks["step"] = {"dt": step, "estimated_sigma_error": error}
                    break
            if step / 2 < d["dt_min"]:
                raise ValueError(f"A_bar has not converged at dt = {step:g} s (limit {d['dt_min']:g} s): give --dt")
            previous, step = (g, A_bar), step / 2
        dt, g_coarse = step, previous[0]
    else:
        g, g_coarse = impulse(dt, duration), impulse(2 * dt, duration)
    if realization is not None:
        agrees, checks["realization"]["check"] = _check_realization(box, realization, dt, amplitude, progress)
        if not agrees:  # measured after all (module notes, step 2)
            checks["realization"]["used"], realization = False, None
            g, g_coarse = _impulse(box, dt, duration, amplitude), _impulse(box, 2 * dt, duration, amplitude)
    with np.errstate(divide="ignore", invalid="ignore"):
        shrink = np.abs(g_coarse[0] / g[0])
    measured = (g[0] != 0.0) & (shrink < 1.5)
    declared = [box.declared_feedthrough[y] for y in box.outputs]
    feedthrough = np.array([m if d is None else d for m, d in zip(measured, declared)])
    return Identification(box.outputs, U, float(dt), float(duration), g, g_coarse, feedthrough,
                          bool(linearity["passed"]), checks, prefilter, realization)
