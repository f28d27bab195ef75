"""The ``gustfmu`` command line.

Every subcommand prints plain text by default and, with ``--json``, one JSON object
whose keys are stable (regression scripts parse them). Bad arguments exit with
status 2 and a one-line message on stderr; a failed self-check exits with status 1.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

import numpy as np
from scipy import optimize
from scipy.signal import argrelmax

from gustfmu_physics.flutter import (
    FLUTTER_DEFAULTS,
    FlutterResult,
    find_flutter,
    flutter_exact_theodorsen,
    flutter_sweep,
    modal_branches,
)
from gustfmu_physics.frequency import transfer_function
from gustfmu_physics.parameters import ModelOptions
from gustfmu_physics.conventions import CONVENTIONS, get_convention

from .configuration import apply_settings, parse_settings, parse_sweep

__all__ = ["main"]


class UsageError(Exception):
    """A bad argument: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage block
        raise UsageError(message)


def _add_common(p: argparse.ArgumentParser, json_help: str = "print one JSON object") -> None:
    p.add_argument("--json", action="store_true", help=json_help)
    p.add_argument(
        "--set",
        metavar="NAME=VALUE",
        action="append",
        default=[],
        help="override a parameter (repeatable), e.g. --set omega_beta=50 --set U=20",
    )
    p.add_argument("--dof", type=int, choices=(2, 3), default=3, help="3 (default) or 2: the omega_beta -> infinity limit")


def _add_convention(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--convention",
        choices=tuple(CONVENTIONS),
        default="consistent",
        help="reading of eqs (30), (36), (37), (45): consistent (default) or paper",
    )


def _mode_json(mode: np.ndarray | None) -> dict[str, list[float]] | None:
    if mode is None:
        return None
    names = ("h_over_b", "alpha", "beta")
    return {name: [float(v.real), float(v.imag)] for name, v in zip(names, mode)}


def _flutter_json(result: FlutterResult) -> dict[str, Any]:
    return {
        "flutter_speed": result.flutter_speed,
        "flutter_frequency": result.flutter_frequency,
        "status": result.status,
        "message": result.describe(),
        "mode": _mode_json(result.mode),
    }


def _cmd_flutter(args: argparse.Namespace) -> int:
    params, _ = apply_settings(parse_settings(args.set))
    options = ModelOptions(dof=args.dof)
    search = {"U_start": args.U_start, "U_stop": args.U_stop, "U_step": args.U_step}
    if args.sweep:
        name, values = parse_sweep(args.sweep)
        results = flutter_sweep(params, name, values, options, **search)
        out = {
            name: values.tolist(),
            "flutter_speed": [r.flutter_speed for r in results],
            "flutter_frequency": [r.flutter_frequency for r in results],
            "status": [r.status for r in results],
            "dof": args.dof,
            "search": search,
            "parameters": params.as_dict(),
        }
        if args.plot:
            from .figures import plot_flutter_sweep, save

            two_dof = find_flutter(params, ModelOptions(dof=2), **search)
            save(plot_flutter_sweep(name, values, results, two_dof.flutter_speed), args.plot)
        if args.json:
            print(json.dumps(out))
        else:
            print(f"flutter speed against {name} ({args.dof}-DOF, Jones' Wagner approximation):")
            for v, r in zip(values, results):
                print(f"  {name} = {v:g}: {r.describe()}")
        return 0

    result = find_flutter(params, options, **search)
    exact = flutter_exact_theodorsen(params, options, result)
    out = _flutter_json(result)
    out["exact_theodorsen"] = {
        "flutter_speed": exact.flutter_speed,
        "flutter_frequency": exact.flutter_frequency,
    }
    out.update({"dof": args.dof, "search": search, "parameters": params.as_dict()})
    if args.plot:
        from .figures import plot_modal_branches, save

        top = result.flutter_speed * 1.25 if result.flutter_speed else args.U_stop
        U = np.linspace(args.U_start, top, 400)
        save(plot_modal_branches(modal_branches(params, U, options), result), args.plot)
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{args.dof}-DOF section, R.T. Jones' Wagner approximation: {result.describe()}")
        if result.status == "flutter":
            print(f"with Theodorsen's exact C(k) (k-method, g = 0): {exact.describe()}")
    return 0


def _cmd_frequency_response(args: argparse.Namespace) -> int:
    params, gust = apply_settings(parse_settings(args.set))
    convention = get_convention(args.convention)
    options = convention.model_options(dof=args.dof)
    if not args.omega_max > args.omega_min:
        raise UsageError(f"--omega-max {args.omega_max!r} must be > --omega-min {args.omega_min!r}")
    if args.points < 2:
        raise UsageError(f"--points {args.points!r} must be >= 2")
    prefilter = convention.prefilter(gust, params)
    to_work = convention.seconds_per_unit(params)

    def responses(omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        H = transfer_function(1j * omega * params.b / params.U, params, options)
        return H, H * prefilter.transfer(1j * omega * to_work)[:, :1]

    omega = np.geomspace(args.omega_min, args.omega_max, args.points)
    H, Hy = responses(omega)
    names = ("h", "alpha", "beta")[: args.dof]
    peaks = {}
    for j, name in enumerate(names):
        peaks[name] = []
        for i in argrelmax(np.abs(Hy[:, j]))[0]:
            res = optimize.minimize_scalar(
                lambda w: -abs(responses(np.array([w]))[1][0, j]),
                bounds=(omega[i - 1], omega[i + 1]),
                method="bounded",
                options={"xatol": 1e-9 * omega[i]},
            )
            peaks[name].append([float(res.x), float(-res.fun)])
    out = {
        "omega": omega.tolist(),
        "H": {name: np.abs(H[:, j]).tolist() for j, name in enumerate(names)},
        "GH": {name: np.abs(Hy[:, j]).tolist() for j, name in enumerate(names)},
        "GH_peaks": peaks,
        "convention": convention.name,
        "dof": args.dof,
        "parameters": params.as_dict(),
        "gust": gust.as_dict(),
    }
    if args.plot:
        from .figures import plot_frequency_response, save

        curves = {f"|G H_{n}|": Hy[:, j] for j, n in enumerate(names)}
        curves.update({f"|H_{n}|": H[:, j] for j, n in enumerate(names)})
        title = f"Frequency responses, {convention.name} convention (paper Fig. 4)"
        save(plot_frequency_response(omega, curves, params.omega_h, title), args.plot)
    if args.json:
        print(json.dumps(out))
    else:
        print(f"local peaks of |G H| ({convention.name} convention), omega [rad/s]: magnitude")
        for name in names:
            listed = ", ".join(f"{w:.4g}: {v:.4g}" for w, v in peaks[name]) or "none"
            print(f"  {name}: {listed}")
    return 0


def _cmd_build_fmu(args: argparse.Namespace) -> int:
    from .fmu_build import build_fmu

    path = build_fmu(args.out)
    print(f"built {path} ({path.stat().st_size / 1024:.0f} KiB) and its reference result beside it")
    return 0


def _positive(text: str) -> float:
    value = float(text)
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gustfmu``."""
    parser = _Parser(prog="gustfmu", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("flutter", help="flutter speed (eq 40), sweeps (Fig 3a), modes against airspeed (Fig 3b)")
    _add_common(p)
    p.add_argument("--sweep", metavar="NAME=START:STOP:STEP", help="sweep one parameter, e.g. omega_beta=5:120:5")
    p.add_argument("--plot", metavar="FILE.png", help="draw Fig 3b (or Fig 3a with --sweep)")
    p.add_argument("--U-start", type=_positive, default=FLUTTER_DEFAULTS["U_start"], help="search start [m/s] (default %(default)s)")
    p.add_argument("--U-stop", type=_positive, default=FLUTTER_DEFAULTS["U_stop"], help="search limit [m/s] (default %(default)s)")
    p.add_argument("--U-step", type=_positive, default=FLUTTER_DEFAULTS["U_step"], help="bracketing step [m/s] (default %(default)s)")
    p.set_defaults(func=_cmd_flutter)

    p = sub.add_parser("frequency-response", help="|H| of eq (41) and |G H| of eq (42) (Fig 4)")
    _add_common(p)
    p.add_argument("--plot", metavar="FILE.png", help="draw Fig 4")
    _add_convention(p)
    p.add_argument("--omega-min", type=_positive, default=1.0, help="[rad/s] (default %(default)s)")
    p.add_argument("--omega-max", type=_positive, default=300.0, help="[rad/s] (default %(default)s)")
    p.add_argument("--points", type=int, default=600, help="number of frequencies (default %(default)s)")
    p.set_defaults(func=_cmd_frequency_response)

    p = sub.add_parser("build-fmu", help="build the GustSection FMU (same as python build_fmu.py)")
    p.add_argument("-o", "--out", default="dist/GustSection.fmu", help="output FMU (default %(default)s)")
    p.set_defaults(func=_cmd_build_fmu)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except (UsageError, ValueError) as exc:
        print(f"gustfmu: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
