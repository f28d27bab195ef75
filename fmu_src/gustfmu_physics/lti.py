r"""Continuous linear time-invariant systems with named signals, and their exact stepping.

``dx/dt = A x + B u``, ``y = C x + D u`` with ``m`` named inputs and ``p`` named
outputs (python-control's named I/O systems are the model: signals are picked and
connected by name, not by index). Over a step of length ``dt`` with ``u`` held
constant the exact solution is

.. math::

    x(t + dt) = \Phi x(t) + \Gamma u, \qquad
    \Phi = e^{A\,dt}, \quad \Gamma = \int_0^{dt} e^{A s}\,ds\; B,

both read off one matrix exponential of the augmented matrix ``[[A, B], [0, 0]] dt``
(Van Loan). :class:`HeldInputStepper` keeps the step matrices of a few step sizes,
matched within a relative tolerance, so a constant step costs one exponential.

:class:`DiscreteStateSpace` is the sampled-data form, ``z_{k+1} = F z_k + G u_k``,
``o_k = H z_k + J u_k``, where ``u_k`` is held over step ``k`` and ``o_k`` is read at
its end: :func:`held_discretisation` gives a held-input block as an FMU steps it
(``o_k = y(t_{k+1})``, the outputs an FMU reports after ``doStep``), and
:func:`step_average_discretisation` one whose ``o_k`` is the exact average of ``y``
over step ``k`` (the held value with the same impulse, fed to an FMU's input).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import linalg

__all__ = [
    "StateSpace", "settling_time", "HeldInputStepper", "held_input_matrices", "first_order_hold_response",
    "DiscreteStateSpace", "held_discretisation", "step_average_discretisation",
]

Signals = int | str | Sequence[int | str] | None


def _names(given: Sequence[str] | None, count: int, prefix: str, what: str) -> tuple[str, ...]:
    if given is None:
        return tuple(f"{prefix}{i}" for i in range(count))
    names = tuple(given)
    if len(names) != count or len(set(names)) != count:
        raise ValueError(f"`{what}` = {names!r} must hold {count} distinct names")
    return names


def _indices(selection: Signals, names: tuple[str, ...], what: str) -> list[int]:
    """Indices of ``selection`` (a name, an index, or a sequence of them; None: all)."""
    if selection is None:
        return list(range(len(names)))
    items = [selection] if isinstance(selection, (int, str, np.integer)) else list(selection)
    out = []
    for item in items:
        if isinstance(item, str):
            if item not in names:
                raise ValueError(f"unknown {what} {item!r}; the system has {', '.join(names)}")
            out.append(names.index(item))
        elif 0 <= int(item) < len(names):
            out.append(int(item))
        else:
            raise ValueError(f"{what} index {item!r} is out of range 0..{len(names) - 1}")
    return out


def _selection(system: StateSpace | DiscreteStateSpace, outputs: Signals, inputs: Signals
               ) -> tuple[list[int], list[int], tuple[str, ...], tuple[str, ...]]:
    """Rows, columns and names of a subsystem's outputs and inputs (``select``)."""
    rows = _indices(outputs, system.output_names, "output")
    cols = _indices(inputs, system.input_names, "input")
    return rows, cols, tuple(system.input_names[j] for j in cols), tuple(system.output_names[i] for i in rows)


@dataclass(frozen=True)
class StateSpace:
    """A continuous LTI system with named inputs and outputs.

    Parameters
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, m)
    C : ndarray, shape (p, n)
    D : ndarray, shape (p, m)
    input_names : sequence of str, optional
        Default ``u0, u1, ...``.
    output_names : sequence of str, optional
        Default ``y0, y1, ...``.

    Examples
    --------
    >>> first_order = StateSpace(np.array([[-2.0]]), np.array([[2.0]]), np.eye(1), np.zeros((1, 1)))
    >>> complex(first_order.transfer(0.0)[0, 0])
    (1+0j)
    >>> first_order.input_names, first_order.output_names
    (('u0',), ('y0',))
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    input_names: tuple[str, ...] | None = None
    output_names: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        n, m, p = self.A.shape[0], self.B.shape[1], self.C.shape[0]
        if self.A.shape != (n, n) or self.B.shape != (n, m) or self.C.shape != (p, n) or self.D.shape != (p, m):
            raise ValueError(
                f"inconsistent shapes: A {self.A.shape}, B {self.B.shape}, C {self.C.shape}, D {self.D.shape}"
            )
        object.__setattr__(self, "input_names", _names(self.input_names, m, "u", "input_names"))
        object.__setattr__(self, "output_names", _names(self.output_names, p, "y", "output_names"))

    @property
    def n_states(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of inputs."""
        return self.B.shape[1]

    @property
    def n_outputs(self) -> int:
        """Number of outputs."""
        return self.C.shape[0]

    @cached_property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``A``."""
        return np.linalg.eigvals(self.A)

    def feedthrough(self) -> dict[str, tuple[str, ...]]:
        """The inputs each output depends on at once: those whose entry of ``D`` is non-zero.

        Examples
        --------
        >>> s = StateSpace(np.zeros((1, 1)), np.ones((1, 2)), np.ones((2, 1)), np.array([[0.0, 3.0], [0.0, 0.0]]),
        ...                ("a", "b"), ("y", "z"))
        >>> s.feedthrough()
        {'y': ('b',), 'z': ()}
        """
        return {
            out: tuple(inp for j, inp in enumerate(self.input_names) if self.D[i, j] != 0.0)
            for i, out in enumerate(self.output_names)
        }

    def transfer(self, s: np.ndarray | complex, input: int | str = 0) -> np.ndarray:
        """Frequency response ``C (sI - A)^-1 B + D`` of every output to one input.

        Parameters
        ----------
        s : array_like of complex, shape (k,)
        input : int or str
            The input, by index or name (default the first).

        Returns
        -------
        ndarray of complex, shape (k, p)
        """
        (j,) = _indices(input, self.input_names, "input")
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        eye = np.eye(self.n_states)
        rhs = self.B[:, j].astype(complex)
        out = np.empty((s.size, self.n_outputs), dtype=complex)
        for i, si in enumerate(s):
            out[i] = self.C @ np.linalg.solve(si * eye - self.A, rhs) + self.D[:, j]
        return out

    def select(self, outputs: Signals = None, inputs: Signals = None) -> StateSpace:
        """The subsystem from ``inputs`` to ``outputs`` (names or indices; None: all).

        Examples
        --------
        >>> s = StateSpace(np.zeros((1, 1)), np.ones((1, 2)), np.ones((2, 1)), np.zeros((2, 2)), ("a", "b"), ("y", "z"))
        >>> sub = s.select("z", inputs=["b"])
        >>> sub.input_names, sub.output_names, sub.D.shape
        (('b',), ('z',), (1, 1))
        """
        rows, cols, input_names, output_names = _selection(self, outputs, inputs)
        return StateSpace(self.A, self.B[:, cols], self.C[rows], self.D[np.ix_(rows, cols)], input_names, output_names)

    def series(self, first: StateSpace) -> StateSpace:
        """The cascade ``self(first(u))``: ``first``'s outputs drive ``self``'s inputs, in order.

        The result has ``first``'s inputs and ``self``'s outputs.
        """
        if first.n_outputs != self.n_inputs:
            raise ValueError(
                f"`first` has {first.n_outputs} output(s); this system needs {self.n_inputs} input(s) "
                f"({', '.join(self.input_names)}): select them first"
            )
        n1, n2 = first.n_states, self.n_states
        A = np.block([[first.A, np.zeros((n1, n2))], [self.B @ first.C, self.A]])
        B = np.vstack([first.B, self.B @ first.D])
        C = np.hstack([self.D @ first.C, self.C])
        D = self.D @ first.D
        return StateSpace(A, B, C, D, first.input_names, self.output_names)

    def feedback(self, controller: StateSpace) -> StateSpace:
        r"""The loop of this system (the plant) and ``controller``, connected by signal names.

        Each controller input reads the plant's output of that name (``s = S y``); each
        controller output drives the plant's input of that name (the commands ``u_c``). With
        the plant's feedthrough ``D_b`` of the commands and ``D_w`` of its other inputs ``w``,
        the commands solve the algebraic loop

        .. math:: (I - D_c S D_b)\, u_c = C_c x_c + D_c S (C x + D_w w)

        (python-control's ``interconnect`` refuses algebraic loops). The loop's inputs are the
        plant's other inputs ``w``, in order; its outputs the plant's, then the commands; its
        states the plant's, then the controller's.

        Raises
        ------
        ValueError
            If a controller input is not a plant output, a controller output not a plant input,
            or the algebraic loop is singular.

        Examples
        --------
        >>> plant = StateSpace(-np.eye(1), np.array([[1.0, 1.0]]), np.eye(1), np.zeros((1, 2)), ("w", "u"), ("y",))
        >>> gain = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), -np.eye(1), ("y",), ("u",))
        >>> loop = plant.feedback(gain)
        >>> loop.input_names, loop.output_names, loop.A.tolist()
        (('w',), ('y', 'u'), [[-2.0]])
        """
        for names, valid, what in ((controller.input_names, self.output_names, "output"),
                                   (controller.output_names, self.input_names, "input")):
            unknown = [n for n in names if n not in valid]
            if unknown:
                raise ValueError(f"controller signals {unknown} are not {what}s of the plant; valid: {', '.join(valid)}")
        commands = [self.input_names.index(n) for n in controller.output_names]
        others = [j for j in range(self.n_inputs) if j not in commands]
        S = np.zeros((controller.n_inputs, self.n_outputs))
        S[range(controller.n_inputs), [self.output_names.index(n) for n in controller.input_names]] = 1.0
        B_w, B_b = self.B[:, others], self.B[:, commands]
        D_w, D_b = self.D[:, others], self.D[:, commands]
        loop_matrix = np.eye(len(commands)) - controller.D @ S @ D_b
        if abs(np.linalg.det(loop_matrix)) < 1e-12:
            raise ValueError("the algebraic loop of the controller's and the plant's feedthrough is singular")

        def solve(X: np.ndarray) -> np.ndarray:  # one command: a division, as the paper's loops were computed
            return X / loop_matrix[0, 0] if loop_matrix.shape == (1, 1) else np.linalg.solve(loop_matrix, X)

        n, nc = self.n_states, controller.n_states
        # u_c = G_x x + G_c x_c + G_w w
        G_x, G_c, G_w = solve(controller.D @ S @ self.C), solve(controller.C), solve(controller.D @ S @ D_w)
        y_x, y_c, y_w = self.C + D_b @ G_x, D_b @ G_c, D_w + D_b @ G_w  # the plant's outputs
        A = np.block([[self.A + B_b @ G_x, B_b @ G_c],
                      [controller.B @ S @ y_x, controller.A + controller.B @ S @ y_c]])
        B = np.vstack([B_w + B_b @ G_w, controller.B @ S @ y_w])
        C = np.vstack([np.hstack([y_x, y_c]), np.hstack([G_x, G_c])])
        D = np.vstack([y_w, G_w])
        return StateSpace(A.reshape(n + nc, n + nc), B, C, D, tuple(self.input_names[j] for j in others),
                          (*self.output_names, *controller.output_names))

    def scaled_time(self, factor: float) -> StateSpace:
        """The same system in a time variable ``t' = t * factor`` (``d/dt' = d/dt / factor``)."""
        return StateSpace(self.A / factor, self.B / factor, self.C, self.D, self.input_names, self.output_names)


def settling_time(system: StateSpace) -> float:
    """How long a response is followed after its excitation ends [s]: four periods of the slowest
    oscillatory mode (a free decay peaks within them), or the slowest real mode's decay to 1 %
    where no mode oscillates."""
    ev = system.eigenvalues
    oscillating = ev.imag[ev.imag > 1e-9]
    if oscillating.size:
        return 4 * 2 * np.pi / float(np.min(oscillating))
    return np.log(100.0) / float(-np.max(ev.real))


def held_input_matrices(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Phi, Gamma)`` of an exact step of length ``dt`` with the inputs held (Van Loan).

    Each column of ``Gamma`` is read off its own exponential ``expm([[A, b_j], [0, 0]] dt)``
    (``Phi`` off the first one), not off one exponential of ``[[A, B], [0, 0]] dt``: the
    scaling and squaring of each then depends on its own input's column only, so an
    input that is held at zero changes nothing in the others' results, to the last bit.

    Parameters
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, m)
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
    n, m = B.shape
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = A
    Gamma = np.empty((n, m))
    Phi = None
    for j in range(m):
        aug[:n, n] = B[:, j]
        E = linalg.expm(aug * dt)
        Gamma[:, j] = E[:n, n]
        if Phi is None:
            Phi = E[:n, :n].copy()
    return (linalg.expm(A * dt) if Phi is None else Phi), Gamma


def _input_array(u: np.ndarray, m: int) -> np.ndarray:
    """Input samples as shape (N, m); a 1-D array is one input's history."""
    u = np.asarray(u, dtype=float)
    if u.ndim == 1 and m == 1:
        u = u[:, None]
    if u.ndim != 2 or u.shape[1] != m:
        raise ValueError(f"`u` has shape {u.shape}; the system has {m} input(s): shape (N, {m}) is needed")
    return u


def first_order_hold_response(system: StateSpace, u: np.ndarray, dt: float) -> np.ndarray:
    """Outputs at ``t_k = k dt`` for inputs interpolated linearly between their samples.

    Exact for piecewise-linear inputs (a first-order hold), from rest. Each step uses
    ``expm([[A, B, 0], [0, 0, I], [0, 0, 0]] dt)``, which maps ``[x; u_k; r]`` with the
    slopes ``r = (u_{k+1} - u_k) / dt`` to ``[x_{k+1}; u_{k+1}; r]``. A batch of input
    histories runs in one pass (one matrix product per step for all of them).

    Parameters
    ----------
    system : StateSpace
    u : array_like, shape (N + 1,) for one input, (N + 1, m), or (N + 1, m, B) for a batch
        Input samples (of ``B`` runs).
    dt : float

    Returns
    -------
    ndarray, shape (N + 1, p), or (N + 1, p, B) for a batch

    Examples
    --------
    >>> integrator = StateSpace(np.zeros((1, 1)), np.ones((1, 1)), np.eye(1), np.zeros((1, 1)))
    >>> first_order_hold_response(integrator, np.array([0.0, 1.0, 2.0]), 1.0)[:, 0].tolist()
    [0.0, 0.5, 2.0]
    """
    n, m = system.n_states, system.n_inputs
    batch = np.ndim(u) == 3
    u = np.asarray(u, dtype=float) if batch else _input_array(u, m)
    if batch and u.shape[1] != m:
        raise ValueError(f"`u` has shape {u.shape}; the system has {m} input(s): shape (N + 1, {m}, B) is needed")
    aug = np.zeros((n + 2 * m, n + 2 * m))
    aug[:n, :n] = system.A
    aug[:n, n : n + m] = system.B
    aug[n : n + m, n + m :] = np.eye(m)
    E = linalg.expm(aug * dt)
    Phi, G0, G1 = E[:n, :n], E[:n, n : n + m], E[:n, n + m :]
    x = np.zeros((u.shape[0], n, *u.shape[2:]))
    for k in range(u.shape[0] - 1):
        x[k + 1] = Phi @ x[k] + G0 @ u[k] + G1 @ (u[k + 1] - u[k]) / dt
    if batch:
        return np.einsum("pn,knb->kpb", system.C, x) + np.einsum("pm,kmb->kpb", system.D, u)
    return x @ system.C.T + u @ system.D.T


class HeldInputStepper:
    r"""Exact stepping of a :class:`StateSpace` with its inputs held over each step.

    One step is one product with the cached matrix

    .. math::

        \begin{bmatrix} x_{k+1} \\ u_k \\ y_{k+1} \end{bmatrix} =
        \begin{bmatrix} \Phi & \Gamma \\ 0 & I \\ C\Phi & C\Gamma + D \end{bmatrix}
        \begin{bmatrix} x_k \\ u_k \end{bmatrix},

    so the outputs at the end of a step see the inputs held over it, and the result
    has the layout ``[x; u; y]`` whose head is the next product's operand (an FMU can
    step between two such buffers without copying). An input set after the step
    changes ``y`` by ``D (u_new - u_k)`` at once (FMI's live direct feedthrough).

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
        """The ``(n + m + p) x (n + m)`` step matrix for step ``dt`` (cached, matched within ``rtol``)."""
        for key in self._cache:
            if abs(key - dt) <= self.rtol * max(abs(key), abs(dt)):
                self._cache.move_to_end(key)
                return self._cache[key]
        Phi, Gamma = held_input_matrices(self.system.A, self.system.B, dt)
        C, D = self.system.C, self.system.D
        n, m = self.system.n_states, self.system.n_inputs
        hold = np.hstack([np.zeros((m, n)), np.eye(m)])
        matrix = np.block([[Phi, Gamma], [hold], [C @ Phi, C @ Gamma + D]])
        self._cache[dt] = matrix
        while len(self._cache) > self.cache_size:
            self._cache.popitem(last=False)
        return matrix

    def simulate(
        self, u: np.ndarray, dt: float, x0: np.ndarray | None = None, u_initial: np.ndarray | float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """States and outputs for held inputs ``u_0 .. u_{N-1}`` at a constant step ``dt``.

        Parameters
        ----------
        u : array_like, shape (N,) for one input or (N, m)
        dt : float
        x0 : array_like, shape (n,), optional
            Initial state (default zero).
        u_initial : array_like, shape (m,), optional
            The inputs before the first step, seen by ``y[0]`` through ``D`` (an FMU's
            input start values; default 0).

        Returns
        -------
        x : ndarray, shape (N + 1, n)
            ``x[k]`` at ``t = k dt``.
        y : ndarray, shape (N + 1, p)
            ``y[k]`` at ``t = k dt``: ``y[0] = C x0 + D u_initial``, then the outputs
            at the end of each step with the inputs held over it.
        """
        sys_ = self.system
        n, m = sys_.n_states, sys_.n_inputs
        u = _input_array(u, m)
        M = self.step_matrix(dt)
        x = np.empty((u.shape[0] + 1, n))
        x[0] = np.zeros(n) if x0 is None else x0
        u0 = np.zeros(m) if u_initial is None else np.broadcast_to(np.asarray(u_initial, dtype=float), (m,))
        Mx, Mu = M[:n, :n], M[:n, n:]
        for k in range(u.shape[0]):
            x[k + 1] = Mx @ x[k] + Mu @ u[k]
        held = np.vstack([u0, u])  # the input in force at each point
        return x, x @ sys_.C.T + held @ sys_.D.T


@dataclass(frozen=True)
class DiscreteStateSpace:
    r"""A sampled-data system with named signals: ``z_{k+1} = F z_k + G u_k``, ``o_k = H z_k + J u_k``.

    ``u_k`` is held over step ``k`` (from ``t_k = k dt`` to ``t_{k+1}``) and ``o_k`` is
    read at the end of that step (module notes).

    Parameters
    ----------
    F, G, H, J : ndarray
        Shapes (n, n), (n, m), (p, n), (p, m).
    dt : float
        The step [s].
    input_names, output_names : sequence of str, optional

    Examples
    --------
    >>> lag = StateSpace(np.array([[-1.0]]), np.array([[1.0]]), np.eye(1), np.zeros((1, 1)))
    >>> d = held_discretisation(lag, np.log(2.0))
    >>> d.impulse_response(3)[:, 0].round(12).tolist()   # o_k for u = (1, 0, 0)
    [0.5, 0.25, 0.125]
    """

    F: np.ndarray
    G: np.ndarray
    H: np.ndarray
    J: np.ndarray
    dt: float
    input_names: tuple[str, ...] | None = None
    output_names: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        n, m, p = self.F.shape[0], self.G.shape[1], self.H.shape[0]
        if self.F.shape != (n, n) or self.G.shape != (n, m) or self.H.shape != (p, n) or self.J.shape != (p, m):
            raise ValueError(
                f"inconsistent shapes: F {self.F.shape}, G {self.G.shape}, H {self.H.shape}, J {self.J.shape}"
            )
        if not (np.isfinite(self.dt) and self.dt > 0.0):
            raise ValueError(f"`dt` = {self.dt!r} must be finite and > 0")
        object.__setattr__(self, "input_names", _names(self.input_names, m, "u", "input_names"))
        object.__setattr__(self, "output_names", _names(self.output_names, p, "y", "output_names"))

    @property
    def n_states(self) -> int:
        """Number of states."""
        return self.F.shape[0]

    @cached_property
    def spectral_radius(self) -> float:
        """Largest modulus of the eigenvalues of ``F`` (< 1: stable)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.F)))) if self.n_states else 0.0

    def select(self, outputs: Signals = None, inputs: Signals = None) -> DiscreteStateSpace:
        """The subsystem from ``inputs`` to ``outputs`` (names or indices; None: all)."""
        rows, cols, input_names, output_names = _selection(self, outputs, inputs)
        return DiscreteStateSpace(self.F, self.G[:, cols], self.H[rows], self.J[np.ix_(rows, cols)], self.dt,
                                  input_names, output_names)

    def series(self, first: DiscreteStateSpace) -> DiscreteStateSpace:
        """The cascade ``self(first(u))`` at the same step: ``first``'s ``o_k`` is ``self``'s ``u_k``."""
        if first.H.shape[0] != self.G.shape[1]:
            raise ValueError(f"`first` has {first.H.shape[0]} output(s); this system needs {self.G.shape[1]} input(s)")
        if abs(first.dt - self.dt) > 1e-12 * self.dt:
            raise ValueError(f"`first` steps with dt = {first.dt!r}, this system with {self.dt!r}")
        n1, n2 = first.n_states, self.n_states
        F = np.block([[first.F, np.zeros((n1, n2))], [self.G @ first.H, self.F]])
        G = np.vstack([first.G, self.G @ first.J])
        H = np.hstack([self.J @ first.H, self.H])
        return DiscreteStateSpace(F, G, H, self.J @ first.J, self.dt, first.input_names, self.output_names)

    def simulate(self, u: np.ndarray, z0: np.ndarray | None = None) -> np.ndarray:
        """Outputs ``o_k`` (shape (N, p)) for inputs ``u_k`` (shape (N,) for one input, or (N, m))."""
        u = _input_array(u, self.G.shape[1])
        z = np.zeros(self.n_states) if z0 is None else np.asarray(z0, dtype=float)
        out = np.empty((u.shape[0], self.H.shape[0]))
        for k in range(u.shape[0]):
            out[k] = self.H @ z + self.J @ u[k]
            z = self.F @ z + self.G @ u[k]
        return out

    def impulse_response(self, count: int, input: int | str = 0) -> np.ndarray:
        """``o_0 .. o_{count-1}`` (shape (count, p)) for ``u_0 = 1`` on ``input`` and zero after.

        The states ``z_1 .. z_b`` of a block of ``b`` steps are one matrix, and each next block is
        ``F^b`` times it: a long response (an identified FMU's, 10^5 steps and more) costs
        ``count / b`` products rather than ``count`` Python steps.
        """
        out = np.empty((count, self.H.shape[0]))
        start = 0
        for chunk in self.impulse_blocks(input, max(min(count - 1, 2048), 1)):
            if start >= count:
                break
            k = min(chunk.shape[0], count - start)
            out[start:start + k] = chunk[:k]
            start += k
        return out

    def impulse_blocks(self, input: int | str = 0, block: int = 2048) -> Iterator[np.ndarray]:
        """The impulse response of :meth:`impulse_response` without end, as ``o_0`` (shape (1, p))
        and then blocks of ``block`` steps (shape (block, p))."""
        (j,) = _indices(input, self.input_names, "input")
        yield self.J[:, j][None, :].copy()
        Z = np.empty((self.n_states, block))
        z = self.G[:, j].copy()
        for k in range(block):
            Z[:, k] = z
            z = self.F @ z
        jump = np.linalg.matrix_power(self.F, block)
        while True:
            yield (self.H @ Z).T
            Z = jump @ Z


def held_discretisation(system: StateSpace, dt: float) -> DiscreteStateSpace:
    r"""``system`` as an FMU steps it: inputs held over each step, outputs read at its end.

    ``F = Phi``, ``G = Gamma``, ``H = C Phi``, ``J = C Gamma + D`` (the rows of
    :class:`HeldInputStepper`'s step matrix), so ``o_k = y(t_{k+1})`` with ``u_k`` in force.
    """
    Phi, Gamma = held_input_matrices(system.A, system.B, dt)
    return DiscreteStateSpace(Phi, Gamma, system.C @ Phi, system.C @ Gamma + system.D, dt,
                              system.input_names, system.output_names)


def step_average_discretisation(system: StateSpace, dt: float) -> DiscreteStateSpace:
    r"""``system`` with inputs held over each step and ``o_k`` the exact average of ``y`` over it.

    One exponential of ``[[A, B, 0], [0, 0, 0], [C, D, 0]] dt`` (the state, the held
    input and the integral of ``y``) gives ``F = Phi``, ``G = Gamma`` and
    ``o_k = (E_{yx} z_k + E_{yu} u_k) / dt``.

    Examples
    --------
    >>> integrator = StateSpace(np.zeros((1, 1)), np.ones((1, 1)), np.eye(1), np.zeros((1, 1)))
    >>> step_average_discretisation(integrator, 2.0).simulate(np.array([1.0, 0.0]))[:, 0].tolist()
    [1.0, 2.0]
    """
    n, m, p = system.n_states, system.n_inputs, system.n_outputs
    aug = np.zeros((n + m + p, n + m + p))
    aug[:n, :n], aug[:n, n : n + m] = system.A, system.B
    aug[n + m :, :n], aug[n + m :, n : n + m] = system.C, system.D
    E = linalg.expm(aug * dt)
    return DiscreteStateSpace(E[:n, :n], E[:n, n : n + m], E[n + m :, :n] / dt, E[n + m :, n : n + m] / dt, dt,
                              system.input_names, system.output_names)
