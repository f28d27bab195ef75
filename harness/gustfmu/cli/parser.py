"""The argument parser of ``gustfmu``: one function per command group.

Built from constants alone (no scipy, no model, no fmpy): each command names the module of
its group (:func:`gustfmu.cli.common.runs`), which is imported when the command runs.
"""

from __future__ import annotations

import argparse

from gustfmu_physics.dof import DEGREES_OF_FREEDOM, GUST_INPUT, input_names
from gustfmu_physics.parameters import ACTUATOR_LIMITS, CONVENTION_NAMES, FLUTTER_DEFAULTS

from ..configuration import LCO_DEFAULTS, SSB_DEFAULTS
from .common import (FMU_HELP, Parser, add_common, add_convention, add_flight_point, add_options, add_quiet, add_set,
                     positive, runs)

__all__ = ["build_parser"]

#: The subcommands' action, to which each group adds its parsers.
_Sub = argparse._SubParsersAction


def _stability(sub: _Sub) -> None:
    p = sub.add_parser("flutter", help="flutter speed (eq 40), sweeps (Fig 3a), modes against airspeed (Fig 3b)")
    add_common(p)
    p.add_argument("--sweep", metavar="NAME=START:STOP:STEP", help="sweep one parameter, e.g. omega_beta=5:120:5")
    p.add_argument("--plot", metavar="FILE.png", help="draw Fig 3b (or Fig 3a with --sweep)")
    p.add_argument("--U-start", type=positive, default=FLUTTER_DEFAULTS["U_start"], help="search start [m/s] (default %(default)s)")
    p.add_argument("--U-stop", type=positive, default=FLUTTER_DEFAULTS["U_stop"], help="search limit [m/s] (default %(default)s)")
    p.add_argument("--U-step", type=positive, default=FLUTTER_DEFAULTS["U_step"], help="bracketing step [m/s] (default %(default)s)")
    runs(p, "stability", "flutter")

    p = sub.add_parser("frequency-response", help="|H| of eq (41) and |G H| of eq (42) (Fig 4), or the response to beta_c")
    add_common(p)
    inputs = input_names(len(DEGREES_OF_FREEDOM))
    p.add_argument("--input", choices=inputs, default=GUST_INPUT,
                   help=f"the input: the gust {GUST_INPUT} (default) or the control-surface command {', '.join(inputs[1:])}")
    p.add_argument("--plot", metavar="FILE.png", help="draw Fig 4")
    add_convention(p)
    p.add_argument("--omega-min", type=positive, default=1.0, help="[rad/s] (default %(default)s)")
    p.add_argument("--omega-max", type=positive, default=300.0, help="[rad/s] (default %(default)s)")
    p.add_argument("--points", type=int, default=600, help="number of frequencies (default %(default)s)")
    runs(p, "stability", "frequency_response")


def _study(sub: _Sub) -> None:
    for name, command, text in (
        ("mft", "mft", "matched filter theory: worst-case gust and the FMU's response to it"),
        ("one-minus-cosine", "one_minus_cosine", "tuned (or given) one-minus-cosine gust through the FMU"),
    ):
        p = sub.add_parser(name, help=text)
        p.add_argument("--json", action="store_true", help="print one JSON object")
        add_set(p)
        add_convention(p)
        p.add_argument("--response", choices=("h", "alpha", "beta"), default="h", help="response to maximise (default h)")
        p.add_argument("--tau0", type=float, default=None, help="shift of eq (4) in working time (default: 80 tau under paper; 99.9%% of the energy under consistent)")
        p.add_argument("--step", type=positive, default=None, help="communication step in working time (default 0.025 tau / 2 ms)")
        add_options(p, sign=False)  # the convention sets eq (30)'s sign
        p.add_argument("--fmu", default=None, help=FMU_HELP)
        runs(p, "study", command)
        if name == "one-minus-cosine":
            p.add_argument("--n", type=float, default=None, help="gradient distance in chords (default: tuned)")
            p.add_argument("--H", type=positive, default=None, help="plain gust: gradient distance [m] (with --peak-velocity)")
            p.add_argument("--peak-velocity", type=float, default=None, help="plain gust: peak velocity [m/s]")

    optional = "".join(f"[, {name}]" for name in input_names(len(DEGREES_OF_FREEDOM))[1:])
    p = sub.add_parser("simulate", help=f"run a gust history (CSV: time, {GUST_INPUT}{optional}) through the FMU")
    commands = ", ".join(f"{d.command.name} [{d.command.unit}]" for d in DEGREES_OF_FREEDOM if d.command is not None)
    p.add_argument("--gust", required=True, help=f"input CSV with columns time [s], {GUST_INPUT} [m/s], optionally {commands}")
    p.add_argument("--out", required=True, help="output CSV: time and the outputs")
    p.add_argument("--outputs", metavar="NAME,...", default=None, help="outputs to write (default: every output of the FMU)")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="draw the inputs and the outputs against time")
    add_set(p)
    add_options(p)
    p.add_argument("--fmu", default=None, help=FMU_HELP)
    runs(p, "study", "simulate")


def _fmus(sub: _Sub) -> None:
    p = sub.add_parser("export-native", help="export a native (C) FMU of one frozen configuration, no Python needed on the host")
    add_set(p, "parameter to freeze in (repeatable); beta_freeplay=RAD freezes in the freeplay half-width")
    add_options(p)
    p.add_argument("-o", "--out", default=None, help="output FMU (default dist/GustSectionNative.fmu, with "
                   "--fmi-version 3 dist/GustSectionNative-fmi3.fmu)")
    p.add_argument("--fmi-version", type=int, choices=(2, 3), default=2, help="FMI 2.0 (default) or 3.0")
    p.add_argument("--no-windows", action="store_true", help="leave out the Windows DLL (no MinGW-w64 cross compiler)")
    p.add_argument("--interface", choices=("cs", "me", "both"), default=None,
                   help="co-simulation, model exchange, or both in one FMU (default both; with freeplay cs, the only one)")
    runs(p, "fmus", "export_native")

    p = sub.add_parser("export-controller", help="export a controller file as a native (C) FMU")
    p.add_argument("controller", help="controller file (JSON)")
    p.add_argument("-o", "--out", required=True, help="output FMU")
    p.add_argument("--fmi-version", type=int, choices=(2, 3), default=2, help="FMI 2.0 (default) or 3.0")
    p.add_argument("--no-windows", action="store_true", help="leave out the Windows DLL (no MinGW-w64 cross compiler)")
    runs(p, "fmus", "export_controller")

    p = sub.add_parser("build-fmu", help="build the GustSection FMU (same as python build_fmu.py)")
    p.add_argument("-o", "--out", default="dist/GustSection.fmu", help="output FMU (default %(default)s)")
    runs(p, "fmus", "build_fmu")


def _loads(sub: _Sub) -> None:
    p = sub.add_parser("loads", help="design gust loads (CS-25.341): discrete gusts, continuous turbulence, MFT correlated loads")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_set(p)
    add_options(p)
    add_flight_point(p)
    p.add_argument("--H-points", type=int, default=20, help="gust gradient distances on the grid (default %(default)s)")
    p.add_argument("--H-min", type=float, default=30 * 0.3048, help="smallest H [m] (default 9.144, 30 ft)")
    p.add_argument("--H-max", type=float, default=350 * 0.3048, help="largest H [m] (default 106.68, 350 ft)")
    p.add_argument("--step", type=positive, default=1e-3, help="communication step [s] (default %(default)s)")
    p.add_argument("--out", default=None, help="folder for loads.json, loads.md and the figures")
    p.add_argument("--fmu", default=None, help=FMU_HELP + "; any FMU with a gust input (--input, --outputs, --U); "
                   "without it and with --set beta_freeplay=RAD: the native freeplay FMU of the configuration")
    p.add_argument("--input", default="w_G", help="the FMU's gust input [m/s] (default %(default)s)")
    p.add_argument("--outputs", default=None, help="outputs, comma-separated (default the section's loads)")
    p.add_argument("--U", type=positive, default=None, help="true airspeed [m/s] (default the FMU's U)")
    p.add_argument("--direct", action="store_true", help="every discrete gust through the FMU, no superposition "
                   "(a nonlinear FMU); continuous loads and MFT skipped")
    p.add_argument("--max-runs", type=int, default=200, help="--direct: the budget of FMU runs (default %(default)s)")
    p.add_argument("--prefilter", choices=("rational9", "eq36"), default="rational9",
                   help="rational fit of the von Karman spectrum for A_bar and the MFT (default %(default)s, within "
                        "0.6 %% of eq 35; eq36: the paper's); the design values take eq 35 itself")
    add_quiet(p)
    runs(p, "loads", "loads")


def _gla(sub: _Sub) -> None:
    p = sub.add_parser("design-gla", help="design an LQG gust-load alleviation controller (JSON) for the section")
    add_set(p)
    add_options(p)
    add_flight_point(p)
    p.add_argument("--sensors", default="h_ddot,alpha_dot", help="section outputs the controller reads (default %(default)s)")
    p.add_argument("--weight", metavar="NAME=W", action="append", default=[],
                   help="LQR weight of an output (normalised by its open-loop A_bar), or beta_c=R [1/rad^2] "
                        "(defaults lift=1, M_alpha=1, beta_c=100; repeatable)")
    p.add_argument("--sensor-noise", type=positive, default=0.05, help="sensor noise as a fraction of each "
                   "sensor's open-loop A_bar (default %(default)s)")
    p.add_argument("-o", "--out", required=True, help="controller file (JSON)")
    runs(p, "gla", "design_gla")

    p = sub.add_parser("gla", help="gust-load alleviation: open against closed loop, through co-simulation")
    p.add_argument("--controller", required=True, help="controller file (JSON; gustfmu design-gla writes one)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_set(p)
    add_options(p)
    add_flight_point(p)
    p.add_argument("--dt", type=positive, default=5e-3, help="communication step [s] (default %(default)s)")
    p.add_argument("--energy-fraction", type=positive, default=0.999, help="energy each MFT excitation captures "
                   "(default %(default)s)")
    p.add_argument("--H-points", type=int, default=20, help="gust gradient distances on the grid (default %(default)s)")
    p.add_argument("--no-libcosim", action="store_true", help="skip the libcosim run of the SSP file")
    p.add_argument("--beta-limit", type=positive, default=ACTUATOR_LIMITS["beta_limit"],
                   help="the flap actuator's deflection limit [rad] (default %(default).4g, 10 deg)")
    p.add_argument("--beta-rate-limit", type=positive, default=ACTUATOR_LIMITS["beta_rate_limit"],
                   help="the flap actuator's rate limit [rad/s] (default %(default).4g, 60 deg/s)")
    p.add_argument("--out", default=None, help="folder for gla.json, gla.md, the figures, the controller FMU and gla.ssp")
    p.add_argument("--fmu", default=None, help=FMU_HELP)
    add_quiet(p)
    runs(p, "gla", "gla")


def _lco(sub: _Sub) -> None:
    p = sub.add_parser("lco", help="limit cycles of the flap with freeplay: bifurcation diagram through the FMU, "
                                    "beside the describing function")
    add_set(p, "override a parameter (repeatable); beta_freeplay=RAD is the freeplay half-width")
    p.add_argument("--U", required=True, metavar="START:STOP:STEP", help="airspeeds [m/s] (STOP included)")
    p.add_argument("--direction", choices=("up", "down", "both"), default="both",
                   help="sweep up, down, or up then down (default %(default)s)")
    p.add_argument("--initial", metavar="NAME=VALUE", action="append", default=[],
                   help="initial state at the first airspeed (h, alpha, beta, h_dot, alpha_dot, beta_dot; SI; "
                        "repeatable; default beta = 2 beta_freeplay)")
    p.add_argument("--dt", type=positive, default=LCO_DEFAULTS["dt"], help="communication step [s] (default %(default)s)")
    p.add_argument("--window", type=positive, default=LCO_DEFAULTS["window"],
                   help="settling window [s] (default %(default)s)")
    p.add_argument("--time-limit", type=positive, default=LCO_DEFAULTS["time_limit"],
                   help="simulated time at most per airspeed [s] (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", default=None, help="folder for lco.json, bifurcation.png, time histories and phase planes")
    p.add_argument("--fmu", default=None, help="the section FMU with freeplay: default (or 'native') the native "
                   "freeplay FMU of each airspeed, exported once; or the path of the pythonfmu FMU")
    runs(p, "worst_case", "lco")


def _worst_case(sub: _Sub) -> None:
    p = sub.add_parser("worst-case", help="worst-case gust of any FMU with a gust input: black-box MFT, or a search")
    p.add_argument("--fmu", required=True, help="any FMI 2.0 or 3.0 co-simulation FMU")
    p.add_argument("--input", required=True, help="its Real gust input [m/s]")
    p.add_argument("--output", required=True, help="output(s) to maximise, comma-separated")
    add_set(p, "set a parameter of the FMU (repeatable)")
    p.add_argument("--U", type=positive, default=None, help="airspeed of the von Karman prefilter [m/s] "
                   "(default the FMU's U)")
    p.add_argument("--dt", type=positive, default=None, help="communication step [s] (default: from the response)")
    p.add_argument("--duration", type=positive, default=None, help="impulse response length [s] (default: measured)")
    p.add_argument("--amplitude", type=positive, default=1.0, help="identification pulse and test gust [input unit] "
                   "(default %(default)s)")
    p.add_argument("--energy-fraction", type=positive, default=0.999, help="of each matched excitation (default %(default)s)")
    p.add_argument("--search", choices=("mfb", "ssb"), default=None, help="for a nonlinear FMU: matched-filter-based "
                   "search (mfb) or stochastic simulation (ssb)")
    p.add_argument("--levels", default=None, help="mfb: intensities [m/s], comma-separated (default U_sigma = "
                   "27.43 m/s times 0.01, 0.03, 0.1, 0.3, 1, 2)")
    p.add_argument("--max-runs", type=int, default=200, help="the budget of FMU runs (default %(default)s); the "
                   "analysis states the runs it may take before the first")
    p.add_argument("--records", type=int, default=SSB_DEFAULTS["records"], help="ssb: number of records (default %(default)s)")
    p.add_argument("--record-length", type=positive, default=SSB_DEFAULTS["record_length"],
                   help="ssb: record length [s] (default %(default)s)")
    p.add_argument("--intensity", type=positive, default=None,
                   help="ssb: RMS gust velocity [m/s] (default the design intensity U_sigma, CS-25.341(b)(3) at sea "
                   "level)")
    p.add_argument("--seed", type=int, default=SSB_DEFAULTS["seed"], help="ssb: random seed (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", default=None, help="folder for worst_case.json and the gust histories (CSV)")
    runs(p, "worst_case", "worst_case")


def _jobs(sub: _Sub) -> None:
    p = sub.add_parser("paper", help="the main job: the paper's results (Figs 3a-8), report.md, results.json")
    p.add_argument("--out", default="paper-results", help="output folder (default %(default)s)")
    p.add_argument("--convention", choices=("both", *CONVENTION_NAMES), default="both", help="default: both")
    p.add_argument("--jobs", type=int, default=None, help="worker processes of the local Dask cluster (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run on this Dask scheduler's cluster (tcp://HOST:PORT)")
    p.add_argument("--fmu", default=None, help="FMU to use (default OUT/GustSection.fmu, built if missing or stale); "
                   "'native': native FMUs exported per configuration into OUT/native/")
    add_set(p)
    runs(p, "jobs", "paper")

    p = sub.add_parser("sweep", help="design loads of every case of a CSV matrix on Dask, with resume and the envelope")
    p.add_argument("cases", metavar="CASES.csv", help="one case per row: --set names, altitude, Fg or Zmo R1 R2, case_id")
    p.add_argument("--out", required=True, help="folder for results.csv, results.parquet, envelope.md and the figures")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a running Dask scheduler (tcp://HOST:PORT); default: a local cluster")
    p.add_argument("--workers", type=int, default=None, help="worker processes of the local cluster (default: all cores)")
    p.add_argument("--H-points", type=int, default=20, help="gust gradient distances on the grid (default %(default)s)")
    p.add_argument("--step", type=positive, default=1e-3, help="communication step [s] (default %(default)s)")
    p.add_argument("--fmu", default=None, help=FMU_HELP.replace("of the configuration", "of each case's configuration"))
    p.add_argument("--retry-failed", action=argparse.BooleanOptionalAction, default=True,
                   help="run again the cases that failed in an earlier run into --out (default: yes)")
    p.add_argument("--force-new", action="store_true", help="drop earlier results of other settings (--H-points, "
                   "--step, the FMU, gustfmu's version) in --out and run every case again")
    runs(p, "jobs", "sweep")

    p = sub.add_parser("cross-check", help="write the FMI cross-check tree of every FMU the project makes")
    p.add_argument("-o", "--out", required=True, help="output folder (gets fmus/<FMI version>/cs/<platform>/...)")
    runs(p, "jobs", "cross_check")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gustfmu``; a command's ``run`` names its group's module and function."""
    from . import __doc__ as doc

    parser = Parser(prog="gustfmu", description=doc.splitlines()[0].replace("``", ""))  # no reST in --help
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for group in (_stability, _jobs, _study, _fmus, _loads, _gla, _lco, _worst_case):
        group(sub)
    return parser
