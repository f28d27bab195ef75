"""Model exchange of the native FMU: its error against the exact response, the cost of one
derivative evaluation in fmpy, and a CVode run of the MFT gust through model exchange against
co-simulation, all from the same run.

* Error against exact: the MFT critical gust's samples, linear between them, integrated through
  the FMU's derivatives by a host that sets the inputs at every evaluation (scipy's DOP853 at
  rtol 1e-12), against scipy's ``lsim(interp=True)``, exact for a piecewise-linear input; and
  fmpy's CVode with the held gust (a step at every sample) against the exact held-input response.
* One derivative evaluation: what fmpy's CVode right-hand side calls (``setTime``,
  ``setContinuousStates``, ``getDerivatives`` on ``FMU2Model``), and ``getDerivatives`` alone.
* The MFT gust: ``simulate_fmu`` of the co-simulation interface (held input, exact) against
  ``simulate_fmu`` of the model-exchange interface with CVode, the same held input given as a
  step at every sample (fmpy handles each as an input event), and the samples alone (fmpy 0.3.32
  sets continuous inputs only at its communication points and CVode's steps overrun them, so the
  inputs are neither held nor interpolated: the error is printed beside it).

The gust is the MFT critical gust of ``h`` at the paper's section under the ``consistent``
convention (physical time, the FMU's own time).

Usage: python bench/bench_model_exchange.py [--evaluations 20000] [--tolerance 1e-10] [--step 0.002]
"""

from __future__ import annotations

import argparse
import ctypes
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Model
from scipy import integrate, signal

from gustfmu.fmu_run import FmuSession, simulate_fmu_checked
from gustfmu.native_export import export_native
from gustfmu.study import GustStudy, StudyConfig
from gustfmu_physics.lti import HeldInputStepper
from gustfmu_physics.model import build_model

OUTPUTS = ("h", "alpha", "beta", "lift", "M_alpha")


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _instance(fmu: Path, folder: Path) -> tuple[FMU2Model, dict[str, int], int]:
    md = read_model_description(str(fmu))
    model = FMU2Model(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=str(folder)),
                      modelIdentifier=md.modelExchange.modelIdentifier, instanceName="bench")
    model.instantiate()
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    model.exitInitializationMode()
    model.newDiscreteStates()
    model.enterContinuousTimeMode()
    return model, {v.name: v.valueReference for v in md.modelVariables}, md.numberOfContinuousStates


def derivative_cost(fmu: Path, folder: Path, count: int) -> tuple[float, float]:
    """Seconds per right-hand side as fmpy's CVode evaluates it, and per getDerivatives alone."""
    model, _, n = _instance(fmu, folder)
    x, dx = (ctypes.c_double * n)(*np.linspace(1e-3, 2e-3, n)), (ctypes.c_double * n)()
    start = time.perf_counter()
    for k in range(count):
        model.setTime(k * 1e-6)
        model.setContinuousStates(x, n)
        model.getDerivatives(dx, n)
    rhs = (time.perf_counter() - start) / count
    start = time.perf_counter()
    for _ in range(count):
        model.getDerivatives(dx, n)
    alone = (time.perf_counter() - start) / count
    model.terminate()
    model.freeInstance()
    return rhs, alone


def continuous_error(fmu: Path, folder: Path, t: np.ndarray, w: np.ndarray, system) -> dict[str, float]:
    """The FMU integrated with the inputs set at every evaluation, against lsim(interp=True)."""
    model, vr, n = _instance(fmu, folder)
    x = (ctypes.c_double * n)()
    dx = (ctypes.c_double * n)()

    def load(time_: float, state: np.ndarray) -> None:
        model.setTime(time_)
        x[:] = state
        model.setContinuousStates(x, n)
        model.setReal([vr["w_G"]], [float(np.interp(time_, t, w))])

    def f(time_: float, state: np.ndarray) -> np.ndarray:
        load(time_, state)
        model.getDerivatives(dx, n)
        return np.array(dx)

    solution = integrate.solve_ivp(f, (t[0], t[-1]), np.zeros(n), method="DOP853", t_eval=t, rtol=1e-12, atol=1e-15)
    got = np.empty((t.size, len(OUTPUTS)))
    for k in range(t.size):
        load(t[k], solution.y[:, k])
        got[k] = model.getReal([vr[name] for name in OUTPUTS])
    model.terminate()
    model.freeInstance()
    u = np.column_stack([w, np.zeros_like(w)])
    _, exact, _ = signal.lsim((system.A, system.B, system.C, system.D), u, t, interp=True)
    return {name: _rel(got[:, j], exact[:, system.output_names.index(name)]) for j, name in enumerate(OUTPUTS)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--evaluations", type=int, default=20000)
    parser.add_argument("--tolerance", type=float, default=1e-10, help="CVode's relative tolerance")
    parser.add_argument("--step", type=float, default=None,
                        help="the MFT grid step [s] (default the study's, 2 ms: 37500 steps, each an input event)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fmu = export_native(out=tmp / "n.fmu", platforms=("linux",))
        with FmuSession(fmu) as session:
            study = GustStudy(StudyConfig(convention="consistent", step=args.step), session)
            design = study.matched_filter()
            dt = study.config.step  # seconds
        section = build_model()  # the FMU's configuration
        held = design.w_g_held
        t = np.arange(held.size + 1) * dt
        print(f"MFT gust of h (consistent): {held.size} steps of {dt:g} s, {t[-1]:g} s", flush=True)

        rhs, alone = derivative_cost(fmu, tmp / "cost", args.evaluations)
        print(f"one derivative evaluation in fmpy (FMU2Model, {args.evaluations} calls): {rhs * 1e6:.2f} us "
              f"(setTime + setContinuousStates + getDerivatives, CVode's right-hand side); "
              f"getDerivatives alone {alone * 1e6:.2f} us", flush=True)

        errors = continuous_error(fmu, tmp / "continuous", t, design.w_g, section)
        print("model exchange, the gust's samples linear between them, the inputs set at every evaluation "
              "(DOP853, rtol 1e-12), against lsim(interp=True): " + ", ".join(f"{k} {v:.1e}" for k, v in errors.items()),
              flush=True)

        start = time.perf_counter()
        cs = simulate_fmu_checked(fmu, t, {"w_G": np.append(held, held[-1]), "beta_c": np.zeros(t.size)}, outputs=OUTPUTS)
        cs_time = time.perf_counter() - start
        stepped = np.zeros(2 * held.size, dtype=[("time", float), ("w_G", float), ("beta_c", float)])
        stepped["time"] = np.repeat(t[:-1], 2)[1:].tolist() + [t[-1]]
        stepped["w_G"] = np.repeat(held, 2)
        start = time.perf_counter()
        me = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=args.tolerance,
                          stop_time=t[-1], output_interval=dt, input=stepped, output=list(OUTPUTS))
        me_time = time.perf_counter() - start
        _, first = np.unique(me["time"], return_index=True)
        x, y = HeldInputStepper(section.select(list(OUTPUTS), "w_G")).simulate(held, dt)
        samples = np.zeros(t.size, dtype=[("time", float), ("w_G", float), ("beta_c", float)])
        samples["time"], samples["w_G"] = t, design.w_g
        start = time.perf_counter()
        plain = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=args.tolerance,
                             stop_time=t[-1], output_interval=dt, input=samples, output=list(OUTPUTS))
        plain_time = time.perf_counter() - start
        u = np.column_stack([design.w_g, np.zeros_like(design.w_g)])
        _, smooth, _ = signal.lsim((section.A, section.B, section.C, section.D), u, t, interp=True)
        h = section.output_names.index("h")
        print(f"co-simulation, simulate_fmu:                         {cs_time:7.2f} s")
        print(f"model exchange, CVode rtol {args.tolerance:g}, a step at every sample: {me_time:7.2f} s "
              f"= {me_time / cs_time:5.1f} x co-simulation; h against co-simulation {_rel(me['h'][first], cs['h']):.1e}, "
              f"against the exact held response {_rel(me['h'][first], y[:, 0]):.1e}")
        print(f"model exchange, CVode rtol {args.tolerance:g}, the samples alone:      {plain_time:7.2f} s "
              f"= {plain_time / cs_time:5.1f} x co-simulation; h against the exact interpolated response "
              f"{_rel(plain['h'], smooth[:, h]):.1e} (fmpy 0.3.32 does not interpolate between its points)")


if __name__ == "__main__":
    main()
