"""Figures in the layout of the paper's (PNG files, matplotlib's Agg backend)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gustfmu_physics.flutter import FlutterResult, ModalBranches  # noqa: E402

from .lco import LcoPoint, LcoResult  # noqa: E402
from .loads import DiscreteGustLoads, LoadsResult  # noqa: E402
from .output_files import staged_output  # noqa: E402

__all__ = [
    "save",
    "plot_flutter_sweep",
    "plot_modal_branches",
    "plot_frequency_response",
    "plot_one_minus_cosine_profile",
    "plot_gradient_sweep",
    "plot_gust_responses",
    "plot_energies",
    "plot_discrete_gust_sweep",
    "plot_correlated_loads",
    "plot_time_histories",
    "plot_gla_histories",
    "plot_gla_bars",
    "plot_bifurcation",
    "plot_lco_history",
    "plot_lco_phase_plane",
]


def save(fig: plt.Figure, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` as PNG (through :mod:`gustfmu.output_files`) and close it."""
    try:
        with staged_output(path) as staged:
            fig.savefig(staged, dpi=120, format="png")
    finally:
        plt.close(fig)
    return Path(path)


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


def plot_modal_branches(branches: ModalBranches, flutter: FlutterResult | None = None,
                        detail: str = "") -> plt.Figure:
    """Fig. 3b: frequencies and damping ratios of the structural modes against airspeed.

    Each mode is labelled by its frequency at the lowest airspeed; ``detail`` (such as
    ``"omega_beta = 60 rad/s"``) goes into the title.
    """
    fig, (ax_f, ax_z) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    for j in range(branches.frequency.shape[1]):
        known = branches.frequency[np.isfinite(branches.frequency[:, j]), j]
        label = f"mode {j + 1}" + (f" ({known[0]:.3g} rad/s at U = {branches.U[0]:.3g} m/s)" if known.size else "")
        ax_f.plot(branches.U, branches.frequency[:, j], ".", ms=2, color=f"C{j}", label=label)
        ax_z.plot(branches.U, branches.damping_ratio[:, j], ".", ms=2, color=f"C{j}")
    ax_z.axhline(0.0, color="k", lw=0.8)
    ax_z.set_yscale("symlog", linthresh=1e-3)  # lightly damped modes cross zero near zero
    if flutter is not None and flutter.flutter_speed is not None:
        for ax in (ax_f, ax_z):
            ax.axvline(flutter.flutter_speed, color="r", ls="--", lw=0.8)
        # left of the line at the foot of the damping panel: inside the axes, off the branches
        ax_z.annotate(f"U_F = {flutter.flutter_speed:.2f} m/s", (flutter.flutter_speed, 0.0),
                      xycoords=("data", "axes fraction"), xytext=(-4, 6), textcoords="offset points",
                      ha="right", va="bottom", color="r")
    ax_f.set_ylabel("frequency [rad/s]")
    ax_z.set_ylabel("damping ratio [-] (linear below 1e-3)")
    ax_z.set_xlabel("airspeed U [m/s]")
    ax_f.set_title("Modes against airspeed (paper Fig. 3b)" + (f", {detail}" if detail else ""), fontsize=9)
    ax_f.legend(fontsize=7, loc="lower left", markerscale=4)
    for ax in (ax_f, ax_z):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def gust_response_curves(H: np.ndarray, GH: np.ndarray) -> dict[str, np.ndarray]:
    """Fig. 4's curves by label: ``|G H|`` (eq 42) and ``|H|`` (eq 41) of each degree of freedom."""
    names = ("h", "alpha", "beta")[: H.shape[1]]
    return {f"|G H_{n}|": GH[:, j] for j, n in enumerate(names)} | {f"|H_{n}|": H[:, j] for j, n in enumerate(names)}


#: Fig. 4's y label: the curves' units (eqs 41 and 42), per unit gust velocity and per unit excitation.
GUST_RESPONSE_UNITS = "|H|: h in m, alpha and beta in rad, per m/s of w_G;  |G H|: per unit x"


def plot_frequency_response(
    omega: np.ndarray, curves: dict[str, np.ndarray], omega_h: float | None = None, title: str = "",
    ylabel: str = GUST_RESPONSE_UNITS, phase: dict[str, np.ndarray] | None = None,
) -> plt.Figure:
    """Magnitudes of frequency responses against ``omega``, log-log (Fig. 4: :func:`gust_response_curves`).

    The legend stands outside the axes, so that it hides no peak. With ``phase`` (label ->
    degrees) a second panel shows the phases.
    """
    rows = 2 if phase else 1
    fig, axes = plt.subplots(rows, 1, figsize=(8.4, 4.2 * rows), sharex=True, squeeze=False)
    ax = axes[0][0]
    for label, values in curves.items():
        ax.loglog(omega, np.abs(values), label=label)
    if omega_h is not None:
        ax.axvline(omega_h, color="gray", ls=":", label="omega_h")
    ax.set_ylabel(ylabel, fontsize=8)
    ax.set_title(title or "Frequency responses (paper Fig. 4)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if phase:
        for label, values in phase.items():
            axes[1][0].semilogx(omega, values, label=label)
        axes[1][0].set_ylabel("phase [deg]")
        axes[1][0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    for row in axes:
        row[0].grid(True, which="both", alpha=0.3)
    axes[-1][0].set_xlabel("omega [rad/s]")
    fig.tight_layout()
    return fig


def plot_one_minus_cosine_profile(time: np.ndarray, gust: np.ndarray, n: float, unit: str,
                                  convention: str = "") -> plt.Figure:
    """Fig. 5: the tuned one-minus-cosine gust profile."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(time, gust)
    ax.set_xlabel(f"time [{unit}]")
    ax.set_ylabel("w_G [m/s]")
    ax.set_title(f"One-minus-cosine gust, n = {n:.3f} chords (paper Fig. 5){_under(convention)}")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def _under(convention: str) -> str:
    """A title's suffix naming the convention (the paper's or the consistent reading)."""
    return f", {convention} convention" if convention else ""


def plot_gradient_sweep(n: np.ndarray, peaks: np.ndarray, tuned_n: float, tuned_peak: float, response: str,
                        convention: str = "") -> plt.Figure:
    """Fig. 6: peak response to the equal-energy 1-cos gust against its gradient distance.

    ``response`` names the output with its unit, such as ``"h [m]"``.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(n, peaks, "o-", ms=3)
    ax.plot([tuned_n], [tuned_peak], "r*", ms=12, label=f"tuned n = {tuned_n:.3f}")
    ax.set_xlabel("gust gradient distance n [chords]")
    name, _, unit = response.partition(" ")
    ax.set_ylabel(f"max |{name}| {unit}".strip())
    ax.set_title(f"One-minus-cosine response against gradient distance (paper Fig. 6){_under(convention)}", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig


def plot_gust_responses(
    mft_time: np.ndarray,
    x: np.ndarray,
    w_g: np.ndarray,
    mft_response: np.ndarray,
    cos_time: np.ndarray,
    cos_gust: np.ndarray,
    cos_response: np.ndarray,
    tau0: float,
    unit: str,
    response: str,
    convention: str = "",
) -> plt.Figure:
    """Fig. 7: matched excitation, critical gust, 1-cos gust and the responses.

    The 1-cos gust is shifted so that its peak response falls at ``tau0``. Where that gust
    is short against the record (the consistent convention's 0.17 s in 75 s), a third
    panel shows the responses and both gusts around ``tau0``, four gust lengths each side.
    """
    shift = tau0 - cos_time[np.argmax(np.abs(cos_response))]
    active = cos_time[np.abs(cos_gust) > 1e-9 * np.max(np.abs(cos_gust))]
    length = float(active[-1] - active[0]) if active.size > 1 else 0.0
    zoom = 0.0 < 8.0 * length < 0.5 * (mft_time[-1] - mft_time[0])
    fig, axes = plt.subplots(3 if zoom else 2, 1, figsize=(6.4, 8.8 if zoom else 6.4))
    ax_g, ax_r = axes[0], axes[1]
    ax_r.sharex(ax_g)
    ax_g.plot(mft_time, w_g, label="critical gust profile w_g [m/s]")
    ax_g.plot(mft_time, x, label="matched excitation x")
    ax_g.plot(cos_time + shift, cos_gust, label="tuned 1-cos gust [m/s] (shifted)")
    ax_r.plot(mft_time, mft_response, label="MFT response")
    ax_r.plot(cos_time + shift, cos_response, label="1-cos response (shifted)")
    ax_r.axvline(tau0, color="gray", ls=":")
    ax_r.set_xlabel(f"time [{unit}]")
    ax_r.set_ylabel(response)
    ax_g.set_title(f"Gust profiles and responses (paper Fig. 7){_under(convention)}", fontsize=9)
    if zoom:
        ax_z = axes[2]
        window = (tau0 - 4.0 * length, tau0 + 4.0 * length)
        inside = (mft_time >= window[0]) & (mft_time <= window[1])
        ax_z.plot(mft_time[inside], mft_response[inside], label="MFT response")
        ax_z.plot(cos_time + shift, cos_response, label="1-cos response (shifted)")
        ax_z.set_xlim(window)
        ax_z.axvline(tau0, color="gray", ls=":")
        ax_z.set_ylabel(response)
        ax_z.set_xlabel(f"time [{unit}], around tau0 = {tau0:g}")
        gusts = ax_z.twinx()
        gusts.plot(mft_time[inside], w_g[inside], color="C0", ls="--", lw=0.8, alpha=0.6, label="critical gust w_g")
        gusts.plot(cos_time + shift, cos_gust, color="C2", ls="--", lw=0.8, alpha=0.8, label="1-cos gust")
        gusts.set_ylabel("w_G [m/s]", fontsize=8)
        gusts.legend(fontsize=7, loc="lower right")
        ax_z.set_title(f"Zoom: {8.0 * length:.3g} {unit} around the peak", fontsize=9)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def plot_energies(omega_beta: np.ndarray, mft: dict[str, np.ndarray], cos: dict[str, np.ndarray],
                  convention: str = "") -> plt.Figure:
    """Fig. 8: strain energies at the time of maximum response against omega_beta."""
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for (name, values), color in zip(mft.items(), ("C0", "C1", "C2")):
        ax.plot(omega_beta, values, "o-", ms=3, color=color, label=f"MFT {name}")
        ax.plot(omega_beta, cos[name], "s--", ms=3, color=color, label=f"1-cos {name}")
    ax.set_yscale("log")
    ax.set_xlabel("omega_beta [rad/s]")
    ax.set_ylabel("energy at maximum response [J/m]")
    ax.set_title(f"Energy of maximum response (paper Fig. 8){_under(convention)}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    return fig


def plot_discrete_gust_sweep(discrete: DiscreteGustLoads, outputs: Sequence[str], units: dict[str, str]) -> plt.Figure:
    """CS-25.341(a): each output's largest and smallest value against the gust gradient distance H,
    with the refined extremes marked."""
    fig, axes = plt.subplots(len(outputs), 1, figsize=(6.4, 1.6 * len(outputs) + 0.8), sharex=True)
    for ax, y in zip(np.atleast_1d(axes), outputs):
        ax.plot(discrete.H, discrete.grid_max[y], "o-", ms=3, color="C3", label="max")
        ax.plot(discrete.H, discrete.grid_min[y], "o-", ms=3, color="C0", label="min")
        for extreme, color in ((discrete.maximum[y], "C3"), (discrete.minimum[y], "C0")):
            ax.plot([extreme.H], [extreme.value], "*", ms=10, color=color)
        ax.set_ylabel(f"{y} [{units.get(y, '')}]", fontsize=8)
        ax.grid(True, alpha=0.3)
    np.atleast_1d(axes)[0].legend(fontsize=7, loc="upper left")
    np.atleast_1d(axes)[0].set_title("Discrete gusts (CS-25.341(a)): extremes against H (stars: refined)")
    np.atleast_1d(axes)[-1].set_xlabel("gust gradient distance H [m]")
    fig.tight_layout()
    return fig


def plot_sweep_maxima(rows: Sequence[dict], swept: str, outputs: Sequence[str], units: dict[str, str],
                      swept_unit: str = "") -> plt.Figure:
    """Each load's maxima over a sweep's cases (the design value ``U_sigma A_bar`` and the
    discrete gusts' maximum) against the swept input ``swept``, one panel per load."""
    x = np.array([r[swept] for r in rows], dtype=float)
    fig, axes = plt.subplots(len(outputs), 1, figsize=(6.0, 1.7 * len(outputs)), sharex=True)
    for ax, y in zip(np.atleast_1d(axes), outputs):
        ax.plot(x, [r[f"design_{y}"] for r in rows], "o", ms=4, label="U_sigma A_bar")
        ax.plot(x, [r[f"discrete_max_{y}"] for r in rows], "^", ms=4, label="discrete max")
        ax.set_ylabel(f"{y} [{units.get(y, '')}]", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes = np.atleast_1d(axes)
    axes[0].legend(fontsize=7)
    axes[0].set_title(f"Load maxima over the cases against {swept}")
    axes[-1].set_xlabel(f"{swept} [{swept_unit}]" if swept_unit else swept)
    fig.tight_layout()
    return fig


def plot_load_envelope(points: np.ndarray, hull: np.ndarray, plane: tuple[str, str], units: dict[str, str]) -> plt.Figure:
    """The correlated-load plane of a sweep: every case's MFT points at the design level and their
    convex hull, the overall envelope."""
    y, z = plane
    fig, ax = plt.subplots(figsize=(5.6, 5.0))
    ax.plot(points[:, 0], points[:, 1], ".", ms=5, alpha=0.7, label="MFT points of the cases")
    if hull.size:
        ax.plot(hull[:, 0], hull[:, 1], "k-", lw=1.2, label="envelope (convex hull)")
    return _plane(fig, ax, y, z, units, f"Correlated loads over the cases: {y} and {z}")


def _plane(fig: plt.Figure, ax: plt.Axes, y: str, z: str, units: dict[str, str], title: str) -> plt.Figure:
    """Label a plane of two loads and finish its figure."""
    ax.set_xlabel(f"{y} [{units.get(y, '')}]")
    ax.set_ylabel(f"{z} [{units.get(z, '')}]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_correlated_loads(result: LoadsResult, y: str, z: str, units: dict[str, str]) -> plt.Figure:
    """The plane of two loads: the equal-probability ellipse of continuous turbulence at the
    design level (``U_sigma A_bar``, ``rho``), the MFT time-correlated points of both loads at
    that level, and the discrete gusts' time histories (of the gusts critical for each)."""
    c = result.continuous
    a_y, a_z, rho = c.design[y], c.design[z], c.correlation[y][z]
    theta = np.linspace(0.0, 2 * np.pi, 361)
    fig, ax = plt.subplots(figsize=(5.6, 5.0))
    ax.plot(a_y * np.cos(theta), a_z * (rho * np.cos(theta) + np.sqrt(max(1 - rho * rho, 0.0)) * np.sin(theta)),
            color="k", lw=1.2, label=f"U_sigma A_bar ellipse (rho = {rho:.4f})")
    if abs(rho) > 0.999:  # say why the ellipse looks like a line
        ax.text(0.02, 0.02, f"rho = {rho:.4f}: {y} and {z} are almost fully correlated,\nso the ellipse is nearly a line",
                transform=ax.transAxes, fontsize=7, va="bottom")
    scale = c.U_sigma
    for name, marker in ((y, "s"), (z, "^")):
        m = result.mft[name]
        point = np.array([m.correlated[y], m.correlated[z]]) * scale
        ax.plot([point[0], -point[0]], [point[1], -point[1]], marker, ms=8, label=f"MFT worst case of {name}")
    for name, color in ((y, "C2"), (z, "C4")):
        run = result.discrete.histories[name]
        ax.plot(run[y], run[z], color=color, lw=0.8, alpha=0.8,
                label=f"1-cos gust critical for {name} (H = {result.discrete.maximum[name].H:.1f} m)")
    return _plane(fig, ax, y, z, units, f"Correlated loads: {y} and {z}")


def plot_time_histories(runs: dict[str, dict[str, np.ndarray]], rows: Sequence[str], units: dict[str, str],
                        title: str) -> plt.Figure:
    """One panel for each name of ``rows``, each run of ``runs`` (label -> ``{"time": t, name: values}``)
    in it against its time [s]; a run without that name is left out of the panel."""
    fig, axes = plt.subplots(len(rows), 1, figsize=(7.0, 1.3 * len(rows) + 0.8), sharex=True, squeeze=False)
    for ax, y in zip(axes[:, 0], rows):
        for (label, run), color in zip(runs.items(), ("C0", "C3", "C2", "C1")):
            if y in run:
                ax.plot(run["time"][: run[y].size], run[y], color=color, lw=0.9, label=label)
        ax.set_ylabel(f"{y} [{units.get(y, '')}]" if units.get(y) else y, fontsize=8)
        ax.grid(True, alpha=0.3)
    if len(runs) > 1:
        axes[0, 0].legend(fontsize=7, loc="upper left")
    axes[0, 0].set_title(title, fontsize=9)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def plot_gla_histories(open_run: dict[str, np.ndarray], closed_run: dict[str, np.ndarray], title: str,
                       outputs: Sequence[str], units: dict[str, str]) -> plt.Figure:
    """Time histories of one gust, open loop beside closed loop: the gust, ``outputs`` and ``beta_c``."""
    return plot_time_histories({"open loop": open_run, "closed loop": closed_run}, ["w_G", *outputs, "beta_c"],
                               units, title)


def plot_gla_bars(values: dict[str, dict[str, dict[str, float]]], loads: Sequence[str]) -> plt.Figure:
    """Bars of each load's ``A_bar`` and discrete maximum, closed loop relative to open loop.

    ``values[quantity]["open" | "closed"][load]``.
    """
    fig, axes = plt.subplots(1, len(values), figsize=(4.0 * len(values), 3.6), squeeze=False)
    x = np.arange(len(loads))
    for ax, (quantity, v) in zip(axes[0], values.items()):
        ax.bar(x - 0.2, [1.0] * len(loads), 0.4, color="C0", label="open loop")
        ratio = [v["closed"][y] / v["open"][y] for y in loads]
        ax.bar(x + 0.2, ratio, 0.4, color="C3", label="closed loop")
        for xi, r in zip(x, ratio):
            ax.text(xi + 0.2, r, f"{100 * (r - 1):+.1f}%", ha="center", va="bottom", fontsize=7)
        ax.set_xticks(x, loads)
        ax.set_ylabel(f"{quantity} / open loop")
        ax.set_title(quantity, fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0][0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig


def plot_bifurcation(result: LcoResult) -> plt.Figure:
    """``beta / delta`` against airspeed: the up and down sweeps through the FMU, the describing function's
    branches (stable dots, unstable crosses) and the linear flutter speed. Motions beyond the top of the
    axes (divergence) are drawn on its edge; labels mark the kinds other than decay and symmetric cycles."""
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    lco = [p.amplitude["beta"] / result.delta for p in result.points if p.kind.startswith("lco")]
    df_stable = [p.beta_over_delta for p in result.describing_function if p.stable and p.beta_over_delta < 5.0]
    top = 1.3 * max(lco + df_stable + [1.0])
    for stable, marker, text in ((True, ".", "stable"), (False, "x", "unstable")):
        branch = [p for p in result.describing_function if p.stable == stable]
        if branch:
            ax.plot([p.U for p in branch], [p.beta_over_delta for p in branch], marker, color="C0", ms=3,
                    alpha=1.0 if stable else 0.5, label=f"describing function, {text}")
    labels = {"lco_asymmetric": "asym", "lco_period_n": "P{n}", "not_settled": "n.s."}
    for direction, marker, color, offset in (("up", "^", "C1", -9), ("down", "v", "C2", 4)):
        points = [p for p in result.points if p.direction == direction]
        if points:
            ratio = np.array([p.amplitude["beta"] / result.delta for p in points])
            shown = np.where(np.isfinite(ratio), np.minimum(ratio, top * 0.98), top * 0.98)
            ax.plot([p.U for p in points], shown, marker + "-", color=color, ms=6, lw=0.8,
                    label=f"time marching, sweep {direction}")
            for p, y in zip(points, shown):
                if p.kind in labels:
                    ax.annotate(labels[p.kind].format(n=p.period), (p.U, y), fontsize=6, ha="center",
                                xytext=(0, offset), textcoords="offset points", color=color)
    if result.flutter_speed is not None:
        ax.axvline(result.flutter_speed, color="gray", ls=":", label=f"linear flutter {result.flutter_speed:.4g} m/s")
    ax.set_ylim(0.0, top)
    ax.set_xlabel("airspeed U [m/s]")
    ax.set_ylabel("beta amplitude / freeplay half-width delta")
    ax.set_title(f"Control-surface freeplay: limit cycles (delta = {np.degrees(result.delta):.3g} deg)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


def plot_lco_history(point: LcoPoint, delta: float) -> plt.Figure:
    """The last window of one airspeed's motion: ``beta / delta``, ``alpha`` and ``h``."""
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 6.0), sharex=True)
    t = point.history["time"]
    for ax, (name, scale, label) in zip(axes, (("beta", 1.0 / delta, "beta / delta"),
                                               ("alpha", 180.0 / np.pi, "alpha [deg]"), ("h", 1e3, "h [mm]"))):
        ax.plot(t, point.history[name] * scale, lw=0.8)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].axhline(1.0, color="gray", ls=":")
    axes[0].axhline(-1.0, color="gray", ls=":")
    axes[0].set_title(f"{point.kind} at U = {point.U:g} m/s ({point.direction}): the last window")
    axes[-1].set_xlabel("time in the window [s]")
    fig.tight_layout()
    return fig


def plot_lco_phase_plane(point: LcoPoint, delta: float) -> plt.Figure:
    """The phase plane ``(beta / delta, beta_dot)`` of one airspeed's last window, with the band's edges."""
    fig, ax = plt.subplots(figsize=(5.6, 4.6))
    ax.plot(point.history["beta"] / delta, point.history["beta_dot"], lw=0.8)
    for edge in (-1.0, 1.0):
        ax.axvline(edge, color="gray", ls=":")
    ax.set_xlabel("beta / delta")
    ax.set_ylabel("beta_dot [rad/s]")
    ax.set_title(f"{point.kind} at U = {point.U:g} m/s ({point.direction})")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
