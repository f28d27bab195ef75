"""Gust histories in and responses out, as CSV files (``gustfmu simulate``).

Input: a header line with the columns ``time`` [s] and ``w_G`` [m/s], and optionally
``beta_c`` [rad] (the commanded control-surface angle), each once and no others, then one
row per sample with a field for every column (at most 2,000,000 steps,
``ANALYSIS_LIMITS["communication_steps"]``). Times must increase strictly; every value
must be a finite number, written as Python's ``float`` reads it without digit separators
(``1_0`` is not a number). Each input
sample ``[k]`` is held from ``time[k]`` to ``time[k + 1]`` (the FMU's input hold), so
the last sample's inputs are not used. A UTF-8 byte-order mark is accepted.

Output: ``time`` and the outputs the caller recorded (``gustfmu simulate``: every output of
the FMU, or those of ``--outputs``) at every input time, written through
:mod:`gustfmu.output_files` (staged beside the target and renamed into place, so that
nothing is written half; symlinks written through, devices refused, modes kept).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from gustfmu_physics.discrete_gust import TabulatedGust
from gustfmu_physics.dof import DEGREES_OF_FREEDOM, GUST_INPUT, input_names
from gustfmu_physics.parameters import ANALYSIS_LIMITS

from .configuration import parse_number
from .input_files import open_input
from .file_text import write_csv

__all__ = ["GustFileError", "read_gust_csv", "read_gust_shape", "write_response_csv"]

REQUIRED = ("time", GUST_INPUT)
#: The optional columns: the commands of the section (:mod:`gustfmu_physics.dof`).
OPTIONAL = input_names(len(DEGREES_OF_FREEDOM))[1:]


class GustFileError(ValueError):
    """A malformed gust file; the message names the file and, where it applies, the line."""


def read_gust_csv(path: str | Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Read ``(time, {input: samples})`` from a CSV file: ``w_G``, and ``beta_c`` if it has that column.

    Raises
    ------
    GustFileError
        Missing, unknown or repeated columns, a row of another length than the header,
        a value that is not a finite number (digit separators as in ``1_0`` are not), time
        not increasing, fewer than two samples or more than
        ``ANALYSIS_LIMITS["communication_steps"]`` steps; a path that is not a regular file.

    Examples
    --------
    >>> import io, tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "g.csv"
    >>> _ = f.write_text("time,w_G,beta_c\\n0,0,0.01\\n0.001,1.5,0\\n")
    >>> time, inputs = read_gust_csv(f)
    >>> time.tolist(), {k: v.tolist() for k, v in inputs.items()}
    ([0.0, 0.001], {'w_G': [0.0, 1.5], 'beta_c': [0.01, 0.0]})
    """
    path = Path(path)
    steps = int(ANALYSIS_LIMITS["communication_steps"][1])
    with io.TextIOWrapper(open_input(path, "the gust file"), encoding="utf-8-sig", newline="") as handle:
        reader = csv.reader(handle)
        try:
            header = [h.strip() for h in next(reader)]
            missing = [c for c in REQUIRED if c not in header]
            if missing:
                raise GustFileError(f"{path}, line 1: missing column(s) {', '.join(missing)}; the header is {','.join(header)}")
            unknown = [c for c in header if c not in REQUIRED + OPTIONAL]
            if unknown:
                raise GustFileError(f"{path}, line 1: unknown column(s) {', '.join(map(repr, unknown))}; the columns are "
                                    f"{', '.join(REQUIRED + OPTIONAL)}")
            repeated = sorted({c for c in header if header.count(c) > 1})
            if repeated:
                raise GustFileError(f"{path}, line 1: column(s) {', '.join(repeated)} given twice")
            names = REQUIRED + tuple(c for c in OPTIONAL if c in header)
            cols = [header.index(c) for c in names]
            rows: list[list[float]] = []
            for row in reader:
                line = reader.line_num
                if not row or all(not cell.strip() for cell in row):
                    continue
                if len(row) != len(header):
                    raise GustFileError(f"{path}, line {line}: {len(row)} field(s), the header has {len(header)}")
                if len(rows) > steps:
                    raise GustFileError(f"{path}, line {line}: more than {steps} steps ({steps + 1} samples); "
                                        "split the history")
                values = []
                for name, col in zip(names, cols):
                    text = row[col].strip()
                    try:
                        value = parse_number(name, text)
                    except ValueError:
                        raise GustFileError(f"{path}, line {line}: {name} = {text!r} is not a number") from None
                    if not math.isfinite(value):
                        raise GustFileError(f"{path}, line {line}: {name} = {text} is not finite")
                    values.append(value)
                if rows and values[0] <= rows[-1][0]:
                    raise GustFileError(
                        f"{path}, line {line}: time {values[0]!r} does not increase (previous {rows[-1][0]!r})"
                    )
                rows.append(values)
        except StopIteration:
            raise GustFileError(f"{path}: the file is empty; expected a header with columns time,w_G") from None
        except csv.Error as exc:  # a field beyond the csv module's limit (128 kB), a NUL byte
            raise GustFileError(f"{path}, line {reader.line_num}: {exc}") from None
        except UnicodeDecodeError:
            raise GustFileError(f"{path}: is not UTF-8 text") from None
    if len(rows) < 2:
        raise GustFileError(f"{path}: at least two samples are needed, found {len(rows)}")
    table = np.array(rows)
    return table[:, 0], {name: table[:, j] for j, name in enumerate(names[1:], start=1)}


def write_response_csv(path: str | Path, time: np.ndarray, outputs: dict[str, np.ndarray]) -> Path:
    """Write ``time`` and ``outputs`` (columns in their order) atomically (:func:`gustfmu.file_text.write_csv`)."""
    names = list(outputs)
    return write_csv(path, ["time", *names], ((t, *(outputs[n][k] for n in names)) for k, t in enumerate(time)))


def read_gust_shape(path: str | Path) -> TabulatedGust:
    """A tabulated gust (:class:`~gustfmu_physics.discrete_gust.TabulatedGust`) from a gust CSV file
    (module notes; ``time`` from 0, ``w_G`` linear between the rows; ``beta_c`` is not read).

    Raises
    ------
    GustFileError
        For a malformed file (the line number), or times that do not start at 0.
    """
    time, columns = read_gust_csv(path)
    if time[0] != 0.0:
        raise GustFileError(f"{path}: a gust shape starts at time 0, this one at {float(time[0])!r} s")
    return TabulatedGust(time, columns["w_G"])
