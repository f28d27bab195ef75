"""The files of ``gustfmu loads --out DIR``: ``loads.json``, ``loads.md`` and the figures.

They present a :class:`~gustfmu.loads.LoadsResult` and compute nothing new.
"""

from __future__ import annotations

import json
from pathlib import Path

from gustfmu_physics.model import OUTPUT_INFO

from . import figures
from .file_text import file_stem
from .loads import LoadsResult
from .output_files import ensure_folder, write_output

__all__ = ["UNITS", "write_loads", "loads_markdown"]

#: The unit of each output.
UNITS: dict[str, str] = {name: unit for name, (unit, _) in OUTPUT_INFO.items()}
#: The correlated-load planes drawn.
PLANES = (("lift", "M_alpha"), ("M_alpha", "M_beta"))
#: How the report names each rational fit of the spectrum (:data:`gustfmu_physics.vonkarman.VON_KARMAN_FITS`).
PREFILTER_TEXT: dict[str, str] = {"rational9": "the ninth-order rational fit of eq 35 (within 0.6 % of it)",
                                  "eq36": "the rational prefilter of eq 36"}


def _planes(result: LoadsResult) -> list[tuple[str, str]]:
    """The correlated-load planes of :data:`PLANES` that ``result`` has."""
    if result.mft is None:
        return []
    return [(a, b) for a, b in PLANES if a in result.outputs and b in result.outputs]


def loads_markdown(result: LoadsResult) -> str:
    """``loads.md``: the flight point, the three tables, and the figures' names."""
    j = result.to_json()
    d, c, m = j["discrete"], j["continuous"], j["mft"]
    outputs = result.outputs
    lines = [
        "# Design gust loads (CS-25.341)",
        "",
        f"Altitude {j['altitude']:g} m, rho {j['rho']:.6g} kg/m3, U = {j['flight_point']['U']:.6g} m/s TAS "
        f"= {j['flight_point']['EAS']:.6g} m/s EAS = Mach {j['flight_point']['Mach']:.4g}, "
        f"F_g = {j['flight_point']['F_g']:.4g}{' (at V_D: half the reference gust velocities)' if j['at_VD'] else ''}.",
        "",
        *([f"**Warning:** {j['linear_validity']['warning']}.", ""] if j["linear_validity"]["warning"] else []),
        "## Discrete gusts, CS-25.341(a)",
        "",
        f"{len(d['H'])} gust gradient distances H from {d['H'][0]:.3f} to {d['H'][-1]:.3f} m, both signs; U_ds from "
        f"{d['U_ds'][0]:.4g} to {d['U_ds'][-1]:.4g} m/s TAS. Extremes refined between grid points. "
        + ("Every gust ran through the FMU (--direct)." if c is None else
           "By convolution with the FMU's sampled impulse response; each output's critical gusts ran through the "
           "FMU, whose values are these (equal to the convolution's to 1e-9)."),
        "",
        "| output | unit | max | H [m] | t [s] | min | H [m] | t [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for y in outputs:
        o = d["outputs"][y]
        lines.append(f"| {y} | {UNITS.get(y, '')} | {o['max']:.6g} | {o['H_max']:.3f} | {o['t_max']:.4f} | {o['min']:.6g} | "
                     f"{o['H_min']:.3f} | {o['t_min']:.4f} |")
    if c is None:
        lines += ["", "Continuous turbulence and the MFT were skipped: a nonlinear system has no A_bar.", "",
                  "Figures: `discrete_gusts.png` (extremes against H).", ""]
        return "\n".join(lines)
    lines += [
        "",
        "## Continuous turbulence, CS-25.341(b)",
        "",
        f"U_sigma = {c['U_sigma']:.4g} m/s TAS, von Karman L = 762 m, from the FMU's sampled impulse response. "
        f"A_bar: {PREFILTER_TEXT[c['prefilter']]} (the one the MFT uses) ahead of "
        "the FMU, an approximation. A_bar, exact spectrum: the "
        "von Karman spectrum of eq 35 itself, by quadrature of |F|^2 Phi (F the FMU's frequency response with the "
        f"hold); the design value U_sigma A_bar takes it ({c['design_spectrum']}). N0 and the correlations: the "
        "rational prefilter's. N0: zero crossings with positive slope per second; '-' where infinite (direct "
        "feedthrough of the white-noise-driven gust).",
        "",
        "| output | unit | A_bar [unit per m/s] | A_bar, exact spectrum | N0 [1/s] | U_sigma A_bar (exact) |",
        "|---|---|---|---|---|---|",
    ]
    for y in outputs:
        n0 = "-" if c["N0"][y] is None else f"{c['N0'][y]:.4g}"
        lines.append(f"| {y} | {UNITS.get(y, '')} | {c['A_bar'][y]:.6g} | {c['A_bar_exact_spectrum'][y]:.6g} | {n0} | "
                     f"{c['design'][y]:.6g} |")
    lines += ["", "Correlation coefficients rho:", "", "| | " + " | ".join(outputs) + " |",
              "|---" * (len(outputs) + 1) + "|"]
    for y in outputs:
        lines.append(f"| {y} | " + " | ".join(f"{c['correlation'][y][z]:.4f}" for z in outputs) + " |")
    lines += [
        "",
        "## Time-correlated loads, matched filter theory",
        "",
        "Each row: the MFT worst case of the output (unit RMS gust velocity, the rational prefilter of A_bar) and every "
        "output at its peak; multiply by U_sigma for the design level. Each output's matched gust ran through the FMU "
        "at the step of `fmu_check` in loads.json, and its peak there equals that step's K to 1e-6.",
        "",
        "| worst case of | peak | K | t_peak [s] | " + " | ".join(outputs) + " |",
        "|---" * (len(outputs) + 4) + "|",
    ]
    for y in outputs:
        row = m[y]
        lines.append(f"| {y} | {row['peak']:.6g} | {row['K']:.6g} | {row['t_peak']:.3f} | "
                     + " | ".join(f"{row['correlated'][z]:.5g}" for z in outputs) + " |")
    lines += ["", "Figures: `discrete_gusts.png` (extremes against H), "
              + ", ".join(f"`correlated_{a}_{b}.png`" for a, b in _planes(result)) + " (correlated-load planes).", ""]
    return "\n".join(lines)


def write_loads(result: LoadsResult, out: str | Path) -> list[Path]:
    """Write ``loads.json``, ``loads.md`` and the figures into ``out``; returns the paths."""
    out = ensure_folder(out)
    paths = [write_output(out / "loads.json", json.dumps(result.to_json(), indent=1)),
             write_output(out / "loads.md", loads_markdown(result))]
    paths.append(figures.save(figures.plot_discrete_gust_sweep(result.discrete, result.outputs, UNITS),
                              out / "discrete_gusts.png"))
    for a, b in _planes(result):
        paths.append(figures.save(figures.plot_correlated_loads(result, a, b, UNITS),
                                  out / f"correlated_{file_stem(a)}_{file_stem(b)}.png"))
    return paths
