r"""Continuous turbulence (CS-25.341(b)): ``A_bar``, zero crossings and correlations of every output.

The section driven by the ``consistent`` von Karman prefilter of unit RMS gust velocity
(eq 36 with the unit-intensity gain, :mod:`gustfmu_physics.vonkarman`) is a linear
system driven by unit white noise; its state covariance solves the Lyapunov equation

.. math::

    A P + P A^T + B B^T = 0, \qquad \Sigma_y = C P C^T

(the H2 norm), so that for every output ``y``

* ``A_bar_y = sqrt(Sigma_yy)``: the RMS of ``y`` per unit RMS gust velocity;
* ``rho_yz = Sigma_yz / (A_bar_y A_bar_z)``: the correlation coefficient of two outputs;
* ``N0_y = sigma_ydot / (2 pi sigma_y)`` (Rice): the rate of zero crossings with positive
  slope, with ``sigma_ydot^2 = (C A) P (C A)^T``. It is finite only where ``C B = 0``:
  an output with direct feedthrough of the gust (the loads and ``h_ddot`` here) is
  driven by the white noise through one integration only, its derivative has infinite
  variance and ``N0`` is infinite; it is reported as None, not as infinity.

The design value of CS-25.341(b) is ``U_sigma A_bar`` (``U_sigma`` of
:func:`gustfmu_physics.regulations.turbulence_intensity`). CS-25.341(b) names the von
Karman spectrum itself (eq 35), not a rational fit of it: :func:`exact_spectrum_rms` takes
``A_bar`` from it by quadrature of ``|H(i omega)|^2 Phi(omega)``.

Any stable linear system with the one input ``w_G`` has these statistics
(:func:`turbulence_statistics`): the section's model, or an FMU's realization
(:mod:`gustfmu_physics.identification`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from .lti import StateSpace
from .matched_filter import frequency_variances
from .model import build_model
from .parameters import GustParameters, ModelOptions, SectionParameters
from .regulations import TURBULENCE_SCALE
from .vonkarman import PrefilterFit, von_karman_prefilter, von_karman_psd

__all__ = ["TurbulenceResponse", "turbulence_response", "turbulence_statistics", "turbulence_covariance",
           "exact_spectrum_rms"]


@dataclass(frozen=True)
class TurbulenceResponse:
    """RMS responses of every output to continuous von Karman turbulence of unit RMS.

    Attributes
    ----------
    outputs : tuple of str
    A_bar : dict of str to float
        RMS of each output per unit RMS gust velocity (its unit per m/s).
    N0 : dict of str to float or None
        Zero crossings with positive slope per second; None where infinite (module notes).
    correlation : dict of str to dict of str to float
        ``rho_yz``.
    covariance : ndarray, shape (p, p)
        ``Sigma_y`` per unit gust variance.
    residual : float
        The Lyapunov equation's relative residual ``|A P + P A^T + B B^T| / |B B^T|`` (Frobenius), the
        backward error of every value.
    """

    outputs: tuple[str, ...]
    A_bar: dict[str, float]
    N0: dict[str, float | None]
    correlation: dict[str, dict[str, float]]
    covariance: np.ndarray
    residual: float = 0.0


def _check_stable(system: StateSpace) -> None:
    if system.n_states and np.max(system.eigenvalues.real) >= 0.0:
        raise ValueError("the system is unstable: continuous turbulence has no stationary response")


def _state_covariance(system: StateSpace) -> np.ndarray:
    P = linalg.solve_continuous_lyapunov(system.A, -system.B @ system.B.T)
    return 0.5 * (P + P.T)


def turbulence_covariance(system: StateSpace, U: float, L: float = TURBULENCE_SCALE,
                          fit: PrefilterFit = "eq36") -> np.ndarray:
    """``Sigma_y`` of every output of a stable ``system`` driven at ``w_G`` by unit-RMS von Karman turbulence.

    ``system`` is any linear model with the one input ``w_G`` (the section, or a closed
    loop, :func:`gustfmu_physics.gla.closed_loop`); ``U`` [m/s] scales the prefilter, ``fit`` is its
    rational fit of the spectrum (:data:`~gustfmu_physics.vonkarman.VON_KARMAN_FITS`).

    Raises
    ------
    ValueError
        If ``system`` is not stable (:func:`turbulence_statistics`).
    """
    return turbulence_statistics(system, U, L, fit).covariance


def turbulence_response(
    params: SectionParameters, options: ModelOptions | None = None, L: float = TURBULENCE_SCALE,
    fit: PrefilterFit = "eq36",
) -> TurbulenceResponse:
    """``A_bar``, ``N0`` and ``rho`` of every output of the section (module notes).

    Parameters
    ----------
    params : SectionParameters
        ``U`` is the true airspeed.
    options : ModelOptions, optional
    L : float
        Scale of turbulence [m] (default 2500 ft, CS-25.341(b)).
    fit : {"eq36", "rational9"}
        The prefilter's rational fit of the spectrum (:data:`~gustfmu_physics.vonkarman.VON_KARMAN_FITS`).

    Raises
    ------
    ValueError
        If the section is unstable (no stationary response exists), or the covariance
        cannot be computed (an airspeed so low that the prefilter is ill-conditioned).

    Examples
    --------
    >>> r = turbulence_response(SectionParameters())
    >>> r.N0["h"] is not None, r.N0["lift"] is None
    (True, True)
    """
    section = build_model(params, options).select(inputs="w_G")
    if np.max(section.eigenvalues.real) >= 0.0:
        raise ValueError(f"the section is unstable at U = {params.U:g} m/s (at or above its flutter speed): "
                         "continuous turbulence has no stationary response")
    return turbulence_statistics(section, params.U, L, fit)


def turbulence_statistics(system: StateSpace, U: float, L: float = TURBULENCE_SCALE,
                          fit: PrefilterFit = "eq36") -> TurbulenceResponse:
    """``A_bar``, ``N0`` and ``rho`` of every output of a stable ``system`` with the one input ``w_G``
    (module notes), behind the prefilter ``fit`` of unit RMS at the airspeed ``U`` [m/s].

    Raises
    ------
    ValueError
        If ``system`` is unstable, or the covariance cannot be computed (an airspeed so low that
        the prefilter is ill-conditioned).
    """
    _check_stable(system)
    cascade = system.series(von_karman_prefilter(GustParameters(L=L, sigma_g=1.0), U, fit=fit))
    P = _state_covariance(cascade)
    C = cascade.C  # D = 0: the prefilter has no feedthrough
    covariance = C @ P @ C.T
    if not (np.all(np.isfinite(covariance)) and np.all(np.diag(covariance) >= 0.0)):
        raise ValueError(f"the turbulence response cannot be computed at U = {U:g} m/s: the Lyapunov "
                         "equation is too ill-conditioned there (the prefilter's time constant L / U is "
                         f"{L / U:.3g} s)")
    BB = cascade.B @ cascade.B.T
    residual = float(np.linalg.norm(cascade.A @ P + P @ cascade.A.T + BB) / np.linalg.norm(BB))
    A_bar = np.sqrt(np.diag(covariance))
    CA, CB = C @ cascade.A, (C @ cascade.B)[:, 0]
    rate = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", CA, P, CA), 0.0))
    names = cascade.output_names
    scale = np.abs(C).max(axis=1) * np.abs(cascade.B).max()
    N0 = {n: (None if abs(CB[i]) > 1e-12 * scale[i] else float(rate[i] / (2 * np.pi * A_bar[i])))
          for i, n in enumerate(names)}
    rho = covariance / np.outer(A_bar, A_bar)
    return TurbulenceResponse(
        names,
        {n: float(A_bar[i]) for i, n in enumerate(names)},
        N0,
        {n: {m: float(rho[i, j]) for j, m in enumerate(names)} for i, n in enumerate(names)},
        covariance,
        residual,
    )


def exact_spectrum_rms(system: StateSpace, U: float, L: float = TURBULENCE_SCALE) -> tuple[np.ndarray, np.ndarray]:
    """``A_bar`` of every output of a stable ``system`` (input ``w_G``) for the von Karman spectrum itself
    (eq 35, unit RMS, scale ``L``, airspeed ``U``), and the estimated relative error of each
    (:func:`gustfmu_physics.matched_filter.frequency_variances`; half that of the variance).

    Raises
    ------
    ValueError
        If ``system`` is unstable.
    """
    _check_stable(system)
    gust = GustParameters(L=L, sigma_g=1.0)
    variance, error = frequency_variances(system, lambda w: 2 * np.pi * von_karman_psd(w, gust, U))
    return np.sqrt(variance), 0.5 * error
