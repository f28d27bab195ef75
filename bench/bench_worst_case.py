"""Cost of one black-box worst-case analysis (`gustfmu worst-case`) of the section FMU.

For each FMU (native and pythonfmu) and one output, it times the whole analysis with the
step and length chosen from the response (identification, step selection, linearity check,
design, verification), counts the FMU runs and steps, and times in the same run one FMU
run of the final impulse length as the baseline: the cost is printed in seconds and as a
ratio to that baseline (how many impulse-length runs the analysis costs).

Usage: python bench/bench_worst_case.py [--output M_alpha]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from gustfmu.fmu_build import build_fmu
from gustfmu.fmu_run import FmuSession
from gustfmu.native_export import export_native
from gustfmu.worst_case import worst_case


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="M_alpha")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmus = {"native": export_native(out=Path(tmp) / "n.fmu", platforms=("linux",)),
                "pythonfmu": build_fmu(Path(tmp) / "G.fmu")}
        print(f"worst case of {args.output}: the whole analysis against one FMU run of the impulse length")
        for name, fmu in fmus.items():
            start = time.perf_counter()
            result = worst_case(fmu, "w_G", [args.output])
            analysis = time.perf_counter() - start
            with FmuSession(fmu, outputs=(args.output,)) as session:
                u = np.zeros(result.impulse_response_length)
                u[0] = 1.0
                start = time.perf_counter()
                session.simulate({"w_G": u}, result.dt)
                baseline = time.perf_counter() - start
            print(f"  {name:10s} {analysis:7.2f} s  = {analysis / baseline:5.1f} x one run of {u.size} steps "
                  f"({baseline:.2f} s); {result.runs} FMU runs, {result.steps} steps, dt {result.dt:g} s, "
                  f"K {result.outputs[args.output].K:.6g}")


if __name__ == "__main__":
    main()
