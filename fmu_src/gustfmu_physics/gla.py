r"""Gust-load alleviation: a linear controller on the control surface, closed loops, LQG design.

A controller is a linear system whose inputs are sensor outputs of the section (any of
:data:`gustfmu_physics.model.OUTPUT_INFO`'s linear outputs) and whose one output is the
command ``beta_c``. Section and controller are connected **by name**: each controller
input reads the section output of that name, and the section's input ``beta_c`` reads
the controller's output; ``w_G`` stays the loop's input.

* :func:`closed_loop`, the continuous loop; it solves the algebraic loop of a controller
  with feedthrough on a sensor with feedthrough (``h_ddot``, the loads).
* :func:`jacobi_loop`, the exact sampled-data loop of held-input blocks as a fixed-step
  co-simulation master runs them with **Jacobi** ordering: at each communication point
  every block's connected inputs are set from the outputs read at the end of the
  previous step (with the inputs of that step still in force), then all blocks step.
  A connected signal therefore reaches its reader one step late. With ``v_k`` the inputs
  held over step ``k``, ``r_k`` the outputs read at its end and ``q_k`` the connected
  part of ``v_k`` (``v_k = q_k + E e_k``, ``q_{k+1} = M r_k``), the loop's state is
  ``z = [x_1 .. x_N; q]``:

  .. math::

      x_{k+1} = F x_k + G q_k + G E e_k, \quad
      q_{k+1} = M H x_k + M J q_k + M J E e_k, \quad
      r_k = H x_k + J q_k + J E e_k,

  with the blocks' ``F, G, H, J`` (:func:`gustfmu_physics.lti.held_discretisation`)
  stacked block-diagonally. It tends to :func:`closed_loop` as the step goes to zero.
* :func:`design_lqg`, an LQG controller: the section with the ``consistent`` von Karman
  prefilter ahead of ``w_G`` (so the estimator knows the gust is coloured), an LQR on
  normalised weighted outputs, a Kalman estimator from the chosen sensors; the
  Riccati equations are python-control's (``lqr``, ``lqe``); the controller's realisation
  is balanced by a diagonal similarity (scipy's ``matrix_balance``). The cost per unit RMS
  turbulence is

  .. math::

      J = E\left[\sum_y W_y \left(\frac{y}{\bar A_{y,\mathrm{open}}}\right)^2 + R\,\beta_c^2\right],

  each output normalised by its open-loop ``A_bar`` (so the weights are free of units);
  ``R`` [1/rad^2] is the weight ``beta_c`` of ``weights``. Sensor noise is white with the
  intensity ``(nu A_bar_{s,open})^2`` [unit^2 s] for sensor ``s``; the process noise is the
  prefilter's unit white noise. The controller is strictly proper: ``u = -K x_hat``.

python-control is imported where it is used: the FMU bundles this package and needs
none of it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from .dof import FLAP_COMMAND, GUST_INPUT
from .lti import DiscreteStateSpace, StateSpace, held_discretisation
from .model import build_model
from .parameters import GustParameters, ModelOptions, SectionParameters
from .regulations import TURBULENCE_SCALE
from .turbulence import turbulence_response
from .vonkarman import von_karman_prefilter

__all__ = [
    "COMMAND",
    "GLA_DEFAULTS",
    "LoopSummary",
    "loop_summary",
    "check_controller",
    "closed_loop",
    "jacobi_loop",
    "LqgDesign",
    "design_lqg",
]

#: The controller's one output and the section's input it drives: the flap's command
#: (:data:`gustfmu_physics.dof.FLAP_COMMAND`).
COMMAND: str = FLAP_COMMAND.name
#: Defaults of :func:`design_lqg`: the sensors, the weights (outputs and ``beta_c``, module
#: notes) and the sensor noise fraction ``nu``.
GLA_DEFAULTS: dict[str, object] = {
    "sensors": ("h_ddot", "alpha_dot"),
    "weights": {"lift": 1.0, "M_alpha": 1.0, COMMAND: 100.0},
    "sensor_noise": 0.05,
}


def check_controller(controller: StateSpace, section: StateSpace) -> None:
    """Raise ValueError unless ``controller`` reads outputs of ``section`` and commands ``beta_c``.

    Examples
    --------
    >>> gain = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[-0.01]]),
    ...                   ("h_ddot",), ("beta_c",))
    >>> check_controller(gain, build_model())
    """
    if tuple(controller.output_names) != (COMMAND,):
        raise ValueError(f"controller `outputs` = {list(controller.output_names)}: it must be [{COMMAND!r}]")
    if COMMAND not in section.input_names:
        raise ValueError(f"the section has no input {COMMAND!r} to command (2-DOF?)")
    unknown = [name for name in controller.input_names if name not in section.output_names]
    if unknown:
        raise ValueError(f"controller `inputs` {unknown} are not outputs of the section; "
                         f"valid: {', '.join(section.output_names)}")


def closed_loop(section: StateSpace, controller: StateSpace) -> StateSpace:
    r"""The continuous closed loop: input ``w_G``; outputs the section's and ``beta_c``
    (:meth:`~gustfmu_physics.lti.StateSpace.feedback`, after :func:`check_controller`).

    The states are the section's, then the controller's.

    Raises
    ------
    ValueError
        If the controller does not fit the section, or the algebraic loop is singular.

    Examples
    --------
    >>> gain = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[0.0]]),
    ...                   ("alpha_dot",), ("beta_c",))
    >>> loop = closed_loop(build_model(), gain)
    >>> loop.input_names, loop.output_names[-1], bool(np.allclose(loop.A, build_model().A))
    (('w_G',), 'beta_c', True)
    """
    check_controller(controller, section)
    return section.feedback(controller)


def jacobi_loop(blocks: Sequence[StateSpace], dt: float) -> DiscreteStateSpace:
    """The exact sampled-data loop of ``blocks`` under a Jacobi fixed-step master (module notes).

    Every input whose name is an output of another block is connected to it; the other
    inputs are the loop's inputs, in the order met. The outputs are every block's, in
    order (their names must be distinct); ``o_k`` is what the master reads at the end of
    step ``k``.

    Parameters
    ----------
    blocks : sequence of StateSpace
        Each held over the step, as an FMU steps it.
    dt : float
        The communication step [s].

    Examples
    --------
    >>> gain = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[0.0]]),
    ...                   ("alpha_dot",), ("beta_c",))
    >>> loop = jacobi_loop([build_model(), gain], 1e-3)
    >>> loop.input_names, loop.n_states   # 12 section states, then the connected inputs
    (('w_G',), 14)
    """
    discrete = [held_discretisation(b, dt) for b in blocks]
    outputs = [name for b in blocks for name in b.output_names]
    if len(set(outputs)) != len(outputs):
        raise ValueError(f"the blocks' output names {outputs} must be distinct")
    inputs = [name for b in blocks for name in b.input_names]
    owner = [i for i, b in enumerate(blocks) for _ in b.input_names]
    produced = {name: i for i, b in enumerate(blocks) for name in b.output_names}
    connected = [j for j, name in enumerate(inputs) if name in produced and produced[name] != owner[j]]
    external = [j for j in range(len(inputs)) if j not in connected]
    F, G, H, J = (linalg.block_diag(*[getattr(d, a) for d in discrete]) for a in "FGHJ")
    nv, nq = len(inputs), len(connected)
    # v = Q q + E e: Q places the connected inputs, E the external ones; q+ = M_r r.
    Q = np.zeros((nv, nq))
    Q[connected, range(nq)] = 1.0
    E = np.zeros((nv, len(external)))
    E[external, range(len(external))] = 1.0
    M_r = np.zeros((nq, len(outputs)))
    for row, j in enumerate(connected):
        M_r[row, outputs.index(inputs[j])] = 1.0
    Hz = np.hstack([H, J @ Q])
    Jz = J @ E
    Fz = np.block([[F, G @ Q], [M_r @ H, M_r @ J @ Q]])
    Gz = np.vstack([G @ E, M_r @ Jz])
    return DiscreteStateSpace(Fz, Gz, Hz, Jz, dt, tuple(inputs[j] for j in external), tuple(outputs))


@dataclass(frozen=True)
class LqgDesign:
    """Result of :func:`design_lqg`.

    Attributes
    ----------
    controller : StateSpace
        Inputs: the sensors; output ``beta_c``; its states estimate the prefilter's
        (first) and the section's, each scaled by the balancing (module notes).
    sensors : tuple of str
    weights : dict of str to float
        The outputs' weights and ``beta_c``'s ``R`` (module notes).
    sensor_noise : float
        ``nu``.
    open_loop_A_bar : dict of str to float
        The normalisation.
    gain : ndarray, shape (1, n)
        The LQR gain ``K``.
    estimator_gain : ndarray, shape (n, len(sensors))
        The Kalman gain ``L``.
    """

    controller: StateSpace
    sensors: tuple[str, ...]
    weights: dict[str, float]
    sensor_noise: float
    open_loop_A_bar: dict[str, float]
    gain: np.ndarray
    estimator_gain: np.ndarray


def _check_positive(name: str, value: float, allow_zero: bool) -> float:
    value = float(value)
    if not np.isfinite(value) or value < 0.0 or (value == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"`{name}` = {value!r} must be finite and {bound}")
    return value


def design_lqg(
    params: SectionParameters | None = None,
    options: ModelOptions | None = None,
    sensors: Sequence[str] = GLA_DEFAULTS["sensors"],  # type: ignore[assignment]
    weights: Mapping[str, float] | None = None,
    sensor_noise: float = GLA_DEFAULTS["sensor_noise"],  # type: ignore[assignment]
    L: float = TURBULENCE_SCALE,
) -> LqgDesign:
    """An LQG gust-load alleviation controller for the section at ``params`` (module notes).

    Parameters
    ----------
    params : SectionParameters, optional
        The design point (default the paper's).
    options : ModelOptions, optional
        3-DOF.
    sensors : sequence of str
        Section outputs the controller reads (default ``h_ddot, alpha_dot``).
    weights : mapping of str to float, optional
        ``W_y`` of outputs, and ``R`` under ``"beta_c"`` (> 0); default
        :data:`GLA_DEFAULTS`. An output weight of 0 drops it.
    sensor_noise : float
        ``nu`` > 0.
    L : float
        Scale of turbulence of the prefilter [m].

    Returns
    -------
    LqgDesign

    Examples
    --------
    >>> design = design_lqg()
    >>> design.controller.input_names, design.controller.output_names, design.controller.n_states
    (('h_ddot', 'alpha_dot'), ('beta_c',), 15)
    """
    import control  # module notes

    params = SectionParameters() if params is None else params
    section = build_model(params, options)
    weights = dict(GLA_DEFAULTS["weights"] if weights is None else weights)  # type: ignore[arg-type]
    sensors = tuple(sensors)
    if not sensors or len(set(sensors)) != len(sensors):
        raise ValueError(f"`sensors` = {list(sensors)} must name at least one output, each once")
    for kind, names, extra in (("sensor", sensors, ()), ("weight", weights, (COMMAND,))):
        for name in names:
            if name not in (*section.output_names, *extra):
                raise ValueError(f"{kind} {name!r} is not an output of the section; valid: "
                                 f"{', '.join((*section.output_names, *extra))}")
    R = _check_positive(f"weights[{COMMAND!r}]", weights.get(COMMAND, GLA_DEFAULTS["weights"][COMMAND]), False)  # type: ignore[index]
    performance = {n: _check_positive(f"weights[{n!r}]", w, True) for n, w in weights.items() if n != COMMAND}
    performance = {n: w for n, w in performance.items() if w > 0.0}
    if not performance:
        raise ValueError(f"`weights` = {weights}: at least one output needs a weight > 0")
    nu = _check_positive("sensor_noise", sensor_noise, False)
    weights = {**performance, COMMAND: R}

    A_bar = turbulence_response(params, options, L=L).A_bar
    prefilter = von_karman_prefilter(GustParameters(L=L, sigma_g=1.0), params.U)
    # The design plant: white noise n -> prefilter -> w_G; inputs (n, beta_c).
    iw, ib = section.input_names.index(GUST_INPUT), section.input_names.index(COMMAND)
    nf, ns = prefilter.n_states, section.n_states
    A = np.block([[prefilter.A, np.zeros((nf, ns))], [section.B[:, [iw]] @ prefilter.C, section.A]])
    B_n = np.vstack([prefilter.B, np.zeros((ns, 1))])
    B_u = np.vstack([np.zeros((nf, 1)), section.B[:, [ib]]])

    def rows(names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        idx = [section.output_names.index(n) for n in names]
        return np.hstack([section.D[np.ix_(idx, [iw])] @ prefilter.C, section.C[idx]]), section.D[np.ix_(idx, [ib])]

    C_z, D_z = rows(list(performance))
    W = np.diag([w / A_bar[n] ** 2 for n, w in performance.items()])
    Q = C_z.T @ W @ C_z
    C_y, D_y = rows(sensors)
    V = np.diag([(nu * A_bar[s]) ** 2 for s in sensors])
    try:  # python-control's Riccati solvers: a TypeError (ControlArgument) or ValueError for bad matrices
        gain, _, _ = control.lqr(A, B_u, 0.5 * (Q + Q.T), R + D_z.T @ W @ D_z, C_z.T @ W @ D_z)
        estimator, _, _ = control.lqe(A, B_n, C_y, np.eye(1), V)
    except (TypeError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        raise ValueError(f"the LQG design has no solution at U = {params.U:g} m/s with weights {weights} and sensor "
                         f"noise {nu:g}: {(str(exc).splitlines() or [type(exc).__name__])[0]}") from None
    gain, estimator = np.asarray(gain, float), np.asarray(estimator, float)
    A_c = A - B_u @ gain - estimator @ (C_y - D_y @ gain)
    # A diagonal similarity x = T x' balances A_c (its rows and columns span ten decades: the
    # prefilter's states against the section's); the input-output map is the same, and every
    # matrix exponential of a step (scipy's, the native core's) is then accurate to rounding.
    _, T = linalg.matrix_balance(A_c, permute=False, separate=True)
    t = T[0]
    controller = StateSpace(A_c * t[None, :] / t[:, None], estimator / t[:, None], -gain * t[None, :],
                            np.zeros((1, len(sensors))), sensors, (COMMAND,))
    return LqgDesign(controller, sensors, weights, nu, {n: float(v) for n, v in A_bar.items()}, gain, estimator)


@dataclass(frozen=True)
class LoopSummary:
    """What a designer checks first of a closed loop (:func:`loop_summary`).

    Attributes
    ----------
    poles : ndarray of complex
        The closed loop's eigenvalues [1/s], least damped first.
    gain_margin, phase_margin, vector_margin : float
        At the plant input (the loop broken at ``beta_c``), the smallest over every crossing:
        the gain margin [-] (``inf`` where the phase never crosses -180 deg), the phase margin
        [deg] (``inf`` where the loop gain never crosses 1; negative at a crossing of a
        conditionally stable loop) and the vector margin ``min |1 + L(i omega)|`` [-], the
        distance of the Nyquist curve from -1, which no crossing hides.
    crossover : float or None
        The loop gain's crossover frequency of the phase margin [rad/s].
    A_bar_open, A_bar_closed : dict of str to float
        ``A_bar`` of each output (unit RMS von Karman turbulence), open and closed loop.
    """

    poles: np.ndarray
    gain_margin: float
    phase_margin: float
    vector_margin: float
    crossover: float | None
    A_bar_open: dict[str, float]
    A_bar_closed: dict[str, float]

    @property
    def reduction_percent(self) -> dict[str, float]:
        """``100 (1 - closed / open)`` of each output's ``A_bar``."""
        return {y: 100.0 * (1.0 - self.A_bar_closed[y] / a) for y, a in self.A_bar_open.items() if a > 0.0}


def loop_summary(section: StateSpace, controller: StateSpace, U: float, L: float = TURBULENCE_SCALE) -> LoopSummary:
    """The closed loop's poles, its margins at the plant input and its ``A_bar`` reductions.

    The loop transfer at the plant input is ``L(s) = -K(s) G(s)``, with ``G`` the section from
    ``beta_c`` to the sensors and ``K`` the controller (``beta_c = K y``: python-control's
    margins assume negative feedback).

    Raises
    ------
    ValueError
        If the closed loop is unstable (it has no ``A_bar``).

    Examples
    --------
    >>> design = design_lqg()
    >>> summary = loop_summary(build_model(), design.controller, 28.6)
    >>> bool(0.0 < summary.vector_margin < 1.0), bool(summary.reduction_percent["lift"] > 0.0)
    (True, True)
    """
    import control  # module notes

    from .turbulence import turbulence_covariance

    loop = closed_loop(section, controller)
    poles = loop.eigenvalues
    poles = poles[np.argsort(-poles.real / np.maximum(np.abs(poles), 1e-300))]  # least damped first
    plant = section.select(outputs=list(controller.input_names), inputs=COMMAND)
    broken = controller.series(plant)  # beta_c -> sensors -> beta_c
    L_s = control.ss(broken.A, broken.B, -broken.C, -broken.D)
    gain_margin, phase_margin, vector_margin, _, crossover, _ = control.stability_margins(L_s)
    open_cov = turbulence_covariance(section.select(inputs=GUST_INPUT), U, L)
    closed_cov = turbulence_covariance(loop, U, L)
    names = section.output_names
    return LoopSummary(poles, float(gain_margin), float(phase_margin), float(vector_margin),
                       None if not np.isfinite(crossover) else float(crossover),
                       {n: float(np.sqrt(open_cov[i, i])) for i, n in enumerate(names)},
                       {n: float(np.sqrt(closed_cov[i, i])) for i, n in enumerate(names)})
