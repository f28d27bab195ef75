"""Wall time of the main job, `gustfmu paper`, on this machine (goal: at most 15 s on 2 cores).

Machines here are shared and noisy, so the job's time is also given as a multiple of a
baseline measured in the same run: one `gustfmu mft --convention paper` call (process
start, FMU load, one matched-filter run through the FMU).

Usage: python bench/bench_paper.py [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _timed(cmd: list[str], env: dict[str, str]) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env = dict(os.environ, GUSTFMU_FMU=str(tmp / "GustSection.fmu"))
        cli = [sys.executable, "-m", "gustfmu.cli"]
        subprocess.run(cli + ["build-fmu", "-o", str(tmp / "GustSection.fmu")], check=True, env=env, capture_output=True)
        baseline = min(_timed(cli + ["mft", "--convention", "paper"], env) for _ in range(3))
        job = _timed(cli + ["paper", "--out", str(tmp / "out"), "--jobs", str(args.jobs), "--fmu", str(tmp / "GustSection.fmu")], env)
    print(f"gustfmu paper --jobs {args.jobs}: {job:.1f} s ({job / 15:.2f} of the 15 s goal); "
          f"baseline (one mft call) {baseline:.2f} s; job = {job / baseline:.1f} baselines")


if __name__ == "__main__":
    main()
