"""Cost of one communication step of GustSection.fmu against pythonfmu's floor.

The floor is a do-nothing pythonfmu slave with the same variables (registered by the
same function), built in this run. Both FMUs are timed in the same process,
alternately, through fmpy's ``simulate_fmu`` and through a low-level ``FMU2Slave``
loop (setReal w_G, doStep, getReal h/alpha/beta); the figures are the medians of
``--repeats`` runs of ``--steps`` steps. Goal: GustSection <= 1.3 x the floor.

Usage: python bench/bench_fmu_step.py [--steps 20000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import ctypes
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

import gustfmu_slave
from gustfmu.fmu_build import BUNDLED_PACKAGES, build_fmu

FLOOR_SLAVE = '''"""Do-nothing slave with GustSection's variables: pythonfmu's floor."""
from pythonfmu import Fmi2Slave

from gustfmu_slave.section_slave import register_variables


def _zero():
    return 0.0


class GustSectionFloor(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        register_variables(self, lambda v: _zero if v.causality == "output" else None,
                           lambda v: lambda value, name=v.name: setattr(self, name, value))

    def do_step(self, current_time, step_size):
        return True
'''


def build_floor(folder: Path) -> Path:
    from pythonfmu.builder import FmuBuilder

    folder = folder / "floor"
    folder.mkdir()
    script = folder / "GustSectionFloor.py"
    script.write_text(FLOOR_SLAVE)
    # next to the floor's script, so that pythonfmu's builder imports it from there
    shutil.copy2(gustfmu_slave.SLAVE_SCRIPT, folder / "GustSection.py")
    return FmuBuilder.build_FMU(
        script, dest=folder,
        project_files=[folder / "GustSection.py", *(Path(package.__file__).parent for package in BUNDLED_PACKAGES)]
    )


def time_simulate_fmu(fmu: Path, steps: int, dt: float) -> float:
    t = np.arange(steps + 1) * dt
    table = np.array(list(zip(t, np.sin(20 * t), np.zeros_like(t))), dtype=[("time", float), ("w_G", float), ("beta_c", float)])
    start = time.perf_counter()
    simulate_fmu(str(fmu), stop_time=steps * dt, output_interval=dt, input=table, output=["h", "alpha", "beta"])
    return (time.perf_counter() - start) / steps


def time_low_level(fmu: Path, steps: int, dt: float, gust: np.ndarray | None = None,
                   start_values: dict[str, float] | None = None, raw: bool = False) -> float:
    """Seconds per step of setReal w_G, doStep, getReal h/alpha/beta; ``gust`` (default a
    small sawtooth) is w_G at each step, ``start_values`` are set in initialisation mode.
    ``raw``: the binary's fmi2SetReal and fmi2DoStep through ctypes alone (no fmpy wrapper, no
    getReal), the closest a Python loop comes to the FMU's own cost."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    gust = 0.001 * (np.arange(steps) % 7) if gust is None else gust
    with tempfile.TemporaryDirectory() as tmp:
        slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), tmp),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        if start_values:
            slave.setReal([vr[n] for n in start_values], list(start_values.values()))
        slave.exitInitializationMode()
        w_in, outs = [vr["w_G"]], [vr["h"], vr["alpha"], vr["beta"]]
        values = gust.tolist()
        if raw:
            elapsed = _raw_loop(slave, vr["w_G"], values, dt)
        else:
            start = time.perf_counter()
            for k in range(steps):
                slave.setReal(w_in, [values[k]])
                slave.doStep(k * dt, dt)
                slave.getReal(outs)
            elapsed = time.perf_counter() - start
        slave.terminate()
        slave.freeInstance()
    return elapsed / steps


def _raw_loop(slave: FMU2Slave, w_ref: int, values: list[float], dt: float) -> float:
    """Seconds of the ``raw`` loop of :func:`time_low_level`."""
    set_real, do_step = slave.dll.fmi2SetReal, slave.dll.fmi2DoStep
    set_real.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t, ctypes.POINTER(ctypes.c_double)]
    do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    component, ref, value = slave.component, (ctypes.c_uint * 1)(w_ref), (ctypes.c_double * 1)()
    start = time.perf_counter()
    for k, w in enumerate(values):
        value[0] = w
        set_real(component, ref, 1, value)
        if do_step(component, k * dt, dt, 1) != 0:
            raise RuntimeError(f"fmi2DoStep failed at step {k}")
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    dt = 1e-3
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fmus = {"GustSection": build_fmu(tmp / "GustSection.fmu"), "floor": build_floor(tmp)}
        for label, timer in (("simulate_fmu", time_simulate_fmu), ("FMU2Slave loop", time_low_level)):
            samples: dict[str, list[float]] = {name: [] for name in fmus}
            for _ in range(args.repeats):
                for name, fmu in fmus.items():  # alternate, so load changes hit both
                    samples[name].append(timer(fmu, args.steps, dt))
            full, floor = (statistics.median(samples[n]) * 1e6 for n in ("GustSection", "floor"))
            print(f"{label:15s}: GustSection {full:6.2f} us/step, floor {floor:6.2f} us/step, ratio {full / floor:.3f}")


if __name__ == "__main__":
    main()
