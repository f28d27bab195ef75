r"""The frequency-domain form of the paper: ``A(p) x_bar = w_G_bar b`` (eq 39).

``p`` is the Laplace variable of the reduced time ``tau = U t / b``; the physical
Laplace variable is ``s = U p / b``. ``A(p)`` and ``b`` are built from the same
aerodynamic operators as the time-domain model
(:func:`gustfmu_physics.model.aerodynamic_operators`): with ``r = U / b``,

.. math::

    A(p) = (M_s + M_a) r^2 p^2 + (D_s + D_a) r p + K_s + K_a
           - \rho b U\, C\, s_C (c_q + r p\, c_{\dot q})^T,

    b(p) = \rho b U\, (g_K\, p \bar\psi(p) + g_W\, p \bar\phi(p)),

where ``C = p phi_bar`` is Theodorsen's function (R.T. Jones' approximation, eq 25, unless
given) and ``p psi_bar``, ``p phi_bar`` the transforms of the Duhamel integrals of eqs (28)
and (25). The tests hold the Appendix as printed (corrected, entry by entry) against it.

Every ``phi_bar`` of the Appendix appears multiplied by ``p`` once the Duhamel
integrals are transformed (``p phi_bar`` is the Jones approximation of ``C(k)`` at
``p = i k``), so the Appendix's entries read with ``C = p phi_bar``.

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
* Beyond the paper: the plunge mass ``m_T`` in ``a11`` and the structural damping ``D_s``
  (:meth:`~gustfmu_physics.parameters.SectionParameters.structural_damping_matrix`); at
  their defaults the paper's entries.
"""

from __future__ import annotations

import numpy as np

from .indicial import KUSSNER_JONES, WAGNER_JONES
from .model import aerodynamic_operators, build_model
from .parameters import ModelOptions, SectionParameters

__all__ = ["appendix_matrix", "gust_load_vector", "transfer_function", "frequency_response"]


def appendix_matrix(
    p: np.ndarray | complex, params: SectionParameters, C: np.ndarray | complex | None = None
) -> np.ndarray:
    """The matrix ``A(p)`` of eq (39) (Appendix, "Matrix A", corrected; module notes), of every degree of freedom.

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
        The 2-DOF limit is its leading 2x2 block.

    Examples
    --------
    >>> A = appendix_matrix(0.0, SectionParameters(rho=1e-12))   # in near vacuum and at rest: the springs
    >>> bool(np.allclose(A[0], SectionParameters().structural_stiffness_matrix()))
    True
    """
    p = np.atleast_1d(np.asarray(p, dtype=complex))
    C = WAGNER_JONES.duhamel_transfer(p) if C is None else np.broadcast_to(np.asarray(C, complex), p.shape)
    aero = aerodynamic_operators(params, ModelOptions())  # the gust options do not enter A(p)
    rate = params.U / params.b  # d/dt = (U/b) d/dtau
    rbu = params.rho * params.b * params.U
    M = params.structural_mass_matrix() + aero.M_a
    D = params.structural_damping_matrix() + aero.D_a
    K = params.structural_stiffness_matrix() + aero.K_a
    # the circulatory load rho b U s_C C(p) w_0.75c, with w_0.75c = c_q q + c_qdot dq/dt (eq 22)
    circ_q, circ_qdot = rbu * np.outer(aero.s_C, aero.c_q), rbu * rate * np.outer(aero.s_C, aero.c_qdot)
    pp, CC = p[:, None, None], C[:, None, None]
    return rate * rate * M * (pp * pp) + rate * D * pp + K - CC * (circ_q + circ_qdot * pp)


def gust_load_vector(
    p: np.ndarray | complex, params: SectionParameters, options: ModelOptions | None = None
) -> np.ndarray:
    """The gust load vector ``b`` of eq (39): ``(L^G, M_alpha^G, M_beta^G) / w_G_bar`` (module notes).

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
    aero = aerodynamic_operators(params, options)
    rbu = params.rho * params.b * params.U
    return rbu * (np.outer(KUSSNER_JONES.duhamel_transfer(p), aero.g_K) + np.outer(WAGNER_JONES.duhamel_transfer(p), aero.g_W))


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
