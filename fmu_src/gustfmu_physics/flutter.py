"""Flutter of the typical section: eq (40), ``det A(p) = 0``, and the modes against airspeed.

With R.T. Jones' approximation the flutter condition ``det A(p) = 0`` is the
eigenvalue problem of the augmented state matrix of :mod:`gustfmu_physics.model`:
the flutter speed is the lowest airspeed at which an eigenvalue crosses into the
right half-plane. :func:`find_flutter` brackets the first crossing on a grid and
refines it with Brent's method on the largest real part of the eigenvalues.

:func:`flutter_exact_theodorsen` uses Theodorsen's exact ``C(k)`` instead (the p-k
method: each mode's eigenvalue with ``C`` at its own reduced frequency); at its
flutter point ``det A(i k) = 0``. It shows how far the approximation moves the
flutter point.

``scipy.optimize`` is imported where it is used, not at module level: it loads scipy's
``_uarray`` extension, whose teardown frees a type that is still referenced when a host
that embeds Python finalises it (a scipy bug; the pythonfmu FMU in the ``ecos`` host
crashed at exit in 6 of 10 runs). The FMU needs only :func:`stability_warning`, which
imports it only for a section that is unstable.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import linalg

from .frequency import appendix_matrix
from .lti import StateSpace
from .model import build_model
from .parameters import ANALYSIS_LIMITS, FLUTTER_DEFAULTS, ModelOptions, SectionParameters, check_limit
from .theodorsen import theodorsen_function

__all__ = [
    "FLUTTER_DEFAULTS",
    "FlutterResult",
    "stability_margin",
    "stability_warning",
    "find_flutter",
    "flutter_sweep",
    "ModalBranches",
    "modal_branches",
    "pk_eigenvalue",
    "flutter_exact_theodorsen",
]


FlutterStatus = Literal["flutter", "none", "unstable_at_start"]


@dataclass(frozen=True)
class FlutterResult:
    """Result of :func:`find_flutter`.

    Attributes
    ----------
    status : {"flutter", "none", "unstable_at_start"}
        "none": no eigenvalue crosses in ``[U_start, U_stop]``; "unstable_at_start":
        already unstable at ``U_start`` (the flutter speed is below the search range).
    flutter_speed : float or None
        [m/s]; None unless ``status == "flutter"``.
    flutter_frequency : float or None
        Imaginary part of the crossing eigenvalue [rad/s] (0 for divergence).
    mode : ndarray of complex or None
        ``(h/b, alpha, beta)`` of the crossing eigenvector, scaled so that its largest
        entry is 1 (h made dimensionless with the half-chord).
    U_start, U_stop : float
        The searched range [m/s].
    """

    status: FlutterStatus
    flutter_speed: float | None
    flutter_frequency: float | None
    mode: np.ndarray | None
    U_start: float
    U_stop: float

    def describe(self) -> str:
        """One line in plain words."""
        if self.status == "none":
            return f"no flutter between U = {self.U_start:g} and {self.U_stop:g} m/s"
        if self.status == "unstable_at_start":
            return f"unstable already at U = {self.U_start:g} m/s: the flutter speed is below the search range"
        kind = "divergence" if self.flutter_frequency == 0.0 else "flutter"
        return (
            f"{kind} at U = {self.flutter_speed:.6g} m/s, frequency {self.flutter_frequency:.6g} rad/s "
            f"({self.flutter_frequency / (2 * np.pi):.4g} Hz)"
        )


def _state_matrix(params: SectionParameters, options: ModelOptions | None, controller: StateSpace | None) -> np.ndarray:
    """The section's state matrix, or the closed loop's with ``controller`` (:meth:`StateSpace.feedback`)."""
    model = build_model(params, options)
    return model.A if controller is None else model.feedback(controller).A


def stability_margin(params: SectionParameters, options: ModelOptions | None = None,
                     controller: StateSpace | None = None) -> float:
    """Largest real part of the eigenvalues of the state matrix [1/s] (< 0: stable).

    With ``controller``, of the closed loop (the controller's matrices fixed, the section at ``params``).
    """
    return float(np.max(np.linalg.eigvals(_state_matrix(params, options, controller)).real))


def stability_warning(params: SectionParameters, options: ModelOptions | None = None) -> str | None:
    """The one stability rule: a warning when the section is unstable at its airspeed.

    Returns None when every eigenvalue of the state matrix at ``params.U`` has a
    negative real part (:func:`stability_margin`); otherwise one line naming the
    airspeed and the flutter speed, the lowest crossing below it (:func:`find_flutter`).

    Examples
    --------
    >>> stability_warning(SectionParameters()) is None
    True
    >>> stability_warning(SectionParameters(U=40.0))[:60]
    'airspeed U = 40 m/s is at or above the flutter speed 36.5886'
    """
    if stability_margin(params, options) < 0.0:
        return None
    if params.U > FLUTTER_DEFAULTS["U_start"]:
        flutter = find_flutter(params, options, U_stop=params.U)
        speed = f"{flutter.flutter_speed:.6g} m/s" if flutter.flutter_speed is not None else "below 0.1 m/s"
    else:
        speed = f"below {params.U:g} m/s"
    return (
        f"airspeed U = {params.U:g} m/s is at or above the flutter speed {speed} of these parameters: "
        "the response will grow"
    )


def _search_grid(U_start: float, U_stop: float, U_step: float) -> np.ndarray:
    low = np.geomspace(U_start, min(U_step, U_stop), 12) if U_start < U_step else np.array([U_start])
    high = np.arange(low[-1], U_stop, U_step)
    return np.unique(np.concatenate([low, high, [U_stop]]))


def _validate_range(U_start: float, U_stop: float, U_step: float) -> None:
    """The search's range and grid, within :data:`~.parameters.ANALYSIS_LIMITS` (one-line ValueError)."""
    if not (np.isfinite(U_start) and U_start > 0):
        raise ValueError(f"`U_start` = {U_start!r} must be finite and > 0")
    check_limit("flutter_U_stop", U_stop, "U_stop")
    if not U_stop > U_start:
        raise ValueError(f"`U_stop` = {U_stop!r} must be > U_start = {U_start!r}")
    if not (np.isfinite(U_step) and U_step > 0):
        raise ValueError(f"`U_step` = {U_step!r} must be finite and > 0")
    points = (U_stop - U_start) / U_step
    if points > ANALYSIS_LIMITS["flutter_grid_points"][1]:
        raise ValueError(f"`U_step` = {U_step!r} makes {points:.3g} search steps from U_start = {U_start!r} to "
                         f"U_stop = {U_stop!r}; at most {ANALYSIS_LIMITS['flutter_grid_points'][1]:g} are allowed")


def find_flutter(
    params: SectionParameters | None = None,
    options: ModelOptions | None = None,
    *,
    U_start: float = FLUTTER_DEFAULTS["U_start"],
    U_stop: float = FLUTTER_DEFAULTS["U_stop"],
    U_step: float = FLUTTER_DEFAULTS["U_step"],
    rtol: float = FLUTTER_DEFAULTS["rtol"],
    controller: StateSpace | None = None,
) -> FlutterResult:
    """Lowest airspeed at which the section becomes unstable (eq 40).

    The airspeed of ``params`` is ignored; every other parameter is kept. With
    ``controller``, of the closed loop: the controller stays as it is while the
    section's airspeed changes (a controller designed for one flight point).

    Parameters
    ----------
    params : SectionParameters, optional
    options : ModelOptions, optional
    U_start, U_stop : float
        Search range [m/s]; defaults in :data:`FLUTTER_DEFAULTS`.
    U_step : float
        Largest grid step used to bracket the first crossing [m/s]. A stable-unstable-
        stable excursion narrower than this step can be missed.
    rtol : float
        Relative tolerance of the root (Brent's method).
    controller : StateSpace, optional
        A gust-load alleviation controller closing the loop (:mod:`gustfmu_physics.gla`).

    Returns
    -------
    FlutterResult

    Examples
    --------
    >>> r = find_flutter(options=ModelOptions(dof=2))
    >>> round(r.flutter_speed, 1)
    136.6
    """
    from scipy import optimize  # module notes

    params = SectionParameters() if params is None else params
    _validate_range(U_start, U_stop, U_step)

    def margin(U: float) -> float:
        return stability_margin(params.replace(U=U), options, controller)

    grid = _search_grid(U_start, U_stop, U_step)
    if margin(grid[0]) >= 0.0:
        return FlutterResult("unstable_at_start", None, None, None, U_start, U_stop)
    for U_lo, U_hi in zip(grid[:-1], grid[1:]):
        g_hi = margin(U_hi)
        if g_hi >= 0.0:
            U_f = optimize.brentq(margin, U_lo, U_hi, xtol=1e-12, rtol=rtol)
            # Take the crossing mode just past the root, where its real part is >= 0.
            U_eval = U_f * (1.0 + 4.0 * rtol) if margin(U_f) < 0.0 else U_f
            n_dof = (options or ModelOptions()).dof
            vals, vecs = np.linalg.eig(_state_matrix(params.replace(U=U_eval), options, controller))
            i = int(np.argmax(vals.real))
            mode = vecs[:n_dof, i].copy()
            mode[0] /= params.b
            mode /= mode[np.argmax(np.abs(mode))]
            return FlutterResult("flutter", float(U_f), float(abs(vals[i].imag)), mode, U_start, U_stop)
    return FlutterResult("none", None, None, None, U_start, U_stop)


def flutter_sweep(
    params: SectionParameters | None,
    name: str,
    values: np.ndarray,
    options: ModelOptions | None = None,
    **search: float,
) -> list[FlutterResult]:
    """:func:`find_flutter` for each value of one parameter (Fig. 3a sweeps ``omega_beta``).

    Parameters
    ----------
    params : SectionParameters or None
        The other parameters (default: the paper's).
    name : str
        Parameter to sweep, e.g. ``"omega_beta"``.
    values : array_like
    options : ModelOptions, optional
    **search
        Passed to :func:`find_flutter` (``U_start``, ``U_stop``, ``U_step``, ``rtol``).
    """
    params = SectionParameters() if params is None else params
    return [find_flutter(params.replace(**{name: float(v)}), options, **search) for v in np.asarray(values)]


@dataclass(frozen=True)
class ModalBranches:
    """Frequencies and damping of the structural modes against airspeed (Fig. 3b).

    Attributes
    ----------
    U : ndarray, shape (n,)
        Airspeeds [m/s].
    frequency : ndarray, shape (n, dof)
        Imaginary parts of the oscillatory eigenvalues [rad/s], ascending at each U
        (NaN where fewer oscillatory modes exist).
    damping_ratio : ndarray, shape (n, dof)
        ``-Re(lambda) / |lambda|`` of the same eigenvalues.
    """

    U: np.ndarray
    frequency: np.ndarray
    damping_ratio: np.ndarray


def modal_branches(
    params: SectionParameters | None, U: np.ndarray, options: ModelOptions | None = None
) -> ModalBranches:
    """Oscillatory eigenvalues of the state matrix for each airspeed in ``U``.

    The aerodynamic lag states add real eigenvalues; the structural modes are the
    complex pairs (one per degree of freedom while they oscillate).
    """
    params = SectionParameters() if params is None else params
    options = ModelOptions() if options is None else options
    U = np.asarray(U, dtype=float)
    n = options.dof
    freq = np.full((U.size, n), np.nan)
    zeta = np.full((U.size, n), np.nan)
    for i, Ui in enumerate(U):
        ev = build_model(params.replace(U=float(Ui)), options).eigenvalues
        ev = ev[ev.imag > 1e-9 * np.abs(ev).max()]
        ev = ev[np.argsort(ev.imag)][-n:]
        freq[i, : ev.size] = ev.imag
        zeta[i, : ev.size] = -ev.real / np.abs(ev)
    return ModalBranches(U, freq, zeta)


def _quadratic_matrices(params: SectionParameters, C: complex, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A(p; C) = A2 p^2 + A1 p + A0`` for a fixed value ``C`` of Theodorsen's function."""
    A = appendix_matrix(np.array([0.0, 1.0, -1.0]), params, np.full(3, C))[:, :n, :n]
    A0 = A[0]
    return 0.5 * (A[1] + A[2]) - A0, 0.5 * (A[1] - A[2]), A0


def pk_eigenvalue(params: SectionParameters, p0: complex, n: int, iterations: int = 100) -> complex:
    """One mode of the p-k method: ``det A(p; C(Im p)) = 0`` by fixed-point iteration on ``k``.

    ``p`` is the reduced Laplace variable (``s b / U``); ``p0`` is the starting value
    (from the Jones model). At a flutter point ``p = i k`` solves eq (40) with the
    exact ``C(k)``.
    """
    p = complex(p0)
    for _ in range(iterations):
        k = max(abs(p.imag), 1e-9)
        A2, A1, A0 = _quadratic_matrices(params, complex(theodorsen_function(k)), n)
        # companion linearisation of the quadratic eigenproblem
        eye, zero = np.eye(n), np.zeros((n, n))
        left = np.block([[zero, eye], [-A0, -A1]])
        right = np.block([[eye, zero], [zero, A2]])
        candidates = linalg.eigvals(left, right)
        candidates = candidates[np.isfinite(candidates) & (candidates.imag > 0)]
        new = complex(candidates[np.argmin(np.abs(candidates - p))])
        if abs(new - p) <= 1e-13 * max(abs(new), 1.0):
            return new
        p = new
    return p


def flutter_exact_theodorsen(
    params: SectionParameters | None = None,
    options: ModelOptions | None = None,
    initial: FlutterResult | None = None,
) -> FlutterResult:
    """Flutter point with Theodorsen's exact ``C(k)`` (p-k method), eq (40).

    For each airspeed the structural modes' eigenvalues are found with ``C`` evaluated
    at their own reduced frequency (:func:`pk_eigenvalue`, started from the Jones
    model's eigenvalues); the flutter speed is where the largest real part crosses
    zero, bracketed around the Jones flutter speed and refined with Brent's method.
    There ``p = i k`` and the corrected Appendix matrix is singular: eq (40) with the
    exact ``C(k)``, which shows how far R.T. Jones' approximation moves the flutter point.

    Parameters
    ----------
    params : SectionParameters, optional
    options : ModelOptions, optional
        Only ``dof`` matters.
    initial : FlutterResult, optional
        The Jones-model flutter point (default: :func:`find_flutter`).

    Returns
    -------
    FlutterResult
        With ``mode`` the null vector of ``A(i k)``; status "none" if no crossing is
        found within a factor 2 of the Jones flutter speed.
    """
    from scipy import optimize  # module notes

    params = SectionParameters() if params is None else params
    options = ModelOptions() if options is None else options
    initial = find_flutter(params, options) if initial is None else initial
    if initial.status != "flutter" or not initial.flutter_frequency:
        return initial
    n = options.dof

    def modes(U: float) -> np.ndarray:
        pu = params.replace(U=U)
        ev = build_model(pu, options).eigenvalues
        ev = ev[ev.imag > 0]
        starts = ev[np.argsort(ev.imag)][-n:] * pu.b / U  # the structural modes, reduced
        return np.array([pk_eigenvalue(pu, p0, n) for p0 in starts])

    def margin(U: float) -> float:
        return float(np.max(modes(U).real))

    U_J = initial.flutter_speed
    grid = U_J * np.concatenate([np.geomspace(0.5, 1.0, 8), np.geomspace(1.0, 2.0, 8)[1:]])
    values = [margin(U) for U in grid]
    for (U_lo, g_lo), (U_hi, g_hi) in zip(zip(grid, values), zip(grid[1:], values[1:])):
        if g_lo < 0.0 <= g_hi:
            U_f = optimize.brentq(margin, U_lo, U_hi, xtol=1e-12, rtol=1e-10)
            pu = params.replace(U=U_f)
            p = modes(U_f)
            j = int(np.argmax(p.real))
            k_f = float(p[j].imag)
            _, _, vh = np.linalg.svd(appendix_matrix(1j * k_f, pu, theodorsen_function(k_f))[0, :n, :n])
            mode = vh[-1].conj()
            mode[0] /= params.b
            mode /= mode[np.argmax(np.abs(mode))]
            return FlutterResult("flutter", float(U_f), k_f * U_f / params.b, mode, grid[0], grid[-1])
    return FlutterResult("none", None, None, None, float(grid[0]), float(grid[-1]))
