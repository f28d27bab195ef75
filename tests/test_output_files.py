"""Writing output never destroys anything (issue: hardening): symlinks, devices, FIFOs, modes,
impossible paths, another filesystem's temp folder; and the command line's answers to them."""

from __future__ import annotations

import json
import re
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


# ---------------------------------------------------------------- folders of results (issue 24, item 1)
from gustfmu.output_files import MANIFEST, claimed_folder, result_folder  # noqa: E402


def _user_files(folder: Path) -> dict[str, bytes]:
    """What the user had in ``folder``: every file but gustfmu's own, by relative path."""
    folder.mkdir(exist_ok=True)
    (folder / "sub").mkdir(exist_ok=True)
    (folder / "notes").write_text("mine")
    (folder / "sub" / "data.csv").write_text("1,2\n")
    return {"notes": b"mine", "sub/data.csv": b"1,2\n"}


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def _write(staging: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        (staging / name).parent.mkdir(parents=True, exist_ok=True)
        write_output(staging / name, text)


def test_a_result_folder_replaces_only_its_own_files(tmp_path):
    folder = tmp_path / "d"
    mine = _user_files(folder)
    with result_folder(folder, "job") as staging:
        _write(staging, {"report.md": "1", "figs/a.png": "a1", "figs/b.png": "b1"})
    (folder / "report.md").chmod(0o640)
    with result_folder(folder, "job") as staging:  # the second set has no figs/b.png
        _write(staging, {"report.md": "2", "figs/a.png": "a2"})
    tree = _tree(folder)
    assert {k: tree[k] for k in mine} == mine
    assert tree["report.md"] == b"2" and tree["figs/a.png"] == b"a2" and "figs/b.png" not in tree
    assert stat.S_IMODE((folder / "report.md").stat().st_mode) == 0o640  # the earlier file's mode
    assert set(tree) == {*mine, "report.md", "figs/a.png", MANIFEST, ".gustfmu.lock"}
    manifest = json.loads((folder / MANIFEST).read_text())
    assert manifest["files"] == {"figs/a.png": "job", "report.md": "job"}
    with result_folder(folder, "job") as staging:  # a set without figs/: its emptied folder goes too
        _write(staging, {"report.md": "3"})
    assert not (folder / "figs").exists() and (folder / "sub").is_dir()


def test_a_run_that_fails_leaves_the_earlier_results_whole(tmp_path):
    folder = tmp_path / "d"
    mine = _user_files(folder)
    with result_folder(folder, "job") as staging:
        _write(staging, {"report.md": "1", "results.json": "{}"})
    before = _tree(folder)
    with pytest.raises(RuntimeError, match="part-way"):
        with result_folder(folder, "job") as staging:
            _write(staging, {"report.md": "2"})
            raise RuntimeError("failed part-way")
    assert _tree(folder) == before and {k: before[k] for k in mine} == mine
    assert sorted(p.name for p in folder.iterdir() if p.name.startswith(".")) == [MANIFEST, ".gustfmu.lock"]


def test_the_user_file_under_a_result_name_is_refused_before_the_work(tmp_path):
    folder = tmp_path / "d"
    folder.mkdir()
    (folder / "report.md").write_text("the user's report")
    ran = []
    with pytest.raises(OutputError, match=r"report.md: exists and was not written by gustfmu"):
        with result_folder(folder, "job", expected=("report.md",)):
            ran.append(1)
    assert not ran and (folder / "report.md").read_text() == "the user's report"
    # a name found only at the end: nothing is replaced, the user's file kept
    with pytest.raises(OutputError, match=r"report.md: exists and was not written by gustfmu"):
        with result_folder(folder, "job") as staging:
            _write(staging, {"a.txt": "1", "report.md": "2"})
    assert (folder / "report.md").read_text() == "the user's report" and not (folder / "a.txt").exists()


@pytest.mark.parametrize("marker", [".git", ".hg", ".svn"])
def test_the_top_of_a_checkout_is_refused(tmp_path, marker):
    (tmp_path / marker).mkdir()
    (tmp_path / "README.md").write_text("x")
    with pytest.raises(OutputError, match=rf"is the top of a checkout \({marker}\)"):
        with result_folder(tmp_path, "job"):
            pass
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([marker, "README.md"])


def test_a_second_command_in_the_same_folder_is_refused(tmp_path):
    with claimed_folder(tmp_path, "sweep", ["results.csv"]):
        with pytest.raises(OutputError, match=r"gustfmu sweep \(pid \d+\) is writing there"):
            with result_folder(tmp_path, "loads"):
                pass
    with result_folder(tmp_path, "loads") as staging:  # free again
        _write(staging, {"loads.json": "{}"})
    assert json.loads((tmp_path / MANIFEST).read_text())["files"] == {"loads.json": "loads", "results.csv": "sweep"}


def test_a_failed_rename_puts_every_earlier_file_back(tmp_path, monkeypatch):
    import gustfmu.output_files as of

    with result_folder(tmp_path, "job") as staging:
        _write(staging, {"a.txt": "a1", "b.txt": "b1", "c.txt": "c1"})
    before = _tree(tmp_path)
    real, calls = os.rename, []

    def rename(src, dst):
        calls.append(dst)
        if len(calls) == 4:  # a.txt retired and replaced, b.txt retired, then the new b.txt fails
            raise OSError(28, "No space left on device")
        real(src, dst)

    monkeypatch.setattr(of.os, "rename", rename)
    with pytest.raises(OutputError, match="could not be put in place .No space left on device.; the earlier ones"):
        with result_folder(tmp_path, "job") as staging:
            _write(staging, {"a.txt": "a2", "b.txt": "b2"})
    assert _tree(tmp_path) == before


def test_a_mount_point_is_a_result_folder_like_any_other(tmp_path):
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    folder = tmp_path / "mnt"
    folder.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(folder)]).returncode:
        pytest.skip("this machine does not let us mount a tmpfs")
    try:
        mine = _user_files(folder)
        for text in ("1", "2"):
            with result_folder(folder, "job") as staging:
                _write(staging, {"report.md": text})
        tree = _tree(folder)
        assert tree["report.md"] == b"2" and {k: tree[k] for k in mine} == mine
        assert not [p for p in folder.iterdir() if p.name.startswith(".gustfmu-staging")]
    finally:
        subprocess.run(["umount", str(folder)], check=True)


@pytest.mark.parametrize("argv", [
    ["paper", "--out", "{d}"],
    ["loads", "--out", "{d}"],
    ["gla", "--controller", "{ctrl}", "--out", "{d}"],
    ["worst-case", "--fmu", "{fmu}", "--input", "w_G", "--output", "h", "--out", "{d}"],
    ["cross-check", "-o", "{d}"],
    ["lco", "--case", "conner1997", "--U", "5:6:1", "--out", "{d}"],
])
def test_every_folder_command_refuses_a_checkout_before_any_work(tmp_path, capsys, argv):
    """The pattern over every command that writes a folder; a new one joins by adding a row."""
    d = tmp_path / "repo"
    (d / ".git").mkdir(parents=True)
    (d / "README.md").write_text("x")
    ctrl = tmp_path / "ctrl.json"
    ctrl.write_text(json.dumps({"inputs": ["h"], "outputs": ["beta_c"], "A": [], "B": [], "C": [], "D": [[0.0]]}))
    fake_fmu = tmp_path / "x.fmu"
    fake_fmu.write_bytes(b"not run")
    argv = [a.format(d=d, ctrl=ctrl, fmu=fake_fmu) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is the top of a checkout (.git)" in err, err
    assert sorted(p.name for p in d.iterdir()) == [".git", "README.md"]


def test_the_paper_command_keeps_the_user_files_and_old_results_on_failure(tmp_path, monkeypatch):
    import gustfmu.paper

    out = tmp_path / "d"
    mine = _user_files(out)

    def fake_run(staging, final, *args):
        write_output(staging / "report.md", "report")
        write_output(staging / "results.json", '{"checks": []}')
        return {"checks": []}

    monkeypatch.setattr(gustfmu.paper, "_run_paper_in", fake_run)
    assert main(["paper", "--out", str(out)]) == 0
    before = _tree(out)
    assert {k: before[k] for k in mine} == mine and before["report.md"] == b"report"

    def failing_run(staging, final, *args):
        write_output(staging / "report.md", "half")
        raise KeyboardInterrupt

    monkeypatch.setattr(gustfmu.paper, "_run_paper_in", failing_run)
    with pytest.raises(KeyboardInterrupt):
        gustfmu.paper.run_paper(out)
    assert _tree(out) == before


def test_a_second_sweep_into_a_folder_in_use_is_refused(tmp_path, capsys):
    cases = tmp_path / "cases.csv"
    cases.write_text("omega_beta\n60\n")
    out = tmp_path / "out"
    with claimed_folder(out, "sweep", ["results.csv"]):  # the first sweep, still running
        assert main(["sweep", str(cases), "--out", str(out), "--fmu", "native"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "gustfmu sweep (pid" in err and "is writing there" in err, err


def test_an_interrupt_during_the_renames_waits_for_them(tmp_path, monkeypatch):
    """SIGINT in the middle of putting the files in place: the new set is whole, then the interrupt."""
    import signal

    import gustfmu.output_files as of

    real, calls = os.rename, []

    def rename(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            signal.raise_signal(signal.SIGINT)
        real(src, dst)

    monkeypatch.setattr(of.os, "rename", rename)
    with pytest.raises(KeyboardInterrupt):
        with result_folder(tmp_path, "job") as staging:
            _write(staging, {"a.txt": "a", "b.txt": "b", "c.txt": "c"})
    tree = _tree(tmp_path)
    assert (tree["a.txt"], tree["b.txt"], tree["c.txt"]) == (b"a", b"b", b"c")
    assert json.loads(tree[MANIFEST])["files"] == {"a.txt": "job", "b.txt": "job", "c.txt": "job"}


# ---------------------------------------------------------------- the commands added since (issue 23)
#: The output options of the commands added since issue 24: (argv with {out}, the kind of output).
NEW_OUTPUTS = {
    "loads": (["loads", "--out", "{out}"], "folder"),
    "sweep": (["sweep", "{cases}", "--out", "{out}", "--fmu", "{fmu}"], "folder"),
    "gla": (["gla", "--controller", "{ctrl}", "--fmu", "{fmu}", "--out", "{out}"], "folder"),
    "worst-case": (["worst-case", "--fmu", "{fmu}", "--input", "w_G", "--output", "h", "--out", "{out}"], "folder"),
    "cross-check": (["cross-check", "-o", "{out}"], "folder"),
    "design-gla": (["design-gla", "-o", "{out}"], "file"),
    "export-controller": (["export-controller", "{ctrl}", "-o", "{out}", "--no-windows"], "file"),
}
#: target -> (the kinds of output it is refused as, what the one line says)
BAD_TARGETS = {
    "link to a file": ("folder", "is not a folder"),
    "link to a folder": ("file", "is a directory"),
    "folder": ("file", "is a directory"),
    "regular file": ("folder", "is not a folder"),
    "fifo": ("file folder", "is not a regular file|is not a folder"),
    "/dev/null": ("file folder", "is not a regular file|is not a folder"),
    "/dev/full": ("file folder", "is not a regular file|is not a folder"),
    "fifo lock": ("folder", r"\.gustfmu\.lock: is not a regular file"),
    "fifo manifest": ("folder", r"\.gustfmu-manifest\.json: is not a regular file"),
    "dangling manifest link": ("folder", r"\.gustfmu-manifest\.json: is not a regular file"),
}


def _bad_target(tmp_path: Path, target: str) -> Path:
    """Make ``target`` (a key of :data:`BAD_TARGETS`) beside the user's files; returns the path to give."""
    (tmp_path / "mine.txt").write_text("mine")
    (tmp_path / "mine").mkdir()
    if target.startswith("/dev/"):
        return Path(target)
    path = tmp_path / "target"
    if target == "link to a file":
        path.symlink_to(tmp_path / "mine.txt")
    elif target == "link to a folder" or target == "folder":
        path.mkdir() if target == "folder" else path.symlink_to(tmp_path / "mine")
    elif target == "regular file":
        path.write_text("mine")
    elif target == "fifo":
        os.mkfifo(path)
    else:  # a folder whose lock or manifest is not a regular file
        path.mkdir()
        inside = path / (".gustfmu.lock" if target == "fifo lock" else MANIFEST)
        os.mkfifo(inside) if target.startswith("fifo") else inside.symlink_to(tmp_path / "nowhere")
    return path


def _state(tmp_path: Path) -> dict[str, tuple[int, bytes | None]]:
    """Every path under ``tmp_path`` with its type and (for a regular file) its content."""
    return {str(p.relative_to(tmp_path)): (os.lstat(p).st_mode, p.read_bytes() if p.is_file() and not p.is_symlink()
                                           else None) for p in tmp_path.rglob("*")}


#: The rows: each command with each target its kind of output is refused onto.
BAD_OUTPUT_CASES = [(c, t) for c in NEW_OUTPUTS for t in BAD_TARGETS if NEW_OUTPUTS[c][1] in BAD_TARGETS[t][0].split()]


@pytest.mark.parametrize("command, target", BAD_OUTPUT_CASES)
def test_each_new_command_refuses_each_bad_output_target(tmp_path, capsys, native_fmu, command, target):
    """Commands x targets: one line, exit 2, nothing of the user's changed, no read or write of
    the FIFO (a FIFO opened for writing would block). A symlink to a file given as a file output
    is written through (:func:`test_a_symlink_is_written_through`), so it is no row here."""
    argv, message = NEW_OUTPUTS[command][0], BAD_TARGETS[target][1]
    (tmp_path / "ctrl.json").write_text('{"inputs": ["alpha_dot"], "outputs": ["beta_c"], "A": [], "B": [], "C": [], '
                                        '"D": [[-0.05]]}')
    (tmp_path / "cases.csv").write_text("case_id,omega_beta\na,60\n")
    out = _bad_target(tmp_path, target)
    before = _state(tmp_path)
    fill = {"out": out, "ctrl": tmp_path / "ctrl.json", "cases": tmp_path / "cases.csv", "fmu": native_fmu}
    assert main([a.format(**fill) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("gustfmu: error: ") and "Traceback" not in err, err
    assert re.search(message, err) and str(out) in err, err
    assert _state(tmp_path) == before
