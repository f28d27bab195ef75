r"""Control-surface freeplay: the section with a dead band in its hinge spring, integrated exactly.

Within the band ``|d| <= delta`` of the hinge spring's deflection ``d = beta - beta_c``
the spring exerts no moment; outside it, it acts on the excess: the hinge moment is
``-K_beta dz(d)`` with the dead zone ``dz(d) = d - delta sign(d)`` for ``|d| > delta``
and 0 inside (the classic nonlinearity of this model class: Conner, Tang, Dowell and
Virgin, J. Fluids Struct. 11, 1997). ``delta = 0`` is the linear section.

The linear model (:func:`gustfmu_physics.model.build_model`) has the moment
``-K_beta d``. Freeplay adds the generalised force ``f_c = K_beta (d - dz(d))`` on the
beta equation, so each of the three regimes is an affine linear system:

* in the band, ``f_c = K_beta d`` (the spring cancelled): ``A + K_beta b_f c_d``;
* above or below it, ``f_c = +-K_beta delta``: the linear ``A`` with a constant input.

``b_f`` is the state derivative of a unit force on beta (``M^-1 e_beta`` in the rate
rows), ``c_d, d_u`` the deflection's rows (:meth:`SectionModel.spring_deflections`).
The outputs follow: ``h_ddot`` gains the force's acceleration, and the aerodynamic
loads ``M_s q_ddot + D_s q_dot + K_s q - F_act`` are the inertia, the structural
damping and the spring's actual moment, so they gain ``M_s M^-1 e_beta f_c - e_beta f_c``; ``E_beta = K_beta dz(d)^2 / 2``.

:class:`FreeplayStepper` advances this piecewise-linear system over a step with the
inputs held, without fixed-step error: inside each regime the solution is the exact
exponential; the regime's switching function (its distance to the band's edge, a
linear function of the state) is sampled at ``subdivisions`` points of the step (one
cached product where the step has no switch). Where it has one, the held-input solution
of the regime is taken in modal closed form, ``x(s) = x_eq + V e^{Lambda s} V^-1 (x_0 - x_eq)``
(the modes of the balanced matrix, far better conditioned than the raw ones, where the
regime's matrix is diagonalisable and regular; else one exponential per evaluation): the
deflection at all the sub-samples is one product, a sign change is located by Brent's
method on the closed-form deflection ``d(s) = d_eq + sum_i w_i e^{lambda_i s}`` and the state
at the switch is the same closed form; the integration then continues from the switch in
the regime entered, which the deflection's rate decides (the hinge force is continuous at
the edge). A switch and its return both inside one sub-interval (a graze shorter than
``dt / subdivisions``) is not seen.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from .dof import FLAP, FLAP_COMMAND, degrees_of_freedom, dof_index
from .lti import held_input_matrices
from .model import SectionModel

__all__ = ["FREEPLAY_DEFAULTS", "hinge_force_column", "FreeplayStepper"]

_ONE = np.ones(1)

#: Sub-samples of a step that the switching function is checked at; the most switches in one step.
FREEPLAY_DEFAULTS: dict[str, int] = {"subdivisions": 8, "max_switches": 64}


def hinge_force_column(model: SectionModel) -> np.ndarray:
    """``b_f``: the state derivative of a unit generalised force on beta (``M^-1 e_beta`` in the rate rows).

    With the hinge spring's stiffness ``k`` and deflection row ``c_d`` (:meth:`SectionModel.spring_deflections`),
    ``A + (1 - kappa) k b_f c_d`` is the section whose hinge spring is ``kappa k``.
    """
    n = model.n_dof
    if FLAP not in degrees_of_freedom(n) or FLAP_COMMAND.name not in model.input_names:
        raise ValueError(f"freeplay needs the section with the control surface {FLAP.name} and its input "
                         f"{FLAP_COMMAND.name} (`dof` >= {dof_index(FLAP) + 1})")
    b_f = np.zeros(model.n_states)
    b_f[n : 2 * n] = np.linalg.solve(model.M, np.eye(n)[dof_index(FLAP)])
    return b_f


@dataclass(frozen=True)
class _Regime:
    A: np.ndarray
    B: np.ndarray  # columns: the inputs, then the constant 1
    C: np.ndarray
    D: np.ndarray


class FreeplayStepper:
    """Exact stepping of the section with hinge freeplay ``delta`` (module notes).

    Parameters
    ----------
    model : SectionModel
        The linear section, 3-DOF, inputs ``(w_G, beta_c)``.
    delta : float
        Half-width of the band [rad], > 0.

    Examples
    --------
    >>> from gustfmu_physics.model import build_model
    >>> stepper = FreeplayStepper(build_model(), 0.01)
    >>> x, regime = stepper.step(np.zeros(12), np.array([0.0, 0.05]), 0.1, 0)   # command beyond the band
    >>> regime
    -1
    """

    def __init__(self, model: SectionModel, delta: float) -> None:
        b_f = hinge_force_column(model)
        if not (np.isfinite(delta) and delta > 0.0):
            raise ValueError(f"`beta_freeplay` = {delta!r} must be finite and > 0 [rad] (0 is the linear section)")
        self.model, self.delta = model, float(delta)
        k, C_d, D_d = model.spring_deflections()
        hinge, dofs = dof_index(FLAP), degrees_of_freedom(model.n_dof)
        self.k = float(k[hinge])
        self.c, self.du = C_d[hinge], D_d[hinge]
        n, m = model.n_states, model.n_inputs
        unit = b_f[len(dofs) : 2 * len(dofs)]  # accelerations of a unit force on beta
        e_y = np.zeros(model.n_outputs)
        e_y[model.output_names.index("h_ddot")] = unit[0]
        loads = [model.output_names.index(d.load) for d in dofs]
        e_y[loads] = model.params.structural_mass_matrix() @ unit - np.eye(len(dofs))[hinge]
        ks = self.k

        def regime(force_per_state: np.ndarray, force_per_input: np.ndarray, constant: float) -> _Regime:
            A = model.A + np.outer(b_f, force_per_state)
            B = np.column_stack([model.B + np.outer(b_f, force_per_input), constant * b_f])
            C = model.C + np.outer(e_y, force_per_state)
            D = np.column_stack([model.D + np.outer(e_y, force_per_input), constant * e_y])
            return _Regime(A, B, C, D)

        zero_x, zero_u = np.zeros(n), np.zeros(m)
        self.regimes = {0: regime(ks * self.c, ks * self.du, 0.0),
                        1: regime(zero_x, zero_u, ks * self.delta),
                        -1: regime(zero_x, zero_u, -ks * self.delta)}
        self._cache: OrderedDict[tuple[int, float], np.ndarray] = OrderedDict()
        self._modes: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None] = {}

    # ----------------------------------------------------------------- pieces
    def deflection(self, x: np.ndarray, u: np.ndarray) -> float:
        """``d = beta - beta_c``."""
        return float(self.c @ x + self.du @ u)

    def _switching(self, r: int, x: np.ndarray, u: np.ndarray) -> float:
        """Positive inside regime ``r``, zero on its edge."""
        d = self.deflection(x, u)
        return self.delta - abs(d) if r == 0 else r * d - self.delta

    def regime(self, x: np.ndarray, u: np.ndarray, previous: int = 0) -> int:
        """The regime of ``(x, u)``; on an edge, the one the motion enters (``previous`` if it rests there)."""
        d = self.deflection(x, u)
        if abs(d) < self.delta:
            return 0
        if abs(d) > self.delta:
            return 1 if d > 0 else -1
        return self._entered(previous, x, u, np.append(u, 1.0))

    def outputs(self, x: np.ndarray, u: np.ndarray, r: int) -> np.ndarray:
        """The linear outputs in regime ``r``."""
        reg = self.regimes[r]
        return reg.C @ x + reg.D @ np.append(u, 1.0)

    def hinge_energy(self, x: np.ndarray, u: np.ndarray) -> float:
        """``E_beta = K_beta dz(d)^2 / 2`` [J/m]."""
        d = self.deflection(x, u)
        excess = max(abs(d) - self.delta, 0.0)
        return 0.5 * self.k * excess * excess

    def _step_data(self, r: int, h: float) -> np.ndarray:
        """``[Phi, Gamma]`` of a step ``h`` in regime ``r`` stacked on the rows giving the deflection at the
        step's sub-points ``j h / subdivisions``, both from ``[x; u; 1]`` (cached for a few ``(r, h)``)."""
        key = (r, h)
        if key not in self._cache:
            reg = self.regimes[r]
            count = FREEPLAY_DEFAULTS["subdivisions"]
            Phi_s, Gamma_s = held_input_matrices(reg.A, reg.B, h / count)
            rows_x, rows_v = [], []
            P, G = np.eye(reg.A.shape[0]), np.zeros_like(Gamma_s)
            for _ in range(count):
                P, G = Phi_s @ P, Phi_s @ G + Gamma_s
                rows_x.append(self.c @ P)
                rows_v.append(self.c @ G + np.append(self.du, 0.0))
            Phi, Gamma = held_input_matrices(reg.A, reg.B, h)
            self._cache[key] = np.block([[Phi, Gamma], [np.array(rows_x), np.array(rows_v)]])
            while len(self._cache) > 12:
                self._cache.popitem(last=False)
        return self._cache[key]

    def _entered(self, r: int, x: np.ndarray, u: np.ndarray, v: np.ndarray) -> int:
        """The regime entered at an edge from ``r``: the hinge force is continuous there, so the
        deflection's rate is the same in both regimes and says which way the motion goes."""
        d = self.deflection(x, u)
        side = 1 if d > 0 else -1
        rate = float(self.c @ (self.regimes[r].A @ x + self.regimes[r].B @ v))
        if r == 0:
            return side if side * rate > 0 else 0
        return 0 if side * rate < 0 else r

    def _inside(self, r: int, d: np.ndarray) -> np.ndarray:
        """The switching function of regime ``r`` at deflections ``d`` (>= 0 inside)."""
        return self.delta - np.abs(d) if r == 0 else r * d - self.delta

    # ------------------------------------------------------------------- step
    def step(self, x: np.ndarray, u: np.ndarray, h: float, r: int) -> tuple[np.ndarray, int]:
        """Advance ``x`` over ``h`` with ``u`` held, from regime ``r``; returns the new state and regime.

        Raises
        ------
        RuntimeError
            If the motion switches more than :data:`FREEPLAY_DEFAULTS` ``max_switches`` times in one step.
        """
        x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
        v = np.concatenate((u, _ONE))
        r = self.regime(x, u, r)
        n = x.size
        ahead = self._step_data(r, h) @ np.concatenate((x, v))  # the state after h, the sub-points' deflections
        if self._inside(r, ahead[n:]).min() >= 0.0:  # no switch in this step: one product
            return ahead[:n], r
        return self._switching_step(x, u, v, h, r)

    def _modal(self, r: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """``(lambda, V, c V, V^-1, A^-1 B)`` of regime ``r`` (None where ``A`` is too close to singular or
        defective): the held-input solution in closed form, for root finding and the state at a switch."""
        if r not in self._modes:
            reg = self.regimes[r]
            balanced, scale = linalg.matrix_balance(reg.A, permute=False, separate=True)
            scale = scale[0]
            lam, W = np.linalg.eig(balanced)  # the modes of the balanced matrix are far better conditioned
            V = scale[:, None] * W
            ok = np.linalg.cond(V) < 1e10 and np.linalg.cond(reg.A) < 1e12
            self._modes[r] = (lam, V, self.c @ V, np.linalg.inv(W) / scale, np.linalg.solve(reg.A, reg.B)) if ok else None
        return self._modes[r]

    def _segment(self, r: int, x0: np.ndarray, v: np.ndarray, s: float) -> np.ndarray:
        """The exact state after ``s`` in regime ``r`` from ``x0`` with ``[u; 1] = v`` held (one exponential)."""
        if s <= 0.0:
            return x0
        reg = self.regimes[r]
        n = x0.size
        aug = np.zeros((n + 1, n + 1))
        aug[:n, :n], aug[:n, n] = reg.A, reg.B @ v
        E = linalg.expm(aug * s)
        return E[:n, :n] @ x0 + E[:n, n]

    def _solution(self, r: int, x0: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[
            Callable[[np.ndarray | float], np.ndarray], Callable[[float], np.ndarray]]:
        """The deflection at times ``s`` (an array, or one time) and the state at one time along the exact
        held-input solution of regime ``r`` from ``x0``: in modal closed form where the regime allows
        (``x(s) = x_eq + V e^{Lambda s} V^-1 (x0 - x_eq)``, a few products), else by exponentials."""
        modal = self._modal(r)
        if modal is None:
            def state(s: float) -> np.ndarray:
                return self._segment(r, x0, v, s)

            def deflection(s: np.ndarray | float) -> np.ndarray:
                return np.array([self.deflection(state(t), u) for t in np.ravel(s)]).reshape(np.shape(s))

            return deflection, state
        lam, V, cV, V_inv, AinvB = modal
        x_eq = -AinvB @ v
        z = V_inv @ (x0 - x_eq)
        weights, base = cV * z, float(self.c @ x_eq + self.du @ u)

        def deflection(s: np.ndarray | float) -> np.ndarray:
            return base + (np.exp(np.multiply.outer(s, lam)) @ weights).real

        def state(s: float) -> np.ndarray:
            return x0 if s <= 0.0 else x_eq + np.real(V @ (np.exp(lam * s) * z))

        return deflection, state

    def _switching_step(self, x: np.ndarray, u: np.ndarray, v: np.ndarray, h: float, r: int) -> tuple[np.ndarray, int]:
        """A step with switches: the sub-samples of each regime's stretch in one evaluation, each switch
        located by Brent's method on the exact solution (:meth:`_solution`)."""
        from scipy import optimize  # see gustfmu_physics.flutter: the FMU loads it only with freeplay

        remaining, switches, stalled = float(h), 0, False
        count = FREEPLAY_DEFAULTS["subdivisions"]
        fractions = np.arange(1, count + 1) / count
        while True:
            deflection, state = self._solution(r, x, u, v)
            times = remaining * fractions
            outside = np.flatnonzero(self._inside(r, deflection(times)) < 0.0)
            if outside.size == 0:
                return state(remaining), r
            first = int(outside[0])
            lo = times[first - 1] if first else 0.0

            def along(s: float, r: int = r, deflection: Callable[[float], np.ndarray] = deflection) -> float:
                return float(self._inside(r, deflection(s)))

            if along(lo) > 0.0:
                s = optimize.brentq(along, lo, times[first], xtol=1e-15 * max(h, 1.0), rtol=4 * np.finfo(float).eps)
            elif lo == 0.0 and stalled:
                # a graze: the motion touches the edge and leaves each regime at once; continue in the
                # regime the deflection's rate points into, over the first sub-interval
                s = times[0]
            else:
                s = lo
            x = state(s)
            remaining -= s
            stalled = s == 0.0
            r = self._entered(r, x, u, v)
            switches += 1
            if switches > FREEPLAY_DEFAULTS["max_switches"]:
                raise RuntimeError(f"more than {FREEPLAY_DEFAULTS['max_switches']} freeplay switches in one "
                                   f"step of {h:g} s: reduce the step")
            if remaining <= 0.0:
                return x, r
