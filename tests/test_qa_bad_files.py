"""Every malformed input file, one row each: refused in one line naming the file and the defect,
with exit status 2, never a traceback and never a read that blocks (a FIFO).

A new command that reads an FMU joins by adding a row to :data:`FMU_COMMANDS`; a new defect by
adding one to :data:`BAD_FMUS` (how to make it) or :data:`BAD_FILES`.
"""

from __future__ import annotations

import os
import re
import signal
import zipfile
from collections.abc import Callable
from pathlib import Path

import pytest

from gustfmu.cli import main
from gustfmu.controller_file import ControllerFileError, controller_from_json
from gustfmu_physics.parameters import ANALYSIS_LIMITS

STAMP = "resources/gustfmu_build.json"  # left out: a copy without it is "another FMU", used as it is


def _rewrite(good: Path, out: Path, change: Callable[[str, bytes], bytes | None]) -> None:
    """Copy the FMU ``good`` to ``out``, each member through ``change(name, data)`` (None: left out)."""
    with zipfile.ZipFile(good) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = None if item.filename == STAMP else change(item.filename, zin.read(item.filename))
            if data is not None:
                zout.writestr(item.filename, data)


def _description(edit: Callable[[bytes], bytes]) -> Callable[[str, bytes], bytes]:
    return lambda name, data: edit(data) if name == "modelDescription.xml" else data


#: name -> (how to make it from the good FMU, what the one line says)
BAD_FMUS: dict[str, tuple[Callable[[str, bytes], bytes | None], str]] = {
    "bad_xml": (_description(lambda d: d[: len(d) // 2]), "has a modelDescription.xml that is not XML"),
    "not_xml": (_description(lambda d: b"this is not XML"), "has a modelDescription.xml that is not XML"),
    "wrong_identifier": (_description(lambda d: re.sub(rb'modelIdentifier="[^"]*"', b'modelIdentifier="Other"', d)),
                         "has no binary binaries/linux64/Other.so (its model identifier is 'Other')"),
    "fmi1": (_description(lambda d: re.sub(rb'fmiVersion="[^"]*"', b'fmiVersion="1.0"', d)),
             "is of FMI version 1.0; FMI 2.0 and 3.0 co-simulation FMUs are supported"),
    "no_binary": (lambda n, d: None if n.startswith("binaries/") else d, "has no binary binaries/linux64/GustSection.so"),
    "junk_binary": (lambda n, d: b"\x7fELF junk" if n.endswith(".so") else d, "cannot be loaded or instantiated"),
    "no_resources": (lambda n, d: None if n.startswith("resources/") else d,
                     "is a pythonfmu FMU without resources/slavemodule.txt"),
}
#: name -> what the one line says, for the FMUs made otherwise (:func:`bad_fmus`)
OTHER_FMUS = {
    "truncated": "is not an FMU",  # (a project build would replace it: "it is not overwritten")
    "zip_not_fmu": "is not an FMU",
    "bomb": "would unpack to",
    "fifo": "must be a regular file; this is a FIFO",
}
#: The commands that read an FMU given by --fmu ({fmu}; {gust} and {out} are filled in too).
FMU_COMMANDS = {
    "simulate": ["simulate", "--gust", "{gust}", "--out", "{out}/o.csv", "--fmu", "{fmu}"],
    "worst-case": ["worst-case", "--fmu", "{fmu}", "--input", "w_G", "--output", "h"],
    "mft": ["mft", "--fmu", "{fmu}"],
    "loads": ["loads", "--fmu", "{fmu}"],
    "gla": ["gla", "--controller", "{ctrl}", "--fmu", "{fmu}"],
    "sweep": ["sweep", "{cases}", "--out", "{out}/s", "--fmu", "{fmu}"],
}
#: Foreign files given as --fmu: (how to make it in a folder, what the one line says), per command
#: (``"*"``: every command).
FOREIGN_FMUS: dict[str, tuple[Callable[[Path], Path], dict[str, str]]] = {
    "text file": (lambda d: _written(d / "notes.fmu", b"just text\n"), {"*": "is not an FMU"}),
    "empty file": (lambda d: _written(d / "empty.fmu", b""), {"*": "is not an FMU"}),
    "folder": (lambda d: _folder(d / "folder.fmu"), {"*": "must be a regular file; this is a folder"}),
    "nothing": (lambda d: d / "missing.fmu", {"worst-case": "cannot read --fmu (No such file or directory)",
                                              "*": "no such file; give an FMU, 'native', or no --fmu"}),
    "controller FMU": (lambda d: d / "GustController.fmu",
                       {"worst-case": "`--input` 'w_G' is not a Real input of GustController.fmu",
                        "loads": "has no variable `U`: give the true airspeed with --U",
                        "sweep": "is an FMU of the model 'GustController', not of the section",
                        "simulate": "unknown input(s) ['w_G']; the FMU's inputs are alpha_dot",
                        "*": "unknown output(s)"}),
}


@pytest.fixture(scope="module")
def bad_fmus(tmp_path_factory, built_fmu) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("bad_fmus")
    made = {}
    for name, (change, _) in BAD_FMUS.items():
        _rewrite(built_fmu, folder / f"{name}.fmu", change)
        made[name] = folder / f"{name}.fmu"
    made["truncated"] = folder / "truncated.fmu"
    made["truncated"].write_bytes(built_fmu.read_bytes()[: built_fmu.stat().st_size // 2])
    made["zip_not_fmu"] = folder / "zip_not_fmu.fmu"
    with zipfile.ZipFile(made["zip_not_fmu"], "w") as z:
        z.writestr("readme.txt", "not an FMU")
    made["bomb"] = folder / "bomb.fmu"  # the good FMU and 150 MB of zeros: some 250 times its size
    _rewrite(built_fmu, made["bomb"], lambda n, d: d)
    with zipfile.ZipFile(made["bomb"], "a", zipfile.ZIP_DEFLATED) as z:
        z.writestr("resources/zeros.bin", bytes(150_000_000))
    made["fifo"] = folder / "fifo.fmu"
    os.mkfifo(made["fifo"])
    return made


@pytest.fixture
def no_hang():
    """A read that blocks (a FIFO nobody writes) fails the test after 20 s instead of hanging it."""
    def expire(signum, frame):
        raise TimeoutError("the command blocked on its input")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


def _refused(capsys, argv: list[str]) -> str:
    assert main(argv) == 2, argv
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("command", FMU_COMMANDS)
@pytest.mark.parametrize("defect", [*BAD_FMUS, *OTHER_FMUS])
def test_each_malformed_fmu_is_one_line_in_each_command(capsys, tmp_path, bad_fmus, no_hang, command, defect):
    gust = tmp_path / "gust.csv"
    gust.write_text("time,w_G\n0,0\n0.001,1\n")
    ctrl, cases = tmp_path / "ctrl.json", tmp_path / "cases.csv"
    ctrl.write_text('{"inputs": ["alpha_dot"], "outputs": ["beta_c"], "A": [], "B": [], "C": [], "D": [[-0.05]]}')
    cases.write_text("case_id,omega_beta\na,60\n")
    fill = {"fmu": str(bad_fmus[defect]), "gust": str(gust), "out": str(tmp_path), "ctrl": str(ctrl),
            "cases": str(cases)}
    err = _refused(capsys, [a.format(**fill) for a in FMU_COMMANDS[command]])
    assert str(bad_fmus[defect]) in err and {**{k: v[1] for k, v in BAD_FMUS.items()}, **OTHER_FMUS}[defect] in err
    assert not (tmp_path / "o.csv").exists()


def _written(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _folder(path: Path) -> Path:
    path.mkdir()
    return path


@pytest.mark.parametrize("command", FMU_COMMANDS)
@pytest.mark.parametrize("foreign", FOREIGN_FMUS)
def test_each_foreign_file_as_fmu_is_one_line_in_each_command(capsys, tmp_path, no_hang, command, foreign):
    """Commands x foreign files (issue 23): one line, exit 2, nothing made at the path (a missing
    --fmu was built into before, and the analysis ran on the project's section)."""
    from gustfmu.controller_file import read_controller
    from gustfmu.native_export import export_controller

    ctrl, gust, cases = tmp_path / "ctrl.json", tmp_path / "gust.csv", tmp_path / "cases.csv"
    ctrl.write_text('{"inputs": ["alpha_dot"], "outputs": ["beta_c"], "A": [], "B": [], "C": [], "D": [[-0.05]]}')
    gust.write_text("time,w_G\n0,0\n0.001,1\n")
    cases.write_text("case_id,omega_beta\na,60\n")
    make, messages = FOREIGN_FMUS[foreign]
    fmu = make(tmp_path)
    if foreign == "controller FMU":
        export_controller(read_controller(ctrl), fmu, platforms=("linux",))
    before = sorted(p.name for p in tmp_path.iterdir())
    fill = {"fmu": str(fmu), "gust": str(gust), "out": str(tmp_path), "ctrl": str(ctrl), "cases": str(cases)}
    err = _refused(capsys, [a.format(**fill) for a in FMU_COMMANDS[command]])
    assert messages.get(command, messages["*"]) in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_the_unpacking_cap_is_against_the_archives_size(bad_fmus, built_fmu):
    """The good FMU unpacks to about 3 times its size; the cap is 100 times (100 MiB always allowed)."""
    from gustfmu.fmu_file import read_fmu_description

    with zipfile.ZipFile(built_fmu) as z:
        assert sum(i.file_size for i in z.infolist()) < 10 * built_fmu.stat().st_size
    assert read_fmu_description(built_fmu).coSimulation.modelIdentifier == "GustSection"
    assert ANALYSIS_LIMITS["fmu_expansion"][1] == 100


#: name -> (file contents, or None for a FIFO; the command, {file} and {out} filled in; what the line says)
BAD_FILES = {
    "gust ragged row": ("time,w_G\n0,0\n0.001,1,5\n", "simulate", "line 3: 3 field(s), the header has 2"),
    "gust unknown column": ("time,w_G,speed\n0,0,1\n0.001,1,1\n", "simulate", "line 1: unknown column(s) 'speed'"),
    "gust repeated column": ("time,w_G,w_G\n0,0,0\n0.001,1,1\n", "simulate", "line 1: column(s) w_G given twice"),
    "gust digit separator": ("time,w_G\n0,1_0\n0.001,1\n", "simulate", "line 2: w_G = '1_0' is not a number"),
    "gust 10 MB field": ("time,w_G\n0," + "1" * 10_000_000 + "\n0.001,1\n", "simulate", "line 2: field larger than"),
    "gust FIFO": (None, "simulate", "the gust file must be a regular file; this is a FIFO"),
    "controller deeply nested": ("[" * 100_000 + "]" * 100_000, "export-controller", "nested too deeply"),
    "controller FIFO": (None, "export-controller", "the controller file must be a regular file; this is a FIFO"),
    "controller FIFO in gla": (None, "gla", "the controller file must be a regular file; this is a FIFO"),
    "controller 4097 states": ('{"inputs": ["h_ddot"], "outputs": ["beta_c"], "A": [' + ",".join(["[0]"] * 4097)
                               + '], "B": [], "C": [], "D": [[0]]}', "export-controller",
                               "`states` = 4097 is out of range: it must be in [0, 4096]"),
    "controller 4097 states in gla": ('{"inputs": ["h_ddot"], "outputs": ["beta_c"], "A": [' + ",".join(["[0]"] * 4097)
                                      + '], "B": [], "C": [], "D": [[0]]}', "gla", "`states` = 4097 is out of range"),
    "cases 10 MB field": ("U\n" + "1" * 10_000_000 + "\n", "sweep", "line 2: field larger than"),
    "cases FIFO": (None, "sweep", "the case file must be a regular file; this is a FIFO"),
}
ARGV = {
    "simulate": ["simulate", "--gust", "{file}", "--out", "{out}/o.csv", "--fmu", "{fmu}"],
    "export-controller": ["export-controller", "{file}", "-o", "{out}/c.fmu", "--no-windows"],
    "gla": ["gla", "--controller", "{file}", "--fmu", "{fmu}"],
    "sweep": ["sweep", "{file}", "--out", "{out}/s"],
}


@pytest.mark.parametrize("defect", BAD_FILES)
def test_each_malformed_input_file_is_one_line(capsys, tmp_path, built_fmu, no_hang, defect):
    text, command, message = BAD_FILES[defect]
    path = tmp_path / "input"
    if text is None:
        os.mkfifo(path)
    else:
        path.write_text(text)
    fill = {"file": str(path), "out": str(tmp_path), "fmu": str(built_fmu)}
    err = _refused(capsys, [a.format(**fill) for a in ARGV[command]])
    assert str(path) in err and message in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["input"]  # nothing written


def test_a_gust_file_longer_than_the_step_limit_is_refused(monkeypatch, tmp_path):
    """The limit is read from ANALYSIS_LIMITS (lowered here, so that the file stays small)."""
    from gustfmu.gust_csv import GustFileError, read_gust_csv

    monkeypatch.setitem(ANALYSIS_LIMITS, "communication_steps", (1, 10, "test"))
    path = tmp_path / "g.csv"
    path.write_text("time,w_G\n" + "".join(f"{k * 1e-3!r},0\n" for k in range(11)))
    assert read_gust_csv(path)[0].size == 11  # 10 steps: allowed
    path.write_text("time,w_G\n" + "".join(f"{k * 1e-3!r},0\n" for k in range(12)))
    with pytest.raises(GustFileError, match=r"line 13: more than 10 steps \(11 samples\)"):
        read_gust_csv(path)


def test_the_state_limit_is_checked_before_the_matrices_are_read():
    """4096 states are allowed by the count (the matrices are checked next), 4097 are not."""
    row = [0.0]
    with pytest.raises(ControllerFileError, match="`A` must be 4096 x 4096"):
        controller_from_json({"inputs": ["h_ddot"], "outputs": ["beta_c"], "A": [row] * 4096, "B": [], "C": [], "D": [[0]]})
    with pytest.raises(ControllerFileError, match=r"`states` = 4097 is out of range: it must be in \[0, 4096\]"):
        controller_from_json({"inputs": ["h_ddot"], "outputs": ["beta_c"], "A": [row] * 4097, "B": [], "C": [], "D": [[0]]})


def test_a_binary_that_cannot_be_loaded_leaves_the_working_folder_as_it_was(bad_fmus, tmp_path, monkeypatch):
    """fmpy loads an FMU's binary from its folder and does not come back when loading fails; the
    session removes that folder, and every later FMU load then failed with ENOENT (os.getcwd)."""
    from gustfmu.fmu_file import FmuFileError
    from gustfmu.fmu_run import FmuSession

    monkeypatch.chdir(tmp_path)
    with pytest.raises(FmuFileError, match="cannot be loaded or instantiated"):
        FmuSession(bad_fmus["junk_binary"])
    assert os.getcwd() == str(tmp_path)
