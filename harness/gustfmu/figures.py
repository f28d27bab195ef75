"""Figures in the layout of the paper's (PNG files, matplotlib's Agg backend)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gustfmu_physics.flutter import FlutterResult, ModalBranches  # noqa: E402

__all__ = ["plot_flutter_sweep", "plot_modal_branches", "plot_frequency_response", "save"]


def save(fig: plt.Figure, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` (folders created) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_flutter_sweep(
    name: str, values: np.ndarray, results: Sequence[FlutterResult], reference: float | None = None
) -> plt.Figure:
    """Fig. 3a: flutter speed against a swept parameter (``omega_beta`` in the paper)."""
    speeds = np.array([np.nan if r.flutter_speed is None else r.flutter_speed for r in results])
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(values, speeds, "o-", ms=3, label="3-DOF, Jones' Wagner approximation")
    if reference is not None:
        ax.axhline(reference, color="gray", ls="--", label=f"2-DOF limit ({reference:.1f} m/s)")
    ax.set_xlabel(f"{name}" + (" [rad/s]" if name.startswith("omega") else ""))
    ax.set_ylabel("flutter speed U_F [m/s]")
    ax.set_title("Flutter speed (paper Fig. 3a)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig


def plot_modal_branches(branches: ModalBranches, flutter: FlutterResult | None = None) -> plt.Figure:
    """Fig. 3b: frequencies and damping ratios of the structural modes against airspeed."""
    fig, (ax_f, ax_z) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    for j in range(branches.frequency.shape[1]):
        ax_f.plot(branches.U, branches.frequency[:, j], ".", ms=2)
        ax_z.plot(branches.U, branches.damping_ratio[:, j], ".", ms=2)
    ax_z.axhline(0.0, color="k", lw=0.8)
    if flutter is not None and flutter.flutter_speed is not None:
        for ax in (ax_f, ax_z):
            ax.axvline(flutter.flutter_speed, color="r", ls="--", lw=0.8)
        ax_f.annotate(f"U_F = {flutter.flutter_speed:.2f} m/s", (flutter.flutter_speed, ax_f.get_ylim()[1]),
                      xytext=(4, -12), textcoords="offset points", color="r")
    ax_f.set_ylabel("frequency [rad/s]")
    ax_z.set_ylabel("damping ratio [-]")
    ax_z.set_xlabel("airspeed U [m/s]")
    ax_f.set_title("Modes against airspeed (paper Fig. 3b)")
    for ax in (ax_f, ax_z):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def plot_frequency_response(
    omega: np.ndarray, curves: dict[str, np.ndarray], omega_h: float | None = None, title: str = ""
) -> plt.Figure:
    """Fig. 4: magnitudes of frequency responses against circular frequency (log-log)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for label, values in curves.items():
        ax.loglog(omega, np.abs(values), label=label)
    if omega_h is not None:
        ax.axvline(omega_h, color="gray", ls=":", label="omega_h")
    ax.set_xlabel("omega [rad/s]")
    ax.set_ylabel("magnitude")
    ax.set_title(title or "Frequency responses (paper Fig. 4)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig
