"""Ctrl-C in every FMU command, on both FMUs: exit status 130, no traceback, no crash, and how fast.

Each try starts a ``gustfmu`` command, waits until the FMU's binary is loaded (the
extracted ``binaries/`` folder appears in ``/proc/PID/maps``), waits a random time
within the command's FMU work, sends SIGINT, and records the exit status, the time from
the signal to the exit, and whether stderr holds a traceback or the FMU's fatal error.
Beside it, the same machine's baseline: how long a bare interpreter that imports what
the command line imports takes to exit (Python's own finalisation, measured in the same
run). Not a test: ``tests/test_interrupts.py`` sends a few signals; this sends many.

Usage: python bench/bench_interrupts.py [--tries 20] [--commands simulate,mft,loads,worst-case,gla,one-minus-cosine]
"""

from __future__ import annotations

import argparse
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from gustfmu.fmu_build import build_fmu
from gustfmu.native_export import export_native

GUSTFMU = [sys.executable, "-m", "gustfmu.cli"]


def _loaded(pid: int) -> bool:
    """Whether the process has mapped an FMU binary extracted by gustfmu."""
    try:
        return any("/gustfmu_" in line and "/binaries/" in line for line in Path(f"/proc/{pid}/maps").open())
    except OSError:
        return False


def commands(fmu: Path, pythonfmu: bool, tmp: Path) -> dict[str, list[str]]:
    """The command lines to interrupt, with ``fmu``; ``pythonfmu``: whether it is the pythonfmu FMU
    (then the worst case is a freeplay search; the native one has ``rho`` frozen)."""
    gust = tmp / "gust.csv"
    if not gust.exists():
        t = np.arange(0.0, 50.0, 1e-3)
        gust.write_text("time,w_G\n" + "\n".join(f"{a!r},{b!r}" for a, b in zip(t.tolist(), np.sin(t).tolist())) + "\n")
        subprocess.run([*GUSTFMU, "design-gla", "-o", str(tmp / "ctrl.json")], check=True, capture_output=True)
    freeplay = ["--set", "beta_freeplay=0.01", "--search", "ssb"] if pythonfmu else []
    frozen_rho = [] if pythonfmu else ["--set", "rho=1.2256"]  # the native FMU's; a flight point's rho follows the ISA
    return {
        "simulate": ["simulate", "--gust", str(gust), "--out", str(tmp / "out.csv"), "--fmu", str(fmu)],
        "mft": ["mft", "--json", "--fmu", str(fmu)],
        "one-minus-cosine": ["one-minus-cosine", "--json", "--fmu", str(fmu)],
        "loads": ["loads", "--H-points", "6", "--fmu", str(fmu), *frozen_rho],
        "worst-case": ["worst-case", "--fmu", str(fmu), "--input", "w_G", "--output", "h", *freeplay],
        "gla": ["gla", "--controller", str(tmp / "ctrl.json"), "--fmu", str(fmu), "--H-points", "4", *frozen_rho],
    }


def interrupt_once(argv: list[str], delay: float) -> tuple[str, int | None, float]:
    """Run, SIGINT ``delay`` s after the FMU is loaded; ``(outcome, status, seconds to exit)``.

    Outcomes: ``ok`` (130, ending with one line, no traceback), ``late`` (the command had printed its result and was in
    Python's own exit, which restores the default handler: killed by SIGINT, status -2, silent),
    ``finished before the signal`` (status 0), else ``FAILED`` with stderr's end.
    """
    proc = subprocess.Popen([*GUSTFMU, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    while not _loaded(proc.pid):
        if proc.poll() is not None:
            return "ended before its FMU was loaded: " + proc.stderr.read().decode()[-300:], proc.returncode, 0.0
        time.sleep(0.005)
    time.sleep(delay)
    if proc.poll() is not None:
        if proc.returncode == 0:
            return "finished before the signal", 0, 0.0
        return f"FAILED before the signal: {proc.stderr.read().decode()[-300:]!r}", proc.returncode, 0.0
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    elapsed = time.monotonic() - sent
    text = err.decode(errors="replace")
    if proc.returncode == 130 and text.endswith("gustfmu: interrupted\n") and "Traceback" not in text \
            and "fatal" not in text:  # progress lines (loads, gla) may come before it
        return "ok", 130, elapsed
    if proc.returncode == -signal.SIGINT and not text and out.strip():
        return "late", proc.returncode, elapsed
    return f"FAILED: {text[-300:]!r}", proc.returncode, elapsed


def interpreter_exit() -> float:
    """Seconds a bare interpreter with the command line's imports takes from its last line to its exit."""
    code = "import sys, gustfmu.cli, gustfmu.fmu_run, scipy.signal; print('x', file=sys.stderr, flush=True)"
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE)
    proc.stderr.readline()
    start = time.monotonic()
    proc.wait()
    return time.monotonic() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tries", type=int, default=20)
    parser.add_argument("--commands", default="simulate,mft,loads,worst-case,gla,one-minus-cosine")
    parser.add_argument("--max-delay", type=float, default=1.5, help="longest wait after the FMU is loaded [s]")
    args = parser.parse_args()
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:  # measured: every try then ran to its end, status 0
        sys.exit("SIGINT is ignored in this process (a background job of a shell without job control), "
                 "and so in the commands it starts: run it in the foreground or from a shell with job control")
    rng = random.Random(0)
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fmus = {"pythonfmu": build_fmu(tmp / "GustSection.fmu"),
                "native": export_native(out=tmp / "GustSectionNative.fmu", platforms=("linux",))}
        baseline = statistics.median(interpreter_exit() for _ in range(3))
        print(f"baseline: a bare interpreter with these imports exits {baseline:.2f} s after its last line")
        for name, fmu in fmus.items():
            lines = commands(fmu, name == "pythonfmu", tmp)
            for command in args.commands.split(","):
                outcomes = []
                for _ in range(args.tries):
                    delay = rng.uniform(0.0, args.max_delay)
                    outcome = interrupt_once(lines[command], delay)
                    while outcome[0].startswith("finished") and delay > 0.01:  # a quick run: sooner
                        delay /= 4
                        outcome = interrupt_once(lines[command], delay)
                    outcomes.append(outcome)
                ok = [t for o, _, t in outcomes if o == "ok"]
                bad = [(o, s) for o, s, _ in outcomes if o not in ("ok", "late") and not o.startswith("finished")]
                early = sum(o.startswith("finished") for o, _, _ in outcomes)
                late = sum(o == "late" for o, _, _ in outcomes)
                failures += len(bad)
                times = f"to exit median {statistics.median(ok):.2f} s, max {max(ok):.2f} s" if ok else ""
                print(f"{name:9s} {command:16s} {len(ok)} of {len(outcomes)} exit 130 cleanly {times}"
                      + (f"; {late} killed by SIGINT in Python's exit, after the result" if late else "")
                      + (f"; {early} finished before the signal" if early else ""), flush=True)
                for outcome, status in bad:
                    print(f"    status {status}: {outcome}")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
