r"""The von Karman vertical-gust model: spectrum (eq 35) and rational prefilter (eq 36).

Spectrum, two-sided in the circular frequency ``omega`` [rad/s] (eq 35):

.. math::

    \Phi(\omega) = \sigma_g^2 \frac{L}{2\pi U}
        \frac{1 + \tfrac83 (1.339\,\omega L/U)^2}{[1 + (1.339\,\omega L/U)^2]^{11/6}},
    \qquad \int_{-\infty}^{\infty} \Phi(\omega)\, d\omega = \sigma_g^2 .

Prefilter (eq 36), with ``T = L / U``:

.. math::

    G(s) = K\,\frac{(1 + 2.618\,T s)(1 + 0.1298\,T s)}
                  {(1 + 2.083\,T s)(1 + 0.823\,T s)(1 + 0.0898\,T s)} .

White noise ``x`` of intensity ``q`` (``E[x(t) x(t + s)] = q delta(s)``) through ``G``
gives the two-sided spectrum ``q |G(i omega)|^2 / (2 pi)``. Matching eq (35) needs
``K^2 q = sigma_g^2 L / U``:

* ``gain="unit_intensity"``: ``K = sigma_g sqrt(L / U)`` for ``q = 1``, the input of
  matched filter theory (unit energy ``int x^2 dt = 1``).
* ``gain="printed"``: eq (36)'s ``K = sigma_g sqrt(L / (pi U))``, i.e. ``q = pi``: white
  noise whose ONE-sided spectral density is 1. It is smaller by the factor ``sqrt(pi)``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from scipy import signal

from .lti import DiscreteStateSpace, StateSpace, step_average_discretisation
from .parameters import GustParameters

__all__ = ["VON_KARMAN_FIT", "von_karman_psd", "von_karman_prefilter", "sampled_prefilter", "prefilter_gain"]

#: Time-constant factors of eq (36): numerator, denominator (multiples of L/U).
VON_KARMAN_FIT: dict[str, tuple[float, ...]] = {"num": (2.618, 0.1298), "den": (2.083, 0.823, 0.0898)}

PrefilterGain = Literal["unit_intensity", "printed"]


def von_karman_psd(omega: np.ndarray | float, gust: GustParameters, U: float) -> np.ndarray:
    """Two-sided von Karman spectrum of the vertical gust velocity, eq (35) [m^2/s^2 / (rad/s)].

    Examples
    --------
    >>> from scipy.integrate import quad
    >>> g = GustParameters()
    >>> total = 2 * quad(von_karman_psd, 0, np.inf, args=(g, 28.6), limit=200)[0]
    >>> round(total, 3)   # = sigma_g^2
    1.0
    """
    x = (1.339 * np.asarray(omega, dtype=float) * gust.L / U) ** 2
    return gust.sigma_g**2 * gust.L / (2.0 * np.pi * U) * (1.0 + 8.0 / 3.0 * x) / (1.0 + x) ** (11.0 / 6.0)


def prefilter_gain(gust: GustParameters, U: float, gain: PrefilterGain = "unit_intensity") -> float:
    """The gain ``K`` of eq (36) for the chosen white-noise normalisation (module notes)."""
    if gain == "unit_intensity":
        return gust.sigma_g * np.sqrt(gust.L / U)
    if gain == "printed":
        return gust.sigma_g * np.sqrt(gust.L / (np.pi * U))
    raise ValueError(f"`gain` = {gain!r} is not allowed: it must be 'unit_intensity' or 'printed'")


def von_karman_prefilter(
    gust: GustParameters, U: float, gain: PrefilterGain = "unit_intensity", time_constant: float | None = None
) -> StateSpace:
    """State space of the rational prefilter ``G(s)`` of eq (36).

    Parameters
    ----------
    gust : GustParameters
    U : float
        Airspeed [m/s].
    gain : {"unit_intensity", "printed"}
        Normalisation of the gain ``K`` (module notes).
    time_constant : float, optional
        ``T`` of eq (36), in the time unit of the returned system. Default ``L / U``
        (seconds). The paper's eq (37) reading passes another value
        (see :mod:`gustfmu_physics.conventions`).

    Returns
    -------
    StateSpace
        Three states, input ``x`` (white noise), output ``w_G`` (the gust velocity [m/s]); ``D = 0``.
    """
    if not (np.isfinite(U) and U > 0):
        raise ValueError(f"`U` = {U!r} must be finite and > 0")
    T = gust.L / U if time_constant is None else float(time_constant)
    if not (np.isfinite(T) and T > 0):
        raise ValueError(f"`time_constant` = {time_constant!r} must be finite and > 0")
    K = prefilter_gain(gust, U, gain)
    num, den = VON_KARMAN_FIT["num"], VON_KARMAN_FIT["den"]
    zeros = np.array([-1.0 / (c * T) for c in num])
    poles = np.array([-1.0 / (c * T) for c in den])
    k = K * np.prod(num) / np.prod(den) / T
    A, B, C, D = signal.zpk2ss(zeros, poles, k)
    return StateSpace(np.asarray(A, float), np.asarray(B, float), np.asarray(C, float), np.asarray(D, float),
                      input_names=("x",), output_names=("w_G",))


def sampled_prefilter(U: float, dt: float, gust: GustParameters | None = None) -> DiscreteStateSpace:
    """The prefilter (unit-intensity gain, seconds) as a sampled-data system whose output is the exact
    average of ``w_G`` over each step: the held gust an FMU is given for held white noise.

    ``gust`` defaults to unit RMS and L = 762 m (2500 ft).
    """
    return step_average_discretisation(von_karman_prefilter(GustParameters() if gust is None else gust, U), dt)
