r"""Continuous linear time-invariant systems and their exact stepping with a held input.

``dx/dt = A x + B u``, ``y = C x + D u`` with a single input. Over a step of length
``dt`` with ``u`` held constant the exact solution is

.. math::

    x(t + dt) = \Phi x(t) + \Gamma u, \qquad
    \Phi = e^{A\,dt}, \quad \Gamma = \int_0^{dt} e^{A s}\,ds\; B,

both read off one matrix exponential of the augmented matrix ``[[A, B], [0, 0]] dt``
(Van Loan). :class:`HeldInputStepper` keeps the step matrices of a few step sizes,
matched within a relative tolerance, so a constant step costs one exponential.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import linalg

__all__ = ["StateSpace", "HeldInputStepper", "held_input_matrices", "first_order_hold_response"]


@dataclass(frozen=True)
class StateSpace:
    """A single-input continuous LTI system.

    Parameters
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, 1)
    C : ndarray, shape (p, n)
    D : ndarray, shape (p, 1)

    Examples
    --------
    >>> first_order = StateSpace(np.array([[-2.0]]), np.array([[2.0]]), np.eye(1), np.zeros((1, 1)))
    >>> complex(first_order.transfer(0.0)[0, 0])
    (1+0j)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    @property
    def n_states(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    @cached_property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``A``."""
        return np.linalg.eigvals(self.A)

    def transfer(self, s: np.ndarray | complex) -> np.ndarray:
        """Frequency response ``C (sI - A)^-1 B + D``.

        Parameters
        ----------
        s : array_like of complex, shape (m,)

        Returns
        -------
        ndarray of complex, shape (m, p)
        """
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        eye = np.eye(self.n_states)
        rhs = self.B[:, 0].astype(complex)
        out = np.empty((s.size, self.C.shape[0]), dtype=complex)
        for i, si in enumerate(s):
            out[i] = self.C @ np.linalg.solve(si * eye - self.A, rhs) + self.D[:, 0]
        return out

    def select(self, output: int) -> StateSpace:
        """The system with only output number ``output``."""
        return StateSpace(self.A, self.B, self.C[output : output + 1], self.D[output : output + 1])

    def series(self, first: StateSpace) -> StateSpace:
        """The cascade ``self(first(u))``: ``first``'s single output drives ``self``."""
        if first.C.shape[0] != 1:
            raise ValueError("`first` must have a single output to drive a single-input system")
        n1, n2 = first.n_states, self.n_states
        A = np.block([[first.A, np.zeros((n1, n2))], [self.B @ first.C, self.A]])
        B = np.vstack([first.B, self.B @ first.D])
        C = np.hstack([self.D @ first.C, self.C])
        D = self.D @ first.D
        return StateSpace(A, B, C, D)

    def scaled_time(self, factor: float) -> StateSpace:
        """The same system in a time variable ``t' = t * factor`` (``d/dt' = d/dt / factor``)."""
        return StateSpace(self.A / factor, self.B / factor, self.C, self.D)


def held_input_matrices(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Phi, Gamma)`` of an exact step of length ``dt`` with the input held (Van Loan).

    Parameters
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, 1)
    dt : float
        Step length, > 0.

    Examples
    --------
    >>> Phi, Gamma = held_input_matrices(np.array([[-1.0]]), np.array([[1.0]]), np.log(2.0))
    >>> round(float(Phi[0, 0]), 12), round(float(Gamma[0, 0]), 12)
    (0.5, 0.5)
    """
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"`dt` = {dt!r} must be finite and > 0")
    n = A.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = A
    aug[:n, n:] = B
    E = linalg.expm(aug * dt)
    return E[:n, :n].copy(), E[:n, n:].copy()


def first_order_hold_response(system: StateSpace, u: np.ndarray, dt: float) -> np.ndarray:
    """Outputs at ``t_k = k dt`` for an input interpolated linearly between its samples.

    Exact for a piecewise-linear input (a first-order hold), from rest. Each step uses
    ``expm([[A, B, 0], [0, 0, 1], [0, 0, 0]] dt)``, which maps ``[x; u_k; r]`` with the
    slope ``r = (u_{k+1} - u_k) / dt`` to ``[x_{k+1}; u_{k+1}; r]``.

    Parameters
    ----------
    system : StateSpace
    u : array_like, shape (N + 1,)
        Input samples.
    dt : float

    Returns
    -------
    ndarray, shape (N + 1, p)

    Examples
    --------
    >>> integrator = StateSpace(np.zeros((1, 1)), np.ones((1, 1)), np.eye(1), np.zeros((1, 1)))
    >>> first_order_hold_response(integrator, np.array([0.0, 1.0, 2.0]), 1.0)[:, 0].tolist()
    [0.0, 0.5, 2.0]
    """
    u = np.asarray(u, dtype=float)
    n = system.n_states
    aug = np.zeros((n + 2, n + 2))
    aug[:n, :n] = system.A
    aug[:n, n] = system.B[:, 0]
    aug[n, n + 1] = 1.0
    E = linalg.expm(aug * dt)
    Phi, G0, G1 = E[:n, :n], E[:n, n], E[:n, n + 1]
    x = np.zeros((u.size, n))
    for k in range(u.size - 1):
        x[k + 1] = Phi @ x[k] + G0 * u[k] + G1 * (u[k + 1] - u[k]) / dt
    return x @ system.C.T + np.outer(u, system.D[:, 0])


class HeldInputStepper:
    r"""Exact stepping of a :class:`StateSpace` with its input held over each step.

    One step is one product with the cached matrix

    .. math::

        \begin{bmatrix} x_{k+1} \\ u_k \\ y_{k+1} \end{bmatrix} =
        \begin{bmatrix} \Phi & \Gamma \\ 0 & 1 \\ C\Phi & C\Gamma + D \end{bmatrix}
        \begin{bmatrix} x_k \\ u_k \end{bmatrix},

    so the outputs at the end of a step see the input held over it, and the result
    has the layout ``[x; u; y]`` whose head is the next product's operand (an FMU can
    step between two such buffers without copying).

    Parameters
    ----------
    system : StateSpace
    cache_size : int
        How many step sizes to keep matrices for (least recently used first out).
    rtol : float
        Two step sizes within this relative difference share one matrix (hosts' step
        sizes differ by a few ulps from step to step).

    Examples
    --------
    >>> sys1 = StateSpace(np.array([[-1.0]]), np.array([[1.0]]), np.eye(1), np.zeros((1, 1)))
    >>> stepper = HeldInputStepper(sys1)
    >>> xuy = stepper.step_matrix(np.log(2.0)) @ np.array([0.0, 1.0])
    >>> xuy.round(12).tolist()   # state, held input and output after one step
    [0.5, 1.0, 0.5]
    """

    def __init__(self, system: StateSpace, cache_size: int = 4, rtol: float = 1e-9) -> None:
        self.system = system
        self.cache_size = cache_size
        self.rtol = rtol
        self._cache: OrderedDict[float, np.ndarray] = OrderedDict()

    def step_matrix(self, dt: float) -> np.ndarray:
        """The ``(n + 1 + p) x (n + 1)`` step matrix for step ``dt`` (cached, matched within ``rtol``)."""
        for key in self._cache:
            if abs(key - dt) <= self.rtol * max(abs(key), abs(dt)):
                self._cache.move_to_end(key)
                return self._cache[key]
        Phi, Gamma = held_input_matrices(self.system.A, self.system.B, dt)
        C, D = self.system.C, self.system.D
        n = self.system.n_states
        hold = np.zeros((1, n + 1))
        hold[0, n] = 1.0
        matrix = np.block([[Phi, Gamma], [hold], [C @ Phi, C @ Gamma + D]])
        self._cache[dt] = matrix
        while len(self._cache) > self.cache_size:
            self._cache.popitem(last=False)
        return matrix

    def simulate(
        self, u: np.ndarray, dt: float, x0: np.ndarray | None = None, u_initial: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """States and outputs for held inputs ``u_0 .. u_{N-1}`` at a constant step ``dt``.

        Parameters
        ----------
        u : array_like, shape (N,)
        dt : float
        x0 : array_like, shape (n,), optional
            Initial state (default zero).
        u_initial : float
            The input before the first step, seen by ``y[0]`` through ``D`` (an FMU's
            input start value; default 0).

        Returns
        -------
        x : ndarray, shape (N + 1, n)
            ``x[k]`` at ``t = k dt``.
        y : ndarray, shape (N + 1, p)
            ``y[k]`` at ``t = k dt``: ``y[0] = C x0 + D u_initial``, then the output
            at the end of each step with the input held over it.
        """
        n = self.system.n_states
        u = np.asarray(u, dtype=float)
        M = self.step_matrix(dt)
        x = np.empty((u.size + 1, n))
        y = np.empty((u.size + 1, self.system.C.shape[0]))
        x[0] = np.zeros(n) if x0 is None else x0
        y[0] = self.system.C @ x[0] + self.system.D[:, 0] * u_initial
        Mx, Mu = M[:, :n], M[:, n]
        for k, uk in enumerate(u):
            xuy = Mx @ x[k] + Mu * uk
            x[k + 1] = xuy[:n]
            y[k + 1] = xuy[n + 1 :]
        return x, y
