"""``gustfmu design-gla`` and ``gla``: gust-load alleviation (:mod:`gustfmu_physics.gla`, :mod:`gustfmu.gla`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from gustfmu_physics.gla import GLA_DEFAULTS, design_lqg, loop_summary
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import check_limit

from ..configuration import parse_number
from ..controller_file import read_controller, write_controller
from ..fmu_provider import controller_fmu
from ..gla import LOADS, GlaResult, run_gla
from ..gla_report import cell
from .common import UsageError, flight_point, progress, result_folder, section_fmu, warn

__all__ = ["design_gla", "gla"]


def _weights(items: list[str]) -> dict[str, float]:
    """--weight NAME=W, repeatable: the design weights over the defaults."""
    weights = dict(GLA_DEFAULTS["weights"])  # type: ignore[arg-type]
    for item in items:
        name, sep, text = item.partition("=")
        if not sep:
            raise UsageError(f"--weight {item!r} must be NAME=W")
        weights[name.strip()] = check_limit("lqr_weight", parse_number(f"--weight {name.strip()}", text),
                                            f"--weight {name.strip()}")
    return weights


def design_gla(args: argparse.Namespace) -> int:
    """``gustfmu design-gla``."""
    check_limit("sensor_noise", args.sensor_noise, "--sensor-noise")
    point = flight_point(args)
    sensors = [s.strip() for s in args.sensors.split(",") if s.strip()]
    design = design_lqg(point.params, point.options, sensors, _weights(args.weight), args.sensor_noise)
    info = {"method": "LQG (python-control lqr, lqe) on the section with the consistent von Karman prefilter",
            "weights": design.weights, "sensor_noise": design.sensor_noise, "U": point.params.U,
            "parameters": point.params.as_dict()}
    write_controller(args.out, design.controller, f"LQG gust-load alleviation, sensors {', '.join(design.sensors)}", info)
    print(f"wrote {args.out}: {design.controller.n_states} states, sensors {', '.join(design.sensors)}, "
          f"weights {design.weights}")
    summary = loop_summary(build_model(point.params, point.options), design.controller, point.params.U)
    print("  closed-loop poles, least damped first [1/s]: " + ", ".join(
        f"{p.real:.4g}{p.imag:+.4g}i" for p in summary.poles[:6] if p.imag >= 0.0))
    crossover = "" if summary.crossover is None else f" at {summary.crossover:.4g} rad/s"
    print(f"  margins at the plant input (beta_c): gain {summary.gain_margin:.4g}, phase {summary.phase_margin:.4g} deg"
          f"{crossover}, vector {summary.vector_margin:.4g}")
    print("  A_bar reductions: " + ", ".join(f"{y} {summary.reduction_percent[y]:.1f} %" for y in
                                              ("lift", "M_alpha", "M_beta", "h_ddot", "beta")))
    return 0


def _print(result: GlaResult) -> int:
    """The human summary; 1 for an unstable closed loop."""
    o, c, point = result.open, result.closed, result.point

    def speed(v: float | None) -> str:
        return "none found" if v is None else f"{v:.5g} m/s"

    print(f"gust-load alleviation at U = {point.params.U:g} m/s, altitude {point.altitude:g} m, dt {result.dt:g} s")
    print(f"  flutter speed: open {speed(o.flutter_speed)}, closed {speed(c.flutter_speed)}")
    if not c.stable:
        print(f"  UNSTABLE: {result.reduction_note}")
        return 1
    if not o.stable:
        print(f"  the open loop is UNSTABLE: {o.unstable_mode}; the closed loop alone, no reductions:")
    print(f"  {'load':8s} {'A_bar open':>12s} {'closed':>12s} {'-%':>6s} {'discrete open':>14s} {'closed':>12s} {'-%':>6s}")
    red = result.reduction_percent or {"A_bar": {}, "discrete_max": {}}
    for y in LOADS:
        print(f"  {y:8s} {cell(o.A_bar, y, '12.5g')} {c.A_bar[y]:12.5g} {cell(red['A_bar'], y, '6.1f')} "
              f"{cell(o.discrete_max, y, '14.5g')} {c.discrete_max[y]:12.5g} {cell(red['discrete_max'], y, '6.1f')}")
    open_beta = f"{o.beta_max:.4g} rad" if o.stable else "unstable"
    print(f"  largest beta_c {c.beta_c_max:.4g} rad, beta {c.beta_max:.4g} rad (limit {result.beta_limit:.4g}), "
          f"beta rate {c.beta_rate_max:.4g} rad/s (limit {result.beta_rate_limit:.4g}); open loop beta {open_beta}")
    print("  co-simulation, largest relative deviations: " + ", ".join(
        f"{k} {v:.2g}" for k, v in result.cosim.items() if v is not None))
    return 0


def gla(args: argparse.Namespace) -> int:
    """``gustfmu gla``."""
    check_limit("H_points", args.H_points, "--H-points")
    check_limit("energy_fraction", args.energy_fraction, "--energy-fraction")
    controller = read_controller(args.controller)
    point = flight_point(args)
    say = progress("gla", args.quiet)
    summary = f"from {Path(args.controller).name}"
    with (result_folder(args.out, "gla", ("gla.json", "gla.md")) as folder,
          controller_fmu(controller, folder, summary) as control):
        result = run_gla(point, controller, section_fmu(args, point.params, point.options), control, folder, args.dt,
                         args.energy_fraction, args.H_points, not args.no_libcosim, summary, say, args.beta_limit,
                         args.beta_rate_limit)
        if folder is not None:
            from ..gla_report import write_gla

            written = write_gla(result, folder)
    if folder is not None:
        say(f"wrote {', '.join(p.name for p in written)} in {args.out}")
    for warning in result.warnings:
        warn(warning)
    if args.json:
        print(json.dumps(result.to_json()))
        return 0
    return _print(result)
