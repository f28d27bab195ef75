"""`gustfmu worst-case`: matched filter theory through any FMU, and the searches for nonlinear ones."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from gustfmu.cli import main
from gustfmu.identification import IDENTIFICATION_DEFAULTS, BlackBox, identify
from gustfmu.native_export import export_controller, export_native
from gustfmu.worst_case import DESIGN_INTENSITY, NonlinearFmuError, OutputWorstCase, WorstCaseResult, worst_case, write_worst_case
from gustfmu_contract.section import fmu_start_values
from gustfmu_physics.lti import StateSpace, held_discretisation
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import ModelOptions, SectionParameters
from gustfmu_physics.turbulence import turbulence_response
from gustfmu_physics.vonkarman import sampled_prefilter

OUTPUTS = ("h", "lift", "M_beta")
SETS = {"paper": SectionParameters(), "other": SectionParameters(U=20.0, omega_beta=80.0, a=0.5)}


def _model_K(params: SectionParameters, output: str, dt: float, count: int) -> float:
    """The model-based MFT K of the same sampled cascade, truncated at the same length."""
    section = held_discretisation(build_model(params).select(output, "w_G"), dt)
    prefilter = sampled_prefilter(params.U, dt)
    c = section.series(prefilter).impulse_response(count)[:, 0]
    return float(np.sqrt(np.sum(c * c) / dt))


@pytest.mark.parametrize("backend", ["pythonfmu", "native"])
@pytest.mark.parametrize("name", list(SETS))
def test_black_box_K_equals_the_model_based_K(backend, name, built_fmu, native_cache, tmp_path):
    params = SETS[name]
    if backend == "native":
        fmu, start = export_native(params, out=tmp_path / "n.fmu", cache=native_cache, platforms=("linux",)), {}
    else:
        fmu, start = built_fmu, fmu_start_values(params, ModelOptions())
    result = worst_case(fmu, "w_G", OUTPUTS, start, dt=5e-3, duration=320.0)
    assert result.linear and result.checks["linearity"]["scaling"] < 1e-12
    for y in OUTPUTS:
        o = result.outputs[y]
        count = int(round(o.t_peak / result.dt))
        assert o.K == pytest.approx(_model_K(params, y, result.dt, count), rel=1e-6)
        assert o.peak == pytest.approx(o.K, rel=1e-9)


def test_default_step_follows_the_response(native_fmu):
    """At the step it chooses, A_bar is within 0.3 % of the continuous A_bar for every output."""
    model = build_model()
    result = worst_case(native_fmu, "w_G", model.output_names)
    A_bar = turbulence_response(model.params).A_bar
    assert result.dt < 0.01 and result.checks["step"]["estimated_sigma_error"] < 5e-4
    for y in model.output_names:
        assert result.outputs[y].A_bar == pytest.approx(A_bar[y], rel=3e-3), y
    assert result.runs <= 20 + len(model.output_names) - 1  # at most 20 runs for one output, one more per output


def test_the_identification_uses_a_checked_realization_or_measures(native_fmu, monkeypatch):
    """The identification's impulse responses are its realization's (6 FMU runs: 4 for linearity, the
    realization's record and its check at the final step) and equal the FMU's to 1e-10; where the check
    fails they are measured (2 more runs: at the step and twice it), as the FMU gives them."""
    with BlackBox(native_fmu, "w_G", OUTPUTS, {}) as box:
        realized = identify(box, dt=5e-3, duration=20.0)
        assert realized.checks["realization"]["used"] and box.runs == 6
        assert realized.checks["realization"]["check"]["error"] <= 1e-10
        monkeypatch.setitem(IDENTIFICATION_DEFAULTS, "realization_rtol", 0.0)
        measured = identify(box, dt=5e-3, duration=20.0)
        assert not measured.checks["realization"]["used"] and measured.realization is None and box.runs == 6 + 8
    scale = np.max(np.abs(measured.g), axis=0)
    assert np.max(np.abs(realized.g - measured.g) / scale) <= 1e-10
    assert np.max(np.abs(realized.g_coarse - measured.g_coarse) / scale) <= 1e-10


def test_freeplay_fails_the_linearity_check_and_mfb_runs(built_fmu, tmp_path, capsys):
    args = ["worst-case", "--fmu", str(built_fmu), "--input", "w_G", "--output", "beta,M_beta", "--set",
            "beta_freeplay=0.002", "--dt", "5e-3", "--duration", "20"]
    assert main([*args[:-1], "5"]) == 2
    err = capsys.readouterr().err
    assert "is not linear" in err and "--search mfb or --search ssb" in err
    with pytest.raises(NonlinearFmuError):
        worst_case(built_fmu, "w_G", ["beta"], {"beta_freeplay": 0.002}, dt=5e-3, duration=5.0)
    # identified far beyond the band (a pulse of 1e4 m/s over one step), the design is the linear
    # section's; the nonlinear response tends to it as the intensity grows past the band
    assert main([*args, "--search", "mfb", "--levels", "0.1,1,100", "--amplitude", "1e4", "--json",
                 "--out", str(tmp_path)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["linear"] is False and doc["search"]["method"] == "mfb"
    ratios = doc["search"]["outputs"]["beta"]["ratio_to_linear"]
    assert len(ratios) == 3 and all(r > 0 for r in ratios)
    assert abs(ratios[2] - 1.0) < 0.05 and abs(ratios[0] - 1.0) > abs(ratios[2] - 1.0)
    assert (tmp_path / "gust_beta.csv").read_text().startswith("time,excitation,w_G\n")


def test_ssb_statistics(built_fmu):
    result = worst_case(built_fmu, "w_G", ["M_beta"], {"beta_freeplay": 0.001}, dt=5e-3, duration=20.0,
                        search="ssb", search_options={"records": 2, "record_length": 5.0, "intensity": 2.0})
    stats = result.search.table["outputs"]["M_beta"]
    assert stats["largest_peak"] >= stats["percentile_99"] > 0 and stats["peak_to_rms"] > 1
    assert set(stats) >= {"linear_rms", "rms_ratio_to_linear", "peak_ratio_to_linear_mft"}


def test_ssb_records_have_the_design_intensity_unless_told(built_fmu, capsys):
    """As mfb's levels (the default was 1 m/s, inside the freeplay band of most sections)."""
    args = ["worst-case", "--fmu", str(built_fmu), "--input", "w_G", "--output", "M_beta", "--set",
            "beta_freeplay=0.001", "--dt", "5e-3", "--duration", "20", "--search", "ssb", "--records", "1",
            "--record-length", "2", "--json"]
    for extra, intensity in (([], DESIGN_INTENSITY), (["--intensity", "3"], 3.0)):
        assert main([*args, *extra]) == 0
        table = json.loads(capsys.readouterr().out)["search"]
        assert table["intensity"] == intensity and table["records"] == 1 and table["seed"] == 0
    assert DESIGN_INTENSITY == pytest.approx(27.43, abs=0.005)


def test_an_fmu_without_U_needs_the_airspeed(tmp_path, native_cache):
    gain = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[2.0]]), ("h_ddot",), ("beta_c",))
    fmu = export_controller(gain, tmp_path / "g.fmu", native_cache, platforms=("linux",))
    with pytest.raises(ValueError, match="--U"):
        worst_case(fmu, "h_ddot", ["beta_c"], dt=0.01, duration=5.0)
    result = worst_case(fmu, "h_ddot", ["beta_c"], U=30.0, dt=0.01, duration=5.0)  # a static gain: a pulse
    # measured again over the matched excitation (the prefilter's L / U), which it must reach
    assert result.impulse_response_length * result.dt >= result.outputs["beta_c"].t_peak > 5.0
    assert result.outputs["beta_c"].peak == pytest.approx(result.outputs["beta_c"].K, rel=1e-9)


@pytest.mark.parametrize("kwargs, match", [
    ({"input": "gust"}, "`--input` 'gust' is not a Real input"),
    ({"outputs": ["nothing"]}, "`--output` 'nothing' is not a Real output"),
    ({"amplitude": -1.0}, "`--amplitude`"),
    ({"dt": float("inf")}, "`--dt`"),
])
def test_bad_input_is_named(native_fmu, kwargs, match):
    args = {"input": "w_G", "outputs": ["h"], "dt": 0.01, "duration": 5.0} | kwargs
    with pytest.raises(ValueError, match=match):
        worst_case(native_fmu, args.pop("input"), args.pop("outputs"), **args)


def test_output_names_cannot_leave_the_folder_or_make_folders(tmp_path):
    """An FMU's output names as `../` paths, with `/`, or the same but for a character: each is
    one file directly in the folder, and nothing is written beside it."""
    names = ["../../escaped", "a/b", "a.b", "a%2Eb", "der(h)"]
    gust = np.array([0.0, 0.5, 1.0])
    outputs = {y: OutputWorstCase(1.0, 2.0, 2.0, 0.1, np.float64(3.0) * gust, gust, gust) for y in names}
    result = WorstCaseResult(True, 0.01, 1.0, 3, 20.0, outputs, {}, 1, 3)
    folder = tmp_path / "box" / "out"
    paths = write_worst_case(result, "w_G", folder)
    assert len({p.name for p in paths}) == len(names) + 1 and all(p.parent == folder for p in paths)
    assert sorted(q.name for q in (tmp_path / "box").rglob("*")) == sorted(["out", *(p.name for p in paths)])
    for path in paths[1:]:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        assert rows[0] == ["time", "excitation", "w_G"]
        assert [[float(v) for v in r] for r in rows[1:]] == [[0.0, 0.0, 0.0], [0.01, 1.5, 0.5], [0.02, 3.0, 1.0]]


def test_a_failed_self_check_is_one_line_and_exit_1(native_fmu, capsys, monkeypatch):
    """An FMU's peak that is not the designed K (here: a tolerance no peak can meet) stops the
    command in one line, exit 1, no traceback."""
    import gustfmu.worst_case
    from gustfmu.cli import main

    monkeypatch.setitem(gustfmu.worst_case.WORST_CASE_DEFAULTS, "peak_rtol", -1.0)
    assert main(["worst-case", "--fmu", str(native_fmu), "--input", "w_G", "--output", "h", "--dt", "0.01",
                 "--duration", "20", "--json"]) == 1
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("gustfmu: self-check failed: the FMU's peak differs from the designed K") and "Traceback" not in err
