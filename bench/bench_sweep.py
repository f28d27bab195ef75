"""Cases per minute and parallel efficiency of `gustfmu sweep` on the local Dask cluster: the same cases on
1 and on 2 workers, through the pythonfmu FMU and through the native FMUs (one per case, exported into a cache
that an untimed first run fills, so that the timed runs find them there: their cost is the analysis).

Each run is the whole command in a new process and a new output folder (start-up, the local
cluster, every case, the result files and the envelope), timed from outside. With ``T1`` and
``T2`` the wall times on one and two workers:

* cases per minute on 2 workers, ``60 cases / T2``;
* parallel efficiency ``T1 / (2 T2)`` (goal: at least 80 % on 2 cores);
* cost per case: ``T1 / cases``, the seconds of one worker per case, start-up included.

The cases are a grid over the airspeed and the hinge stiffness, all flutter-free. Machines here
are shared: run it when they are quiet, or give ``--repeat`` and read the best of each.

Usage: python bench/bench_sweep.py [--cases 200] [--step 0.05] [--H-points 2] [--repeat 1] [--fmu both|pythonfmu|native]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _cases(path: Path, count: int) -> Path:
    side = int(np.ceil(np.sqrt(count)))
    grid = [(U, wb) for U in np.linspace(12.0, 28.0, side) for wb in np.linspace(60.0, 120.0, side)][:count]
    path.write_text("case_id,U,omega_beta\n" + "\n".join(f"c{i:03d},{float(U)!r},{float(wb)!r}" for i, (U, wb) in enumerate(grid)) + "\n")
    return path


def _timed(cmd: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--step", type=float, default=0.05, help="communication step [s] of every case")
    parser.add_argument("--H-points", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=1, help="runs on each worker count (the best is taken)")
    parser.add_argument("--fmu", choices=("both", "pythonfmu", "native"), default="both")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cli = [sys.executable, "-m", "gustfmu.cli"]
        fmus = {"pythonfmu": tmp / "GustSection.fmu", "native": "native"}
        subprocess.run(cli + ["build-fmu", "-o", str(fmus["pythonfmu"])], check=True, capture_output=True)
        cases = _cases(tmp / "cases.csv", args.cases)
        for name in (("pythonfmu", "native") if args.fmu == "both" else (args.fmu,)):
            if name == "native":  # the exports, once, untimed
                _timed(cli + ["sweep", str(cases), "--out", str(tmp / "warm"), "--workers", "2", "--fmu", "native",
                              "--step", str(args.step), "--H-points", str(args.H_points)])
            times: dict[int, list[float]] = {1: [], 2: []}
            for run in range(args.repeat):
                for workers in (1, 2):  # alternated, so that a drift of the machine's speed hits both
                    out = tmp / f"out-{name}-{workers}-{run}"
                    times[workers].append(_timed(cli + [
                        "sweep", str(cases), "--out", str(out), "--workers", str(workers), "--fmu", str(fmus[name]),
                        "--step", str(args.step), "--H-points", str(args.H_points)]))
            t1, t2 = min(times[1]), min(times[2])
            print(f"gustfmu sweep --fmu {name}, {args.cases} cases (--step {args.step:g} --H-points {args.H_points}): "
                  f"1 worker {t1:.1f} s, 2 workers {t2:.1f} s = {60 * args.cases / t2:.0f} cases/min; parallel "
                  f"efficiency {t1 / (2 * t2):.1%}; cost per case {t1 / args.cases:.3f} s (one worker, start-up "
                  "included)")

if __name__ == "__main__":
    main()
