"""``gustfmu loads``: the design gust loads of CS-25.341 (:mod:`gustfmu.loads`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from gustfmu_physics.flight_point import FlightPoint
from gustfmu_physics.parameters import check_limit
from gustfmu_physics.regulations import H_RANGE

from ..configuration import ALL_PARAMETER_NAMES, FREEPLAY_NAME, parse_settings
from ..fmu_provider import FmuChoice, section_fmus
from ..fmu_run import FmuSession
from ..loads import LOAD_OUTPUTS, LoadsResult, black_box_point, is_section_fmu, run_loads
from .common import UsageError, flight_point, progress, result_folder, warn

__all__ = ["loads"]


def _check(args: argparse.Namespace) -> tuple[str, ...]:
    """The grid's and the budget's options; returns the outputs."""
    check_limit("H_points", args.H_points, "--H-points")
    check_limit("communication_step", args.step, "--step")
    if args.max_runs < 1:
        raise UsageError(f"--max-runs {args.max_runs!r} must be >= 1")
    if not (H_RANGE[0] <= args.H_min < args.H_max <= H_RANGE[1]):
        raise UsageError(f"the H grid [{args.H_min:g}, {args.H_max:g}] m must lie within CS-25.341(a)(3)'s "
                         f"[{H_RANGE[0]:g}, {H_RANGE[1]:g}] m, with --H-min < --H-max")
    outputs = LOAD_OUTPUTS if args.outputs is None else tuple(o.strip() for o in args.outputs.split(",") if o.strip())
    if not outputs:
        raise UsageError("--outputs needs at least one output name")
    return outputs


def _fmu_and_point(args: argparse.Namespace) -> tuple[Path, FlightPoint, dict[str, float], bool]:
    """The FMU, the flight point, the start values, and whether the FMU is the project's section."""
    choice = FmuChoice.parse(args.fmu)
    # the project's FMUs (a missing one is built) get the section's flight point; any other FMU is a black box
    if choice.user_file is not None and not is_section_fmu(choice.user_file):
        start_values = parse_settings(args.set, known_names=False)
        point = black_box_point(choice.user_file, start_values, args.U, args.altitude, args.Fg, args.Zmo, args.R1,
                                args.R2, args.at_VD, args.EAS, args.Mach)
        return choice.user_file, point, start_values, False
    settings = parse_settings(args.set, known_names=False, case=args.case)  # a case's freeplay too
    start_values = {k: v for k, v in settings.items() if k not in ALL_PARAMETER_NAMES}  # beta_freeplay
    args.set = [item for item in args.set if item.split("=", 1)[0].strip() not in start_values]
    if args.U is not None:
        args.set = [*args.set, f"U={args.U!r}"]
    point = flight_point(args)
    # with freeplay and without --fmu: the native freeplay FMU of the configuration (fmu_provider)
    beta_freeplay = start_values.get(FREEPLAY_NAME, 0.0)
    fmus = section_fmus(choice, freeplay=beta_freeplay > 0)
    if fmus.per_configuration:
        start_values.pop(FREEPLAY_NAME, None)  # frozen into the native FMU
    return fmus.section(point.params, point.options, beta_freeplay), point, start_values, True


def _print(result: LoadsResult, point: FlightPoint, outputs: tuple[str, ...], out: dict[str, Any]) -> None:
    """The human summary: the discrete maxima and the continuous design loads."""
    print(f"design gust loads at {point.altitude:g} m (rho {point.params.rho:.5g}, U {point.params.U:.5g} m/s TAS = "
          f"{point.EAS:.5g} m/s EAS = Mach {point.Mach:.4g}, F_g {point.F_g:.4g}); U_sigma {point.U_sigma:.4g} m/s:")
    print(f"  {'output':8s} {'discrete max':>14s} {'H [m]':>8s} {'U_sigma A_bar':>14s}")
    for y in outputs:
        o = out["discrete"]["outputs"][y]
        design = "-" if result.continuous is None else f"{result.continuous.design[y]:.6g}"
        print(f"  {y:8s} {o['max']:14.6g} {o['H_max']:8.2f} {design:>14s}")


def loads(args: argparse.Namespace) -> int:
    """``gustfmu loads``."""
    outputs = _check(args)
    say = progress("loads", args.quiet)
    with result_folder(args.out, "loads", ("loads.json", "loads.md")) as folder:
        fmu, point, start_values, section = _fmu_and_point(args)
        with FmuSession(fmu, outputs=outputs) as session:
            result = run_loads(point, session, np.linspace(args.H_min, args.H_max, args.H_points), args.step, say,
                               args.input, outputs, start_values, section, args.direct, args.max_runs,
                               args.prefilter)
        if folder is not None:
            from ..loads_report import write_loads

            written = write_loads(result, folder)
    if folder is not None:
        say(f"wrote {', '.join(p.name for p in written)} in {args.out}")
    out = result.to_json()
    if out["linear_validity"]["warning"]:
        warn(out["linear_validity"]["warning"])
    if args.json:
        print(json.dumps(out))
    else:
        _print(result, point, outputs, out)
    return 0
