"""``gustfmu worst-case`` (any FMU, :mod:`gustfmu.worst_case`) and ``lco`` (freeplay, :mod:`gustfmu.lco`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..configuration import FREEPLAY_NAME, apply_settings, parse_number, parse_settings, parse_sweep
from ..fmu_provider import FmuChoice, section_fmus
from ..lco import LcoResult, lco_sweep
from ..worst_case import WorstCaseResult, worst_case as analyse, write_worst_case
from .common import UsageError, progress, result_folder

__all__ = ["worst_case", "lco"]


def _search_options(args: argparse.Namespace) -> dict[str, Any]:
    """The options of ``--search``: ssb's records, or mfb's ``--levels``."""
    if args.levels is not None and args.search != "mfb":
        raise UsageError(f"--levels {args.levels!r} goes with --search mfb (the intensities of its search)")
    if args.search == "ssb":
        chosen = {"records": args.records, "record_length": args.record_length, "intensity": args.intensity,
                  "seed": args.seed}
        return {name: value for name, value in chosen.items() if value is not None}  # None: the design intensity
    if args.search == "mfb" and args.levels is not None:
        return {"levels": [parse_number("--levels", v.strip()) for v in args.levels.split(",")]}
    return {}


def _print_search(result: WorstCaseResult) -> None:
    """The search's table: mfb per output and level, ssb per output."""
    search = result.search
    table = search.table  # type: ignore[union-attr]
    if search.method == "mfb":  # type: ignore[union-attr]
        print(f"  search mfb: the matched gust of each output at intensity s (design U_sigma "
              f"{table['design_intensity']:.4g} m/s), through the FMU; "
              f"{table['runs']} runs, {table['steps']} steps")
        print(f"  {'output':10s} {'s [m/s]':>8s} {'s/U_sigma':>9s} {'peak |y|':>12s} {'linear s K':>12s} {'ratio':>8s}")
        for y, o in table["outputs"].items():
            for s, peak, ratio in zip(table["levels"], o["peak"], o["ratio_to_linear"]):
                mark = "  <- worst per unit intensity" if s == o["worst_level"] else ""
                print(f"  {y:10s} {s:8.4g} {s / table['design_intensity']:9.3g} {peak:12.6g} {s * o['linear_K']:12.6g} "
                      f"{ratio:8.4g}{mark}")
        return
    percentile = next(k for k in next(iter(table["outputs"].values())) if k.startswith("percentile_"))
    print(f"  search ssb: {table['records']} records of {table['record_length']:g} s, RMS {table['intensity']:g} m/s, "
          f"seed {table['seed']}; {table['runs']} runs, {table['steps']} steps; linear: the design's response to the "
          "same records (stationary: A_bar and K above)")
    print(f"  {'output':10s} {'largest':>12s} {percentile.replace('percentile_', 'p'):>12s} {'RMS':>12s} "
          f"{'linear RMS':>12s} {'RMS ratio':>9s} {'linear max':>12s} {'peak ratio':>10s}")
    for y, o in table["outputs"].items():
        print(f"  {y:10s} {o['largest_peak']:12.6g} {o[percentile]:12.6g} {o['rms']:12.6g} "
              f"{o['linear_rms_same_records']:12.6g} {o['rms_ratio_to_linear_same_records']:9.4g} "
              f"{o['linear_largest_peak_same_records']:12.6g} {o['peak_ratio_to_linear_same_records']:10.4g}")


def worst_case(args: argparse.Namespace) -> int:
    """``gustfmu worst-case``."""
    settings = parse_settings(args.set, known_names=False, case=args.case)
    outputs = [o.strip() for o in args.output.split(",") if o.strip()]
    if not outputs:
        raise UsageError("--output needs at least one output name")
    fmu = Path(args.fmu)  # checked by the analysis (gustfmu.fmu_file), before any FMU run
    if args.max_runs < 1:
        raise UsageError(f"--max-runs {args.max_runs!r} must be >= 1")
    search_options = _search_options(args)
    say = progress("worst-case")
    with result_folder(args.out, "worst-case", ("worst_case.json",)) as folder:
        result = analyse(fmu, args.input, outputs, settings, args.U, args.dt, args.duration, args.amplitude,
                         args.energy_fraction, args.search, search_options, say, args.max_runs)
        if folder is not None:
            paths = write_worst_case(result, args.input, folder)
    if folder is not None:
        say(f"wrote {', '.join(p.name for p in paths)} in {args.out}")
    doc = result.to_json()
    if args.json:
        print(json.dumps(doc))
        return 0
    design = "" if result.reference is None else f", designed on its linear reference {result.reference}"
    print(f"{fmu.name}: {'linear' if result.linear else 'NOT linear'}{design}, dt {result.dt:g} s, impulse response "
          f"{result.impulse_response_length} steps ({result.duration:g} s), U {result.U:g} m/s; "
          f"{result.runs} FMU runs (at most {result.planned_runs['total']}, budget {result.max_runs}), "
          f"{result.steps} steps")
    for y, o in result.outputs.items():
        print(f"  {y:10s} A_bar {o.A_bar:12.6g}  K {o.K:12.6g}  FMU peak {o.peak:12.6g} at {o.t_peak:.4g} s")
    if result.search is not None:
        _print_search(result)
    return 0


def _print_lco(result: LcoResult, delta: float, onset: dict[str, float | None]) -> None:
    """The human summary: the bifurcation points, the onsets and the describing function's limit cycles."""
    flutter = f"{result.flutter_speed:.4g} m/s" if result.flutter_speed is not None else "none below 400 m/s"
    print(f"freeplay half-width delta {delta:.6g} rad ({np.degrees(delta):.4g} deg), linear flutter speed {flutter}; "
          f"{result.runs} airspeeds, {result.steps} FMU steps ({result.fmu_model}) in {result.seconds:.1f} s")
    print(f"  {'U':>6s} {'sweep':5s} {'kind':15s} {'beta/delta':>10s} {'f [Hz]':>8s} {'mean beta/delta':>15s}")
    for p in result.points:
        f = f"{p.frequency:8.4g}" if p.frequency is not None else f"{'-':>8s}"
        print(f"  {p.U:6.4g} {p.direction:5s} {p.kind:15s} {p.amplitude['beta'] / delta:10.4g} {f} "
              f"{p.mean['beta'] / delta:15.3g}")
    for way, U in onset.items():
        print(f"  onset ({way}): {'none' if U is None else f'{U:g} m/s'}")
    stable = [p for p in result.describing_function if p.stable]
    if stable:
        print(f"  describing function: stable limit cycles from U = {min(p.U for p in stable):.4g} m/s, "
              f"beta/delta {min(p.beta_over_delta for p in stable):.4g} to {max(p.beta_over_delta for p in stable):.4g}")


def lco(args: argparse.Namespace) -> int:
    """``gustfmu lco``."""
    settings = parse_settings(args.set, case=args.case, freeplay=True)
    delta = settings.pop(FREEPLAY_NAME, None)
    if delta is None:
        raise UsageError(f"lco needs the freeplay half-width: --set {FREEPLAY_NAME}=RAD, or --case with freeplay")
    params, _ = apply_settings(settings)
    _, speeds = parse_sweep(f"U={args.U}")
    initial = parse_settings(args.initial, known_names=False)
    say = progress("lco")
    marching = {"dt": args.dt, "window": args.window, "time_limit": args.time_limit}
    with result_folder(args.out, "lco", ("lco.json", "bifurcation.png")) as folder:
        # without --fmu: the native freeplay FMU of each airspeed (fmu_provider)
        fmus = section_fmus(FmuChoice.parse(args.fmu), freeplay=True)
        result = lco_sweep(fmus, params, delta, speeds.tolist(), args.direction, initial or None, args.case, marching,
                           say)
        if folder is not None:
            from ..lco_report import write_lco

            written = write_lco(result, folder)
    if folder is not None:
        say(f"wrote {', '.join(p.name for p in written)} in {args.out}")
    doc = result.to_json()
    if args.json:
        print(json.dumps(doc))
        return 0
    _print_lco(result, delta, doc["onset"])
    return 0
