"""Design gust loads (``gustfmu loads``): discrete gusts, continuous turbulence and MFT correlated
loads through the FMU, against fine-step references, three ways of A_bar, and the correlations."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gustfmu.cli import main
from gustfmu.fmu_run import FmuSession
from gustfmu.loads import LOAD_OUTPUTS, flight_point, run_loads
from gustfmu.native_export import export_native
from gustfmu.matched_filter import sigma_frequency, sigma_impulse
from gustfmu_physics.discrete_gust import one_minus_cosine
from gustfmu_physics.lti import first_order_hold_response
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import GustParameters
from gustfmu_physics.regulations import H_RANGE, turbulence_intensity
from gustfmu_physics.vonkarman import von_karman_prefilter

STEP = 1e-3


@pytest.fixture(scope="module")
def point():
    return flight_point({})


@pytest.fixture(scope="module")
def result(point, native_cache, tmp_path_factory):
    """The loads of the paper's section at sea level (rho of the ISA) through the native FMU of that point."""
    fmu = export_native(point.params, out=tmp_path_factory.mktemp("loads") / "point.fmu", cache=native_cache,
                        platforms=("linux",))
    with FmuSession(fmu, outputs=LOAD_OUTPUTS) as session:
        return run_loads(point, session, np.linspace(*H_RANGE, 8), STEP)


def test_flight_point_follows_the_altitude(point):
    assert point.params.rho == pytest.approx(1.225, rel=1e-6) and point.F_g == 1.0
    assert flight_point({"rho": 1.2256}).params.rho == 1.2256  # set by the user: kept
    high = flight_point({}, altitude=6000.0, Z_mo=12000.0, R1=0.8, R2=0.7)
    assert high.params.rho == pytest.approx(0.65970, rel=1e-4) and 0.7778 < high.F_g < 1.0  # ICAO table
    U_ref = (44 - (6000 - 4572) / (18288 - 4572) * (44 - 20.86)) * 0.3048  # EAS, CS-25.341(a)(5)
    assert high.U_ds(106.68) == pytest.approx(high.F_g * U_ref * (1.225 / high.params.rho) ** 0.5, rel=1e-6)  # TAS
    with pytest.raises(ValueError, match="give `F_g` or `Z_mo`, `R1`, `R2`, not both"):
        flight_point({}, F_g=0.9, Z_mo=1000.0)


def test_refinement_finds_the_grids_extreme_or_better(result):
    d = result.discrete
    for y in LOAD_OUTPUTS:
        assert d.maximum[y].value >= d.grid_max[y].max() and d.minimum[y].value <= d.grid_min[y].min(), y
        assert H_RANGE[0] <= d.maximum[y].H <= H_RANGE[1]
        # a linear section: the gust of the other sign mirrors the extreme
        assert d.minimum[y].value == pytest.approx(-d.maximum[y].value, rel=1e-9)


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


def test_the_accelerometers_maximum_converges_with_the_step(result, point, native_cache, tmp_path):
    """h_ddot has direct feedthrough of the gust: sampled at the end of a step it sees the gust's
    average over that step, a first-order lag (1.9e-3 at 1 ms, at its critical H = 9.144 m). At a
    quarter of the step it is within 1e-3 of the continuous response."""
    from gustfmu.loads import discrete_gust_loads

    coarse = result.discrete.maximum["h_ddot"]
    reference = _fine_reference(point, "h_ddot", coarse.H, STEP / 40)
    assert abs(coarse.value / reference - 1) < 3e-3
    fmu = export_native(point.params, out=tmp_path / "point.fmu", cache=native_cache, platforms=("linux",))
    with FmuSession(fmu, outputs=LOAD_OUTPUTS) as session:
        fine = discrete_gust_loads(point, session, np.array([H_RANGE[0], H_RANGE[0] + 2.0]), STEP / 4, refine=False)
    assert fine.maximum["h_ddot"].H == H_RANGE[0]
    assert fine.maximum["h_ddot"].value == pytest.approx(reference, rel=1e-3)


def test_A_bar_three_ways_and_the_exact_spectrum(result, point):
    section = build_model(point.params).select(inputs="w_G")
    system = section.series(von_karman_prefilter(GustParameters(sigma_g=1.0), point.params.U))
    c = result.continuous
    for y in LOAD_OUTPUTS:
        one = system.select(y)
        assert sigma_impulse(one) == pytest.approx(c.A_bar[y], rel=1e-5), y  # trapezoids: 2.5e-6 for h_ddot
        assert sigma_frequency(one) == pytest.approx(c.A_bar[y], rel=1e-6), y
        # the rational prefilter (eq 36, spectrum ~ omega^-2) understates the exact one (~ omega^-5/3)
        assert c.A_bar_exact_spectrum[y] > c.A_bar[y], y
        if y not in ("beta", "h_ddot"):
            assert c.A_bar_exact_spectrum[y] == pytest.approx(c.A_bar[y], rel=0.03), y
    # the flap-pitch mode at 130 rad/s (omega L / U ~ 3500) is where the fit is far below the spectrum:
    # measured +35 % for beta, +105 % for h_ddot
    assert 1.2 < c.A_bar_exact_spectrum["beta"] / c.A_bar["beta"] < 1.5
    assert 1.8 < c.A_bar_exact_spectrum["h_ddot"] / c.A_bar["h_ddot"] < 2.3
    assert c.U_sigma == pytest.approx(turbulence_intensity(0.0, 1.0)) and c.design["lift"] == c.U_sigma * c.A_bar["lift"]
    assert c.N0["h"] is not None and c.N0["h"] > 0
    assert all(c.N0[y] is None for y in ("h_ddot", "lift", "M_alpha", "M_beta"))  # direct feedthrough of the gust


def test_mft_correlated_loads_recover_the_correlations(result):
    """z(t_peak) / y_peak -> rho_yz A_bar_z / A_bar_y: the correlation read off the FMU's MFT runs
    (0.9999 of the energy, 1 ms steps) equals the Lyapunov one to 1e-3 for every pair."""
    c = result.continuous
    worst = 0.0
    for y in LOAD_OUTPUTS:
        m = result.mft[y]
        assert m.peak == pytest.approx(m.K, rel=1e-2) and m.K == pytest.approx(c.A_bar[y], rel=1e-3)
        for z in LOAD_OUTPUTS:
            rho = m.correlated[z] / m.peak * c.A_bar[y] / c.A_bar[z]
            worst = max(worst, abs(rho - c.correlation[y][z]))
    assert worst <= 1e-3  # measured: 3.3e-4, (beta, h_ddot)


def test_loads_command_json_and_files(tmp_path, capsys, native_fmu):
    out = tmp_path / "loads"
    argv = ["loads", "--json", "--H-points", "3", "--set", "rho=1.2256", "--fmu", str(native_fmu), "--out", str(out)]
    assert main(argv) == 0  # rho set to the native FMU's frozen value
    captured = capsys.readouterr()
    j = json.loads(captured.out)
    assert {"discrete", "continuous", "mft", "altitude", "rho", "Fg", "parameters"} <= set(j)
    assert set(j["discrete"]) >= {"H", "U_ds", "outputs"} and len(j["discrete"]["H"]) == 3
    assert set(j["discrete"]["outputs"]["lift"]) >= {"max", "H_max", "min", "H_min"}
    assert set(j["continuous"]) >= {"U_sigma", "A_bar", "N0", "design", "correlation"}
    assert j["continuous"]["N0"]["lift"] is None and set(j["mft"]["lift"]) >= {"peak", "K", "correlated"}
    assert "gustfmu loads: discrete gusts: H 1/3" in captured.err
    assert json.loads((out / "loads.json").read_text())["rho"] == 1.2256
    assert "| lift | N/m |" in (out / "loads.md").read_text()
    for name in ("discrete_gusts", "correlated_lift_M_alpha", "correlated_M_alpha_M_beta"):
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG"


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


def test_a_set_density_converts_the_gust_with_it():
    """EAS to TAS with the density the aerodynamics use: set rho = 0.4 at sea level and U_ds (TAS)
    grows by sqrt(1.225 / 0.4), as the ISA gives it at the altitude of that density."""
    from gustfmu_physics.regulations import design_gust_velocity

    point = flight_point({"rho": 0.4})
    assert point.U_ds(106.68) == pytest.approx(design_gust_velocity(106.68, 0.0, 1.0) * (1.225 / 0.4) ** 0.5, rel=1e-6)
