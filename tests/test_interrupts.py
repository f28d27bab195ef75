"""Interrupts while an FMU runs: SIGINT and SIGTERM are held back during every FMI call and taken
between two steps (:mod:`gustfmu.interrupts`), so a pythonfmu slave never sees a
KeyboardInterrupt; the command exits 130 (143) with one line. ``bench/bench_interrupts.py``
sends many more signals, to every FMU command."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from gustfmu.fmu_run import FmuSession
from gustfmu.interrupts import deliver_pending, signals_deferred


def test_a_signal_in_a_deferred_block_is_noted_and_delivered_at_the_next_point():
    """Inside the block SIGINT only notes; :func:`deliver_pending` raises it there, and the
    handler in place before is back after the block."""
    before = signal.getsignal(signal.SIGINT)
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with signals_deferred():
            with signals_deferred():  # nested: still deferring
                signal.raise_signal(signal.SIGINT)
                reached.append("after the signal")
            reached.append("after the inner block")
            deliver_pending()
            reached.append("after delivery")
    assert reached == ["after the signal", "after the inner block"]
    assert signal.getsignal(signal.SIGINT) is before


def test_a_signal_no_point_meets_arrives_when_the_block_ends():
    with pytest.raises(KeyboardInterrupt):
        with signals_deferred():
            signal.raise_signal(signal.SIGINT)
    with signals_deferred():  # nothing noted: nothing raised
        deliver_pending()


@pytest.mark.parametrize("which", ["pythonfmu", "native"])
def test_a_sigint_during_a_run_stops_it_between_steps_and_the_instance_stays_usable(built_fmu, native_fmu, which):
    """A real SIGINT from another thread during a long run, most likely inside a step (the
    pythonfmu slave's Python code: before, pythonfmu answered it with fmi2Fatal): the run
    stops early with KeyboardInterrupt from the host, and the same instance then runs again,
    equal to the run before it."""
    fmu = {"pythonfmu": built_fmu, "native": native_fmu}[which]
    with FmuSession(fmu, outputs=("h",)) as session:
        w = np.sin(np.arange(2000) * 1e-3)
        reference = session.simulate({"w_G": w}, 1e-3)["h"]
        completed = []
        timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
        with pytest.raises(KeyboardInterrupt):
            with signals_deferred():  # should the run end first, the signal still lands in here
                timer.start()
                session.simulate({"w_G": np.ones(1_000_000)}, 1e-3)
                completed.append(True)
                timer.join()
        timer.join()
        assert not completed  # stopped within the run
        again = session.simulate({"w_G": w}, 1e-3)["h"]
    assert np.array_equal(again, reference)


def _binary_loaded(pid: int) -> bool:
    try:
        return any("/gustfmu_" in line and "/binaries/" in line for line in Path(f"/proc/{pid}/maps").open())
    except OSError:
        return False


def _interrupt(proc: subprocess.Popen) -> tuple[float, str]:
    """SIGINT to the running ``proc``: the seconds until it ended, and its stderr."""
    assert proc.poll() is None, "the run ended before the signal"
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    return time.monotonic() - sent, err.decode(errors="replace")


@pytest.mark.parametrize("which", ["pythonfmu", "native"])
def test_ctrl_c_in_the_fmu_loop_exits_130_at_once(tmp_path, built_fmu, native_fmu, which):
    """SIGINT to `gustfmu simulate` at random moments of its FMU run, five times per FMU: exit
    status 130, one line, no traceback, no crash. Bounded against the same process's start-up
    (up to its FMU's load): measured 0.5-0.9 s from the signal to the exit on a loaded 2-core
    machine, most of it Python's finalisation."""
    fmu = {"pythonfmu": built_fmu, "native": native_fmu}[which]
    # 60000 steps: about 1 s of pythonfmu steps after its instantiation, 0.2 s of native ones
    delays = {"pythonfmu": (0.0, 0.6), "native": (0.0, 0.1)}[which]
    t = np.arange(0.0, 60.0, 1e-3)
    gust = tmp_path / "gust.csv"
    gust.write_text("time,w_G\n" + "\n".join(f"{a!r},{b!r}" for a, b in zip(t.tolist(), np.sin(t).tolist())) + "\n")
    rng = random.Random(23)
    for attempt in range(5):
        started = time.monotonic()
        proc = subprocess.Popen([sys.executable, "-m", "gustfmu.cli", "simulate", "--gust", str(gust), "--out",
                                 str(tmp_path / "out.csv"), "--fmu", str(fmu)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=dict(os.environ))
        while not _binary_loaded(proc.pid):
            assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
            time.sleep(0.005)
        startup = time.monotonic() - started  # the baseline: this machine's pace now
        time.sleep(rng.uniform(*delays))  # instantiation, initialisation or the loop
        elapsed, text = _interrupt(proc)
        assert proc.returncode == 130, (attempt, proc.returncode, text[-2000:])
        assert text == "gustfmu: interrupted\n", (attempt, text[-2000:])
        assert elapsed < startup, (attempt, elapsed, startup)
        assert not (tmp_path / "out.csv").exists()


#: The long-running commands that write a folder, each a small real run (``{fmu}``: the pythonfmu
#: FMU, ``{native}``, ``{ctrl}``, ``{cases}``, ``{out}`` filled in) that still runs 1 s after its claim.
LONG_COMMANDS = {
    # (its grid from the realization: some 5 ms a gust gradient distance)
    "loads": ["loads", "--fmu", "{fmu}", "--H-points", "1000", "--out", "{out}"],
    "sweep": ["sweep", "{cases}", "--out", "{out}", "--workers", "1", "--fmu", "{fmu}"],
    "gla": ["gla", "--controller", "{ctrl}", "--fmu", "{native}", "--set", "rho=1.2256", "--no-libcosim",
            "--out", "{out}"],
    # the linear worst case now ends within 2 s (its realization): the freeplay search runs for minutes
    "worst-case": ["worst-case", "--fmu", "{fmu}", "--set", "beta_freeplay=0.01", "--input", "w_G", "--output", "h",
                   "--search", "ssb", "--records", "20", "--out", "{out}"],
    "cross-check": ["cross-check", "-o", "{out}"],
}


@pytest.mark.parametrize("command", LONG_COMMANDS)
def test_ctrl_c_in_each_long_command_exits_130_and_leaves_no_folder(tmp_path, built_fmu, native_fmu, command):
    """SIGINT 1 s after the command claimed its --out folder (its lock file appears): exit 130 with
    the one line, no traceback, and the folder, new before the run, is gone again (no partial
    results, no lock file). Bounded against the same process's start-up (up to its claim)."""
    controller = tmp_path / "ctrl.json"
    controller.write_text('{"inputs": ["alpha_dot"], "outputs": ["beta_c"], "A": [], "B": [], "C": [], '
                          '"D": [[-0.05]]}')
    cases = tmp_path / "cases.csv"
    cases.write_text("case_id,omega_beta\na,60\n")
    out = tmp_path / "out"
    fill = {"fmu": built_fmu, "native": native_fmu, "ctrl": controller, "cases": cases, "out": out}
    started = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "gustfmu.cli", *[a.format(**fill) for a in LONG_COMMANDS[command]]],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    while not (out / ".gustfmu.lock").exists():
        assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
        time.sleep(0.01)
    startup = time.monotonic() - started  # the baseline: this machine's pace now
    time.sleep(1.0)
    elapsed, text = _interrupt(proc)
    assert proc.returncode == 130 and text.endswith("gustfmu: interrupted\n"), (proc.returncode, text[-2000:])
    assert "Traceback" not in text, text[-2000:]
    assert elapsed < max(startup, 1.0), (elapsed, startup)
    assert not out.exists(), sorted(str(p.relative_to(out)) for p in out.rglob("*"))


def test_a_ctrl_c_inside_a_string_exec_still_exits_130_under_python_m(tmp_path):
    """A KeyboardInterrupt that leaves the exec of a string (what a Ctrl-C during the imports meets:
    dataclasses build their methods so) is marked unhandled by CPython even when main catches it, and
    a `python -m` run so marked ends by SIGINT (-2) whatever main returns; main clears the mark (the
    sweep's -2 in 12 of 105 interrupts). Here the command is replaced by such an exec."""
    package = tmp_path / "interrupted_in_exec"
    package.mkdir()
    (package / "__main__.py").write_text(
        "import importlib, sys\n"
        "cli = importlib.import_module('gustfmu.cli.main')\n"
        "cli._command = lambda argv: exec('raise KeyboardInterrupt')\n"
        "sys.exit(cli.main([]))\n")
    proc = subprocess.run([sys.executable, "-m", package.name], cwd=tmp_path, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 130 and proc.stderr == "gustfmu: interrupted\n", (proc.returncode, proc.stderr)
