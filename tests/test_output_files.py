"""Writing output never destroys anything (issue: hardening): symlinks, devices, FIFOs, modes,
impossible paths, another filesystem's temp folder; and the command line's answers to them."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gustfmu.cli import main
from gustfmu.output_files import OutputError, write_output


def test_a_symlink_is_written_through(tmp_path):
    target = tmp_path / "t.csv"
    target.write_text("old")
    link = tmp_path / "l.csv"
    link.symlink_to(target.name)
    write_output(link, "new")
    assert link.is_symlink() and target.read_text() == "new"


@pytest.mark.parametrize("kind", ["fifo", "device", "directory"])
def test_fifos_devices_and_directories_are_refused(tmp_path, kind):
    if kind == "fifo":
        path = tmp_path / "pipe"
        os.mkfifo(path)
    elif kind == "device":
        path = Path("/dev/null")
    else:
        path = tmp_path / "folder"
        path.mkdir()
    before = os.stat(path).st_mode
    with pytest.raises(OutputError, match="is not a regular file|is a directory"):
        write_output(path, "x")
    assert os.stat(path).st_mode == before  # untouched: still a FIFO, a device, a folder


def test_modes_existing_kept_new_from_the_umask(tmp_path):
    old = tmp_path / "old.csv"
    old.write_text("x")
    old.chmod(0o640)
    write_output(old, "y")
    assert stat.S_IMODE(old.stat().st_mode) == 0o640
    previous = os.umask(0o027)
    try:
        write_output(tmp_path / "new.csv", "z")
    finally:
        os.umask(previous)
    assert stat.S_IMODE((tmp_path / "new.csv").stat().st_mode) == 0o640  # 0o666 & ~0o027
    assert not list(tmp_path.glob(".*"))  # nothing staged is left behind


@pytest.mark.parametrize("where", ["under a file", "proc"])
def test_impossible_paths_are_one_line(tmp_path, where):
    if where == "under a file":
        (tmp_path / "afile").write_text("x")
        path = tmp_path / "afile" / "x.csv"
    else:
        path = Path("/proc/gustfmu-no-such/x.csv")  # a filesystem that takes no new files
    with pytest.raises(OutputError) as info:
        write_output(path, "x")
    assert "\n" not in str(info.value) and str(path.parent) in str(info.value)


def _gust_file(tmp_path: Path) -> Path:
    t = np.arange(0, 51) * 2e-3
    src = tmp_path / "g.csv"
    src.write_text("time,w_G\n" + "".join(f"{float(a)!r},{float(np.sin(30 * a))!r}\n" for a in t))
    return src


def test_commands_answer_bad_outputs_with_one_line_and_exit_2(tmp_path, capsys, built_fmu):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "folder").mkdir()
    gust = _gust_file(tmp_path)
    cases = [
        ["simulate", "--gust", str(gust), "--out", "/dev/null", "--fmu", str(built_fmu)],
        ["simulate", "--gust", str(gust), "--out", str(tmp_path / "afile" / "x.csv"), "--fmu", str(built_fmu)],
        ["flutter", "--plot", str(tmp_path / "folder")],
        ["export-native", "--no-windows", "-o", str(tmp_path / "afile" / "n.fmu")],
        ["build-fmu", "-o", str(tmp_path / "folder")],
        ["paper", "--out", str(tmp_path / "afile"), "--fmu", str(built_fmu)],
    ]
    for argv in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("gustfmu: error: ") and "Traceback" not in err, (argv, err)
        assert any(word in err for word in ("is not a regular file", "is a directory", "is not a folder")), err
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode) and (tmp_path / "afile").read_text() == "x"


def test_simulate_writes_through_a_symlink(tmp_path, built_fmu):
    target = tmp_path / "t.csv"
    target.write_text("old")
    (tmp_path / "l.csv").symlink_to(target)
    assert main(["simulate", "--gust", str(_gust_file(tmp_path)), "--out", str(tmp_path / "l.csv"),
                 "--fmu", str(built_fmu)]) == 0
    assert (tmp_path / "l.csv").is_symlink() and target.read_text().startswith("time,h,alpha,beta")


def test_the_fmu_builds_with_the_temp_folder_on_another_filesystem(tmp_path):
    """TMPDIR on /dev/shm (tmpfs) and the FMU on this disk: staged beside the target, no
    cross-device rename."""
    assert os.stat("/dev/shm").st_dev != os.stat(tmp_path).st_dev  # the check can fail
    proc = subprocess.run([sys.executable, "-m", "gustfmu.cli", "build-fmu", "-o", str(tmp_path / "x" / "G.fmu")],
                          capture_output=True, text=True, timeout=300, env=dict(os.environ, TMPDIR="/dev/shm"))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert (tmp_path / "x" / "G.fmu").is_file() and sorted(p.name for p in (tmp_path / "x").iterdir()) == ["G.fmu"]


def test_a_closed_pipe_is_not_a_traceback():
    proc = subprocess.Popen([sys.executable, "-m", "gustfmu.cli", "frequency-response", "--json", "--points", "20000"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.read(1)
    proc.stdout.close()  # what `| head -c1` does
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=300) == 141 and "Traceback" not in err and "BrokenPipe" not in err, err
