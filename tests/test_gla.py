"""Gust-load alleviation physics: closed loops by name, the Jacobi sampled-data loop and LQG design
(gustfmu_physics.gla, .lti); matched filter theory in discrete time is in test_discrete_mft.py."""

from __future__ import annotations

import numpy as np
import pytest

from gustfmu_physics.discrete_mft import sampled_sigma
from gustfmu_physics.flutter import find_flutter
from gustfmu_physics.gla import closed_loop, design_lqg, jacobi_loop
from gustfmu_physics.lti import (
    StateSpace,
    held_discretisation,
    step_average_discretisation,
)
from gustfmu_physics.model import build_model
from gustfmu_physics.turbulence import turbulence_covariance, turbulence_response


def static_gain(sensors: tuple[str, ...], gains: list[float]) -> StateSpace:
    return StateSpace(np.zeros((0, 0)), np.zeros((0, len(sensors))), np.zeros((1, 0)), np.array([gains]),
                      sensors, ("beta_c",))


@pytest.fixture(scope="module")
def design():
    return design_lqg()


def test_closed_loop_is_the_feedback_formula():
    """H_cl(s) = H_w + H_b K (1 - H_yb K)^-1 H_yw, with a gain on a sensor with direct feedthrough."""
    section = build_model()
    gain = static_gain(("h_ddot", "alpha_dot"), [-0.002, 0.03])
    loop = closed_loop(section, gain)
    i_y = [section.output_names.index(n) for n in gain.input_names]
    for s in (0.5j, 7.0 + 20.0j, 130.0j):
        Hw, Hb = section.transfer(s, "w_G")[0], section.transfer(s, "beta_c")[0]
        K = gain.D[0]
        beta_c = K @ Hw[i_y] / (1.0 - K @ Hb[i_y])
        expected = np.append(Hw + Hb * beta_c, beta_c)
        np.testing.assert_allclose(loop.transfer(s)[0], expected, rtol=1e-10)


def test_jacobi_loop_without_feedback_is_the_held_section():
    section = build_model()
    loop = jacobi_loop([section, static_gain(("alpha_dot",), [0.0])], 2e-3)
    held = held_discretisation(section.select(inputs="w_G"), 2e-3)
    w = np.sin(np.arange(400) * 0.05)
    np.testing.assert_allclose(loop.simulate(w)[:, :-1], held.simulate(w), rtol=1e-13, atol=1e-16)


def test_jacobi_loop_delays_the_command_one_step():
    """A unit gain from h to beta_c: beta_c read at the end of step k is h read at the end of step k - 1."""
    section = build_model()
    loop = jacobi_loop([section, static_gain(("h",), [1.0])], 1e-3)
    o = loop.simulate(np.ones(50))
    names = loop.output_names
    np.testing.assert_allclose(o[1:, names.index("beta_c")], o[:-1, names.index("h")], rtol=0, atol=1e-18)
    assert o[0, names.index("beta_c")] == 0.0


def test_default_design_is_stable_and_alleviates(design):
    section = build_model()
    loop = closed_loop(section, design.controller)
    assert np.max(loop.eigenvalues.real) < 0.0
    cov = turbulence_covariance(loop, section.params.U)
    A_bar = dict(zip(loop.output_names, np.sqrt(np.diag(cov))))
    open_ = turbulence_response(section.params).A_bar
    assert A_bar["lift"] == pytest.approx(open_["lift"] * (1 - 0.1403), rel=2e-3)
    assert A_bar["M_alpha"] == pytest.approx(open_["M_alpha"] * (1 - 0.0470), rel=2e-3)
    assert A_bar["M_beta"] < open_["M_beta"]
    assert design.controller.input_names == ("h_ddot", "alpha_dot") and design.controller.n_states == 15


def test_closed_loop_flutter_speed(design):
    assert find_flutter().flutter_speed == pytest.approx(36.5886, abs=1e-3)
    closed = find_flutter(controller=design.controller)
    assert closed.flutter_speed == pytest.approx(49.5736, abs=1e-2)


def test_sampled_loop_converges_to_continuous(design):
    section = build_model()
    loop = closed_loop(section, design.controller)
    from gustfmu_physics.parameters import GustParameters
    from gustfmu_physics.vonkarman import von_karman_prefilter

    prefilter = von_karman_prefilter(GustParameters(), section.params.U)
    A = np.sqrt(np.diag(turbulence_covariance(loop, section.params.U)))[loop.output_names.index("M_alpha")]
    devs = []
    for dt in (4e-3, 2e-3, 1e-3):
        cascade = jacobi_loop([section, design.controller], dt).series(step_average_discretisation(prefilter, dt))
        devs.append(abs(sampled_sigma(cascade, "M_alpha") / A - 1))
    assert devs[2] < devs[1] < devs[0] < 1e-3
    assert devs[0] / devs[2] > 8  # about O(dt^2)


@pytest.mark.parametrize("kwargs, match", [
    ({"sensors": ["speed"]}, "'speed' is not an output"),
    ({"sensors": []}, "`sensors`"),
    ({"weights": {"lift": -1.0}}, "weights\\['lift'\\]"),
    ({"weights": {"lift": 1.0, "beta_c": 0.0}}, "weights\\['beta_c'\\]"),
    ({"weights": {"lift": 0.0}}, "at least one output"),
    ({"sensor_noise": float("nan")}, "`sensor_noise`"),
])
def test_design_refuses_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        design_lqg(**kwargs)


def test_step_average_discretisation_is_exact_for_a_known_signal():
    """A double integrator of a held 1: y = t^2 / 2, whose average over [k, k+1] dt is ((k+1)^3 - k^3) dt^2 / 6."""
    system = StateSpace(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]),
                        np.zeros((1, 1)))
    dt = 0.1
    o = step_average_discretisation(system, dt).simulate(np.ones(5))[:, 0]
    k = np.arange(5)
    np.testing.assert_allclose(o, ((k + 1) ** 3 - k ** 3) * dt * dt / 6, rtol=1e-12)


def test_the_loop_summary_is_the_loop_it_summarises(design):
    """The summary's poles are the closed loop's; its margins come from the loop broken at beta_c,
    whose feedback is the closed loop again; its A_bar are the Lyapunov ones."""
    import control

    from gustfmu_physics.gla import loop_summary

    section = build_model()
    summary = loop_summary(section, design.controller, 28.6)
    loop = closed_loop(section, design.controller)
    assert np.allclose(np.sort_complex(summary.poles), np.sort_complex(loop.eigenvalues))
    assert -summary.poles[0].real / abs(summary.poles[0]) == pytest.approx(min(-loop.eigenvalues.real / abs(loop.eigenvalues)), rel=1e-9)
    broken = design.controller.series(section.select(outputs=list(design.controller.input_names), inputs="beta_c"))
    L = control.ss(broken.A, broken.B, -broken.C, -broken.D)
    omega = np.geomspace(1.0, 1e3, 20001)
    distance = np.abs(1.0 + control.frequency_response(L, omega).complex.ravel())
    assert summary.vector_margin == pytest.approx(distance.min(), rel=1e-2)
    closed = turbulence_covariance(loop, 28.6)
    i = loop.output_names.index("lift")
    assert summary.A_bar_closed["lift"] == pytest.approx(np.sqrt(closed[i, i]), rel=1e-12)
    assert summary.reduction_percent["lift"] == pytest.approx(100 * (1 - summary.A_bar_closed["lift"] /
                                                                      summary.A_bar_open["lift"]), rel=1e-12)
