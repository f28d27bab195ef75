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
* ``w_G``: gust velocity, positive DOWN. Eqs (29), (33) and (34) make a positive
  ``w_G`` act like a negative ``w_0.75c`` (``w_G = -w_0.75c``, eq 33): it pushes the
  section in +h. The Nomenclature calls ``w_G`` an "upwash", which contradicts those
  equations; as the system is linear, the other choice flips the sign of every
  response and changes no maximum and no energy.

Equations
---------
Equations of motion (18) with the structural mass and stiffness ``M_s``, ``K_s`` of
:class:`~gustfmu_physics.parameters.SectionParameters`, and the aerodynamic loads of
eqs (19)-(21) written as

.. math::

    F = -M_a \ddot q - D_a \dot q - K_a q + \rho b U\, s_C\, (C w_{0.75c}) + F^G,

with ``q = (h, alpha, beta)``. ``C w_0.75c`` is realised with R.T. Jones' Wagner
approximation, eq (25), through two lag states; the gust loads, eqs (29), (30), (34),
with the Kussner approximation of eq (28) (two lag states for ``L^G`` and
``M_alpha^G``) and with Wagner's function (two lag states for ``M_beta^G``, eq 34).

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

from .indicial import KUSSNER_JONES, WAGNER_JONES, IndicialFunction
from .lti import StateSpace
from .parameters import ModelOptions, SectionParameters
from .theodorsen import theodorsen_coefficients

__all__ = ["INPUT_INFO", "OUTPUT_INFO", "AerodynamicOperators", "aerodynamic_operators", "SectionModel", "build_model"]

#: Unit and description of the input.
INPUT_INFO: dict[str, tuple[str, str]] = {
    "w_G": ("m/s", "vertical gust velocity, positive down (eqs 29, 33)"),
}

#: Unit and description of every output, in the order of :class:`SectionModel`'s outputs,
#: then the strain energies (Fig. 8).
OUTPUT_INFO: dict[str, tuple[str, str]] = {
    "h": ("m", "plunge of the elastic axis, positive down"),
    "alpha": ("rad", "pitch about the elastic axis, positive nose up"),
    "beta": ("rad", "control-surface deflection about the hinge, positive trailing edge down"),
    "lift": ("N/m", "aerodynamic force L^M + L^G of eq (18a) (motion plus gust), positive down"),
    "M_alpha": ("N.m/m", "aerodynamic moment about the elastic axis, positive nose up"),
    "M_beta": ("N.m/m", "aerodynamic hinge moment, positive trailing edge down"),
    "E_h": ("J/m", "plunge strain energy m omega_h^2 h^2 / 2"),
    "E_alpha": ("J/m", "pitch strain energy I_alpha omega_alpha^2 alpha^2 / 2"),
    "E_beta": ("J/m", "control-surface strain energy I_beta omega_beta^2 beta^2 / 2"),
}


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


@dataclass(frozen=True)
class SectionModel(StateSpace):
    r"""Linear state space ``dx/dt = A x + B w_G``, ``y = C x + D w_G`` in seconds.

    States, in order (3-DOF; the 2-DOF limit drops those of beta, and
    ``hinge_gust_moment=False`` drops the last two):

    ``h, alpha, beta``, ``hdot, alphadot, betadot``,
    ``wagner_1, wagner_2`` (lags of ``w_0.75c``, eq 25; in m/s),
    ``kussner_1, kussner_2`` (lags of ``w_G``, eq 28; in m/s),
    ``hinge_gust_1, hinge_gust_2`` (Wagner lags of ``w_G`` for ``M_beta^G``, eq 34; in m/s).

    Each lag state obeys ``dz_i/dt = (U/b) beta_i (f - z_i)`` (see
    :mod:`gustfmu_physics.indicial`).

    Outputs, in order: ``h, alpha, beta`` [m, rad, rad], then the aerodynamic loads
    ``lift`` (eq 18a's ``L``, positive down) [N/m], ``M_alpha`` [N m/m], ``M_beta``
    [N m/m] (motion plus gust). In the
    2-DOF limit beta and ``M_beta`` are absent. The strain energies are quadratic:
    :meth:`strain_energies`.

    Attributes
    ----------
    A, B, C, D : ndarray
    params, options : the configuration
    state_names, output_names : tuple of str
    M : ndarray
        Total (structural plus apparent) mass matrix of the degrees of freedom.
    """

    params: SectionParameters
    options: ModelOptions
    state_names: tuple[str, ...]
    output_names: tuple[str, ...]
    M: np.ndarray

    @property
    def n_dof(self) -> int:
        """Number of structural degrees of freedom (2 or 3)."""
        return self.options.dof

    def strain_energies(self, y: np.ndarray) -> np.ndarray:
        """Strain energies ``m w_h^2 h^2/2, I_a w_a^2 alpha^2/2, I_b w_b^2 beta^2/2`` [J/m].

        Parameters
        ----------
        y : ndarray, shape (..., n_outputs) or (..., n_dof)
            Outputs (their first ``n_dof`` columns are the displacements).
        """
        k = np.diag(self.params.structural_stiffness_matrix())[: self.n_dof]
        q = np.asarray(y)[..., : self.n_dof]
        return 0.5 * k * q * q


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
    >>> model.n_states, model.output_names[:3]
    (12, ('h', 'alpha', 'beta'))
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
    D_mat = aero.D_a[dof, dof]
    s_C, g_K, g_W = aero.s_C[dof], aero.g_K[dof], aero.g_W[dof]
    c_q, c_qdot = aero.c_q[dof], aero.c_qdot[dof]
    rbu = params.rho * params.b * params.U
    rate = params.U / params.b  # d/dt = (U/b) d/dtau

    use_hinge_gust = n == 3 and options.hinge_gust_moment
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

    A = np.zeros((ns, ns))
    B = np.zeros((ns, 1))
    A[iq, iv] = np.eye(n)
    M_inv = np.linalg.inv(M)
    A[iv, :] = M_inv @ Fx
    B[iv, 0] = M_inv @ Fu
    lag_A, lag_B = _lag_block(wagner, rate)
    A[iw, iw] = lag_A
    A[iw, iq] = np.outer(lag_B, c_q)
    A[iw, iv] = np.outer(lag_B, c_qdot)
    lag_A, lag_B = _lag_block(kussner, rate)
    A[ik, ik] = lag_A
    B[ik, 0] = lag_B
    if use_hinge_gust:
        lag_A, lag_B = _lag_block(wagner, rate)
        A[ig, ig] = lag_A
        B[ig, 0] = lag_B

    # Outputs: displacements, and the aerodynamic loads F_aero = M_s qddot + K_s q (eq 18).
    M_s = params.structural_mass_matrix()[dof, dof]
    K_s = params.structural_stiffness_matrix()[dof, dof]
    C_loads = M_s @ A[iv, :]
    C_loads[:, iq] += K_s
    C = np.vstack([np.eye(n, ns), C_loads])
    D = np.concatenate([np.zeros(n), M_s @ B[iv, 0]])[:, None]

    q_names = ("h", "alpha", "beta")[:n]
    state_names = (
        q_names
        + tuple(f"{name}dot" for name in q_names)
        + tuple(f"wagner_{i + 1}" for i in range(n_w))
        + tuple(f"kussner_{i + 1}" for i in range(n_k))
        + tuple(f"hinge_gust_{i + 1}" for i in range(n_g))
    )
    output_names = q_names + ("lift", "M_alpha", "M_beta")[:n]
    return SectionModel(A, B, C, D, params, options, state_names, output_names, M)
