r"""Gust studies through the FMU: matched filter theory and the tuned one-minus-cosine gust.

A :class:`GustStudy` fixes the section, the gust model, a convention and the response
(``h``, ``alpha`` or ``beta``), and runs every gust response on the FMU under fmpy. The
physics package designs the gusts (matched filter, prefilter inverse) and may bracket
a search; the numbers reported are the FMU's.

Working time and energies follow the convention (:mod:`gustfmu_physics.conventions`):
a study's times, gust energies and shifts are in working time; the FMU runs in
seconds, with communication step ``step * seconds_per_unit``.

One-minus-cosine gust (eq 44) of gradient distance ``n`` chords (``H = 2 b n``):
``w = A (1 - cos(2 pi tau / l))`` on ``[0, l]``, with ``l = 4 n`` in reduced time
(``4 n b / U`` seconds). With ``A = R / sqrt(1.5 l)`` its energy is ``R^2`` (eq 47;
for reduced time ``A = R / sqrt(6 n)``). It is handed to the FMU as exact step
averages.

Fair comparison (eq 17): the bound ``|y| <= sigma_hy`` holds for excitations ``x`` of
unit energy. A 1-cos gust ``w`` is the prefilter's response to ``x' = G^-1 w`` (``G`` is
minimum phase, so ``G^-1`` is stable), and ``peak / ||x'||`` can never exceed
``sigma_hy``. :meth:`GustStudy.pre_image_energy` computes ``||x'||^2``: ``G^-1(s) =
(s + q0 + r(s)) / k`` with ``r`` strictly proper, so ``x' = (w' + q0 w + r * w) / k``;
the part during the gust is integrated on a fine grid, the decay after it exactly
from the observability Gramian of ``r``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import integrate, linalg, optimize

from gustfmu_physics.conventions import CONSISTENT, Convention, get_convention
from gustfmu_physics.discrete_gust import OneMinusCosineGust, one_minus_cosine
from gustfmu_contract.section import fmu_start_values
from gustfmu_physics.lti import StateSpace, first_order_hold_response
from gustfmu_physics.model import OUTPUT_INFO
from gustfmu_physics.matched_filter import MFT_DEFAULTS, MatchedFilter, default_shift, design_matched_filter
from gustfmu_physics.parameters import GustParameters, SectionParameters

from .document_keys import document_units, with_deprecated_keys
from .fmu_run import FmuSession, SelfCheckError, check_run_length

__all__ = [
    "RESPONSES",
    "STEP_DEFAULTS",
    "StudyConfig",
    "Peak",
    "MftResult",
    "OneMinusCosineResult",
    "GustStudy",
    "N_GRID",
    "bracket_around_peak",
    "dof_energies",
    "one_minus_cosine_gust",
    "STUDY_OUTPUTS",
    "MftReport",
    "OneMinusCosineReport",
    "run_mft",
    "run_one_minus_cosine",
    "study_times",
    "working_key",
]

#: Responses and their output index.
RESPONSES: dict[str, int] = {"h": 0, "alpha": 1, "beta": 2}
#: Gradient distances [chords] of Fig. 6 and of the in-process bracket of the tuned n.
N_GRID = np.round(np.arange(0.1, 4.01, 0.1), 10)
#: Default communication step in working time: 0.025 tau (1 ms at the paper's b/U) for
#: reduced time, 2 ms for physical time.
STEP_DEFAULTS: dict[str, float] = {"tau": 0.025, "s": 2e-3}
_ENERGIES = ("E_h", "E_alpha", "E_beta")


@dataclass(frozen=True)
class StudyConfig:
    """What a study is about.

    Parameters
    ----------
    params : SectionParameters
    gust : GustParameters
    convention : Convention or str
        ``"consistent"`` (default) or ``"paper"``.
    response : {"h", "alpha", "beta"}
        The response to maximise (default ``"h"``, as in the paper).
    hinge_gust_moment : bool
        Include ``M_beta^G`` (eq 34).
    step : float, optional
        Communication step in working time (default :data:`STEP_DEFAULTS`).
    """

    params: SectionParameters = field(default_factory=SectionParameters)
    gust: GustParameters = field(default_factory=GustParameters)
    convention: Convention | str = CONSISTENT
    response: str = "h"
    hinge_gust_moment: bool = True
    step: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "convention", get_convention(self.convention))
        if self.response not in RESPONSES:
            raise ValueError(f"`response` = {self.response!r} is not allowed: it must be one of {', '.join(RESPONSES)}")
        step = STEP_DEFAULTS[self.convention.time_unit] if self.step is None else float(self.step)
        if not (np.isfinite(step) and step > 0):
            raise ValueError(f"`step` = {self.step!r} must be finite and > 0")
        object.__setattr__(self, "step", step)

    def start_values(self) -> dict[str, Any]:
        """The FMU parameters of this configuration."""
        return fmu_start_values(self.params, self.convention.model_options(hinge_gust_moment=self.hinge_gust_moment))


@dataclass(frozen=True)
class Peak:
    """Largest ``|y|`` of a response and the strain energies at that time.

    ``value`` and ``time`` come from the parabola through the largest sample and its
    neighbours; ``energy`` (J/m) is interpolated there the same way.
    """

    value: float
    time: float
    energy: dict[str, float]


@dataclass(frozen=True)
class MftResult:
    """Matched filter theory run through the FMU.

    Attributes
    ----------
    design : MatchedFilter
        ``sigma_hy``, ``tau0``, ``K``, the matched excitation, the critical gust, ``R``.
    time : ndarray
        Working time of the FMU's communication points.
    response : ndarray
        The FMU's selected response.
    outputs : dict of ndarray
        All recorded FMU outputs.
    peak : Peak
    """

    design: MatchedFilter
    time: np.ndarray
    response: np.ndarray
    outputs: dict[str, np.ndarray]
    peak: Peak


@dataclass(frozen=True)
class OneMinusCosineResult:
    """A one-minus-cosine gust run through the FMU.

    Attributes
    ----------
    n : float
        Gradient distance in chords (``H = 2 b n``).
    amplitude : float
        ``A`` of ``A (1 - cos)``; the peak gust velocity is ``2 A`` [m/s].
    energy : float
        ``int w^2`` over working time.
    time, gust, response : ndarray
        Working time, the gust at those times, the FMU's selected response.
    held : ndarray
        The FMU's input: the exact average of the gust over each step.
    outputs : dict of ndarray
    peak : Peak
    """

    n: float
    amplitude: float
    energy: float
    time: np.ndarray
    gust: np.ndarray
    held: np.ndarray
    response: np.ndarray
    outputs: dict[str, np.ndarray]
    peak: Peak


def one_minus_cosine_gust(t: np.ndarray, peak_velocity: float, H: float, U: float, t_start: float = 0.0) -> np.ndarray:
    """The discrete gust of eq (44) in seconds: ``(w_hat / 2)(1 - cos(2 pi U (t - t0) / (2 H)))``.

    Parameters
    ----------
    t : array_like
        Times [s].
    peak_velocity : float
        ``w_hat`` [m/s].
    H : float
        Gust gradient distance [m] (the gust is ``2 H`` long).
    U : float
        Airspeed [m/s].
    t_start : float
        Time the gust starts [s].

    Examples
    --------
    >>> one_minus_cosine_gust(np.array([0.0, 0.5, 1.0]), 10.0, 25.0, 50.0).round(12).tolist()
    [0.0, 10.0, 0.0]
    """
    for name, value in (("peak_velocity", peak_velocity), ("H", H), ("U", U)):
        if not np.isfinite(value) or (name != "peak_velocity" and value <= 0):
            raise ValueError(f"`{name}` = {value!r} must be finite" + (" and > 0" if name != "peak_velocity" else ""))
    return OneMinusCosineGust(2.0 * H / U, 0.5 * peak_velocity).value(np.asarray(t, dtype=float) - t_start)


def bracket_around_peak(ns: np.ndarray, peaks: np.ndarray) -> tuple[float, float]:
    """The grid neighbours of the largest peak: a bracket for the tuned ``n``."""
    i = int(np.argmax(peaks))
    return float(ns[max(i - 1, 0)]), float(ns[min(i + 1, len(ns) - 1)])


def dof_energies(peak: Peak) -> dict[str, float]:
    """The strain energies of a peak by degree of freedom: ``{"h", "alpha", "beta"}`` [J/m]."""
    return {"h": peak.energy["E_h"], "alpha": peak.energy["E_alpha"], "beta": peak.energy["E_beta"]}


def _refined_peak(time: np.ndarray, y: np.ndarray, outputs: dict[str, np.ndarray]) -> Peak:
    a = np.abs(y)
    i = int(np.argmax(a))
    if 0 < i < a.size - 1:
        y0, y1, y2 = a[i - 1], a[i], a[i + 1]
        denom = y0 - 2 * y1 + y2
        s = 0.5 * (y0 - y2) / denom if denom != 0 else 0.0
    else:
        s = 0.0
    step = time[1] - time[0]

    def at(v: np.ndarray) -> float:
        if s == 0.0:
            return float(v[i])
        v0, v1, v2 = v[i - 1], v[i], v[i + 1]
        return float(v1 + 0.5 * s * (v2 - v0) + 0.5 * s * s * (v2 - 2 * v1 + v0))

    return Peak(at(a), float(time[i] + s * step), {k: at(outputs[k]) for k in _ENERGIES if k in outputs})


class GustStudy:
    """Gust responses of one configuration, computed by the FMU.

    Parameters
    ----------
    config : StudyConfig
    session : FmuSession
        An FMU session recording at least the response and ``E_h, E_alpha, E_beta``.

    Examples
    --------
    Worst case and tuned 1-cos of the paper, under the ``paper`` convention::

        with FmuSession(ensure_fmu(), outputs=("h", "alpha", "beta", "E_h", "E_alpha", "E_beta")) as session:
            study = GustStudy(StudyConfig(convention="paper"), session)
            mft = study.mft()                       # mft.peak.value ~ 0.0167 m at tau0 = 80
            tuned = study.tune_n(mft.design.R**2)   # tuned.n ~ 1.1
    """

    def __init__(self, config: StudyConfig, session: FmuSession) -> None:
        self.config = config
        self.session = session
        c = config.convention
        self.options = c.model_options(hinge_gust_moment=config.hinge_gust_moment)
        self.section = c.section(config.params, self.options)
        self.prefilter = c.prefilter(config.gust, config.params)
        self.seconds_per_unit = c.seconds_per_unit(config.params)
        self.output = RESPONSES[config.response]
        self._system = self.section.series(self.prefilter).select(self.output)

    # ------------------------------------------------------------------ helpers
    @property
    def system(self) -> StateSpace:
        """``H_y = G H`` for the selected response, in working time."""
        return self._system

    def _slowest_period(self) -> float:
        ev = self.section.eigenvalues
        freq = ev.imag[ev.imag > 1e-9]
        return float(2 * np.pi / np.min(freq))

    def run_fmu(self, held: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Run the FMU with ``held[k]`` over step ``k``; returns working time and outputs."""
        result = self.session.simulate({"w_G": held}, self.config.step * self.seconds_per_unit, self.config.start_values())
        return result.time / self.seconds_per_unit, result.outputs

    # -------------------------------------------------------------------- MFT
    def default_tau0(self) -> float:
        """``tau0``: 80 under ``paper``; else the shortest whole-unit shift that keeps
        ``MFT_DEFAULTS['energy_fraction']`` of ``sigma_hy^2`` in the truncated waveform."""
        if self.config.convention.reduced_time:
            return MFT_DEFAULTS["tau0_paper"]
        # the energy of the slowest mode falls as exp(-2 rate t): bound the shift before searching it
        rate = -float(np.max(self._system.eigenvalues.real))
        estimate = np.log(1.0 / (1.0 - MFT_DEFAULTS["energy_fraction"])) / (2.0 * rate)
        check_run_length(estimate, self.config.step, "`U` (the MFT shift follows L / U and the slowest decay) or --tau0")
        return default_shift(self._system, MFT_DEFAULTS["energy_fraction"], step=1.0)

    def matched_filter(self, tau0: float | None = None) -> MatchedFilter:
        """The matched excitation and critical gust (in-process design, no FMU run)."""
        tau0 = self.default_tau0() if tau0 is None else float(tau0)
        step = self.config.step
        unit = self.config.convention.time_unit
        if not (np.isfinite(tau0) and tau0 >= step):
            raise ValueError(f"`tau0` = {tau0!r} {unit} must be finite and at least one step ({step:g} {unit})")
        n0 = int(round(tau0 / step))
        if abs(n0 * step - tau0) > 1e-9 * tau0:
            raise ValueError(f"`tau0` = {tau0!r} {unit} is not a whole number of steps of {step:g} {unit} (e.g. {n0 * step:g})")
        duration = n0 * step + max(0.25 * tau0, 4 * self._slowest_period())
        check_run_length(duration, step, "--tau0, --step or `U`")
        return design_matched_filter(self.section, self.prefilter, self.output, n0 * step, step, duration)

    def mft(self, tau0: float | None = None) -> MftResult:
        """Run the critical gust through the FMU (eqs 4, 12, 13, 43)."""
        design = self.matched_filter(tau0)
        time, outputs = self.run_fmu(design.w_g_held)
        y = outputs[self.config.response]
        return MftResult(design, time, y, outputs, _refined_peak(time, y, outputs))

    # ------------------------------------------------------------- 1-cos gust
    def gust_length(self, n: float) -> float:
        """Length ``l = 4 n b / U`` of a 1-cos gust of ``n`` chords, in working time."""
        p = self.config.params
        return 4.0 * n * p.b / p.U / self.seconds_per_unit

    def one_minus_cosine(self, n: float, energy: float, sign: float = 1.0) -> OneMinusCosineResult:
        """The FMU's response to the 1-cos gust of ``n`` chords with ``int w^2 = energy``.

        ``sign`` -1 gives the gust of opposite direction (upward).
        """
        if not (np.isfinite(n) and n > 0):
            raise ValueError(f"`n` = {n!r} must be finite and > 0")
        if not (np.isfinite(energy) and energy >= 0):
            raise ValueError(f"`energy` = {energy!r} must be finite and >= 0")
        length = self.gust_length(n)
        A = np.copysign(np.sqrt(energy / (1.5 * length)), sign)
        t = self._gust_grid(length)
        gust = OneMinusCosineGust(length, A)
        held = gust.step_averages(t.size - 1, self.config.step)
        time, outputs = self.run_fmu(held)
        y = outputs[self.config.response]
        return OneMinusCosineResult(
            float(n), float(A), float(energy), time, gust.value(t), held, y, outputs, _refined_peak(time, y, outputs)
        )

    def _gust_grid(self, length: float) -> np.ndarray:
        """Working-time grid over a gust of ``length`` and four periods of the slowest mode."""
        step = self.config.step
        count = check_run_length(length + 4 * self._slowest_period(), step, "--n (or --H), --step or `U`")
        return np.arange(count + 1) * step

    def plain_one_minus_cosine(self, peak_velocity: float, H: float) -> OneMinusCosineResult:
        """The FMU's response to the gust of eq (44) with peak ``peak_velocity`` [m/s] and
        gradient distance ``H`` [m] (``n = H / (2 b)`` chords); see :func:`one_minus_cosine_gust`."""
        if not np.isfinite(peak_velocity):
            raise ValueError(f"`peak_velocity` = {peak_velocity!r} m/s must be finite")
        if not (np.isfinite(H) and H > 0):
            raise ValueError(f"`H` = {H!r} m must be finite and > 0")
        n = H / (2.0 * self.config.params.b)
        energy = (0.5 * peak_velocity) ** 2 * 1.5 * self.gust_length(n)
        return self.one_minus_cosine(n, energy, sign=1.0 if peak_velocity >= 0 else -1.0)

    def sweep_n(self, ns: np.ndarray, energy: float) -> list[OneMinusCosineResult]:
        """:meth:`one_minus_cosine` for each gradient distance in ``ns`` (Fig. 6)."""
        return [self.one_minus_cosine(float(n), energy) for n in np.asarray(ns)]

    def bracket_n(self, energy: float, ns: np.ndarray | None = None) -> tuple[float, float]:
        """A bracket of the tuned ``n`` from the in-process model (no FMU runs).

        The 1-cos response is computed by the state space with a first-order hold on
        a grid of ``n``, all gusts in one batch (each over its own grid, zero after it);
        the bracket is the grid cell pair around the largest peak.
        """
        ns = N_GRID if ns is None else np.asarray(ns)
        lengths = [self.gust_length(n) for n in ns]
        grids = [self._gust_grid(length) for length in lengths]
        w = np.zeros((max(g.size for g in grids), 1, len(ns)))
        for i, (length, grid) in enumerate(zip(lengths, grids)):
            w[: grid.size, 0, i] = OneMinusCosineGust(length, np.sqrt(energy / (1.5 * length))).value(grid)
        y = first_order_hold_response(self.section, w, self.config.step)[:, self.output]
        peaks = [np.max(np.abs(y[: grid.size, i])) for i, grid in enumerate(grids)]
        return bracket_around_peak(ns, np.array(peaks))

    def tune_n(self, energy: float, bracket: tuple[float, float] | None = None, xtol: float = 1e-4) -> OneMinusCosineResult:
        """The gradient distance that maximises the FMU's peak response (bounded Brent).

        The result is Brent's best point, whose FMU run is kept, not run again.
        """
        lo, hi = self.bracket_n(energy) if bracket is None else bracket
        runs: dict[float, OneMinusCosineResult] = {}

        def run(n: float) -> OneMinusCosineResult:
            if n not in runs:
                runs[n] = self.one_minus_cosine(n, energy)
            return runs[n]

        res = optimize.minimize_scalar(lambda n: -run(float(n)).peak.value, bounds=(lo, hi), method="bounded",
                                       options={"xatol": xtol})
        return run(float(res.x))

    # ------------------------------------------------------- fair comparison
    def pre_image_energy(self, n: float, amplitude: float, fine: int = 4000) -> float:
        """``||x'||^2 = int (G^-1 w)^2`` of the 1-cos gust ``amplitude (1 - cos)`` of ``n`` chords."""
        G = self.prefilter
        if G.D[0, 0] != 0.0 or (G.C @ G.B)[0, 0] == 0.0:
            raise ValueError("the prefilter must have relative degree 1")
        # invariant zeros: finite generalised eigenvalues of ([[A, B], [C, D]], diag(I, 0))
        size = G.n_states
        pencil = np.block([[G.A, G.B], [G.C, G.D]])
        mass = np.zeros_like(pencil)
        mass[:size, :size] = np.eye(size)
        zeros = linalg.eigvals(pencil, mass)
        z = np.real(zeros[np.isfinite(zeros)])  # the von Karman fit has real zeros and poles
        p = np.real(G.eigenvalues)
        k = (G.C @ G.B)[0, 0]  # lim s G(s)
        # G^-1 = N / (k D), N = prod(s - p), D = prod(s - z): = (s + q0) / k + sum_i c_i / (s - z_i)
        q1 = 1.0 / k
        q0 = (np.sum(z) - np.sum(p)) / k
        residues = np.array([np.prod(zi - p) / (k * np.prod([zi - zj for zj in z if zj != zi])) for zi in z])
        r = StateSpace(np.diag(z), np.ones((z.size, 1)), residues[None, :], np.zeros((1, 1)))
        length = self.gust_length(n)
        t = np.linspace(0.0, length, fine + 1)
        gust = one_minus_cosine(t, length, amplitude)
        # r * w with the states, to continue exactly after the gust
        aug = StateSpace(r.A, r.B, np.vstack([r.C, np.eye(r.n_states)]), np.vstack([r.D, np.zeros((r.n_states, 1))]))
        out = first_order_hold_response(aug, gust.value, t[1] - t[0])
        x_prime = q1 * gust.slope + q0 * gust.value + out[:, 0]
        during = integrate.simpson(x_prime**2, x=t)
        Q = linalg.solve_continuous_lyapunov(r.A.T, -r.C.T @ r.C)
        state = out[-1, 1:]
        return float(during + state @ Q @ state)


# ------------------------------------------------------------------ the commands' analyses
#: The FMU outputs a study records: the degrees of freedom and their strain energies.
STUDY_OUTPUTS = ("h", "alpha", "beta", *_ENERGIES)


def study_times(convention: Convention, params: SectionParameters, **times: float) -> dict[str, float]:
    """Times of working time in a JSON document (:mod:`gustfmu.document_keys`, *Names*): each ``tau<x>``
    of ``times`` as ``t<x>`` [s], and as ``tau<x>`` itself where the working time is reduced time (the
    paper's tau_0); under ``consistent`` :func:`~gustfmu.document_keys.with_deprecated_keys` adds ``tau<x>``."""
    seconds = convention.seconds_per_unit(params)
    out = {"t" + name.removeprefix("tau"): value * seconds for name, value in times.items()}
    return {**out, **times} if convention.reduced_time else out


def working_key(convention: Convention, suffix: str) -> str:
    """The key of :func:`study_times` whose value is in ``convention``'s working time: ``tau<suffix>``
    under reduced time, else ``t<suffix>`` (seconds)."""
    return ("tau" if convention.reduced_time else "t") + suffix


def _peak_json(config: StudyConfig, peak: Peak) -> dict[str, Any]:
    """The keys ``mft`` and ``one-minus-cosine`` share: the FMU's peak and the configuration."""
    return {
        "response": config.response,
        "peak": peak.value,
        **study_times(config.convention, config.params, tau_peak=peak.time),
        "time_unit": config.convention.time_unit,
        "energy": dof_energies(peak),
        "parameters": config.params.as_dict(),
        "gust": config.gust.as_dict(),
    }


def _study_document(document: str, config: StudyConfig, doc: dict[str, Any]) -> dict[str, Any]:
    """``doc`` with its deprecated keys and its ``units`` map (the response's unit as the contract declares it)."""
    units = document_units(document, {config.response: OUTPUT_INFO[config.response][0]},
                           config.convention.time_unit)
    return {**with_deprecated_keys(document, doc, config.convention.name), "units": units}


@dataclass(frozen=True)
class MftReport:
    """``gustfmu mft``: matched filter theory through the FMU, its identities checked.

    Attributes
    ----------
    config : StudyConfig
    result : MftResult
    """

    config: StudyConfig
    result: MftResult

    def to_json(self) -> dict[str, Any]:
        """The JSON document of ``gustfmu mft --json``."""
        d, c = self.result.design, self.config
        return _study_document("mft", c, {
            "convention": c.convention.name, "A_bar": d.sigma_hy / c.gust.sigma_g, "sigma_hy": d.sigma_hy, "K": d.K,
            **study_times(c.convention, c.params, tau0=d.tau0), "R": d.R, **_peak_json(c, self.result.peak)})


def run_mft(config: StudyConfig, fmu: str | Path, tau0: float | None = None) -> MftReport:
    """Matched filter theory of ``config`` through the section FMU ``fmu`` (:meth:`GustStudy.mft`).

    Raises
    ------
    SelfCheckError
        Unless ``0 < K <= sigma_hy`` (a truncation) and the FMU's peak is ``K`` to 0.5 %.
    """
    with FmuSession(fmu, outputs=STUDY_OUTPUTS) as session:
        result = GustStudy(config, session).mft(tau0)
    d = result.design
    if not (0.0 < d.K <= d.sigma_hy * (1 + 1e-9) and abs(result.peak.value - d.K) <= 5e-3 * d.K):
        raise SelfCheckError(f"self-check failed: K = {d.K:.6g}, sigma_hy = {d.sigma_hy:.6g}, FMU peak = "
                             f"{result.peak.value:.6g}: matched filter theory's identities do not hold here")
    return MftReport(config, result)


@dataclass(frozen=True)
class OneMinusCosineReport:
    """``gustfmu one-minus-cosine``: a tuned, given or plain 1-cos gust through the FMU.

    Attributes
    ----------
    config : StudyConfig
    result : OneMinusCosineResult
    kind : {"tuned", "given", "plain"}
    R : float or None
        The matched filter's ``R`` whose square is the gust's energy (None for a plain gust).
    H, peak_velocity : float or None
        The plain gust's gradient distance [m] and peak velocity [m/s].
    x_prime_energy : float
        The pre-image energy ``||x'||^2`` (:meth:`GustStudy.pre_image_energy`).
    """

    config: StudyConfig
    result: OneMinusCosineResult
    kind: str
    R: float | None
    H: float | None
    peak_velocity: float | None
    x_prime_energy: float

    @property
    def peak_per_unit_x_prime(self) -> float:
        """The FMU's peak per unit ``||x'||``."""
        return self.result.peak.value / np.sqrt(self.x_prime_energy)

    def to_json(self) -> dict[str, Any]:
        """The JSON document of ``gustfmu one-minus-cosine --json`` (the same keys in every kind, null where one
        does not apply)."""
        r = self.result
        return _study_document("one-minus-cosine", self.config, {
            "convention": self.config.convention.name, "n_tuned": r.n if self.kind == "tuned" else None,
            "R": self.R, "H": self.H, "peak_velocity": self.peak_velocity, "x_prime_energy": self.x_prime_energy,
            "peak_per_unit_x_prime": self.peak_per_unit_x_prime, "peak_gust_velocity": 2 * r.amplitude, "n": r.n,
            **_peak_json(self.config, r.peak)})


def run_one_minus_cosine(config: StudyConfig, fmu: str | Path, tau0: float | None = None, n: float | None = None,
                         H: float | None = None, peak_velocity: float | None = None) -> OneMinusCosineReport:
    """A 1-cos gust of ``config`` through the section FMU ``fmu``.

    With ``H`` and ``peak_velocity``: that plain gust (:meth:`GustStudy.plain_one_minus_cosine`). Else a
    gust of the matched filter's energy ``R^2`` (``tau0``): of ``n`` chords, or tuned to the largest peak.
    """
    with FmuSession(fmu, outputs=STUDY_OUTPUTS) as session:
        study = GustStudy(config, session)
        R = None
        if H is not None and peak_velocity is not None:
            kind, result = "plain", study.plain_one_minus_cosine(peak_velocity, H)
        else:
            R = study.matched_filter(tau0).R
            kind, result = ("given", study.one_minus_cosine(n, R * R)) if n is not None else ("tuned", study.tune_n(R * R))
        energy = study.pre_image_energy(result.n, result.amplitude)
    return OneMinusCosineReport(config, result, kind, R, H, peak_velocity, energy)
