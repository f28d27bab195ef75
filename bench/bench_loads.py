"""Cost of one flight point of `gustfmu loads` (the paper's point), against one `gustfmu mft --json` call.

For each FMU (pythonfmu and native, the paper's configuration) it times, in the same run and
each as a command (a fresh process: interpreter, FMU load and all), one `gustfmu mft --json`
call and one `gustfmu loads --json` call, and prints the loads' cost in seconds and as a
ratio to the MFT call, with the FMU runs and steps the loads took (its `identification`), and the
analysis alone: `run_loads` in this process on an open FMU (no interpreter start, no imports; what
each further flight point of a sweep's worker costs).
Printed, not asserted: the machine's load moves both figures; the ratio less, and the CPU times
least.

Usage: python bench/bench_loads.py [--H-points 20] [--repeat 1]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from gustfmu.fmu_build import build_fmu
from gustfmu.fmu_run import FmuSession
from gustfmu.loads import LOAD_OUTPUTS, run_loads
from gustfmu.native_export import export_native
from gustfmu_physics.flight_point import flight_point


def _timed(argv: list[str]) -> tuple[float, float, dict]:
    """Wall time and CPU time (user and system, less moved by other jobs on the machine) of one
    `gustfmu` command, and its JSON output."""
    start, before = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run([sys.executable, "-m", "gustfmu.cli", *argv], capture_output=True, text=True, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return time.perf_counter() - start, cpu, json.loads(proc.stdout)


def _analysis(fmu: Path, H_points: int, repeat: int) -> float:
    """The fastest of ``repeat`` calls of `run_loads` at the paper's point on the open ``fmu`` [s], with one
    BLAS thread, as the command line."""
    import numpy as np
    from threadpoolctl import threadpool_limits

    from gustfmu_physics.regulations import H_RANGE

    point = flight_point({"rho": 1.2256})
    with threadpool_limits(limits=1, user_api="blas"), FmuSession(fmu, outputs=LOAD_OUTPUTS) as session:  # as the CLI
        times = []
        for _ in range(repeat):
            start = time.perf_counter()
            run_loads(point, session, np.linspace(*H_RANGE, H_points))
            times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--H-points", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=1, help="calls of each command; the fastest counts")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmus = {"pythonfmu": build_fmu(Path(tmp) / "G.fmu"),
                "native": export_native(out=Path(tmp) / "n.fmu", platforms=("linux",))}
        print("one flight point of `gustfmu loads` (paper's point) against one `gustfmu mft --json` call")
        for name, fmu in fmus.items():
            mft, mft_cpu, _ = min((_timed(["mft", "--json", "--fmu", str(fmu)]) for _ in range(args.repeat)),
                                  key=lambda r: r[0])
            runs = [_timed(["loads", "--json", "--fmu", str(fmu), "--set", "rho=1.2256", "--H-points",
                            str(args.H_points)]) for _ in range(args.repeat)]
            loads, loads_cpu, doc = min(runs, key=lambda r: r[0])
            ident = doc["identification"]
            print(f"  {name:10s} loads {loads:7.2f} s = {loads / mft:5.2f} x mft ({mft:.2f} s); CPU {loads_cpu:.2f} s = "
                  f"{loads_cpu / mft_cpu:5.2f} x mft ({mft_cpu:.2f} s); "
                  f"{ident['fmu_runs']} FMU runs, {ident['fmu_steps']} steps "
                  f"(identification {ident['identification_runs']} runs, {ident['identification_steps']} steps), "
                  f"dt {ident['dt']:g} s")
            print(f"  {name:10s} the analysis alone (run_loads in this process, FMU open): "
                  f"{_analysis(fmu, args.H_points, args.repeat):.2f} s")


if __name__ == "__main__":
    main()
