r"""Limit cycles of the section with control-surface freeplay: the describing function (harmonic balance).

The hinge spring with freeplay ``delta`` exerts ``-K_beta dz(d)`` (:mod:`gustfmu_physics.freeplay`).
For a motion whose deflection is ``d = A sin(omega t)`` (zero mean, ``A > delta``), the first harmonic
of ``dz(d)`` is ``n(delta / A) d`` with the dead zone's describing function

.. math::

    n(r) = 1 - \frac{2}{\pi}\left(\arcsin r + r \sqrt{1 - r^2}\right), \qquad r = \delta / A,

which rises from 0 (``A = delta``: the flap free) to 1 (``A -> infinity``: the linear spring).
Harmonic balance replaces the spring by ``kappa K_beta`` with ``kappa = n(delta / A)``: the state matrix
``A(kappa) = A + (1 - kappa) K_beta b_f c_d`` (:func:`gustfmu_physics.freeplay.hinge_force_column`),
linear in ``kappa``; the structural damping of the hinge is kept as it is. A limit cycle is a
``kappa`` where ``A(kappa)`` has a pair of eigenvalues on the imaginary axis (the largest real part
is zero); its amplitude ratio is ``beta / delta = A / delta = 1 / n^{-1}(kappa)`` (with ``beta_c = 0``
the deflection is ``beta``) and its frequency the pair's. ``delta`` is the freeplay's half-width.

Everything scales with ``delta`` (the system is piecewise linear and homogeneous with zero-mean input):
``beta / delta`` against ``U`` is independent of ``delta``.

Branches. Each oscillatory mode of ``A(kappa)`` (the complex pairs, numbered by frequency, 0 the
lowest) gives a branch where its real part crosses zero; a crossing where the frequency order of two
modes changes (a jump of the sorted real parts, not a root) is discarded.

Stability (the usual criterion of the describing-function method): a cycle is stable when a slightly
larger amplitude damps the motion and a slightly smaller one excites it, i.e. when its mode's real
part falls as ``kappa`` (which rises with the amplitude) rises, and every other eigenvalue of
``A(kappa)`` is damped.

Only symmetric (zero-mean) single-harmonic cycles are predicted: asymmetric and period-n motions, which
time marching finds, are outside the method.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dof import FLAP, dof_index
from .freeplay import hinge_force_column
from .model import build_model
from .parameters import ModelOptions, SectionParameters

__all__ = ["DF_DEFAULTS", "dead_zone_gain", "amplitude_ratio", "DescribingFunctionPoint", "describing_function"]

#: Grid of the stiffness ratio ``kappa`` (roots are bracketed on it and refined by Brent's method).
DF_DEFAULTS: dict[str, float] = {"kappa_points": 200, "kappa_min": 1e-4, "kappa_max": 1.0 - 1e-6}


def dead_zone_gain(r: np.ndarray | float) -> np.ndarray:
    """The describing function ``n(r)`` of the dead zone, ``r = delta / A`` in [0, 1] (module notes).

    Examples
    --------
    >>> float(dead_zone_gain(1.0)), float(dead_zone_gain(0.0))
    (0.0, 1.0)
    """
    r = np.clip(np.asarray(r, dtype=float), 0.0, 1.0)
    return 1.0 - (2.0 / np.pi) * (np.arcsin(r) + r * np.sqrt(1.0 - r * r))


def amplitude_ratio(kappa: float) -> float:
    """``A / delta`` of the sinusoid whose equivalent hinge stiffness is ``kappa K_beta`` (``0 < kappa < 1``).

    Examples
    --------
    >>> round(amplitude_ratio(float(dead_zone_gain(0.5))), 12)
    2.0
    """
    from scipy import optimize  # see gustfmu_physics.flutter: the FMU does not need it

    if not 0.0 < kappa < 1.0:
        raise ValueError(f"`kappa` = {kappa!r} must be in (0, 1)")
    r = optimize.brentq(lambda r: float(dead_zone_gain(r)) - kappa, 0.0, 1.0, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    return 1.0 / r


@dataclass(frozen=True)
class DescribingFunctionPoint:
    """One harmonic-balance limit cycle.

    Attributes
    ----------
    U : float
        Airspeed [m/s].
    beta_over_delta : float
        Amplitude of ``beta`` over the freeplay half-width.
    kappa : float
        Equivalent hinge stiffness over ``K_beta``.
    frequency : float
        [Hz].
    stable : bool
        By the describing-function criterion (module notes).
    branch : int
        The mode whose real part crosses zero, by frequency (0: the lowest; module notes).
    """

    U: float
    beta_over_delta: float
    kappa: float
    frequency: float
    stable: bool
    branch: int

    def to_json(self) -> dict[str, float | bool | int]:
        """The point as a JSON object (SI units, frequency in Hz)."""
        return {"U": self.U, "beta_over_delta": self.beta_over_delta, "kappa": self.kappa,
                "frequency": self.frequency, "stable": self.stable, "branch": self.branch}


def _family(params: SectionParameters, options: ModelOptions | None) -> tuple[np.ndarray, np.ndarray]:
    """``(A(1), dA/dkappa)``: ``A(kappa) = A(1) + (kappa - 1) dA`` with ``dA = -K_beta b_f c_d``."""
    model = build_model(params, options)
    k, C_d, _ = model.spring_deflections()
    hinge = dof_index(FLAP)
    dA = -k[hinge] * np.outer(hinge_force_column(model), C_d[hinge])
    return model.A, dA


def describing_function(
    params: SectionParameters,
    U: np.ndarray,
    options: ModelOptions | None = None,
    kappa_points: int = int(DF_DEFAULTS["kappa_points"]),
) -> list[DescribingFunctionPoint]:
    """Every harmonic-balance limit cycle at each airspeed of ``U`` (module notes).

    At each airspeed the real part of every oscillatory mode of ``A(kappa)`` is sampled on a grid of
    ``kappa`` (geometric near 0, where the amplitude approaches ``delta``), and each sign change is
    refined by Brent's method.

    Parameters
    ----------
    params : SectionParameters
        The section (its ``U`` is replaced by each airspeed).
    U : array_like
        Airspeeds [m/s], > 0.
    options : ModelOptions, optional
        3-DOF.
    kappa_points : int
        Grid points in ``kappa``.

    Returns
    -------
    list of DescribingFunctionPoint
        By airspeed, then by amplitude.
    """
    from scipy import optimize  # module notes of gustfmu_physics.flutter

    lo, hi = DF_DEFAULTS["kappa_min"], DF_DEFAULTS["kappa_max"]
    grid = np.unique(np.concatenate([np.geomspace(lo, 0.05, kappa_points // 4),
                                     np.linspace(0.05, hi, kappa_points - kappa_points // 4)]))
    dof = (options or ModelOptions()).dof  # one oscillatory mode per degree of freedom
    points: list[DescribingFunctionPoint] = []
    for speed in np.asarray(U, dtype=float):
        A1, dA = _family(params.replace(U=float(speed)), options)

        def modes(kappa: float, A1: np.ndarray = A1, dA: np.ndarray = dA) -> tuple[np.ndarray, np.ndarray]:
            """The oscillatory eigenvalues by frequency (NaN where fewer), and all eigenvalues."""
            eig = np.linalg.eigvals(A1 + (kappa - 1.0) * dA)
            pairs = np.sort_complex(eig[eig.imag > 1e-9 * np.abs(eig).max()] * -1j) * 1j  # by frequency
            out = np.full(dof, np.nan + 0j)
            out[: min(dof, pairs.size)] = pairs[:dof]
            return out, eig

        real = np.array([modes(kappa)[0].real for kappa in grid])
        found: list[DescribingFunctionPoint] = []
        for mode in range(dof):
            values = real[:, mode]
            for j in np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0):
                kappa = optimize.brentq(lambda k, i=mode: float(modes(k)[0][i].real), grid[j], grid[j + 1],
                                        xtol=1e-14, rtol=1e-12)
                pair, eig = modes(kappa)
                if not abs(pair[mode].real) <= 1e-6 * abs(pair[mode]):
                    continue  # the frequency order changed here: a jump, not a root
                others = np.delete(eig, [np.argmin(np.abs(eig - pair[mode])),
                                         np.argmin(np.abs(eig - np.conj(pair[mode])))])  # less the pair itself
                found.append(DescribingFunctionPoint(
                    U=float(speed), beta_over_delta=amplitude_ratio(kappa), kappa=float(kappa),
                    frequency=float(pair[mode].imag) / (2.0 * np.pi),
                    stable=bool(values[j] > 0.0 > values[j + 1] and np.all(others.real < 0.0)), branch=mode,
                ))
        points += sorted(found, key=lambda p: p.kappa)
    return points
