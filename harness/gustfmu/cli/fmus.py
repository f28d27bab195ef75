"""``gustfmu build-fmu``, ``export-native`` and ``export-controller``: the commands whose product is an FMU."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..configuration import apply_settings, parse_settings
from .common import UsageError, model_options, warn_if_unstable

__all__ = ["build_fmu", "export_native", "export_controller"]

_KINDS = {"cs": "co-simulation", "me": "model exchange", "both": "model exchange and co-simulation"}


def build_fmu(args: argparse.Namespace) -> int:
    """``gustfmu build-fmu``."""
    from ..fmu_build import build_fmu as build

    path = build(args.out)
    print(f"built {path} ({path.stat().st_size / 1024:.0f} KiB)")
    return 0


def _platforms(args: argparse.Namespace) -> tuple[str, ...]:
    return ("linux",) if args.no_windows else ("linux", "windows")


def _compiler_error(exc: RuntimeError, args: argparse.Namespace) -> UsageError:
    """A missing compiler, or one that fails: one line."""
    return UsageError(str(exc).splitlines()[0] + ("" if args.no_windows else "; or export with --no-windows"))


def export_native(args: argparse.Namespace) -> int:
    """``gustfmu export-native``."""
    from ..configuration import FREEPLAY_NAME
    from ..native_export import export_native as export

    settings = parse_settings(args.set, case=args.case, freeplay=True)
    delta = settings.pop(FREEPLAY_NAME, 0.0)
    params, _ = apply_settings(settings)
    warn_if_unstable(params, model_options(args))
    platforms = _platforms(args)
    interface = args.interface or ("cs" if delta else "both")
    if delta and interface != "cs":
        raise UsageError(f"--interface {interface} is not available with --set {FREEPLAY_NAME}={delta:g}: the native "
                         "freeplay FMU is co-simulation only (no event indicators for its switches); use --interface cs")
    try:
        path = export(params, model_options(args), args.out, fmi_version=args.fmi_version, platforms=platforms,
                      interface=interface, beta_freeplay=delta)
    except RuntimeError as exc:
        raise _compiler_error(exc, args) from None
    print(f"exported {path} ({path.stat().st_size / 1024:.0f} KiB): FMI {args.fmi_version}.0 {_KINDS[interface]}, "
          f"C sources and {' and '.join(platforms)} binaries, configuration frozen")
    return 0


def export_controller(args: argparse.Namespace) -> int:
    """``gustfmu export-controller``."""
    from ..controller_file import read_controller
    from ..native_export import export_controller as export

    controller = read_controller(args.controller)
    try:
        path = export(controller, args.out, fmi_version=args.fmi_version, platforms=_platforms(args),
                      summary=f"from {Path(args.controller).name}")
    except RuntimeError as exc:
        raise _compiler_error(exc, args) from None
    print(f"exported {path} (FMI {args.fmi_version}.0, {controller.n_states} states, "
          f"inputs {', '.join(controller.input_names)})")
    return 0
