r"""Matched filter theory in discrete time, exact for inputs held over each step.

For a sampled-data system (:class:`~gustfmu_physics.lti.DiscreteStateSpace`) from a
held excitation ``u_k`` to an output read at the end of each step, the output at the
end of step ``N - 1`` is ``o_{N-1} = sum_k g_{N-1-k} u_k`` with the sampled impulse
response ``g_j`` (``g_0 = J``, ``g_j = H F^{j-1} G``). Among excitations of unit energy
``sum_k u_k^2 dt = 1`` (the discrete form of eq 2), Cauchy-Schwarz gives the largest
output and the excitation that reaches it (the discrete eqs 4-10):

.. math::

    K = \sqrt{\frac{1}{dt}\sum_{j=0}^{N-1} g_j^2}, \qquad
    u_k = \frac{g_{N-1-k}}{K\,dt}, \qquad o_{N-1} = K.

An FMU that holds its input over each step is exactly such a system, so its peak
equals ``K`` to rounding, at any step. ``N -> infinity`` gives
``sigma^2 = (J J^T + H P H^T) / dt`` with ``P = F P F^T + G G^T`` (the discrete
Lyapunov equation): the RMS output for held white noise of unit intensity (``u_k``
independent, of variance ``1/dt``), which tends to the continuous ``sigma`` (eq 8) as
``dt -> 0``. The impulse response may come from a model or be measured through an FMU.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from .lti import DiscreteStateSpace

__all__ = ["DiscreteMatchedExcitation", "matched_excitation", "sampled_sigma", "energy_horizon"]


@dataclass(frozen=True)
class DiscreteMatchedExcitation:
    """The matched excitation of a sampled impulse response.

    Attributes
    ----------
    u : ndarray, shape (N,)
        ``u_k``, held over step ``k``; unit energy ``sum u^2 dt = 1``.
    K : float
        The peak ``o_{N-1}`` it produces.
    dt : float
    """

    u: np.ndarray
    K: float
    dt: float

    @property
    def t_peak(self) -> float:
        """Time of the peak: the end of the last step [s]."""
        return self.u.size * self.dt


def matched_excitation(impulse_response: np.ndarray, dt: float) -> DiscreteMatchedExcitation:
    """The unit-energy held excitation whose response peaks at the end of its last step (module notes).

    Parameters
    ----------
    impulse_response : array_like, shape (N,)
        ``g_0 .. g_{N-1}`` of one output to a unit held pulse over the first step.
    dt : float
        The step [s].

    Examples
    --------
    >>> mft = matched_excitation(np.array([0.5, 0.25, 0.125]), 0.1)
    >>> round(mft.K, 12), round(float(np.sum(mft.u ** 2) * 0.1), 12)
    (1.811422093274, 1.0)
    >>> round(float(np.dot(mft.u[::-1], [0.5, 0.25, 0.125])), 12)   # the response at the end
    1.811422093274
    """
    g = np.asarray(impulse_response, dtype=float)
    if g.ndim != 1 or g.size == 0 or not np.all(np.isfinite(g)):
        raise ValueError(f"`impulse_response` must be a non-empty finite 1-D array, got shape {g.shape}")
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"`dt` = {dt!r} must be finite and > 0")
    energy = float(np.dot(g, g))
    if energy == 0.0:
        raise ValueError("`impulse_response` is zero: the output does not respond to the input")
    K = float(np.sqrt(energy / dt))
    return DiscreteMatchedExcitation(g[::-1] / (K * dt), K, float(dt))


def _impulse_energies(system: DiscreteStateSpace, output: int | str) -> tuple[DiscreteStateSpace, float, np.ndarray]:
    one = system.select(output)
    if one.spectral_radius >= 1.0:
        raise ValueError(f"the sampled system is unstable (spectral radius {one.spectral_radius:.6g} >= 1): "
                         "its impulse response does not decay")
    P = linalg.solve_discrete_lyapunov(one.F, one.G @ one.G.T)
    total = float((one.J @ one.J.T + one.H @ P @ one.H.T)[0, 0])
    return one, total, P


def sampled_sigma(system: DiscreteStateSpace, output: int | str = 0) -> float:
    """``sigma`` of one output for held unit white noise on the first input (module notes).

    Examples
    --------
    >>> from gustfmu_physics.lti import StateSpace, held_discretisation
    >>> lag = StateSpace(np.array([[-1.0]]), np.array([[1.0]]), np.eye(1), np.zeros((1, 1)))
    >>> round(sampled_sigma(held_discretisation(lag, 0.1)) ** 2, 6)   # continuous: 1/2; (tanh(dt/2)/dt)
    0.499584
    """
    _, total, _ = _impulse_energies(system.select(None, 0), output)
    return float(np.sqrt(total / system.dt))


def energy_horizon(system: DiscreteStateSpace, output: int | str, fraction: float, limit: int) -> int:
    """The fewest steps ``N`` whose impulse response holds ``fraction`` of its energy.

    Raises
    ------
    ValueError
        If ``fraction`` is not in (0, 1), or if more than ``limit`` steps are needed
        (the message names both).
    """
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"`fraction` = {fraction!r} must be in (0, 1)")
    one, total, _ = _impulse_energies(system.select(None, 0), output)
    target = fraction * total
    z = one.G[:, 0].copy()
    captured = float(one.J[0, 0] ** 2)
    for N in range(1, limit + 1):
        if captured >= target:
            return N
        value = float(one.H[0] @ z)
        captured += value * value
        z = one.F @ z
    raise ValueError(f"the impulse response needs more than {limit} steps of {system.dt:g} s to hold "
                     f"{fraction:g} of its energy: raise the step or lower the energy fraction")
