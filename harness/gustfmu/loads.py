r"""Design gust loads through the FMU: CS-25.341 discrete gusts, continuous turbulence, MFT correlated loads.

For the outputs :data:`LOAD_OUTPUTS` at one flight point (altitude, ``F_g``, the section's
true airspeed ``U``; ``rho`` follows the altitude through the ISA unless it is set):

* **Discrete gusts** (CS-25.341(a)): the 1-cos gust of every gust gradient distance ``H``
  of a grid over 9.144..106.68 m, both signs, run through the FMU, ``U_ds`` converted from
  EAS to TAS. Each output's largest and smallest value over all ``H`` is then refined by
  a bounded 1-D optimisation (Brent) around its grid extreme: the objective is evaluated
  by the physics package's exact held-input stepping, which the FMU equals to 1e-10 (the
  contract suite), and the refined gust is run through the FMU again; the value
  reported is the FMU's, the larger of grid and refinement.
* **Continuous turbulence** (CS-25.341(b)): ``A_bar``, ``N0`` and the correlations from
  the Lyapunov equation (:func:`gustfmu_physics.turbulence.turbulence_response`), the
  design value ``U_sigma A_bar``, and ``A_bar`` against the exact von Karman spectrum
  (eq 35) by quadrature.
* **Time-correlated loads** by matched filter theory: for each output ``y`` its MFT worst
  case of unit RMS turbulence (``consistent`` convention) through the FMU, and every
  other output ``z`` at the time of ``y``'s peak. As the energy captured goes to 1,
  ``z(t_peak) / y_peak -> rho_yz A_bar_z / A_bar_y``.

The gusts are handed to the FMU as exact step averages, so that the held input carries
the gust's impulse over every step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize

from gustfmu_contract.section import fmu_start_values
from gustfmu_physics.discrete_gust import one_minus_cosine
from gustfmu_physics.flutter import stability_warning
from gustfmu_physics.lti import HeldInputStepper, StateSpace
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import GustParameters, ModelOptions, SectionParameters
from gustfmu_physics.regulations import (
    H_RANGE,
    TURBULENCE_SCALE,
    design_gust_velocity,
    flight_profile_alleviation_factor,
    isa_density,
    turbulence_intensity,
)
from gustfmu_physics.turbulence import turbulence_response
from gustfmu_physics.vonkarman import von_karman_prefilter, von_karman_psd

from .fmu_run import FmuSession, check_run_length
from .matched_filter import default_shift, design_matched_filter, sigma_frequency

__all__ = [
    "LOAD_OUTPUTS",
    "LOADS_DEFAULTS",
    "FlightPoint",
    "flight_point",
    "Extreme",
    "DiscreteGustLoads",
    "ContinuousLoads",
    "CorrelatedLoad",
    "LoadsResult",
    "discrete_gust_loads",
    "continuous_loads",
    "mft_correlated_loads",
    "run_loads",
    "parabolic_peak",
    "settling_time",
    "discrete_gust_history",
]

#: The outputs every loads analysis reports.
LOAD_OUTPUTS: tuple[str, ...] = ("h", "alpha", "beta", "h_ddot", "lift", "M_alpha", "M_beta")
#: Defaults: the H grid size (CS-25.341(a)(3) asks for enough H to find the critical one),
#: the communication step [s], the MFT's captured energy fraction (the correlated values
#: converge to rho A_z / A_y with it: 0.9999 leaves them within 1e-3).
LOADS_DEFAULTS: dict[str, float] = {"H_points": 20, "step": 1e-3, "energy_fraction": 0.9999}

Progress = Callable[[str], None]


def _quiet(_: str) -> None:
    return None


@dataclass(frozen=True)
class FlightPoint:
    """Where the loads are computed.

    Attributes
    ----------
    params : SectionParameters
        ``U`` the true airspeed; ``rho`` the ISA density of ``altitude`` unless it was set.
    options : ModelOptions
    altitude : float
        [m].
    F_g : float
        Flight profile alleviation factor.
    at_VD : bool
        The design dive speed (half the reference gust velocities).
    """

    params: SectionParameters
    options: ModelOptions
    altitude: float
    F_g: float
    at_VD: bool

    @property
    def U_sigma(self) -> float:
        """CS-25.341(b): the design RMS gust velocity [m/s TAS]."""
        return turbulence_intensity(self.altitude, self.F_g, self.at_VD)

    def U_ds(self, H: np.ndarray | float) -> np.ndarray | float:
        """CS-25.341(a)(4): the design gust velocity at ``H`` [m/s TAS].

        EAS to TAS with the section's density, ``sqrt(rho_0 / rho)``: the ISA density of
        the altitude, or the one the user set (the gust and the aerodynamics agree).
        """
        tas_per_eas = math.sqrt(isa_density(0.0) / self.params.rho)
        return tas_per_eas * design_gust_velocity(H, self.altitude, self.F_g, self.at_VD)


def flight_point(
    settings: dict[str, float],
    altitude: float = 0.0,
    F_g: float | None = None,
    Z_mo: float | None = None,
    R1: float | None = None,
    R2: float | None = None,
    at_VD: bool = False,
    options: ModelOptions | None = None,
) -> FlightPoint:
    """The flight point of ``settings`` (``--set`` values) at ``altitude``.

    ``F_g`` is given, or computed from ``Z_mo``, ``R1``, ``R2`` (CS-25.341(a)(6)); with
    neither it is 1. ``rho`` follows ``altitude`` unless ``settings`` has it.

    Raises
    ------
    ValueError
        For an altitude outside 0..18288 m, ``F_g`` outside (0, 1], both ``F_g`` and
        ``Z_mo/R1/R2``, or an incomplete ``Z_mo/R1/R2``.
    """
    profile = (Z_mo, R1, R2)
    if F_g is not None and any(v is not None for v in profile):
        raise ValueError("give `F_g` or `Z_mo`, `R1`, `R2`, not both")
    if any(v is not None for v in profile):
        if any(v is None for v in profile):
            raise ValueError("`Z_mo`, `R1` and `R2` go together (CS-25.341(a)(6))")
        F_g = flight_profile_alleviation_factor(altitude, Z_mo, R1, R2)
    F_g = 1.0 if F_g is None else float(F_g)
    if not (math.isfinite(F_g) and 0.0 < F_g <= 1.0):
        raise ValueError(f"`F_g` = {F_g!r} is out of range: it must be in (0, 1]")
    section = {k: v for k, v in settings.items() if k in SectionParameters.__dataclass_fields__}
    section.setdefault("rho", isa_density(altitude))  # also checks the altitude
    return FlightPoint(SectionParameters().replace(**section), options or ModelOptions(), float(altitude), F_g, at_VD)


def parabolic_peak(time: np.ndarray, values: np.ndarray, largest: bool = True) -> tuple[float, float]:
    """The largest (or smallest) value of samples and its time, refined by the parabola through
    the extreme sample and its neighbours."""
    v = np.asarray(values) if largest else -np.asarray(values)
    i = int(np.argmax(v))
    if 0 < i < v.size - 1 and (denom := v[i - 1] - 2 * v[i] + v[i + 1]) < 0:
        s = 0.5 * (v[i - 1] - v[i + 1]) / denom
        peak = v[i] - 0.25 * (v[i - 1] - v[i + 1]) * s
    else:
        s, peak = 0.0, v[i]
    t = float(time[i] + s * (time[1] - time[0]))
    return (float(peak) if largest else float(-peak)), t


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


def settling_time(system: StateSpace) -> float:
    """How long a response is followed after its excitation ends [s]: four periods of the slowest
    oscillatory mode (a free decay peaks within them), or the slowest real mode's decay to 1 %
    where no mode oscillates."""
    ev = system.eigenvalues
    oscillating = ev.imag[ev.imag > 1e-9]
    if oscillating.size:
        return 4 * 2 * np.pi / float(np.min(oscillating))
    return np.log(100.0) / float(-np.max(ev.real))


def discrete_gust_history(point: FlightPoint, H: float, sign: float, step: float, settle: float) -> np.ndarray:
    """The held input of the 1-cos gust of ``H``: exact step averages over the gust and ``settle`` s after it."""
    length = 2.0 * H / point.params.U
    count = check_run_length(length + settle, step, "--step or `U` (a gust lasts 2 H / U)")
    gust = one_minus_cosine(np.arange(count + 1) * step, length, sign * 0.5 * float(point.U_ds(H)))
    return np.diff(gust.integral) / step


def _fmu_gust(session: FmuSession, point: FlightPoint, H: float, sign: float, step: float,
              settle: float) -> dict[str, np.ndarray]:
    result = session.simulate({"w_G": discrete_gust_history(point, H, sign, step, settle)}, step,
                              fmu_start_values(point.params, point.options))
    return {"time": result.time, **result.outputs}


def discrete_gust_loads(
    point: FlightPoint,
    session: FmuSession,
    H: np.ndarray | None = None,
    step: float = LOADS_DEFAULTS["step"],
    refine: bool = True,
    progress: Progress = _quiet,
) -> DiscreteGustLoads:
    """The extremes of every output over the CS-25.341(a) gusts (module notes).

    Parameters
    ----------
    point : FlightPoint
    session : FmuSession
        Recording at least :data:`LOAD_OUTPUTS`.
    H : array_like, optional
        Gust gradient distances [m] within 9.144..106.68 m (default 20, evenly spaced).
    step : float
        Communication step [s].
    refine : bool
        Refine each extreme between its grid neighbours.
    """
    H = np.linspace(*H_RANGE, int(LOADS_DEFAULTS["H_points"])) if H is None else np.asarray(H, dtype=float)
    if H.ndim != 1 or H.size < 2:
        raise ValueError(f"`H` needs at least two gust gradient distances, got {H.tolist()!r}")
    U_ds = np.asarray(point.U_ds(H))  # also checks the range
    model = build_model(point.params, point.options)
    settle = settling_time(model)
    runs: dict[tuple[float, float], dict[str, np.ndarray]] = {}

    def fmu_run(h: float, sign: float) -> dict[str, np.ndarray]:
        """The FMU's response to the gust of ``h`` and ``sign``, run once."""
        if (h, sign) not in runs:
            runs[(h, sign)] = _fmu_gust(session, point, h, sign, step, settle)
        return runs[(h, sign)]

    for i, h in enumerate(H):
        for sign in (1.0, -1.0):
            fmu_run(float(h), sign)
        progress(f"discrete gusts: H {i + 1}/{H.size} = {h:.2f} m")
    grid_max = {y: np.array([max(runs[(float(h), s)][y].max() for s in (1.0, -1.0)) for h in H]) for y in LOAD_OUTPUTS}
    grid_min = {y: np.array([min(runs[(float(h), s)][y].min() for s in (1.0, -1.0)) for h in H]) for y in LOAD_OUTPUTS}
    stepper = HeldInputStepper(model.select(inputs="w_G"))

    def physics_extreme(h: float, y: str, largest: bool) -> float:
        _, out = stepper.simulate(discrete_gust_history(point, h, 1.0, step, settle), step)
        values = out[:, model.output_names.index(y)]
        return max(values.max(), -values.min()) if largest else min(values.min(), -values.max())

    maximum: dict[str, Extreme] = {}
    minimum: dict[str, Extreme] = {}
    histories: dict[str, dict[str, np.ndarray]] = {}
    for y in LOAD_OUTPUTS:
        for largest, table, target in ((True, grid_max[y], maximum), (False, grid_min[y], minimum)):
            i = int(np.argmax(table) if largest else np.argmin(table))
            candidates = [float(H[i])]
            if refine:
                lo, hi = float(H[max(i - 1, 0)]), float(H[min(i + 1, H.size - 1)])
                res = optimize.minimize_scalar(lambda h: -physics_extreme(h, y, largest) if largest else
                                               physics_extreme(h, y, largest), bounds=(lo, hi), method="bounded",
                                               options={"xatol": 1e-3 * (hi - lo)})
                candidates.append(float(res.x))
            best: tuple[float, float, float, dict[str, np.ndarray]] | None = None
            for h in candidates:
                for sign in (1.0, -1.0):
                    run = fmu_run(h, sign)
                    value, t = parabolic_peak(run["time"], run[y], largest)
                    if best is None or (value > best[0] if largest else value < best[0]):
                        best = (value, h, t, run)
            target[y] = Extreme(best[0], best[1], best[2])
            if largest:
                histories[y] = best[3]
        progress(f"discrete gusts: refined {y}")
    return DiscreteGustLoads(H, U_ds, grid_max, grid_min, maximum, minimum, histories)


# ---------------------------------------------------------- continuous turbulence
@dataclass(frozen=True)
class ContinuousLoads:
    """CS-25.341(b): ``U_sigma``, and per output ``A_bar`` (Lyapunov), ``A_bar`` against the exact
    spectrum (quadrature of eq 35), ``N0`` (None where infinite), the design value
    ``U_sigma A_bar`` and the correlations ``rho``."""

    U_sigma: float
    A_bar: dict[str, float]
    A_bar_exact_spectrum: dict[str, float]
    N0: dict[str, float | None]
    design: dict[str, float]
    correlation: dict[str, dict[str, float]]


def continuous_loads(point: FlightPoint) -> ContinuousLoads:
    """The continuous-turbulence loads of every output (module notes)."""
    response = turbulence_response(point.params, point.options)
    section = build_model(point.params, point.options).select(inputs="w_G")
    gust = GustParameters(L=TURBULENCE_SCALE, sigma_g=1.0)

    def exact(y: str) -> float:
        return sigma_frequency(section.select(y), lambda w: 2 * np.pi * von_karman_psd(w, gust, point.params.U))

    U_sigma = point.U_sigma
    return ContinuousLoads(
        U_sigma,
        {y: response.A_bar[y] for y in LOAD_OUTPUTS},
        {y: exact(y) for y in LOAD_OUTPUTS},
        {y: response.N0[y] for y in LOAD_OUTPUTS},
        {y: U_sigma * response.A_bar[y] for y in LOAD_OUTPUTS},
        {y: {z: response.correlation[y][z] for z in LOAD_OUTPUTS} for y in LOAD_OUTPUTS},
    )


# --------------------------------------------------------- MFT correlated loads
@dataclass(frozen=True)
class CorrelatedLoad:
    """The MFT worst case of one output through the FMU, per unit RMS gust velocity.

    Attributes
    ----------
    peak : float
        The FMU's value of the output at the design time ``t_peak`` (the shift of eq 4).
    K : float
        The designed peak (``sigma`` of the truncated matched filter).
    t_peak : float
        [s].
    correlated : dict of str to float
        Every output at ``t_peak``.
    """

    peak: float
    K: float
    t_peak: float
    correlated: dict[str, float]


def mft_correlated_loads(
    point: FlightPoint,
    session: FmuSession,
    step: float = LOADS_DEFAULTS["step"],
    energy_fraction: float = LOADS_DEFAULTS["energy_fraction"],
    progress: Progress = _quiet,
) -> dict[str, CorrelatedLoad]:
    """For each output, its matched-filter worst case through the FMU and the others at its peak."""
    section = build_model(point.params, point.options).select(inputs="w_G")
    prefilter = von_karman_prefilter(GustParameters(L=TURBULENCE_SCALE, sigma_g=1.0), point.params.U)
    out: dict[str, CorrelatedLoad] = {}
    for y in LOAD_OUTPUTS:
        j = section.output_names.index(y)
        system = section.series(prefilter).select(j)
        rate = -float(np.max(system.eigenvalues.real))
        check_run_length(np.log(1.0 / (1.0 - energy_fraction)) / (2.0 * rate), step,
                         "--step or `U` (the MFT shift follows L / U)")
        tau0 = default_shift(system, energy_fraction, step=1.0)
        n0 = int(round(tau0 / step))
        duration = n0 * step + settling_time(section)
        design = design_matched_filter(section, prefilter, j, n0 * step, step, duration)
        result = session.simulate({"w_G": design.w_g_held}, step, fmu_start_values(point.params, point.options))
        out[y] = CorrelatedLoad(float(result[y][n0]), design.K, float(result.time[n0]),
                                {z: float(result[z][n0]) for z in LOAD_OUTPUTS})
        progress(f"MFT correlated loads: {y}")
    return out


# ---------------------------------------------------------------------- all
@dataclass(frozen=True)
class LoadsResult:
    """Every load of one flight point; :meth:`to_json` is the ``gustfmu loads --json`` object."""

    point: FlightPoint
    discrete: DiscreteGustLoads
    continuous: ContinuousLoads
    mft: dict[str, CorrelatedLoad]

    def to_json(self) -> dict[str, Any]:
        d, c = self.discrete, self.continuous
        return {
            "discrete": {
                "H": d.H.tolist(),
                "U_ds": d.U_ds.tolist(),
                "outputs": {y: {"max": d.maximum[y].value, "H_max": d.maximum[y].H, "t_max": d.maximum[y].time,
                                "min": d.minimum[y].value, "H_min": d.minimum[y].H, "t_min": d.minimum[y].time}
                            for y in LOAD_OUTPUTS},
            },
            "continuous": {"U_sigma": c.U_sigma, "A_bar": c.A_bar, "A_bar_exact_spectrum": c.A_bar_exact_spectrum,
                           "N0": c.N0, "design": c.design, "correlation": c.correlation},
            "mft": {y: {"peak": m.peak, "K": m.K, "t_peak": m.t_peak, "correlated": m.correlated}
                    for y, m in self.mft.items()},
            "altitude": self.point.altitude,
            "rho": self.point.params.rho,
            "Fg": self.point.F_g,
            "at_VD": self.point.at_VD,
            "parameters": self.point.params.as_dict(),
        }


def run_loads(
    point: FlightPoint,
    session: FmuSession,
    H: np.ndarray | None = None,
    step: float = LOADS_DEFAULTS["step"],
    progress: Progress = _quiet,
) -> LoadsResult:
    """Discrete gusts, continuous turbulence and MFT correlated loads of one flight point.

    Raises
    ------
    ValueError
        If the section is unstable at the flight point (its loads would grow without bound).
    """
    warning = stability_warning(point.params, point.options)
    if warning:
        raise ValueError(warning + "; no design loads exist there")
    discrete = discrete_gust_loads(point, session, H, step, progress=progress)
    continuous = continuous_loads(point)
    progress("continuous turbulence: A_bar, N0, correlations")
    mft = mft_correlated_loads(point, session, step, progress=progress)
    return LoadsResult(point, discrete, continuous, mft)
