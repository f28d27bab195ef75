r"""The one-minus-cosine discrete gust of eq (44).

.. math::

    w(t) = A \left(1 - \cos \frac{2 \pi t}{\ell}\right), \quad 0 \le t \le \ell,

and zero elsewhere: the gust of peak velocity ``2 A`` and gradient distance
``H = U l / 2`` (``n = H / (2 b)`` chords; ``l = 4 n`` in reduced time). Its energy is
``int w^2 = 1.5 A^2 l`` (eqs 46, 47).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["OneMinusCosine", "one_minus_cosine"]


@dataclass(frozen=True)
class OneMinusCosine:
    """Samples of the gust, its slope and its running integral ``int_0^t w``."""

    value: np.ndarray
    slope: np.ndarray
    integral: np.ndarray


def one_minus_cosine(t: np.ndarray, length: float, amplitude: float) -> OneMinusCosine:
    """The 1-cos gust ``amplitude (1 - cos(2 pi t / length))`` on ``[0, length]`` (eq 44).

    Parameters
    ----------
    t : array_like
        Times (any unit; ``length`` in the same).
    length : float
        Gust length ``l`` (> 0).
    amplitude : float
        ``A``: half the peak velocity.

    Examples
    --------
    >>> g = one_minus_cosine(np.array([0.0, 0.5, 1.0, 2.0]), 1.0, 1.0)
    >>> g.value.round(12).tolist(), g.integral.round(12).tolist()
    ([0.0, 2.0, 0.0, 0.0], [0.0, 0.5, 1.0, 1.0])
    """
    if not (np.isfinite(length) and length > 0):
        raise ValueError(f"`length` = {length!r} must be finite and > 0")
    t = np.asarray(t, dtype=float)
    inside = (t >= 0.0) & (t <= length)
    tc = np.clip(t, 0.0, length)
    w0 = 2.0 * np.pi / length
    value = np.where(inside, amplitude * (1.0 - np.cos(w0 * tc)), 0.0)
    slope = np.where(inside, amplitude * w0 * np.sin(w0 * tc), 0.0)
    integral = amplitude * (tc - np.sin(w0 * tc) / w0)
    return OneMinusCosine(value, slope, integral)
