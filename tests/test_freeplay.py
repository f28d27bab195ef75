"""Control-surface freeplay (gustfmu_physics.freeplay) and the pythonfmu FMU's beta_freeplay."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gustfmu.fmu_run import FmuSession
from gustfmu_physics.freeplay import FreeplayStepper
from gustfmu_physics.lti import HeldInputStepper
from gustfmu_physics.model import build_model

DT, COUNT = 1e-3, 1500
OUTPUTS = ("h", "alpha", "beta", "lift", "M_alpha", "M_beta", "E_beta")


def _gust() -> np.ndarray:
    t = np.arange(COUNT) * DT
    return np.where(t < 0.5, 2.5 * (1 - np.cos(2 * np.pi * t / 0.5)), 0.0)


def _physics(delta: float, w: np.ndarray, beta_c: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    fp = FreeplayStepper(build_model(), delta)
    x, r, ys, energies = np.zeros(12), 0, [], []
    for value in w:
        u = np.array([value, beta_c])
        x, r = fp.step(x, u, DT, r)
        ys.append(fp.outputs(x, u, r))
        energies.append(fp.hinge_energy(x, u))
    return np.array(ys), np.array(energies)


def test_exact_against_an_adaptive_integrator():
    """The switches located inside each step: the same as DOP853 at rtol 1e-11 with the regime by state."""
    delta, w = 1e-2, _gust()
    fp = FreeplayStepper(build_model(), delta)

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        u = np.array([w[min(int(t / DT), COUNT - 1)], 0.0])
        d = fp.deflection(x, u)
        reg = fp.regimes[0 if abs(d) <= delta else (1 if d > 0 else -1)]
        return reg.A @ x + reg.B @ np.append(u, 1.0)

    x, reference = np.zeros(12), []
    for k in range(600):
        x = solve_ivp(rhs, (k * DT, (k + 1) * DT), x, rtol=1e-11, atol=1e-14, method="DOP853").y[:, -1]
        reference.append(x[2])
    got, _ = _physics(delta, w[:600])
    beta = got[:, build_model().output_names.index("beta")]
    np.testing.assert_allclose(beta, reference, rtol=0, atol=1e-7 * np.max(np.abs(reference)))


def test_freeplay_tends_to_the_linear_section():
    w = _gust()
    _, linear = HeldInputStepper(build_model().select(inputs="w_G")).simulate(w, DT)
    deviations = []
    for delta in (1e-2, 1e-3, 1e-4, 1e-5):
        y, _ = _physics(delta, w)
        deviations.append(np.max(np.abs(y - linear[1:]), axis=0) / np.max(np.abs(linear), axis=0))
    worst = [float(np.max(d)) for d in deviations]
    # about in proportion to the band, for every output (M_beta, the hinge moment, converges last)
    assert worst[0] > worst[1] > worst[2] > worst[3] and worst[3] < 0.06 and worst[2] / worst[3] > 5


def test_the_band_has_no_hinge_moment():
    """A command inside the band moves nothing; beyond it, the spring acts on the excess only."""
    fp = FreeplayStepper(build_model(), 0.01)
    x, r = fp.step(np.zeros(12), np.array([0.0, 0.005]), 1.0, 0)
    assert r == 0 and np.max(np.abs(x)) < 1e-15 and fp.hinge_energy(x, np.array([0.0, 0.005])) == 0.0
    u = np.array([0.0, 0.03])
    for _ in range(400):  # settle (near vacuum would be static; here the flow damps it)
        x, r = fp.step(x, u, 0.05, r)
    k = float(build_model().spring_deflections()[0][2])
    assert fp.hinge_energy(x, u) == pytest.approx(0.5 * k * (abs(fp.deflection(x, u)) - 0.01) ** 2, rel=1e-12)


def test_fmu_freeplay_zero_is_the_linear_fmu_bit_for_bit(built_fmu):
    w = _gust()
    with FmuSession(built_fmu, outputs=OUTPUTS) as s:
        plain = s.simulate({"w_G": w}, DT).outputs
        zero = s.simulate({"w_G": w}, DT, {"beta_freeplay": 0.0}).outputs
    for name in OUTPUTS:
        np.testing.assert_array_equal(plain[name], zero[name])


def test_fmu_freeplay_equals_the_physics(built_fmu):
    w, delta = _gust(), 2e-3
    with FmuSession(built_fmu, outputs=OUTPUTS) as s:
        got = s.simulate({"w_G": w, "beta_c": np.full(COUNT, 0.004)}, DT, {"beta_freeplay": delta}).outputs
    y, energy = _physics(delta, w, 0.004)
    names = build_model().output_names
    for name in OUTPUTS[:-1]:
        exact = y[:, names.index(name)]
        np.testing.assert_allclose(got[name][1:], exact, rtol=0, atol=1e-12 * np.max(np.abs(exact)))
    np.testing.assert_allclose(got["E_beta"][1:], energy, rtol=0, atol=1e-12 * np.max(energy))
    assert np.max(energy) > 0 and np.min(energy) == 0.0  # both in and out of the band


def test_fmu_refuses_a_negative_freeplay(built_fmu):
    with FmuSession(built_fmu) as s:
        with pytest.raises(Exception, match="beta_freeplay"):
            s.simulate({"w_G": np.zeros(3)}, DT, {"beta_freeplay": -1e-3})
