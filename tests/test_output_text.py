"""Every file every command writes reads back: CSV with the ``csv`` module and with pandas (plain
numbers that round-trip, never a type's repr such as ``np.float64(...)``), JSON, Markdown
tables of even rows, PNG, Parquet, zip archives. A new command joins by adding a row."""

from __future__ import annotations

import csv
import json
import re
import math
import zipfile
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest

from gustfmu.cli import main

#: Text columns of the CSV files (all the other columns are numbers, or empty where not computed).
TEXT_COLUMNS = {"case_id", "status", "error", "stable"}
FAST = ["--H-points", "2", "--step", "0.1"]


def _gust(folder: Path) -> Path:
    path = folder / "gust.csv"
    path.write_text("time,w_G\n" + "".join(f"{k * 0.01!r},{math.sin(k / 10)!r}\n" for k in range(101)))
    return path


def _cases(folder: Path) -> Path:
    path = folder / "cases.csv"
    path.write_text('case_id,U\n"=1+1",20\nb,18\nflutters,40\n')  # U = 40 m/s flutters: an error row
    return path


#: ``command: argv(tmp, fmus)``; ``fmus`` has "python" and "native". Each writes under ``tmp / "out"``.
COMMANDS: dict[str, Callable[[Path, dict[str, Path]], list[str]]] = {
    "simulate": lambda tmp, f: ["simulate", "--gust", str(_gust(tmp)), "--out", str(tmp / "out" / "r.csv"),
                                "--fmu", str(f["python"])],
    "worst-case": lambda tmp, f: ["worst-case", "--fmu", str(f["native"]), "--input", "w_G", "--output", "h,lift",
                                  "--dt", "0.01", "--out", str(tmp / "out")],
    "sweep": lambda tmp, f: ["sweep", str(_cases(tmp)), "--out", str(tmp / "out"), "--workers", "1", "--fmu",
                             str(f["python"]), *FAST],
    "loads": lambda tmp, f: ["loads", "--H-points", "2", "--set", "rho=1.2256", "--fmu", str(f["native"]),
                             "--out", str(tmp / "out")],
    "design-gla": lambda tmp, f: ["design-gla", "-o", str(tmp / "out" / "c.json")],
    "gla": lambda tmp, f: ["gla", "--controller", str(_controller(tmp)), "--fmu", str(f["native"]), "--set",
                           "rho=1.2256", "--H-points", "2", "--no-libcosim", "--out", str(tmp / "out")],
}


def _controller(tmp: Path) -> Path:
    assert main(["design-gla", "-o", str(tmp / "c.json")]) == 0
    return tmp / "c.json"


def _number_or_empty(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return text == ""
    return True


def _check_csv(path: Path) -> None:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert body and all(len(r) == len(header) for r in body), path
    numeric = [j for j, name in enumerate(header) if name not in TEXT_COLUMNS]
    bad = [r[j] for r in body for j in numeric if not _number_or_empty(r[j])]
    assert not bad, (path, bad[:3])
    frame = pd.read_csv(path, keep_default_na=False, na_values=[""])
    assert list(frame.columns) == header and len(frame) == len(body), path
    for j in numeric:
        column = frame[header[j]]
        assert pd.api.types.is_float_dtype(column) or pd.api.types.is_integer_dtype(column), (path, header[j])
        assert [float(r[j]) if r[j] else None for r in body] == [None if pd.isna(v) else float(v) for v in column]


def _check_markdown(path: Path) -> None:
    text = path.read_text()
    assert "np.float" not in text and "np.int" not in text, path
    table: list[int] = []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            table.append(line.replace("\\|", "").count("|"))
        elif table:
            assert len(set(table)) == 1, (path, table)  # every row of a table has the header's cells
            table = []


def _check(path: Path) -> None:
    suffix = path.suffix
    if suffix == ".csv":
        _check_csv(path)
    elif suffix == ".json":
        assert "np.float" not in path.read_text()
        json.loads(path.read_text())
    elif suffix == ".md":
        _check_markdown(path)
    elif suffix == ".png":
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", path
    elif suffix == ".parquet":
        assert len(pq.read_table(path)) == len(pd.read_parquet(path)) > 0
    elif suffix in (".fmu", ".ssp"):
        assert zipfile.ZipFile(path).testzip() is None
    elif path.name == ".gustfmu.lock":  # the result folder's lock: who wrote there last
        assert re.fullmatch(r"gustfmu [a-z-]+ \(pid \d+\)\n", path.read_text()), path.read_text()
    else:
        pytest.fail(f"{path}: a file of a kind this test does not read back")


@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_file_a_command_writes_reads_back(command, tmp_path, built_fmu, native_fmu):
    argv = COMMANDS[command](tmp_path, {"python": built_fmu, "native": native_fmu})
    assert main(argv) == 0
    written = sorted(p for p in (tmp_path / "out").rglob("*") if p.is_file())
    assert written
    for path in written:
        _check(path)
