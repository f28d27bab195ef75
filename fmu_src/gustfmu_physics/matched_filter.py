r"""Matched filter theory (eqs 1-17, 43): the worst-case excitation and its critical gust.

All signals are functions of a convention's working time (reduced time ``tau`` for
``paper``, seconds for ``consistent``; :mod:`gustfmu_physics.conventions`), and every
energy is an integral over it.

With ``H_y = G H`` (eq 42) for the selected response and its impulse response
``h_y`` (eq 43):

* ``sigma_hy^2 = int_0^inf h_y^2`` (eqs 8-10), computed three ways: the Lyapunov
  equation ``A P + P A^T + B B^T = 0`` (``sigma^2 = C P C^T``, exact), the integral of
  the impulse response squared on a grid, and ``(1/2pi) int |H_y(i w)|^2 dw``;
* the matched excitation ``x(tau) = h_y(tau0 - tau) / K`` on ``[0, tau0]`` (eq 4) with
  ``K^2 = int_0^tau0 h_y^2``, so that ``int x^2 = 1``; the response to it peaks at
  ``tau0`` with the value ``K`` (eqs 7-10, with ``K`` the truncated ``sigma_hy``);
* the critical gust ``w_g = G * x`` (eqs 12, 13) and ``R = sqrt(int w_g^2)`` (eq 45).

The FMU holds its input over each communication step. The gust is therefore handed
to it as the exact average of ``w_g`` over each step: the held value with the same
impulse as the gust, which makes the FMU's response differ from the continuous one
only by ``O((omega dt)^2 / 12)`` (2e-4 at the plunge mode for the default steps).
Those averages are exact: the prefilter, driven by the matched excitation written as
the stable, time-reversed system ``xi(tau) = e^{A_y (tau0 - tau)} B_y``, is advanced
with one block exponential per step (Van Loan), and an integrator state gives the
step averages.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import integrate, linalg

from .lti import StateSpace

__all__ = [
    "MFT_DEFAULTS",
    "sigma_lyapunov",
    "sigma_impulse",
    "sigma_frequency",
    "frequency_variances",
    "truncated_energy",
    "default_shift",
    "MatchedFilter",
    "design_matched_filter",
]

#: ``tau0`` of the ``paper`` convention (reduced time), and the energy fraction that
#: sets the default shift under ``consistent`` (where the impulse response decays on
#: the prefilter's time scale, L/U, tens of seconds).
MFT_DEFAULTS: dict[str, float] = {"tau0_paper": 80.0, "energy_fraction": 0.999}


def _gramian(system: StateSpace) -> np.ndarray:
    if np.max(system.eigenvalues.real) >= 0.0:
        raise ValueError(
            "the system is not stable (an eigenvalue has a real part >= 0): the airspeed is at or above "
            "the flutter speed, and matched filter theory needs a decaying impulse response"
        )
    return linalg.solve_continuous_lyapunov(system.A, -system.B @ system.B.T)


def sigma_lyapunov(system: StateSpace) -> float:
    """``sigma_hy`` from the controllability Gramian (exact). Single output, ``D = 0``."""
    P = _gramian(system)
    return float(np.sqrt((system.C @ P @ system.C.T)[0, 0]))


def truncated_energy(system: StateSpace, tau0: float) -> float:
    """``K^2 = int_0^tau0 h_y^2 = C (P - e^{A tau0} P e^{A^T tau0}) C^T``."""
    P = _gramian(system)
    E = linalg.expm(system.A * tau0)
    return float((system.C @ (P - E @ P @ E.T) @ system.C.T)[0, 0])


#: Samples of the impulse response computed from one block of states (:func:`sigma_impulse`).
_IMPULSE_BLOCK = 512


def _slowest_decay(system: StateSpace) -> float:
    return float(-np.max(system.eigenvalues.real))


def sigma_impulse(system: StateSpace, step: float | None = None, tail: float = 1e-9) -> float:
    """``sigma_hy`` from the impulse response on a grid (trapezoidal rule).

    The grid runs until the slowest mode's energy has decayed to ``tail``. As
    ``h_y`` starts from zero with zero slope (relative degree >= 2), the rule's error
    falls off with a high power of the step. The samples ``h_k = C e^{A k step} B`` are
    computed in blocks of :data:`_IMPULSE_BLOCK`, ``h_{jm+i} = (C Phi^{jm}) (Phi^i B)``:
    a thousand matrix products instead of one per sample (370,000 for the paper's section).
    """
    rate = _slowest_decay(system)
    fast = float(np.max(np.abs(system.eigenvalues)))
    step = (0.2 / fast) if step is None else step
    horizon = np.log(1.0 / tail) / (2.0 * rate)
    n = int(np.ceil(horizon / step))
    Phi = linalg.expm(system.A * step)
    m = min(n + 1, _IMPULSE_BLOCK)
    columns = np.empty((system.n_states, m))  # Phi^i B, i < m
    columns[:, 0] = system.B[:, 0]
    for i in range(1, m):
        columns[:, i] = Phi @ columns[:, i - 1]
    Phi_m = np.linalg.matrix_power(Phi, m)
    row = system.C[0].copy()  # C Phi^{jm}
    samples = []
    for _ in range(-(-(n + 1) // m)):
        samples.append(row @ columns)
        row = row @ Phi_m
    h = np.concatenate(samples)[: n + 1]
    total = float(np.sum(h * h)) - 0.5 * (h[0] ** 2 + h[n] ** 2)
    return float(np.sqrt(total * step))


def frequency_variances(system: StateSpace, weight: Callable[[np.ndarray], np.ndarray | float] | None = None,
                        epsrel: float = 1e-11) -> tuple[np.ndarray, np.ndarray]:
    """``(1/pi) int_0^inf |H_y(i w)|^2 weight(w) dw`` of every output ``y`` (adaptive Gauss-Kronrod
    quadrature, all outputs at once), and the estimated relative error of each.

    ``weight`` (of an array of frequencies; a constant is broadcast) defaults to 1 (then the values
    are ``sigma_hy^2``, eqs 8-10). With ``weight = 2 pi Phi`` (eq 35) they are the variances of the response to the exact von Karman
    spectrum instead of its rational fit. The range is split at the modes' frequencies, where lightly
    damped modes make narrow peaks, and the tail beyond ten times the fastest mode is mapped onto a
    finite interval. Each output is scaled by its integrand's largest mass per unit of ``log w`` on a
    grid first, so that outputs of different units are resolved alike. The integrand takes the nodes of
    each region (``scipy.integrate.cubature``'s Gauss-Kronrod 21 and its error estimate) in one batched
    solve: half the time of one call per node. A quadrature that stops unconverged (at
    ``max_subdivisions``) shows it in the estimated error it returns.

    Raises
    ------
    ValueError
        If the system has more than one input.
    """
    if system.n_inputs != 1:
        raise ValueError(f"`system` must have one input, not {system.n_inputs}")
    A, B, C, D = system.A, system.B, system.C, system.D[:, 0]
    identity = np.eye(system.n_states)

    def density(w: np.ndarray) -> np.ndarray:  # shape (m,) -> (m, p)
        if system.n_states:
            x = np.linalg.solve(1j * w[:, None, None] * identity - A, np.broadcast_to(B, (w.size, *B.shape)))
            response = x[..., 0] @ C.T + D
        else:
            response = np.broadcast_to(D.astype(complex), (w.size, D.size))
        factor = 1.0 if weight is None else np.broadcast_to(np.asarray(weight(w), dtype=float), w.shape)[:, None]
        return (response.real**2 + response.imag**2) * factor

    ev = system.eigenvalues
    points = [0.0]
    for v in ev:
        if v.imag > 0:  # a peak of half-width ~ |Re v| at ~ Im v
            points += [max(v.imag - 20 * abs(v.real), 0.0), v.imag, v.imag + 20 * abs(v.real)]
    top = 10.0 * float(np.max(np.abs(ev))) if ev.size else 1.0
    points = sorted(set(p for p in points if p < top)) + [top]
    grid = np.concatenate([top * np.logspace(-8, 2, 400), [p for p in points if p > 0]])
    scale = np.max(density(grid) * grid[:, None], axis=0)
    scale[scale == 0.0] = 1.0

    def scaled(x: np.ndarray) -> np.ndarray:  # x shape (m, 1)
        return density(x[:, 0]) / scale

    def tail(x: np.ndarray) -> np.ndarray:  # w = top / u, dw = top / u^2 du, u in (0, 1]
        u = x[:, 0]
        return scaled(top / u[:, None]) * (top / (u * u))[:, None]

    body = integrate.cubature(scaled, [0.0], [top], rtol=epsrel, points=[[p] for p in points[1:-1]],
                              max_subdivisions=4000)
    rest = integrate.cubature(tail, [0.0], [1.0], rtol=epsrel, max_subdivisions=4000)
    total = body.estimate + rest.estimate
    with np.errstate(divide="ignore", invalid="ignore"):
        error = np.where(total > 0, (body.error + rest.error) / total, 0.0)
    return total * scale / np.pi, error


def sigma_frequency(system: StateSpace, weight: Callable[[np.ndarray], np.ndarray | float] | None = None) -> float:
    """``sigma_hy`` of the first output for the first input from ``(1/pi) int_0^inf |H_y(i w)|^2 weight(w) dw``
    (:func:`frequency_variances`)."""
    return float(np.sqrt(frequency_variances(system.select(0, 0), weight)[0][0]))


@dataclass(frozen=True)
class MatchedFilter:
    """The matched excitation and critical gust on a working-time grid.

    Attributes
    ----------
    sigma_hy : float
        Infinite-horizon ``sigma_hy`` (Lyapunov).
    tau0 : float
        Shift of eq (4) [working time].
    K : float
        ``sqrt(int_0^tau0 h_y^2)``: the MFT peak (eq 10 with the truncated waveform).
    step : float
        Grid step [working time]; ``time[k] = k step``.
    time : ndarray, shape (N + 1,)
    x : ndarray, shape (N + 1,)
        Matched excitation at the grid points (zero after ``tau0``), unit energy.
    w_g : ndarray, shape (N + 1,)
        Critical gust at the grid points [m/s].
    w_g_held : ndarray, shape (N,)
        Exact average of ``w_g`` over each step: the FMU's held input.
    R : float
        ``sqrt(int w_g^2)`` over the whole response (eq 45), including the prefilter's
        decay after ``tau0`` (computed exactly from the state at the end of the grid).
    energy_fraction : float
        ``K^2 / sigma_hy^2``.
    """

    sigma_hy: float
    tau0: float
    K: float
    step: float
    time: np.ndarray
    x: np.ndarray
    w_g: np.ndarray
    w_g_held: np.ndarray
    R: float
    energy_fraction: float


def default_shift(system: StateSpace, fraction: float = MFT_DEFAULTS["energy_fraction"], step: float = 1.0) -> float:
    """Smallest multiple of ``step`` whose truncated energy is at least ``fraction`` of ``sigma_hy^2``."""
    total = sigma_lyapunov(system) ** 2
    P = _gramian(system)
    Phi = linalg.expm(system.A * step)
    E = np.eye(system.n_states)
    c = system.C
    for k in range(1, 1_000_000):
        E = Phi @ E
        if (c @ (P - E @ P @ E.T) @ c.T)[0, 0] >= fraction * total:
            return k * step
    raise ValueError("the impulse response does not reach the requested energy fraction")


def design_matched_filter(
    section: StateSpace,
    prefilter: StateSpace,
    output: int,
    tau0: float,
    step: float,
    duration: float,
) -> MatchedFilter:
    """Matched excitation, critical gust and its step averages (module notes).

    Parameters
    ----------
    section : StateSpace
        The section in working time (input ``w_G``, outputs ``h, alpha, beta, ...``).
    prefilter : StateSpace
        ``G`` in working time.
    output : int
        Response: 0 (h), 1 (alpha) or 2 (beta).
    tau0 : float
        Shift of eq (4), a multiple of ``step`` [working time].
    step : float
        Communication step [working time].
    duration : float
        Length of the grid (>= ``tau0``) [working time].

    Returns
    -------
    MatchedFilter
    """
    n0 = int(round(tau0 / step))
    if n0 < 1 or abs(n0 * step - tau0) > 1e-9 * tau0:
        raise ValueError(f"`tau0` = {tau0!r} must be a positive multiple of the step {step!r}")
    N = int(round(duration / step))
    if N < n0:
        raise ValueError(f"`duration` = {duration!r} must be >= `tau0` = {tau0!r}")
    Hy = section.series(prefilter).select(output)
    sigma = sigma_lyapunov(Hy)
    K = float(np.sqrt(truncated_energy(Hy, tau0)))

    # xi_j = e^{A_y (tau0 - t_j)} B_y for t_j <= tau0, computed backwards (stable).
    Phi_y = linalg.expm(Hy.A * step)
    xi = np.empty((n0 + 1, Hy.n_states))
    xi[n0] = Hy.B[:, 0]
    for j in range(n0 - 1, -1, -1):
        np.dot(Phi_y, xi[j + 1], out=xi[j])
    x = np.zeros(N + 1)
    x[: n0 + 1] = xi @ Hy.C[0] / K

    # Prefilter with an integrator of its output: z = [x_G; int w_g].
    nG = prefilter.n_states
    Az = np.zeros((nG + 1, nG + 1))
    Az[:nG, :nG] = prefilter.A
    Az[nG, :nG] = prefilter.C[0]
    Bz = np.zeros(nG + 1)
    Bz[:nG] = prefilter.B[:, 0]
    # Over a step ending at t_{j+1} <= tau0: z+ = e^{Az h} z + W xi_{j+1},
    # W = int_0^h e^{Az q} (Bz C_y / K) e^{A_y q} dq = [expm([[Az, M], [0, -A_y]] h)]_12 e^{A_y h}.
    M = np.outer(Bz, Hy.C[0]) / K
    ny = Hy.n_states
    big = np.zeros((nG + 1 + ny, nG + 1 + ny))
    big[: nG + 1, : nG + 1] = Az
    big[: nG + 1, nG + 1 :] = M
    big[nG + 1 :, nG + 1 :] = -Hy.A
    E = linalg.expm(big * step)
    Phi_z = E[: nG + 1, : nG + 1]
    W = E[: nG + 1, nG + 1 :] @ Phi_y
    z = np.zeros((N + 1, nG + 1))
    forced = np.empty(nG + 1)
    for j in range(N):
        np.dot(Phi_z, z[j], out=z[j + 1])
        if j < n0:
            z[j + 1] += np.dot(W, xi[j + 1], out=forced)
    w_g = z[:, :nG] @ prefilter.C[0]
    w_g_held = np.diff(z[:, nG]) / step
    # energy of w_g: the grid (trapezoid) plus the exact decay after its end
    Pobs = linalg.solve_continuous_lyapunov(prefilter.A.T, -np.outer(prefilter.C[0], prefilter.C[0]))
    tail = float(z[N, :nG] @ Pobs @ z[N, :nG])
    R = float(np.sqrt(integrate.trapezoid(w_g**2, dx=step) + tail))
    return MatchedFilter(sigma, float(tau0), K, float(step), np.arange(N + 1) * step, x, w_g, w_g_held, R, K * K / (sigma * sigma))
