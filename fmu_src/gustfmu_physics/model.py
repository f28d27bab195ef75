r"""The augmented linear model of the typical section in a gust, in physical time.

Sign conventions (used everywhere in the project)
-------------------------------------------------
* ``h``: plunge of the elastic axis, positive DOWN [m] (Theodorsen).
* ``alpha``: pitch about the elastic axis, positive NOSE UP [rad].
* ``beta``: control-surface deflection about the hinge, positive TRAILING EDGE DOWN
  [rad], measured relative to the chord line.
* ``L``: aerodynamic force positive in the direction of ``h``, i.e. DOWN (eq 18a's
  ``L^M + L^G``; Theodorsen's ``P``). ``M_alpha`` nose up about the elastic axis,
  ``M_beta`` trailing edge down about the hinge.
* ``w_0.75c``: the downwash at the three-quarter chord that the motion requires
  (eq 22); it is positive when the section moves down or pitches nose up.
* ``beta_c``: commanded control-surface angle [rad], positive TRAILING EDGE DOWN (the
  actuator's input; see "The control input" below).
* ``w_G``: gust velocity, positive DOWN. Eqs (29), (33) and (34) make a positive
  ``w_G`` act like a negative ``w_0.75c`` (``w_G = -w_0.75c``, eq 33): it pushes the
  section in +h. The Nomenclature calls ``w_G`` an "upwash", which contradicts those
  equations; as the system is linear, the other choice flips the sign of every
  response and changes no maximum and no energy.

Equations
---------
Equations of motion (18), ``M_s q'' + D_s q' + K_s q = F``, with the structural mass,
damping and stiffness ``M_s``, ``D_s``, ``K_s`` of
:class:`~gustfmu_physics.parameters.SectionParameters` (``D_s`` is the viscous damping
of the uncoupled modes, ``2 zeta omega`` times each degree of freedom's generalised
mass, zero in the paper; the plunge mass ``m_T`` is ``m`` in the paper), and the
aerodynamic loads of eqs (19)-(21) written as

.. math::

    F = -M_a \ddot q - D_a \dot q - K_a q + \rho b U\, s_C\, (C w_{0.75c}) + F^G,

with ``q = (h, alpha, beta)``. ``C w_0.75c`` is realised with R.T. Jones' Wagner
approximation, eq (25), through two lag states; the gust loads, eqs (29), (30), (34),
with the Kussner approximation of eq (28) (two lag states for ``L^G`` and
``M_alpha^G``) and with Wagner's function (two lag states for ``M_beta^G``, eq 34).

The control input
-----------------
The paper's hinge spring ``K_beta = I_beta omega_beta^2`` becomes the stiffness of the
actuator and hinge in series: it acts on ``beta - beta_c``, so the hinge moment of the
spring is ``-I_beta omega_beta^2 (beta - beta_c)`` and eq (18c) gains the generalised
force ``K_beta beta_c``. As ``beta`` is measured relative to the chord, the spring's
potential energy ``K_beta (beta - beta_c)^2 / 2`` depends on ``beta`` alone and the
actuator exerts no generalised force on ``h`` or ``alpha`` (its reaction on the section
is in the inertia coupling of eq 18). ``beta_c = 0`` is the paper's section.

Outputs
-------
``h, alpha, beta``; the rates ``h_dot, alpha_dot, beta_dot``; ``h_ddot``, the plunge
acceleration of the elastic axis, positive down (an accelerometer there); and the
aerodynamic generalised forces ``lift, M_alpha, M_beta`` (motion plus gust):
``F_aero = M_s q_ddot + D_s q_dot + K_s q - F_act`` with ``F_act = (0, 0, K_beta beta_c)``,
since the actuator's torque and the structural damping are not aerodynamic. The strain energies
``K_i d_i^2 / 2`` of the springs, with the deflections ``d = (h, alpha, beta - beta_c)``,
are quadratic outputs (:meth:`SectionModel.strain_energies`).

Eq (30) as printed, ``M_alpha^G = +(1/2 + e) b L^G``, contradicts eqs (19), (20),
(29), (33) and (34): with ``w_G = -w_0.75c`` the circulatory part of eq (20) gives
``M_alpha^G = -(1/2 + e) b L^G`` (the lift acts at the quarter chord, ``(1/2 + e) b``
ahead of the elastic axis, and a downward force ahead of the axis pitches the nose
down). :class:`~gustfmu_physics.parameters.ModelOptions` offers both signs; the
default is the consistent one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dof import DEGREES_OF_FREEDOM, FLAP, GUST_INPUT, GUST_INPUT_INFO, degrees_of_freedom, input_names
from .indicial import KUSSNER_JONES, WAGNER_JONES, IndicialFunction
from .lti import StateSpace
from .parameters import ModelOptions, SectionParameters
from .theodorsen import theodorsen_coefficients

__all__ = ["INPUT_INFO", "OUTPUT_INFO", "STATE_INFO", "ENERGY_NAMES", "LINEAR_ANGLE_LIMIT", "linear_validity",
           "AerodynamicOperators", "aerodynamic_operators", "SectionModel", "build_model"]

#: Unit and description of every input, in the order of :class:`SectionModel`'s inputs.
INPUT_INFO: dict[str, tuple[str, str]] = {
    GUST_INPUT: GUST_INPUT_INFO,
    **{d.command.name: (d.command.unit, d.command.description) for d in DEGREES_OF_FREEDOM if d.command is not None},
}

#: Unit and description of every output, in the order of :class:`SectionModel`'s outputs,
#: then the strain energies (quadratic outputs, Fig. 8).
OUTPUT_INFO: dict[str, tuple[str, str]] = {
    **{d.name: (d.unit, d.description) for d in DEGREES_OF_FREEDOM},
    **{d.rate: (d.rate_unit, d.rate_description) for d in DEGREES_OF_FREEDOM},
    "h_ddot": ("m/s2", "plunge acceleration of the elastic axis, positive down (an accelerometer there)"),
    **{d.load: (d.load_unit, d.load_description) for d in DEGREES_OF_FREEDOM},
    **{d.energy: ("J/m", d.energy_description) for d in DEGREES_OF_FREEDOM},
}

#: The outputs that are quadratic in the state (:meth:`SectionModel.strain_energies`).
ENERGY_NAMES: tuple[str, ...] = tuple(d.energy for d in DEGREES_OF_FREEDOM)

#: Unit and description of every state of :class:`SectionModel`, and the unit of its derivative.
STATE_INFO: dict[str, tuple[str, str, str]] = {
    **{d.name: (d.unit, d.rate_unit, d.description) for d in DEGREES_OF_FREEDOM},
    **{d.rate: (d.rate_unit, d.acceleration_unit, d.rate_description) for d in DEGREES_OF_FREEDOM},
    **{f"wagner_{i}": ("m/s", "m/s2", f"Wagner lag state {i} of the downwash w_0.75c (eq 25)") for i in (1, 2)},
    **{f"kussner_{i}": ("m/s", "m/s2", f"Kussner lag state {i} of the gust w_G (eq 28)") for i in (1, 2)},
    **{f"hinge_gust_{i}": ("m/s", "m/s2", f"Wagner lag state {i} of the gust for the hinge moment M_beta^G (eq 34)")
       for i in (1, 2)},
}

#: The angles [rad] up to which the linear (thin-airfoil, attached-flow) aerodynamics of the
#: model is taken as valid: 10 deg, about where a typical airfoil's lift curve leaves its
#: linear part. Both the gust's induced angle ``w_G / U`` and the pitch ``alpha`` are held to it.
LINEAR_ANGLE_LIMIT: float = float(np.radians(10.0))


def linear_validity(gust_ratio: float, alpha: float | None) -> dict[str, object]:
    """The largest induced gust angle ``arctan(max |w_G| / U)`` and pitch ``max |alpha|`` [rad] of a
    response against :data:`LINEAR_ANGLE_LIMIT`, and the warning where either exceeds it.

    Parameters
    ----------
    gust_ratio : float
        ``max |w_G| / U`` over the response.
    alpha : float or None
        ``max |alpha|`` [rad]; None where the response has no pitch (a black-box FMU's).

    Examples
    --------
    >>> linear_validity(17.0 / 28.6, 0.01)["warning"][:40]
    'the largest gust angle w_G/U is 30.7 deg'
    >>> linear_validity(0.05, 0.01)["warning"] is None
    True
    """
    gust_angle = float(np.arctan(gust_ratio))
    over = [f"the largest {what} is {np.degrees(value):.3g} deg" for what, value in
            (("gust angle w_G/U", gust_angle), ("pitch alpha", alpha)) if value is not None and value > LINEAR_ANGLE_LIMIT]
    warning = (" and ".join(over) + f", beyond the {np.degrees(LINEAR_ANGLE_LIMIT):g} deg of the linear aerodynamics: "
               "the loads are a linear extrapolation") if over else None
    return {"gust_angle_max": gust_angle, "alpha_max": None if alpha is None else float(alpha), "limit": LINEAR_ANGLE_LIMIT,
            "warning": warning}


@dataclass(frozen=True)
class AerodynamicOperators:
    r"""The aerodynamic loads of eqs (19)-(22), (29), (30), (34) as matrices.

    For ``q = (h, alpha, beta)``:

    .. math::

        F = -M_a \ddot q - D_a \dot q - K_a q + \rho b U s_C\, C(k) w_{0.75c}
            + \rho b U\,(g_K\, \psi{*}w_G + g_W\, \phi{*}w_G),

        w_{0.75c} = c_q \cdot q + c_{\dot q} \cdot \dot q,

    where ``psi*w_G`` and ``phi*w_G`` are the Duhamel integrals of eqs (29) and (34).

    Attributes
    ----------
    M_a, D_a, K_a : ndarray, shape (3, 3)
        Apparent mass, aerodynamic damping and stiffness of the non-circulatory flow.
    s_C : ndarray, shape (3,)
        Circulatory load per ``rho b U C(k) w_0.75c``.
    c_q, c_qdot : ndarray, shape (3,)
        Three-quarter-chord downwash, eq (22).
    g_K : ndarray, shape (3,)
        Gust loads through Kussner's function per ``rho b U psi*w_G`` (eqs 29, 30).
    g_W : ndarray, shape (3,)
        Gust hinge moment through Wagner's function per ``rho b U phi*w_G`` (eq 34);
        zero when it is switched off.
    """

    M_a: np.ndarray
    D_a: np.ndarray
    K_a: np.ndarray
    s_C: np.ndarray
    c_q: np.ndarray
    c_qdot: np.ndarray
    g_K: np.ndarray
    g_W: np.ndarray


def aerodynamic_operators(params: SectionParameters, options: ModelOptions) -> AerodynamicOperators:
    """Assemble :class:`AerodynamicOperators` from eqs (19)-(22), (29), (30) and (34).

    Parameters
    ----------
    params : SectionParameters
    options : ModelOptions
        Only ``hinge_gust_moment`` and ``gust_moment_sign`` are used here; the
        2-DOF limit is taken by :func:`build_model`.
    """
    b, e, a, rho, U = params.b, params.e, params.a, params.rho, params.U
    T = theodorsen_coefficients(a, e)
    pi = np.pi
    rb2 = rho * b * b
    # Eqs (19)-(21): coefficients of the accelerations (apparent mass, symmetric) ...
    M_a = rb2 * np.array(
        [
            [pi, -pi * b * e, -T.T1 * b],
            [-pi * b * e, pi * b * b * (0.125 + e * e), -(T.T7 + (a - e) * T.T1) * b * b],
            [-T.T1 * b, 2.0 * T.T13 * b * b, -T.T3 * b * b / pi],
        ]
    )
    # ... of the rates ...
    D_a = rb2 * U * np.array(
        [
            [0.0, pi, -T.T4],
            [0.0, pi * (0.5 - e) * b, (T.T1 - T.T8 - (a - e) * T.T4 + 0.5 * T.T11) * b],
            [0.0, (-2.0 * T.T9 - T.T1 + T.T4 * (e - 0.5)) * b, -T.T4 * T.T11 * b / (2.0 * pi)],
        ]
    )
    # ... and of the displacements (non-circulatory flow about a deflected flap).
    K_a = rb2 * U * U * np.array(
        [
            [0.0, 0.0, 0.0],
            [0.0, 0.0, T.T4 + T.T10],
            [0.0, 0.0, (T.T5 - T.T4 * T.T10) / pi],
        ]
    )
    # Circulatory loads per rho b U C(k) w_0.75c: -2 pi, +2 pi b (1/2 + e), -b T12.
    s_C = np.array([-2.0 * pi, 2.0 * pi * b * (0.5 + e), -b * T.T12])
    # Eq (22): w_0.75c = U alpha + (1/pi) T10 U beta + hdot + b (1/2 - e) alphadot + (b/2pi) T11 betadot.
    c_q = np.array([0.0, U, T.T10 * U / pi])
    c_qdot = np.array([1.0, b * (0.5 - e), b * T.T11 / (2.0 * pi)])
    # Eq (29): L^G = 2 pi rho b U psi*w_G; eq (30): M_alpha^G = -/+ (1/2 + e) b L^G.
    g_K = np.array([2.0 * pi, options.gust_moment_factor * 2.0 * pi * b * (0.5 + e), 0.0])
    # Eq (34): M_beta^G = rho T12 b^2 U phi*w_G.
    g_W = np.array([0.0, 0.0, b * T.T12 if options.hinge_gust_moment else 0.0])
    return AerodynamicOperators(M_a, D_a, K_a, s_C, c_q, c_qdot, g_K, g_W)


@dataclass(frozen=True, kw_only=True)
class SectionModel(StateSpace):
    r"""Linear state space ``dx/dt = A x + B u``, ``y = C x + D u`` in seconds.

    Inputs ``u = (w_G, beta_c)`` [m/s, rad] (3-DOF; the 2-DOF limit has ``w_G`` only).

    States, in order (3-DOF; the 2-DOF limit drops those of beta, and
    ``hinge_gust_moment=False`` drops the last two):

    ``h, alpha, beta``, ``h_dot, alpha_dot, beta_dot``,
    ``wagner_1, wagner_2`` (lags of ``w_0.75c``, eq 25; in m/s),
    ``kussner_1, kussner_2`` (lags of ``w_G``, eq 28; in m/s),
    ``hinge_gust_1, hinge_gust_2`` (Wagner lags of ``w_G`` for ``M_beta^G``, eq 34; in m/s).

    Each lag state obeys ``dz_i/dt = (U/b) beta_i (f - z_i)`` (see
    :mod:`gustfmu_physics.indicial`).

    Outputs, in order: ``h, alpha, beta`` [m, rad, rad], ``h_dot, alpha_dot, beta_dot``,
    ``h_ddot`` [m/s^2], then the aerodynamic loads ``lift`` (eq 18a's ``L``, positive
    down) [N/m], ``M_alpha`` [N m/m], ``M_beta`` [N m/m] (motion plus gust; module
    notes). In the 2-DOF limit those of beta are absent. The strain energies are
    quadratic: :meth:`strain_energies`.

    Attributes
    ----------
    A, B, C, D : ndarray
    input_names, output_names : tuple of str
    params, options : the configuration
    state_names : tuple of str
    M : ndarray
        Total (structural plus apparent) mass matrix of the degrees of freedom.
    """

    params: SectionParameters
    options: ModelOptions
    state_names: tuple[str, ...]
    M: np.ndarray

    @property
    def n_dof(self) -> int:
        """Number of structural degrees of freedom (2 or 3)."""
        return self.options.dof

    @property
    def energy_names(self) -> tuple[str, ...]:
        """Names of the strain energies, one per degree of freedom."""
        return tuple(d.energy for d in degrees_of_freedom(self.n_dof))

    def spring_deflections(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(k, C_d, D_d)``: the springs' stiffnesses and deflections ``d = C_d x + D_d u``.

        ``k = (m_T omega_h^2, I_alpha omega_alpha^2, I_beta omega_beta^2)`` (eq 18) and
        ``d = (h, alpha, beta - beta_c)``: the hinge spring acts on ``beta - beta_c``.
        """
        n = self.n_dof
        k = np.diag(self.params.structural_stiffness_matrix())[:n].copy()
        C_d = np.eye(n, self.n_states)
        D_d = np.zeros((n, self.n_inputs))
        for i, d in enumerate(degrees_of_freedom(n)):
            if d.command is not None:
                D_d[i, self.input_names.index(d.command.name)] = -1.0
        return k, C_d, D_d

    def strain_energies(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Strain energies ``k_i d_i^2 / 2`` of the springs [J/m] (:meth:`spring_deflections`).

        Parameters
        ----------
        x : ndarray, shape (..., n_states)
        u : ndarray, shape (..., n_inputs)
            The inputs in force (``beta_c`` moves the hinge spring's rest angle).

        Returns
        -------
        ndarray, shape (..., n_dof)
        """
        k, C_d, D_d = self.spring_deflections()
        d = np.asarray(x) @ C_d.T + np.asarray(u) @ D_d.T
        return 0.5 * k * d * d


def _lag_block(fn: IndicialFunction, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Dynamics ``dz/dt = rate * beta_i (f - z_i)`` of one indicial function's lag states."""
    beta = np.asarray(fn.beta)
    return -rate * np.diag(beta), rate * beta


def build_model(
    params: SectionParameters | None = None, options: ModelOptions | None = None
) -> SectionModel:
    """Build the augmented state space of eqs (18)-(34) in physical time.

    Parameters
    ----------
    params : SectionParameters, optional
        Default: the paper's values.
    options : ModelOptions, optional
        Default: 3-DOF, ``M_beta^G`` included, consistent sign of eq (30).

    Returns
    -------
    SectionModel

    Examples
    --------
    >>> model = build_model()
    >>> model.n_states, model.input_names, model.output_names[:4]
    (12, ('w_G', 'beta_c'), ('h', 'alpha', 'beta', 'h_dot'))
    >>> bool(np.all(model.eigenvalues.real < 0))
    True
    """
    params = SectionParameters() if params is None else params
    options = ModelOptions() if options is None else options
    aero = aerodynamic_operators(params, options)
    n = options.dof
    dof = slice(0, n)
    M = (params.structural_mass_matrix() + aero.M_a)[dof, dof]
    K = (params.structural_stiffness_matrix() + aero.K_a)[dof, dof]
    D_s = params.structural_damping_matrix()[dof, dof]
    D_mat = aero.D_a[dof, dof] + D_s
    s_C, g_K, g_W = aero.s_C[dof], aero.g_K[dof], aero.g_W[dof]
    c_q, c_qdot = aero.c_q[dof], aero.c_qdot[dof]
    rbu = params.rho * params.b * params.U
    rate = params.U / params.b  # d/dt = (U/b) d/dtau

    dofs = degrees_of_freedom(n)
    use_hinge_gust = FLAP in dofs and options.hinge_gust_moment  # eq (34) loads the flap
    wagner, kussner = WAGNER_JONES, KUSSNER_JONES
    n_w, n_k = len(wagner.b), len(kussner.b)
    n_g = n_w if use_hinge_gust else 0
    ns = 2 * n + n_w + n_k + n_g
    iq, iv = slice(0, n), slice(n, 2 * n)
    iw = slice(2 * n, 2 * n + n_w)
    ik = slice(iw.stop, iw.stop + n_k)
    ig = slice(ik.stop, ik.stop + n_g)

    # Generalised force F = Fx @ x + Fu * w_G (without the apparent-mass term).
    # Circulatory part: rho b U s_C [phi(0) w_0.75c + sum b_i z_i].
    Fx = np.zeros((n, ns))
    Fu = np.zeros(n)
    Fx[:, iq] = -K + rbu * wagner.initial_value * np.outer(s_C, c_q)
    Fx[:, iv] = -D_mat + rbu * wagner.initial_value * np.outer(s_C, c_qdot)
    Fx[:, iw] = rbu * np.outer(s_C, wagner.b)
    Fx[:, ik] = rbu * np.outer(g_K, kussner.b)
    Fu += rbu * kussner.initial_value * g_K
    if use_hinge_gust:
        Fx[:, ig] = rbu * np.outer(g_W, wagner.b)
        Fu += rbu * wagner.initial_value * g_W

    inputs = input_names(n)  # the 2-DOF limit has no control surface to command
    iu_w = inputs.index(GUST_INPUT)
    A = np.zeros((ns, ns))
    B = np.zeros((ns, len(inputs)))
    # Actuator and hinge spring on beta - beta_c: the generalised force K_beta beta_c (module notes).
    F_act = np.zeros((n, len(inputs)))
    for i, d in enumerate(dofs):
        if d.command is not None:
            F_act[i, inputs.index(d.command.name)] = params.structural_stiffness_matrix()[i, i]
    A[iq, iv] = np.eye(n)
    M_inv = np.linalg.inv(M)
    A[iv, :] = M_inv @ Fx
    B[iv, iu_w] = M_inv @ Fu
    B[iv, :] += M_inv @ F_act
    lag_A, lag_B = _lag_block(wagner, rate)
    A[iw, iw] = lag_A
    A[iw, iq] = np.outer(lag_B, c_q)
    A[iw, iv] = np.outer(lag_B, c_qdot)
    lag_A, lag_B = _lag_block(kussner, rate)
    A[ik, ik] = lag_A
    B[ik, iu_w] = lag_B
    if use_hinge_gust:
        lag_A, lag_B = _lag_block(wagner, rate)
        A[ig, ig] = lag_A
        B[ig, iu_w] = lag_B

    # Outputs: displacements, rates, the plunge acceleration, and the aerodynamic loads
    # F_aero = M_s qddot + D_s qdot + K_s q - F_act (eq 18; the actuator's torque and the
    # structural damping are not aerodynamic).
    M_s = params.structural_mass_matrix()[dof, dof]
    K_s = params.structural_stiffness_matrix()[dof, dof]
    C_loads = M_s @ A[iv, :]
    C_loads[:, iq] += K_s
    C_loads[:, iv] += D_s
    D_loads = M_s @ B[iv, :] - F_act
    C = np.vstack([np.eye(2 * n, ns), A[n : n + 1, :], C_loads])
    D = np.vstack([np.zeros((2 * n, len(inputs))), B[n : n + 1, :], D_loads])

    q_names = tuple(d.name for d in dofs)
    rate_names = tuple(d.rate for d in dofs)
    state_names = (
        q_names
        + rate_names
        + tuple(f"wagner_{i + 1}" for i in range(n_w))
        + tuple(f"kussner_{i + 1}" for i in range(n_k))
        + tuple(f"hinge_gust_{i + 1}" for i in range(n_g))
    )
    output_names = q_names + rate_names + ("h_ddot",) + tuple(d.load for d in dofs)
    return SectionModel(A, B, C, D, inputs, output_names, params=params, options=options, state_names=state_names, M=M)
