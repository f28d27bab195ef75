"""Cost of one communication step: the native FMU beside the pythonfmu FMU, in fmpy and in ecos.

* fmpy: ``simulate_fmu`` and a low-level ``FMU2Slave`` loop (setReal, doStep, getReal),
  medians of alternating repeats (bench_fmu_step.py's timers).
* ecos (a native host): the wall time of two runs of different length, differenced,
  so that process start and FMU loading cancel. The pythonfmu FMU needs LD_PRELOAD of
  libpython there; the native one runs in a clean environment.
* freeplay: the Conner et al. 1997 section at 15 m/s, a 1-cos gust, then the flap's limit
  cycle (about 40 switches a second), in the low-level loop and in a bare ctypes loop of
  fmi2SetReal and fmi2DoStep: the native freeplay FMU against the linear native FMU of the
  same section and the pythonfmu freeplay FMU, from the same run (medians of alternating
  repeats), as ratios; and the two native FMUs in ecos, where the host costs least.
* physics stepper: the cost of a step of ``gustfmu_physics.freeplay.FreeplayStepper`` (what the
  pythonfmu freeplay FMU runs) against the linear ``HeldInputStepper``'s of the same section,
  from the same run (best of alternating repeats): the Conner section at 18 m/s, 5 ms steps,
  a 1-cos gust, 20 s of limit cycle (about a fifth of the steps switch). ``--stepper-only``
  runs this block alone (no FMU is built).
* lco: one sweep of ``gustfmu.lco.lco_sweep`` (the Conner section, 5, 8, 15 and 18 m/s up and
  down, 2 ms steps, windows of 1 s, at most 10 s per airspeed) through the native freeplay FMUs
  (one per airspeed, exported before the timing) and through the pythonfmu FMU, alternating, best
  of the repeats, as a ratio, with the largest relative difference of their amplitudes. (Not 12
  m/s: the motion there is chaotic, a difference of 1e-12 grows some 50 times every 3 s, in either
  FMU alone too.) ``--lco-only`` runs this block alone.

Usage: python bench/bench_native_step.py [--steps 20000] [--repeats 5] [--freeplay-only | --stepper-only | --lco-only]
"""

from __future__ import annotations

import argparse
import dataclasses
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

import numpy as np

from gustfmu.configuration import CASES, apply_settings
from gustfmu.fmu_build import build_fmu
from gustfmu.fmu_provider import SectionFmus
from gustfmu.lco import lco_sweep
from gustfmu.native_export import export_native
from gustfmu_physics.freeplay import FreeplayStepper
from gustfmu_physics.lti import HeldInputStepper
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import ModelOptions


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


def _medians(fmus: dict[str, Path], timer, repeats: int) -> dict[str, float]:
    """Microseconds per step of each FMU: the median of ``repeats`` alternating runs of ``timer(name, fmu)``."""
    samples: dict[str, list[float]] = {name: [] for name in fmus}
    for _ in range(repeats):
        for name, fmu in fmus.items():
            samples[name].append(timer(name, fmu))
    return {name: statistics.median(values) * 1e6 for name, values in samples.items()}


def bench_freeplay(folder: Path, python_fmu: Path, steps: int, repeats: int) -> None:
    """The freeplay block of the module notes."""
    case = CASES["conner1997"]
    params, _ = apply_settings({**case.values, "U": 15.0})
    dt = 1e-3
    t = np.arange(steps) * dt
    gust = np.where(t < 0.2, 1.5 * (1.0 - np.cos(2 * np.pi * t / 0.2)), 0.0)
    fmus = {"native linear": export_native(params, ModelOptions(), folder / "linear.fmu", platforms=("linux",),
                                           interface="cs"),
            "native freeplay": export_native(params, ModelOptions(), folder / "freeplay.fmu", platforms=("linux",),
                                             beta_freeplay=case.beta_freeplay),
            "pythonfmu freeplay": python_fmu}
    start = {"pythonfmu freeplay": {**params.as_dict(), "beta_freeplay": case.beta_freeplay}}
    print(f"freeplay: the Conner 1997 section at 15 m/s, a limit cycle over {steps * dt:g} s")
    for label, raw in (("fmpy FMU2Slave", False), ("ctypes set+doStep", True)):
        cost = _medians(fmus, lambda name, fmu, raw=raw: time_low_level(fmu, steps, dt, gust, start.get(name), raw),
                        repeats)
        print(f"{label:18s}: " + ", ".join(f"{name} {value:.2f} us/step" for name, value in cost.items()))
        print(f"{'':18s}  native freeplay / native linear = {cost['native freeplay'] / cost['native linear']:.2f}, "
              f"pythonfmu freeplay / native freeplay = {cost['pythonfmu freeplay'] / cost['native freeplay']:.1f}")
    # ecos's scenario holds w_G = 1 m/s from t = 0 (the flap beats through the band too, ~875 switches in
    # 20 s); the pythonfmu FMU's beta_freeplay cannot be set there, so only the native FMUs run
    ecos, clean = _ecos(folder), {"PATH": "/usr/bin:/bin", "HOME": str(folder)}
    native = {name: time_ecos(ecos, fmus[name], steps, clean, folder) * 1e6 for name in ("native linear", "native freeplay")}
    print(f"{'ecos (native host)':18s}: " + ", ".join(f"{name} {value:.2f} us/step" for name, value in native.items())
          + f"; native freeplay / native linear = {native['native freeplay'] / native['native linear']:.2f}")


def bench_physics_stepper(repeats: int) -> None:
    """The physics stepper block of the module notes."""
    case = CASES["conner1997"]
    params, _ = apply_settings({**case.values, "U": 18.0})
    model = build_model(params, ModelOptions())
    dt, steps = 5e-3, 4000
    t = np.arange(steps) * dt
    inputs = np.column_stack([np.where(t < 0.2, 1.5 * (1.0 - np.cos(2 * np.pi * t / 0.2)), 0.0), np.zeros(steps)])
    n = model.n_states

    def freeplay() -> float:
        stepper = FreeplayStepper(model, case.beta_freeplay)
        x, r = np.zeros(n), 0
        start = time.perf_counter()
        for u in inputs:
            x, r = stepper.step(x, u, dt, r)
        return time.perf_counter() - start

    def linear() -> float:
        stepper = HeldInputStepper(model)
        x = np.zeros(n)
        start = time.perf_counter()
        for u in inputs:
            x = (stepper.step_matrix(dt) @ np.concatenate([x, u]))[:n]
        return time.perf_counter() - start

    cost = {"freeplay": [], "linear": []}
    for _ in range(repeats):
        cost["freeplay"].append(freeplay())
        cost["linear"].append(linear())
    fp, lin = (min(cost[name]) / steps * 1e6 for name in ("freeplay", "linear"))
    print(f"physics stepper: the Conner 1997 section at 18 m/s, 5 ms steps, {steps * dt:g} s: FreeplayStepper "
          f"{fp:.1f} us/step, HeldInputStepper {lin:.1f} us/step, freeplay / linear = {fp / lin:.1f}")


def bench_lco(folder: Path, python_fmu: Path, repeats: int) -> None:
    """The lco block of the module notes."""
    case = CASES["conner1997"]
    params, _ = apply_settings({**case.values, "U": 5.0})
    speeds, settings = [5.0, 8.0, 15.0, 18.0], {"window": 1.0, "time_limit": 10.0}
    fmus = {"native": SectionFmus(native_folder=folder / "native-fmus"), "pythonfmu": SectionFmus(python_fmu)}
    for speed in speeds:  # exported here, not in the timing
        fmus["native"].section(dataclasses.replace(params, U=speed), ModelOptions(), case.beta_freeplay)
    seconds: dict[str, list[float]] = {name: [] for name in fmus}
    marching: dict[str, list[float]] = {name: [] for name in fmus}
    results = {}
    for _ in range(repeats):
        for name, section in fmus.items():
            start = time.perf_counter()
            results[name] = lco_sweep(section, params, case.beta_freeplay, speeds, "both", settings=settings)
            seconds[name].append(time.perf_counter() - start)
            marching[name].append(results[name].seconds)
    native, python = results["native"], results["pythonfmu"]
    worst = max(abs(a.amplitude[k] - b.amplitude[k]) / b.amplitude[k] for a, b in zip(native.points, python.points)
                for k in ("h", "alpha", "beta"))
    print(f"lco: one sweep of the Conner 1997 section, {len(native.points)} airspeeds "
          f"({', '.join(p.kind for p in native.points)}), {native.steps} FMU steps; "
          f"largest relative amplitude difference {worst:.1e}")
    for label, times in (("the call", seconds), ("the marching", marching)):
        best = {name: min(values) for name, values in times.items()}
        print(f"  {label:12s}: native {best['native']:.3f} s, pythonfmu {best['pythonfmu']:.3f} s, "
              f"pythonfmu / native = {best['pythonfmu'] / best['native']:.1f}")


def bench_linear(tmp: Path, python_fmu: Path, steps: int, repeats: int) -> None:
    """The linear native FMU against the pythonfmu FMU, in fmpy and in ecos (the module notes)."""
    fmus = {"native": export_native(out=tmp / "GustSectionNative.fmu"), "pythonfmu": python_fmu}
    for label, timer in (("fmpy simulate_fmu", time_simulate_fmu), ("fmpy FMU2Slave", time_low_level)):
        cost = _medians(fmus, lambda _name, fmu, timer=timer: timer(fmu, steps, 1e-3), repeats)
        native, python = cost["native"], cost["pythonfmu"]
        print(f"{label:18s}: native {native:7.2f} us/step, pythonfmu {python:7.2f} us/step, "
              f"pythonfmu / native = {python / native:.1f}")
    ecos = _ecos(tmp)
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    envs = {
        "native": {"PATH": "/usr/bin:/bin", "HOME": str(tmp)},
        "pythonfmu": dict(os.environ, LD_PRELOAD=str(libpython), PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ["PATH"]),
    }
    per_step = {name: time_ecos(ecos, fmus[name], steps, envs[name], tmp) * 1e6 for name in fmus}
    print(f"{'ecos (native host)':18s}: native {per_step['native']:7.2f} us/step, pythonfmu {per_step['pythonfmu']:7.2f} us/step, "
          f"pythonfmu / native = {per_step['pythonfmu'] / per_step['native']:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    only = parser.add_mutually_exclusive_group()
    only.add_argument("--freeplay-only", action="store_true", help="only the freeplay and physics stepper blocks")
    only.add_argument("--stepper-only", action="store_true", help="only the physics stepper block")
    only.add_argument("--lco-only", action="store_true", help="only the lco block")
    args = parser.parse_args()
    if not args.lco_only:
        bench_physics_stepper(args.repeats)
    if args.stepper_only:
        return
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        python_fmu = build_fmu(tmp / "GustSection.fmu")
        if not (args.freeplay_only or args.lco_only):
            bench_linear(tmp, python_fmu, args.steps, args.repeats)
        if not args.lco_only:
            bench_freeplay(tmp, python_fmu, args.steps, args.repeats)
        bench_lco(tmp, python_fmu, args.repeats)


if __name__ == "__main__":
    main()
