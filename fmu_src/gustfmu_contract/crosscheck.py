"""The reference files of the FMI cross-check layout: ``<Model>_in.csv``, ``_ref.csv``, ``_ref.opt``.

Every back-end ships them in ``documentation/`` with the reference experiment of
:func:`gustfmu_contract.section.reference_result` for its own configuration. A
model-exchange entry's inputs are the same samples, each held to the next time by a
step (two rows at that time, as the cross-check rules write a discontinuity): a
model-exchange importer interpolates inputs linearly between rows, so this is the held
input the reference result is exact for. A controller FMU's
(:func:`controller_reference_files`) replays a section's reference sensor histories.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gustfmu_physics.lti import HeldInputStepper, StateSpace
from gustfmu_physics.model import SectionModel

from .section import REFERENCE, reference_result

__all__ = ["reference_files", "controller_reference_files", "write_reference_files"]


def _csv(columns: dict[str, np.ndarray]) -> str:
    rows = [",".join(columns)]
    rows += [",".join(repr(float(c[k])) for c in columns.values()) for k in range(len(next(iter(columns.values()))))]
    return "\n".join(rows) + "\n"


def _stepped(t: np.ndarray, inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each sample held from its time to the next, then the next one: rows (t_0, u_0), (t_1, u_0), (t_1, u_1), ..."""
    return {"time": np.concatenate([t[:1], np.repeat(t[1:], 2)]),
            **{name: np.repeat(u, 2)[:-1] for name, u in inputs.items()}}


def _files(model_identifier: str, t: np.ndarray, inputs: dict[str, np.ndarray], outputs: dict[str, np.ndarray],
           stepped: bool = False) -> dict[str, str]:
    r = REFERENCE
    return {
        f"{model_identifier}_in.csv": _csv(_stepped(t, inputs) if stepped else {"time": t, **inputs}),
        f"{model_identifier}_ref.csv": _csv({"time": t, **outputs}),
        f"{model_identifier}_ref.opt": (f"StartTime, 0.0\nStopTime, {r['stop_time']}\nStepSize, {r['step_size']}\n"
                                        f"RelTol, {r['me_rel_tol'] if stepped else r['rel_tol']}\n"),
    }


def reference_files(model: SectionModel, model_identifier: str, stepped: bool = False) -> dict[str, str]:
    """``{file name: text}`` of the three reference files for ``model``'s configuration.

    ``stepped``: the inputs of a model-exchange entry, each sample held to the next time by a step.
    """
    return _files(model_identifier, *reference_result(model), stepped)


def controller_reference_files(controller: StateSpace, model_identifier: str, section: SectionModel) -> dict[str, str]:
    """The three reference files of a controller FMU (co-simulation): its inputs are the sensor outputs of
    ``section``'s reference experiment (the open loop), held over each step; its command ``beta_c``
    comes from the controller's exact stepping."""
    t, _, sensors = reference_result(section)
    inputs = {name: sensors[name] for name in controller.input_names}
    u = np.column_stack(list(inputs.values()))
    _, y = HeldInputStepper(controller).simulate(u[:-1], REFERENCE["step_size"])
    return _files(model_identifier, t, inputs, dict(zip(controller.output_names, y.T)))


def write_reference_files(model: SectionModel, model_identifier: str, folder: Path) -> list[Path]:
    """Write :func:`reference_files` into ``folder``; returns the paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in reference_files(model, model_identifier).items():
        (folder / name).write_text(text)
        paths.append(folder / name)
    return paths
