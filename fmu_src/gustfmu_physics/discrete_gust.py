r"""Discrete gusts as shapes: the one-minus-cosine gust of eq (44) and tabulated gusts.

A :class:`GustShape` is a gust velocity ``w(t)`` on ``[0, duration]``, zero elsewhere, with
its exact running integral ``int_0^t w``: an FMU holds its input over each communication
step, and the held value with the gust's own impulse over a step is the step average
``(1/dt) int_{k dt}^{(k+1) dt} w`` (:meth:`GustShape.step_averages`), which only the exact
integral gives. Every analysis that runs a gust (the loads, the study's 1-cos gusts, the
GLA, the worst case, the identification, the contract's reference inputs) takes a shape;
a new shape is one class here.

**One-minus-cosine** (eq 44):

.. math::

    w(t) = A \left(1 - \cos \frac{2 \pi t}{\ell}\right), \quad 0 \le t \le \ell,

the gust of peak velocity ``2 A`` and gradient distance ``H = U l / 2`` (``n = H / (2 b)``
chords; ``l = 4 n`` in reduced time). Its energy is ``int w^2 = 1.5 A^2 l`` (eqs 46, 47).
CS-25.341(a)(2) writes the same gust over the distance ``s = U t`` penetrated into it, with
``l = 2 H / U`` and ``A = U_ds / 2``.

**Tabulated**: samples ``(t_i, w_i)``, ``t_0 = 0``, linear between them: the integral is
exact for that interpolation (the trapezoids, and the quadratic within a segment).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

__all__ = ["GustShape", "OneMinusCosine", "OneMinusCosineGust", "TabulatedGust", "one_minus_cosine"]


class GustShape(ABC):
    """A gust velocity history on ``[0, duration]``, zero elsewhere, with its exact integral (module notes)."""

    @property
    @abstractmethod
    def duration(self) -> float:
        """Where the gust ends (it starts at 0), in the time unit of the shape."""

    @abstractmethod
    def value(self, t: np.ndarray) -> np.ndarray:
        """``w(t)`` at an array of times."""

    @abstractmethod
    def integral(self, t: np.ndarray) -> np.ndarray:
        """``int_0^t w`` at an array of times, exactly."""

    def step_averages(self, count: int, dt: float) -> np.ndarray:
        """The held values over ``count`` steps of ``dt`` from 0: ``(1/dt) int_{k dt}^{(k+1) dt} w``.

        Examples
        --------
        >>> OneMinusCosineGust(2.0, 1.0).step_averages(3, 1.0).round(12).tolist()   # A l over the gust
        [1.0, 1.0, 0.0]
        """
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"`dt` = {dt!r} must be finite and > 0")
        return np.diff(np.asarray(self.integral(np.arange(int(count) + 1) * dt), dtype=float)) / dt


@dataclass(frozen=True)
class OneMinusCosine:
    """Samples of the 1-cos gust, its slope and its running integral ``int_0^t w``."""

    value: np.ndarray
    slope: np.ndarray
    integral: np.ndarray


def one_minus_cosine(t: np.ndarray, length: float, amplitude: float) -> OneMinusCosine:
    """The 1-cos gust ``amplitude (1 - cos(2 pi t / length))`` on ``[0, length]`` (eq 44), sampled.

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


@dataclass(frozen=True)
class OneMinusCosineGust(GustShape):
    """The 1-cos gust of eq (44) as a shape: ``length`` ``l`` and ``amplitude`` ``A`` (half the peak)."""

    length: float
    amplitude: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.length) and self.length > 0):
            raise ValueError(f"`length` = {self.length!r} must be finite and > 0")
        if not np.isfinite(self.amplitude):
            raise ValueError(f"`amplitude` = {self.amplitude!r} must be finite")

    @property
    def duration(self) -> float:
        return float(self.length)

    def value(self, t: np.ndarray) -> np.ndarray:
        return one_minus_cosine(t, self.length, self.amplitude).value

    def integral(self, t: np.ndarray) -> np.ndarray:
        return one_minus_cosine(t, self.length, self.amplitude).integral


@dataclass(frozen=True, eq=False)
class TabulatedGust(GustShape):
    """A gust given by samples ``(times[i], values[i])``, linear between them (module notes).

    Parameters
    ----------
    times : array_like
        Strictly increasing, from 0; at least two.
    values : array_like
        Finite, one per time.

    Examples
    --------
    >>> g = TabulatedGust([0.0, 1.0, 2.0], [0.0, 2.0, 0.0])
    >>> g.integral(np.array([0.5, 1.0, 3.0])).tolist(), g.step_averages(2, 1.0).tolist()
    ([0.25, 1.0, 2.0], [1.0, 1.0])
    """

    times: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        t, w = np.asarray(self.times, dtype=float), np.asarray(self.values, dtype=float)
        if t.ndim != 1 or t.size < 2 or w.shape != t.shape:
            raise ValueError(f"`times` {t.shape} and `values` {w.shape} must be one-dimensional, of the same "
                             "length, at least 2")
        if t[0] != 0.0 or not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
            raise ValueError("`times` must start at 0 and increase strictly, finite")
        if not np.all(np.isfinite(w)):
            raise ValueError("`values` must be finite")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "values", w)
        object.__setattr__(self, "_nodes", np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))]))

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def value(self, t: np.ndarray) -> np.ndarray:
        return np.interp(np.asarray(t, dtype=float), self.times, self.values, left=0.0, right=0.0)

    def integral(self, t: np.ndarray) -> np.ndarray:
        tc = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        k = np.clip(np.searchsorted(self.times, tc, side="right") - 1, 0, self.times.size - 2)
        s = tc - self.times[k]
        slope = (self.values[k + 1] - self.values[k]) / (self.times[k + 1] - self.times[k])
        return self._nodes[k] + self.values[k] * s + 0.5 * slope * s * s
