r"""Design gust loads of any FMU from one identification: CS-25.341 discrete gusts, continuous turbulence, MFT.

For the outputs (default :data:`LOAD_OUTPUTS`, the section's) at one flight point
(altitude, ``F_g``, the true airspeed ``U``; ``rho`` follows the altitude through the ISA
unless it is set), every number comes from the FMU's sampled impulse responses to the
gust input (:func:`gustfmu.identification.identify`: linearity checked first, on short
records; a nonlinear FMU is refused in one line naming ``--direct``). For held inputs
they are exact: the response to any held input is their convolution
(:mod:`gustfmu_physics.identification`).

* **Discrete gusts** (CS-25.341(a)): the 1-cos gust of every gust gradient distance ``H``
  of a grid over 9.144..106.68 m, ``U_ds`` converted from EAS to TAS, handed over as its
  exact step averages. Over both signs the largest value of a linear response is its
  largest magnitude and the smallest its negative: that magnitude over the whole response
  comes from the realization, to the end of time and for a few seconds of response after
  the gust (:class:`~gustfmu_physics.identification.HeldResponses`), or without one by
  convolution over the whole impulse response. Each output's largest magnitude over all
  ``H`` is then refined by a bounded 1-D optimisation (Brent) between the grid neighbours
  of its grid extreme, the same way. Each output's critical gusts (max and min) then
  run through the FMU once, until a second after the predicted extreme: its value is
  reported, and it must equal the prediction to ``fmu_rtol`` or the analysis fails, naming
  the output.
* **Continuous turbulence** (CS-25.341(b)): ``A_bar``, ``N0`` and the correlations behind a
  rational prefilter (the MFT's; by default the ninth-order fit ``rational9``, within 0.6 %
  of the spectrum up to ``omega L / U = 10^5``, not eq 36, which leaves the section's
  ``h_ddot`` half its ``A_bar``: :data:`~gustfmu_physics.vonkarman.VON_KARMAN_FITS`);
  ``N0`` is None where the gust feeds through (infinite). ``A_bar_exact_spectrum`` is the
  von Karman spectrum's itself (eq 35, the one CS-25.341(b) names). With a realization
  they are its own, exact (:func:`~gustfmu_physics.turbulence.turbulence_statistics`: the
  Lyapunov equation; :func:`~gustfmu_physics.turbulence.exact_spectrum_rms`: quadrature of
  ``|H|^2 Phi``), and ``estimated_error`` holds the Lyapunov equation's relative residual
  and the quadrature's estimate. Without one they are the sampled cascade's of prefilter
  and FMU, with Richardson's estimate of their error from twice the step (the exact
  spectrum by quadrature of ``|F|^2 Phi`` with the FMU's sampled frequency response ``F``,
  hold included). The design value ``U_sigma A_bar`` takes the exact spectrum's ``A_bar``
  (``design_spectrum``): a rational fit is an approximation of it, labelled ``prefilter``.
* **Time-correlated loads** by matched filter theory, from the cascade's impulse
  responses: for each output ``y`` its matched excitation of unit energy (unit RMS
  turbulence), turned into a gust by the prefilter, gives ``y``'s peak ``K`` and every
  other output ``z`` at the time of ``y``'s peak. As the energy captured goes to 1,
  ``z(t_peak) / y_peak -> rho_yz A_bar_z / A_bar_y``. Each output's matched gust runs
  through the FMU, whose peak must equal ``K`` to ``peak_rtol`` (``fmu_check``). Where the
  identification has a realization (:mod:`gustfmu.identification`, step 2) the values are
  the realization's at the loads' step (its cascade in state space, only as far as every
  output holds ``energy_fraction`` of its whole energy, which the discrete Lyapunov equation
  gives; each output at ``y``'s peak is the inner product of the two cascade impulse
  responses: the convolution with the matched excitation, at its end) and the matched gust
  designed at the measured step
  (10 ms: a tenth of the steps, some 17,000 for the section) runs through the FMU, a check
  of the realization on the longest input the loads use; else the matched gust at the
  loads' step runs through the FMU and the values are the FMU's.

With ``direct`` (:func:`direct_discrete_gust_loads`) the discrete gusts run through the FMU
one by one, without superposition: the certification route for a nonlinear FMU.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import optimize

from gustfmu_contract.section import fmu_start_values
from gustfmu_physics.discrete_mft import DiscreteMatchedExcitation, matched_excitation
from gustfmu_physics.flight_point import FlightPoint, flight_point
from gustfmu_physics.flutter import stability_warning
from gustfmu_physics.identification import convolve_held, parabolic_peak, richardson
from gustfmu_physics.model import linear_validity
from gustfmu_physics.regulations import H_RANGE
from gustfmu_physics.turbulence import exact_spectrum_rms, turbulence_statistics
from gustfmu_physics.vonkarman import PrefilterFit

from .document_keys import document_units, with_deprecated_keys
from .fmu_file import read_fmu_description
from .fmu_provider import SECTION_MODELS
from .fmu_run import FmuSession, SelfCheckError, check_run_length
from .identification import BlackBox, Identification, covering, identify

__all__ = [
    "LOAD_OUTPUTS",
    "LOADS_DEFAULTS",
    "DESIGN_SPECTRUM",
    "is_section_fmu",
    "black_box_point",
    "Extreme",
    "DiscreteGustLoads",
    "ContinuousLoads",
    "CorrelatedLoad",
    "LoadsResult",
    "discrete_gust_loads",
    "direct_discrete_gust_loads",
    "continuous_loads",
    "mft_correlated_loads",
    "run_loads",
    "discrete_gust_history",
]

#: The outputs every loads analysis of the section reports.
LOAD_OUTPUTS: tuple[str, ...] = ("h", "alpha", "beta", "h_ddot", "lift", "M_alpha", "M_beta")
#: Defaults: the H grid size (CS-25.341(a)(3) asks for enough H to find the critical one),
#: the communication step [s], the MFT's captured energy fraction (the correlated values
#: converge to rho A_z / A_y with it: 0.9999 leaves them within 1e-3), the self-checks (the FMU
#: against the convolution's prediction of a discrete gust, the MFT peak against ``K``), and for
#: ``direct``: the budget of FMU runs and how long a run follows a gust [s].
LOADS_DEFAULTS: dict[str, float] = {"H_points": 20, "step": 1e-3, "energy_fraction": 0.9999, "fmu_rtol": 1e-9,
                                    "peak_rtol": 1e-6, "max_runs": 200, "settle": 5.0}
#: The spectrum of the design values ``U_sigma A_bar``.
DESIGN_SPECTRUM = "von Karman (eq 35), exact"
#: The loads' rational fit of the spectrum for ``A_bar`` and the MFT (module notes).
LOADS_PREFILTER: PrefilterFit = "rational9"
#: What a nonlinear FMU is told to use instead of the identification.
NONLINEAR_REMEDY = "superposition does not hold; run the gusts through the FMU one by one with --direct"

Progress = Callable[[str], None]


def _quiet(_: str) -> None:
    return None


def is_section_fmu(fmu: str | Path) -> bool:
    """Whether ``fmu`` is one of the section's FMUs (then its flight point is the section's)."""
    return read_fmu_description(fmu, "--fmu").coSimulation.modelIdentifier in SECTION_MODELS


def black_box_point(fmu: str | Path, settings: dict[str, float], U: float | None, altitude: float = 0.0,
                    F_g: float | None = None, Z_mo: float | None = None, R1: float | None = None,
                    R2: float | None = None, at_VD: bool = False, EAS: float | None = None,
                    Mach: float | None = None) -> FlightPoint:
    """The flight point of any FMU: the airspeed ``U`` (or ``EAS`` or ``Mach``), else its ``U`` (parameter
    or constant, or in ``settings``); ``rho`` of ``settings``, else the ISA's at ``altitude`` (:func:`flight_point`).

    Raises
    ------
    ValueError
        If there is no airspeed (one line naming ``--U``).
    """
    section = {k: v for k, v in settings.items() if k == "rho"}
    if EAS is not None or Mach is not None:
        given = {"U": U if U is not None else settings.get("U")}
        return flight_point({**section, **{k: v for k, v in given.items() if v is not None}}, altitude, F_g, Z_mo, R1,
                            R2, at_VD, EAS=EAS, Mach=Mach)
    if U is None and "U" not in settings:
        variable = {v.name: v for v in read_fmu_description(fmu, "--fmu").modelVariables}.get("U")
        if variable is None or variable.start is None or variable.type not in ("Real", "Float64"):
            raise ValueError(f"{Path(fmu).name} has no variable `U`: give the true airspeed with --U")
        U = float(variable.start)
    airspeed = float(settings["U"] if U is None else U)
    return flight_point({**section, "U": airspeed}, altitude, F_g, Z_mo, R1, R2, at_VD)


# --------------------------------------------------------------- discrete gusts
@dataclass(frozen=True)
class Extreme:
    """One extreme of an output over the discrete gusts: value, gust gradient distance, time."""

    value: float
    H: float
    time: float


@dataclass(frozen=True)
class DiscreteGustLoads:
    """CS-25.341(a) through the FMU.

    Attributes
    ----------
    H, U_ds : ndarray
        The grid of gust gradient distances [m] and their design gust velocities [m/s TAS].
    grid_max, grid_min : dict of str to ndarray
        Each output's largest and smallest value over both signs at each ``H`` of the grid.
    maximum, minimum : dict of str to Extreme
        Over all ``H`` (grid and refinement).
    histories : dict of str to dict of str to ndarray
        The FMU's outputs (and ``time``) for the gust of each output's maximum.
    """

    H: np.ndarray
    U_ds: np.ndarray
    grid_max: dict[str, np.ndarray]
    grid_min: dict[str, np.ndarray]
    maximum: dict[str, Extreme]
    minimum: dict[str, Extreme]
    histories: dict[str, dict[str, np.ndarray]] = field(repr=False)


def discrete_gust_history(point: FlightPoint, H: float, sign: float, step: float, settle: float) -> np.ndarray:
    """The held input of the 1-cos gust of ``H``: exact step averages over the gust and ``settle`` s after it."""
    return _gust(point, H, sign, step, _gust_count(point, H, step, settle))


def _gust_count(point: FlightPoint, H: float, step: float, settle: float = 0.0) -> int:
    """The steps over the gust of ``H`` (and ``settle`` s after it), checked against the run limit."""
    return check_run_length(2.0 * H / point.params.U + settle, step, "--step or `U` (a gust lasts 2 H / U)")


def _gust(point: FlightPoint, H: float, sign: float, step: float, count: int) -> np.ndarray:
    """``count`` exact step averages of the CS-25.341(a)(2) gust of ``H`` and ``sign``."""
    return point.discrete_gust(H, sign).step_averages(count, step)


def _H_grid(H: np.ndarray | None) -> np.ndarray:
    H = np.linspace(*H_RANGE, int(LOADS_DEFAULTS["H_points"])) if H is None else np.asarray(H, dtype=float)
    if H.ndim != 1 or H.size < 2:
        raise ValueError(f"`H` needs at least two gust gradient distances, got {H.tolist()!r}")
    return H


def _history(dt: float, outputs: Sequence[str], o: np.ndarray) -> dict[str, np.ndarray]:
    """An FMU run's outputs (from rest) and ``time`` from 0."""
    time = np.arange(o.shape[0] + 1) * dt
    return {"time": time, **{y: np.concatenate([[0.0], o[:, i]]) for i, y in enumerate(outputs)}}


def discrete_gust_loads(
    point: FlightPoint,
    ident: Identification,
    box: BlackBox,
    H: np.ndarray | None = None,
    refine: bool = True,
    progress: Progress = _quiet,
) -> DiscreteGustLoads:
    """The extremes of every output over the CS-25.341(a) gusts, from the realization or by convolution, checked
    through the FMU (module notes).

    Parameters
    ----------
    point : FlightPoint
    ident : Identification
        Of ``box``, at the step of the gusts.
    box : BlackBox
        The FMU the critical gusts run through.
    H : array_like, optional
        Gust gradient distances [m] within 9.144..106.68 m (default 20, evenly spaced).
    refine : bool
        Refine each extreme between its grid neighbours.

    Raises
    ------
    SelfCheckError
        If the FMU's extreme differs from the prediction by more than ``fmu_rtol`` (naming the output).
    """
    H = _H_grid(H)
    U_ds = np.asarray(point.U_ds(H))  # also checks the range
    dt, outputs, N = ident.dt, ident.outputs, ident.g.shape[0]
    counts = {float(h): _gust_count(point, h, dt) + 1
              for h in H}
    # the grid, over the whole response (a linear one: over both signs, the largest value is the largest
    # magnitude and the smallest its negative); of each only that and its step are kept
    peaks, lates = [], []
    longest = max(counts.values())  # a refinement stays between grid points

    def unit_gust(h: float) -> np.ndarray:
        """The gust of ``h``, positive, over its own steps."""
        return _gust(point, h, 1.0, dt, _gust_count(point, h, dt) + 1)

    for h in H:
        peak, late = ident.peak_magnitudes(unit_gust(float(h)), longest)
        peaks.append(peak)
        lates.append(late)
    progress(f"discrete gusts: {H.size} gust gradient distances by "
             + ("the realization" if ident.realization is not None else "convolution"))
    grid_max = {y: np.array([peak[i] for peak in peaks]) for i, y in enumerate(outputs)}
    grid_min = {y: -grid_max[y] for y in outputs}
    maximum: dict[str, Extreme] = {}
    minimum: dict[str, Extreme] = {}
    histories: dict[str, dict[str, np.ndarray]] = {}
    runs: dict[tuple[float, float, int], np.ndarray] = {}
    for i, y in enumerate(outputs):
        # the largest and the smallest value over both signs are the largest magnitude and its negative:
        # one grid extreme, one refinement of the magnitude, then each sign's critical gust
        k = int(np.argmax(grid_max[y]))
        # the record the check needs: past the grid extreme's time by a gust length
        late = int(lates[k][i])
        record = min(late + 2 * longest, counts[float(H[k])] + N)
        candidates = [float(H[k])]
        if refine:
            lo, hi = float(H[max(k - 1, 0)]), float(H[min(k + 1, H.size - 1)])

            def objective(h: float) -> float:
                return -float(ident.peak_magnitudes(unit_gust(h), longest, record, outputs=[i])[0][0])

            res = optimize.minimize_scalar(objective, bounds=(lo, hi), method="bounded",
                                           options={"xatol": 1e-3 * (hi - lo)})
            candidates.append(float(res.x))
        time = np.arange(record + 1) * dt
        predictions = {h: ident.predict(unit_gust(h), record)[:, i] for h in candidates}
        for largest, target in ((True, maximum), (False, minimum)):
            best: tuple[float, float, float, float] | None = None
            for h, predicted in predictions.items():
                for sign in (1.0, -1.0):
                    value, t = parabolic_peak(time, np.concatenate([[0.0], sign * predicted]), largest)
                    if best is None or (value > best[0] if largest else value < best[0]):
                        best = (value, h, sign, t)
            value, h, sign, t = best
            # the FMU runs until a second after the predicted extreme (its value is what is checked)
            checked = min(record, int(np.ceil(t / dt)) + max(int(round(1.0 / dt)), 10))
            key = (h, sign, checked)
            if key not in runs:
                count = _gust_count(point, h, dt) + 1
                gust = _gust(point, h, sign, dt, count)
                runs[key] = box.run(np.concatenate([gust, np.zeros(max(checked - count, 0))])[:checked], dt)
            run = _history(dt, outputs, runs[key])
            fmu_value, fmu_time = parabolic_peak(run["time"], run[y], largest)
            if abs(fmu_value - value) > LOADS_DEFAULTS["fmu_rtol"] * abs(value):
                raise SelfCheckError(f"self-check failed for {y}: the FMU's {'maximum' if largest else 'minimum'} "
                                   f"{fmu_value:.12g} over the gust of H = {h:.6g} m differs from the convolution's "
                                   f"{value:.12g} by more than {LOADS_DEFAULTS['fmu_rtol']:g} (relative)")
            target[y] = Extreme(fmu_value, h, fmu_time)
            if largest:
                histories[y] = run
        progress(f"discrete gusts: refined {y}, critical gusts through the FMU")
    return DiscreteGustLoads(H, U_ds, grid_max, grid_min, maximum, minimum, histories)


def direct_discrete_gust_loads(
    point: FlightPoint,
    box: BlackBox,
    H: np.ndarray | None = None,
    step: float = LOADS_DEFAULTS["step"],
    max_runs: int = int(LOADS_DEFAULTS["max_runs"]),
    settle: float = LOADS_DEFAULTS["settle"],
    progress: Progress = _quiet,
) -> DiscreteGustLoads:
    """CS-25.341(a) without superposition: every gust through the FMU (the certification route for a
    nonlinear FMU).

    Every ``H`` of the grid runs at both signs; then each output's largest and smallest value is
    refined by Brent between the grid neighbours, each evaluation both signs through the FMU (runs
    are shared: every output is recorded in each). A run lasts the gust and ``settle`` s after it.
    At most ``max_runs`` runs: the refinement stops where the budget ends (``runs`` in the progress).

    Raises
    ------
    ValueError
        If ``max_runs`` does not cover the grid.
    """
    H = _H_grid(H)
    U_ds = np.asarray(point.U_ds(H))
    if max_runs < 2 * H.size:
        raise ValueError(f"`--max-runs` {max_runs!r} does not cover the grid: {H.size} gust gradient distances, "
                         f"both signs, need {2 * H.size} runs")
    outputs = box.outputs
    runs: dict[tuple[float, float], dict[str, np.ndarray]] = {}

    class Budget(Exception):
        """The runs are used up."""

    def run(h: float, sign: float) -> dict[str, np.ndarray]:
        if (h, sign) not in runs:
            if len(runs) >= max_runs:
                raise Budget
            count = _gust_count(point, h, step, settle)
            runs[(h, sign)] = _history(step, outputs, box.run(_gust(point, h, sign, step, count), step))
            progress(f"discrete gusts (direct): run {len(runs)}/{max_runs}, H {h:.4f} m, sign {sign:+.0f}")
        return runs[(h, sign)]

    def extreme(h: float, y: str, largest: bool) -> tuple[float, float, float]:
        """The extreme over both signs, its sign and time."""
        best = None
        for sign in (1.0, -1.0):
            r = run(h, sign)
            value, t = parabolic_peak(r["time"], r[y], largest)
            if best is None or (value > best[0] if largest else value < best[0]):
                best = (value, sign, t)
        return best

    grid = {y: {largest: np.array([extreme(float(h), y, largest)[0] for h in H]) for largest in (True, False)}
            for y in outputs}
    maximum: dict[str, Extreme] = {}
    minimum: dict[str, Extreme] = {}
    histories: dict[str, dict[str, np.ndarray]] = {}
    for y in outputs:
        for largest, target in ((True, maximum), (False, minimum)):
            table = grid[y][largest]
            k = int(np.argmax(table) if largest else np.argmin(table))
            candidates = [float(H[k])]
            lo, hi = float(H[max(k - 1, 0)]), float(H[min(k + 1, H.size - 1)])
            found: list[float] = []

            def objective(h: float) -> float:
                found.append(h)
                value = _sample_extreme(run(h, 1.0)[y], run(h, -1.0)[y], largest)
                return -value if largest else value

            try:
                res = optimize.minimize_scalar(objective, bounds=(lo, hi), method="bounded",
                                               options={"xatol": 1e-3 * (hi - lo)})
                candidates.append(float(res.x))
            except Budget:
                candidates += [h for h in found if (h, 1.0) in runs and (h, -1.0) in runs]
                progress(f"discrete gusts (direct): the budget of {max_runs} runs ended refining {y}")
            best = None
            for h in candidates:
                value, sign, t = extreme(h, y, largest)
                if best is None or (value > best[0] if largest else value < best[0]):
                    best = (value, h, t, sign)
            target[y] = Extreme(best[0], best[1], best[2])
            if largest:
                histories[y] = runs[(best[1], best[3])]
    grid_max = {y: grid[y][True] for y in outputs}
    grid_min = {y: grid[y][False] for y in outputs}
    return DiscreteGustLoads(H, U_ds, grid_max, grid_min, maximum, minimum, histories)


def _sample_extreme(plus: np.ndarray, minus: np.ndarray, largest: bool) -> float:
    """The largest (smallest) sample of the responses to both signs."""
    return float(max(plus.max(), minus.max()) if largest else min(plus.min(), minus.min()))


# ---------------------------------------------------------- continuous turbulence
@dataclass(frozen=True)
class ContinuousLoads:
    """CS-25.341(b): ``U_sigma``, and per output ``A_bar`` (the cascade of the rational fit
    ``prefilter``), ``A_bar`` of the exact von Karman spectrum, ``N0`` (None where infinite), the design
    value ``U_sigma A_bar`` (of :data:`DESIGN_SPECTRUM`), the correlations ``rho`` and the estimated
    errors (module notes). Of a realization: exact, with the Lyapunov equation's relative residual (a
    backward error) for ``A_bar`` and the correlations, and the quadrature's estimated relative error
    for ``A_bar_exact_spectrum``. Sampled: the correlations extrapolated from ``dt`` and ``2 dt``, and
    Richardson's estimates of the step's relative error of ``A_bar`` and ``A_bar_exact_spectrum`` at
    ``dt`` and of the correlations' largest absolute one."""

    U_sigma: float
    A_bar: dict[str, float]
    A_bar_exact_spectrum: dict[str, float]
    N0: dict[str, float | None]
    design: dict[str, float]
    correlation: dict[str, dict[str, float]]
    estimated_error: dict[str, dict[str, float]] = field(default_factory=dict)
    design_spectrum: str = DESIGN_SPECTRUM
    prefilter: PrefilterFit = LOADS_PREFILTER


def continuous_loads(point: FlightPoint, ident: Identification) -> ContinuousLoads:
    """The continuous-turbulence loads of every output of ``ident`` (module notes): of its realization,
    exact, where it has one; else of its sampled cascade, extrapolated."""
    if ident.realization is not None:
        return _realized_continuous_loads(point, ident)
    fine, coarse = ident.statistics
    exact = [np.sqrt(np.diag(c)) for c in ident.exact_spectrum_covariance]
    outputs = ident.outputs
    U_sigma = point.U_sigma
    error_rational = richardson(coarse.A_bar, fine.A_bar)[1]
    error_exact = richardson(exact[1], exact[0])[1]
    # the correlations converge as dt^2 (measured at 1 ms, ninth-order fit: 1.3e-3 off the Lyapunov
    # equation's for beta-h_ddot at dt, 5.3e-3 at 2 dt, 1.1e-4 after the extrapolation)
    correlation = richardson(coarse.correlation, fine.correlation)[0]
    correlation_error = np.max(np.abs(correlation - fine.correlation), axis=1)
    return ContinuousLoads(
        U_sigma,
        {y: float(fine.A_bar[i]) for i, y in enumerate(outputs)},
        {y: float(exact[0][i]) for i, y in enumerate(outputs)},
        {y: None if ident.feedthrough[i] else float(fine.N0[i]) for i, y in enumerate(outputs)},
        {y: U_sigma * float(exact[0][i]) for i, y in enumerate(outputs)},
        {y: {z: float(correlation[i, j]) for j, z in enumerate(outputs)} for i, y in enumerate(outputs)},
        {y: {"A_bar": float(error_rational[i]), "A_bar_exact_spectrum": float(error_exact[i]),
             "correlation": float(correlation_error[i])} for i, y in enumerate(outputs)},
        prefilter=ident.prefilter,
    )


def _realized_continuous_loads(point: FlightPoint, ident: Identification) -> ContinuousLoads:
    """The continuous loads of the realization (module notes): the Lyapunov equation of the cascade of
    the rational fit, the exact spectrum by quadrature; their estimated errors are the Lyapunov
    equation's relative residual and the quadrature's estimate."""
    rational = turbulence_statistics(ident.realization, ident.U, fit=ident.prefilter)
    exact, exact_error = exact_spectrum_rms(ident.realization, ident.U)
    outputs, U_sigma = ident.outputs, point.U_sigma
    return ContinuousLoads(
        U_sigma,
        {y: rational.A_bar[y] for y in outputs},
        {y: float(exact[i]) for i, y in enumerate(outputs)},
        {y: None if ident.feedthrough[i] else rational.N0[y] for i, y in enumerate(outputs)},
        {y: U_sigma * float(exact[i]) for i, y in enumerate(outputs)},
        {y: {z: rational.correlation[y][z] for z in outputs} for y in outputs},
        {y: {"A_bar": rational.residual, "A_bar_exact_spectrum": float(exact_error[i]),
             "correlation": rational.residual} for i, y in enumerate(outputs)},
        prefilter=ident.prefilter,
    )


# --------------------------------------------------------- MFT correlated loads
@dataclass(frozen=True)
class CorrelatedLoad:
    """The MFT worst case of one output through the FMU, per unit RMS gust velocity.

    Attributes
    ----------
    peak : float
        The FMU's value of the output at the end of the matched excitation.
    K : float
        The designed peak (``sigma`` of the truncated matched filter).
    t_peak : float
        [s].
    correlated : dict of str to float
        Every output at ``t_peak``.
    fmu_check : dict
        ``{"dt", "K", "fmu_peak"}``: the step at which the matched gust ran through the FMU, its
        designed peak there and the FMU's (module notes).
    """

    peak: float
    K: float
    t_peak: float
    correlated: dict[str, float]
    fmu_check: dict[str, float] = field(default_factory=dict)


def mft_correlated_loads(
    ident: Identification,
    box: BlackBox,
    energy_fraction: float = LOADS_DEFAULTS["energy_fraction"],
    progress: Progress = _quiet,
) -> dict[str, CorrelatedLoad]:
    """For each output, its matched gust through the FMU and the others at its peak (module notes).

    Raises
    ------
    SelfCheckError
        If an FMU's peak differs from ``K`` by more than ``peak_rtol`` (naming the output).
    """
    def matched_gust(ident: Identification, c: np.ndarray, i: int, N: int
                     ) -> tuple[DiscreteMatchedExcitation, np.ndarray]:
        check_run_length(N * ident.dt, ident.dt, "--step or `U` (the MFT excitation follows L / U)")
        mft = matched_excitation(c[:N, i], ident.dt)
        return mft, convolve_held(mft.u, ident.prefilter_impulse(), N)

    realized = ident.realization is not None
    if realized:  # the cascades of the realization, as far as their horizons (module notes)
        checked = ident.resampled(ident.checks["realization"]["dt"])
        c, horizons = ident.cascade_horizons(energy_fraction)
        check_c, check_horizons = checked.cascade_horizons(energy_fraction)
    else:  # the measured g must reach the end of each excitation
        c, horizons = ident.cascade_horizons(energy_fraction)
        while max(horizons) > ident.g.shape[0]:
            ident = covering(ident, box, max(horizons), progress=progress)
            c, horizons = ident.cascade_horizons(energy_fraction)
        checked, check_c, check_horizons = ident, c, horizons
    out: dict[str, CorrelatedLoad] = {}
    for i, (y, N, M) in enumerate(zip(ident.outputs, horizons, check_horizons)):
        if realized:  # the realization's values; its matched gust at the measured step checks it through the FMU
            # every output at the peak of y's matched excitation u_k = c_y[N-1-k] / (K dt) is the
            # inner product of the cascade's impulse responses: sum_j c_z[j] c_y[j] / (K dt)
            mft = matched_excitation(c[:N, i], ident.dt)
            response = c[:N].T @ c[:N, i] / (mft.K * ident.dt)
            check, check_gust = matched_gust(checked, check_c, i, M)
            fmu_peak = float(box.run(check_gust, checked.dt)[M - 1, i])
        else:  # the FMU's values: the run is its own check
            mft, gust = matched_gust(ident, c, i, N)
            response = box.run(gust, ident.dt)[N - 1]
            check, fmu_peak = mft, float(response[i])
        if abs(fmu_peak - check.K) > LOADS_DEFAULTS["peak_rtol"] * check.K:
            raise SelfCheckError(f"self-check failed for {y}: the FMU's MFT peak {fmu_peak:.12g} at dt "
                                 f"{checked.dt:g} s differs from the designed K {check.K:.12g} by more than "
                                 f"{LOADS_DEFAULTS['peak_rtol']:g} (relative)")
        out[y] = CorrelatedLoad(float(response[i]), mft.K, mft.t_peak,
                                {z: float(response[j]) for j, z in enumerate(ident.outputs)},
                                {"dt": checked.dt, "K": check.K, "fmu_peak": fmu_peak})
        progress(f"MFT correlated loads: {y}, its matched gust through the FMU at dt {checked.dt:g} s")
    return out


# ---------------------------------------------------------------------- all
@dataclass(frozen=True)
class LoadsResult:
    """Every load of one flight point; :meth:`to_json` is the ``gustfmu loads --json`` object.

    ``continuous`` and ``mft`` are None with ``direct`` (a nonlinear FMU has no ``A_bar``).
    """

    point: FlightPoint
    discrete: DiscreteGustLoads
    continuous: ContinuousLoads | None
    mft: dict[str, CorrelatedLoad] | None
    outputs: tuple[str, ...] = LOAD_OUTPUTS
    identification: dict[str, Any] = field(default_factory=dict)
    output_units: dict[str, str] = field(default_factory=dict)

    @property
    def units(self) -> dict[str, Any]:
        """The ``units`` map of :meth:`to_json` (:func:`gustfmu.document_keys.document_units`): each output's
        unit (as the FMU declares it), and those of the other values (``A_bar`` and the MFT values are per
        m/s of RMS gust velocity)."""
        return document_units("loads", {y: self.output_units.get(y, "") for y in self.outputs})

    @property
    def linear_validity(self) -> dict[str, Any]:
        """The discrete gusts' largest gust angle ``arctan(U_ds / U)`` and pitch against the linear
        aerodynamics' limit (:func:`gustfmu_physics.model.linear_validity`)."""
        d = self.discrete
        alpha = max(abs(d.maximum["alpha"].value), abs(d.minimum["alpha"].value)) if "alpha" in d.maximum else None
        return linear_validity(float(np.max(np.abs(d.U_ds))) / self.point.params.U, alpha)

    def to_json(self) -> dict[str, Any]:
        d, c = self.discrete, self.continuous
        continuous = None if c is None else {
            "U_sigma": c.U_sigma, "A_bar": c.A_bar, "A_bar_exact_spectrum": c.A_bar_exact_spectrum, "N0": c.N0,
            "design": c.design, "design_spectrum": c.design_spectrum, "prefilter": c.prefilter,
            "correlation": c.correlation,
            "estimated_error": c.estimated_error}
        doc = {
            "discrete": {
                "H": d.H.tolist(),
                "U_ds": d.U_ds.tolist(),
                "outputs": {y: {"max": d.maximum[y].value, "H_max": d.maximum[y].H, "t_max": d.maximum[y].time,
                                "min": d.minimum[y].value, "H_min": d.minimum[y].H, "t_min": d.minimum[y].time}
                            for y in self.outputs},
            },
            "continuous": continuous,
            "mft": None if self.mft is None else {y: {"peak": m.peak, "K": m.K, "t_peak": m.t_peak,
                                                      "correlated": m.correlated, "fmu_check": m.fmu_check}
                                                  for y, m in self.mft.items()},
            "altitude": self.point.altitude,
            "rho": self.point.params.rho,
            "at_VD": self.point.at_VD,
            "flight_point": self.point.to_json(),
            "units": self.units,
            "parameters": self.point.params.as_dict(),
            "identification": self.identification,
            "linear_validity": self.linear_validity,
        }
        return with_deprecated_keys("loads", doc)


def run_loads(
    point: FlightPoint,
    session: FmuSession,
    H: np.ndarray | None = None,
    step: float = LOADS_DEFAULTS["step"],
    progress: Progress = _quiet,
    input: str = "w_G",
    outputs: Sequence[str] = LOAD_OUTPUTS,
    start_values: dict[str, float] | None = None,
    section: bool = True,
    direct: bool = False,
    max_runs: int = int(LOADS_DEFAULTS["max_runs"]),
    prefilter: PrefilterFit = LOADS_PREFILTER,
) -> LoadsResult:
    """Discrete gusts, continuous turbulence and MFT correlated loads of one flight point, from one
    identification of the FMU of ``session`` (module notes).

    Parameters
    ----------
    point : FlightPoint
        ``point.params.U`` is the airspeed of the gusts and the prefilter.
    session : FmuSession
        Recording at least ``outputs``.
    H : array_like, optional
        The grid of gust gradient distances [m].
    step : float
        Communication step [s].
    input : str
        The FMU's gust input [m/s].
    outputs : sequence of str
    start_values : dict, optional
        The FMU's parameters (for the section's FMU: beside those of ``point``, such as
        ``beta_freeplay``).
    section : bool
        The FMU is the section's: its start values are ``point``'s, its stability is checked first.
    direct : bool
        Every discrete gust through the FMU, no identification
        (:func:`direct_discrete_gust_loads`); the continuous loads and the MFT are then
        skipped (None): a nonlinear system has no ``A_bar``.
    max_runs : int
        The budget of FMU runs with ``direct``.
    prefilter : {"rational9", "eq36"}
        The rational fit of the spectrum for ``A_bar`` and the MFT (module notes).

    Raises
    ------
    ValueError
        If the section is unstable at the flight point (its loads would grow without bound).
    NonlinearFmuError
        If the FMU fails the linearity check (the message names ``--direct``).
    """
    start_values = dict(start_values or {})
    if section:
        warning = stability_warning(point.params, point.options)
        if warning:
            raise ValueError(warning + "; no design loads exist there")
        start_values = {**fmu_start_values(point.params, point.options), **start_values}
    box = BlackBox(session.path, input, outputs, start_values, session=session)
    if direct:
        discrete = direct_discrete_gust_loads(point, box, H, step, max_runs, progress=progress)
        progress(f"discrete gusts (direct): {box.runs} FMU runs, {box.steps} steps; continuous turbulence and "
                 "MFT skipped (no A_bar without superposition)")
        return LoadsResult(point, discrete, None, None, tuple(outputs), {
            "direct": True, "fmu": session.path.name, "dt": step, "fmu_runs": box.runs, "fmu_steps": box.steps,
            "max_runs": max_runs}, box.units)
    ident = identify(box, point.params.U, step, remedy=NONLINEAR_REMEDY, progress=progress, prefilter=prefilter)
    identified = {"runs": box.runs, "steps": box.steps}
    discrete = discrete_gust_loads(point, ident, box, H, progress=progress)
    continuous = continuous_loads(point, ident)
    progress("continuous turbulence: A_bar, N0, correlations; the exact spectrum")
    mft = mft_correlated_loads(ident, box, progress=progress)
    return LoadsResult(point, discrete, continuous, mft, tuple(outputs), {
        "fmu": session.path.name, "dt": ident.dt, "duration": ident.duration,
        "impulse_response_length": int(ident.g.shape[0]),
        "U": ident.U, "checks": ident.checks, "identification_runs": identified["runs"],
        "identification_steps": identified["steps"], "fmu_runs": box.runs, "fmu_steps": box.steps}, box.units)
