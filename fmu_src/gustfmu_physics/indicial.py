r"""Exponential approximations of the Wagner and Kussner indicial functions.

An indicial function of the form (eq 24)

.. math::  \phi(\tau) = b_0 - \sum_i b_i e^{-\beta_i \tau}

has the Laplace transform (eq 25) :math:`\bar\phi(p) = b_0/p - \sum_i b_i/(p + \beta_i)`
in the reduced time ``tau = U t / b``. A response built by Duhamel's integral from it,
``f(0) phi(tau) + int_0^tau f'(s) phi(tau - s) ds`` (eqs 26, 29, 34), has the transform
``p phi_bar(p) f_bar(p)``, and

.. math::  p\bar\phi(p) = \Big(b_0 - \sum_i b_i\Big) + \sum_i b_i \frac{\beta_i}{p + \beta_i}.

This is how the lag states of the state-space model realise it: each lag state
``z_i`` is a first-order low-pass of ``f`` with ``dz_i/dtau = beta_i (f - z_i)``, and
the response is ``(b0 - sum b_i) f + sum b_i z_i``. At ``p = i k`` the same
expression with Wagner's coefficients approximates Theodorsen's ``C(k)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["IndicialFunction", "WAGNER_JONES", "KUSSNER_JONES"]


@dataclass(frozen=True)
class IndicialFunction:
    """``phi(tau) = b0 - sum_i b_i exp(-beta_i tau)`` (eq 24).

    Parameters
    ----------
    b0 : float
        Final value.
    b : tuple of float
        Amplitudes of the exponentials.
    beta : tuple of float
        Decay rates in reduced time (``tau = U t / b``), > 0.
    """

    b0: float
    b: tuple[float, ...]
    beta: tuple[float, ...]

    @property
    def initial_value(self) -> float:
        """``phi(0) = b0 - sum b_i``: the direct feed-through of a lag realisation."""
        return self.b0 - sum(self.b)

    def __call__(self, tau: np.ndarray | float) -> np.ndarray:
        """Evaluate ``phi(tau)``, eq (24)."""
        tau = np.asarray(tau, dtype=float)
        return self.b0 - sum(bi * np.exp(-be * tau) for bi, be in zip(self.b, self.beta))

    def duhamel_transfer(self, p: np.ndarray | complex) -> np.ndarray:
        """``p phi_bar(p)``: transfer of Duhamel's integral in the reduced-time Laplace variable.

        At ``p = i k`` Wagner's version approximates Theodorsen's function ``C(k)``.

        Examples
        --------
        >>> complex(WAGNER_JONES.duhamel_transfer(0.0))
        (1+0j)
        >>> round(float(KUSSNER_JONES.duhamel_transfer(1e9).real), 6)
        0.0
        """
        p = np.asarray(p, dtype=complex)
        return self.initial_value + sum(bi * be / (p + be) for bi, be in zip(self.b, self.beta))


#: R.T. Jones' approximation of Wagner's function, eq (25).
WAGNER_JONES = IndicialFunction(b0=1.0, b=(0.165, 0.335), beta=(0.0455, 0.300))

#: The exponential approximation of Kussner's function used by the paper, eq (28).
KUSSNER_JONES = IndicialFunction(b0=1.0, b=(0.500, 0.500), beta=(0.130, 1.000))
