r"""The frequency-domain form of the paper: ``A(p) x_bar = w_G_bar b`` (eq 39).

``p`` is the Laplace variable of the reduced time ``tau = U t / b``; the physical
Laplace variable is ``s = U p / b``. The entries are those of the Appendix, written
here one by one from eqs (18)-(22), (25), (28)-(34), independently of the state
space of :mod:`gustfmu_physics.model` (the tests compare the two).

Every ``phi_bar`` of the Appendix appears multiplied by ``p`` once the Duhamel
integrals are transformed (``p phi_bar`` is the Jones approximation of ``C(k)`` at
``p = i k``), so the entries below are written with ``C = p phi_bar``.

Deviations of the printed Appendix
----------------------------------
* ``a13``: printed ``rho b U^2 (2 T10 phi_bar - T4)``; the bracket needs a factor ``p``:
  ``rho b U^2 (2 T10 phi_bar - T4) p``. The terms come from the ``beta`` and
  ``betadot`` parts of eq (19) (``(1/pi) T10 U beta`` in ``w_0.75c`` times
  ``2 pi rho b U p phi_bar``, and ``-(1/pi) U T4 betadot`` times ``pi rho b^2``, whose
  transform is ``U^2/b p``). Without the ``p`` the steady lift of a deflected flap
  would be infinite (``phi_bar ~ 1/p``) and ``-T4`` would be a stiffness instead of a
  damping.
* ``a33``: printed ``(1/pi) rho b^2 U^2 (T10 T12 phi_bar - T4 T11 / 2)`` lacks the same
  factor ``p`` (it is the ``beta`` part of ``T12 C(k) w_0.75c`` and the ``betadot``
  term of eq 21), and the last term prints ``T10 T12 phi_bar / 2`` where eq (21) with
  eq (22) gives ``T11 T12 phi_bar / 2`` (the ``betadot`` part of ``w_0.75c`` carries
  ``T11``).
* Eq (30)'s sign, in ``b_2``: see :mod:`gustfmu_physics.model`.
"""

from __future__ import annotations

import numpy as np

from .indicial import KUSSNER_JONES, WAGNER_JONES
from .model import build_model
from .parameters import ModelOptions, SectionParameters
from .theodorsen import theodorsen_coefficients

__all__ = ["appendix_matrix", "gust_load_vector", "transfer_function", "frequency_response"]


def appendix_matrix(
    p: np.ndarray | complex, params: SectionParameters, C: np.ndarray | complex | None = None
) -> np.ndarray:
    """The 3x3 matrix ``A(p)`` of eq (39) (Appendix, "Matrix A"), corrected.

    Beyond the paper: the plunge mass ``m_T`` in ``a11`` and the structural damping
    ``D_s`` (:meth:`~gustfmu_physics.parameters.SectionParameters.structural_damping_matrix`,
    ``(U/b) D_s p`` on the diagonal); at their defaults the paper's entries.

    Parameters
    ----------
    p : array_like of complex, shape (n,)
        Laplace variable of reduced time ``tau = U t / b``.
    params : SectionParameters
    C : array_like of complex, optional
        ``p phi_bar(p)``: Theodorsen's function. Default: R.T. Jones' approximation,
        eq (25). Pass ``theodorsen_function(k)`` with ``p = i k`` for the exact one.

    Returns
    -------
    ndarray of complex, shape (n, 3, 3)
    """
    p = np.atleast_1d(np.asarray(p, dtype=complex))
    C = WAGNER_JONES.duhamel_transfer(p) if C is None else np.broadcast_to(np.asarray(C, complex), p.shape)
    b, e, a, rho, U = params.b, params.e, params.a, params.rho, params.U
    T = theodorsen_coefficients(a, e)
    pi = np.pi
    q = U * U / (b * b)  # the structural inertia terms: d^2/dt^2 = (U/b)^2 d^2/dtau^2
    p2 = p * p
    c = params.static_coupling
    rbu2 = rho * b * U * U
    rb2u2 = rho * b * b * U * U
    out = np.empty(p.shape + (3, 3), dtype=complex)
    m_T = params.m_T
    D_s = np.diag(params.structural_damping_matrix()) * U / b  # d/dt = (U/b) d/dtau
    out[..., 0, 0] = (m_T * q * p2 + D_s[0] * p + m_T * params.omega_h**2
                      + pi * rho * U * U * (p2 + 2.0 * C * p))
    out[..., 0, 1] = (
        params.S_alpha * q * p2 + pi * rbu2 * (p + 2.0 * C) + pi * rbu2 * ((1.0 - 2.0 * e) * C * p - e * p2)
    )
    # a13: the printed bracket (2 T10 phi_bar - T4) lacks the factor p (module notes).
    out[..., 0, 2] = params.S_beta * q * p2 + rbu2 * (2.0 * T.T10 * C - T.T4 * p) + rbu2 * (T.T11 * C * p - T.T1 * p2)
    out[..., 1, 0] = params.S_alpha * q * p2 - pi * rbu2 * ((1.0 + 2.0 * e) * C * p + e * p2)
    out[..., 1, 1] = (
        params.I_alpha * q * p2
        + D_s[1] * p
        + params.I_alpha * params.omega_alpha**2
        + pi * rb2u2 * ((0.5 - e) * p - (1.0 + 2.0 * e) * C)
        + pi * rb2u2 * ((0.125 + e * e) * p2 - (0.5 - 2.0 * e * e) * C * p)
    )
    out[..., 1, 2] = (
        c * q * p2
        + rb2u2 * (T.T4 + T.T10)
        + rb2u2 * (-(1.0 + 2.0 * e) * T.T10 * C + (T.T1 - T.T8 - (a - e) * T.T4 + 0.5 * T.T11) * p)
        + rb2u2 * (-(0.5 + e) * T.T11 * C * p - (T.T7 + (a - e) * T.T1) * p2)
    )
    out[..., 2, 0] = params.S_beta * q * p2 + rbu2 * (T.T12 * C * p - T.T1 * p2)
    out[..., 2, 1] = (
        c * q * p2
        + rb2u2 * (T.T12 * C - (2.0 * T.T9 + T.T1 + (0.5 - e) * T.T4) * p)
        + rb2u2 * ((0.5 - e) * T.T12 * C * p + 2.0 * T.T13 * p2)
    )
    # a33: the printed second bracket lacks the factor p, and its last term has T10
    # where eq (21) with eq (22) gives T11 (module notes).
    out[..., 2, 2] = (
        params.I_beta * q * p2
        + D_s[2] * p
        + params.I_beta * params.omega_beta**2
        + rb2u2 / pi * (T.T5 - T.T4 * T.T10)
        + rb2u2 / pi * (T.T10 * T.T12 * C - 0.5 * T.T4 * T.T11 * p)
        + rb2u2 / pi * (0.5 * T.T11 * T.T12 * C * p - T.T3 * p2)
    )
    return out


def gust_load_vector(
    p: np.ndarray | complex, params: SectionParameters, options: ModelOptions | None = None
) -> np.ndarray:
    """The gust load vector ``b`` of eq (39): ``(L^G, M_alpha^G, M_beta^G) / w_G_bar``.

    From eqs (29), (30) and (34) with the Kussner approximation (28) and Wagner's (25):
    ``b_1 = 2 pi rho b U p psi_bar``, ``b_2 = -/+ (1/2 + e) b b_1`` (consistent/printed
    sign of eq 30), ``b_3 = rho T12 b^2 U p phi_bar`` (zero without ``M_beta^G``).

    Parameters
    ----------
    p : array_like of complex, shape (n,)
    params : SectionParameters
    options : ModelOptions, optional

    Returns
    -------
    ndarray of complex, shape (n, 3)
    """
    options = ModelOptions() if options is None else options
    p = np.atleast_1d(np.asarray(p, dtype=complex))
    b, e, rho, U = params.b, params.e, params.rho, params.U
    T = theodorsen_coefficients(params.a, e)
    out = np.zeros(p.shape + (3,), dtype=complex)
    out[..., 0] = 2.0 * np.pi * rho * b * U * KUSSNER_JONES.duhamel_transfer(p)
    out[..., 1] = options.gust_moment_factor * (0.5 + e) * b * out[..., 0]
    if options.hinge_gust_moment:
        out[..., 2] = rho * T.T12 * b * b * U * WAGNER_JONES.duhamel_transfer(p)
    return out


def transfer_function(
    p: np.ndarray | complex, params: SectionParameters, options: ModelOptions | None = None
) -> np.ndarray:
    """``H(p) = A(p)^-1 b`` of eq (41): ``(h, alpha, beta) / w_G`` [s, s/m, s/m].

    Parameters
    ----------
    p : array_like of complex, shape (n,)
        Laplace variable of ``tau = U t / b`` (``p = i omega b / U`` on the frequency axis).
    params : SectionParameters
    options : ModelOptions, optional
        In the 2-DOF limit the result has two columns (h, alpha).

    Returns
    -------
    ndarray of complex, shape (n, dof)

    Examples
    --------
    >>> params = SectionParameters()
    >>> H = transfer_function(1j * 29.09 * params.b / params.U, params)   # at omega_h
    >>> H.shape
    (1, 3)
    """
    options = ModelOptions() if options is None else options
    n = options.dof
    A = appendix_matrix(p, params)[..., :n, :n]
    rhs = gust_load_vector(p, params, options)[..., :n]
    return np.linalg.solve(A, rhs[..., None])[..., 0]


def frequency_response(
    omega: np.ndarray | float, params: SectionParameters, input: str = "w_G", options: ModelOptions | None = None
) -> dict[str, np.ndarray]:
    """The response of every output to one input at the circular frequencies ``omega``.

    ``C (i omega I - A)^-1 b + d`` of the state space of :func:`~gustfmu_physics.model.build_model`
    (for ``w_G`` its ``h, alpha, beta`` are eq (41)'s ``H``, which the tests check
    against :func:`transfer_function`).

    Parameters
    ----------
    omega : array_like of float, shape (k,)
        [rad/s].
    params : SectionParameters
    input : {"w_G", "beta_c"}
        The gust velocity [m/s] or the commanded control-surface angle [rad].
    options : ModelOptions, optional

    Returns
    -------
    dict of str to ndarray of complex, shape (k,)
        By output name, per unit of the input.

    Examples
    --------
    >>> H = frequency_response(np.array([1e-6]), SectionParameters(rho=1e-12), "beta_c")
    >>> round(float(abs(H["beta"][0])), 9)   # in near vacuum the flap follows a slow command
    1.0
    """
    model = build_model(params, options)
    values = model.transfer(1j * np.atleast_1d(np.asarray(omega, dtype=float)), input)
    return dict(zip(model.output_names, values.T))
