r"""The von Karman vertical-gust model: spectrum (eq 35) and its rational prefilters (eq 36 and a ninth-order fit).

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

**Fits** (:data:`VON_KARMAN_FITS`): ``G(s) = K prod_k (1 + z_k T s) / prod_k (1 + p_k T s)``
with ``n`` real poles and ``n - 1`` real zeros, so that ``G(0) = K`` and ``|G|^2`` falls as
``omega^-2`` at high frequency, where the spectrum falls as ``omega^-5/3``:

* ``"eq36"``, the paper's (``n = 3``): within 6 % of eq (35) below ``omega T = 20``, but
  ``|G|^2`` is 36 % low at ``omega T = 100``, 70 % low at ``10^3`` and 86 % low at ``10^4``;
  an output whose response reaches far above the airspeed's frequency ``U / L`` (the
  section's ``h_ddot``) gets an ``A_bar`` half the exact spectrum's.
* ``"rational9"`` (``n = 9``): alternating real poles and zeros spaced about a factor 4.8
  apart imitate the ``-5/3`` slope; within 0.59 % of eq (35) in ``|G|^2`` for every
  ``omega T`` in ``[10^-3, 10^5]`` (``test_vonkarman``; 45 % low at ``10^6``), so ``A_bar``
  (the root of a weighted mean of the spectrum) is within 0.3 % of the exact spectrum's for
  any response whose variance lies below ``omega T = 10^5``. Its variance is 1.0014
  ``sigma_g^2``. The factors were fitted by least squares on the logarithm of
  ``|G|^2 / Phi`` over 800 points log-spaced on that band, then by minimising the largest
  error (Nelder-Mead), and rounded to 4 digits (which moves the largest error from 0.54 %
  to 0.59 %). It is an approximation of eq (35), labelled as such where it is used
  (the design values themselves come from eq (35), :mod:`gustfmu_physics.identification`).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from .lti import DiscreteStateSpace, StateSpace, step_average_discretisation
from .parameters import GustParameters

__all__ = ["VON_KARMAN_FIT", "VON_KARMAN_FITS", "PrefilterFit", "von_karman_psd", "von_karman_prefilter", "sampled_prefilter", "prefilter_gain"]

#: Time-constant factors of eq (36): numerator, denominator (multiples of L/U).
VON_KARMAN_FIT: dict[str, tuple[float, ...]] = {"num": (2.618, 0.1298), "den": (2.083, 0.823, 0.0898)}

#: The rational fits of eq (35) (module notes): the time-constant factors ``z_k`` ("num") and ``p_k`` ("den").
VON_KARMAN_FITS: dict[str, dict[str, tuple[float, ...]]] = {
    "eq36": VON_KARMAN_FIT,
    "rational9": {"num": (2.348, 0.2505, 0.05248, 0.01096, 0.002285, 0.0004778, 9.933e-05, 1.931e-05),
                  "den": (1.761, 0.9204, 0.1932, 0.04041, 0.008442, 0.001761, 0.0003682, 7.644e-05, 1.406e-05)},
}

PrefilterGain = Literal["unit_intensity", "printed"]
PrefilterFit = Literal["eq36", "rational9"]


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
    gust: GustParameters, U: float, gain: PrefilterGain = "unit_intensity", time_constant: float | None = None,
    fit: PrefilterFit = "eq36",
) -> StateSpace:
    """State space of a rational prefilter ``G(s)``: eq (36), or another fit of eq (35).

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
    fit : {"eq36", "rational9"}
        The rational fit (:data:`VON_KARMAN_FITS`, module notes).

    Returns
    -------
    StateSpace
        ``n`` states (3 for eq 36), input ``x`` (white noise), output ``w_G`` (the gust velocity [m/s]); ``D = 0``.
    """
    if not (np.isfinite(U) and U > 0):
        raise ValueError(f"`U` = {U!r} must be finite and > 0")
    T = gust.L / U if time_constant is None else float(time_constant)
    if not (np.isfinite(T) and T > 0):
        raise ValueError(f"`time_constant` = {time_constant!r} must be finite and > 0")
    if fit not in VON_KARMAN_FITS:
        raise ValueError(f"`fit` = {fit!r} is not allowed: it must be one of {', '.join(map(repr, VON_KARMAN_FITS))}")
    K = prefilter_gain(gust, U, gain)
    num, den = VON_KARMAN_FITS[fit]["num"], VON_KARMAN_FITS[fit]["den"]
    if fit == "eq36":  # eq (36) in scipy's controllable canonical form, as the paper's results were made
        from scipy import signal  # 0.5 s to import: only here
        zeros = np.array([-1.0 / (c * T) for c in num])
        poles = np.array([-1.0 / (c * T) for c in den])
        A, B, C, D = signal.zpk2ss(zeros, poles, K * np.prod(num) / np.prod(den) / T)
        return StateSpace(np.asarray(A, float), np.asarray(B, float), np.asarray(C, float), np.asarray(D, float),
                          input_names=("x",), output_names=("w_G",))
    # A companion form of poles five decades apart is too ill-conditioned for a Lyapunov equation
    # (cond(A) ~ 1e17 at 250 m/s): a cascade of first-order sections, (1 + z T s) / (1 + p T s)
    # = z / p + (1 - z / p) / (1 + p T s), the last one 1 / (1 + p T s).
    system = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[K]]), ("x",), ("w_G",))
    for z, p in zip((*num, 0.0), den):
        section = StateSpace(np.array([[-1.0 / (p * T)]]), np.array([[1.0 / (p * T)]]), np.array([[1.0 - z / p]]),
                             np.array([[z / p]]), ("x",), ("w_G",))
        system = section.series(system)
    return system


def sampled_prefilter(U: float, dt: float, gust: GustParameters | None = None,
                      fit: PrefilterFit = "eq36") -> DiscreteStateSpace:
    """The prefilter (unit-intensity gain, seconds) as a sampled-data system whose output is the exact
    average of ``w_G`` over each step: the held gust an FMU is given for held white noise.

    ``gust`` defaults to unit RMS and L = 762 m (2500 ft); ``fit`` is one of :data:`VON_KARMAN_FITS`.
    """
    return step_average_discretisation(von_karman_prefilter(GustParameters() if gust is None else gust, U, fit=fit),
                                       dt)
