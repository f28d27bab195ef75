"""Gust histories in and responses out, as CSV files (``gustfmu simulate``).

Input: a header line with at least the columns ``time`` [s] and ``w_G`` [m/s], then
one row per sample. Times must increase strictly; every value must be a finite
number. ``w_G[k]`` is held from ``time[k]`` to ``time[k + 1]`` (the FMU's input hold),
so the last sample's ``w_G`` is not used.

Output: ``time, h, alpha, beta`` at every input time, written to a temporary file
beside the target and renamed into place, so that nothing is written half.
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["GustFileError", "read_gust_csv", "write_response_csv"]

REQUIRED = ("time", "w_G")


class GustFileError(ValueError):
    """A malformed gust file; the message names the file and, where it applies, the line."""


def read_gust_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read ``(time, w_G)`` from a CSV file.

    Raises
    ------
    GustFileError
        Missing file or columns, a value that is not a finite number, time not
        increasing, fewer than two samples.

    Examples
    --------
    >>> import io, tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "g.csv"
    >>> _ = f.write_text("time,w_G\\n0,0\\n0.001,1.5\\n")
    >>> [a.tolist() for a in read_gust_csv(f)]
    [[0.0, 0.001], [0.0, 1.5]]
    """
    path = Path(path)
    try:
        handle = path.open(newline="")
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
        cols = [header.index(c) for c in REQUIRED]
        times: list[float] = []
        gusts: list[float] = []
        for line, row in enumerate(reader, start=2):
            if not row or all(not cell.strip() for cell in row):
                continue
            values = []
            for name, col in zip(REQUIRED, cols):
                text = row[col].strip() if col < len(row) else ""
                try:
                    value = float(text)
                except ValueError:
                    raise GustFileError(f"{path}, line {line}: {name} = {text!r} is not a number") from None
                if not math.isfinite(value):
                    raise GustFileError(f"{path}, line {line}: {name} = {text} is not finite")
                values.append(value)
            if times and values[0] <= times[-1]:
                raise GustFileError(
                    f"{path}, line {line}: time {values[0]!r} does not increase (previous {times[-1]!r})"
                )
            times.append(values[0])
            gusts.append(values[1])
    if len(times) < 2:
        raise GustFileError(f"{path}: at least two samples are needed, found {len(times)}")
    return np.array(times), np.array(gusts)


def write_response_csv(path: str | Path, time: np.ndarray, outputs: dict[str, np.ndarray]) -> Path:
    """Write ``time`` and ``outputs`` (columns in their order) atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(outputs)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["time", *names])
            for k, t in enumerate(time):
                writer.writerow([repr(float(t))] + [repr(float(outputs[n][k])) for n in names])
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
