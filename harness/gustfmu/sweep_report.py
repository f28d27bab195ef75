"""The envelope of a load-case sweep: ``envelope.md`` and its figures.

:func:`sweep_envelope` reduces the rows of a sweep (:mod:`gustfmu.sweep`) to the
envelope: for each load the largest design value ``U_sigma A_bar`` and the largest
discrete-gust maximum over all cases, with the case that gives each, and the
correlated-load plane lift-M_alpha: every case's MFT points at the design level
(``U_sigma`` times the worst case of each load and the other load at its peak, both
signs: the section is linear) and their convex hull, the overall envelope. The
figures draw it and compute nothing new.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from . import figures
from gustfmu_physics.parameters import GUST_PARAMETER_INFO, PARAMETER_INFO

from .file_text import file_stem, markdown_cell
from .loads import LOAD_OUTPUTS
from .loads_report import UNITS
from .output_files import write_output
from .sweep import FLIGHT_UNITS

#: The unit of every input column a sweep may have.
INPUT_UNITS: dict[str, str] = {**{n: u for n, (u, _) in (PARAMETER_INFO | GUST_PARAMETER_INFO).items()}, **FLIGHT_UNITS}

__all__ = ["PLANE", "LoadMaximum", "SweepEnvelope", "sweep_envelope", "envelope_markdown", "envelope_files",
           "write_envelope"]

#: The correlated-load plane of the envelope.
PLANE = ("lift", "M_alpha")


@dataclass(frozen=True)
class LoadMaximum:
    """The largest value of one result column over the cases, and the case that gives it."""

    value: float
    case_id: str


@dataclass(frozen=True)
class SweepEnvelope:
    """The envelope of a sweep.

    Attributes
    ----------
    inputs : list of str
        The swept input columns.
    ok, failed : list of dict
        The rows with ``status`` ``ok`` and ``error``.
    design, discrete : dict of str to LoadMaximum
        Per load, the largest ``design_<y>`` and ``discrete_max_<y>`` (absent without ok cases).
    points : ndarray, shape (k, 2)
        Every ok case's MFT points in the plane :data:`PLANE` at the design level.
    point_case : list of str
        The ``case_id`` of each point.
    hull : ndarray, shape (h, 2)
        The convex hull of ``points``, closed (its first vertex repeated); empty when the
        points span no area.
    """

    inputs: list[str]
    ok: list[dict[str, Any]]
    failed: list[dict[str, Any]]
    design: dict[str, LoadMaximum]
    discrete: dict[str, LoadMaximum]
    points: np.ndarray
    point_case: list[str]
    hull: np.ndarray


def _largest(rows: list[dict[str, Any]], column: str) -> LoadMaximum:
    best = max(rows, key=lambda r: r[column])
    return LoadMaximum(float(best[column]), str(best["case_id"]))


def sweep_envelope(rows: list[dict[str, Any]], inputs: list[str]) -> SweepEnvelope:
    """The envelope of the sweep rows ``rows`` (module notes)."""
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    design = {y: _largest(ok, f"design_{y}") for y in LOAD_OUTPUTS} if ok else {}
    discrete = {y: _largest(ok, f"discrete_max_{y}") for y in LOAD_OUTPUTS} if ok else {}
    a, b = PLANE
    points, point_case = [], []
    for r in ok:
        for p in ((r[f"mft_peak_{a}"], r[f"mft_{b}_at_{a}_peak"]), (r[f"mft_{a}_at_{b}_peak"], r[f"mft_peak_{b}"])):
            for sign in (1.0, -1.0):
                points.append([sign * r["U_sigma"] * p[0], sign * r["U_sigma"] * p[1]])
                point_case.append(str(r["case_id"]))
    pts = np.array(points, dtype=float).reshape(-1, 2)
    try:
        vertices = ConvexHull(pts).vertices if len(pts) >= 3 else None
    except QhullError:  # all points on a line
        vertices = None
    hull = pts[np.append(vertices, vertices[0])] if vertices is not None else np.zeros((0, 2))
    return SweepEnvelope(list(inputs), ok, failed, design, discrete, pts, point_case, hull)


def envelope_markdown(env: SweepEnvelope, figure_names: list[str]) -> str:
    """``envelope.md``: the maxima per load and the cases that give them, the failed cases, the figures."""
    lines = ["# Load-case sweep: the envelope", "",
             f"{len(env.ok) + len(env.failed)} cases over {', '.join(f'`{n}`' for n in env.inputs) or 'no inputs'}: "
             f"{len(env.ok)} analysed, {len(env.failed)} failed.", ""]
    if env.ok:
        lines += ["Largest over all cases of the design value of continuous turbulence (U_sigma A_bar) and of the "
                  "discrete gusts' maximum, and the case that gives it.", "",
                  "| load | unit | design U_sigma A_bar | case | discrete max | case |", "|---|---|---|---|---|---|"]
        for y in LOAD_OUTPUTS:
            d, g = env.design[y], env.discrete[y]
            lines.append(f"| {y} | {UNITS[y]} | {d.value:.6g} | {markdown_cell(d.case_id)} | {g.value:.6g} | "
                         f"{markdown_cell(g.case_id)} |")
    if env.failed:
        lines += ["", "## Failed cases", "", "| case | error |", "|---|---|"]
        lines += [f"| {markdown_cell(r['case_id'])} | {markdown_cell(r['error'])} |" for r in env.failed]
    lines += ["", "Figures: " + ", ".join(f"`{n}`" for n in figure_names) + ".", ""]
    return "\n".join(lines)


def envelope_files(inputs: list[str]) -> list[str]:
    """The names :func:`write_envelope` may write for a sweep of ``inputs``: ``envelope.md`` and the figures."""
    return ["envelope.md", *(f"envelope_{file_stem(name)}.png" for name in inputs),
            f"envelope_{file_stem(PLANE[0])}_{file_stem(PLANE[1])}.png"]


def write_envelope(rows: list[dict[str, Any]], inputs: list[str], folder: str | Path) -> list[Path]:
    """Write ``envelope.md`` and the figures (each load's maxima against each input, the
    lift-M_alpha plane) into ``folder``; returns the paths."""
    folder = Path(folder)
    env = sweep_envelope(rows, inputs)
    names = envelope_files(env.inputs)
    paths = []
    if env.ok:
        for name, file in zip(env.inputs, names[1:]):
            if len({r[name] for r in env.ok}) > 1:  # a constant column has nothing to plot against
                paths.append(figures.save(figures.plot_sweep_maxima(env.ok, name, LOAD_OUTPUTS, UNITS,
                                                                    INPUT_UNITS.get(name, "")), folder / file))
        paths.append(figures.save(figures.plot_load_envelope(env.points, env.hull, PLANE, UNITS), folder / names[-1]))
    return [write_output(folder / names[0], envelope_markdown(env, [p.name for p in paths])), *paths]
