"""The ``gustfmu`` command line.

Every subcommand prints plain text by default and, with ``--json``, one JSON object
whose keys are stable (regression scripts parse them). Bad arguments exit with
status 2 and a one-line message on stderr; a failed self-check exits with status 1.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import signal
import sys
import threading
import warnings
from pathlib import Path
from collections.abc import Sequence
from contextlib import nullcontext
from typing import Any, ContextManager, NoReturn

import numpy as np
from fmpy.fmi1 import FMICallException

from gustfmu_physics.flutter import (FLUTTER_DEFAULTS, FlutterResult, find_flutter, flutter_exact_theodorsen, flutter_sweep,
                                    modal_branches)
from gustfmu_physics.gla import ACTUATOR_LIMITS
from gustfmu_physics.model import LINEAR_ANGLE_LIMIT
from gustfmu_physics.parameters import PARAMETER_INFO as SECTION_NAMES
from gustfmu_physics.parameters import CONVENTION_NAMES, ModelOptions, SectionParameters, check_limit

from .configuration import CASES, apply_settings, parse_number, parse_settings, parse_sweep
from .fmu_run import FmuSimulationError, SelfCheckError
from .lco import LCO_DEFAULTS

__all__ = ["main"]


class UsageError(Exception):
    """A bad argument: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage block
        raise UsageError(message)


def _add_set(p: argparse.ArgumentParser, text: str = "override a parameter (repeatable), e.g. --set omega_beta=50") -> None:
    p.add_argument("--set", metavar="NAME=VALUE", action="append", default=[], help=text)
    p.add_argument("--case", choices=tuple(CASES), default=None,
                   help="a named configuration, --set applied on top (conner1997: Conner et al. 1997; its freeplay "
                        "applies where the command models freeplay)")


_FMU_HELP = ("FMU to use (default $GUSTFMU_FMU or ~/.cache/gustfmu/GustSection.fmu, built if missing or stale; "
             "another FMU is used as it is); 'native': the native FMU of the configuration, exported once")


def _add_options(p: argparse.ArgumentParser, sign: bool = True) -> None:
    p.add_argument("--no-hinge-gust-moment", action="store_true", help="leave out M_beta^G (eq 34)")
    if sign:
        p.add_argument("--printed-gust-moment-sign", action="store_true", help="eq (30) with its printed sign")


def _add_flight_point(p: argparse.ArgumentParser) -> None:
    """The flight point's options (:func:`gustfmu.loads.flight_point`)."""
    p.add_argument("--altitude", type=float, default=0.0, help="pressure altitude [m] (default 0); rho follows it unless set")
    p.add_argument("--Fg", type=float, default=None, help="flight profile alleviation factor (default 1, or from --Zmo --R1 --R2)")
    p.add_argument("--Zmo", type=float, default=None, help="maximum operating altitude [m], for F_g (CS-25.341(a)(6))")
    p.add_argument("--R1", type=float, default=None, help="MLW / MTOW, for F_g")
    p.add_argument("--R2", type=float, default=None, help="MZFW / MTOW, for F_g")
    p.add_argument("--at-VD", action="store_true", help="at the design dive speed: half the reference gust velocities")


def _flight_point(args: argparse.Namespace):
    """The flight point of --set and the flight-point options."""
    from .loads import flight_point

    settings = parse_settings(args.set, case=args.case)
    apply_settings(settings)  # validates the names and values
    return flight_point(settings, args.altitude, args.Fg, args.Zmo, args.R1, args.R2, args.at_VD, _options(args))


def _add_common(p: argparse.ArgumentParser, json_help: str = "print one JSON object") -> None:
    p.add_argument("--json", action="store_true", help=json_help)
    _add_set(p)
    p.add_argument("--dof", type=int, choices=(2, 3), default=3, help="3 (default) or 2: the omega_beta -> infinity limit")


def _add_convention(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--convention",
        choices=CONVENTION_NAMES,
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


def _plot_path(path: str) -> str:
    """``--plot FILE``: its folder must exist (a figure never creates folders of its own)."""
    folder = Path(path).parent
    if not folder.is_dir():
        raise UsageError(f"--plot {path!r}: the folder {str(folder)!r} does not exist")
    return path


def _cmd_flutter(args: argparse.Namespace) -> int:
    params, _ = apply_settings(parse_settings(args.set, case=args.case))
    options = ModelOptions(dof=args.dof)
    search = {"U_start": args.U_start, "U_stop": args.U_stop, "U_step": args.U_step}
    if args.sweep:
        name, values = parse_sweep(args.sweep)
        if name not in SECTION_NAMES or name == "U":
            raise UsageError(
                f"cannot sweep {name!r}: the flutter speed is searched over U, and the gust parameters do not "
                f"change it; sweep one of {', '.join(n for n in SECTION_NAMES if n != 'U')}"
            )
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
            save(plot_flutter_sweep(name, values, results, two_dof.flutter_speed), _plot_path(args.plot))
            print(f"gustfmu: wrote {args.plot}", file=sys.stderr)
        if args.json:
            print(json.dumps(out))
        else:
            print(f"flutter speed against {name} ({args.dof}-DOF, Jones' Wagner approximation):")
            for v, r in zip(values, results):
                print(f"  {name} = {v:g}: {r.describe()}")
        return 0

    _warn_if_unstable(params, options)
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
        save(plot_modal_branches(modal_branches(params, U, options), result,
                                 f"{args.dof}-DOF, omega_beta = {params.omega_beta:g} rad/s"), _plot_path(args.plot))
        print(f"gustfmu: wrote {args.plot}", file=sys.stderr)
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{args.dof}-DOF section, R.T. Jones' Wagner approximation: {result.describe()}")
        if result.status == "flutter":
            print(f"with Theodorsen's exact C(k) (k-method, g = 0): {exact.describe()}")
    return 0


def _local_peaks(magnitude, omega: np.ndarray, values: np.ndarray) -> list[list[float]]:
    """``[omega, value]`` of each local maximum of ``values``, refined by bounded Brent on ``magnitude(w)``."""
    from scipy import optimize
    from scipy.signal import argrelmax

    peaks = []
    for i in argrelmax(values)[0]:
        res = optimize.minimize_scalar(lambda w: -magnitude(w), bounds=(omega[i - 1], omega[i + 1]), method="bounded",
                                       options={"xatol": 1e-9 * omega[i]})
        peaks.append([float(res.x), float(-res.fun)])
    return peaks


def _cmd_frequency_response(args: argparse.Namespace) -> int:
    from gustfmu_physics.conventions import get_convention
    from gustfmu_physics.frequency import frequency_response

    params, gust = apply_settings(parse_settings(args.set, case=args.case))
    convention = get_convention(args.convention)
    options = convention.model_options(dof=args.dof)
    if not args.omega_max > args.omega_min:
        raise UsageError(f"--omega-max {args.omega_max!r} must be > --omega-min {args.omega_min!r}")
    check_limit("frequency_points", args.points, "--points")
    if args.input == "beta_c" and args.dof == 2:
        raise UsageError("--input beta_c needs the control surface: it does not go with --dof 2")
    _warn_if_unstable(params, options)
    omega = np.geomspace(args.omega_min, args.omega_max, args.points)
    H = frequency_response(omega, params, args.input, options)
    names = ("h", "alpha", "beta")[: args.dof]
    out: dict[str, Any] = {
        "omega": omega.tolist(),
        "input": args.input,
        "H": {name: np.abs(v).tolist() for name, v in H.items()},
        "phase_deg": {name: np.degrees(np.angle(v)).tolist() for name, v in H.items()},
        "H_peaks": {name: _local_peaks(lambda w, n=name: abs(frequency_response(w, params, args.input, options)[n][0]),
                                       omega, np.abs(H[name])) for name in names},
        "GH": None,
        "GH_peaks": None,
        "convention": convention.name,
        "dof": args.dof,
        "parameters": params.as_dict(),
        "gust": gust.as_dict(),
    }
    if args.input == "w_G":  # the von Karman-filtered gust response of eq (42)
        H_q, GH = convention.frequency_responses(params, gust, omega, options)
        out["GH"] = {name: np.abs(GH[:, j]).tolist() for j, name in enumerate(names)}
        out["GH_peaks"] = {name: _local_peaks(
            lambda w, j=j: abs(convention.frequency_responses(params, gust, np.array([w]), options)[1][0, j]),
            omega, np.abs(GH[:, j])) for j, name in enumerate(names)}
    if args.plot:
        from gustfmu_physics.model import OUTPUT_INFO

        from .figures import gust_response_curves, plot_frequency_response, save

        per = "m/s" if args.input == "w_G" else "rad"
        loads = [n for n in ("h_ddot", "lift", "M_alpha", "M_beta") if n in H]
        curves = (gust_response_curves(H_q, GH) if args.input == "w_G"
                  else {f"|{n}| [{OUTPUT_INFO[n][0]} per rad]": H[n] for n in names})
        curves.update({f"|{n}| [{OUTPUT_INFO[n][0]} per {per}]": H[n] for n in loads})
        phase = {n: np.degrees(np.angle(H[n])) for n in (*names, *loads)}
        title = (f"Frequency responses, {convention.name} convention (paper Fig. 4)" if args.input == "w_G"
                 else "Response to the control-surface command beta_c")
        ylabel = None if args.input == "w_G" else "magnitude per rad of beta_c (units in the legend)"
        save(plot_frequency_response(omega, curves, params.omega_h, title, phase=phase,
                                     **({} if ylabel is None else {"ylabel": ylabel})), _plot_path(args.plot))
        print(f"gustfmu: wrote {args.plot}", file=sys.stderr)
    if args.json:
        print(json.dumps(out))
    else:
        peaks, what = (out["GH_peaks"], "|G H|") if args.input == "w_G" else (out["H_peaks"], "|H|")
        print(f"local peaks of {what} for input {args.input} ({convention.name} convention), omega [rad/s]: magnitude")
        for name in names:
            listed = ", ".join(f"{w:.4g}: {v:.4g}" for w, v in peaks[name]) or "none"
            print(f"  {name}: {listed}")
    return 0


def _cmd_build_fmu(args: argparse.Namespace) -> int:
    from .fmu_build import build_fmu

    path = build_fmu(args.out)
    print(f"built {path} ({path.stat().st_size / 1024:.0f} KiB)")
    return 0


def _options(args: argparse.Namespace) -> ModelOptions:
    """The model options of --no-hinge-gust-moment and --printed-gust-moment-sign (the FMUs' Booleans)."""
    from gustfmu_contract.section import model_options

    return model_options(not args.no_hinge_gust_moment, args.printed_gust_moment_sign)


def _fmu_path(args: argparse.Namespace, params: SectionParameters, options: ModelOptions) -> Path:
    """The FMU to use: --fmu, else $GUSTFMU_FMU, else the user cache; a project build is made if
    missing or stale, any other FMU used as it is. ``--fmu native``: the native FMU of this
    configuration (``params``, ``options``), exported into the user cache once."""
    from .fmu_build import ensure_fmu

    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "gustfmu"
    if args.fmu == "native":
        from .native_export import native_fmu_for

        return native_fmu_for(params, options, cache / "native-fmus")
    if args.fmu:
        path = Path(args.fmu)
    elif os.environ.get("GUSTFMU_FMU"):
        path = Path(os.environ["GUSTFMU_FMU"])
    else:
        path = cache / "GustSection.fmu"
    return ensure_fmu(path)


def _study(args: argparse.Namespace):
    from .fmu_run import FmuSession
    from .paper import fmu_outputs
    from .study import GustStudy, StudyConfig

    params, gust = apply_settings(parse_settings(args.set, case=args.case))
    config = StudyConfig(params, gust, args.convention, args.response, not args.no_hinge_gust_moment, args.step)
    session = FmuSession(_fmu_path(args, params, config.convention.model_options(hinge_gust_moment=config.hinge_gust_moment)),
                         outputs=fmu_outputs)
    return GustStudy(config, session), session


def _peak_json(study, peak) -> dict[str, Any]:
    """The keys ``mft`` and ``one-minus-cosine`` share: the FMU's peak and the configuration."""
    from .study import dof_energies

    return {
        "response": study.config.response,
        "peak": peak.value,
        "tau_peak": peak.time,
        "time_unit": study.config.convention.time_unit,
        "energy": dof_energies(peak),
        "parameters": study.config.params.as_dict(),
        "gust": study.config.gust.as_dict(),
    }


def _cmd_mft(args: argparse.Namespace) -> int:
    if args.tau0 is not None and not (np.isfinite(args.tau0) and args.tau0 > 0):
        raise UsageError(f"--tau0 {args.tau0!r} must be a finite number > 0")
    study, session = _study(args)
    try:
        result = study.mft(args.tau0)
    finally:
        session.close()
    d = result.design
    # the analysis's own identities: K <= sigma_hy (a truncation), and the FMU's peak is K
    if not (0.0 < d.K <= d.sigma_hy * (1 + 1e-9) and abs(result.peak.value - d.K) <= 5e-3 * d.K):
        print(f"gustfmu: self-check failed: K = {d.K:.6g}, sigma_hy = {d.sigma_hy:.6g}, FMU peak = "
              f"{result.peak.value:.6g}: matched filter theory's identities do not hold here", file=sys.stderr)
        return 1
    out = {"convention": study.config.convention.name, "sigma_hy": d.sigma_hy, "K": d.K, "tau0": d.tau0, "R": d.R}
    out.update(_peak_json(study, result.peak))
    if args.json:
        print(json.dumps(out))
    else:
        u = out["time_unit"]
        print(f"matched filter theory ({out['convention']} convention), response {args.response}:")
        print(f"  sigma_hy = {d.sigma_hy:.6g}, K = {d.K:.6g} (tau0 = {d.tau0:g} {u}, {d.energy_fraction:.4%} of the energy)")
        print(f"  FMU peak {result.peak.value:.6g} at {result.peak.time:.6g} {u}; R = sigma_wg = {d.R:.6g}")
        print("  strain energies at the peak [J/m]: " + ", ".join(f"{k} {v:.4g}" for k, v in out["energy"].items()))
    return 0


def _cmd_one_minus_cosine(args: argparse.Namespace) -> int:
    plain = args.H is not None or args.peak_velocity is not None
    if plain and (args.H is None or args.peak_velocity is None):
        raise UsageError("--H and --peak-velocity go together (a plain 1-cos gust of that peak velocity and gradient distance)")
    if plain and args.n is not None:
        raise UsageError("--n does not go with --H (the gradient distance of the plain gust is H = 2 b n)")
    if args.n is not None:
        check_limit("gradient_chords", args.n, "--n")
    if args.peak_velocity is not None:
        check_limit("gust_velocity", args.peak_velocity, "--peak-velocity")
    study, session = _study(args)
    try:
        # the keys are the same in every mode; null where one does not apply
        out = {"convention": study.config.convention.name, "n_tuned": None, "R": None, "H": args.H,
               "peak_velocity": args.peak_velocity}
        if plain:
            result = study.plain_one_minus_cosine(args.peak_velocity, args.H)
        else:
            R = study.matched_filter(args.tau0).R
            result = study.one_minus_cosine(args.n, R * R) if args.n is not None else study.tune_n(R * R)
            out.update({"n_tuned": result.n if args.n is None else None, "R": R})
        out["x_prime_energy"] = study.pre_image_energy(result.n, result.amplitude)
        out["peak_per_unit_x_prime"] = result.peak.value / np.sqrt(out["x_prime_energy"])
        out["peak_gust_velocity"] = 2 * result.amplitude
    finally:
        session.close()
    out["n"] = result.n
    out.update(_peak_json(study, result.peak))
    if args.json:
        print(json.dumps(out))
    else:
        what = "plain" if plain else ("tuned" if args.n is None else "given")
        print(f"{what} one-minus-cosine gust ({out['convention']} convention), n = {result.n:.6g} chords, "
              f"peak gust velocity {2 * result.amplitude:.6g} m/s:")
        print(f"  FMU peak {args.response} {result.peak.value:.6g} at {result.peak.time:.6g} {out['time_unit']}")
        if "x_prime_energy" in out:
            print(f"  pre-image energy ||x'||^2 = {out['x_prime_energy']:.6g}; peak per unit ||x'|| = {out['peak_per_unit_x_prime']:.6g}")
        print("  strain energies at the peak [J/m]: " + ", ".join(f"{k} {v:.4g}" for k, v in out["energy"].items()))
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from gustfmu_contract.section import fmu_start_values

    from .fmu_run import FmuSession, variable_units
    from .gust_csv import read_gust_csv, write_response_csv
    from .output_files import file_in_existing_folder, output_target

    params, _ = apply_settings(parse_settings(args.set, case=args.case))
    output_target(args.out)  # a path that cannot be written is refused before the run
    if args.plot:
        file_in_existing_folder(args.plot, "--plot")
    time, inputs = read_gust_csv(args.gust)
    start = fmu_start_values(params, _options(args))
    fmu = _fmu_path(args, params, _options(args))
    units = variable_units(fmu)
    names = list(units) if args.outputs is None else [n.strip() for n in args.outputs.split(",") if n.strip()]
    unknown = [n for n in names if n not in units]
    if unknown or not names:
        what = f"{', '.join(unknown)} {'is not an output' if len(unknown) == 1 else 'are not outputs'} of {fmu.name}"
        raise UsageError(f"--outputs {args.outputs!r}: {what if unknown else 'names no output'}; "
                         f"the outputs are {','.join(units)}")
    with FmuSession(fmu, outputs=tuple(dict.fromkeys(names))) as session:
        result = session.simulate({name: u[:-1] for name, u in inputs.items()}, np.diff(time), start)
    path = write_response_csv(args.out, time, result.outputs)
    print(f"wrote {path}: {time.size} rows, t = {time[0]:g} .. {time[-1]:g} s, columns time,{','.join(result.outputs)}")
    if args.plot:
        from .figures import plot_time_histories, save

        units.update(variable_units(fmu, "input"))
        run = {"time": time, **inputs, **result.outputs}
        figure = save(plot_time_histories({"run": run}, [*inputs, *result.outputs], units,
                                          f"{fmu.name}: the response to {Path(args.gust).name}"), args.plot)
        print(f"wrote {figure}: {', '.join([*inputs, *result.outputs])} against time")
    return 0


def _cmd_paper(args: argparse.Namespace) -> int:
    from .paper import conventions_from_option, run_paper

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs {args.jobs!r} must be >= 1")
    if args.jobs is not None and args.scheduler:
        raise UsageError("--jobs goes with the local cluster; the cluster of --scheduler has its own workers")
    params, gust = apply_settings(parse_settings(args.set, case=args.case))
    results = run_paper(args.out, conventions_from_option(args.convention), args.jobs, args.fmu, params, gust,
                        scheduler=args.scheduler)
    failed = [c for c in results["checks"] if not c["passed"]]
    for c in failed:
        print(f"gustfmu: self-check failed: {c['name']}: {c['detail']}", file=sys.stderr)
    print(f"{len(results['checks']) - len(failed)} of {len(results['checks'])} self-checks passed; report: {Path(args.out) / 'report.md'}")
    return 1 if failed else 0


def _cmd_export_native(args: argparse.Namespace) -> int:
    from .configuration import FREEPLAY_NAME
    from .native_export import export_native

    settings = parse_settings(args.set, case=args.case, freeplay=True)
    delta = settings.pop(FREEPLAY_NAME, 0.0)
    params, _ = apply_settings(settings)
    _warn_if_unstable(params, _options(args))
    platforms = ("linux",) if args.no_windows else ("linux", "windows")
    interface = args.interface or ("cs" if delta else "both")
    if delta and interface != "cs":
        raise UsageError(f"--interface {interface} is not available with --set {FREEPLAY_NAME}={delta:g}: the native "
                         "freeplay FMU is co-simulation only (no event indicators for its switches); use --interface cs")
    try:
        path = export_native(params, _options(args), args.out, fmi_version=args.fmi_version, platforms=platforms,
                             interface=interface, beta_freeplay=delta)
    except RuntimeError as exc:  # a missing compiler: one line
        raise UsageError(str(exc).splitlines()[0] + ("" if args.no_windows else "; or export with --no-windows")) from None
    kinds = {"cs": "co-simulation", "me": "model exchange", "both": "model exchange and co-simulation"}
    print(f"exported {path} ({path.stat().st_size / 1024:.0f} KiB): FMI {args.fmi_version}.0 {kinds[interface]}, "
          "C sources and "
          f"{' and '.join(platforms)} binaries, configuration frozen")
    return 0


def _result_folder(out: str | None, command: str, expected: Sequence[str] = ()) -> ContextManager[Path | None]:
    """``--out``'s result folder (:func:`gustfmu.output_files.result_folder`), claimed before the work; None without it."""
    if not out:
        return nullcontext(None)
    from .output_files import result_folder

    return result_folder(out, command, expected)


def _cmd_loads(args: argparse.Namespace) -> int:
    from .fmu_run import FmuSession
    from .configuration import ALL_PARAMETER_NAMES
    from .loads import LOAD_OUTPUTS, black_box_point, is_section_fmu, run_loads
    from gustfmu_physics.regulations import H_RANGE

    check_limit("H_points", args.H_points, "--H-points")
    if args.max_runs < 1:
        raise UsageError(f"--max-runs {args.max_runs!r} must be >= 1")
    low, high = (args.H_min, args.H_max)
    if not (H_RANGE[0] <= low < high <= H_RANGE[1]):
        raise UsageError(f"the H grid [{low:g}, {high:g}] m must lie within CS-25.341(a)(3)'s "
                         f"[{H_RANGE[0]:g}, {H_RANGE[1]:g}] m, with --H-min < --H-max")
    outputs = LOAD_OUTPUTS if args.outputs is None else tuple(o.strip() for o in args.outputs.split(",") if o.strip())
    if not outputs:
        raise UsageError("--outputs needs at least one output name")
    def say(message: str) -> None:
        print(f"gustfmu loads: {message}", file=sys.stderr, flush=True)

    with _result_folder(args.out, "loads", ("loads.json", "loads.md")) as folder:
        # the project's FMUs (a missing one is built) get the section's flight point; any other FMU is a black box
        section = args.fmu in (None, "native") or not Path(args.fmu).is_file() or is_section_fmu(args.fmu)
        if section:  # the project's FMU: the section's flight point and start values, and its other parameters
            settings = parse_settings(args.set, known_names=False)
            start_values = {k: v for k, v in settings.items() if k not in ALL_PARAMETER_NAMES}  # beta_freeplay
            args.set = [item for item in args.set if item.split("=", 1)[0].strip() not in start_values]
            if args.U is not None:
                args.set = [*args.set, f"U={args.U!r}"]
            point = _flight_point(args)
            fmu = _fmu_path(args, point.params, point.options)
        else:  # any other FMU: a black box, its parameters as given
            fmu, start_values = Path(args.fmu), parse_settings(args.set, known_names=False)
            point = black_box_point(fmu, start_values, args.U, args.altitude, args.Fg, args.Zmo, args.R1, args.R2,
                                    args.at_VD)
        with FmuSession(fmu, outputs=outputs) as session:
            result = run_loads(point, session, np.linspace(low, high, args.H_points), args.step, say, args.input,
                               outputs, start_values, section, args.direct, args.max_runs)
        if folder is not None:
            from .loads_report import write_loads

            written = write_loads(result, folder)
    if folder is not None:
        say(f"wrote {', '.join(p.name for p in written)} in {args.out}")
    out = result.to_json()
    if out["linear_validity"]["warning"]:
        print(f"gustfmu: warning: {out['linear_validity']['warning']}", file=sys.stderr)
    if args.json:
        print(json.dumps(out))
    else:
        print(f"design gust loads at {point.altitude:g} m (rho {point.params.rho:.5g}, U {point.params.U:g} m/s TAS, "
              f"F_g {point.F_g:.4g}); U_sigma {point.U_sigma:.4g} m/s:")
        print(f"  {'output':8s} {'discrete max':>14s} {'H [m]':>8s} {'U_sigma A_bar':>14s}")
        for y in outputs:
            o = out["discrete"]["outputs"][y]
            design = "-" if result.continuous is None else f"{result.continuous.design[y]:.6g}"
            print(f"  {y:8s} {o['max']:14.6g} {o['H_max']:8.2f} {design:>14s}")
    return 0


def _weights(items: list[str]) -> dict[str, float]:
    """--weight NAME=W, repeatable: the design weights over the defaults."""
    from gustfmu_physics.gla import GLA_DEFAULTS

    weights = dict(GLA_DEFAULTS["weights"])  # type: ignore[arg-type]
    for item in items:
        name, sep, text = item.partition("=")
        if not sep:
            raise UsageError(f"--weight {item!r} must be NAME=W")
        weights[name.strip()] = check_limit("lqr_weight", parse_number(f"--weight {name.strip()}", text),
                                            f"--weight {name.strip()}")
    return weights


def _cmd_design_gla(args: argparse.Namespace) -> int:
    from gustfmu_physics.gla import design_lqg, loop_summary
    from gustfmu_physics.model import build_model

    from .controller_file import write_controller

    check_limit("sensor_noise", args.sensor_noise, "--sensor-noise")
    point = _flight_point(args)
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


def _cmd_export_controller(args: argparse.Namespace) -> int:
    from .controller_file import read_controller
    from .native_export import export_controller

    controller = read_controller(args.controller)
    platforms = ("linux",) if args.no_windows else ("linux", "windows")
    try:
        path = export_controller(controller, args.out, fmi_version=args.fmi_version, platforms=platforms,
                                 summary=f"from {Path(args.controller).name}")
    except RuntimeError as exc:  # the compiler is missing or fails
        raise UsageError(str(exc).splitlines()[0] + ("" if args.no_windows else "; or export with --no-windows")) from None
    print(f"exported {path} (FMI {args.fmi_version}.0, {controller.n_states} states, "
          f"inputs {', '.join(controller.input_names)})")
    return 0


def _cmd_gla(args: argparse.Namespace) -> int:
    from .controller_file import read_controller
    from .gla import LOADS, run_gla
    from .gla_report import cell

    check_limit("H_points", args.H_points, "--H-points")
    controller = read_controller(args.controller)
    point = _flight_point(args)

    def say(message: str) -> None:
        print(f"gustfmu gla: {message}", file=sys.stderr, flush=True)

    with _result_folder(args.out, "gla", ("gla.json", "gla.md")) as folder:
        result = run_gla(point, controller, _fmu_path(args, point.params, point.options), folder, args.dt,
                         args.energy_fraction, args.H_points, not args.no_libcosim,
                         f"from {Path(args.controller).name}", say, args.beta_limit, args.beta_rate_limit)
        if folder is not None:
            from .gla_report import write_gla

            written = write_gla(result, folder)
    if folder is not None:
        say(f"wrote {', '.join(p.name for p in written)} in {args.out}")
    for warning in result.warnings:
        print(f"gustfmu: warning: {warning}", file=sys.stderr)
    doc = result.to_json()
    if args.json:
        print(json.dumps(doc))
        return 0
    o, c = result.open, result.closed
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
    dev = result.cosim
    print("  co-simulation, largest relative deviations: " + ", ".join(
        f"{k} {v:.2g}" for k, v in dev.items() if v is not None))
    return 0


def _cmd_lco(args: argparse.Namespace) -> int:
    from .configuration import FREEPLAY_NAME
    from .lco import lco_sweep

    settings = parse_settings(args.set, case=args.case, freeplay=True)
    delta = settings.pop(FREEPLAY_NAME, None)
    if delta is None:
        raise UsageError(f"lco needs the freeplay half-width: --set {FREEPLAY_NAME}=RAD, or --case with freeplay")
    params, _ = apply_settings(settings)
    _, speeds = parse_sweep(f"U={args.U}")
    initial = parse_settings(args.initial, known_names=False)

    def say(message: str) -> None:
        print(f"gustfmu lco: {message}", file=sys.stderr, flush=True)

    marching = {"dt": args.dt, "window": args.window, "time_limit": args.time_limit}
    with _result_folder(args.out, "lco", ("lco.json", "bifurcation.png")) as folder:
        result = lco_sweep(_fmu_path(args, params, ModelOptions()), params, delta, speeds.tolist(), args.direction,
                           initial or None, args.case, marching, say)
        if folder is not None:
            from .lco_report import write_lco

            written = write_lco(result, folder)
    if folder is not None:
        say(f"wrote {', '.join(p.name for p in written)} in {args.out}")
    doc = result.to_json()
    if args.json:
        print(json.dumps(doc))
        return 0
    flutter = f"{result.flutter_speed:.4g} m/s" if result.flutter_speed is not None else "none below 400 m/s"
    print(f"freeplay half-width delta {delta:.6g} rad ({np.degrees(delta):.4g} deg), linear flutter speed {flutter}; "
          f"{result.runs} airspeeds, {result.steps} FMU steps in {result.seconds:.1f} s")
    print(f"  {'U':>6s} {'sweep':5s} {'kind':15s} {'beta/delta':>10s} {'f [Hz]':>8s} {'mean beta/delta':>15s}")
    for p in result.points:
        f = f"{p.frequency:8.4g}" if p.frequency is not None else f"{'-':>8s}"
        print(f"  {p.U:6.4g} {p.direction:5s} {p.kind:15s} {p.amplitude['beta'] / delta:10.4g} {f} "
              f"{p.mean['beta'] / delta:15.3g}")
    for way, U in doc["onset"].items():
        print(f"  onset ({way}): {'none' if U is None else f'{U:g} m/s'}")
    stable = [p for p in result.describing_function if p.stable]
    if stable:
        print(f"  describing function: stable limit cycles from U = {min(p.U for p in stable):.4g} m/s, "
              f"beta/delta {min(p.beta_over_delta for p in stable):.4g} to {max(p.beta_over_delta for p in stable):.4g}")
    return 0


def _cmd_worst_case(args: argparse.Namespace) -> int:
    from .worst_case import worst_case, write_worst_case

    settings = parse_settings(args.set, known_names=False, case=args.case)
    outputs = [o.strip() for o in args.output.split(",") if o.strip()]
    if not outputs:
        raise UsageError("--output needs at least one output name")
    fmu = Path(args.fmu)  # checked by the analysis (gustfmu.fmu_file), before any FMU run
    search_options: dict[str, Any] = {}
    if args.search == "ssb":
        search_options = {"records": args.records, "record_length": args.record_length, "intensity": args.intensity,
                          "seed": args.seed}
    elif args.search == "mfb" and args.levels:
        search_options = {"levels": [parse_number("--levels", v) for v in args.levels.split(",")]}

    def say(message: str) -> None:
        print(f"gustfmu worst-case: {message}", file=sys.stderr, flush=True)

    with _result_folder(args.out, "worst-case", ("worst_case.json",)) as folder:
        result = worst_case(fmu, args.input, outputs, settings, args.U, args.dt, args.duration, args.amplitude,
                            args.energy_fraction, args.search, search_options, say)
        if folder is not None:
            paths = write_worst_case(result, args.input, folder)
    if folder is not None:
        say(f"wrote {', '.join(p.name for p in paths)} in {args.out}")
    doc = result.to_json()
    if args.json:
        print(json.dumps(doc))
        return 0
    print(f"{fmu.name}: {'linear' if result.linear else 'NOT linear'}, dt {result.dt:g} s, impulse response "
          f"{result.impulse_response_length} steps ({result.duration:g} s), U {result.U:g} m/s; "
          f"{result.runs} FMU runs, {result.steps} steps")
    for y, o in result.outputs.items():
        print(f"  {y:10s} sigma {o.sigma:12.6g}  K {o.K:12.6g}  FMU peak {o.peak:12.6g} at {o.t_peak:.4g} s")
    if result.search is not None:
        print(f"  search {result.search.method}: " + json.dumps(result.search.table["outputs"]))
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import read_cases, run_sweep

    read_cases(args.cases)  # a bad matrix is refused before the FMU is built
    check_limit("H_points", args.H_points, "--H-points")
    native = args.fmu == "native"
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "gustfmu" / "native-fmus"
    fmu = "native" if native else _fmu_path(args, SectionParameters(), ModelOptions())
    summary = run_sweep(args.cases, args.out, fmu, args.scheduler, args.workers, args.H_points, args.step,
                        cache if native else None, args.retry_failed)
    print(f"{summary.cases} cases: {summary.skipped} done before, {summary.ran} run now, {summary.failed} of them "
          f"failed; wrote {', '.join(p.name for p in summary.files)} in {args.out}")
    if summary.beyond_linear:
        shown = ", ".join(summary.beyond_linear[:10]) + (", ..." if len(summary.beyond_linear) > 10 else "")
        print(f"gustfmu: warning: {len(summary.beyond_linear)} cases reach beyond the linear aerodynamics' "
              f"{np.degrees(LINEAR_ANGLE_LIMIT):g} deg (columns gust_angle_max, alpha_max): {shown}", file=sys.stderr)
    return 0


def _cmd_cross_check(args: argparse.Namespace) -> int:
    from .cross_check import write_cross_check_tree

    with _result_folder(args.out, "cross-check") as folder:
        entries = write_cross_check_tree(folder)
    for entry in entries:
        print(f"{Path(args.out) / entry.folder.relative_to(folder)}")
    print(f"wrote {len(entries)} cross-check entries under {Path(args.out) / 'fmus'}")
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

    p = sub.add_parser("frequency-response", help="|H| of eq (41) and |G H| of eq (42) (Fig 4), or the response to beta_c")
    _add_common(p)
    p.add_argument("--input", choices=("w_G", "beta_c"), default="w_G",
                   help="the input: the gust w_G (default) or the control-surface command beta_c")
    p.add_argument("--plot", metavar="FILE.png", help="draw Fig 4")
    _add_convention(p)
    p.add_argument("--omega-min", type=_positive, default=1.0, help="[rad/s] (default %(default)s)")
    p.add_argument("--omega-max", type=_positive, default=300.0, help="[rad/s] (default %(default)s)")
    p.add_argument("--points", type=int, default=600, help="number of frequencies (default %(default)s)")
    p.set_defaults(func=_cmd_frequency_response)

    p = sub.add_parser("paper", help="the main job: the paper's results (Figs 3a-8), report.md, results.json")
    p.add_argument("--out", default="paper-results", help="output folder (default %(default)s)")
    p.add_argument("--convention", choices=("both", *CONVENTION_NAMES), default="both", help="default: both")
    p.add_argument("--jobs", type=int, default=None, help="worker processes of the local Dask cluster (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run on this Dask scheduler's cluster (tcp://HOST:PORT)")
    p.add_argument("--fmu", default=None, help="FMU to use (default OUT/GustSection.fmu, built if missing or stale); "
                   "'native': native FMUs exported per configuration into OUT/native/")
    _add_set(p)
    p.set_defaults(func=_cmd_paper)

    for name, func, text in (
        ("mft", _cmd_mft, "matched filter theory: worst-case gust and the FMU's response to it"),
        ("one-minus-cosine", _cmd_one_minus_cosine, "tuned (or given) one-minus-cosine gust through the FMU"),
    ):
        p = sub.add_parser(name, help=text)
        p.add_argument("--json", action="store_true", help="print one JSON object")
        _add_set(p)
        _add_convention(p)
        p.add_argument("--response", choices=("h", "alpha", "beta"), default="h", help="response to maximise (default h)")
        p.add_argument("--tau0", type=float, default=None, help="shift of eq (4) in working time (default: 80 tau under paper; 99.9%% of the energy under consistent)")
        p.add_argument("--step", type=_positive, default=None, help="communication step in working time (default 0.025 tau / 2 ms)")
        _add_options(p, sign=False)  # the convention sets eq (30)'s sign
        p.add_argument("--fmu", default=None, help=_FMU_HELP)
        p.set_defaults(func=func)
        if name == "one-minus-cosine":
            p.add_argument("--n", type=float, default=None, help="gradient distance in chords (default: tuned)")
            p.add_argument("--H", type=_positive, default=None, help="plain gust: gradient distance [m] (with --peak-velocity)")
            p.add_argument("--peak-velocity", type=float, default=None, help="plain gust: peak velocity [m/s]")

    p = sub.add_parser("simulate", help="run a gust history (CSV: time, w_G[, beta_c]) through the FMU")
    p.add_argument("--gust", required=True, help="input CSV with columns time [s], w_G [m/s], optionally beta_c [rad]")
    p.add_argument("--out", required=True, help="output CSV: time and the outputs")
    p.add_argument("--outputs", metavar="NAME,...", default=None, help="outputs to write (default: every output of the FMU)")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="draw the inputs and the outputs against time")
    _add_set(p)
    _add_options(p)
    p.add_argument("--fmu", default=None, help=_FMU_HELP)
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("export-native", help="export a native (C) FMU of one frozen configuration, no Python needed on the host")
    _add_set(p, "parameter to freeze in (repeatable); beta_freeplay=RAD freezes in the freeplay half-width")
    _add_options(p)
    p.add_argument("-o", "--out", default=None, help="output FMU (default dist/GustSectionNative.fmu, with "
                   "--fmi-version 3 dist/GustSectionNative-fmi3.fmu)")
    p.add_argument("--fmi-version", type=int, choices=(2, 3), default=2, help="FMI 2.0 (default) or 3.0")
    p.add_argument("--no-windows", action="store_true", help="leave out the Windows DLL (no MinGW-w64 cross compiler)")
    p.add_argument("--interface", choices=("cs", "me", "both"), default=None,
                   help="co-simulation, model exchange, or both in one FMU (default both; with freeplay cs, the only one)")
    p.set_defaults(func=_cmd_export_native)

    p = sub.add_parser("loads", help="design gust loads (CS-25.341): discrete gusts, continuous turbulence, MFT correlated loads")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _add_set(p)
    _add_options(p)
    _add_flight_point(p)
    p.add_argument("--H-points", type=int, default=20, help="gust gradient distances on the grid (default %(default)s)")
    p.add_argument("--H-min", type=float, default=30 * 0.3048, help="smallest H [m] (default 9.144, 30 ft)")
    p.add_argument("--H-max", type=float, default=350 * 0.3048, help="largest H [m] (default 106.68, 350 ft)")
    p.add_argument("--step", type=_positive, default=1e-3, help="communication step [s] (default %(default)s)")
    p.add_argument("--out", default=None, help="folder for loads.json, loads.md and the figures")
    p.add_argument("--fmu", default=None, help=_FMU_HELP + "; any FMU with a gust input (--input, --outputs, --U)")
    p.add_argument("--input", default="w_G", help="the FMU's gust input [m/s] (default %(default)s)")
    p.add_argument("--outputs", default=None, help="outputs, comma-separated (default the section's loads)")
    p.add_argument("--U", type=_positive, default=None, help="true airspeed [m/s] (default the FMU's U)")
    p.add_argument("--direct", action="store_true", help="every discrete gust through the FMU, no superposition "
                   "(a nonlinear FMU); continuous loads and MFT skipped")
    p.add_argument("--max-runs", type=int, default=200, help="--direct: the budget of FMU runs (default %(default)s)")
    p.set_defaults(func=_cmd_loads)

    p = sub.add_parser("design-gla", help="design an LQG gust-load alleviation controller (JSON) for the section")
    _add_set(p)
    _add_options(p)
    _add_flight_point(p)
    p.add_argument("--sensors", default="h_ddot,alpha_dot", help="section outputs the controller reads (default %(default)s)")
    p.add_argument("--weight", metavar="NAME=W", action="append", default=[],
                   help="LQR weight of an output (normalised by its open-loop A_bar), or beta_c=R [1/rad^2] "
                        "(defaults lift=1, M_alpha=1, beta_c=100; repeatable)")
    p.add_argument("--sensor-noise", type=_positive, default=0.05, help="sensor noise as a fraction of each "
                   "sensor's open-loop A_bar (default %(default)s)")
    p.add_argument("-o", "--out", required=True, help="controller file (JSON)")
    p.set_defaults(func=_cmd_design_gla)

    p = sub.add_parser("export-controller", help="export a controller file as a native (C) FMU")
    p.add_argument("controller", help="controller file (JSON)")
    p.add_argument("-o", "--out", required=True, help="output FMU")
    p.add_argument("--fmi-version", type=int, choices=(2, 3), default=2, help="FMI 2.0 (default) or 3.0")
    p.add_argument("--no-windows", action="store_true", help="leave out the Windows DLL (no MinGW-w64 cross compiler)")
    p.set_defaults(func=_cmd_export_controller)

    p = sub.add_parser("gla", help="gust-load alleviation: open against closed loop, through co-simulation")
    p.add_argument("--controller", required=True, help="controller file (JSON; gustfmu design-gla writes one)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _add_set(p)
    _add_options(p)
    _add_flight_point(p)
    p.add_argument("--dt", type=_positive, default=5e-3, help="communication step [s] (default %(default)s)")
    p.add_argument("--energy-fraction", type=_positive, default=0.999, help="energy each MFT excitation captures "
                   "(default %(default)s)")
    p.add_argument("--H-points", type=int, default=20, help="gust gradient distances on the grid (default %(default)s)")
    p.add_argument("--no-libcosim", action="store_true", help="skip the libcosim run of the SSP file")
    p.add_argument("--beta-limit", type=_positive, default=ACTUATOR_LIMITS["beta_limit"],
                   help="the flap actuator's deflection limit [rad] (default %(default).4g, 10 deg)")
    p.add_argument("--beta-rate-limit", type=_positive, default=ACTUATOR_LIMITS["beta_rate_limit"],
                   help="the flap actuator's rate limit [rad/s] (default %(default).4g, 60 deg/s)")
    p.add_argument("--out", default=None, help="folder for gla.json, gla.md, the figures, the controller FMU and gla.ssp")
    p.add_argument("--fmu", default=None, help=_FMU_HELP)
    p.set_defaults(func=_cmd_gla)

    p = sub.add_parser("lco", help="limit cycles of the flap with freeplay: bifurcation diagram through the FMU, "
                                    "beside the describing function")
    _add_set(p, "override a parameter (repeatable); beta_freeplay=RAD is the freeplay half-width")
    p.add_argument("--U", required=True, metavar="START:STOP:STEP", help="airspeeds [m/s] (STOP included)")
    p.add_argument("--direction", choices=("up", "down", "both"), default="both",
                   help="sweep up, down, or up then down (default %(default)s)")
    p.add_argument("--initial", metavar="NAME=VALUE", action="append", default=[],
                   help="initial state at the first airspeed (h, alpha, beta, h_dot, alpha_dot, beta_dot; SI; "
                        "repeatable; default beta = 2 beta_freeplay)")
    p.add_argument("--dt", type=_positive, default=LCO_DEFAULTS["dt"], help="communication step [s] (default %(default)s)")
    p.add_argument("--window", type=_positive, default=LCO_DEFAULTS["window"],
                   help="settling window [s] (default %(default)s)")
    p.add_argument("--time-limit", type=_positive, default=LCO_DEFAULTS["time_limit"],
                   help="simulated time at most per airspeed [s] (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", default=None, help="folder for lco.json, bifurcation.png, time histories and phase planes")
    p.add_argument("--fmu", default=None, help="the freeplay (pythonfmu) section FMU (default $GUSTFMU_FMU or "
                   "~/.cache/gustfmu/GustSection.fmu, built if missing or stale)")
    p.set_defaults(func=_cmd_lco)

    p = sub.add_parser("worst-case", help="worst-case gust of any FMU with a gust input: black-box MFT, or a search")
    p.add_argument("--fmu", required=True, help="any FMI 2.0 or 3.0 co-simulation FMU")
    p.add_argument("--input", required=True, help="its Real gust input [m/s]")
    p.add_argument("--output", required=True, help="output(s) to maximise, comma-separated")
    _add_set(p, "set a parameter of the FMU (repeatable)")
    p.add_argument("--U", type=_positive, default=None, help="airspeed of the von Karman prefilter [m/s] "
                   "(default the FMU's U)")
    p.add_argument("--dt", type=_positive, default=None, help="communication step [s] (default: from the response)")
    p.add_argument("--duration", type=_positive, default=None, help="impulse response length [s] (default: measured)")
    p.add_argument("--amplitude", type=_positive, default=1.0, help="identification pulse and test gust [input unit] "
                   "(default %(default)s)")
    p.add_argument("--energy-fraction", type=_positive, default=0.999, help="of each matched excitation (default %(default)s)")
    p.add_argument("--search", choices=("mfb", "ssb"), default=None, help="for a nonlinear FMU: matched-filter-based "
                   "search (mfb) or stochastic simulation (ssb)")
    p.add_argument("--levels", default=None, help="mfb: intensities [m/s], comma-separated (default 0.1..10, 9 levels)")
    p.add_argument("--records", type=int, default=10, help="ssb: number of records (default %(default)s)")
    p.add_argument("--record-length", type=_positive, default=60.0, help="ssb: record length [s] (default %(default)s)")
    p.add_argument("--intensity", type=_positive, default=1.0, help="ssb: RMS gust velocity [m/s] (default %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="ssb: random seed (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", default=None, help="folder for worst_case.json and the gust histories (CSV)")
    p.set_defaults(func=_cmd_worst_case)

    p = sub.add_parser("sweep", help="design loads of every case of a CSV matrix on Dask, with resume and the envelope")
    p.add_argument("cases", metavar="CASES.csv", help="one case per row: --set names, altitude, Fg or Zmo R1 R2, case_id")
    p.add_argument("--out", required=True, help="folder for results.csv, results.parquet, envelope.md and the figures")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a running Dask scheduler (tcp://HOST:PORT); default: a local cluster")
    p.add_argument("--workers", type=int, default=None, help="worker processes of the local cluster (default: all cores)")
    p.add_argument("--H-points", type=int, default=20, help="gust gradient distances on the grid (default %(default)s)")
    p.add_argument("--step", type=_positive, default=1e-3, help="communication step [s] (default %(default)s)")
    p.add_argument("--fmu", default=None, help=_FMU_HELP.replace("of the configuration", "of each case's configuration"))
    p.add_argument("--retry-failed", action=argparse.BooleanOptionalAction, default=True,
                   help="run again the cases that failed in an earlier run into --out (default: yes)")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("cross-check", help="write the FMI cross-check tree of every FMU the project makes")
    p.add_argument("-o", "--out", required=True, help="output folder (gets fmus/<FMI version>/cs/<platform>/...)")
    p.set_defaults(func=_cmd_cross_check)

    p = sub.add_parser("build-fmu", help="build the GustSection FMU (same as python build_fmu.py)")
    p.add_argument("-o", "--out", default="dist/GustSection.fmu", help="output FMU (default %(default)s)")
    p.set_defaults(func=_cmd_build_fmu)
    return parser


def _warn_if_unstable(params: SectionParameters, options: ModelOptions | None = None) -> None:
    """The one stability rule's warning on stderr: results at an unstable airspeed grow without bound."""
    from gustfmu_physics.flutter import stability_warning

    warning = stability_warning(params, options)
    if warning:
        print(f"gustfmu: warning: {warning}", file=sys.stderr)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001 (warnings' API)
    print(f"gustfmu: warning: {message}", file=sys.stderr)


class Terminated(BaseException):
    """SIGTERM: raised in the main thread, so that the work stops as after Ctrl-C (workers, staging).

    A BaseException, as KeyboardInterrupt is: library code's ``except Exception`` (matplotlib's,
    while the parent draws figures beside its workers) must not swallow it."""


def _terminate(signum: int, frame: Any) -> NoReturn:
    raise Terminated


def _stopped(message: str, status: int) -> int:
    """Say ``message`` and return ``status``, the garbage collector told first that the process ends.

    The work is undone by then (FMU instances freed, temp folders removed, workers killed);
    :func:`gc.freeze` spares Python's final collections a walk over every object numpy,
    scipy and the FMU left: a bare interpreter with those imports took 0.61 s to exit on a
    loaded 2-core machine, 0.13 s frozen.
    """
    print(message, file=sys.stderr)
    gc.freeze()
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    SIGINT and SIGTERM end it with 130 and 143 and one line, also when they come as it
    finishes (after its output, while it puts its handlers back: a traceback before).
    """
    try:
        return _run(argv)
    except KeyboardInterrupt:
        return _stopped("gustfmu: interrupted", 130)
    except Terminated:
        return _stopped("gustfmu: terminated", 143)


def _run(argv: Sequence[str] | None) -> int:
    """:func:`main` but for its handling of interrupts."""
    shown, warnings.showwarning = warnings.showwarning, _show_warning  # the FMU's warnings, one line each
    previous = signal.signal(signal.SIGTERM, _terminate) if threading.current_thread() is threading.main_thread() else None
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except (UsageError, ValueError) as exc:
        print(f"gustfmu: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader closed the pipe (`gustfmu ... | head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes stdout at exit
        return 141
    except (FmuSimulationError, FMICallException) as exc:  # fmpy's: an FMI call the FMU answered with an error
        print(f"gustfmu: the FMU failed: {exc}", file=sys.stderr)
        return 1
    except SelfCheckError as exc:  # an identity the result rests on failed through the FMU
        print(f"gustfmu: {exc}", file=sys.stderr)
        return 1
    finally:
        warnings.showwarning = shown
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
