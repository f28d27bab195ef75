"""Cost of one communication step: the native FMU beside the pythonfmu FMU, in fmpy and in ecos.

* fmpy: ``simulate_fmu`` and a low-level ``FMU2Slave`` loop (setReal, doStep, getReal),
  medians of alternating repeats (bench_fmu_step.py's timers).
* ecos (a native host): the wall time of two runs of different length, differenced,
  so that process start and FMU loading cancel. The pythonfmu FMU needs LD_PRELOAD of
  libpython there; the native one runs in a clean environment.

Usage: python bench/bench_native_step.py [--steps 20000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import shutil
import stat
import statistics
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

from bench_fmu_step import time_low_level, time_simulate_fmu

from gustfmu.fmu_build import build_fmu
from gustfmu.native_export import export_native


def _ecos(folder: Path) -> Path:
    import ecospy

    for name in ("ecos", "proxyfmu"):
        dst = folder / name
        shutil.copy2(Path(ecospy.__file__).parent / "binaries" / name, dst)
        dst.chmod(dst.stat().st_mode | stat.S_IXUSR)
    return folder / "ecos"


def time_ecos(ecos: Path, fmu: Path, steps: int, env: dict[str, str], work: Path) -> float:
    """Seconds per step of the ecos command line, with start-up differenced out."""
    ns = 'xmlns:ecos="http://github.com/Ecos-platform/ecos"'
    (work / "scenario.xml").write_text(
        f'<?xml version="1.0"?>\n<ecos:Scenario {ns}><ecos:Action t="0.0"><ecos:Variable id="instance::w_G">'
        f'<ecos:real value="1.0"/></ecos:Variable></ecos:Action></ecos:Scenario>\n'
    )

    def run(n: int) -> float:
        cmd = [str(ecos), "simulate", "--path", str(fmu), "--stopTime", repr(n * 1e-3), "--stepSize", "0.001",
               "--noParallel", "--noCsv", "--scenarioConfig", "scenario.xml"]
        start = time.perf_counter()
        subprocess.run(cmd, cwd=work, env=env, check=True, capture_output=True)
        return time.perf_counter() - start

    short, long = min(run(steps // 10) for _ in range(3)), min(run(steps) for _ in range(3))
    return (long - short) / (steps - steps // 10)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fmus = {"native": export_native(out=tmp / "GustSectionNative.fmu"), "pythonfmu": build_fmu(tmp / "GustSection.fmu")}
        for label, timer in (("fmpy simulate_fmu", time_simulate_fmu), ("fmpy FMU2Slave", time_low_level)):
            samples: dict[str, list[float]] = {name: [] for name in fmus}
            for _ in range(args.repeats):
                for name, fmu in fmus.items():
                    samples[name].append(timer(fmu, args.steps, 1e-3))
            native, python = (statistics.median(samples[n]) * 1e6 for n in ("native", "pythonfmu"))
            print(f"{label:18s}: native {native:7.2f} us/step, pythonfmu {python:7.2f} us/step, "
                  f"pythonfmu / native = {python / native:.1f}")
        ecos = _ecos(tmp)
        libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
        envs = {
            "native": {"PATH": "/usr/bin:/bin", "HOME": str(tmp)},
            "pythonfmu": dict(os.environ, LD_PRELOAD=str(libpython), PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ["PATH"]),
        }
        per_step = {name: time_ecos(ecos, fmus[name], args.steps, envs[name], tmp) * 1e6 for name in fmus}
        print(f"{'ecos (native host)':18s}: native {per_step['native']:7.2f} us/step, pythonfmu {per_step['pythonfmu']:7.2f} us/step, "
              f"pythonfmu / native = {per_step['pythonfmu'] / per_step['native']:.1f}")


if __name__ == "__main__":
    main()
