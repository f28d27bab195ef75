"""The reports (gustfmu.loads_report, .gla_report, .sweep_report, .lco_report): they present a result
and compute nothing new, so every number in their tables is the result's, and every file they
name is written. (The reports through the commands: test_loads.py, test_gla_cosim.py, test_lco.py.)"""

from __future__ import annotations

import json

import numpy as np
import pytest

from gustfmu.fmu_run import FmuSession
from gustfmu.gla_report import cell
from gustfmu.lco import LcoPoint, LcoResult
from gustfmu.lco_report import write_lco
from gustfmu.loads import LOAD_OUTPUTS, run_loads
from gustfmu.loads_report import UNITS, loads_markdown, write_loads
from gustfmu.sweep_report import envelope_files, sweep_envelope, write_envelope
from gustfmu_physics.flight_point import flight_point
from gustfmu_physics.parameters import SectionParameters
from gustfmu_physics.regulations import H_RANGE


# ------------------------------------------------------------------ loads
@pytest.fixture(scope="module")
def loads(native_fmu):
    """The loads of the paper's point (rho set to the native FMU's frozen value): three H, 10 ms steps."""
    with FmuSession(native_fmu, outputs=LOAD_OUTPUTS) as session:
        return run_loads(flight_point({"rho": 1.2256}), session, np.linspace(*H_RANGE, 3), 0.01)


def test_the_loads_tables_are_the_result_s_numbers(loads):
    md = loads_markdown(loads)
    d, c, m = loads.discrete, loads.continuous, loads.mft
    for y in LOAD_OUTPUTS:
        high, low = d.maximum[y], d.minimum[y]
        unit = UNITS[y]
        assert (f"| {y} | {unit} | {high.value:.6g} | {high.H:.3f} | {high.time:.4f} | {low.value:.6g} | "
                f"{low.H:.3f} | {low.time:.4f} |") in md
        n0 = "-" if c.N0[y] is None else f"{c.N0[y]:.4g}"
        assert f"| {y} | {unit} | {c.A_bar[y]:.6g} | {c.A_bar_exact_spectrum[y]:.6g} | {n0} | {c.design[y]:.6g} |" in md
        assert f"| {y} | {m[y].peak:.6g} | {m[y].K:.6g} | {m[y].t_peak:.3f} |" in md
    assert f"rho {loads.point.params.rho:.6g} kg/m3" in md and "**Warning:** the largest gust angle" in md
    assert md.endswith("Figures: `discrete_gusts.png` (extremes against H), `correlated_lift_M_alpha.png`, "
                       "`correlated_M_alpha_M_beta.png` (correlated-load planes).\n")


def test_the_loads_files_are_the_json_the_markdown_and_the_figures_it_names(loads, tmp_path):
    paths = write_loads(loads, tmp_path / "out")
    assert [p.name for p in paths] == ["loads.json", "loads.md", "discrete_gusts.png", "correlated_lift_M_alpha.png",
                                       "correlated_M_alpha_M_beta.png"]
    assert json.loads(paths[0].read_text()) == json.loads(json.dumps(loads.to_json()))
    assert paths[1].read_text() == loads_markdown(loads)
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in paths[2:])


# ------------------------------------------------------------------ gla
def test_a_gla_cell_is_the_value_or_a_dash_of_the_same_width():
    """An unstable loop has no values: its cells are a dash as wide as a number would be."""
    assert cell({"lift": 12.3456}, "lift", "8.2f") == "   12.35"
    assert cell({"lift": 12.3456}, "M_beta", "8.2f") == "       -"
    assert cell({}, "lift", ".3g") == "-"


# ------------------------------------------------------------------ sweep
def _sweep_row(case_id: str, scale: float) -> dict:
    """A sweep's row of an analysed case: every design value ``scale``, every discrete maximum ``10 - scale``."""
    r = {"case_id": case_id, "status": "ok", "U": scale, "U_sigma": 2.0,
         "mft_M_alpha_at_lift_peak": 0.5 * scale, "mft_lift_at_M_alpha_peak": 0.25 * scale}
    for y in LOAD_OUTPUTS:
        r.update({f"design_{y}": scale, f"discrete_max_{y}": 10 - scale, f"mft_peak_{y}": scale})
    return r


#: Two analysed cases and a failed one.
SWEEP_ROWS = [_sweep_row("a", 1.0), _sweep_row("b", 3.0), {"case_id": "x", "status": "error", "error": "flutter"}]


def test_envelope_names_the_cases_of_the_maxima():
    env = sweep_envelope(SWEEP_ROWS, ["U"])
    assert env.design["lift"].case_id == "b" and env.design["lift"].value == 3.0
    assert env.discrete["M_alpha"].case_id == "a" and env.discrete["M_alpha"].value == 9.0
    assert len(env.points) == 8 and [r["case_id"] for r in env.failed] == ["x"]
    # case b's points at the design level, both signs: (2*3, 2*1.5), (2*0.75, 2*3); the hull passes through them
    hull = {tuple(p) for p in env.hull}
    assert {(6.0, 3.0), (1.5, 6.0), (-6.0, -3.0), (-1.5, -6.0)} <= hull and np.allclose(env.hull[0], env.hull[-1])


def test_the_envelope_files_are_the_ones_it_names(tmp_path):
    """envelope.md's table holds the largest values and their cases, the failed cases and the figures
    written; an input that is constant over the cases has no figure."""
    paths = write_envelope(SWEEP_ROWS, ["U"], tmp_path)
    assert [p.name for p in paths] == envelope_files(["U"]) == ["envelope.md", "envelope_U.png",
                                                                "envelope_lift_M_alpha.png"]
    md = paths[0].read_text()
    assert "3 cases over `U`: 2 analysed, 1 failed." in md and "| x | flutter |" in md
    assert "| lift | N/m | 3 | b | 9 | a |" in md and "| M_beta | N.m/m | 3 | b | 9 | a |" in md
    assert md.endswith("Figures: `envelope_U.png`, `envelope_lift_M_alpha.png`.\n")
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in paths[1:])
    constant = [_sweep_row("a", 1.0), {**_sweep_row("b", 3.0), "U": 1.0}]
    assert [p.name for p in write_envelope(constant, ["U"], tmp_path)] == ["envelope.md", "envelope_lift_M_alpha.png"]


# ------------------------------------------------------------------ lco
def _lco_point(U: float, kind: str, amplitude: float) -> LcoPoint:
    """A point of an upward sweep whose last window is a 5 Hz oscillation of ``beta`` of ``amplitude``."""
    t = np.linspace(0.0, 1.0, 201)
    beta = amplitude * np.sin(10 * np.pi * t)
    history = {"time": t, "h": 1e-3 * beta, "alpha": 0.1 * beta, "beta": beta,
               "beta_dot": 10 * np.pi * amplitude * np.cos(10 * np.pi * t)}
    return LcoPoint(U, "up", kind, {"h": 1e-3 * amplitude, "alpha": 0.1 * amplitude, "beta": amplitude},
                    {"h": 0.0, "alpha": 0.0, "beta": 0.0}, None if kind == "decay" else 5.0, 1, 1.0, 1000, history)


def test_the_lco_files_are_the_json_the_diagram_and_one_history_per_kind(tmp_path):
    result = LcoResult("conner1997", 0.037, SectionParameters(), 23.9,
                       [_lco_point(5.0, "decay", 1e-4), _lco_point(10.0, "lco_symmetric", 0.04),
                        _lco_point(12.0, "lco_symmetric", 0.05)], [], 3, 3000, 1.0, "GustSectionNative",
                       ["GustSectionNative-0.fmu"])
    paths = write_lco(result, tmp_path)
    assert [p.name for p in paths] == ["lco.json", "bifurcation.png", "history_decay.png", "phase_decay.png",
                                       "history_lco_symmetric.png", "phase_lco_symmetric.png"]
    doc = json.loads(paths[0].read_text())
    assert doc == json.loads(json.dumps(result.to_json())) and doc["onset"] == {"up": 10.0}
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in paths[1:])
