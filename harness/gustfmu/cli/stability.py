"""``gustfmu flutter`` and ``frequency-response`` (:mod:`gustfmu.stability`)."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from gustfmu_physics.conventions import get_convention
from gustfmu_physics.dof import input_names
from gustfmu_physics.parameters import PARAMETER_INFO as SECTION_NAMES
from gustfmu_physics.parameters import ModelOptions, check_limit

from ..configuration import apply_settings, parse_settings, parse_sweep
from ..stability import analyse_flutter, analyse_flutter_sweep, analyse_frequency_response
from .common import UsageError, plot_path, warn_if_unstable

__all__ = ["flutter", "frequency_response"]


def _wrote(path: str) -> None:
    print(f"gustfmu: wrote {path}", file=sys.stderr)


def _flutter_sweep(args: argparse.Namespace, params, options: ModelOptions, search: dict[str, float]) -> int:
    name, values = parse_sweep(args.sweep)
    if name not in SECTION_NAMES or name == "U":
        raise UsageError(
            f"cannot sweep {name!r}: the flutter speed is searched over U, and the gust parameters do not "
            f"change it; sweep one of {', '.join(n for n in SECTION_NAMES if n != 'U')}"
        )
    analysis = analyse_flutter_sweep(params, name, values, options, search)
    if args.plot:
        analysis.plot(plot_path(args.plot))
        _wrote(args.plot)
    if args.json:
        print(json.dumps(analysis.to_json()))
    else:
        print(f"flutter speed against {name} ({args.dof}-DOF, Jones' Wagner approximation):")
        for v, r in zip(values, analysis.results):
            print(f"  {name} = {v:g}: {r.describe()}")
    return 0


def flutter(args: argparse.Namespace) -> int:
    """``gustfmu flutter``."""
    params, _ = apply_settings(parse_settings(args.set, case=args.case))
    options = ModelOptions(dof=args.dof)
    search = {"U_start": args.U_start, "U_stop": args.U_stop, "U_step": args.U_step}
    if args.sweep:
        return _flutter_sweep(args, params, options, search)
    warn_if_unstable(params, options)
    analysis = analyse_flutter(params, options, search)
    if args.plot:
        analysis.plot(plot_path(args.plot))
        _wrote(args.plot)
    if args.json:
        print(json.dumps(analysis.to_json()))
    else:
        print(f"{args.dof}-DOF section, R.T. Jones' Wagner approximation: {analysis.result.describe()}")
        if analysis.result.status == "flutter":
            print(f"with Theodorsen's exact C(k) (k-method, g = 0): {analysis.exact.describe()}")
    return 0


def frequency_response(args: argparse.Namespace) -> int:
    """``gustfmu frequency-response``."""
    params, gust = apply_settings(parse_settings(args.set, case=args.case))
    convention = get_convention(args.convention)
    if not args.omega_max > args.omega_min:
        raise UsageError(f"--omega-max {args.omega_max!r} must be > --omega-min {args.omega_min!r}")
    check_limit("frequency_points", args.points, "--points")
    if args.input not in input_names(args.dof):
        raise UsageError(f"--input {args.input} needs the control surface: it does not go with --dof {args.dof}")
    warn_if_unstable(params, convention.model_options(dof=args.dof))
    omega = np.geomspace(args.omega_min, args.omega_max, args.points)
    analysis = analyse_frequency_response(params, gust, convention, args.dof, args.input, omega)
    if args.plot:
        analysis.plot(plot_path(args.plot))
        _wrote(args.plot)
    if args.json:
        print(json.dumps(analysis.to_json()))
    else:
        peaks, what = analysis.peaks
        print(f"local peaks of {what} for input {args.input} ({convention.name} convention), omega [rad/s]: magnitude")
        for name in analysis.names:
            listed = ", ".join(f"{w:.4g}: {v:.4g}" for w, v in peaks[name]) or "none"
            print(f"  {name}: {listed}")
    return 0
