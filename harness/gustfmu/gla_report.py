"""The files of ``gustfmu gla --out DIR``: ``gla.json``, ``gla.md`` and the figures.

They present a :class:`~gustfmu.gla.GlaResult` and compute nothing new. The folder also
holds the controller FMU and ``gla.ssp`` that :func:`gustfmu.gla.run_gla` wrote there.
"""

from __future__ import annotations

import json
from pathlib import Path

from . import figures
from .gla import FIGURE_OUTPUT, LOADS, GlaResult
from .loads_report import UNITS
from .file_text import file_stem
from .output_files import ensure_folder, write_output

__all__ = ["cell", "gla_markdown", "write_gla"]

_HISTORY_OUTPUTS = ("h", "alpha", "beta", "lift", "M_alpha", "M_beta")
_UNITS = {**UNITS, "w_G": "m/s", "beta_c": "rad"}


def cell(values: dict[str, float], key: str, spec: str) -> str:
    """``values[key]`` formatted by ``spec``, or ``-`` of the same width where it is missing (an
    unstable loop has no values)."""
    if key in values:
        return format(values[key], spec)
    width = "".join(c for c in spec.split(".")[0] if c.isdigit())
    return format("-", f">{width}s" if width else "s")


def _speed(value: float | None) -> str:
    return "none below the search limit" if value is None else f"{value:.6g} m/s"


def gla_markdown(result: GlaResult) -> str:
    """``gla.md``: open beside closed loop, the reductions, the co-simulation checks, the convergence."""
    o, c, j = result.open, result.closed, result.to_json()
    lines = ["# Gust-load alleviation: open loop against closed loop", "",
             f"U = {result.point.params.U:g} m/s TAS, altitude {result.point.altitude:g} m, F_g {result.point.F_g:.4g}, "
             f"U_sigma {result.point.U_sigma:.4g} m/s; communication step {result.dt:g} s (Jacobi master).", "",
             f"Controller: {result.controller['states']} states, sensors {', '.join(result.controller['inputs'])}"
             f"{'; ' + result.controller['summary'] if result.controller['summary'] else ''}.", "",
             f"Flutter speed: open loop {_speed(o.flutter_speed)}, closed loop {_speed(c.flutter_speed)} "
             "(the controller fixed while U varies).", ""]
    if not c.stable:
        lines += [f"**Unstable at this flight point**: {result.reduction_note}. The unstable loop was not "
                  "simulated.", ""]
        return "\n".join(lines)
    if not o.stable:
        lines += [f"**The open loop is unstable at this flight point**: {o.unstable_mode}. Only the closed loop "
                  "was simulated: no reductions.", ""]
    red = result.reduction_percent or {"A_bar": {}, "discrete_max": {}, "mft_peak": {}}
    lines += ["| output | A_bar open | A_bar closed | MFT peak open | MFT peak closed |", "|---|---|---|---|---|"]
    for y in c.A_bar:
        if y != "beta_c":
            lines.append(f"| {y} | {cell(o.A_bar, y, '.6g')} | {c.A_bar[y]:.6g} | {cell(o.mft_peak, y, '.6g')} | "
                         f"{c.mft_peak[y]:.6g} |")
    lines.append(f"| beta_c | - | {c.A_bar['beta_c']:.6g} | - | {c.mft_peak['beta_c']:.6g} |")
    lines += ["", "A_bar and MFT peaks per unit RMS gust velocity (von Karman, L = 762 m); the MFT peaks through "
              "co-simulation equal the sampled-data loops' K to 1e-9.", "",
              "| load | discrete max open | closed | H open [m] | H closed [m] | A_bar -% | discrete -% | MFT -% |",
              "|---|---|---|---|---|---|---|---|"]
    for y in LOADS:
        lines.append(f"| {y} | {cell(o.discrete_max, y, '.6g')} | {c.discrete_max[y]:.6g} | "
                     f"{cell(o.discrete_H, y, '.2f')} | {c.discrete_H[y]:.2f} | {cell(red['A_bar'], y, '.2f')} | "
                     f"{cell(red['discrete_max'], y, '.2f')} | {cell(red['mft_peak'], y, '.2f')} |")
    open_beta = f"{o.beta_max:.5g} rad" if o.stable else "unstable"
    a = result.actuator["closed"]
    lines += ["", f"Discrete gusts: CS-25.341(a) at the design gust velocity. Largest beta_c {c.beta_c_max:.5g} rad, "
              f"beta {c.beta_max:.5g} rad (open loop beta {open_beta}).", "",
              "| the flap, closed loop | largest | actuator limit | exceeded |", "|---|---|---|---|",
              f"| deflection [rad] | {a['beta']['largest']:.5g} | {a['beta']['limit']:.5g} | "
              f"{'**yes**' if a['beta']['exceeded'] else 'no'} |",
              f"| rate [rad/s] | {a['beta_rate']['largest']:.5g} | {a['beta_rate']['limit']:.5g} | "
              f"{'**yes**' if a['beta_rate']['exceeded'] else 'no'} |", "",
              *(f"Warning: {w}." for w in result.warnings), "",
              "## Co-simulation", "",
              "Largest relative deviation over all outputs, for the MFT gust of M_alpha: " + ", ".join(
                  f"{k} {v:.3g}" for k, v in result.cosim.items() if v is not None) + ".", "",
              "## Sampled-data closed loop against the continuous one", "",
              "| dt [s] | " + " | ".join(f"A_bar {y} dev." for y in (*LOADS, "beta_c")) + " |",
              "|---" * (len(LOADS) + 2) + "|"]
    for row in j["convergence"]:
        lines.append(f"| {row['dt']:g} | " + " | ".join(f"{row['A_bar_deviation'][y]:.3e}" for y in (*LOADS, "beta_c"))
                     + " |")
    lines += ["", "Figures: `gla_mft_M_alpha.png`, `gla_discrete_M_alpha.png` (time histories), `gla_bars.png`.", ""]
    return "\n".join(lines)


def write_gla(result: GlaResult, out: str | Path) -> list[Path]:
    """Write ``gla.json``, ``gla.md`` and the figures into ``out``; returns the paths."""
    out = ensure_folder(out)
    paths = [write_output(out / "gla.json", json.dumps(result.to_json(), indent=1)),
             write_output(out / "gla.md", gla_markdown(result))]
    o, c = result.open, result.closed
    if not (c.stable and o.stable):  # the figures set open beside closed
        return paths
    for kind, title in (("mft", f"MFT worst case of {FIGURE_OUTPUT} (unit RMS turbulence)"),
                        ("discrete", f"CS-25.341(a) gust critical for {FIGURE_OUTPUT}")):
        fig = figures.plot_gla_histories(o.histories[kind], c.histories[kind], title, _HISTORY_OUTPUTS, _UNITS)
        paths.append(figures.save(fig, out / f"gla_{kind}_{file_stem(FIGURE_OUTPUT)}.png"))
    bars = {"A_bar": {"open": o.A_bar, "closed": c.A_bar}, "discrete max": {"open": o.discrete_max, "closed": c.discrete_max}}
    paths.append(figures.save(figures.plot_gla_bars(bars, LOADS), out / "gla_bars.png"))
    return paths
