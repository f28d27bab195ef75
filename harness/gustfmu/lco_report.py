"""The files of ``gustfmu lco --out DIR``: ``lco.json``, the bifurcation diagram, and a time
history and a phase plane of each regime found."""

from __future__ import annotations

import json
from pathlib import Path

from . import figures
from .lco import LcoResult
from .output_files import write_output

__all__ = ["write_lco"]


def write_lco(result: LcoResult, folder: str | Path) -> list[Path]:
    """Write ``result``'s files into ``folder`` (a staging folder of :func:`gustfmu.output_files.result_folder`)."""
    folder = Path(folder)
    paths = [write_output(folder / "lco.json", json.dumps(result.to_json(), indent=1)),
             figures.save(figures.plot_bifurcation(result), folder / "bifurcation.png")]
    for kind in dict.fromkeys(p.kind for p in result.points):
        point = next(p for p in result.points if p.kind == kind)
        paths.append(figures.save(figures.plot_lco_history(point, result.delta), folder / f"history_{kind}.png"))
        paths.append(figures.save(figures.plot_lco_phase_plane(point, result.delta), folder / f"phase_{kind}.png"))
    return paths
