"""Theodorsen's coefficients T1..T13 and his circulation function C(k).

Source: T. Theodorsen, "General Theory of Aerodynamic Instability and the Mechanism
of Flutter", NACA Report 496 (1935), whose ``a`` (elastic axis) and ``c`` (hinge) the
paper calls ``e`` and ``a``. In this module the arguments are named as in the paper:
``a`` is the hinge line and ``e`` the elastic axis, in half-chords aft of mid-chord.

Deviations of the paper's printed Appendix from Theodorsen
----------------------------------------------------------
* ``T3``: the Appendix prints ``+(1/8 + a^2)(arccos a)^2``; Theodorsen has a minus
  sign. Only the minus sign gives the flap a positive apparent moment of inertia
  about its hinge: for a hinge at the leading edge (a = -1) the flap is the whole
  plate pitching about its leading edge, whose apparent inertia is
  ``pi rho b^4 (1/8 + 1)``, i.e. ``T3(-1) = -(9/8) pi^2``.
* ``T9``: the Appendix prints ``(1/2)[(1/3)(1 - a^2)^(3/2) + a T4]``, with the hinge
  ``a``. Theodorsen's ``a`` there is the elastic axis, the paper's ``e``. Only then is
  the hinge moment of a given motion independent of the reference point chosen for
  ``h`` and ``alpha`` (``T9`` enters eq (21) as ``-2 T9 + T4 e``, which must not depend
  on ``e``). With the paper's ``e = 0`` both readings give the same number.

The others (T1, T2, T4, T5, T6 = T2, T7, T8, T10, T11, T12, T13) are printed correctly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import special

__all__ = ["TheodorsenCoefficients", "theodorsen_coefficients", "theodorsen_function"]


@dataclass(frozen=True)
class TheodorsenCoefficients:
    """The coefficients T1..T13 for one hinge line ``a`` and elastic axis ``e``."""

    T1: float
    T2: float
    T3: float
    T4: float
    T5: float
    T6: float
    T7: float
    T8: float
    T9: float
    T10: float
    T11: float
    T12: float
    T13: float


def theodorsen_coefficients(a: float, e: float) -> TheodorsenCoefficients:
    r"""Theodorsen's T-functions (NACA Report 496; the paper's Appendix).

    Parameters
    ----------
    a : float
        Hinge line, half-chords aft of mid-chord, ``-1 <= a <= 1``.
    e : float
        Elastic axis, half-chords aft of mid-chord.

    Returns
    -------
    TheodorsenCoefficients

    Notes
    -----
    With ``A = arccos a`` and ``S = sqrt(1 - a^2)``:

    .. math::

        T_1 &= -\tfrac13 S (2 + a^2) + a A \\
        T_2 &= a (1 - a^2) - S (1 + a^2) A + a A^2 \\
        T_3 &= -(\tfrac18 + a^2) A^2 + \tfrac14 a S A (7 + 2a^2) - \tfrac18 (1 - a^2)(5a^2 + 4) \\
        T_4 &= -A + a S \\
        T_5 &= -(1 - a^2) - A^2 + 2 a S A \\
        T_6 &= T_2 \\
        T_7 &= -(\tfrac18 + a^2) A + \tfrac18 a S (7 + 2a^2) \\
        T_8 &= -\tfrac13 S (2a^2 + 1) + a A \\
        T_9 &= \tfrac12 [\tfrac13 S^3 + e T_4] \\
        T_{10} &= S + A \\
        T_{11} &= A (1 - 2a) + S (2 - a) \\
        T_{12} &= S (2 + a) - A (2a + 1) \\
        T_{13} &= \tfrac12 [-T_7 - (a - e) T_1]

    ``T3`` and ``T9`` differ from the paper's printed Appendix; see the module notes.

    Examples
    --------
    >>> T = theodorsen_coefficients(a=0.5, e=0.0)
    >>> round(T.T10, 6)   # sqrt(3)/2 + pi/3
    1.913223
    """
    if not -1.0 <= a <= 1.0:
        raise ValueError(f"`a` = {a!r} is out of range: the hinge must lie on the chord, -1 <= a <= 1")
    A = float(np.arccos(a))
    S = float(np.sqrt(1.0 - a * a))
    T1 = -S * (2.0 + a * a) / 3.0 + a * A
    T2 = a * (1.0 - a * a) - S * (1.0 + a * a) * A + a * A * A
    # T3: minus sign on the first term as in Theodorsen (printed "+" in the Appendix).
    T3 = -(0.125 + a * a) * A * A + 0.25 * a * S * A * (7.0 + 2.0 * a * a) - 0.125 * (1.0 - a * a) * (
        5.0 * a * a + 4.0
    )
    T4 = -A + a * S
    T5 = -(1.0 - a * a) - A * A + 2.0 * a * S * A
    T6 = T2
    T7 = -(0.125 + a * a) * A + 0.125 * a * S * (7.0 + 2.0 * a * a)
    T8 = -S * (2.0 * a * a + 1.0) / 3.0 + a * A
    # T9: Theodorsen's elastic axis (the paper's e), not the hinge (printed "a T4").
    T9 = 0.5 * (S**3 / 3.0 + e * T4)
    T10 = S + A
    T11 = A * (1.0 - 2.0 * a) + S * (2.0 - a)
    T12 = S * (2.0 + a) - A * (2.0 * a + 1.0)
    T13 = 0.5 * (-T7 - (a - e) * T1)
    return TheodorsenCoefficients(T1, T2, T3, T4, T5, T6, T7, T8, T9, T10, T11, T12, T13)


def theodorsen_function(k: np.ndarray | float) -> np.ndarray:
    """Theodorsen's function ``C(k) = H1(k) / (H1(k) + i H0(k))`` (Hankel, second kind).

    Parameters
    ----------
    k : array_like
        Reduced frequency ``omega b / U``, > 0.

    Returns
    -------
    ndarray of complex
        ``C(k)``; it tends to 1 as k -> 0 and to 1/2 as k -> infinity.

    Examples
    --------
    >>> c = complex(theodorsen_function(0.1))
    >>> round(c.real, 4), round(c.imag, 4)
    (0.8319, -0.1723)
    """
    k = np.asarray(k, dtype=float)
    if np.any(~np.isfinite(k)) or np.any(k <= 0.0):
        raise ValueError("`k` must be finite and > 0")
    h1 = special.hankel2(1, k)
    h0 = special.hankel2(0, k)
    return h1 / (h1 + 1j * h0)
