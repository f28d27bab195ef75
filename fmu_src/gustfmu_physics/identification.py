r"""Loads of a linear system from its sampled impulse response: the math of one identification.

A linear system whose input is held over each step of length ``dt`` and whose output is
read at the end of each step (an FMU in co-simulation) is its sampled impulse response
``g_j`` (:mod:`gustfmu_physics.discrete_mft`): the response to any held input ``u_k`` is
the discrete convolution

.. math::

    o_k = \sum_{j=0}^{k} g_{k-j}\, u_j ,

exact for held inputs (:func:`convolve_held`, by FFT). A continuous input ``w(t)`` is
handed over as its exact step averages ``u_k = (1/dt) \int_{t_k}^{t_{k+1}} w``, the
held value with the same impulse (:meth:`gustfmu_physics.discrete_gust.GustShape.step_averages`,
from the exact integral of ``w``: any gust shape).

**Continuous turbulence, rational prefilter.** Held unit white noise through the
sampled prefilter then the system is the sampled cascade with impulse response ``c``
(:func:`cascade_impulse`). Its statistics (:func:`cascade_statistics`) are sums: the
output covariance ``Sigma = c^T c / dt`` (``A_bar = sqrt(diag)``, the correlations
``rho``), and ``N0 = sigma_d / (2 pi A_bar)`` (Rice) from the differenced output
``d_k = (o_k - o_{k-1}) / dt``, whose impulse response is ``(c_k - c_{k-1}) / dt``.
They converge as ``dt^2`` (as ``dt`` for an output with direct feedthrough, where the held
input lags the continuous one by half a step); :func:`richardson` estimates the error from
two steps.

**An exact reduced model.** The sampled impulse response of an FMU that is a linear ODE
with held inputs is that of the sampled system ``z_{k+1} = Phi z_k + Gamma u_k``,
``o_k = C z_{k+1} + D u_k``: ``o_0 = C Gamma + D`` and ``o_k = C Phi^k Gamma``. The
eigensystem realization algorithm (ERA, Juang & Pappa 1985) recovers
``(Phi, Gamma, C Phi, C Gamma + D)`` up to a change of state from a few hundred samples, its
order from the gap in the Hankel matrix's singular values, and the held-input sampling is
inverted by one matrix logarithm, ``log [[Phi, Gamma], [0, 1]] = [[A, B], [0, 0]] dt``
(:func:`realize`). The continuous ``(A, B, C, D)`` then gives the impulse response at any
step and of any length without the FMU, exact as long as no mode lies beyond the Nyquist
frequency ``pi / dt`` of the measured step (a sample at another step shows it).

**The exact spectrum.** The sampled output is a continuous filter of ``w`` whose kernel
is ``g_j / dt`` on ``(j dt, (j+1) dt)`` before the sampling instant (the step average,
then the hold), with the frequency response

.. math::

    F(\omega) = G_d(\omega)\, e^{-i\omega dt/2}\,\frac{\sin(\omega dt/2)}{\omega dt/2},
    \qquad G_d(\omega) = \sum_j g_j e^{-i\omega j dt},

so that for a stationary input of two-sided spectrum ``Phi(omega)`` the output covariance
is ``int Re(F_y conj F_z) Phi d omega`` over the whole axis (:func:`spectral_covariance`):
the von Karman spectrum itself (eq 35), not a rational fit of it.

**A response to the end of time.** The largest magnitude of a response to a finite held input
(a discrete gust) over all later steps needs, by convolution, the whole impulse response:
320 s at 1 ms for the section, whose flap-pitch mode is damped at 0.04 1/s. A realization needs the
response only while it can still grow (:class:`HeldResponses`): with ``P`` solving
``A^T P + P A = -I``, ``V(z) = z^T P z`` falls along every free motion (and so from sample to
sample), and ``|H_j z| <= sqrt(H_j P^{-1} H_j^T) sqrt(V(z))`` (Cauchy-Schwarz in ``P``'s inner
product). Once that bound of the state after the input is below the largest magnitude found,
no later sample can exceed it: for the section's gusts, 4 to 8 s after the gust.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import fft, integrate, linalg

from .lti import DiscreteStateSpace, StateSpace, held_discretisation

__all__ = ["RealizationError", "realize", "convolve_held", "output_indices", "HeldResponses", "richardson", "parabolic_peak", "cascade_impulse", "decaying_impulse_response", "energy_horizons", "horizon_impulse_response", "CascadeStatistics",
           "cascade_statistics", "spectral_covariance"]


class RealizationError(ValueError):
    """A sampled impulse response has no exact low-order realization (:func:`realize`)."""


#: :func:`realize`'s defaults: the Hankel matrix's block rows (and columns), the singular values
#: kept (relative to the largest; the round-off floor of an exact system is near 1e-16), and how
#: closely the realization must reproduce every sample (relative to each output's largest).
REALIZATION_DEFAULTS: dict[str, float] = {"hankel": 100, "order_rtol": 1e-11, "rtol": 1e-10}


def _eigensystem_realization(g: np.ndarray, blocks: int, order_rtol: float) -> tuple[np.ndarray, ...]:
    """ERA (Juang & Pappa 1985) of the Markov parameters ``g_0, g_1, ...`` (shape (N, p), one input):
    ``(A, B, C, D)`` with ``g_0 = D`` and ``g_k = C A^(k-1) B``, of the order of the Hankel singular values
    above ``order_rtol`` times the largest.

    python-control's ``eigensys_realization`` is the same algorithm (``tests/test_identification.py``
    holds it as the oracle), but it takes the order as given and computes the full SVD of the Hankel
    matrix (``U`` of ``p blocks`` squared) at each call: reading the singular values and then
    realizing costs it two, some seconds on a loaded 2-core machine, where the thin SVD here costs
    milliseconds.

    Raises
    ------
    RealizationError
        Without a gap in the singular values below order ``blocks``.
    """
    p = g.shape[1]
    rows = np.arange(blocks)[:, None] + np.arange(blocks)[None, :]
    # block row i, column j: g_{i+j+1} (H0) and g_{i+j+2} (H1), each block a column of p outputs
    H0 = g[1 + rows].transpose(0, 2, 1).reshape(blocks * p, blocks)
    H1 = g[2 + rows].transpose(0, 2, 1).reshape(blocks * p, blocks)
    U, singular, Vt = np.linalg.svd(H0, full_matrices=False)
    if singular[0] == 0.0:
        raise RealizationError("the impulse response vanishes after its first sample: nothing to realize")
    order = int(np.count_nonzero(singular > order_rtol * singular[0]))
    if order >= blocks:
        raise RealizationError(f"the Hankel singular values show no gap below {order_rtol:g} within order {blocks}: "
                               "no low-order realization")
    root = np.sqrt(singular[:order])
    left, right = U[:, :order] / root, Vt[:order].T / root
    A = left.T @ H1 @ right
    B = (root[:, None] * Vt[:order, :1])
    C = U[:p, :order] * root
    return A, B, C, g[:1].T


def realize(g: np.ndarray, dt: float, output_names: tuple[str, ...] | None = None,
            input_name: str | None = None, hankel: int = int(REALIZATION_DEFAULTS["hankel"]),
            order_rtol: float = REALIZATION_DEFAULTS["order_rtol"],
            rtol: float = REALIZATION_DEFAULTS["rtol"]) -> StateSpace:
    """The continuous system whose held-input sampling at ``dt`` has the impulse response ``g`` (module notes).

    Parameters
    ----------
    g : ndarray, shape (N, p)
        ``o_0 .. o_{N-1}`` for a unit input over the first step (:meth:`DiscreteStateSpace.impulse_response`).
    dt : float
        The step of ``g`` [s].
    output_names, input_name : optional
        The signals' names in the result.
    hankel : int
        Block rows and columns of the Hankel matrix (it uses ``2 hankel + 1`` samples; the rest of
        ``g`` checks the result).
    order_rtol : float
        The order is the number of Hankel singular values above ``order_rtol`` times the largest.
    rtol : float
        Every sample of ``g`` must be reproduced to ``rtol`` times its output's largest value.

    Returns
    -------
    StateSpace
        ``(A, B, C, D)`` with ``held_discretisation(result, dt).impulse_response(N) == g`` to ``rtol``.

    Raises
    ------
    RealizationError
        If the singular values show no gap (no realization of order below ``hankel``), no real
        logarithm exists, the realization is unstable, or it misses a sample by more than ``rtol``.

    Examples
    --------
    >>> lag = StateSpace(-np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1)))
    >>> g = held_discretisation(lag, 0.1).impulse_response(50)
    >>> float(realize(g, 0.1).A[0, 0]).__round__(9)
    -1.0
    """
    g = np.asarray(g, dtype=float)
    if g.ndim != 2 or g.shape[0] < 8 or not np.all(np.isfinite(g)):
        raise RealizationError(f"the impulse response (shape {g.shape}) must be finite, of shape (N >= 8, p)")
    scale = np.max(np.abs(g), axis=0)
    scale[scale == 0.0] = 1.0
    blocks = int(min(hankel, (g.shape[0] - 1) // 2))
    Phi, Gamma, C, D = _eigensystem_realization(g / scale, blocks, order_rtol)
    C, D = C * scale[:, None], D * scale[:, None]
    C = C @ np.linalg.inv(Phi)  # o_k = C Phi^k Gamma for k >= 1, and o_0 = C Gamma + D
    D = D - C @ Gamma
    order = Phi.shape[0]
    augmented = np.block([[Phi, Gamma], [np.zeros((1, order)), np.ones((1, 1))]])
    logarithm = linalg.logm(augmented) / dt
    if np.max(np.abs(np.imag(logarithm))) > 1e-8 * max(np.max(np.abs(logarithm)), 1e-300):
        raise RealizationError("the sampled system has no real logarithm (an eigenvalue of Phi on the negative "
                               "real axis): no continuous realization at this step")
    logarithm = np.real(logarithm)
    system = StateSpace(logarithm[:order, :order], logarithm[:order, order:], C, D,
                        None if input_name is None else (input_name,), output_names)
    growth = float(np.max(np.real(system.eigenvalues))) if order else -1.0
    if growth >= 0.0:
        raise RealizationError(f"the realization is not stable (an eigenvalue with real part {growth:.3g} 1/s)")
    error = np.max(np.abs(held_discretisation(system, dt).impulse_response(g.shape[0]) - g), axis=0) / scale
    if float(np.max(error)) > rtol:
        raise RealizationError(f"the order-{order} realization misses the impulse response by {np.max(error):.2e} "
                               f"(relative; limit {rtol:g})")
    return system


def convolve_held(u: np.ndarray, g: np.ndarray, count: int | None = None) -> np.ndarray:
    """Outputs ``o_0 .. o_{count-1}`` of impulse responses ``g`` for held inputs ``u`` (module notes).

    Parameters
    ----------
    u : array_like, shape (N,) or (N, B)
        Held inputs (``B`` histories).
    g : array_like, shape (M,) or (M, p)
        Sampled impulse responses (``p`` outputs).
    count : int, optional
        Samples returned (default ``N + M - 1``, the whole convolution).

    Returns
    -------
    ndarray, shape (count,), (count, p), (count, B) or (count, B, p)

    Examples
    --------
    >>> convolve_held(np.array([1.0, 1.0]), np.array([0.5, 0.25])).tolist()
    [0.5, 0.75, 0.25]
    """
    u, g = np.asarray(u, dtype=float), np.asarray(g, dtype=float)
    if u.ndim not in (1, 2) or g.ndim not in (1, 2) or u.shape[0] == 0 or g.shape[0] == 0:
        raise ValueError(f"`u` {u.shape} and `g` {g.shape} must be non-empty, of shape (N,) or (N, k)")
    full = u.shape[0] + g.shape[0] - 1
    count = full if count is None else int(count)
    uu = u[:count].reshape(min(count, u.shape[0]), -1, 1)  # o_k needs u_j and g_j for j <= k only
    gg = g[:count].reshape(min(count, g.shape[0]), 1, -1)
    length = uu.shape[0] + gg.shape[0] - 1
    size = fft.next_fast_len(length, real=True)
    out = fft.irfft(fft.rfft(uu, size, axis=0) * fft.rfft(gg, size, axis=0), size, axis=0)[:length]
    if count > out.shape[0]:
        out = np.concatenate([out, np.zeros((count - out.shape[0], *out.shape[1:]))])
    out = out[:count]
    shape = (count,) + u.shape[1:] + g.shape[1:]
    return out.reshape(shape)


def output_indices(outputs: Sequence[int], count: int) -> np.ndarray:
    """``outputs`` as an array of indices into ``count`` outputs, checked.

    Raises
    ------
    ValueError
        Unless ``outputs`` holds one or more integers in ``0 .. count - 1``.
    """
    chosen = np.asarray(outputs).reshape(-1)
    if chosen.size == 0 or chosen.dtype.kind not in "iu" or chosen.min() < 0 or chosen.max() >= count:
        raise ValueError(f"`outputs` = {chosen.tolist()!r} must be one or more indices of the {count} outputs "
                         f"(0 to {count - 1})")
    return chosen.astype(int)


class HeldResponses:
    """Responses of the held-input sampling of a stable continuous system at one step, to the end of
    time, by state space (module notes).

    Parameters
    ----------
    system : StateSpace
        Stable, one input.
    dt : float
        The step [s].
    longest : int
        The longest input (steps) that :meth:`peak_magnitudes` will be given.

    Examples
    --------
    The lag ``1 / (1 + s)`` sampled at ``ln 2`` after two unit steps: 0.5, 0.75, then halving.

    >>> lag = StateSpace(-np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1)))
    >>> peak, step = HeldResponses(lag, np.log(2.0), 2).peak_magnitudes(np.ones(2))
    >>> round(float(peak[0]), 12), int(step[0])
    (0.75, 1)
    """

    #: Steps of each block of the free response.
    BLOCK = 2048

    def __init__(self, system: StateSpace, dt: float, longest: int) -> None:
        if system.n_inputs != 1 or (system.n_states and np.max(system.eigenvalues.real) >= 0.0):
            raise ValueError("`system` must be stable, with one input")
        if longest < 1:
            raise ValueError(f"`longest` = {longest!r} must be >= 1")
        self.sampled = held_discretisation(system, dt)
        d, n = self.sampled, system.n_states
        self.longest = int(longest)
        self._g = d.impulse_response(self.longest)
        # Phi^m Gamma for m < longest, the state an input leaves behind (newest input first): the impulse
        # response of the states, o_k = z_k = Phi^(k-1) Gamma for k >= 1
        states = DiscreteStateSpace(d.F, d.G, np.eye(n), np.zeros((n, 1)), dt)
        self._states = states.impulse_response(self.longest + 1)[1:]
        P = linalg.solve_continuous_lyapunov(system.A.T, -np.eye(n))
        self._P = 0.5 * (P + P.T)
        self._gain = np.sqrt(np.maximum(np.einsum("ij,ji->i", d.H, np.linalg.solve(self._P, d.H.T)), 0.0))
        # the free response of a block, H_j Phi^i for i < BLOCK, output by output, and the jump Phi^BLOCK
        rows = np.empty((d.H.shape[0], self.BLOCK, n))
        M = d.H.copy()
        for i in range(self.BLOCK):
            rows[:, i] = M
            M = M @ d.F
        self._block = rows
        self._jump = np.linalg.matrix_power(d.F, self.BLOCK)

    def peak_magnitudes(self, u: np.ndarray, limit: int = 100_000_000, outputs: Sequence[int] | None = None
                        ) -> tuple[np.ndarray, np.ndarray]:
        """The largest magnitude of each output over all steps for the held input ``u`` (zero after it),
        and the step where it is reached.

        Parameters
        ----------
        u : array_like, shape (n,)
            ``n <= longest``.
        limit : int
            The most steps looked at (the bound falls below the peak long before, for a stable system).
        outputs : sequence of int, optional
            The outputs (their indices) to follow, default all: a refinement of one output's extreme costs
            that output's share only.

        Returns
        -------
        peak : ndarray, shape (p,) or (len(outputs),)
        step : ndarray of int, the same shape

        Raises
        ------
        ValueError
            If ``u`` is longer than ``longest``, an output index is out of range, or the bound has not fallen
            after ``limit`` steps.
        """
        u = np.asarray(u, dtype=float)
        if u.ndim != 1 or not 1 <= u.size <= self.longest:
            raise ValueError(f"`u` (shape {u.shape}) must hold 1 to {self.longest} held inputs")
        p = self._g.shape[1]
        chosen = np.arange(p) if outputs is None else output_indices(outputs, p)
        forced = np.abs(convolve_held(u, self._g[:u.size, chosen], u.size))
        peak, step = np.max(forced, axis=0), np.argmax(forced, axis=0)
        z = self._states[:u.size][::-1].T @ u  # the state after the input
        gain = self._gain[chosen]
        block = (self._block if outputs is None else self._block[chosen]).reshape(chosen.size * self.BLOCK, -1)
        bound = gain * np.sqrt(max(float(z @ self._P @ z), 0.0))
        floor = 1e-14 * bound
        start = u.size
        while not np.all((bound <= peak) | (bound <= floor)):
            if start >= limit:
                raise ValueError(f"the bound on the free response has not fallen below its peak after {limit} steps")
            free = np.abs(block @ z).reshape(chosen.size, self.BLOCK)
            top = free.max(axis=1)
            better = top > peak
            peak = np.where(better, top, peak)
            step = np.where(better, start + np.argmax(free, axis=1), step)
            z = self._jump @ z
            start += self.BLOCK
            bound = gain * np.sqrt(max(float(z @ self._P @ z), 0.0))
        return peak, step


def richardson(coarse: np.ndarray | float, fine: np.ndarray | float, order: float = 2.0, ratio: float = 2.0
               ) -> tuple[np.ndarray, np.ndarray]:
    """Richardson's estimate of a value that converges as ``dt^order``, from steps ``ratio`` apart.

    Returns
    -------
    extrapolated, error : ndarray
        ``fine + (fine - coarse) / (ratio^order - 1)`` and the estimated error of ``fine``
        relative to it, ``|fine - coarse| / (ratio^order - 1) / |fine|``.

    Examples
    --------
    >>> value, error = richardson(1.0 + 4e-2, 1.0 + 1e-2)   # 1 + dt^2 at dt 0.2 and 0.1
    >>> round(float(value), 12), round(float(error), 6)
    (1.0, 0.009901)
    """
    coarse, fine = np.asarray(coarse, dtype=float), np.asarray(fine, dtype=float)
    correction = (fine - coarse) / (ratio**order - 1.0)
    return fine + correction, np.abs(correction) / np.maximum(np.abs(fine), 1e-300)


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


def cascade_impulse(prefilter: DiscreteStateSpace, g: np.ndarray, fraction: float = 1.0 - 1e-10,
                    limit: int = 10_000_000) -> np.ndarray:
    """Impulse responses of ``prefilter`` then the system ``g`` (columns, decayed within the record):
    their full convolution, with the prefilter's response taken until ``fraction`` of its energy."""
    return convolve_held(decaying_impulse_response(prefilter, fraction, limit), g)


def decaying_impulse_response(system: DiscreteStateSpace, fraction: float = 1.0 - 1e-10,
                              limit: int = 10_000_000) -> np.ndarray:
    """The impulse response of a stable single-input single-output ``system`` until it holds
    ``fraction`` of its energy (:func:`~gustfmu_physics.discrete_mft.energy_horizon`): its length
    from the spectral radius of ``F``, then the response in blocks
    (:meth:`~gustfmu_physics.lti.DiscreteStateSpace.impulse_response`).

    Examples
    --------
    >>> from gustfmu_physics.lti import StateSpace, held_discretisation
    >>> lag = held_discretisation(StateSpace(-np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1))), np.log(2.0))
    >>> decaying_impulse_response(lag, 0.99).round(12).tolist()
    [0.5, 0.25, 0.125, 0.0625]
    """
    radius = system.spectral_radius
    if radius >= 1.0:
        raise ValueError(f"the sampled system is unstable (spectral radius {radius:.6g} >= 1)")
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"`fraction` = {fraction!r} must be in (0, 1)")
    # the energy beyond step N falls as radius^(2 N): twice that many steps, then the exact horizon
    energy_horizon_estimate = 2 * int(np.ceil(np.log(1.0 - fraction) / (2 * np.log(max(radius, 1e-300))))) + 16
    count = min(energy_horizon_estimate, limit + 1)
    out = system.impulse_response(count)[:, 0]
    energy = np.cumsum(out * out)
    N = int(np.searchsorted(energy, fraction * energy[-1]) + 1)
    if N > limit:
        raise ValueError(f"the impulse response needs more than {limit} steps of {system.dt:g} s to hold "
                         f"{fraction:g} of its energy")
    return out[:N]


def horizon_impulse_response(system: DiscreteStateSpace, fraction: float, limit: int = 10_000_000
                             ) -> tuple[np.ndarray, list[int]]:
    """The impulse response of every output of a stable single-input ``system`` until each holds
    ``fraction`` of its whole energy, and each output's horizon (:func:`energy_horizons` of the
    response without end): the whole energies from the discrete Lyapunov equation, the response in
    blocks (:meth:`~gustfmu_physics.lti.DiscreteStateSpace.impulse_blocks`) only as far as needed.

    Returns
    -------
    c : ndarray, shape (max(horizons), p)
    horizons : list of int

    Raises
    ------
    ValueError
        If ``fraction`` is not in (0, 1), the system is unstable, or more than ``limit`` steps are needed.

    Examples
    --------
    >>> from gustfmu_physics.lti import StateSpace, held_discretisation
    >>> lag = held_discretisation(StateSpace(-np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1))), np.log(2.0))
    >>> c, horizons = horizon_impulse_response(lag, 0.99)
    >>> c[:, 0].round(12).tolist(), horizons
    ([0.5, 0.25, 0.125, 0.0625], [4])
    """
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"`fraction` = {fraction!r} must be in (0, 1)")
    if system.spectral_radius >= 1.0:
        raise ValueError(f"the sampled system is unstable (spectral radius {system.spectral_radius:.6g} >= 1)")
    P = linalg.solve_discrete_lyapunov(system.F, system.G[:, :1] @ system.G[:, :1].T)
    whole = system.J[:, 0] ** 2 + np.einsum("ij,jk,ik->i", system.H, P, system.H)
    # an output whose energy is at the round-off of the Lyapunov equation (a response of zero) has
    # nothing to hold: its horizon is 1 (its energy might not be reached, and the loop run to `limit`)
    floor = 1e3 * np.finfo(float).eps * (system.J[:, 0] ** 2 + np.sum(system.H**2, axis=1) * np.linalg.norm(P, 2))
    target = np.where(whole > floor, fraction * whole, 0.0)
    chunks: list[np.ndarray] = []
    captured = np.zeros(whole.size)
    horizons: list[int | None] = [None] * whole.size
    steps = 0
    blocks = system.impulse_blocks(0)
    while True:
        chunk = next(blocks)
        energy = captured + np.cumsum(chunk * chunk, axis=0)
        for i in range(whole.size):
            if horizons[i] is None and energy[-1, i] >= target[i]:
                horizons[i] = steps + int(np.searchsorted(energy[:, i], target[i])) + 1
        chunks.append(chunk)
        captured, steps = energy[-1], steps + chunk.shape[0]
        if all(h is not None for h in horizons):
            return np.concatenate(chunks)[:max(horizons)], [int(h) for h in horizons]
        if steps > limit:
            raise ValueError(f"the impulse response needs more than {limit} steps of {system.dt:g} s to hold "
                             f"{fraction:g} of its energy")


def energy_horizons(c: np.ndarray, fraction: float) -> list[int]:
    """The fewest steps holding ``fraction`` of the energy of each column of ``c`` (shape (N, p)).

    Examples
    --------
    >>> energy_horizons(np.array([[1.0, 0.1], [0.1, 1.0], [0.0, 0.1]]), 0.9)
    [1, 2]
    """
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"`fraction` = {fraction!r} must be in (0, 1)")
    energy = np.cumsum(np.asarray(c, dtype=float) ** 2, axis=0)
    return [int(np.searchsorted(energy[:, i], fraction * energy[-1, i]) + 1) for i in range(energy.shape[1])]


@dataclass(frozen=True)
class CascadeStatistics:
    """Statistics of a sampled cascade driven by held unit white noise (module notes).

    Attributes
    ----------
    A_bar : ndarray, shape (p,)
        RMS of each output.
    covariance : ndarray, shape (p, p)
    correlation : ndarray, shape (p, p)
    N0 : ndarray, shape (p,)
        Zero crossings with positive slope per second (of the differenced output).
    """

    A_bar: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    N0: np.ndarray


def cascade_statistics(c: np.ndarray, dt: float) -> CascadeStatistics:
    """``A_bar``, correlations and ``N0`` of the sampled cascade of impulse responses ``c`` (module notes).

    Parameters
    ----------
    c : array_like, shape (N,) or (N, p)
    dt : float

    Examples
    --------
    >>> s = cascade_statistics(np.array([[1.0, 2.0], [1.0, 2.0]]), 0.5)
    >>> s.A_bar.tolist(), float(s.correlation[0, 1])
    ([2.0, 4.0], 1.0)
    """
    c = np.asarray(c, dtype=float)
    c = c[:, None] if c.ndim == 1 else c
    covariance = c.T @ c / dt
    A_bar = np.sqrt(np.diag(covariance))
    d = np.diff(c, axis=0, prepend=0.0) / dt
    rate = np.sqrt(np.sum(d * d, axis=0) / dt)
    return CascadeStatistics(A_bar, covariance, covariance / np.outer(A_bar, A_bar), rate / (2 * np.pi * A_bar))


def _hold(omega: np.ndarray, dt: float) -> np.ndarray:
    """``|F / G_d|^2``: the step average and hold, ``sinc^2(omega dt / 2)``."""
    return np.sinc(omega * dt / (2 * np.pi)) ** 2


def _quadratic(G: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """``sum_m weight_m Re(conj G_mi G_mj)``."""
    R, I = np.ascontiguousarray(G.real), np.ascontiguousarray(G.imag)
    return R.T @ (weight[:, None] * R) + I.T @ (weight[:, None] * I)


#: Gregory's end weights of the trapezoidal rule (third order), at an end inside the band.
_GREGORY = np.array([3 / 8, 7 / 6, 23 / 24])


def spectral_covariance(g: np.ndarray, dt: float, spectrum: Callable[[np.ndarray], np.ndarray], corner: float,
                        periods: int = 8) -> np.ndarray:
    r"""Output covariance ``int Re(F_y conj F_z) Phi d omega`` over the whole axis (module notes).

    The integrand is even. ``G_d`` is periodic in ``2 pi / dt``; on the FFT grid of spacing
    ``Delta = 2 pi / (P dt)`` (``P >= 2 N``, which resolves every feature of a record of
    ``N`` steps) its values are exact. The trapezoidal rule takes ``[omega_1, periods 2 pi / dt]``
    on that grid (``omega_1 = 128 Delta``) and ``[0, omega_1]``, where the spectrum turns at
    ``corner``, on a grid 32 times finer (a zoom FFT); Gregory's weights close both at
    ``omega_1``. Beyond ``periods`` periods the periodic factor ``|G_d|^2 sin^2(omega dt / 2)``
    is replaced by its mean over a period and the rest, ``Phi / (omega dt / 2)^2``, integrated
    by quadrature.

    Parameters
    ----------
    g : array_like, shape (N,) or (N, p)
        Sampled impulse responses.
    dt : float
    spectrum : callable
        Two-sided spectrum ``Phi(omega)`` of the input [unit^2 / (rad/s)], ``omega`` >= 0.
    corner : float
        The frequency [rad/s] below which the spectrum is flat (von Karman: ``U / (1.339 L)``).
    periods : int
        Periods of ``2 pi / dt`` on the grid.

    Returns
    -------
    ndarray, shape (p, p)

    Examples
    --------
    A unit gain and the Lorentzian ``R(tau) = exp(-|tau|)``: the variance of the step averages,
    ``2 (dt - 1 + e^{-dt}) / dt^2``.

    >>> lorentz = lambda w: 1.0 / (np.pi * (1.0 + w * w))
    >>> value = spectral_covariance(np.ones(1), 0.01, lorentz, 1.0)[0, 0]
    >>> round(float(value / (2 * (0.01 - 1 + np.exp(-0.01)) / 1e-4)), 6)
    1.0
    """
    g = np.asarray(g, dtype=float)
    g = g[:, None] if g.ndim == 1 else g
    if not (np.isfinite(dt) and dt > 0) or not (np.isfinite(corner) and corner > 0):
        raise ValueError(f"`dt` = {dt!r} and `corner` = {corner!r} must be finite and > 0")
    N = g.shape[0]
    P = 1 << int(np.ceil(np.log2(max(2 * N, 4096))))
    spacing = 2 * np.pi / (P * dt)
    m1, fine = 128, 32
    omega_1 = m1 * spacing
    # [0, omega_1]: the fine grid
    low = np.arange(m1 * fine + 1) * (spacing / fine)
    from scipy.signal import zoom_fft  # scipy.signal takes 0.5 s to import: only here

    G = zoom_fft(g, [0.0, omega_1], m1 * fine + 1, fs=2 * np.pi / dt, endpoint=True, axis=0)
    weight = np.full(low.size, spacing / fine)
    weight[0] *= 0.5  # the integrand is even: no correction at 0
    weight[-3:] *= _GREGORY[::-1]
    total = _quadratic(G, weight * _hold(low, dt) * np.asarray(spectrum(low), dtype=float))
    # [omega_1, periods 2 pi / dt]: the FFT grid
    G = fft.rfft(g, P, axis=0)  # G_d on [0, pi / dt]; the other half of a period is its mirror
    grid = np.arange(P) * spacing
    weight = np.zeros(P)
    for k in range(periods):
        wk = grid + k * 2 * np.pi / dt
        term = _hold(wk, dt) * np.asarray(spectrum(np.maximum(wk, omega_1)), dtype=float)
        if k == 0:
            term[:m1] = 0.0
            term[m1:m1 + 3] *= _GREGORY
        weight += term * spacing
    weight[1:P // 2] += weight[:P // 2:-1]  # |G_d|^2 at P - m equals that at m
    total += _quadratic(G, weight[:P // 2 + 1])
    # beyond: the mean of the periodic factor times the integral of the rest
    end = periods * 2 * np.pi / dt
    # in v = 1 / omega: int_end^inf Phi(omega) / (omega dt / 2)^2 d omega = int_0^(1/end) Phi(1/v) (2 / dt)^2 dv
    rest = (2.0 / dt) ** 2 * integrate.quad(lambda v: float(np.asarray(spectrum(np.array([1.0 / v])))[0])
                                            if v > 0 else 0.0, 0.0, 1.0 / end, limit=200)[0]
    mean = np.sin(0.5 * grid[:P // 2 + 1] * dt) ** 2 * (2.0 / P)
    mean[[0, -1]] *= 0.5
    total += _quadratic(G, mean) * rest
    return 2.0 * total
