"""The reference files of the FMI cross-check layout: ``<Model>_in.csv``, ``_ref.csv``, ``_ref.opt``.

Every back-end ships them in ``documentation/`` with the reference experiment of
:func:`gustfmu_contract.section.reference_result` for its own configuration.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gustfmu_physics.model import SectionModel

from .section import REFERENCE, reference_result

__all__ = ["reference_files", "write_reference_files"]


def _csv(columns: dict[str, np.ndarray]) -> str:
    rows = [",".join(columns)]
    rows += [",".join(repr(float(c[k])) for c in columns.values()) for k in range(len(next(iter(columns.values()))))]
    return "\n".join(rows) + "\n"


def reference_files(model: SectionModel, model_identifier: str) -> dict[str, str]:
    """``{file name: text}`` of the three reference files for ``model``'s configuration."""
    t, inputs, outputs = reference_result(model)
    r = REFERENCE
    return {
        f"{model_identifier}_in.csv": _csv({"time": t, **inputs}),
        f"{model_identifier}_ref.csv": _csv({"time": t, **outputs}),
        f"{model_identifier}_ref.opt": (f"StartTime, 0.0\nStopTime, {r['stop_time']}\nStepSize, {r['step_size']}\n"
                                        f"RelTol, {r['rel_tol']}\n"),
    }


def write_reference_files(model: SectionModel, model_identifier: str, folder: Path) -> list[Path]:
    """Write :func:`reference_files` into ``folder``; returns the paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in reference_files(model, model_identifier).items():
        (folder / name).write_text(text)
        paths.append(folder / name)
    return paths
