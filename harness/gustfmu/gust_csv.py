"""Gust histories in and responses out, as CSV files (``gustfmu simulate``).

Input: a header line with at least the columns ``time`` [s] and ``w_G`` [m/s], and
optionally ``beta_c`` [rad] (the commanded control-surface angle), then one row per
sample. Times must increase strictly; every value must be a finite number. Each input
sample ``[k]`` is held from ``time[k]`` to ``time[k + 1]`` (the FMU's input hold), so
the last sample's inputs are not used. A UTF-8 byte-order mark is accepted.

Output: ``time`` and the outputs the caller recorded (``gustfmu simulate``: every output of
the FMU, or those of ``--outputs``) at every input time, written through
:mod:`gustfmu.output_files` (staged beside the target and renamed into place, so that
nothing is written half; symlinks written through, devices refused, modes kept).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .output_files import staged_output

__all__ = ["GustFileError", "read_gust_csv", "write_response_csv"]

REQUIRED = ("time", "w_G")
OPTIONAL = ("beta_c",)


class GustFileError(ValueError):
    """A malformed gust file; the message names the file and, where it applies, the line."""


def read_gust_csv(path: str | Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Read ``(time, {input: samples})`` from a CSV file: ``w_G``, and ``beta_c`` if it has that column.

    Raises
    ------
    GustFileError
        Missing file or columns, a value that is not a finite number, time not
        increasing, fewer than two samples.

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
    try:
        handle = path.open(newline="", encoding="utf-8-sig")
    except OSError as exc:
        raise GustFileError(f"{path}: cannot read the gust file ({exc.strerror})") from None
    with handle:
        reader = csv.reader(handle)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise GustFileError(f"{path}: the file is empty; expected a header with columns time,w_G") from None
        missing = [c for c in REQUIRED if c not in header]
        if missing:
            raise GustFileError(f"{path}, line 1: missing column(s) {', '.join(missing)}; the header is {','.join(header)}")
        names = REQUIRED + tuple(c for c in OPTIONAL if c in header)
        cols = [header.index(c) for c in names]
        rows: list[list[float]] = []
        for line, row in enumerate(reader, start=2):
            if not row or all(not cell.strip() for cell in row):
                continue
            values = []
            for name, col in zip(names, cols):
                text = row[col].strip() if col < len(row) else ""
                try:
                    value = float(text)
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
    if len(rows) < 2:
        raise GustFileError(f"{path}: at least two samples are needed, found {len(rows)}")
    table = np.array(rows)
    return table[:, 0], {name: table[:, j] for j, name in enumerate(names[1:], start=1)}


def write_response_csv(path: str | Path, time: np.ndarray, outputs: dict[str, np.ndarray]) -> Path:
    """Write ``time`` and ``outputs`` (columns in their order) atomically (:mod:`gustfmu.output_files`)."""
    names = list(outputs)
    with staged_output(path) as staged, staged.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["time", *names])
        for k, t in enumerate(time):
            writer.writerow([repr(float(t))] + [repr(float(outputs[n][k])) for n in names])
    return Path(path)
