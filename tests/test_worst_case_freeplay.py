"""The bounded nonlinear worst case (issue 20, item 6): `worst-case --search` on the native freeplay FMU of
the Conner et al. 1997 section, designed on its linear section, within the run budget it announces;
and which FMU a freeplay job gets (gustfmu.fmu_provider)."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest
from fmpy import read_model_description

from gustfmu.cli import main
from gustfmu.configuration import CASES, apply_settings
from gustfmu.fmu_provider import FmuChoice, linear_reference, section_fmus
from gustfmu.native_export import export_native
from gustfmu.worst_case import DESIGN_INTENSITY, MFB_LEVELS, planned_runs, worst_case
from gustfmu_physics.parameters import ModelOptions

CASE = CASES["conner1997"]
DELTA = CASE.beta_freeplay
#: Below the linear flutter speed (24.03 m/s) and above the onset of limit cycles.
PARAMS, _ = apply_settings({**CASE.values, "U": 18.0})
#: Short enough for a quick test: the step and the impulse response given (no search for them).
QUICK = {"dt": 0.01, "duration": 20.0}


@pytest.fixture(scope="module")
def cache(native_cache, tmp_path_factory):
    """A user cache holding the compiled native binary: the linear reference is exported there."""
    root = tmp_path_factory.mktemp("xdg")
    shutil.copytree(native_cache, root / "gustfmu" / "native")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("XDG_CACHE_HOME", str(root))
        yield root


@pytest.fixture(scope="module")
def freeplay_fmu(cache, tmp_path_factory):
    return export_native(PARAMS, ModelOptions(), tmp_path_factory.mktemp("fp") / "fp.fmu", platforms=("linux",),
                         beta_freeplay=DELTA)


@pytest.fixture(scope="module")
def mfb(freeplay_fmu):
    messages: list[str] = []
    result = worst_case(freeplay_fmu, "w_G", ["beta", "M_beta"], search="mfb", progress=messages.append, **QUICK)
    return result, messages


def test_mfb_stays_within_the_runs_it_announced(mfb):
    """The first line states the most runs; the analysis takes no more, and exactly one run per level and
    output for the search, each with its progress line."""
    result, messages = mfb
    announced = int(re.match(r"at most (\d+) FMU runs \(budget 200\)", messages[0]).group(1))
    plan = planned_runs(2, QUICK["dt"], QUICK["duration"], "mfb", reference=True)
    assert announced == plan["total"] == result.planned_runs["total"]
    assert result.runs <= announced and result.search.table["runs"] == plan["search"] == 2 * len(MFB_LEVELS)
    assert sum(m.startswith("mfb run ") for m in messages) == plan["search"]
    assert not result.linear and result.reference.startswith("GustSectionNative-")


def test_mfb_against_the_linear_section(mfb):
    """Measured on the Conner case at 18 m/s (both back-ends alike): at 1 % of U_sigma the gust only
    starts the limit cycle, whose flap amplitude (about 2 delta) owes nothing to the gust: the ratio
    to the linear prediction is about 50. At the design intensity and beyond, the flap's excess over
    the linear response stays the same (about 0.86 delta at 1 and 2 U_sigma: the band shifts the
    flap, it does not scale), so the ratio tends to 1 as 1 / s; the hinge moment, which sees the
    spring only outside the band, comes to 1 from below."""
    result, _ = mfb
    table = result.search.table
    levels = np.array(table["levels"])
    assert levels == pytest.approx(DESIGN_INTENSITY * np.array(MFB_LEVELS)) and max(levels) > 27.4
    beta = table["outputs"]["beta"]
    assert beta["peak"][0] > DELTA and beta["ratio_to_linear"][0] > 10  # a limit cycle, not the gust
    excess = [p - s * beta["linear_K"] for p, s in zip(beta["peak"][-2:], levels[-2:])]
    assert 0.5 * DELTA < excess[0] < DELTA and excess[1] == pytest.approx(excess[0], rel=0.05)
    assert 1.0 < beta["ratio_to_linear"][-1] < beta["ratio_to_linear"][-2] < 1.3
    M_beta = table["outputs"]["M_beta"]["ratio_to_linear"]
    assert 0.9 < M_beta[-2] < M_beta[-1] < 1.0


def test_ssb_against_the_linear_section(freeplay_fmu):
    """Against the linear section's response to the same records (by convolution, no run): at the
    design intensity the limit cycle is small against the turbulence, and the hinge moment's RMS is
    within 5 % of it; at 1 m/s the limit cycle dominates, and the flap's RMS is several times it.
    (Against the stationary sigma a 20 s record from rest is low even for the linear section: the
    prefilter's L / U is 42 s.)"""
    messages: list[str] = []
    options = {"records": 2, "record_length": 20.0, "intensity": DESIGN_INTENSITY}
    result = worst_case(freeplay_fmu, "w_G", ["beta", "M_beta"], search="ssb", search_options=options,
                        progress=messages.append, **QUICK)
    assert result.search.table["runs"] == 2 and sum(m.startswith("ssb record ") for m in messages) == 2
    assert result.runs <= result.planned_runs["total"]
    M_beta = result.search.table["outputs"]["M_beta"]
    assert M_beta["rms_ratio_to_linear_same_records"] == pytest.approx(1.0, abs=0.05)
    assert M_beta["linear_rms_same_records"] < M_beta["linear_rms"]
    weak = worst_case(freeplay_fmu, "w_G", ["beta"], search="ssb", search_options={**options, "intensity": 1.0},
                      **QUICK)
    assert weak.search.table["outputs"]["beta"]["rms_ratio_to_linear_same_records"] > 3


def test_the_human_output_is_a_table(freeplay_fmu, capsys):
    args = ["worst-case", "--fmu", str(freeplay_fmu), "--input", "w_G", "--output", "M_beta", "--dt", "0.01",
            "--duration", "20", "--search", "mfb", "--levels", "1,30"]
    assert main(args) == 0
    out = capsys.readouterr().out.splitlines()
    header = next(i for i, line in enumerate(out) if line.split()[:2] == ["output", "s"])
    rows = [line.split() for line in out[header + 1:]]
    assert [r[0] for r in rows] == ["M_beta", "M_beta"] and [float(r[1]) for r in rows] == [1.0, 30.0]
    assert main([*args, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["search"]["levels"] == [1.0, 30.0] and doc["fmu_runs"] <= doc["planned_runs"]["total"]
    assert float(rows[1][5]) == pytest.approx(doc["search"]["outputs"]["M_beta"]["ratio_to_linear"][1], rel=1e-3)


@pytest.mark.parametrize("extra, match", [
    (["--levels", "1,-2"], "`--levels`"),
    (["--levels", "1,x"], "`--levels`: 'x' is not a number"),
    (["--max-runs", "0"], "--max-runs 0 must be >= 1"),
    (["--max-runs", "20"], "`--max-runs` = 20 is below the"),
    (["--search", "ssb", "--records", "0"], "--records"),
])
def test_bad_search_input_is_one_line(freeplay_fmu, capsys, extra, match):
    args = ["worst-case", "--fmu", str(freeplay_fmu), "--input", "w_G", "--output", "beta", "--dt", "0.01",
            "--duration", "20"]
    search = [] if "--search" in extra else ["--search", "mfb"]
    assert main([*args, *search, *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err and "mfb run" not in err, err


def test_linear_reference_of_each_section_fmu(freeplay_fmu, built_fmu, native_fmu):
    path, start = linear_reference(freeplay_fmu, {})
    constants = {v.name: v.start for v in read_model_description(path).modelVariables}
    assert path != freeplay_fmu and start == {} and float(constants["U"]) == 18.0
    assert "beta_freeplay" not in constants  # the linear native FMU
    assert linear_reference(built_fmu, {"beta_freeplay": 0.01, "U": 18.0}) == (built_fmu, {"beta_freeplay": 0.0,
                                                                                            "U": 18.0})
    assert linear_reference(built_fmu, {}) is None and linear_reference(native_fmu, {}) is None


def test_a_freeplay_job_without_fmu_gets_the_native_freeplay_fmu(cache, built_fmu):
    fmus = section_fmus(FmuChoice(), freeplay=True)
    assert fmus.per_configuration
    path = fmus.section(PARAMS, ModelOptions(), DELTA)
    variables = {v.name: v for v in read_model_description(path).modelVariables}
    assert variables["beta_freeplay"].variability == "constant" and float(variables["U"].start) == 18.0
    assert path == fmus.section(PARAMS, ModelOptions(), DELTA)  # cached
    assert section_fmus(FmuChoice.parse(str(built_fmu)), freeplay=True).section(PARAMS, ModelOptions(), DELTA) == built_fmu


def test_loads_direct_runs_the_native_freeplay_fmu_by_default(cache, capsys):
    argv = ["loads", "--direct", "--set", f"beta_freeplay={DELTA!r}", "--H-points", "2", "--outputs", "beta",
            "--step", "0.005", "--json", *[f"--set={k}={v!r}" for k, v in CASE.values.items()], "--set", "U=18"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["identification"]["fmu"].startswith("GustSectionNative-") and doc["identification"]["direct"]
    assert doc["identification"]["fmu_runs"] <= doc["identification"]["max_runs"]
