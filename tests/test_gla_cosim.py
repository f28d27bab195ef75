"""Gust-load alleviation in co-simulation: controller files, controller FMUs, the two masters
(fmpy and libcosim from the SSP file) against the exact sampled-data loop, and `gustfmu gla`."""

from __future__ import annotations

import json

import numpy as np
import pytest
from fmpy.ssp.ssd import read_ssd
from fmpy.validation import validate_fmu

from gustfmu.cli import main
from gustfmu.controller_file import ControllerFileError, read_controller, write_controller
from gustfmu.cosim import Component, cosimulate, cosimulate_libcosim, write_ssp
from gustfmu.fmu_run import FmuSession
from gustfmu.native_export import export_controller
from gustfmu_physics.gla import design_lqg, jacobi_loop
from gustfmu_physics.lti import StateSpace, held_discretisation
from gustfmu_physics.model import build_model
from tests.helpers import check_document

GAIN = StateSpace(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), np.array([[-0.002, 0.03]]),
                  ("h_ddot", "alpha_dot"), ("beta_c",))


@pytest.fixture(scope="module")
def designed():
    return design_lqg().controller


@pytest.fixture(scope="module")
def controller_fmus(tmp_path_factory, designed, native_cache):
    folder = tmp_path_factory.mktemp("controllers")
    return {name: export_controller(c, folder / f"{name}.fmu", native_cache, platforms=("linux",))
            for name, c in (("designed", designed), ("gain", GAIN))}


def _gust(count: int) -> np.ndarray:
    rng = np.random.default_rng(7)
    return np.convolve(rng.standard_normal(count), np.ones(40) / 40, "same")


def _deviation(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> float:
    return max(float(np.max(np.abs(a[n] - b[n])) / np.max(np.abs(b[n]))) for n in b)


@pytest.mark.parametrize("text, match", [
    ("{", "not valid JSON"),
    ('{"inputs": ["h"], "outputs": ["beta_c"], "A": [], "B": [], "C": []}', "missing field\\(s\\) D"),
    ('{"inputs": ["speed"], "outputs": ["beta_c"], "A": [], "B": [], "C": [], "D": [[1]]}', "`inputs` names 'speed'"),
    ('{"inputs": ["h"], "outputs": ["beta"], "A": [], "B": [], "C": [], "D": [[1]]}', "`outputs`"),
    ('{"inputs": ["h"], "outputs": ["beta_c"], "A": [[0]], "B": [[1], [2]], "C": [[1]], "D": [[0]]}', "`B` must be 1 x 1"),
    ('{"inputs": ["h"], "outputs": ["beta_c"], "A": [], "B": [], "C": [], "D": [[1, 2]]}', "`D` must be 1 x 1"),
    ('{"inputs": ["h"], "outputs": ["beta_c"], "A": [], "B": [], "C": [], "D": [["x"]]}', "`D\\[0\\]\\[0\\]`"),
    ('{"inputs": ["h"], "outputs": ["beta_c"], "A": [], "B": [], "C": [], "D": [[1]], "K": 1}', "unknown field"),
])
def test_controller_file_errors_name_the_field(tmp_path, text, match):
    path = tmp_path / "c.json"
    path.write_text(text)
    with pytest.raises(ControllerFileError, match=match) as info:
        read_controller(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)


def test_controller_file_round_trip_is_exact(tmp_path, designed):
    back = read_controller(write_controller(tmp_path / "c.json", designed))
    for name in "ABCD":
        np.testing.assert_array_equal(getattr(back, name), getattr(designed, name))
    assert back.input_names == designed.input_names


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_controller_fmu_is_valid_and_exact(tmp_path, designed, native_cache, fmi_version):
    fmu = export_controller(designed, tmp_path / "c.fmu", native_cache, fmi_version, ("linux",))
    assert validate_fmu(str(fmu)) == []
    y = np.column_stack([_gust(500), 0.1 * _gust(500)[::-1]])
    with FmuSession(fmu, outputs=("beta_c",)) as session:
        out = session.simulate({"h_ddot": y[:, 0], "alpha_dot": y[:, 1]}, 1e-3).outputs["beta_c"]
    exact = held_discretisation(designed, 1e-3).simulate(y)[:, 0]
    np.testing.assert_allclose(out[1:], exact, rtol=0, atol=1e-11 * np.max(np.abs(exact)))


def test_static_gain_fmu_has_live_feedthrough(controller_fmus):
    with FmuSession(controller_fmus["gain"], outputs=("beta_c",)) as session:
        session.initialize()
        session.set_inputs({"h_ddot": 2.0, "alpha_dot": -1.0})
        assert session.outputs() == [pytest.approx(-0.002 * 2.0 - 0.03)]


@pytest.mark.parametrize("section", ["pythonfmu", "native"])
@pytest.mark.parametrize("controller", ["designed", "gain"])
def test_cosimulation_equals_the_sampled_data_loop(tmp_path, section, controller, built_fmu, native_fmu,
                                                   controller_fmus, designed):
    dt, count = 2e-3, 1500
    components = [Component("section", built_fmu if section == "pythonfmu" else native_fmu, {}),
                  Component("controller", controller_fmus[controller], {})]
    model = build_model()
    loop = jacobi_loop([model, designed if controller == "designed" else GAIN], dt)
    w = _gust(count)
    exact = {n: v for n, v in zip(loop.output_names, loop.simulate(w).T)}
    fmpy_run = {n: v[1:] for n, v in cosimulate(components, {"w_G": w}, dt).outputs.items()}
    ssp = write_ssp(tmp_path / "gla.ssp", components, dt, count * dt)
    read_ssd(str(ssp), validate=True)  # the SSP 1.0 schema
    lib = cosimulate_libcosim(ssp, {"w_G": ("section", w)}, dt,
                              {"section": list(model.output_names), "controller": ["beta_c"]}).outputs
    lib = {n: v[1:] for n, v in lib.items()}
    assert _deviation(fmpy_run, exact) < 1e-10
    assert _deviation(lib, exact) < 1e-10
    assert _deviation(fmpy_run, lib) < 1e-12
    assert np.max(np.abs(exact["beta_c"])) > 1e-4  # the loop is closed


def test_gla_command_reports_open_against_closed(tmp_path, capsys, native_fmu, designed):
    ctrl = write_controller(tmp_path / "c.json", designed)
    code = main(["gla", "--controller", str(ctrl), "--fmu", str(native_fmu), "--set", "rho=1.2256", "--json", "--dt", "5e-3",
                 "--energy-fraction", "0.99", "--H-points", "4", "--out", str(tmp_path / "out")])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0
    assert set(doc) >= {"open", "closed", "cosim", "controller"}
    assert doc["open"]["flutter_speed"] == pytest.approx(36.5886, abs=1e-3)
    assert doc["closed"]["flutter_speed"] == pytest.approx(49.57, abs=0.01)
    for y in ("lift", "M_alpha"):
        assert doc["closed"]["A_bar"][y] < doc["open"]["A_bar"][y]
        for loop in ("open", "closed"):  # run_gla's own check: the co-simulated peak is K to 1e-9
            assert doc[loop]["mft_peak"][y] == pytest.approx(doc[loop]["mft_K"][y], rel=1e-9)
    assert doc["cosim"]["fmpy_vs_exact"] < 1e-10 and doc["cosim"]["libcosim_vs_exact"] < 1e-10
    assert doc["cosim"]["fmpy_vs_libcosim"] < 1e-12
    assert [row["dt"] for row in doc["convergence"]] == [5e-3, 2.5e-3, 1.25e-3]
    check_document("gla", doc)
    assert {p.name for p in (tmp_path / "out").iterdir()} >= {"gla.json", "gla.md", "gla_bars.png", "gla.ssp",
                                                               "GustController.fmu", "gla_mft_M_alpha.png"}


def test_gla_reports_a_destabilising_controller(tmp_path, capsys, native_fmu):
    bad = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[5.0]]), ("alpha",), ("beta_c",))
    ctrl = write_controller(tmp_path / "bad.json", bad)
    code = main(["gla", "--controller", str(ctrl), "--fmu", str(native_fmu), "--set", "rho=1.2256", "--H-points", "2"])
    out = capsys.readouterr().out
    assert code == 1 and "UNSTABLE" in out and "eigenvalue" in out


def test_gla_above_the_open_loops_flutter_speed_reports_the_closed_loop(tmp_path, capsys, built_fmu, designed):
    """U = 40 m/s: the section flutters (36.6 m/s), the designed loop does not (49.6 m/s); the text
    and gla.md give the closed loop's values beside '-' for the open loop's."""
    ctrl = write_controller(tmp_path / "c.json", designed)
    code = main(["gla", "--controller", str(ctrl), "--fmu", str(built_fmu), "--set", "U=40", "--H-points", "2",
                 "--energy-fraction", "0.99", "--no-libcosim", "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert code == 0 and "the open loop is UNSTABLE: eigenvalue" in out
    lift = next(line.split() for line in out.splitlines() if line.strip().startswith("lift"))
    assert lift[1] == "-" and float(lift[2]) > 0 and lift[3:5] == ["-", "-"] and float(lift[5]) > 0
    assert "**The open loop is unstable at this flight point**" in (tmp_path / "out" / "gla.md").read_text()


def test_design_and_export_commands(tmp_path, capsys):
    assert main(["design-gla", "-o", str(tmp_path / "c.json"), "--weight", "M_beta=0.5"]) == 0
    c = read_controller(tmp_path / "c.json")
    written = json.loads((tmp_path / "c.json").read_text())
    assert written["design"]["weights"]["M_beta"] == 0.5 and written["units"]["outputs"]["h_ddot"] == "m/s2"
    check_document("controller", written)
    assert main(["export-controller", str(tmp_path / "c.json"), "-o", str(tmp_path / "c.fmu"), "--no-windows",
                 "--fmi-version", "3"]) == 0
    assert validate_fmu(str(tmp_path / "c.fmu")) == [] and c.n_states == 15
    assert main(["design-gla", "-o", str(tmp_path / "d.json"), "--weight", "lift=-1"]) == 2
    assert "`--weight lift` = -1.0 is out of range: it must be in [0, 1e+09]" in capsys.readouterr().err


def test_an_unstable_loop_carries_no_reductions(tmp_path, capsys, native_fmu):
    """beta_c = -0.02 beta_dot: stable in continuous time, unstable as sampled at 5 ms (the Jacobi
    master's one-step delay; spectral radius 1.05). Its A_bar exists, but no reduction may show."""
    rate = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[-0.02]]), ("beta_dot",),
                      ("beta_c",))
    ctrl = write_controller(tmp_path / "rate.json", rate)
    assert main(["gla", "--controller", str(ctrl), "--fmu", str(native_fmu), "--set", "rho=1.2256", "--json",
                 "--H-points", "2"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["closed"]["stable"] is False and "spectral radius" in doc["closed"]["unstable_mode"]
    assert doc["reduction_percent"] is None and "closed loop is unstable" in doc["reduction_note"]
    assert doc["closed"]["A_bar"] is None and doc["closed"]["discrete_max"] is None
    assert doc["open"]["A_bar"]["lift"] > 0  # the open loop's results stand
    assert doc["units"]["outputs"] == {"lift": "N/m", "M_alpha": "N.m/m", "M_beta": "N.m/m", "beta": "rad", "beta_c": "rad"}
    assert doc["flight_point"]["F_g"] == doc["F_g"] == 1.0 and doc["units"]["flight_point"]["EAS"] == "m/s EAS"


def test_the_flap_is_checked_against_its_actuator(tmp_path, capsys, native_fmu, designed):
    ctrl = write_controller(tmp_path / "c.json", designed)
    argv = ["gla", "--controller", str(ctrl), "--fmu", str(native_fmu), "--set", "rho=1.2256", "--json", "--H-points", "3",
            "--energy-fraction", "0.99", "--no-libcosim"]
    assert main([*argv, "--beta-limit", "1e-4", "--beta-rate-limit", "1e3"]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    a = doc["actuator"]["closed"]
    assert a["beta"]["largest"] == doc["closed"]["beta_max"] > 1e-4 and a["beta"]["exceeded"] is True
    assert 0 < a["beta_rate"]["largest"] < 1e3 and a["beta_rate"]["exceeded"] is False
    assert "beyond the limit 0.0001 rad (--beta-limit)" in captured.err
    assert len([w for w in doc["warnings"] if "--beta" in w]) == 1
    # the paper's point: a 17 m/s design gust on a 28.6 m/s section is a 31 deg gust angle
    validity = doc["open"]["linear_validity"]
    from gustfmu_physics.regulations import H_RANGE, design_gust_velocity

    U_ds = design_gust_velocity(H_RANGE[1], 0.0, 1.0)  # the longest gust's, the largest
    assert validity["gust_angle_max"] == pytest.approx(np.arctan(U_ds / 28.6), rel=1e-3)
    assert np.degrees(validity["gust_angle_max"]) > 30 and validity["warning"] in " ".join(doc["warnings"])
    assert "beyond the 10 deg of the linear aerodynamics" in captured.err
    assert main([*argv, "--beta-limit", "0"]) == 2
