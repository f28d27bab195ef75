"""What the command groups share: the one-line usage error, the shared options and their readers.

Light on imports (the parser is built from it for ``gustfmu --help``): what a reader needs
is imported when it runs.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, ContextManager, NoReturn

import numpy as np

from gustfmu_physics.parameters import CONVENTION_NAMES, DOF_CHOICES, ModelOptions, SectionParameters

from ..configuration import CASES, apply_settings, parse_settings

if TYPE_CHECKING:
    from gustfmu_physics.flight_point import FlightPoint

__all__ = ["UsageError", "Parser", "FMU_HELP", "add_set", "add_options", "add_flight_point", "add_quiet", "add_common",
           "add_convention", "positive", "runs", "model_options", "flight_point", "section_fmu", "plot_path",
           "result_folder", "progress", "warn", "warn_if_unstable"]


class UsageError(Exception):
    """A bad argument: reported in one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (:class:`UsageError`), no usage block.

    argparse takes a value such as ``-1e5`` for an option (its negative numbers have no exponent), and
    says only that the option expected one argument: the message then names the ``--option=VALUE``
    spelling, which it reads as a value.
    """

    def error(self, message: str) -> NoReturn:
        found = re.fullmatch(r"argument (\S+): expected one argument", message)
        if found:
            flag = found.group(1).split("/")[-1]
            message += f" (a value that starts with '-', such as -1e5, is written {flag}=VALUE)"
        raise UsageError(message)


FMU_HELP = ("FMU to use, an existing file (default $GUSTFMU_FMU or ~/.cache/gustfmu/GustSection.fmu, built if missing or stale; "
            "another FMU is used as it is); 'native': the native FMU of the configuration, exported once")


def add_set(p: argparse.ArgumentParser, text: str = "override a parameter (repeatable), e.g. --set omega_beta=50") -> None:
    p.add_argument("--set", metavar="NAME=VALUE", action="append", default=[], help=text)
    p.add_argument("--case", choices=tuple(CASES), default=None,
                   help="a named configuration, --set applied on top (conner1997: Conner et al. 1997; its freeplay "
                        "applies where the command models freeplay)")


def add_options(p: argparse.ArgumentParser, sign: bool = True) -> None:
    p.add_argument("--no-hinge-gust-moment", action="store_true", help="leave out M_beta^G (eq 34)")
    if sign:
        p.add_argument("--printed-gust-moment-sign", action="store_true", help="eq (30) with its printed sign")


def add_flight_point(p: argparse.ArgumentParser) -> None:
    """The flight point's options (:func:`gustfmu_physics.flight_point.flight_point`)."""
    p.add_argument("--altitude", type=float, default=0.0, help="pressure altitude [m] (default 0); rho follows it unless set")
    p.add_argument("--Fg", type=float, default=None, help="flight profile alleviation factor (default 1, or from --Zmo --R1 --R2)")
    p.add_argument("--Zmo", type=float, default=None, help="maximum operating altitude [m], for F_g (CS-25.341(a)(6))")
    p.add_argument("--R1", type=float, default=None, help="MLW / MTOW, for F_g")
    p.add_argument("--R2", type=float, default=None, help="MZFW / MTOW, for F_g")
    p.add_argument("--at-VD", action="store_true", help="at the design dive speed: half the reference gust velocities")
    p.add_argument("--EAS", type=float, default=None, help="the airspeed as an equivalent airspeed [m/s] (instead of U)")
    p.add_argument("--Mach", type=float, default=None, help="the airspeed as a Mach number (ISA speed of sound at "
                   "--altitude; instead of U)")


def add_common(p: argparse.ArgumentParser, json_help: str = "print one JSON object") -> None:
    p.add_argument("--json", action="store_true", help=json_help)
    add_set(p)
    p.add_argument("--dof", type=int, choices=DOF_CHOICES, default=ModelOptions().dof,
                   help="3 (default) or 2: the omega_beta -> infinity limit")


def add_convention(p: argparse.ArgumentParser) -> None:
    p.add_argument("--convention", choices=CONVENTION_NAMES, default="consistent",
                   help="reading of eqs (30), (36), (37), (45): consistent (default) or paper")


def positive(text: str) -> float:
    """An option's value: a finite number > 0."""
    value = float(text)
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def runs(p: argparse.ArgumentParser, group: str, command: str) -> None:
    """``p`` runs ``command`` of the module ``gustfmu.cli.<group>``, imported when it runs."""
    p.set_defaults(run=(group, command))


def model_options(args: argparse.Namespace) -> ModelOptions:
    """The model options of --no-hinge-gust-moment and --printed-gust-moment-sign (the FMUs' Booleans)."""
    from gustfmu_contract.section import model_options as options

    return options(not args.no_hinge_gust_moment, args.printed_gust_moment_sign)


def flight_point(args: argparse.Namespace) -> FlightPoint:
    """The flight point of --set and the flight-point options."""
    from gustfmu_physics.flight_point import flight_point as point

    settings = parse_settings(args.set, case=args.case)
    apply_settings(settings)  # validates the names and values
    return point(settings, args.altitude, args.Fg, args.Zmo, args.R1, args.R2, args.at_VD, model_options(args),
                 EAS=args.EAS, Mach=args.Mach)


def section_fmu(args: argparse.Namespace, params: SectionParameters, options: ModelOptions) -> Path:
    """The section FMU of ``--fmu`` for the configuration ``params``, ``options`` (:mod:`gustfmu.fmu_provider`)."""
    from ..fmu_provider import FmuChoice, section_fmus

    return section_fmus(FmuChoice.parse(args.fmu)).section(params, options)


def plot_path(path: str) -> str:
    """``--plot FILE``: its folder must exist (a figure never creates folders of its own)."""
    folder = Path(path).parent
    if not folder.is_dir():
        raise UsageError(f"--plot {path!r}: the folder {str(folder)!r} does not exist")
    return path


def result_folder(out: str | None, command: str, expected: Sequence[str] = ()) -> ContextManager[Path | None]:
    """``--out``'s result folder (:func:`gustfmu.output_files.result_folder`), claimed before the work; None without it."""
    if not out:
        return nullcontext(None)
    from ..output_files import result_folder as claimed

    return claimed(out, command, expected)


def add_quiet(p: argparse.ArgumentParser) -> None:
    """``--quiet``: no progress lines (warnings and errors still come)."""
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr (warnings and errors still)")


def progress(command: str, quiet: bool = False) -> Callable[[str], None]:
    """The progress lines of ``command`` on stderr; none when ``quiet``."""
    def say(message: str) -> None:
        if not quiet:
            print(f"gustfmu {command}: {message}", file=sys.stderr, flush=True)

    return say


def warn(message: str) -> None:
    """One warning line on stderr."""
    print(f"gustfmu: warning: {message}", file=sys.stderr)


def warn_if_unstable(params: SectionParameters, options: ModelOptions | None = None) -> None:
    """The one stability rule's warning on stderr: results at an unstable airspeed grow without bound."""
    from gustfmu_physics.flutter import stability_warning

    warning = stability_warning(params, options)
    if warning:
        warn(warning)
