"""``gustfmu mft``, ``one-minus-cosine`` and ``simulate``: gusts through the section FMU."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from gustfmu_physics.parameters import check_limit

from ..configuration import apply_settings, parse_settings
from ..study import StudyConfig, run_mft, run_one_minus_cosine
from .common import UsageError, model_options, section_fmu

__all__ = ["mft", "one_minus_cosine", "simulate"]


def _config(args: argparse.Namespace) -> tuple[StudyConfig, Path]:
    """The study's configuration, and the section FMU of it (``--fmu``)."""
    params, gust = apply_settings(parse_settings(args.set, case=args.case))
    config = StudyConfig(params, gust, args.convention, args.response, not args.no_hinge_gust_moment, args.step)
    return config, section_fmu(args, params, config.convention.model_options(hinge_gust_moment=config.hinge_gust_moment))


def _energies(energy: dict[str, float]) -> str:
    return "  strain energies at the peak [J/m]: " + ", ".join(f"{k} {v:.4g}" for k, v in energy.items())


def mft(args: argparse.Namespace) -> int:
    """``gustfmu mft``."""
    if args.tau0 is not None and not (np.isfinite(args.tau0) and args.tau0 > 0):
        raise UsageError(f"--tau0 {args.tau0!r} must be a finite number > 0")
    report = run_mft(*_config(args), args.tau0)
    out = report.to_json()
    if args.json:
        print(json.dumps(out))
        return 0
    d, peak, u = report.result.design, report.result.peak, out["time_unit"]
    print(f"matched filter theory ({out['convention']} convention), response {args.response}:")
    print(f"  A_bar = {out['A_bar']:.6g} per m/s (sigma_hy = {d.sigma_hy:.6g} at sigma_g), K = {d.K:.6g} "
          f"(shift {d.tau0:g} {u}, {d.energy_fraction:.4%} of the energy)")
    print(f"  FMU peak {peak.value:.6g} at {peak.time:.6g} {u}; R = sigma_wg = {d.R:.6g}")
    print(_energies(out["energy"]))
    return 0


def one_minus_cosine(args: argparse.Namespace) -> int:
    """``gustfmu one-minus-cosine``."""
    plain = args.H is not None or args.peak_velocity is not None
    if plain and (args.H is None or args.peak_velocity is None):
        raise UsageError("--H and --peak-velocity go together (a plain 1-cos gust of that peak velocity and gradient distance)")
    if plain and args.n is not None:
        raise UsageError("--n does not go with --H (the gradient distance of the plain gust is H = 2 b n)")
    if args.n is not None:
        check_limit("gradient_chords", args.n, "--n")
    if args.peak_velocity is not None:
        check_limit("gust_velocity", args.peak_velocity, "--peak-velocity")
    report = run_one_minus_cosine(*_config(args), args.tau0, args.n, args.H, args.peak_velocity)
    out = report.to_json()
    if args.json:
        print(json.dumps(out))
        return 0
    r = report.result
    print(f"{report.kind} one-minus-cosine gust ({out['convention']} convention), n = {r.n:.6g} chords, "
          f"peak gust velocity {2 * r.amplitude:.6g} m/s:")
    print(f"  FMU peak {args.response} {r.peak.value:.6g} at {r.peak.time:.6g} {out['time_unit']}")
    print(f"  pre-image energy ||x'||^2 = {out['x_prime_energy']:.6g}; peak per unit ||x'|| = {out['peak_per_unit_x_prime']:.6g}")
    print(_energies(out["energy"]))
    return 0


def _outputs(option: str | None, units: dict[str, str], fmu: Path) -> list[str]:
    """``--outputs``: names of the FMU's outputs (default all)."""
    names = list(units) if option is None else [n.strip() for n in option.split(",") if n.strip()]
    unknown = [n for n in names if n not in units]
    if unknown or not names:
        what = f"{', '.join(unknown)} {'is not an output' if len(unknown) == 1 else 'are not outputs'} of {fmu.name}"
        raise UsageError(f"--outputs {option!r}: {what if unknown else 'names no output'}; "
                         f"the outputs are {','.join(units)}")
    return names


def simulate(args: argparse.Namespace) -> int:
    """``gustfmu simulate``."""
    from gustfmu_contract.section import fmu_start_values

    from ..fmu_run import FmuSession, variable_units
    from ..gust_csv import read_gust_csv, write_response_csv
    from ..output_files import file_in_existing_folder, output_target

    params, _ = apply_settings(parse_settings(args.set, case=args.case))
    output_target(args.out)  # a path that cannot be written is refused before the run
    if args.plot:
        file_in_existing_folder(args.plot, "--plot")
    time, inputs = read_gust_csv(args.gust)
    start = fmu_start_values(params, model_options(args))
    fmu = section_fmu(args, params, model_options(args))
    units = variable_units(fmu)
    names = _outputs(args.outputs, units, fmu)
    with FmuSession(fmu, outputs=tuple(dict.fromkeys(names))) as session:
        result = session.simulate({name: u[:-1] for name, u in inputs.items()}, np.diff(time), start)
    path = write_response_csv(args.out, time, result.outputs)
    print(f"wrote {path}: {time.size} rows, t = {time[0]:g} .. {time[-1]:g} s, columns time,{','.join(result.outputs)}")
    if args.plot:
        from ..figures import plot_time_histories, save

        units.update(variable_units(fmu, "input"))
        run = {"time": time, **inputs, **result.outputs}
        figure = save(plot_time_histories({"run": run}, [*inputs, *result.outputs], units,
                                          f"{fmu.name}: the response to {Path(args.gust).name}"), args.plot)
        print(f"wrote {figure}: {', '.join([*inputs, *result.outputs])} against time")
    return 0
