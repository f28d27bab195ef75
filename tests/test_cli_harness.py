"""The harness's command line: mft, one-minus-cosine, simulate, paper; and a plain install."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from gustfmu.cli import main
from tests.helpers import ALL_OUTPUTS, check_document

ROOT = Path(__file__).resolve().parents[1]


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_mft_json(capsys, built_fmu):
    out = _json(capsys, ["mft", "--json", "--convention", "paper", "--fmu", str(built_fmu)])
    assert {"convention", "sigma_hy", "K", "peak", "tau_peak", "R", "energy"} <= set(out)
    assert set(out["energy"]) == {"h", "alpha", "beta"}
    assert out["convention"] == "paper" and out["tau0"] == 80.0
    assert out["peak"] == pytest.approx(out["K"], rel=0.005) and out["K"] == pytest.approx(0.016748, rel=1e-4)
    out = _json(capsys, ["mft", "--json", "--response", "beta", "--tau0", "40", "--set", "omega_beta=90", "--fmu", str(built_fmu)])
    assert out["convention"] == "consistent" and out["tau0"] == 40.0 and out["response"] == "beta"
    assert out["parameters"]["omega_beta"] == 90.0


def test_one_minus_cosine_json(capsys, built_fmu):
    out = _json(capsys, ["one-minus-cosine", "--json", "--convention", "paper", "--fmu", str(built_fmu)])
    assert {"convention", "n_tuned", "peak", "tau_peak", "R", "energy", "x_prime_energy"} <= set(out)
    assert out["n_tuned"] == pytest.approx(1.082, abs=0.005)
    assert out["peak_per_unit_x_prime"] <= 0.016890
    out = _json(capsys, ["one-minus-cosine", "--json", "--H", "20", "--peak-velocity", "-5", "--fmu", str(built_fmu)])
    assert out["H"] == 20.0 and out["peak"] > 0 and out["time_unit"] == "s"


@pytest.mark.parametrize("with_command", [False, True], ids=["w_G", "w_G+beta_c"])
def test_simulate_round_trip(tmp_path, built_fmu, capsys, with_command):
    t = np.arange(0, 501) * 2e-3
    w = np.sin(30 * t)
    b = 0.02 * np.cos(17 * t) if with_command else np.zeros_like(t)
    src = tmp_path / "gust.csv"
    header = "\ufefftime,w_G" + (",beta_c" if with_command else "")  # a byte-order mark is accepted
    rows = [f"{float(a)!r},{float(c)!r}" + (f",{float(d)!r}" if with_command else "") for a, c, d in zip(t, w, b)]
    src.write_text(header + "\n" + "\n".join(rows) + "\n", encoding="utf-8")
    out = tmp_path / "out" / "resp.csv"
    assert main(["simulate", "--gust", str(src), "--out", str(out), "--set", "U=25", "--fmu", str(built_fmu)]) == 0
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert data.dtype.names == ("time", *ALL_OUTPUTS)  # by default every output of the FMU
    np.testing.assert_array_equal(data["time"], t)
    from gustfmu_physics.lti import HeldInputStepper
    from gustfmu_physics.model import build_model
    from gustfmu_physics.parameters import SectionParameters

    _, y = HeldInputStepper(build_model(SectionParameters(U=25.0))).simulate(np.column_stack([w, b])[:-1], 2e-3)
    for j, name in enumerate(("h", "alpha", "beta")):
        np.testing.assert_allclose(data[name], y[:, j], rtol=1e-10, atol=1e-10 * np.max(np.abs(y[:, j])))


def test_simulate_writes_the_outputs_asked_for_and_plots_them(tmp_path, built_fmu, capsys):
    """--outputs picks the columns (in its order); --plot draws the inputs and outputs and says so."""
    src = tmp_path / "gust.csv"
    src.write_text("time,w_G\n" + "\n".join(f"{k * 1e-3!r},{float(np.sin(k * 1e-2))!r}" for k in range(300)) + "\n")
    out, plot = tmp_path / "resp.csv", tmp_path / "resp.png"
    assert main(["simulate", "--gust", str(src), "--out", str(out), "--outputs", "lift,h", "--plot", str(plot),
                 "--fmu", str(built_fmu)]) == 0
    printed = capsys.readouterr().out
    assert f"wrote {out}: 300 rows" in printed and "columns time,lift,h" in printed
    assert f"wrote {plot}: w_G, lift, h against time" in printed
    assert out.read_text().splitlines()[0] == "time,lift,h"
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("extra, message", [
    (["--outputs", "h,lfit"], "--outputs 'h,lfit': lfit is not an output of GustSection.fmu; the outputs are h,alpha,"),
    (["--outputs", "w_G"], "w_G is not an output"),  # an input
    (["--outputs", ","], "--outputs ',': names no output"),
    (["--plot", "missing/resp.png"], "--plot missing/resp.png: the folder missing does not exist; create it first"),
])
def test_simulate_refuses_bad_outputs_and_plot_paths_before_the_run(tmp_path, built_fmu, capsys, monkeypatch,
                                                                    extra, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "gust.csv").write_text("time,w_G\n0,0\n0.001,1\n")
    assert main(["simulate", "--gust", "gust.csv", "--out", "resp.csv", *extra, "--fmu", str(built_fmu)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gust.csv"]  # nothing written, no folder made


@pytest.mark.parametrize(
    "content, message",
    [
        ("t,w\n0,0\n1,1\n", "line 1: missing column(s) time, w_G; the header is t,w"),
        ("time,w_G\n0,0\n0.1,1\n0.1,2\n", "line 4: time 0.1 does not increase (previous 0.1)"),
        ("time,w_G\n0,0\n0.1,nan\n", "line 3: w_G = nan is not finite"),
        ("time,w_G\n0,0\n0.1,fast\n", "line 3: w_G = 'fast' is not a number"),
        ("time,w_G\n0,0\n", "at least two samples are needed, found 1"),
        ("", "the file is empty"),
    ],
)
def test_simulate_bad_files(tmp_path, capsys, built_fmu, content, message):
    src = tmp_path / "gust.csv"
    src.write_text(content)
    out = tmp_path / "resp.csv"
    assert main(["simulate", "--gust", str(src), "--out", str(out), "--fmu", str(built_fmu)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and str(src) in err
    assert not out.exists() and not list(tmp_path.glob(".resp.csv*"))


@pytest.mark.parametrize(
    "argv, message",
    [
        (["simulate", "--gust", "MISSING.csv", "--out", "o.csv"], "MISSING.csv: cannot read the gust file"),
        (["mft", "--set", "speed=3"], "unknown parameter 'speed'; valid names: b, e, a, m"),
        (["mft", "--set", "rho=0"], "`rho` = 0.0 is out of range: it must be in (0, 2000)"),
        (["mft", "--tau0", "-4"], "--tau0 -4.0 must be a finite number > 0"),
        (["mft", "--response", "theta"], "argument --response: invalid choice: 'theta'"),
        (["one-minus-cosine", "--H", "20"], "--H and --peak-velocity go together"),
        (["paper", "--jobs", "0"], "--jobs 0 must be >= 1"),
        (["mft", "--set", "U=40"], "flutter speed"),
        # bounded work: refused before anything is allocated, naming the limit and the argument
        (["mft", "--set", "U=0.01"], "at most 2000000 are allowed: change `U`"),
        (["mft", "--set", "U=1e-6"], "at most 2000000 are allowed: change `U`"),
        (["mft", "--tau0", "1e9"], "at most 2000000 are allowed: change --tau0"),
        (["one-minus-cosine", "--n", "1e6"], "`--n` = 1000000.0 is out of range: it must be in [0.01, 1000]"),
        (["one-minus-cosine", "--H", "20", "--peak-velocity", "nan"], "`--peak-velocity` = nan is out of range"),
    ],
)
def test_bad_arguments(capsys, built_fmu, argv, message):
    assert main([*argv, "--fmu", str(built_fmu)] if argv[0] != "simulate" or "--fmu" not in argv else argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_paper_job_writes_figures_report_and_json(tmp_path, built_fmu):
    out = tmp_path / "paper"
    (out / "sub").mkdir(parents=True)  # the user's own files: the job leaves them as they are
    (out / "notes").write_text("mine")
    (out / "sub" / "data.csv").write_text("1,2")
    proc = subprocess.run(
        [sys.executable, "-m", "gustfmu.cli", "paper", "--out", str(out), "--jobs", "2", "--fmu", str(built_fmu)],
        capture_output=True, text=True, timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    from gustfmu.output_files import umask

    assert (out.stat().st_mode & 0o777) == 0o777 & ~umask()  # the staging folder's 0700 is not kept
    # a second run that fails (an unstable airspeed, found after the flutter figures are drawn)
    # leaves the first run's folder exactly as it was, and no staging folder behind
    def kept() -> dict[str, bytes]:  # every file but the lock (which names the last command's pid)
        return {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != ".gustfmu.lock"}

    before = kept()
    assert main(["paper", "--out", str(out), "--set", "U=40", "--fmu", str(built_fmu)]) == 2
    assert kept() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paper"]
    assert (out / "notes").read_text() == "mine" and (out / "sub" / "data.csv").read_text() == "1,2"
    assert not list(out.glob(".gustfmu-staging-*"))
    assert "[36/36]" in proc.stderr  # progress on the terminal
    results = json.loads((out / "results.json").read_text())
    assert all(c["passed"] for c in results["checks"]) and len(results["checks"]) > 30
    check_document("paper", results)
    paper, consistent = results["conventions"]["paper"], results["conventions"]["consistent"]
    assert paper["mft"]["peak"] == pytest.approx(0.0167, rel=0.01)
    assert paper["one_minus_cosine"]["n_tuned"] == pytest.approx(1.1, rel=0.1)
    assert 1.6 <= paper["energy_ratio_h"] <= 2.4
    assert consistent["mft"]["sigma_exact_spectrum"] == pytest.approx(consistent["mft"]["sigma_hy"]["lyapunov"], rel=0.05)
    assert results["flutter"]["two_dof"]["flutter_speed"] == pytest.approx(137.0, rel=0.01)
    for name in ["fig3a_flutter_speed", "fig3b_modes"] + [f"fig{k}_{c}" for k in (4, 5, 6, 7, 8) for c in ("paper", "consistent")]:
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG", name
    report = (out / "report.md").read_text()
    assert "| tuned gradient distance n [chords] | 1.1 |" in report and "A fair comparison" in report


def test_plain_install_builds_the_fmu_from_package_data(tmp_path):
    """After a non-editable install, from another folder, the FMU's sources ship with the package. The
    wheel holds every module and data file of the source tree's packages (gustfmu.cli was missing
    from it once: the editable install of the test environment resolves a missing subpackage from
    the source tree, so the run below alone cannot see it)."""
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(ROOT)],
                   check=True, capture_output=True, timeout=600)
    site = tmp_path / "site"
    wheel = next(wheels.glob("gustfmu-*.whl"))
    roots = {"gustfmu": ROOT / "harness" / "gustfmu",
             **{p.name: p for p in (ROOT / "fmu_src").iterdir() if (p / "__init__.py").is_file()}}
    sources = {f"{name}/{f.relative_to(folder).as_posix()}" for name, folder in roots.items()
               for f in folder.rglob("*") if f.suffix in (".py", ".c", ".h", ".html") and "__pycache__" not in f.parts}
    assert sources - set(zipfile.ZipFile(wheel).namelist()) == set()
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
                   check=True, capture_output=True, timeout=600)
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = dict(os.environ, PYTHONPATH=str(site), GUSTFMU_FMU=str(work / "cache" / "GustSection.fmu"))
    code = ("import gustfmu, gustfmu.cli, sys; from gustfmu.cli import main; print(gustfmu.__file__); "
            "print(gustfmu.cli.__file__); sys.exit(main(['mft', '--json', '--convention', 'paper']))")
    proc = subprocess.run([sys.executable, "-c", code], cwd=work, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    first, second, third = proc.stdout.splitlines()[:3]
    assert first.startswith(str(site)) and second.startswith(str(site))  # the installed copy, not the source tree
    assert json.loads(third)["K"] == pytest.approx(0.016748, rel=1e-4)
    assert (work / "cache" / "GustSection.fmu").is_file()


def _fake_convention(peak: float, K: float) -> dict:
    sigma = {"lyapunov": 0.0169, "impulse": 0.0169, "frequency": 0.0169}
    return {
        "mft": {"sigma_hy": sigma, "K": K, "peak": peak, "tau_peak": 80.0, "tau0": 80.0},
        "omega_beta": 60.0,
        "step": 0.025,
        "omega_beta_sweep": {"rows": []},
        "one_minus_cosine": {"peak_per_unit_x_prime": 0.012},
    }


def test_self_checks_fail_when_the_fmu_peak_is_not_K():
    from gustfmu.paper import _checks

    assert all(c["passed"] for c in _checks({"paper": _fake_convention(0.016747, 0.016748)}))
    failed = [c for c in _checks({"paper": _fake_convention(0.0160, 0.016748)}) if not c["passed"]]
    assert len(failed) == 1 and "MFT peak equals K" in failed[0]["name"]


def test_paper_command_exits_1_on_a_failed_self_check(monkeypatch, capsys, tmp_path):
    import gustfmu.paper

    fake = {"checks": [{"name": "paper: FMU's MFT peak equals K at tau0", "passed": False, "detail": "peak/K - 1 = 4e-2"}]}
    monkeypatch.setattr(gustfmu.paper, "run_paper", lambda *a, **k: fake)
    assert main(["paper", "--out", str(tmp_path)]) == 1
    assert "self-check failed: paper: FMU's MFT peak equals K at tau0: peak/K - 1 = 4e-2" in capsys.readouterr().err


def test_one_minus_cosine_keys_are_the_same_in_every_mode(capsys, built_fmu):
    keys = {"convention", "n_tuned", "peak", "tau_peak", "R", "energy", "x_prime_energy"}
    tuned = _json(capsys, ["one-minus-cosine", "--json", "--convention", "paper", "--fmu", str(built_fmu)])
    given = _json(capsys, ["one-minus-cosine", "--json", "--convention", "paper", "--n", "2", "--fmu", str(built_fmu)])
    plain = _json(capsys, ["one-minus-cosine", "--json", "--H", "20", "--peak-velocity", "3", "--fmu", str(built_fmu)])
    assert set(tuned) == set(given) == set(plain) and keys <= set(tuned)
    assert given["n_tuned"] is None and given["n"] == 2.0 and plain["n_tuned"] is None and plain["R"] is None
    assert main(["one-minus-cosine", "--H", "20", "--peak-velocity", "3", "--n", "2", "--fmu", str(built_fmu)]) == 2
    assert "--n does not go with --H" in capsys.readouterr().err


@pytest.mark.parametrize("tau0, message", [("80.013", "is not a whole number of steps of 0.025 tau (e.g. 80.025)"),
                                           ("0.001", "must be finite and at least one step (0.025 tau)")])
def test_tau0_must_be_whole_steps(capsys, built_fmu, tau0, message):
    assert main(["mft", "--convention", "paper", "--tau0", tau0, "--fmu", str(built_fmu)]) == 2
    assert message in capsys.readouterr().err


def test_flutter_free_boundary_for_other_airspeeds():
    from gustfmu.paper import SWEEP, _flutter_free_above
    from gustfmu_physics.flutter import flutter_sweep
    from gustfmu_physics.parameters import SectionParameters

    values = SWEEP["flutter_omega_beta"]
    for U, expected in ((28.6, 55.01), (5.0, 37.43), (150.0, None)):
        params = SectionParameters(U=U)
        speeds = [r.flutter_speed for r in flutter_sweep(params, "omega_beta", values)]
        boundary = _flutter_free_above(params, values, speeds)
        if expected is None:
            assert boundary is None  # even omega_beta = 120 flutters below 150 m/s
        else:
            assert boundary == pytest.approx(expected, abs=0.1)


def test_paper_job_refuses_an_unstable_airspeed(capsys, tmp_path, built_fmu):
    assert main(["paper", "--out", str(tmp_path), "--set", "U=40", "--fmu", str(built_fmu)]) == 2
    assert "`U` = 40 m/s is at or above the flutter speed" in capsys.readouterr().err


def test_fmu_native_means_the_native_fmu_of_the_configuration(capsys, tmp_path, monkeypatch, built_fmu):
    """`--fmu native` exports (once) the native FMU of the run's configuration instead of creating a
    file named `native`; its MFT equals the pythonfmu FMU's."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)
    native = _json(capsys, ["mft", "--json", "--set", "omega_beta=70", "--fmu", "native"])
    python = _json(capsys, ["mft", "--json", "--set", "omega_beta=70", "--fmu", str(built_fmu)])
    assert native["peak"] == pytest.approx(python["peak"], rel=1e-9) and native["K"] == python["K"]
    assert not (tmp_path / "native").exists()
    assert len(list((tmp_path / "cache" / "gustfmu" / "native-fmus").glob("GustSectionNative-*.fmu"))) == 1


def _children(pid: int) -> set[int]:
    """The live processes whose parent is ``pid``."""
    out = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.add(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize("signum, wait", [("SIGINT", 3.0), ("SIGTERM", 3.0), ("SIGINT", 0.0)])
def test_an_interrupted_paper_job_stops_at_once_and_leaves_nothing(tmp_path, built_fmu, signum, wait):
    """SIGINT or SIGTERM to the parent alone: it stops within seconds, kills its workers, removes
    their unzipped FMUs and its staging folder; an earlier result folder is left as it was.
    ``wait`` 0: at once, while the worker processes still start (their nannies are not yet
    the cluster's; a worker left alive then wrote its Dask lock file into the removed temp folder)."""
    import signal
    import time

    temp = tmp_path / "tmp"
    temp.mkdir()
    out = tmp_path / "results"
    from gustfmu.output_files import result_folder, write_output

    with result_folder(out, "paper") as earlier:  # an earlier run's report, in the manifest
        write_output(earlier / "report.md", "earlier run")
    started = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "gustfmu.cli", "paper", "--out", str(out), "--jobs", "2",
                             "--fmu", str(built_fmu)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=dict(os.environ, TMPDIR=str(temp)))
    deadline = time.monotonic() + 120
    workers: set[int] = set()
    while len(workers) < 2 and time.monotonic() < deadline:  # the two workers of the pool
        workers = {c for c in _children(proc.pid) if "spawn" in (Path("/proc") / str(c) / "cmdline").read_bytes().decode(errors="replace")}
        time.sleep(0.2)
    assert len(workers) == 2, proc.stderr.read().decode()[-2000:] if proc.poll() is not None else "no workers"
    startup = time.monotonic() - started  # the baseline: this machine's pace now, loaded or not
    if wait:
        time.sleep(wait)  # the workers have FMUs open
        assert any(temp.rglob("gustfmu_*"))
    sent = time.monotonic()
    proc.send_signal(getattr(signal, signum))
    code = proc.wait(timeout=60)
    elapsed = time.monotonic() - sent
    assert code == (130 if signum == "SIGINT" else 143), proc.stderr.read().decode()[-2000:]
    # measured: well under a second; the bound is generous against the start-up measured above
    assert elapsed < max(10.0, 2.0 * startup), (elapsed, startup)
    time.sleep(0.5)
    assert not [w for w in workers if _alive(w)]
    assert not list(temp.iterdir())  # no unzipped FMU, no run folder left
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results", "tmp"]
    assert not list(out.glob(".gustfmu-staging-*"))  # no staging folder
    assert (out / "report.md").read_text() == "earlier run"
