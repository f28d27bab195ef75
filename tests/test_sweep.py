"""Load-case sweeps (``gustfmu sweep``): the case matrix's checks, resume keys, the envelope, and
sweeps on a real Dask cluster (``dask scheduler`` and two ``dask worker`` processes started here)."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from gustfmu.cli import main
from gustfmu.fmu_provider import SectionFmus
from gustfmu.sweep import SweepResults, case_key, read_cases, result_columns, run_case
from gustfmu.sweep_report import sweep_envelope

#: Cheap cases: two gust gradient distances and 0.1 s steps (the sweep machinery is under test,
#: not the loads' accuracy, which tests/test_loads.py checks).
FAST = ["--H-points", "2", "--step", "0.1"]
DASK = Path(sys.executable).parent / "dask"


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _matrix(path: Path) -> Path:
    """20 cases over airspeed, altitude and hinge stiffness; omega_beta = 20 flutters (at 0.3 m/s)."""
    rows = [f"c{i:02d},{U:g},{alt:g},{wb:g}" for i, (U, alt, wb) in enumerate(
        [(U, alt, wb) for U in (15.0, 20.0, 25.0, 28.0) for alt in (0.0, 3000.0) for wb in (60.0, 90.0, 120.0)][:19]
        + [(28.6, 0.0, 20.0)])]
    return _write(path, "case_id,U,altitude,omega_beta\n" + "\n".join(rows) + "\n")


def _rows(folder: Path) -> dict[str, dict[str, str]]:
    with open(folder / "results.csv", newline="") as f:
        return {r["case_id"]: r for r in csv.DictReader(f)}


@pytest.mark.parametrize(
    "content, message",
    [
        ("U,speed\n20,1\n", "line 1, column 2 'speed': unknown column; allowed: case_id, altitude, Fg"),
        ("U,U\n20,21\n", "line 1, column 2 'U': the column appears twice"),
        ("Fg,Zmo,R1,R2\n1,9000,0.8,0.7\n", "line 1: columns `Fg` and `Zmo`, `R1`, `R2` do not go together"),
        ("Zmo,R1\n9000,0.8\n", "line 1: columns `Zmo`, `R1` and `R2` go together"),
        ("U,altitude\n20,0\n21,fast\n", "row 2 (line 3), column `altitude`: 'fast' is not a number"),
        ("U,altitude\n20,0\n\n21,nan\n", "row 2 (line 4), column `altitude`: 'nan' is not finite"),
        ("U,altitude\n20,\n", "row 1 (line 2), column `altitude`: the value is empty"),
        ("U,altitude\n20,0,1\n", "row 1 (line 2): 3 fields, the header has 2"),
        ("case_id,U\na,20\na,21\n", "row 2 (line 3), column `case_id`: 'a' is also row 1's"),
        ("U,altitude\n20,0\n20.0,0e0\n", "row 2 (line 3): the same inputs as row 1 (a case runs once)"),
        ("U\n", "no cases, only a header"),
        ("", "the file is empty"),
    ],
)
def test_a_bad_matrix_is_one_line_naming_row_and_column(tmp_path, capsys, content, message):
    cases = _write(tmp_path / "cases.csv", content)
    with pytest.raises(ValueError, match="^" + str(cases).replace(".", r"\.") + ": "):
        read_cases(cases)
    assert main(["sweep", str(cases), "--out", str(tmp_path / "out"), "--fmu", str(tmp_path / "unused.fmu")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "out").exists() and not (tmp_path / "unused.fmu").exists()  # refused before anything runs


@pytest.mark.parametrize(
    "options, message",
    [
        (["--workers", "0"], "`workers` = 0 is out of range: it must be in [1, 64]"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:9"], "`workers` goes with the local cluster"),
        (["--H-points", "1"], "`--H-points` = 1 is out of range: it must be in [2, 1000]"),
        (["--scheduler", "tcp://127.0.0.1:9"], "`scheduler` = 'tcp://127.0.0.1:9': no Dask scheduler answers there"),
    ],
)
def test_bad_sweep_options_are_one_line(tmp_path, capsys, monkeypatch, built_fmu, options, message):
    from gustfmu.engine import ENGINE_DEFAULTS

    monkeypatch.setitem(ENGINE_DEFAULTS, "connect_timeout", 1.0)
    cases = _write(tmp_path / "cases.csv", "U\n20\n")
    assert main(["sweep", str(cases), "--out", str(tmp_path / "out"), "--fmu", str(built_fmu), *options]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not list((tmp_path / "out").glob("results.*"))


def test_cases_keys_and_default_ids(tmp_path):
    cases = read_cases(_write(tmp_path / "c.csv", "\ufeffU, altitude\n20,0\n\n25,1000\n"))  # BOM, spaces, blank line
    assert [c.case_id for c in cases] == ["1", "2"] and cases[1].inputs == {"U": 25.0, "altitude": 1000.0}
    assert cases[0].key == case_key({"altitude": 0.0, "U": 20.0}) != cases[1].key


def test_results_round_trip_and_refuse_another_matrix(tmp_path):
    """Rows written to results.csv read back exactly (the resume keys with them), parquet holds the
    same; a folder of a sweep over other inputs is refused."""
    cases = read_cases(_write(tmp_path / "c.csv", "case_id,U\na,20.1\nb,0.1\n"))
    results = SweepResults(tmp_path / "out", ["U"])
    ok = {"status": "ok", "error": "", "flutter_speed": 36.6, "stable": True,
          **{c: 1 / 3 for c in result_columns([]) if c not in ("case_id", "status", "error", "flutter_speed", "stable")}}
    results.add(cases[0], ok)
    results.add(cases[1], {"status": "error", "error": "out of range", "flutter_speed": None, "stable": None})
    results.add(cases[0], {**ok, "design_h": 99.0})  # a second finish of the same case is not a row
    results.flush()
    again = SweepResults(tmp_path / "out", ["U"])
    assert again.rows == results.rows and set(again.rows) == {c.key for c in cases}
    table = pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()
    assert [r["design_h"] for r in table] == [1 / 3, None] and table[0]["stable"] is True and table[1]["error"] == "out of range"
    with pytest.raises(ValueError, match="holds a sweep of the inputs U, not of altitude; give another --out"):
        SweepResults(tmp_path / "out", ["altitude"])


def test_a_case_that_flutters_or_is_out_of_range_is_an_error_row(built_fmu):
    flutter = run_case({"omega_beta": 20.0}, SectionFmus(built_fmu), 2, 0.05)
    assert flutter["status"] == "error" and "at or above the flutter speed 0.295347 m/s" in flutter["error"]
    assert flutter["stable"] is False and flutter["flutter_speed"] == pytest.approx(0.2953, abs=1e-4)
    bad = run_case({"rho": -1.0}, SectionFmus(built_fmu), 2, 0.05)
    assert bad["status"] == "error" and "`rho` = -1.0 is out of range" in bad["error"] and bad["stable"] is None


# ------------------------------------------------------------------ a real cluster
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(procs: list[subprocess.Popen]) -> None:
    """SIGTERM each (the workers before the scheduler they would wait for), SIGKILL after 10 s."""
    for p in reversed(procs):
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """``dask scheduler`` and two ``dask worker`` processes on localhost (one thread each, no nanny,
    so that a worker is one process); every process is stopped at the end."""
    temp = tmp_path_factory.mktemp("cluster_tmp")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", TMPDIR=str(temp))
    address = f"tcp://127.0.0.1:{_free_port()}"
    procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                               "--no-dashboard"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen([str(DASK), "worker", address, "--nthreads", "1", "--no-nanny",
                                           "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        yield address, procs
    finally:
        _stop(procs)
        assert all(p.poll() is not None for p in procs)


@pytest.fixture(scope="module")
def local_run(tmp_path_factory, built_fmu):
    """The 20-case matrix on the default local cluster (two workers)."""
    folder = tmp_path_factory.mktemp("sweep")
    proc = subprocess.run([sys.executable, "-m", "gustfmu.cli", "sweep", str(_matrix(folder / "cases.csv")), "--out",
                           str(folder / "local"), "--workers", "2", "--fmu", str(built_fmu), *FAST],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return folder, proc


def test_local_sweep_rows_progress_and_envelope(local_run):
    folder, proc = local_run
    rows = _rows(folder / "local")
    assert len(rows) == 20 and list(next(iter(rows.values()))) == result_columns(["U", "altitude", "omega_beta"])
    assert [i for i, r in rows.items() if r["status"] == "error"] == ["c19"]  # omega_beta = 20 flutters
    assert "flutter speed 0.295347 m/s" in rows["c19"]["error"] and rows["c19"]["stable"] == "false"
    ok = [r for r in rows.values() if r["status"] == "ok"]
    assert all(r["stable"] == "true" and float(r["design_lift"]) > float(r["discrete_max_lift"]) > 0 for r in ok)
    # U_sigma A_bar: the design value takes the exact von Karman spectrum's A_bar, within 1 % of the
    # ninth-order fit's A_bar of its column (and not equal to it)
    assert all(0 < abs(float(r["design_M_alpha"]) / (float(r["U_sigma"]) * float(r["A_bar_M_alpha"])) - 1) < 1e-2
               for r in ok)
    assert "sweep [" in proc.stderr and "20/20 done, 1 failed" in proc.stderr and "cases/min" in proc.stderr
    envelope = (folder / "local" / "envelope.md").read_text()
    top = max(ok, key=lambda r: float(r["design_lift"]))
    assert f"| lift | N/m | {float(top['design_lift']):.6g} | {top['case_id']} |" in envelope
    assert "| c19 | airspeed U = 28.6 m/s is at or above the flutter speed" in envelope
    for name in ("U", "altitude", "omega_beta", "lift_M_alpha"):
        assert (folder / "local" / f"envelope_{name}.png").read_bytes()[:4] == b"\x89PNG"
    assert len(pq.read_table(folder / "local" / "results.parquet")) == 20


def test_cluster_sweep_equals_the_local_run_and_resumes(cluster, local_run, built_fmu):
    address, _ = cluster
    folder, _ = local_run
    argv = [sys.executable, "-m", "gustfmu.cli", "sweep", str(folder / "cases.csv"), "--out", str(folder / "cluster"),
            "--scheduler", address, "--fmu", str(built_fmu), *FAST]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "20 cases on 2 Dask workers" in proc.stderr
    assert _rows(folder / "cluster") == _rows(folder / "local")  # every value, to the last digit
    before = (folder / "cluster" / "results.csv").read_text()
    again = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr[-3000:]
    # the failed case (c19 flutters) is run again, and fails again in its place
    assert "20 of 20 cases are in" in again.stderr and "19 skipped, 1 that failed run again" in again.stderr
    assert "20 cases: 19 done before, 1 run now, 1 of them failed" in again.stdout
    assert (folder / "cluster" / "results.csv").read_text() == before


def test_a_worker_killed_mid_sweep_does_not_stop_it(cluster, local_run, built_fmu):
    """SIGKILL one of the two workers while the sweep runs: Dask reruns its task on the other,
    and every case is in results.csv once, equal to the local run."""
    address, procs = cluster
    folder, _ = local_run
    out = folder / "killed"
    sweep = subprocess.Popen([sys.executable, "-m", "gustfmu.cli", "sweep", str(folder / "cases.csv"), "--out", str(out),
                              "--scheduler", address, "--fmu", str(built_fmu), *FAST],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and sweep.poll() is None:
            if (out / "results.csv").is_file() and _rows(out):  # the first row (the next flush is 1 s later)
                break
            time.sleep(0.1)
        assert sweep.poll() is None, "the sweep ended before a worker could be killed"
        procs[1].kill()  # a worker, mid-sweep (it holds a case: the other worker is as busy)
        procs[1].wait()
        stdout, stderr = sweep.communicate(timeout=600)
    finally:
        if sweep.poll() is None:
            sweep.kill()
            sweep.wait()
    assert sweep.returncode == 0, stderr[-3000:]
    with open(out / "results.csv", newline="") as f:
        ids = [r["case_id"] for r in csv.DictReader(f)]
    assert sorted(ids) == sorted(set(ids)) and len(ids) == 20
    assert _rows(out) == _rows(folder / "local")


N_INTERRUPTED = 32


def test_an_interrupted_sweep_keeps_its_rows_and_a_rerun_finishes_it(tmp_path, built_fmu):
    """SIGINT while cases run: exit 130 at once, the finished rows kept, no worker or unzipped FMU
    left; the rerun runs only the rest, and every case is in results.csv once."""
    # The signal follows the first flush of results.csv (at the first row); the sweep must still be
    # running then, and its next flush comes a second later: enough cases that they take longer
    # (a case takes about 0.1 s on each of the two workers).
    airspeeds = [12 + 0.25 * i for i in range(N_INTERRUPTED)]
    cases = _write(tmp_path / "cases.csv", "U\n" + "\n".join(f"{U:g}" for U in airspeeds) + "\n")
    temp = tmp_path / "tmp"
    temp.mkdir()
    argv = [sys.executable, "-m", "gustfmu.cli", "sweep", str(cases), "--out", str(tmp_path / "out"), "--workers", "2",
            "--fmu", str(built_fmu), *FAST]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, TMPDIR=str(temp)))
    deadline = time.monotonic() + 300
    while proc.poll() is None and time.monotonic() < deadline:
        if (tmp_path / "out" / "results.csv").is_file() and _rows(tmp_path / "out"):
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 130, proc.stderr.read()[-2000:]
    kept = _rows(tmp_path / "out")
    assert 1 <= len(kept) < N_INTERRUPTED and not list(temp.iterdir())
    rerun = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr[-3000:]
    assert f"{N_INTERRUPTED} cases: {len(kept)} done before, {N_INTERRUPTED - len(kept)} run now" in rerun.stdout
    with open(tmp_path / "out" / "results.csv", newline="") as f:
        assert sorted(int(r["case_id"]) for r in csv.DictReader(f)) == list(range(1, N_INTERRUPTED + 1))
    assert {k: v for k, v in _rows(tmp_path / "out").items() if k in kept} == kept


@pytest.mark.parametrize("damage", ["truncated", "not a number"])
def test_a_damaged_results_file_is_one_line_naming_it(tmp_path, damage):
    """A results.csv cut off mid-row (a full disk, a kill) or edited by hand: the resume names the
    file and the line, before anything runs."""
    from gustfmu.output_files import claimed_folder
    from gustfmu.sweep import SweepResults, result_columns

    columns = result_columns(["U"])
    row = ["a", "20", "ok", "", *["1"] * (len(columns) - 4)]
    if damage == "truncated":
        row = row[:7]
    else:
        row[1] = "fast"
    with claimed_folder(tmp_path, "sweep", ["results.csv"]):
        (tmp_path / "results.csv").write_text(",".join(columns) + "\n" + ",".join(row) + "\n")
    with pytest.raises(ValueError, match=r"results.csv: line 2: .*give another --out") as info:
        SweepResults(tmp_path, ["U"])
    assert "\n" not in str(info.value)


# ------------------------------------------------------------------ one bad case, a big matrix
def test_every_exception_of_a_case_is_its_error_row(tmp_path, built_fmu, monkeypatch):
    """An exception inside a case's analysis (an OverflowError here, injected) is that case's error
    row naming it; in a sweep, a case out of range (omega_h = 1e200) is an error row and the other
    case of the sweep is analysed."""
    import gustfmu.sweep

    def overflow(*args, **kwargs):
        raise OverflowError("math range error")

    with monkeypatch.context() as patch:
        patch.setattr(gustfmu.sweep, "run_loads", overflow)
        row = run_case({"omega_h": 6.283}, SectionFmus(built_fmu), 2, 0.1)
    assert row["status"] == "error" and row["error"] == "OverflowError: math range error", row
    cases = _write(tmp_path / "cases.csv", "case_id,omega_h\nbad,1e200\ngood,6.283\n")
    assert main(["sweep", str(cases), "--out", str(tmp_path / "out"), "--workers", "1", "--fmu", str(built_fmu), *FAST]) == 0
    rows = _rows(tmp_path / "out")
    assert rows["bad"]["status"] == "error" and "`omega_h` = 1e+200 is out of range" in rows["bad"]["error"]
    assert rows["good"]["status"] == "ok" and float(rows["good"]["design_lift"]) > 0
    assert math.degrees(float(rows["good"]["gust_angle_max"])) > 30  # U_ds / U at the paper's point: 31 deg
    envelope = (tmp_path / "out" / "envelope.md").read_text()
    assert "| bad | \\`omega\\_h\\` = 1e+200 is out of range" in envelope  # Markdown-escaped


def test_an_interrupt_of_a_sweep_of_100000_cases_is_prompt(tmp_path, built_fmu):
    """100,000 cases (each refused at once by its worker: rho < 0): the first rows come as for a
    small matrix, and SIGINT stops it with exit 130, one line and the finished rows kept, in
    far less time than the sweep took to start."""
    cases = _write(tmp_path / "cases.csv", "rho\n" + "\n".join(str(-i) for i in range(1, 100_001)) + "\n")
    out = tmp_path / "out"
    started = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "gustfmu.cli", "sweep", str(cases), "--out", str(out), "--workers",
                             "1", "--fmu", str(built_fmu), *FAST], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = started + 600
        while proc.poll() is None and time.monotonic() < deadline and not (out / "results.csv").is_file():
            time.sleep(0.05)
        baseline = time.monotonic() - started  # reading the matrix, starting the cluster, the first case
        assert proc.poll() is None, proc.stderr.read()[-2000:]
        time.sleep(2)
        proc.send_signal(signal.SIGINT)
        interrupted = time.monotonic()
        _, stderr = proc.communicate(timeout=600)
        took = time.monotonic() - interrupted
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130 and took < max(10.0, baseline), (took, baseline, stderr[-2000:])
    assert [line for line in stderr.splitlines() if not line.startswith("sweep [")] == [
        "gustfmu sweep: 100000 cases on 1 Dask workers", "gustfmu: interrupted"], stderr[-2000:]
    rows = _rows(out)
    assert len(rows) >= 1 and all(r["status"] == "error" and "`rho`" in r["error"] for r in rows.values())


# ------------------------------------------------------------------ security
def test_case_ids_are_escaped_for_csv_and_markdown(tmp_path):
    """case_id values that a spreadsheet runs as formulas, or that break a Markdown table (a
    `|`, a line break), are escaped in results.csv and envelope.md, and read back exactly."""
    from gustfmu.sweep_report import envelope_markdown

    ids = ["=HYPERLINK(\"http://x\")", "+1+1", "@SUM(A1)", "-2+3", "'quoted", "a|b\nc", "-5", "plain"]
    cases = read_cases(_write(tmp_path / "c.csv", "case_id,U\n" + "".join(
        '"' + i.replace('"', '""') + f'",{20 + k}\n' for k, i in enumerate(ids))))
    assert [c.case_id for c in cases] == ids
    results = SweepResults(tmp_path / "out", ["U"])
    for case in cases:
        results.add(case, {"status": "error", "error": f"bad | {case.case_id}", "flutter_speed": None, "stable": None})
    results.flush()
    with open(tmp_path / "out" / "results.csv", newline="") as f:
        cells = [r[0] for r in csv.reader(f)][1:]
    assert cells == ["'" + i for i in ids[:5]] + ids[5:]  # -5 is a number, not a formula
    assert [r["case_id"] for r in SweepResults(tmp_path / "out", ["U"]).rows.values()] == ids
    table = [line for line in envelope_markdown(sweep_envelope(list(results.rows.values()), ["U"]), []).splitlines()
             if line.startswith("| ")]
    assert len(table) == 1 + len(ids) and all(line.replace("\\|", "").count("|") == 3 for line in table), table
    assert "| a\\|b c | bad \\| a\\|b c |" in table


def test_a_rerun_retries_the_failed_cases_unless_told_not_to(tmp_path, capsys, built_fmu):
    """A failed case (U = 40 m/s flutters) is run again by a rerun, its row replaced, not added;
    with --no-retry-failed it counts as done."""
    cases = _write(tmp_path / "cases.csv", "case_id,U\nflutters,40\n")
    argv = ["sweep", str(cases), "--out", str(tmp_path / "out"), "--workers", "1", "--fmu", str(built_fmu), *FAST]
    assert main(argv) == 0 and "1 cases: 0 done before, 1 run now, 1 of them failed" in capsys.readouterr().out
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "1 cases: 0 done before, 1 run now, 1 of them failed" in captured.out
    assert "0 skipped, 1 that failed run again" in captured.err
    assert list(_rows(tmp_path / "out")) == ["flutters"]
    assert main([*argv, "--no-retry-failed"]) == 0
    assert "1 cases: 1 done before, 0 run now" in capsys.readouterr().out


def test_a_rerun_with_other_settings_is_refused_unless_force_new(tmp_path, capsys, built_fmu):
    """The settings (--H-points, --step, the FMU's hash, gustfmu's version) are recorded in sweep-settings.json
    and in the Parquet metadata; a rerun with another --H-points or another FMU file refuses in one line naming
    what differs; --force-new drops the rows and runs every case; results without settings are refused too."""

    from gustfmu.sweep import SETTINGS_FILE

    cases = _write(tmp_path / "cases.csv", "case_id,U\na,20\n")
    out = tmp_path / "out"
    argv = ["sweep", str(cases), "--out", str(out), "--workers", "1", "--fmu", str(built_fmu), *FAST]
    assert main(argv) == 0
    capsys.readouterr()
    settings = json.loads((out / SETTINGS_FILE).read_text())
    assert settings["fmu"]["kind"] == "file" and len(settings["fmu"]["sha256"]) == 64 and settings["gustfmu"]
    assert json.loads(pq.read_metadata(out / "results.parquet").metadata[b"gustfmu.sweep-settings"]) == settings
    H_points = FAST[FAST.index("--H-points") + 1]
    other = [*argv[:-len(FAST)], *[str(int(H_points) + 1) if v == H_points else v for v in FAST]]
    assert main(other) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"H_points {int(H_points)} -> {int(H_points) + 1}" in err and "--force-new" in err
    copy = tmp_path / "copy.fmu"
    copy.write_bytes(built_fmu.read_bytes() + b"\0")  # another file: another hash (a zip with a trailing byte)
    assert main([*argv[:-len(FAST) - 2], "--fmu", str(copy), *FAST]) == 2
    assert "fmu {'kind': 'file', 'sha256'" in capsys.readouterr().err
    assert main([*other, "--force-new"]) == 0
    captured = capsys.readouterr()
    assert "1 cases: 0 done before, 1 run now" in captured.out and "the 1 rows of other settings" in captured.err
    assert json.loads((out / SETTINGS_FILE).read_text())["H_points"] == int(H_points) + 1
    (out / SETTINGS_FILE).unlink()
    assert main(other) == 2 and "has no readable sweep-settings.json" in capsys.readouterr().err
