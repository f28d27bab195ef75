"""Gust studies through the FMU: the MFT peak, the tuned 1-cos gust, the fair comparison,
and the paper's claims under the `paper` convention."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from gustfmu.fmu_run import FmuSession
from gustfmu.paper import fmu_outputs
from gustfmu.study import GustStudy, StudyConfig, one_minus_cosine_gust
from gustfmu_physics.lti import first_order_hold_response
from gustfmu_physics.parameters import SectionParameters


@pytest.fixture(scope="module")
def session(built_fmu):
    with FmuSession(built_fmu, outputs=fmu_outputs) as s:
        yield s


@pytest.fixture(scope="module")
def paper_study(session):
    return GustStudy(StudyConfig(convention="paper"), session)


@pytest.fixture(scope="module")
def consistent_study(session):
    return GustStudy(StudyConfig(convention="consistent"), session)


@pytest.fixture(scope="module")
def paper_mft(paper_study):
    return paper_study.mft()


@pytest.fixture(scope="module")
def consistent_mft(consistent_study):
    return consistent_study.mft()


@pytest.fixture(scope="module")
def paper_tuned(paper_study, paper_mft):
    return paper_study.tune_n(paper_mft.design.R ** 2)


# ---------------------------------------------------------------- MFT via FMU
@pytest.mark.parametrize("which", ["paper", "consistent"])
def test_fmu_mft_peak_is_K_at_tau0(which, paper_mft, consistent_mft):
    mft = paper_mft if which == "paper" else consistent_mft
    step = mft.time[1] - mft.time[0]
    assert mft.peak.value == pytest.approx(mft.design.K, rel=0.005)  # measured: 5e-5 (paper), 1e-6 (consistent)
    assert abs(mft.peak.time - mft.design.tau0) <= step
    assert mft.design.K <= mft.design.sigma_hy


def test_consistent_shift_and_energy_fraction(consistent_mft):
    d = consistent_mft.design
    assert d.energy_fraction >= 0.999 and d.tau0 == 60.0  # 60 s: the prefilter's time scale
    assert d.sigma_hy == pytest.approx(0.0084423, rel=1e-4)


@pytest.mark.parametrize("response", ["alpha", "beta"])
def test_mft_for_other_responses(session, response):
    study = GustStudy(StudyConfig(convention="paper", response=response), session)
    mft = study.mft()
    assert mft.peak.value == pytest.approx(mft.design.K, rel=0.005)
    assert abs(mft.peak.time - 80.0) <= 0.025


def test_mft_respects_hinge_gust_moment_option(session):
    with_m = GustStudy(StudyConfig(convention="paper"), session).mft().design.sigma_hy
    without = GustStudy(StudyConfig(convention="paper", hinge_gust_moment=False), session).mft().design.sigma_hy
    assert without != with_m and without == pytest.approx(with_m, rel=0.005)  # the paper: virtually unchanged


# ------------------------------------------------------------- 1-cos via FMU
def test_one_minus_cosine_has_the_requested_energy(paper_study):
    r = paper_study.one_minus_cosine(1.3, 4.0)
    assert integrate.trapezoid(r.gust**2, x=r.time) == pytest.approx(4.0, rel=1e-4)
    assert r.amplitude == pytest.approx(np.sqrt(4.0 / (6 * 1.3)))  # eq (47)
    assert r.time[np.argmax(r.gust)] == pytest.approx(2 * 1.3, abs=0.03)  # peak at half length 4n/2
    # what the FMU receives: the average of eq (44) over each step
    shape = lambda t: r.amplitude * (1 - np.cos(np.pi * t / (2 * 1.3))) if t <= 4 * 1.3 else 0.0  # noqa: E731
    for k in (0, 37, 104, 207, 208, 400):
        average = integrate.quad(shape, r.time[k], r.time[k + 1], points=[4 * 1.3])[0] / (r.time[k + 1] - r.time[k])
        assert r.held[k] == pytest.approx(average, rel=1e-9, abs=1e-12)


def test_tuned_n_maximises_the_fmu_response(paper_study, paper_mft, paper_tuned):
    energy = paper_mft.design.R ** 2
    for n in (paper_tuned.n - 0.05, paper_tuned.n + 0.05):
        assert paper_study.one_minus_cosine(n, energy).peak.value < paper_tuned.peak.value


def test_bracket_batch_and_one_fmu_run_per_brent_point(paper_study, paper_mft, monkeypatch):
    """bracket_n runs all its gusts in one batch: each gust's response equals its own run to 1e-12;
    tune_n asks the FMU once for each n Brent evaluates, the returned n included (no second run)."""
    energy = paper_mft.design.R ** 2
    ns = np.array([0.5, 1.0, 3.0])
    lengths = [paper_study.gust_length(n) for n in ns]
    grids = [paper_study._gust_grid(length) for length in lengths]
    batch = np.zeros((grids[-1].size, 1, ns.size))
    for i, (length, grid) in enumerate(zip(lengths, grids)):
        batch[: grid.size, 0, i] = np.sqrt(energy / (1.5 * length)) * (1 - np.cos(2 * np.pi * np.clip(grid / length, 0, 1)))
    together = first_order_hold_response(paper_study.section, batch, paper_study.config.step)
    for i, grid in enumerate(grids):
        alone = first_order_hold_response(paper_study.section, batch[: grid.size, :, i], paper_study.config.step)
        np.testing.assert_allclose(together[: grid.size, :, i], alone, rtol=0, atol=1e-12 * np.abs(alone).max())
    asked = []
    run = paper_study.one_minus_cosine
    monkeypatch.setattr(paper_study, "one_minus_cosine", lambda n, e: asked.append(n) or run(n, e))
    tuned = paper_study.tune_n(energy, (1.0, 1.2))
    assert len(asked) == len(set(asked)) >= 5 and tuned.n in asked


def test_plain_gust_matches_eq_44(paper_study):
    params = paper_study.config.params
    r = paper_study.plain_one_minus_cosine(5.0, 20.0)
    seconds = r.time * paper_study.seconds_per_unit
    np.testing.assert_allclose(r.gust, one_minus_cosine_gust(seconds, 5.0, 20.0, params.U), atol=1e-12)
    assert r.n == pytest.approx(20.0 / (2 * params.b))
    with pytest.raises(ValueError, match="`H` = -1"):
        paper_study.plain_one_minus_cosine(5.0, -1.0)


# -------------------------------------------------------- fair comparison
def _pre_image_energy_frequency_domain(study, n, amplitude):
    """||G^-1 w||^2 by Parseval with the 1-cos gust's Fourier transform in closed form."""
    length = study.gust_length(n)
    w0 = 2 * np.pi / length

    def integrand(w):
        if abs(w) < 1e-9 or abs(w - w0) < 1e-9 * w0:
            w += 1e-7 * w0
        W2 = amplitude**2 * 4 * np.sin(w * length / 2) ** 2 * w0**4 / (w**2 * (w0**2 - w**2) ** 2)
        return W2 / abs(study.prefilter.transfer(1j * w)[0, 0]) ** 2

    # the prefilter's corner (U/L under consistent) lies far below w0: split geometrically there
    # beyond 2000 w0 the integrand, ~ omega^-4, adds less than 1e-9 of the total
    edges = np.concatenate([[0.0], np.geomspace(1e-7 * w0, w0, 40), np.arange(2, 2001) * w0])
    total = sum(integrate.quad(integrand, a, b, limit=200)[0] for a, b in zip(edges[:-1], edges[1:]))
    return total / np.pi


@pytest.mark.parametrize("which", ["paper", "consistent"])
def test_pre_image_energy_two_ways(which, paper_study, consistent_study):
    study = paper_study if which == "paper" else consistent_study
    e_time = study.pre_image_energy(1.1, 0.7)
    assert e_time == pytest.approx(_pre_image_energy_frequency_domain(study, 1.1, 0.7), rel=1e-4)


@pytest.mark.parametrize("which", ["paper", "consistent"])
def test_one_minus_cosine_per_unit_pre_image_never_exceeds_sigma(which, paper_study, consistent_study, paper_mft, consistent_mft):
    study, mft = (paper_study, paper_mft) if which == "paper" else (consistent_study, consistent_mft)
    sigma = mft.design.sigma_hy
    for n in (0.3, 1.1, 3.0):
        r = study.one_minus_cosine(n, mft.design.R ** 2)
        assert r.peak.value / np.sqrt(study.pre_image_energy(n, r.amplitude)) <= sigma


@pytest.mark.parametrize("which", ["paper", "consistent"])
@pytest.mark.parametrize("seed", range(3))
def test_unit_energy_excitations_near_the_matched_one_stay_below_sigma(which, seed, paper_study, consistent_study):
    """Eq (17) where it bites: excitations of unit energy close to the matched one drive the
    FMU close to sigma_hy, never past it."""
    study = paper_study if which == "paper" else consistent_study
    design = study.matched_filter()
    step = study.config.step
    rng = np.random.default_rng(seed)
    n0 = int(round(design.tau0 / step))
    noise = np.zeros_like(design.x)
    noise[: n0 + 1] = np.convolve(rng.normal(size=n0 + 1), np.ones(40) / 40, mode="same")
    noise /= np.sqrt(integrate.trapezoid(noise**2, dx=step))
    x = design.x + 0.3 * noise
    x /= np.sqrt(integrate.trapezoid(x**2, dx=step))
    w = first_order_hold_response(study.prefilter, x, step)[:, 0]
    _, outputs = study.run_fmu(0.5 * (w[1:] + w[:-1]))
    peak = np.max(np.abs(outputs["h"]))
    assert 0.8 * design.sigma_hy < peak <= design.sigma_hy


# ------------------------------------------------ the paper's claims (paper)
def test_paper_mft_peak_is_0_0167(paper_mft):
    assert paper_mft.peak.value == pytest.approx(0.0167, rel=0.01)  # measured 0.016747


def test_paper_tuned_n_is_1_1(paper_tuned):
    assert paper_tuned.n == pytest.approx(1.1, rel=0.10)  # measured 1.082


def test_paper_mft_energy_about_twice_one_minus_cosine(paper_mft, paper_tuned):
    ratio = paper_mft.peak.energy["E_h"] / paper_tuned.peak.energy["E_h"]
    assert 1.6 <= ratio <= 2.4  # measured 1.842


def test_paper_hinge_stiffness_trend(session):
    """MFT plunge energy falls as omega_beta falls; the 1-cos energy changes far less."""
    energies = {}
    for w in (56.0, 120.0):
        study = GustStudy(StudyConfig(SectionParameters(omega_beta=w), convention="paper"), session)
        mft = study.mft()
        tuned = study.tune_n(mft.design.R ** 2)
        energies[w] = (mft.peak.energy["E_h"], tuned.peak.energy["E_h"])
    mft_change = 1 - energies[56.0][0] / energies[120.0][0]
    cos_change = 1 - energies[56.0][1] / energies[120.0][1]
    assert mft_change > 0.1  # measured 18 %
    assert 0 <= cos_change < 0.5 * mft_change  # measured 7 %


def test_bad_configuration_messages(session):
    with pytest.raises(ValueError, match="`response` = 'theta' is not allowed"):
        StudyConfig(response="theta")
    with pytest.raises(ValueError, match="`convention` = 'x' is not known"):
        StudyConfig(convention="x")
    with pytest.raises(ValueError, match="`step` = -1"):
        StudyConfig(step=-1)
    study = GustStudy(StudyConfig(SectionParameters(U=40.0)), session)
    with pytest.raises(ValueError, match="flutter speed"):
        study.mft()
