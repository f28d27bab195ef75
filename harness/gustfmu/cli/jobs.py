"""``gustfmu paper``, ``sweep`` and ``cross-check``: the jobs on many FMU runs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from gustfmu_physics.model import LINEAR_ANGLE_LIMIT
from gustfmu_physics.parameters import check_limit

from ..configuration import apply_settings, parse_settings
from ..fmu_provider import FmuChoice, check_section_fmu, section_fmus
from .common import UsageError, result_folder

__all__ = ["paper", "sweep", "cross_check"]


def paper(args: argparse.Namespace) -> int:
    """``gustfmu paper``."""
    from ..paper import conventions_from_option, run_paper

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs {args.jobs!r} must be >= 1")
    if args.jobs is not None and args.scheduler:
        raise UsageError("--jobs goes with the local cluster; the cluster of --scheduler has its own workers")
    params, gust = apply_settings(parse_settings(args.set, case=args.case))
    results = run_paper(args.out, conventions_from_option(args.convention), args.jobs, FmuChoice.parse(args.fmu),
                        params, gust, scheduler=args.scheduler)
    failed = [c for c in results["checks"] if not c["passed"]]
    for c in failed:
        print(f"gustfmu: self-check failed: {c['name']}: {c['detail']}", file=sys.stderr)
    print(f"{len(results['checks']) - len(failed)} of {len(results['checks'])} self-checks passed; report: {Path(args.out) / 'report.md'}")
    return 1 if failed else 0


def sweep(args: argparse.Namespace) -> int:
    """``gustfmu sweep``."""
    from ..sweep import read_cases, run_sweep

    read_cases(args.cases)  # a bad matrix is refused before the FMU is built
    check_limit("H_points", args.H_points, "--H-points")
    fmus = section_fmus(FmuChoice.parse(args.fmu))
    if fmus.fmu is not None:
        check_section_fmu(fmus.fmu, "sweep")
    summary = run_sweep(args.cases, args.out, fmus, args.scheduler, args.workers, args.H_points, args.step,
                        args.retry_failed, force_new=args.force_new)
    print(f"{summary.cases} cases: {summary.skipped} done before, {summary.ran} run now, {summary.failed} of them "
          f"failed; wrote {', '.join(p.name for p in summary.files)} in {args.out}")
    if summary.beyond_linear:
        shown = ", ".join(summary.beyond_linear[:10]) + (", ..." if len(summary.beyond_linear) > 10 else "")
        print(f"gustfmu: warning: {len(summary.beyond_linear)} cases reach beyond the linear aerodynamics' "
              f"{np.degrees(LINEAR_ANGLE_LIMIT):g} deg (columns gust_angle_max, alpha_max): {shown}", file=sys.stderr)
    return 0


def cross_check(args: argparse.Namespace) -> int:
    """``gustfmu cross-check``."""
    from ..cross_check import write_cross_check_tree

    with result_folder(args.out, "cross-check") as folder:
        entries = write_cross_check_tree(folder)
    for entry in entries:
        print(f"{Path(args.out) / entry.folder.relative_to(folder)}")
    print(f"wrote {len(entries)} cross-check entries under {Path(args.out) / 'fmus'}")
    return 0
