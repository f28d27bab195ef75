"""Controllers as data: the JSON file of a linear gust-load alleviation controller.

.. code-block:: json

    {"inputs": ["h_ddot", "alpha_dot"], "outputs": ["beta_c"],
     "A": [[...], ...], "B": [[...], ...], "C": [[...]], "D": [[...]],
     "description": "optional text", "design": {"optional": "how it was made"}, "units": {"optional": "..."}}

``dx/dt = A x + B y``, ``beta_c = C x + D y``, with ``y`` the section outputs named in
``inputs`` (any of the section's linear outputs) in their SI units. An empty ``A``
(``[]``) is a static gain: ``B`` and ``C`` are then empty too and ``D`` is the gain.
Every defect of a file is one line naming the field (:class:`ControllerFileError`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from gustfmu_physics.gla import COMMAND
from gustfmu_physics.lti import StateSpace
from gustfmu_physics.model import INPUT_INFO, OUTPUT_INFO, build_model
from gustfmu_physics.parameters import check_limit

from .document_keys import document_units
from .input_files import InputFileError, open_input
from .output_files import write_output

__all__ = ["ControllerFileError", "controller_from_json", "read_controller", "controller_to_json", "write_controller"]

_KEYS = ("inputs", "outputs", "A", "B", "C", "D")
_OPTIONAL = ("description", "design", "units")
#: The sensors a controller may read: the section's linear outputs.
SENSORS: tuple[str, ...] = build_model().output_names


class ControllerFileError(ValueError):
    """A controller file that cannot be used; the message names the file and the field."""


def _matrix(data: dict[str, Any], key: str, shape: tuple[int, int], where: str) -> np.ndarray:
    value = data[key]
    rows, cols = shape
    if value == [] and rows * cols == 0:
        return np.zeros(shape)
    if not isinstance(value, list) or not all(isinstance(r, list) for r in value):
        raise ControllerFileError(f"{where}: `{key}` must be a list of rows (lists of numbers)")
    if len(value) != rows or any(len(r) != cols for r in value):
        found = f"{len(value)} x {sorted({len(r) for r in value})}"
        raise ControllerFileError(f"{where}: `{key}` must be {rows} x {cols} (found {found} rows x columns)")
    for i, row in enumerate(value):
        for j, x in enumerate(row):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise ControllerFileError(f"{where}: `{key}[{i}][{j}]` = {x!r} must be a finite number")
    return np.array(value, dtype=float).reshape(shape)


def controller_from_json(data: Any, where: str = "controller") -> StateSpace:
    """The controller of a parsed JSON document (module notes).

    Raises
    ------
    ControllerFileError
        One line naming ``where`` and the field at fault.

    Examples
    --------
    >>> gain = controller_from_json({"inputs": ["alpha_dot"], "outputs": ["beta_c"],
    ...                              "A": [], "B": [], "C": [], "D": [[-0.05]]})
    >>> gain.n_states, gain.D.tolist()
    (0, [[-0.05]])
    >>> controller_from_json({"inputs": ["speed"], "outputs": ["beta_c"], "A": [], "B": [], "C": [], "D": [[1]]})
    Traceback (most recent call last):
    ...
    gustfmu.controller_file.ControllerFileError: controller: `inputs` names 'speed', which is not a section output; valid: h, alpha, beta, h_dot, alpha_dot, beta_dot, h_ddot, lift, M_alpha, M_beta
    """
    if not isinstance(data, dict):
        raise ControllerFileError(f"{where}: the document must be a JSON object with the fields {', '.join(_KEYS)}")
    missing = [k for k in _KEYS if k not in data]
    if missing:
        raise ControllerFileError(f"{where}: missing field(s) {', '.join(missing)}")
    unknown = [k for k in data if k not in _KEYS + _OPTIONAL]
    if unknown:
        raise ControllerFileError(f"{where}: unknown field(s) {', '.join(unknown)}; allowed: {', '.join(_KEYS + _OPTIONAL)}")
    inputs = data["inputs"]
    if not isinstance(inputs, list) or not inputs or not all(isinstance(n, str) for n in inputs):
        raise ControllerFileError(f"{where}: `inputs` must be a non-empty list of section output names")
    for name in inputs:
        if name not in SENSORS:
            raise ControllerFileError(f"{where}: `inputs` names {name!r}, which is not a section output; "
                                      f"valid: {', '.join(SENSORS)}")
    if len(set(inputs)) != len(inputs):
        raise ControllerFileError(f"{where}: `inputs` names a sensor twice: {inputs}")
    if data["outputs"] != [COMMAND]:
        raise ControllerFileError(f"{where}: `outputs` = {data['outputs']!r} must be [{COMMAND!r}]")
    A = data["A"]
    n = 0 if A == [] else (len(A) if isinstance(A, list) else -1)
    if n < 0:
        raise ControllerFileError(f"{where}: `A` must be a square list of rows, or [] for a static gain")
    try:
        check_limit("controller_states", n, "states")
    except ValueError as exc:
        raise ControllerFileError(f"{where}: {exc}") from None
    m = len(inputs)
    matrices = [_matrix(data, key, shape, where) for key, shape in
                (("A", (n, n)), ("B", (n, m)), ("C", (1, n)), ("D", (1, m)))]
    return StateSpace(*matrices, tuple(inputs), (COMMAND,))


def read_controller(path: str | Path) -> StateSpace:
    """Read a controller file (module notes); every defect is one :class:`ControllerFileError` line."""
    path = Path(path)
    try:
        with open_input(path, "the controller file") as handle:
            text = handle.read().decode("utf-8-sig")
    except InputFileError as exc:
        raise ControllerFileError(str(exc)) from None
    except OSError as exc:
        raise ControllerFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise ControllerFileError(f"{path}: is not UTF-8 text") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ControllerFileError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})") from None
    except RecursionError:
        raise ControllerFileError(f"{path}: the JSON is nested too deeply to be a controller file") from None
    return controller_from_json(data, str(path))


def controller_to_json(controller: StateSpace, description: str = "", design: dict[str, Any] | None = None) -> dict[str, Any]:
    """The JSON document of ``controller`` (exact: every number as its shortest round-trip repr)."""
    doc: dict[str, Any] = {
        "inputs": list(controller.input_names), "outputs": list(controller.output_names),
        "A": controller.A.tolist() if controller.n_states else [],
        "B": controller.B.tolist() if controller.n_states else [],
        "C": controller.C.tolist() if controller.n_states else [],
        "D": controller.D.tolist(),
    }
    if description:
        doc["description"] = description
    if design:
        doc["design"] = design
    signals = (*controller.input_names, *controller.output_names)
    doc["units"] = document_units("controller", {name: OUTPUT_INFO.get(name, INPUT_INFO.get(name, ("",)))[0]
                                                 for name in signals})
    return doc


def write_controller(path: str | Path, controller: StateSpace, description: str = "",
                     design: dict[str, Any] | None = None) -> Path:
    """Write ``controller`` as a JSON file (through :func:`gustfmu.output_files.write_output`)."""
    text = json.dumps(controller_to_json(controller, description, design), indent=1) + "\n"
    return write_output(path, text)
