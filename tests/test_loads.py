"""Design gust loads (``gustfmu loads``) from one identification of the FMU: against the model-based
computation (the oracle, kept here only) on both section FMUs, fine-step references, the exact
spectrum, the correlations, any FMU, a nonlinear FMU and ``--direct``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scipy import linalg, optimize

from gustfmu.cli import main
from gustfmu.fmu_run import FmuSession
from gustfmu.identification import IDENTIFICATION_DEFAULTS, BlackBox, identify
from gustfmu.loads import LOAD_OUTPUTS, LOADS_PREFILTER, discrete_gust_history, run_loads
from gustfmu.native_export import export_controller, export_native
from gustfmu_physics.matched_filter import sigma_frequency, sigma_lyapunov
from gustfmu_physics.discrete_gust import one_minus_cosine
from gustfmu_physics.flight_point import flight_point
from gustfmu_physics.identification import parabolic_peak
from gustfmu_physics.lti import (HeldInputStepper, StateSpace, first_order_hold_response, held_discretisation,
                                 settling_time)
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import GustParameters, SectionParameters
from gustfmu_physics.regulations import H_RANGE, turbulence_intensity
from gustfmu_physics.turbulence import turbulence_response
from gustfmu_physics.vonkarman import sampled_prefilter, von_karman_prefilter, von_karman_psd
from tests.helpers import check_document

STEP = 1e-3
GRID = np.linspace(*H_RANGE, 8)


@pytest.fixture(scope="module")
def native_point_fmu(point, native_cache, tmp_path_factory):
    return export_native(point.params, out=tmp_path_factory.mktemp("loads") / "point.fmu", cache=native_cache,
                         platforms=("linux",))


@pytest.fixture(scope="module", params=["native", "pythonfmu"])
def backend_result(request, point, native_point_fmu, built_fmu):
    """The loads of the paper's section through each of its FMUs."""
    fmu = native_point_fmu if request.param == "native" else built_fmu
    with FmuSession(fmu, outputs=LOAD_OUTPUTS) as session:
        return request.param, run_loads(point, session, GRID, STEP)


@pytest.fixture(scope="module")
def result(backend_result):
    return backend_result[1]


def _model_discrete(point, step: float) -> dict[str, dict[str, tuple[float, float]]]:
    """The model-based discrete gusts (the oracle): the held-input stepping of the physics over the gust and
    four periods of the slowest mode, both signs, each extreme refined by Brent between the grid neighbours."""
    model = build_model(point.params).select(inputs="w_G")
    settle = settling_time(model)
    stepper = HeldInputStepper(model)

    def run(h: float) -> np.ndarray:
        return stepper.simulate(discrete_gust_history(point, h, 1.0, step, settle), step)[1]

    runs = {float(h): run(float(h)) for h in GRID}
    out: dict[str, dict[str, tuple[float, float]]] = {}
    for j, y in enumerate(model.output_names):
        if y not in LOAD_OUTPUTS:
            continue
        out[y] = {}
        for largest in (True, False):
            def extreme(values: np.ndarray) -> float:
                return max(values.max(), -values.min()) if largest else min(values.min(), -values.max())

            table = np.array([extreme(runs[float(h)][:, j]) for h in GRID])
            k = int(np.argmax(table) if largest else np.argmin(table))
            lo, hi = float(GRID[max(k - 1, 0)]), float(GRID[min(k + 1, GRID.size - 1)])
            res = optimize.minimize_scalar(lambda h: -extreme(run(h)[:, j]) if largest else extreme(run(h)[:, j]),
                                           bounds=(lo, hi), method="bounded", options={"xatol": 1e-3 * (hi - lo)})
            best = None
            for h in (float(GRID[k]), float(res.x)):
                values = run(h)[:, j]
                time = np.arange(values.size) * step
                for sign in (1.0, -1.0):
                    value, _ = parabolic_peak(time, sign * values, largest)
                    if best is None or (value > best[0] if largest else value < best[0]):
                        best = (value, h)
            out[y]["max" if largest else "min"] = best
    return out


def test_the_identification_equals_the_model_based_loads(backend_result, point):
    """One production path: on both section FMUs the identification's loads equal the model-based ones
    (discrete extremes to 1e-6 and their H to 1e-3 m; A_bar to 0.3 %; correlations to 1e-3). The
    realization is the model: its A_bar and correlations are the Lyapunov equation's to 1e-8."""
    name, result = backend_result
    oracle = _model_discrete(point, STEP)
    lyapunov = turbulence_response(point.params, fit=LOADS_PREFILTER)
    table = {"discrete": 0.0, "H": 0.0, "A_bar": 0.0, "correlation": 0.0}
    for y in LOAD_OUTPUTS:
        for key, extreme in (("max", result.discrete.maximum[y]), ("min", result.discrete.minimum[y])):
            value, H = oracle[y][key]
            table["discrete"] = max(table["discrete"], abs(extreme.value / value - 1))
            table["H"] = max(table["H"], abs(extreme.H - H))
        table["A_bar"] = max(table["A_bar"], abs(result.continuous.A_bar[y] / lyapunov.A_bar[y] - 1))
        for z in LOAD_OUTPUTS:
            table["correlation"] = max(table["correlation"],
                                       abs(result.continuous.correlation[y][z] - lyapunov.correlation[y][z]))
    print(name, table)
    assert table["discrete"] <= 1e-6 and table["H"] <= 1e-3, table
    assert table["A_bar"] <= 3e-3 and table["correlation"] <= 1e-3, table
    assert result.identification["checks"]["realization"]["used"]
    assert table["A_bar"] <= 1e-8 and table["correlation"] <= 1e-8, table


def test_refinement_finds_the_grids_extreme_or_better(result):
    d = result.discrete
    for y in LOAD_OUTPUTS:
        assert d.maximum[y].value >= d.grid_max[y].max() - 1e-9 * abs(d.maximum[y].value), y
        assert d.minimum[y].value <= d.grid_min[y].min() + 1e-9 * abs(d.minimum[y].value), y
        assert H_RANGE[0] <= d.maximum[y].H <= H_RANGE[1]
        # a linear section: the gust of the other sign mirrors the extreme
        assert d.minimum[y].value == pytest.approx(-d.maximum[y].value, rel=1e-9)
    # 6 runs identify (4 linearity, the realization's record and its check at the loads' step; the
    # length and the step are the realization's), at most two critical gusts and one MFT run per output
    assert result.identification["identification_runs"] == 6
    assert result.identification["fmu_runs"] <= 6 + 3 * len(LOAD_OUTPUTS)


def _fine_reference(point, y: str, H: float, fine: float) -> float:
    """The largest value of ``y`` over both signs of the 1-cos gust of ``H``: the continuous response
    (first-order hold of the exact gust on a fine grid)."""
    model = build_model(point.params).select(inputs="w_G")
    length = 2 * H / point.params.U
    t = np.arange(int(np.ceil((length + 1.0) / fine)) + 1) * fine
    signs = []
    for sign in (1.0, -1.0):
        w = one_minus_cosine(t, length, sign * 0.5 * float(point.U_ds(H))).value
        signs.append(first_order_hold_response(model, w, fine)[:, model.output_names.index(y)].max())
    return max(signs)


@pytest.mark.parametrize("y", ["lift", "M_alpha", "M_beta"])
def test_discrete_maxima_equal_a_fine_step_reference(result, point, y):
    """The FMU's maximum at its critical H against the continuous response on a grid ten times
    finer: within 1e-3 (measured: 1e-5 to 2e-4)."""
    extreme = result.discrete.maximum[y]
    assert extreme.value == pytest.approx(_fine_reference(point, y, extreme.H, STEP / 10), rel=1e-3)


def test_the_accelerometers_maximum_converges_with_the_step(result, point, native_point_fmu):
    """h_ddot has direct feedthrough of the gust: sampled at the end of a step it sees the gust's
    average over that step, a first-order lag (1.9e-3 at 1 ms, at its critical H = 9.144 m). At a
    quarter of the step it is within 1e-3 of the continuous response."""
    from gustfmu.loads import discrete_gust_loads

    coarse = result.discrete.maximum["h_ddot"]
    reference = _fine_reference(point, "h_ddot", coarse.H, STEP / 40)
    assert abs(coarse.value / reference - 1) < 3e-3
    with BlackBox(native_point_fmu, "w_G", LOAD_OUTPUTS, {}) as box:
        ident = identify(box, point.params.U, STEP / 4, duration=20.0)
        fine = discrete_gust_loads(point, ident, box, np.array([H_RANGE[0], H_RANGE[0] + 2.0]), refine=False)
    assert fine.maximum["h_ddot"].H == H_RANGE[0]
    assert fine.maximum["h_ddot"].value == pytest.approx(reference, rel=1e-3)


def test_A_bar_and_the_exact_spectrum(result, point):
    """A_bar of the loads' rational fit (rational9) within 0.3 % of its Lyapunov equation and within 1 % of
    the exact spectrum's for every output, h_ddot included; the exact spectrum's within 0.3 % of the model's
    quadrature; the design value takes the exact spectrum. Eq (36) would leave beta and h_ddot far low."""
    section = build_model(point.params).select(inputs="w_G")
    gust = GustParameters(L=762.0, sigma_g=1.0)
    lyapunov = turbulence_response(point.params, fit=LOADS_PREFILTER)
    eq36 = turbulence_response(point.params, fit="eq36")
    c = result.continuous
    assert c.prefilter == LOADS_PREFILTER == "rational9"
    for y in LOAD_OUTPUTS:
        assert c.A_bar[y] == pytest.approx(lyapunov.A_bar[y], rel=3e-3), y
        exact = sigma_frequency(section.select(y), lambda w: 2 * np.pi * von_karman_psd(w, gust, point.params.U))
        assert c.A_bar_exact_spectrum[y] == pytest.approx(exact, rel=1e-8), y  # the realization is the model
        assert c.A_bar[y] == pytest.approx(c.A_bar_exact_spectrum[y], rel=1e-2), y
        assert c.design[y] == c.U_sigma * c.A_bar_exact_spectrum[y]
        assert c.estimated_error[y]["A_bar"] < 1e-10 and c.estimated_error[y]["A_bar_exact_spectrum"] < 1e-8
    # eq (36)'s spectrum (~ omega^-2) is far below the exact one (~ omega^-5/3) at the flap-pitch mode,
    # 130 rad/s (omega L / U ~ 3500): measured +35 % for beta, +105 % for h_ddot
    assert 1.2 < c.A_bar_exact_spectrum["beta"] / eq36.A_bar["beta"] < 1.5
    assert 1.8 < c.A_bar_exact_spectrum["h_ddot"] / eq36.A_bar["h_ddot"] < 2.3
    assert c.U_sigma == pytest.approx(turbulence_intensity(0.0, 1.0)) and c.design_spectrum.startswith("von Karman")
    assert c.N0["h"] == pytest.approx(lyapunov.N0["h"], rel=1e-3)
    assert all(c.N0[y] is None for y in ("h_ddot", "lift", "M_alpha", "M_beta"))  # direct feedthrough of the gust


def _sampled_covariance(point, step: float) -> np.ndarray:
    """The output covariance of the model's sampled cascade (prefilter, then the section, both held at
    ``step``) for held unit white noise: the discrete Lyapunov equation."""
    section = held_discretisation(build_model(point.params).select(LOAD_OUTPUTS, "w_G"), step)
    cascade = section.series(sampled_prefilter(point.params.U, step, fit=LOADS_PREFILTER))
    P = linalg.solve_discrete_lyapunov(cascade.F, cascade.G @ cascade.G.T)
    return (cascade.J @ cascade.J.T + cascade.H @ P @ cascade.H.T) / step


def test_mft_correlated_loads_recover_the_correlations(result, point):
    """z(t_peak) / y_peak -> rho_yz A_bar_z / A_bar_y at the MFT's step: K (0.9999 of the energy) within
    1e-4 of the sampled cascade's A_bar at 1 ms, the correlation read off the MFT within 1e-3 of that
    cascade's; each FMU peak equals K to 1e-6. The sampled values differ from the continuous ones
    (``continuous``) by the step's error: up to 0.15 % for h_ddot's A_bar (fed through, O(dt))."""
    covariance = _sampled_covariance(point, STEP)
    A_bar = np.sqrt(np.diag(covariance))
    worst = 0.0
    for i, y in enumerate(LOAD_OUTPUTS):
        m = result.mft[y]
        assert m.peak == pytest.approx(m.K, rel=1e-6) and m.K == pytest.approx(A_bar[i], rel=1e-4)
        assert abs(m.K / result.continuous.A_bar[y] - 1) < 2e-3, y
        for j, z in enumerate(LOAD_OUTPUTS):
            rho = m.correlated[z] / m.peak * A_bar[i] / A_bar[j]
            worst = max(worst, abs(rho - covariance[i, j] / (A_bar[i] * A_bar[j])))
    assert worst <= 1e-3


def test_the_realized_and_the_measured_paths_agree(point, native_point_fmu, monkeypatch):
    """Without a realization (its check made to fail) the loads come from the measured responses at the
    same step (5 ms here): the discrete extremes and the MFT values equal the realization's to 1e-9;
    the sampled cascade's A_bar and exact-spectrum A_bar (at the step) and correlations (extrapolated)
    are within twice their estimated errors (Richardson's; plus 1e-5) of the realization's exact ones."""
    step = 5e-3
    with FmuSession(native_point_fmu, outputs=LOAD_OUTPUTS) as session:
        realized = run_loads(point, session, GRID, step)
        monkeypatch.setitem(IDENTIFICATION_DEFAULTS, "realization_rtol", 0.0)
        measured = run_loads(point, session, GRID, step)
    assert realized.identification["checks"]["realization"]["used"]
    assert not measured.identification["checks"]["realization"]["used"]
    r, m = realized.continuous, measured.continuous
    for y in LOAD_OUTPUTS:
        for a, b in ((realized.discrete.maximum[y], measured.discrete.maximum[y]),
                     (realized.discrete.minimum[y], measured.discrete.minimum[y])):
            assert b.value == pytest.approx(a.value, rel=1e-9) and b.H == pytest.approx(a.H, abs=1e-9), y
        for z in LOAD_OUTPUTS:
            assert measured.mft[y].correlated[z] == pytest.approx(realized.mft[y].correlated[z], rel=1e-9,
                                                                  abs=1e-9 * abs(realized.mft[z].peak)), (y, z)
            assert abs(m.correlation[y][z] - r.correlation[y][z]) <= 2 * m.estimated_error[y]["correlation"] + 1e-5
        for key in ("A_bar", "A_bar_exact_spectrum"):
            assert abs(getattr(m, key)[y] / getattr(r, key)[y] - 1) <= 2 * m.estimated_error[y][key] + 1e-5, (y, key)


def test_direct_equals_the_identification_on_a_linear_fmu(point, native_point_fmu, backend_result):
    """--direct runs every gust through the FMU and refines by Brent through it: on a linear FMU its
    extremes equal the identification's to 1e-9, within the budget of runs it reports."""
    name, result = backend_result
    if name != "native":
        pytest.skip("once, on the native FMU")
    outputs = ("h", "lift", "M_beta")
    messages: list[str] = []
    with FmuSession(native_point_fmu, outputs=outputs) as session:
        direct = run_loads(point, session, GRID, STEP, messages.append, outputs=outputs, direct=True, max_runs=400)
    assert direct.continuous is None and direct.mft is None and direct.identification["fmu_runs"] <= 400
    assert any("run 1/400" in m for m in messages)
    for y in outputs:
        for a, b in ((direct.discrete.maximum[y], result.discrete.maximum[y]),
                     (direct.discrete.minimum[y], result.discrete.minimum[y])):
            assert a.value == pytest.approx(b.value, rel=1e-9) and a.H == pytest.approx(b.H, abs=1e-9), y


def test_a_nonlinear_fmu_is_refused_at_once(built_fmu, capsys):
    """Freeplay fails the scaling check on the first short records: one line naming --direct, within
    ten times the cost of one freeplay run of that record (measured: about two)."""
    import time

    with FmuSession(built_fmu, outputs=LOAD_OUTPUTS) as session:
        start = time.perf_counter()
        session.simulate({"w_G": np.ones(100)}, 0.01, {"beta_freeplay": 0.01})
        baseline = time.perf_counter() - start
    start = time.perf_counter()
    assert main(["loads", "--fmu", str(built_fmu), "--set", "beta_freeplay=0.01", "--json"]) == 2
    elapsed = time.perf_counter() - start
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is not linear (scaling deviates" in err and "--direct" in err, err
    assert elapsed < 10 * baseline + 5.0, (elapsed, baseline)


def test_loads_of_any_fmu(tmp_path, native_cache, capsys):
    """A static gain of 2 from `h_ddot` to `beta_c` (a controller FMU, no `U`): without --U one line
    naming it; with it the discrete maximum is twice the largest step average of the gust, A_bar twice
    the RMS of the held gust (unit RMS turbulence: the exact spectrum's, and the rational fit's, 1.0007),
    N0 infinite (feedthrough)."""
    gain = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[2.0]]), ("h_ddot",), ("beta_c",))
    fmu = export_controller(gain, tmp_path / "g.fmu", native_cache, platforms=("linux",))
    argv = ["loads", "--fmu", str(fmu), "--input", "h_ddot", "--outputs", "beta_c", "--H-points", "3", "--json"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--U" in err, err
    assert main([*argv, "--U", "30"]) == 0
    doc = json.loads(capsys.readouterr().out)
    point = flight_point({"U": 30.0})
    assert doc["discrete"]["outputs"]["beta_c"]["max"] == pytest.approx(2 * point.U_ds(H_RANGE[1]), rel=1e-6)
    assert doc["discrete"]["outputs"]["beta_c"]["min"] == pytest.approx(-2 * point.U_ds(H_RANGE[1]), rel=1e-6)
    c = doc["continuous"]
    fit = 2 * sigma_lyapunov(von_karman_prefilter(GustParameters(sigma_g=1.0), 30.0, fit=LOADS_PREFILTER))
    assert c["A_bar"]["beta_c"] == pytest.approx(fit, rel=1e-3) and c["N0"]["beta_c"] is None
    assert c["A_bar_exact_spectrum"]["beta_c"] == pytest.approx(2.0, rel=1e-3)
    assert doc["mft"]["beta_c"]["peak"] == pytest.approx(doc["mft"]["beta_c"]["K"], rel=1e-6)


def test_loads_command_json_and_files(tmp_path, capsys, native_fmu):
    out = tmp_path / "loads"
    argv = ["loads", "--json", "--H-points", "3", "--set", "rho=1.2256", "--fmu", str(native_fmu), "--out", str(out)]
    assert main(argv) == 0  # rho set to the native FMU's frozen value
    captured = capsys.readouterr()
    j = json.loads(captured.out)
    assert {"discrete", "continuous", "mft", "altitude", "rho", "Fg", "parameters"} <= set(j)
    assert set(j["discrete"]) >= {"H", "U_ds", "outputs"} and len(j["discrete"]["H"]) == 3
    assert set(j["discrete"]["outputs"]["lift"]) >= {"max", "H_max", "min", "H_min"}
    assert set(j["continuous"]) >= {"U_sigma", "A_bar", "A_bar_exact_spectrum", "N0", "design", "design_spectrum",
                                    "correlation"}
    assert j["continuous"]["N0"]["lift"] is None and set(j["mft"]["lift"]) >= {"peak", "K", "correlated"}
    assert j["units"]["outputs"]["lift"] == "N/m" and j["units"]["outputs"]["h_ddot"] == "m/s2"
    assert j["units"]["H"] == "m" and j["units"]["flight_point"]["U"] == "m/s TAS"
    check_document("loads", j)
    assert "gustfmu loads: linearity on 1 s" in captured.err and "by the realization" in captured.err
    assert "exact spectrum" in (out / "loads.md").read_text()
    assert json.loads((out / "loads.json").read_text())["rho"] == 1.2256
    assert "| lift | N/m |" in (out / "loads.md").read_text()
    for name in ("discrete_gusts", "correlated_lift_M_alpha", "correlated_M_alpha_M_beta"):
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    # a 17 m/s design gust on a 28.6 m/s section: a 31 deg gust angle, beyond the linear aerodynamics
    validity = j["linear_validity"]
    assert validity["gust_angle_max"] == pytest.approx(np.arctan(max(j["discrete"]["U_ds"]) / 28.6), rel=1e-12)
    assert np.degrees(validity["gust_angle_max"]) > 30 and validity["alpha_max"] > 0
    assert "beyond the 10 deg of the linear aerodynamics" in captured.err and "Warning" in (out / "loads.md").read_text()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--altitude", "20000"], "`altitude` = 20000.0 m is out of range: it must be in [0, 18288] m"),
        (["--Fg", "1.5"], "`F_g` = 1.5 is out of range: it must be in (0, 1]"),
        (["--Fg", "0.9", "--Zmo", "9000", "--R1", "0.8", "--R2", "0.7"], "give `F_g` or `Z_mo`, `R1`, `R2`, not both"),
        (["--Zmo", "9000"], "`Z_mo`, `R1` and `R2` go together"),
        (["--H-min", "5"], "the H grid [5, 106.68] m must lie within CS-25.341(a)(3)'s [9.144, 106.68] m"),
        (["--H-points", "1"], "`--H-points` = 1 is out of range: it must be in [2, 1000]"),
        (["--set", "U=40"], "at or above the flutter speed 36.5898 m/s"),  # rho of the ISA
    ],
)
def test_loads_bad_input_is_one_line_and_exit_2(capsys, native_fmu, argv, message):
    assert main(["loads", *argv, "--fmu", str(native_fmu)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


@pytest.mark.parametrize("realized", [True, False])
def test_the_impulse_response_covers_every_matched_excitation(built_fmu, monkeypatch, realized):
    """At omega_beta = 80 the FMU's impulse response decays within 40 s, but the matched excitations
    (the prefilter's L / U) last some 170 s: the realization's cascade reaches them in state space; a
    measured impulse response is measured again over them. Either way every MFT peak equals K (a
    coarse step, 0.1 s, keeps it cheap)."""
    point = flight_point({"omega_beta": 80.0})
    messages: list[str] = []
    if not realized:
        monkeypatch.setitem(IDENTIFICATION_DEFAULTS, "realization_rtol", 0.0)
    with FmuSession(built_fmu, outputs=LOAD_OUTPUTS) as session:
        result = run_loads(point, session, np.linspace(*H_RANGE, 2), 0.1, messages.append)
    assert result.identification["checks"]["realization"]["used"] is realized
    assert any("to cover" in m for m in messages) is not realized
    for y, m in result.mft.items():
        assert m.peak == pytest.approx(m.K, rel=1e-6), y
    assert max(m.t_peak for m in result.mft.values()) > 100.0 > 40.0 == result.identification["duration"]


def test_the_airspeed_as_EAS_or_Mach_on_the_command_line(capsys, native_cache, tmp_path):
    """--EAS gives the flight point of the TAS it converts to (test_flight_point.py checks the
    conversions), the JSON reports all three airspeeds; two airspeeds are one line."""
    from gustfmu_physics.regulations import isa_density

    # at sea level (the ISA's rho, the FMU's frozen one) EAS 28.6 m/s is the FMU's frozen TAS
    fmu = export_native(SectionParameters().replace(rho=isa_density(0.0)), out=tmp_path / "sea.fmu", cache=native_cache,
                        platforms=("linux",))
    argv = ["loads", "--json", "--H-points", "2", "--step", "0.01", "--fmu", str(fmu), "--EAS", "28.6"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    fp = doc["flight_point"]
    assert fp["EAS"] == pytest.approx(28.6, rel=1e-12) and fp["U"] == doc["parameters"]["U"]
    assert fp["Mach"] == pytest.approx(fp["U"] / 340.294, rel=1e-5) and doc["units"]["flight_point"]["EAS"] == "m/s EAS"
    assert main([*argv, "--Mach", "0.1"]) == 2
    assert "give one airspeed, not EAS and Mach" in capsys.readouterr().err


def test_quiet_loads_print_no_progress(capsys, native_fmu):
    """--quiet: the same JSON, no progress line (a warning still comes: the paper's point is beyond 10 deg)."""
    argv = ["loads", "--json", "--H-points", "2", "--step", "0.01", "--set", "rho=1.2256", "--fmu", str(native_fmu)]
    assert main([*argv, "--quiet"]) == 0
    quiet = capsys.readouterr()
    assert main(argv) == 0
    loud = capsys.readouterr()
    assert json.loads(quiet.out) == json.loads(loud.out)
    assert "gustfmu loads:" in loud.err and "gustfmu loads:" not in quiet.err
    assert quiet.err.startswith("gustfmu: warning: the largest gust angle"), quiet.err


def test_a_cases_freeplay_reaches_loads_direct(capsys):
    """--case conner1997 brings its freeplay to `loads --direct` (the native freeplay FMU of the case, without
    --fmu); --set beta_freeplay=0 on top gives the linear section, whose flap moves less at the same gusts."""
    argv = ["loads", "--case", "conner1997", "--set", "U=18", "--direct", "--H-points", "2", "--step", "0.01", "--json"]
    assert main(argv) == 0
    freeplay = json.loads(capsys.readouterr().out)
    assert main([*argv, "--set", "beta_freeplay=0"]) == 0
    linear = json.loads(capsys.readouterr().out)
    assert freeplay["identification"]["fmu"] != linear["identification"]["fmu"]
    beta = [d["discrete"]["outputs"]["beta"]["max"] for d in (freeplay, linear)]
    assert beta[0] > beta[1] > 0, beta
