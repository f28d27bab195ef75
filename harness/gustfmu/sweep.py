"""Load-case sweeps: the design-loads analysis (:func:`gustfmu.loads.run_loads`) of every case of a matrix, on Dask.

* **The matrix**, ``CASES.csv``: one case per row; the columns are any ``--set`` parameter
  names, the flight columns ``altitude``, ``Fg`` (or ``Zmo``, ``R1``, ``R2``) and an optional
  ``case_id`` (default: the row number). :func:`read_cases` refuses a bad header or value
  with one line naming the row and the column, before anything runs.
* **A case** is one task (:func:`run_case`): flutter, then the loads through the FMU, on a
  Dask worker (:mod:`gustfmu.engine`). A case that cannot be analysed (an unstable section,
  a parameter out of range, any exception of its analysis, a task that killed its workers)
  is a row with ``status = error`` and the reason; the other cases go on. The cases are
  submitted a few per worker at a time (:func:`gustfmu.engine.map_as_finished`), so that
  a matrix of any size starts at once and stops at once on an interrupt.
* **Results**: :class:`SweepResults` keeps ``DIR/results.csv`` and ``DIR/results.parquet``,
  one row per case (:func:`result_columns`), rewritten through :mod:`gustfmu.output_files`
  as cases finish (at most once a second, less often when rewriting them takes long, and at
  the end or on an interrupt).
* **Resume**: a case's key is made from its inputs (:func:`case_key`); a rerun into the same
  folder runs only the cases whose key has no row yet, and those whose row is an error
  (unless ``retry_failed`` is off). A task whose worker dies is run again
  by Dask; only cases in flight are lost when the sweep itself stops.
* **Settings**: the rows hold only a case's inputs; the settings that change every result
  (:func:`sweep_settings`: ``H_points``, ``step``, the loads' prefilter, the FMU by its content
  hash, or the native sources' digest, and gustfmu's version) are written to
  ``DIR/sweep-settings.json`` before the first case runs, and into the Parquet file's metadata.
  A rerun with other settings, or into results without their settings (an older gustfmu), is
  refused in one line naming what differs, unless ``force_new``: then the earlier rows are
  dropped and every case runs again.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from gustfmu_physics.flight_point import flight_point
from gustfmu_physics.flutter import find_flutter, stability_warning
from gustfmu_physics.parameters import ModelOptions, check_limit
from gustfmu_physics.model import LINEAR_ANGLE_LIMIT
from gustfmu_physics.regulations import H_RANGE

from .configuration import ALL_PARAMETER_NAMES, apply_settings, parse_number
from .engine import check_engine, dashboard_address, dask_client, exception_line, map_as_finished, worker_session
from .loads import LOAD_OUTPUTS, LOADS_DEFAULTS, LOADS_PREFILTER, LoadsResult, run_loads
from .file_text import csv_text, write_csv
from .fmu_provider import SectionFmus
from .input_files import open_input
from .interrupts import signals_deferred
from .output_files import claimed_folder, ensure_folder, write_output

__all__ = [
    "FLIGHT_COLUMNS",
    "FLIGHT_UNITS",
    "RESULT_PREFIXES",
    "Case",
    "case_key",
    "read_cases",
    "result_columns",
    "run_case",
    "SweepResults",
    "SweepProgress",
    "SweepSummary",
    "run_sweep",
    "sweep_settings",
    "SETTINGS_FILE",
]

#: The flight columns of a case matrix besides the parameters (``Fg`` or the three that give it).
#: The flight columns and their units (the --set names' are in the parameter tables).
FLIGHT_UNITS: dict[str, str] = {"altitude": "m", "Fg": "1", "Zmo": "m", "R1": "1", "R2": "1", "EAS": "m/s EAS",
                                 "Mach": "1"}
FLIGHT_COLUMNS: tuple[str, ...] = tuple(FLIGHT_UNITS)
_PROFILE = ("Zmo", "R1", "R2")
#: The per-output result columns, ``<prefix>_<output>``.
RESULT_PREFIXES: tuple[str, ...] = ("A_bar", "design", "discrete_max", "discrete_H", "mft_peak")
#: The columns after the per-output ones: the design RMS gust velocity, the airspeed three ways
#: (:meth:`gustfmu_physics.flight_point.FlightPoint.to_json`), the MFT points of the
#: correlated-load plane lift-M_alpha (per unit RMS gust velocity), the discrete gusts' largest gust
#: angle and pitch [rad] (:func:`gustfmu_physics.model.linear_validity`), flutter.
_TAIL = ("U_sigma", "TAS", "EAS", "Mach", "mft_M_alpha_at_lift_peak", "mft_lift_at_M_alpha_peak", "gust_angle_max", "alpha_max",
         "flutter_speed", "stable")
_TEXT = ("case_id", "status", "error")
#: Where a sweep's settings are recorded (module notes): a file in DIR, a key of the Parquet metadata.
SETTINGS_FILE = "sweep-settings.json"
SETTINGS_METADATA = "gustfmu.sweep-settings"
#: Rows of results per second between two rewritings of the results during a sweep: writing
#: 100,000 rows took 5 s on 2 loaded cores, and are rewritten at most every 20 s.
_ROWS_PER_SECOND = 5000


@dataclass(frozen=True)
class Case:
    """One row of the case matrix: its row number, ``case_id`` and inputs (header order)."""

    row: int
    case_id: str
    inputs: dict[str, float]

    @cached_property
    def key(self) -> str:
        """:func:`case_key` of the inputs."""
        return case_key(self.inputs)


def case_key(inputs: dict[str, float]) -> str:
    """The resume key of a case: a digest of its input names and exact values (order free).

    Examples
    --------
    >>> case_key({"U": 20.0, "altitude": 0.0}) == case_key({"altitude": 0.0, "U": 20.0})
    True
    >>> case_key({"U": 20.0}) == case_key({"U": 20.000000001})
    False
    """
    text = repr(sorted((name, float(value)) for name, value in inputs.items()))  # repr: the exact value
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _check_header(path: str, header: list[str]) -> None:
    allowed = ("case_id", *FLIGHT_COLUMNS, *ALL_PARAMETER_NAMES)
    seen: set[str] = set()
    for j, name in enumerate(header, start=1):
        if name not in allowed:
            raise ValueError(f"{path}: line 1, column {j} {name!r}: unknown column; allowed: {', '.join(allowed)}")
        if name in seen:
            raise ValueError(f"{path}: line 1, column {j} {name!r}: the column appears twice")
        seen.add(name)
    profile = [c for c in _PROFILE if c in seen]
    if "Fg" in seen and profile:
        raise ValueError(f"{path}: line 1: columns `Fg` and `{'`, `'.join(profile)}` do not go together "
                         "(F_g is given, or computed from Zmo, R1, R2)")
    if profile and len(profile) != len(_PROFILE):
        raise ValueError(f"{path}: line 1: columns `Zmo`, `R1` and `R2` go together (CS-25.341(a)(6)); "
                         f"the header has only `{'`, `'.join(profile)}`")


def _value(path: str, where: str, text: str) -> float:
    text = text.strip()
    if not text:
        raise ValueError(f"{path}: {where}: the value is empty")
    try:
        value = parse_number(where, text)  # the one number rule of --set (no digit separators)
    except ValueError:
        raise ValueError(f"{path}: {where}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"{path}: {where}: {text!r} is not finite")
    return value


def read_cases(path: str | Path) -> list[Case]:
    """The cases of ``CASES.csv`` (module notes), checked before anything runs.

    Raises
    ------
    ValueError
        One line naming the file, the row (and its line) and the column: an unknown or
        repeated column, ``Fg`` beside ``Zmo/R1/R2``, a row of the wrong length, a value
        that is empty, not a number or not finite, a repeated ``case_id``, two rows with
        the same inputs, or no rows.
    """
    try:
        with open_input(path, "the case file") as handle:  # a FIFO is refused, not read
            text = handle.read().decode("utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read the case file ({getattr(exc, 'strerror', None) or exc})") from None
    reader = csv.reader(io.StringIO(text))
    try:
        rows = [(line, fields) for line, fields in enumerate(reader, start=1) if any(f.strip() for f in fields)]
    except csv.Error as exc:  # a field beyond the csv module's limit (128 kB), a NUL byte
        raise ValueError(f"{path}, line {reader.line_num}: {exc}") from None
    if not rows:
        raise ValueError(f"{path}: the file is empty")
    header = [name.strip() for name in rows[0][1]]
    _check_header(str(path), header)
    cases: list[Case] = []
    ids: dict[str, int] = {}
    keys: dict[str, int] = {}
    for row, (line, fields) in enumerate(rows[1:], start=1):
        if len(fields) != len(header):
            raise ValueError(f"{path}: row {row} (line {line}): {len(fields)} fields, the header has {len(header)}")
        inputs = {name: _value(str(path), f"row {row} (line {line}), column `{name}`", v)
                  for name, v in zip(header, fields) if name != "case_id"}
        case_id = fields[header.index("case_id")].strip() if "case_id" in header else str(row)
        if not case_id:
            raise ValueError(f"{path}: row {row} (line {line}), column `case_id`: the value is empty")
        if case_id in ids:
            raise ValueError(f"{path}: row {row} (line {line}), column `case_id`: {case_id!r} is also row {ids[case_id]}'s")
        case = Case(row, case_id, inputs)
        if case.key in keys:
            raise ValueError(f"{path}: row {row} (line {line}): the same inputs as row {keys[case.key]} (a case runs once)")
        ids[case_id], keys[case.key] = row, row
        cases.append(case)
    if not cases:
        raise ValueError(f"{path}: no cases, only a header")
    return cases


def result_columns(inputs: Sequence[str]) -> list[str]:
    """The columns of ``results.csv`` for a matrix with the input columns ``inputs``."""
    per_output = [f"{prefix}_{y}" for y in LOAD_OUTPUTS for prefix in RESULT_PREFIXES]
    return ["case_id", *inputs, "status", "error", *per_output, *_TAIL]


def _loads_row(result: LoadsResult) -> dict[str, float]:
    """The result columns of one analysed case."""
    c, d, m = result.continuous, result.discrete, result.mft
    row: dict[str, float] = {}
    for y in LOAD_OUTPUTS:
        row.update({f"A_bar_{y}": c.A_bar[y], f"design_{y}": c.design[y], f"discrete_max_{y}": d.maximum[y].value,
                    f"discrete_H_{y}": d.maximum[y].H, f"mft_peak_{y}": m[y].peak})
    validity = result.linear_validity
    point = result.point.to_json()
    row.update({"U_sigma": c.U_sigma, "TAS": point["U"], "EAS": point["EAS"], "Mach": point["Mach"],
                "mft_M_alpha_at_lift_peak": m["lift"].correlated["M_alpha"],
                "mft_lift_at_M_alpha_peak": m["M_alpha"].correlated["lift"],
                "gust_angle_max": validity["gust_angle_max"], "alpha_max": validity["alpha_max"]})
    return row


def run_case(inputs: dict[str, float], fmus: SectionFmus, H_points: int, step: float) -> dict[str, Any]:
    """One case on a worker: flutter, then the design loads through the FMU.

    Parameters
    ----------
    inputs : dict
        The case's inputs (parameter names and flight columns).
    fmus : SectionFmus
        The section FMUs (:func:`gustfmu.fmu_provider.section_fmus`): one FMU file, or the
        native FMU of the case's configuration, exported unless it is there.
    H_points : int
        Gust gradient distances of the discrete gusts' grid.
    step : float
        Communication step [s].

    Returns
    -------
    dict
        The result columns but the inputs and ``case_id``: ``status`` ``"ok"``, or
        ``"error"`` with the reason in ``error`` (the loads columns then None). Every
        exception of the analysis is the case's error: the message of a refused input or a
        failed FMU, or the exception's type and message for anything else.
    """
    from .fmu_run import FmuSimulationError

    row: dict[str, Any] = {"status": "ok", "error": "", "flutter_speed": None, "stable": None}
    try:
        settings = {k: v for k, v in inputs.items() if k in ALL_PARAMETER_NAMES}
        apply_settings(settings)  # the parameters' ranges
        point = flight_point(settings, inputs.get("altitude", 0.0), inputs.get("Fg"), inputs.get("Zmo"),
                             inputs.get("R1"), inputs.get("R2"), options=ModelOptions(), EAS=inputs.get("EAS"),
                             Mach=inputs.get("Mach"))
        row["flutter_speed"] = find_flutter(point.params, point.options).flutter_speed
        row["stable"] = stability_warning(point.params, point.options) is None
        with worker_session(str(fmus.section(point.params, point.options)), LOAD_OUTPUTS) as session:
            row.update(_loads_row(run_loads(point, session, np.linspace(*H_RANGE, H_points), step)))
    except (ValueError, FmuSimulationError) as exc:
        row.update(status="error", error=exception_line(exc))
    except Exception as exc:  # an analysis that broke (an overflow, a bug): this case's error, not the sweep's
        row.update(status="error", error=f"{type(exc).__name__}: {exception_line(exc)}")
    return row


def _error_row(error: str) -> dict[str, Any]:
    return {"status": "error", "error": error, "flutter_speed": None, "stable": None}


# ------------------------------------------------------------------ the results
def _parse(column: str, text: str) -> Any:
    if column in _TEXT:
        return csv_text(text)
    if column == "stable":
        return {"true": True, "false": False}.get(text)
    return float(text) if text else None


class SweepResults:
    """The rows of ``DIR/results.csv`` (one per case key), and their files.

    Parameters
    ----------
    folder : path
        ``DIR``; an earlier ``results.csv`` there is read (resume).
    inputs : sequence of str
        The matrix's input columns.
    settings : dict, optional
        The sweep's settings (:func:`sweep_settings`), written into the Parquet file's metadata.

    Raises
    ------
    ValueError
        If an earlier ``results.csv`` has other columns (another matrix: use another folder).
    """

    def __init__(self, folder: str | Path, inputs: Sequence[str], settings: dict[str, Any] | None = None) -> None:
        self.folder = ensure_folder(folder)
        self.inputs = list(inputs)
        self.settings = settings
        self.columns = result_columns(self.inputs)
        self.rows: dict[str, dict[str, Any]] = {}
        self._flushed = 0.0
        path = self.folder / "results.csv"
        if path.is_file():
            with open(path, newline="") as f:
                reader = csv.DictReader(f)
                found = list(reader.fieldnames or [])
                if sorted(found) != sorted(self.columns):
                    old = [c for c in found if c not in result_columns([])]
                    raise ValueError(f"{path}: holds a sweep of the inputs {', '.join(old) or '-'}, not of "
                                     f"{', '.join(self.inputs)}; give another --out")
                for record in reader:
                    if None in record or None in record.values():  # a short or long row: cut off, or edited
                        raise ValueError(f"{path}: line {reader.line_num}: the row does not have the header's "
                                         f"{len(self.columns)} fields (a truncated file?); mend or remove it, or "
                                         "give another --out")
                    try:
                        row = {c: _parse(c, record[c]) for c in self.columns}
                        key = case_key({c: row[c] for c in self.inputs})
                    except (TypeError, ValueError) as exc:
                        raise ValueError(f"{path}: line {reader.line_num}: {exc}; mend or remove the row, or give "
                                         "another --out") from None
                    self.rows[key] = row

    def add(self, case: Case, result: dict[str, Any]) -> None:
        """Record a finished case: once, but for a failed one, which a new finish replaces (a retry)."""
        if case.key not in self.rows or self.rows[case.key]["status"] == "error":
            given = {"case_id": case.case_id, **case.inputs, **result}
            self.rows[case.key] = {c: given.get(c) for c in self.columns}

    def flush(self, at_most_every: float = 0.0) -> None:
        """Write ``results.csv``, ``results.parquet`` and the settings (:data:`SETTINGS_FILE`), unless
        written less than ``at_most_every`` s ago, or less than one second per :data:`_ROWS_PER_SECOND`
        rows ago (rewriting many rows stays a small part of the run).

        The three together, SIGINT and SIGTERM held back meanwhile: the settings never describe
        rows they were not the settings of (an interrupted ``--force-new`` run kept the old rows
        under the new settings when the settings were written first).
        """
        if at_most_every and time.monotonic() - self._flushed < max(at_most_every, len(self.rows) / _ROWS_PER_SECOND):
            return
        with signals_deferred():
            write_csv(self.folder / "results.csv", self.columns,
                      ([row[c] for c in self.columns] for row in self.rows.values()))
            write_output(self.folder / "results.parquet", self._parquet())
            if self.settings is not None:
                write_output(self.folder / SETTINGS_FILE, json.dumps(self.settings, indent=1))
        self._flushed = time.monotonic()

    def _parquet(self) -> bytes:
        import pyarrow as pa
        import pyarrow.parquet as pq

        rows = list(self.rows.values())
        types = {c: pa.string() if c in _TEXT else pa.bool_() if c == "stable" else pa.float64() for c in self.columns}
        table = pa.table({c: pa.array([r[c] for r in rows], type=types[c]) for c in self.columns})
        if self.settings is not None:
            table = table.replace_schema_metadata({SETTINGS_METADATA: json.dumps(self.settings)})
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        return sink.getvalue().to_pybytes()


# ------------------------------------------------------------------ progress
class SweepProgress:
    """The progress bar on stderr: cases done (of all), failed, rate, time left.

    On a terminal the bar is redrawn in place; elsewhere (a log) each update is a line.
    """

    def __init__(self, total: int, done: int = 0, stream: TextIO | None = None, width: int = 24) -> None:
        self.total, self.done, self.failed, self.width = total, done, 0, width
        self.stream = stream or sys.stderr
        self._started, self._run = time.monotonic(), 0

    def update(self, failed: bool) -> None:
        """One more case finished (``failed``: with ``status = error``)."""
        self.done += 1
        self._run += 1
        self.failed += int(failed)
        elapsed = time.monotonic() - self._started
        rate = self._run / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else math.inf
        filled = int(self.width * self.done / self.total) if self.total else self.width
        bar = "#" * filled + "-" * (self.width - filled)
        eta = "-" if not math.isfinite(left) else time.strftime("%H:%M:%S", time.gmtime(left))
        line = f"sweep [{bar}] {self.done}/{self.total} done, {self.failed} failed, {60 * rate:.3g} cases/min, {eta} left"
        tty = self.stream.isatty()
        self.stream.write(("\r" + line + ("\n" if self.done == self.total else "")) if tty else line + "\n")
        self.stream.flush()


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did: cases in the matrix, skipped (done before), run now, failed, and the files."""

    cases: int
    skipped: int
    ran: int
    failed: int
    files: list[Path]
    beyond_linear: list[str] = field(default_factory=list)


def sweep_settings(fmus: SectionFmus, H_points: int, step: float) -> dict[str, Any]:
    """The settings that change every case's result (module notes): the analysis options, the FMU
    (the sha256 of its file, or the native sources' digest for native FMUs per case), gustfmu's version."""
    from importlib.metadata import version

    if fmus.per_configuration:
        from .native_export import source_digest

        fmu = {"kind": "native", "sources": source_digest(2)}
    else:
        fmu = {"kind": "file", "sha256": hashlib.sha256(Path(fmus.fmu).read_bytes()).hexdigest()}  # type: ignore[arg-type]
    return {"H_points": int(H_points), "step": float(step), "prefilter": LOADS_PREFILTER, "fmu": fmu,
            "gustfmu": version("gustfmu")}


def _check_settings(folder: Path, settings: dict[str, Any], force_new: bool) -> bool:
    """Whether the earlier rows in ``folder`` were made with ``settings`` (False: start again, ``force_new``).

    Raises
    ------
    ValueError
        If they were made with others, or without a record of them, and not ``force_new``.
    """
    if not (folder / "results.csv").is_file():
        return True
    path = folder / SETTINGS_FILE
    try:
        before = json.loads(path.read_text())
    except (OSError, ValueError):
        before = None
    if before == settings:
        return True
    if force_new:
        return False
    if before is None:
        raise ValueError(f"{folder / 'results.csv'} has no readable {SETTINGS_FILE} (an older gustfmu, or edited): its "
                         "settings are unknown; give --force-new to run every case again, or another --out")
    differ = [f"{k} {before.get(k)!r} -> {v!r}" for k, v in settings.items() if before.get(k) != v]
    raise ValueError(f"{folder / 'results.csv'} was made with other settings ({'; '.join(differ)}): give the same "
                     "ones to resume, --force-new to run every case again, or another --out")


def run_sweep(
    cases_path: str | Path,
    out: str | Path,
    fmus: SectionFmus,
    scheduler: str | None = None,
    workers: int | None = None,
    H_points: int = int(LOADS_DEFAULTS["H_points"]),
    step: float = LOADS_DEFAULTS["step"],
    retry_failed: bool = True,
    say: Callable[[str], None] | None = None,
    stream: TextIO | None = None,
    force_new: bool = False,
) -> SweepSummary:
    """Run the case matrix ``cases_path`` into ``out`` (module notes), then write its envelope.

    Parameters
    ----------
    cases_path : path
        ``CASES.csv``.
    out : path
        ``DIR``: ``results.csv``, ``results.parquet``, ``envelope.md`` and the figures.
    fmus : SectionFmus
        The FMU every worker reads (at its path), or native FMUs per case
        (:func:`gustfmu.fmu_provider.section_fmus`, which also compiles the native binary once).
    scheduler, workers
        See :func:`gustfmu.engine.dask_client`.
    H_points, step
        See :func:`gustfmu.loads.run_loads`.
    retry_failed : bool
        Run again the cases that failed in an earlier run into ``out`` (default), or count
        them as done.
    force_new : bool
        Drop the earlier rows of other settings (module notes) and run every case.
    say : callable, optional
        Receives the messages (default: stderr).
    stream : file, optional
        The progress bar's stream (default stderr).
    """
    from .sweep_report import envelope_files, write_envelope

    say = say or (lambda line: print(f"gustfmu sweep: {line}", file=sys.stderr, flush=True))
    cases = read_cases(cases_path)
    check_limit("H_points", H_points, "--H-points")
    check_limit("communication_step", step, "--step")
    check_engine(scheduler, workers)
    inputs = list(cases[0].inputs)
    settings = sweep_settings(fmus, H_points, step)
    with claimed_folder(out, "sweep", ["results.csv", "results.parquet", SETTINGS_FILE, *envelope_files(inputs)]):
        same = _check_settings(Path(out), settings, force_new)
        results = SweepResults(out, inputs, settings)
        if not same:
            say(f"--force-new: the {len(results.rows)} rows of other settings in {Path(out) / 'results.csv'} are dropped")
            results.rows.clear()
        failed_before = {k for k, row in results.rows.items() if row["status"] == "error"} if retry_failed else set()
        todo = [c for c in cases if c.key not in results.rows or c.key in failed_before]
        retried = sum(c.key in failed_before for c in todo)
        if len(todo) - retried < len(cases):
            say(f"{len(cases) - len(todo) + retried} of {len(cases)} cases are in {Path(out) / 'results.csv'} already: "
                + f"{len(cases) - len(todo)} skipped" + (f", {retried} that failed run again" if retried else ""))
        progress = SweepProgress(len(cases), len(cases) - len(todo), stream)
        ran = failed = 0
        if todo:
            try:
                with dask_client(scheduler, workers) as client:
                    link = dashboard_address(client)
                    say(f"{len(todo)} cases on {len(client.scheduler_info()['workers'])} Dask workers"
                        + (f"; dashboard {link}" if link else ""))
                    tasks = ((c.inputs, fmus, H_points, step) for c in todo)
                    for index, future in map_as_finished(client, run_case, tasks):
                        row = _finished(future)
                        results.add(todo[index], row)
                        ran += 1
                        failed += row["status"] == "error"
                        progress.update(row["status"] == "error")
                        results.flush(at_most_every=1.0)
            finally:
                if ran:
                    results.flush()
        else:
            results.flush()  # nothing to run: the files are written as they are
        done = {c.key for c in cases}
        files = [results.folder / "results.csv", results.folder / "results.parquet", results.folder / SETTINGS_FILE]
        files += write_envelope([row for key, row in results.rows.items() if key in done], list(cases[0].inputs), results.folder)
        beyond = [str(row["case_id"]) for key, row in results.rows.items() if key in done and any(
            (row.get(k) or 0.0) > LINEAR_ANGLE_LIMIT for k in ("gust_angle_max", "alpha_max"))]
        return SweepSummary(len(cases), len(cases) - len(todo), ran, failed, files, beyond)


def _finished(future: Any) -> dict[str, Any]:
    """A finished task's row; a case that killed its workers (Dask gave up on it), or whose task
    failed outside its analysis, is an error row.

    Raises
    ------
    ValueError
        If Dask cancelled the task (the scheduler is lost): the sweep stops, its finished
        cases kept, and a rerun goes on.
    """
    from distributed import KilledWorker
    from distributed.utils import CancelledError

    try:
        return future.result()
    except KilledWorker as exc:
        return _error_row(f"the case's workers died ({exception_line(exc)})")
    except CancelledError:
        raise ValueError("Dask cancelled the cases in flight (the scheduler is lost?); the finished cases are "
                         "kept: rerun the sweep to go on") from None
    except Exception as exc:  # the task itself failed (its arguments or its result could not be moved)
        return _error_row(f"{type(exc).__name__}: {exception_line(exc)}")

