"""The math of one identification (gustfmu_physics.identification), on its own: the exact realization of
a sampled impulse response, convolution of held inputs, Richardson, the sampled cascade's statistics and
the exact-spectrum quadrature."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import linalg

from gustfmu_physics.discrete_mft import energy_horizon, sampled_sigma
from gustfmu_physics.identification import (
    HeldResponses,
    RealizationError,
    cascade_impulse,
    cascade_statistics,
    convolve_held,
    decaying_impulse_response,
    energy_horizons,
    horizon_impulse_response,
    realize,
    richardson,
    spectral_covariance,
)
from gustfmu_physics.model import build_model
from gustfmu_physics.lti import DiscreteStateSpace, StateSpace, held_discretisation
from gustfmu_physics.parameters import GustParameters
from gustfmu_physics.turbulence import turbulence_covariance
from gustfmu_physics.vonkarman import VON_KARMAN_FIT, prefilter_gain, sampled_prefilter, von_karman_prefilter

DT = 0.01


def _system() -> StateSpace:
    """Two outputs of a damped oscillator, one with direct feedthrough."""
    A = np.array([[0.0, 1.0], [-25.0, -1.0]])
    return StateSpace(A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0], [-25.0, -1.0]]), np.array([[0.0], [1.0]]),
                      ("w",), ("x", "x_ddot"))


def test_the_realization_of_the_sections_sampled_impulse_response_is_the_section():
    """From 20 s of the paper section's held-input impulse response at 10 ms (what the FMU gives), the
    realization has the section's order (12), its poles (to 1e-13 but for the two Wagner and Kussner
    lags near -1.13 1/s, 0.6 % apart, which are ill-conditioned as a pair: 8e-9), its frequency
    response to 1e-9, and the section's impulse response at 1 ms over 30 s to 1e-10: another step
    and a longer record than it was made from."""
    section = build_model().select(inputs="w_G")
    g = held_discretisation(section, DT).impulse_response(2000)
    system = realize(g, DT, section.output_names, "w_G")
    assert system.n_states == 12 and system.output_names == section.output_names
    poles = np.sort_complex(section.eigenvalues)
    found = np.sort_complex(system.eigenvalues)
    assert all(np.min(np.abs(poles - p)) <= 1e-7 * abs(p) for p in found)
    omega = np.array([0.3, 29.0, 80.0, 130.0])
    expected = np.array([section.transfer(1j * w)[:, 0] for w in omega])
    assert np.max(np.abs(np.array([system.transfer(1j * w)[:, 0] for w in omega]) / expected - 1)) <= 1e-9
    fine = held_discretisation(section, 1e-3).impulse_response(30_000)
    error = np.max(np.abs(held_discretisation(system, 1e-3).impulse_response(30_000) - fine), axis=0)
    assert np.max(error / np.max(np.abs(fine), axis=0)) <= 1e-10


def test_held_responses_peak_over_all_time_equals_the_whole_convolution():
    """The largest magnitude of every output of the section (10 outputs, the flap-pitch mode damped at
    0.04 1/s) over all time, for 1-cos held inputs of 0.3 s to 7.5 s at 1 ms, from the state after
    the input and the Lyapunov bound: the peaks and their steps equal those of the convolution over
    the whole 320 s impulse response (to 1e-12 relative). A longer input, or an unstable or
    two-input system, is refused."""
    section = build_model().select(inputs="w_G")
    dt, longest = 1e-3, 7500
    responses = HeldResponses(section, dt, longest)
    g = held_discretisation(section, dt).impulse_response(320_000)
    for n in (300, 2500, longest):
        u = 0.5 * (1.0 - np.cos(2 * np.pi * (np.arange(n) + 0.5) / n))
        peak, step = responses.peak_magnitudes(u)
        whole = np.abs(convolve_held(u, g))
        np.testing.assert_allclose(peak, whole.max(axis=0), rtol=1e-12, atol=0)
        assert np.array_equal(step, whole.argmax(axis=0))
        # one output followed alone (a refinement's call) or a few: the same peaks and steps (at n = 300
        # outputs 5 and 6 peak in the free response, after the input)
        for chosen in ([5], [9, 6, 0]):
            one_peak, one_step = responses.peak_magnitudes(u, outputs=chosen)
            np.testing.assert_allclose(one_peak, peak[chosen], rtol=1e-13, atol=0)
            assert one_step.tolist() == step[chosen].tolist()
    for bad in ([10], [-1], [], [1.5]):
        with pytest.raises(ValueError, match=r"`outputs` = .* must be one or more indices of the 10 outputs \(0 to 9\)"):
            responses.peak_magnitudes(np.ones(10), outputs=bad)
    with pytest.raises(ValueError, match="1 to 7500 held inputs"):
        responses.peak_magnitudes(np.ones(longest + 1))
    # a pure gain (a realization of order 0): the input scaled, nothing after it
    gain = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((2, 0)), np.array([[2.0], [0.0]]))
    peak, step = HeldResponses(gain, dt, 3).peak_magnitudes(np.array([1.0, -3.0, 0.5]))
    assert peak.tolist() == [6.0, 0.0] and step.tolist() == [1, 0]
    with pytest.raises(ValueError, match="must be stable, with one input"):
        HeldResponses(StateSpace(np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1))), dt, 10)
    with pytest.raises(ValueError, match="must be stable, with one input"):
        HeldResponses(build_model(), dt, 10)


def test_horizon_impulse_response_stops_where_every_output_holds_its_fraction():
    """The section's cascade with the ninth-order prefilter at 1 ms (21 states, the prefilter's
    L / U = 27 s): the horizons equal energy_horizons' over 800 s of response, the samples the
    response's, from the discrete Lyapunov equation's whole energies; a bad fraction is refused."""
    section = held_discretisation(build_model().select(["h", "beta", "lift"], "w_G"), 1e-3)
    cascade = section.series(sampled_prefilter(28.6, 1e-3, fit="rational9"))
    c, horizons = horizon_impulse_response(cascade, 0.9999)
    whole = cascade.impulse_response(800_000)
    assert horizons == energy_horizons(whole, 0.9999) and c.shape == (max(horizons), 3)
    np.testing.assert_allclose(c, whole[:c.shape[0]], rtol=0, atol=1e-13 * np.max(np.abs(whole)))
    with pytest.raises(ValueError, match="must be in"):
        horizon_impulse_response(cascade, 1.0)
    # an output that never responds holds its nothing at once
    silent = DiscreteStateSpace(cascade.F, cascade.G, np.vstack([cascade.H[:1], 0.0 * cascade.H[:1]]),
                                np.zeros((2, 1)), cascade.dt)
    assert horizon_impulse_response(silent, 0.9999)[1] == [horizons[0], 1]


def test_the_realization_equals_python_controls_eigensystem_realization():
    """python-control's ERA of the same samples (at the order found) is the same system: equal Markov
    parameters to 1e-11 over 20 s, after the held-input sampling."""
    control = pytest.importorskip("control")
    section = build_model().select(inputs="w_G")
    g = held_discretisation(section, DT).impulse_response(2000)
    scale = np.max(np.abs(g), axis=0)
    system = realize(g, DT)
    era, _ = control.eigensys_realization((g / scale).T[:, None, :], system.n_states, m=100, n=100, dt=True)
    A, B, C, D = (np.asarray(m) for m in (era.A, era.B, era.C, era.D))
    markov = np.empty_like(g)
    markov[0], x = D[:, 0] * scale, B
    for k in range(1, g.shape[0]):
        markov[k], x = (C @ x)[:, 0] * scale, A @ x
    ours = held_discretisation(system, DT).impulse_response(g.shape[0])
    assert np.max(np.abs(ours - markov) / scale) <= 1e-11  # 1.3e-12: round-off over 2,000 steps


def test_a_mode_beyond_the_nyquist_frequency_is_aliased():
    """The samples at 10 ms cannot tell a 400 rad/s mode from its alias below pi / dt = 314 rad/s: the
    realization reproduces them, yet misses the response at 1 ms. This is why the identification
    checks it at the step it is used at."""
    A = np.array([[0.0, 1.0], [-400.0**2, -8.0]])
    fast = StateSpace(A, np.array([[0.0], [1.0]]), np.eye(2)[:1], np.zeros((1, 1)))
    system = realize(held_discretisation(fast, DT).impulse_response(300), DT)
    assert np.max(np.abs(system.eigenvalues.imag)) < np.pi / DT < 400.0
    fine = held_discretisation(fast, 1e-3).impulse_response(1000)
    assert np.max(np.abs(held_discretisation(system, 1e-3).impulse_response(1000) - fine)) > 0.1 * np.max(np.abs(fine))


def test_what_has_no_exact_realization_is_refused():
    rng = np.random.default_rng(3)
    with pytest.raises(RealizationError, match="no gap"):
        realize(rng.standard_normal((500, 2)), DT)  # noise: no low order
    growing = StateSpace(np.array([[0.5]]), np.eye(1), np.eye(1), np.zeros((1, 1)))
    with pytest.raises(RealizationError, match="not stable"):
        realize(held_discretisation(growing, DT).impulse_response(200), DT)
    with pytest.raises(RealizationError, match="shape"):
        realize(np.ones(5), DT)
    negative = held_discretisation(StateSpace(-np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1))), DT)
    flipped = negative.impulse_response(50) * (-1.0) ** np.arange(50)[:, None]  # a pole of Phi at -0.99
    with pytest.raises(RealizationError, match="real logarithm"):
        realize(flipped, DT)


def test_convolution_of_held_inputs_equals_stepping():
    sampled = held_discretisation(_system(), DT)
    g = sampled.impulse_response(2000)
    rng = np.random.default_rng(1)
    u = rng.standard_normal((300, 3))
    o = convolve_held(u, g, 500)
    assert o.shape == (500, 3, 2)
    for b in range(3):
        stepped = sampled.simulate(np.append(u[:, b], np.zeros(200)))
        assert np.max(np.abs(o[:, b] - stepped)) <= 1e-12 * np.max(np.abs(stepped))
    assert convolve_held(u[:, 0], g[:, 1]).shape == (300 + 2000 - 1,)


def test_richardson_removes_the_second_order_error():
    value, error = richardson(np.array([2.0 + 0.3 * 0.02**2]), np.array([2.0 + 0.3 * 0.01**2]))
    assert value[0] == pytest.approx(2.0, rel=1e-14) and error[0] == pytest.approx(0.3e-4 / 2.0, rel=1e-3)


def test_decaying_impulse_response_equals_the_steps():
    prefilter = sampled_prefilter(28.6, 0.05)
    f = decaying_impulse_response(prefilter, 0.999)
    assert f.size == energy_horizon(prefilter, 0, 0.999, 100_000)
    assert np.max(np.abs(f - prefilter.impulse_response(f.size)[:, 0])) <= 1e-11 * np.max(np.abs(f))  # powers: 1.4e-12


def test_cascade_statistics_equal_the_discrete_lyapunov_equation():
    sampled = held_discretisation(_system(), DT)
    prefilter = sampled_prefilter(28.6, DT)
    c = cascade_impulse(prefilter, sampled.impulse_response(4000))
    stats = cascade_statistics(c, DT)
    cascade = sampled.series(prefilter)
    for i in range(2):
        assert stats.A_bar[i] == pytest.approx(sampled_sigma(cascade, i), rel=1e-9)
    P = linalg.solve_discrete_lyapunov(cascade.F, cascade.G @ cascade.G.T)
    covariance = (cascade.H @ P @ cascade.H.T + cascade.J @ cascade.J.T) / DT
    assert stats.correlation[0, 1] == pytest.approx(covariance[0, 1] / np.sqrt(covariance[0, 0] * covariance[1, 1]),
                                                    abs=1e-9)


def test_A_bar_N0_and_correlation_converge_to_the_continuous_ones():
    """At two steps, Richardson's estimate of the sampled cascade is within 1e-4 of the continuous
    (Lyapunov) values where the output has no feedthrough, and N0 within 1e-3. With feedthrough the
    held input lags the continuous one by half a step: the error is first order (measured -1.6 %
    at 0.02 s, -0.78 % at 0.01 s)."""
    system, U = _system(), 28.6
    continuous = turbulence_covariance(system, U)
    cascade = system.series(von_karman_prefilter(GustParameters(sigma_g=1.0), U))
    P = linalg.solve_continuous_lyapunov(cascade.A, -cascade.B @ cascade.B.T)
    CA = (cascade.C @ cascade.A)[0]
    N0 = np.sqrt(CA @ P @ CA) / (2 * np.pi * np.sqrt(continuous[0, 0]))
    stats = [cascade_statistics(cascade_impulse(sampled_prefilter(U, dt), held_discretisation(system, dt)
                                                .impulse_response(int(20 / dt))), dt) for dt in (2 * DT, DT)]
    A_bar, _ = richardson(stats[0].A_bar, stats[1].A_bar)
    exact = np.sqrt(np.diag(continuous))
    assert A_bar[0] == pytest.approx(exact[0], rel=1e-4)
    errors = [s.A_bar[1] / exact[1] - 1 for s in stats]
    assert -0.01 < errors[1] < 0 and errors[0] / errors[1] == pytest.approx(2.0, rel=0.1)
    assert stats[1].N0[0] == pytest.approx(N0, rel=1e-3)


def _lorentz(w: np.ndarray) -> np.ndarray:
    return 1.0 / (np.pi * (1.0 + w * w))  # R(tau) = exp(-|tau|)


@pytest.mark.parametrize("dt", [0.01, 0.3])
def test_spectral_covariance_of_step_averages_is_exact(dt):
    """``R(tau) = exp(-|tau|)``: the step averages have the variance ``2 (x - 1 + e^-x) / x^2`` and
    adjacent ones the covariance ``(1 - e^-x)^2 / x^2`` (``x = dt``); ``g = (1, 1/2)`` combines them."""
    x = dt
    var, adjacent = 2 * (x - 1 + np.exp(-x)) / x**2, (1 - np.exp(-x)) ** 2 / x**2
    g = np.array([[1.0, 1.0], [0.0, 0.5]])
    cov = spectral_covariance(g, dt, _lorentz, 1.0)
    assert cov[0, 0] == pytest.approx(var, rel=1e-7)
    assert cov[1, 1] == pytest.approx(1.25 * var + adjacent, rel=1e-7)
    assert cov[0, 1] == pytest.approx(var + 0.5 * adjacent, rel=1e-7)


def test_spectral_covariance_of_a_rational_spectrum_tends_to_the_lyapunov_one():
    """The prefilter's own spectrum ``|G(i w)|^2 / 2 pi`` through the held system: Richardson's estimate
    from two steps equals the continuous variance to 1e-4 without feedthrough, and within 2 % with it."""
    system, U = _system(), 28.6
    T, K = 762.0 / U, prefilter_gain(GustParameters(sigma_g=1.0), U)

    def spectrum(w: np.ndarray) -> np.ndarray:
        s = 1j * np.asarray(w) * T
        G = K * np.prod([1 + c * s for c in VON_KARMAN_FIT["num"]], axis=0) / np.prod(
            [1 + c * s for c in VON_KARMAN_FIT["den"]], axis=0)
        return np.abs(G) ** 2 / (2 * np.pi)

    covs = [spectral_covariance(held_discretisation(system, dt).impulse_response(int(20 / dt)), dt, spectrum,
                                U / (2.083 * 762)) for dt in (2 * DT, DT)]
    value, _ = richardson(covs[0], covs[1])
    continuous = turbulence_covariance(system, U)
    assert value[0, 0] == pytest.approx(continuous[0, 0], rel=1e-4)
    assert covs[1] == pytest.approx(continuous, rel=2e-2)  # the variance of x_ddot: -1.4 %


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="non-empty"):
        convolve_held(np.zeros(0), np.ones(3))
    with pytest.raises(ValueError, match="`corner`"):
        spectral_covariance(np.ones(3), DT, _lorentz, 0.0)
