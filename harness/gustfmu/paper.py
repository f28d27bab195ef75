"""The main job: the paper's results (Figs 3a-8), under both conventions, with self-checks.

:func:`run_paper` builds the FMU if it is missing or stale, computes the flutter
results (in-process physics, they do not depend on the gust conventions), and runs
every gust response on the FMU as tasks on Dask (:mod:`gustfmu.engine`: a local
cluster of worker processes by default, one FMU instance per worker; the parent
process never loads the FMU). The workers start on the longest tasks while the
parent computes flutter and draws Figs 3 and 4. It writes PNG figures,
``results.json`` and ``report.md`` to the output folder and returns the results with
the self-checks, which the command line turns into its exit status.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy import optimize

from gustfmu_physics.conventions import CONVENTIONS, get_convention
from gustfmu_physics.flutter import find_flutter, flutter_exact_theodorsen, flutter_sweep, modal_branches
from gustfmu_physics.matched_filter import sigma_frequency, sigma_impulse
from gustfmu_physics.model import OUTPUT_INFO
from gustfmu_physics.parameters import GustParameters, ModelOptions, SectionParameters
from gustfmu_physics.vonkarman import von_karman_psd

from .document_keys import document_units, with_deprecated_keys
from .engine import as_finished, dask_client, submit, worker_session
from .fmu_provider import FmuChoice, FmuKind, section_fmus
from .output_files import result_folder, write_output
from .study import (N_GRID, STUDY_OUTPUTS, GustStudy, StudyConfig, bracket_around_peak, dof_energies, study_times,
                    working_key)

__all__ = ["PUBLISHED", "SWEEP", "run_paper", "fmu_outputs"]

#: The paper's published statements, by key.
PUBLISHED: dict[str, Any] = {
    "flutter_speed_2dof": 137.0,
    "lowest_flutter_omega_beta": 20.0,
    "flutter_free_above_omega_beta": 55.0,
    "mft_peak": 0.0167,
    "tau0": 80.0,
    "n_tuned": 1.1,
    "energy_ratio_h": 2.0,
}

#: The sweeps: omega_beta for Fig. 3a and for Fig. 8 (its flutter-free part), and the
#: gradient distances of Fig. 6.
SWEEP: dict[str, np.ndarray] = {
    "flutter_omega_beta": np.arange(5.0, 121.0, 5.0),
    "energy_omega_beta": np.arange(56.0, 121.0, 4.0),
    "n": N_GRID,
}

#: The FMU outputs a study records.
fmu_outputs = STUDY_OUTPUTS
#: The outputs the job's tasks read: the response and the strain energies (each output read
#: costs about 0.4 us of a pythonfmu step).
_TASK_ENERGIES = ("E_h", "E_alpha", "E_beta")


# ------------------------------------------------------------------ the tasks
def _task(kind: str, fmu: str, convention: str, params: dict[str, float], gust: dict[str, float], response: str) -> dict[str, Any]:
    """One task of the job, on a worker: ``kind`` ``"detail"`` or ``"energy"`` at one configuration."""
    with worker_session(fmu, (response, *_TASK_ENERGIES)) as session:
        study = GustStudy(StudyConfig(SectionParameters(**params), GustParameters(**gust), convention, response), session)
        return (_task_detail if kind == "detail" else _task_energy)(study)


def _task_detail(study: GustStudy) -> dict[str, Any]:
    """Everything at one omega_beta: MFT, the n sweep, the tuned gust, the fair comparison."""
    mft = study.mft()
    d = mft.design
    sigmas = {"lyapunov": d.sigma_hy, "impulse": sigma_impulse(study.system), "frequency": sigma_frequency(study.system)}
    energy = d.R**2
    sweep = study.sweep_n(SWEEP["n"], energy)
    peaks = np.array([r.peak.value for r in sweep])
    tuned = study.tune_n(energy, bracket_around_peak(SWEEP["n"], peaks))
    x_prime = study.pre_image_energy(tuned.n, tuned.amplitude)
    c, params = study.config.convention, study.config.params
    out: dict[str, Any] = {
        "mft": with_deprecated_keys("paper mft", {
            "sigma_hy": sigmas,
            "K": d.K,
            **study_times(c, params, tau0=d.tau0),
            "energy_fraction": d.energy_fraction,
            "peak": mft.peak.value,
            **study_times(c, params, tau_peak=mft.peak.time),
            "R": d.R,
            "energy": dof_energies(mft.peak),
        }, c.name),
        "one_minus_cosine": with_deprecated_keys("paper one-minus-cosine", {
            "n_tuned": tuned.n,
            "peak": tuned.peak.value,
            **study_times(c, params, tau_peak=tuned.peak.time),
            "peak_gust_velocity": 2 * tuned.amplitude,
            "gust_energy": tuned.energy,
            "energy": dof_energies(tuned.peak),
            "x_prime_energy": x_prime,
            "peak_per_unit_x_prime": tuned.peak.value / np.sqrt(x_prime),
            "n_sweep": {"n": SWEEP["n"].tolist(), "peak": peaks.tolist()},
        }, c.name),
        "step": study.config.step,
        "series": {
            "mft_time": mft.time, "x": d.x, "w_g": d.w_g, "mft_response": mft.response,
            "cos_time": tuned.time, "cos_gust": tuned.gust, "cos_response": tuned.response,
        },
    }
    if not study.config.convention.reduced_time:
        section_h = study.section.select(study.output)
        out["mft"]["sigma_exact_spectrum"] = sigma_frequency(
            section_h, lambda w: 2 * np.pi * von_karman_psd(w, study.config.gust, study.config.params.U)
        )
    return out


def _task_energy(study: GustStudy) -> dict[str, Any]:
    """Fig. 8 at one omega_beta: energies at the maximum of the MFT and the tuned 1-cos responses."""
    c, params = study.config.convention, study.config.params
    mft = study.mft()
    tuned = study.tune_n(mft.design.R**2)
    return with_deprecated_keys("paper energy row", {
        "omega_beta": params.omega_beta,
        "mft_peak": mft.peak.value,
        "K": mft.design.K,
        **study_times(c, params, tau_peak=mft.peak.time, tau0=mft.design.tau0),
        "step": study.config.step,
        "n_tuned": tuned.n,
        "cos_peak": tuned.peak.value,
        "mft_energy": dof_energies(mft.peak),
        "cos_energy": dof_energies(tuned.peak),
    }, c.name)


# --------------------------------------------------------------------- helpers
def _flutter_free_above(params: SectionParameters, values: np.ndarray, speeds: list[float | None]) -> float | None:
    """The omega_beta above which the section is flutter-free at ``params.U``.

    From the sweep: the last grid point where flutter occurs at or below U, refined
    with Brent's method against the next one. None when the top of the sweep flutters
    at U; the lowest swept value when no point does.
    """
    def excess(w: float) -> float:
        r = find_flutter(params.replace(omega_beta=w))
        return (r.flutter_speed if r.flutter_speed is not None else np.inf) - params.U

    unstable = [i for i, v in enumerate(speeds) if v is not None and v <= params.U]
    if not unstable:
        return float(values[0])
    i = unstable[-1]
    if i == len(values) - 1:
        return None
    return float(optimize.brentq(excess, values[i], values[i + 1], xtol=1e-6))


def _lowest_flutter(params: SectionParameters, values: np.ndarray, speeds: list[float | None]) -> tuple[float, float] | None:
    """``(omega_beta, U_F)`` of the lowest flutter speed: the sweep's lowest point, refined by
    bounded Brent between its neighbours (the 5 rad/s grid alone would decide it). None
    when nothing in the sweep flutters."""
    finite = [(v, i) for i, v in enumerate(speeds) if v is not None]
    if not finite:
        return None
    i = min(finite)[1]

    def speed(w: float) -> float:
        r = find_flutter(params.replace(omega_beta=w))
        return r.flutter_speed if r.flutter_speed is not None else np.inf

    lo, hi = values[max(i - 1, 0)], values[min(i + 1, len(values) - 1)]
    best = optimize.minimize_scalar(speed, bounds=(lo, hi), method="bounded", options={"xatol": 1e-3})
    return (float(best.x), float(best.fun)) if best.fun <= speeds[i] else (float(values[i]), float(speeds[i]))


def _flutter_results(params: SectionParameters) -> tuple[dict[str, Any], tuple[Any, ...]]:
    """Flutter (convention independent): the results for JSON, and the objects for the figures."""
    two = find_flutter(params, ModelOptions(dof=2))
    exact = flutter_exact_theodorsen(params, ModelOptions(dof=2), two)
    three = find_flutter(params)
    values = SWEEP["flutter_omega_beta"]
    sweep = flutter_sweep(params, "omega_beta", values)
    speeds = [r.flutter_speed for r in sweep]
    lowest = _lowest_flutter(params, values, speeds)
    results = {
        "two_dof": {"flutter_speed": two.flutter_speed, "flutter_frequency": two.flutter_frequency},
        "two_dof_exact_theodorsen": {"flutter_speed": exact.flutter_speed, "flutter_frequency": exact.flutter_frequency},
        "three_dof": {"flutter_speed": three.flutter_speed, "flutter_frequency": three.flutter_frequency},
        "sweep": {"omega_beta": values.tolist(), "flutter_speed": speeds},
        "lowest_flutter_omega_beta": None if lowest is None else lowest[0],
        "lowest_flutter_speed": None if lowest is None else lowest[1],
        "flutter_free_above_omega_beta": _flutter_free_above(params, values, speeds),
    }
    return results, (values, sweep, two, three)


def _checks(conventions: dict[str, Any]) -> list[dict[str, Any]]:
    checks = []
    for name, res in conventions.items():
        m = res["mft"]
        s = m["sigma_hy"]
        t0, t_peak = (working_key(get_convention(name), suffix) for suffix in ("0", "_peak"))
        spread = max(abs(s["impulse"] / s["lyapunov"] - 1), abs(s["frequency"] / s["lyapunov"] - 1))
        checks.append({"name": f"{name}: sigma_hy three ways agree to 1e-6", "passed": bool(spread <= 1e-6), "detail": f"largest relative difference {spread:.2e}"})
        for row in [{"omega_beta": f"{res['omega_beta']:g} (detail)", "mft_peak": m["peak"], "K": m["K"], "step": res["step"], t_peak: m[t_peak],
                     t0: m[t0]}] + res["omega_beta_sweep"]["rows"]:
            err = abs(row["mft_peak"] / row["K"] - 1)
            late = abs(row[t_peak] - row[t0])
            checks.append({
                "name": f"{name}, omega_beta = {row['omega_beta']}: FMU's MFT peak equals K at tau0",
                "passed": bool(err <= 0.005 and late <= row["step"]),
                "detail": f"peak/K - 1 = {err:.1e}, tau_peak - tau0 = {late:.2e}",
            })
        c = res["one_minus_cosine"]
        checks.append({
            "name": f"{name}: 1-cos peak per unit ||x'|| <= sigma_hy (eq 17)",
            "passed": bool(c["peak_per_unit_x_prime"] <= s["lyapunov"]),
            "detail": f"{c['peak_per_unit_x_prime']:.6g} <= {s['lyapunov']:.6g}",
        })
    return checks


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


# ------------------------------------------------------------------ the job
def run_paper(
    out: str | Path = "paper-results",
    conventions: tuple[str, ...] = ("consistent", "paper"),
    jobs: int | None = None,
    fmu: FmuChoice | None = None,
    params: SectionParameters | None = None,
    gust: GustParameters | None = None,
    progress: Callable[[str], None] | None = None,
    scheduler: str | None = None,
) -> dict[str, Any]:
    """Reproduce the paper's results; write figures, ``results.json`` and ``report.md``.

    Parameters
    ----------
    out : path
        Output folder (created).
    conventions : tuple of str
        Conventions to run (default both).
    jobs : int, optional
        Worker processes of the local Dask cluster (default: all cores).
    fmu : FmuChoice, optional
        The FMU (:mod:`gustfmu.fmu_provider`; default the build ``out/GustSection.fmu``), built
        if missing or stale; :attr:`~gustfmu.fmu_provider.FmuKind.NATIVE`: native FMUs exported
        into ``out/native/``, one per configuration.
    params, gust : optional
        Section and gust parameters (default: the paper's).
    progress : callable, optional
        Receives one line per finished step (default: print to stderr).
    scheduler : str, optional
        Run the tasks on the Dask cluster of this scheduler (``tcp://HOST:PORT``) instead
        of a local one; its workers must read the FMU at the same path.

    Returns
    -------
    dict
        What ``results.json`` holds; ``results["checks"]`` lists the self-checks.

    Notes
    -----
    ``out`` is a result folder (:func:`gustfmu.output_files.result_folder`): the run works
    in a staging folder inside it, starting from the FMU build and the native exports of
    an earlier run, and its files replace the earlier run's only when it has finished. An
    error or an interrupt leaves the earlier results as they were, never a mix of old and
    new, and files that the job did not write there are never touched.
    """
    with result_folder(out, "paper", expected=("report.md", "results.json"),
                       carry=("GustSection.fmu", "native")) as staging:
        return _run_paper_in(staging, Path(out), conventions, jobs, fmu, params, gust, progress, scheduler)


def _run_paper_in(
    out: Path,
    final: Path,
    conventions: tuple[str, ...],
    jobs: int | None,
    fmu: FmuChoice | None,
    params: SectionParameters | None,
    gust: GustParameters | None,
    progress: Callable[[str], None] | None,
    scheduler: str | None,
) -> dict[str, Any]:
    """:func:`run_paper`'s work in the folder ``out``; messages name the final folder."""
    # Here, not at the top: the workers import this module for its tasks, not matplotlib. Not
    # later: an interrupt that lands in an import comes out as a RuntimeError.
    from . import figures

    started = time.perf_counter()
    say = progress or (lambda line: print(line, file=sys.stderr, flush=True))
    params = SectionParameters() if params is None else params
    gust = GustParameters() if gust is None else gust
    for name in conventions:
        get_convention(name)
    choice = FmuChoice() if fmu is None else fmu
    fmus = section_fmus(choice, out / "GustSection.fmu", out / "native")

    def fmu_for(convention: str, p: SectionParameters) -> str:
        return str(fmus.section(p, get_convention(convention).model_options()))

    if fmus.per_configuration:
        say(f"native FMUs: one per configuration in {final / 'native'}")
    else:
        say(f"FMU ready: {final / 'GustSection.fmu' if choice.kind is FmuKind.BUILD else fmus.fmu}")

    if find_flutter(params, U_stop=params.U).status != "none":
        raise ValueError(
            f"`U` = {params.U:g} m/s is at or above the flutter speed of the section at omega_beta = "
            f"{params.omega_beta:g}: matched filter theory needs a stable section"
        )
    g_dict = gust.as_dict()
    results: dict[str, Any] = {name: {"omega_beta_sweep": {"rows": []}} for name in conventions}
    with dask_client(scheduler, jobs) as client:
        # the longest tasks first, then the main process's own work while the workers run
        tasks = [("detail", name, params) for name in conventions]
        futures = submit(client, _task, [(kind, fmu_for(name, p), name, p.as_dict(), g_dict, "h") for kind, name, p in tasks])
        flutter, (values, sweep, two, three) = _flutter_results(params)
        boundary = flutter["flutter_free_above_omega_beta"]
        grid = SWEEP["energy_omega_beta"]
        stable = grid[grid > boundary] if boundary is not None else grid[:0]
        energy = [("energy", name, params.replace(omega_beta=float(w))) for name in conventions for w in stable]
        futures += submit(client, _task, [(kind, fmu_for(name, p), name, p.as_dict(), g_dict, "h") for kind, name, p in energy])
        tasks += energy
        say(f"flutter: 2-DOF {two.describe()}; 3-DOF at omega_beta = {params.omega_beta:g}: {three.describe()}")
        figures.save(figures.plot_flutter_sweep("omega_beta", values, sweep, two.flutter_speed), out / "fig3a_flutter_speed.png")
        U = np.linspace(0.5, 1.25 * three.flutter_speed if three.flutter_speed else 400.0, 300)
        figures.save(figures.plot_modal_branches(modal_branches(params, U), three,
                                                 f"omega_beta = {params.omega_beta:g} rad/s"), out / "fig3b_modes.png")
        omega = np.geomspace(1.0, 300.0, 1500)
        for name in conventions:
            c = get_convention(name)
            H, GH = c.frequency_responses(params, gust, omega, c.model_options())
            title = f"Frequency responses, {name} convention (paper Fig. 4)"
            figures.save(figures.plot_frequency_response(omega, figures.gust_response_curves(H, GH), params.omega_h, title),
                         out / f"fig4_{name}.png")
        for done, (index, future) in enumerate(as_finished(futures), start=1):
            value = future.result()
            kind, name, p = tasks[index]
            if kind == "detail":
                results[name].update(value)
                say(f"[{done}/{len(tasks)}] {name}: MFT peak {value['mft']['peak']:.6g} (K {value['mft']['K']:.6g}), tuned n {value['one_minus_cosine']['n_tuned']:.4f}")
                _detail_figures(out, name, results[name])  # while the workers go on
            else:
                results[name]["omega_beta_sweep"]["rows"].append(value)
                say(f"[{done}/{len(tasks)}] {name}, omega_beta = {p.omega_beta:g}: MFT E_h {value['mft_energy']['h']:.4g}, 1-cos E_h {value['cos_energy']['h']:.4g}")

    for name in conventions:
        res = results[name]
        res["omega_beta"] = params.omega_beta
        rows = sorted(res["omega_beta_sweep"]["rows"], key=lambda r: r["omega_beta"])
        res["omega_beta_sweep"]["rows"] = rows
        sweep_w = np.array([r["omega_beta"] for r in rows])
        mft_e = {k: np.array([r["mft_energy"][k] for r in rows]) for k in ("h", "alpha", "beta")}
        cos_e = {k: np.array([r["cos_energy"][k] for r in rows]) for k in ("h", "alpha", "beta")}
        res["omega_beta_sweep"].update(
            {"omega_beta": sweep_w, "mft_energy": mft_e, "cos_energy": cos_e, "n_tuned": [r["n_tuned"] for r in rows]}
        )
        res["energy_ratio_h"] = res["mft"]["energy"]["h"] / res["one_minus_cosine"]["energy"]["h"]
        figures.save(figures.plot_energies(sweep_w, mft_e, cos_e, name), out / f"fig8_{name}.png")

    document = {
        "parameters": params.as_dict(),
        "gust": gust.as_dict(),
        "flutter": flutter,
        "conventions": results,
        "published": PUBLISHED,
        "checks": _checks(results),
        "units": document_units("paper", {"h": OUTPUT_INFO["h"][0]}),
    }
    document["elapsed_seconds"] = time.perf_counter() - started
    clean = _jsonable(document)
    write_output(out / "results.json", json.dumps(clean, indent=1))
    write_output(out / "report.md", _report(clean))
    say(f"wrote {final / 'report.md'}, {final / 'results.json'} and the figures in {document['elapsed_seconds']:.1f} s")
    return clean


def _detail_figures(out: Path, name: str, res: dict[str, Any]) -> None:
    """Figs 5, 6 and 7 of a convention from its detail task's results (whose time series they take)."""
    from . import figures
    unit = get_convention(name).time_unit
    s = res.pop("series")  # time series for the figures, not for results.json
    c = res["one_minus_cosine"]
    figures.save(figures.plot_one_minus_cosine_profile(s["cos_time"], s["cos_gust"], c["n_tuned"], unit, name),
                 out / f"fig5_{name}.png")
    figures.save(figures.plot_gradient_sweep(SWEEP["n"], np.array(c["n_sweep"]["peak"]), c["n_tuned"], c["peak"],
                                             "h [m]", name), out / f"fig6_{name}.png")
    figures.save(figures.plot_gust_responses(s["mft_time"], s["x"], s["w_g"], s["mft_response"], s["cos_time"],
                                             s["cos_gust"], s["cos_response"], res["mft"][working_key(get_convention(name), "0")],
                                             unit, "h [m]", name),
                 out / f"fig7_{name}.png")


def _fmt(value: Any, spec: str = ".4g") -> str:
    return "-" if value is None else format(value, spec)


def _report(doc: dict[str, Any]) -> str:
    conv = doc["conventions"]
    names = [n for n in ("paper", "consistent") if n in conv]
    f = doc["flutter"]
    pub = doc["published"]
    lines = ["# The paper's results, reproduced by gustfmu", "",
             "Every gust response below was computed by the GustSection FMU under fmpy. "
             "`paper` reads eqs (30), (36), (37), (45) as printed (prefilter at s = b p / U, "
             "energies over tau, printed gain and eq 30 sign); `consistent` uses physical time, "
             "a unit-intensity prefilter and the consistent sign of eq (30).", "",
             "## Published values beside both conventions", "",
             "| quantity | published | " + " | ".join(names) + " |", "|---|---|" + "---|" * len(names)]

    def row(label: str, published: str, values: list[str]) -> None:
        lines.append(f"| {label} | {published} | " + " | ".join(values) + " |")

    same = lambda v: [v] * len(names)  # noqa: E731 (flutter does not depend on the convention)
    row("2-DOF flutter speed [m/s]", _fmt(pub["flutter_speed_2dof"]), same(f"{f['two_dof']['flutter_speed']:.2f} (exact C(k): {f['two_dof_exact_theodorsen']['flutter_speed']:.2f})"))
    row("omega_beta of the lowest flutter speed [rad/s]", _fmt(pub["lowest_flutter_omega_beta"]),
        same(f"{_fmt(f['lowest_flutter_omega_beta'], '.2f')} (U_F {_fmt(f['lowest_flutter_speed'], '.2f')} m/s; refined "
             "between the 5 rad/s grid's points)"))
    U, wb = doc["parameters"]["U"], doc["parameters"]["omega_beta"]
    row(f"flutter-free at U = {U:g} m/s above omega_beta [rad/s]", _fmt(pub["flutter_free_above_omega_beta"]), same(_fmt(f["flutter_free_above_omega_beta"], ".2f")))
    row(f"MFT peak = K at omega_beta = {wb:g} [m]", _fmt(pub["mft_peak"]), [f"{conv[n]['mft']['peak']:.5g} (K {conv[n]['mft']['K']:.5g}, sigma_hy {conv[n]['mft']['sigma_hy']['lyapunov']:.5g})" for n in names])
    row("shift tau0", _fmt(pub["tau0"]), [f"{conv[n]['mft'][working_key(get_convention(n), '0')]:g} "
                                           f"{get_convention(n).time_unit}" for n in names])
    row("tuned gradient distance n [chords]", _fmt(pub["n_tuned"]), [f"{conv[n]['one_minus_cosine']['n_tuned']:.4f}" for n in names])
    row(f"MFT / 1-cos plunge energy at omega_beta = {wb:g}", "about 2", [f"{conv[n]['energy_ratio_h']:.3f}" for n in names])
    trends = []
    for n in names:
        e = conv[n]["omega_beta_sweep"]
        if len(e["omega_beta"]) > 1:
            lo, hi = e["omega_beta"][0], e["omega_beta"][-1]
            mft_change = e["mft_energy"]["h"][0] / e["mft_energy"]["h"][-1] - 1
            cos_change = e["cos_energy"]["h"][0] / e["cos_energy"]["h"][-1] - 1
            trends.append(f"MFT {mft_change:+.1%}, 1-cos {cos_change:+.1%} (omega_beta {lo:g} against {hi:g})")
        else:
            trends.append("-")
    row("plunge energy change from the top of the omega_beta sweep down to the flutter boundary",
        "MFT falls; 1-cos almost constant", trends)
    lines += ["", "## A fair comparison (eq 17 bounds responses to unit-energy excitations x)", "",
              "| | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for label, key in [("sigma_hy (the bound)", None), ("1-cos gust energy int w^2 (= R^2)", "gust_energy"),
                       ("its pre-image energy ||x'||^2 = int (G^-1 w)^2", "x_prime_energy"),
                       ("1-cos peak", "peak"), ("1-cos peak per unit ||x'||", "peak_per_unit_x_prime")]:
        vals = [_fmt(conv[n]["mft"]["sigma_hy"]["lyapunov"] if key is None else conv[n]["one_minus_cosine"][key], ".5g") for n in names]
        lines.append(f"| {label} | " + " | ".join(vals) + " |")
    if "consistent" in conv:
        m = conv["consistent"]["mft"]
        lines += ["", f"Under `consistent`, sigma_hy = A-bar sigma_g = {m['sigma_hy']['lyapunov']:.6g} m with the rational "
                  f"prefilter of eq (36); by quadrature against the exact spectrum of eq (35) it is "
                  f"{m['sigma_exact_spectrum']:.6g} m ({m['sigma_exact_spectrum'] / m['sigma_hy']['lyapunov'] - 1:+.1%}): the fit "
                  "falls off as omega^-2 where the spectrum falls as omega^-5/3, and has a third of it at the plunge frequency."]
    lines += ["", "## Self-checks", ""]
    for c in doc["checks"]:
        lines.append(f"- [{'x' if c['passed'] else ' '}] {c['name']}: {c['detail']}")
    lines += ["", f"Run time: {doc['elapsed_seconds']:.1f} s.", "",
              "Figures: fig3a_flutter_speed.png, fig3b_modes.png, fig4_*.png (frequency responses), fig5_*.png "
              "(1-cos profile), fig6_*.png (response against n), fig7_*.png (gusts and responses), fig8_*.png (energies).", ""]
    return "\n".join(lines)


def conventions_from_option(option: str) -> tuple[str, ...]:
    """``"both"`` or one convention name -> the tuple to run."""
    if option == "both":
        return ("consistent", "paper")
    if option not in CONVENTIONS:
        raise ValueError(f"`convention` = {option!r} is not known: it must be both, {', '.join(CONVENTIONS)}")
    return (option,)
