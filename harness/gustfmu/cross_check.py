"""The FMI cross-check tree of every FMU the project makes (``gustfmu cross-check -o DIR``).

The layout of the FMI cross-check repository::

    DIR/fmus/<FMI version>/<cs|me>/<platform>/gustfmu/<tool version>/<Model>/
        <Model>.fmu  <Model>_in.csv  <Model>_ref.csv  <Model>_ref.opt  README.md

with one co-simulation entry for the pythonfmu FMU (FMI 2.0, linux64), and a co-simulation
and a model-exchange entry for the native FMU (one FMU with both interfaces) in FMI 2.0
(linux64, win64) and FMI 3.0 (x86_64-linux, x86_64-windows). The co-simulation reference
files are the ones each FMU carries in ``documentation/`` (the contract's reference
experiment through the physics package's exact stepping); a model-exchange entry has the
same reference result for the same inputs, written with a step at every sample
(:func:`gustfmu_contract.crosscheck.reference_files`). The gust-load alleviation controller FMU
(``gustfmu design-gla`` at its defaults, exported as ``gustfmu export-controller`` does) has a
co-simulation entry in FMI 2.0 and 3.0 on each platform; its reference replays the section's
reference sensor histories (:func:`gustfmu_contract.crosscheck.controller_reference_files`).
"""

from __future__ import annotations

import tempfile
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from gustfmu_contract.crosscheck import controller_reference_files, reference_files
from gustfmu_physics.gla import design_lqg
from gustfmu_physics.model import build_model

from .fmu_build import MODEL_IDENTIFIER as PYTHON_MODEL, build_fmu
from .native_export import CONTROLLER_IDENTIFIER, MODEL_IDENTIFIER as NATIVE_MODEL, PLATFORMS, export_controller, export_native
from .output_files import ensure_folder, write_output

__all__ = ["CrossCheckEntry", "write_cross_check_tree"]

TOOL = "gustfmu"


@dataclass(frozen=True)
class CrossCheckEntry:
    """One FMU of the tree."""

    fmi_version: str
    platform: str
    model: str
    folder: Path
    interface: str = "cs"  # or "me"


_README = """# {model}: {title}

{about} {inputs}

FMI {fmi_version} {kind}, {platform}. {needs}

{reference} Made by {tool} {version}.
"""

_SECTION = {
    "about": """A typical airfoil section with a control surface in a vertical gust (plunge h, pitch alpha,
control surface beta), with Theodorsen aerodynamics through R.T. Jones' Wagner and the Kussner
lags, after "Worst-Case Gust-Response Analysis for Typical Airfoil Section with Control
Surface". Inputs: the gust velocity `w_G` [m/s] and the commanded control-surface angle
`beta_c` [rad].""",
    "reference": """Reference: a 1-cos gust of 1 m/s over 0.5 s from t = 0.1 s, then a 1-cos command of 0.02 rad
over 0.3 s from t = 1 s, sampled every 1 ms and each sample held to the next, computed by the
model's own exact stepping (held inputs, matrix exponential).""",
}

_CONTROLLER = {
    "about": """A linear gust-load alleviation controller (LQG, `gustfmu design-gla` at its defaults) for the
gustfmu typical section: `dx/dt = A x + B y`, `beta_c = C x + D y`. Its inputs `y` are the
section's sensor outputs of the same names and units; its output `beta_c` [rad] commands the
section's control surface.""",
    "inputs": "They are held over each communication step (the FMU does not interpolate inputs); "
              "`{model}_in.csv` holds the samples, each held from its time to the next.",
    "reference": """Reference: the sensor histories of the section's reference experiment (a 1-cos gust of 1 m/s
over 0.5 s from t = 0.1 s, then a 1-cos command of 0.02 rad over 0.3 s from t = 1 s, open
loop), sampled every 1 ms; `beta_c` from the controller's own exact stepping (held inputs,
matrix exponential).""",
}

_INPUTS = {
    "cs": "Both are held over each communication step (the FMU does not interpolate inputs); "
          "`{model}_in.csv` holds the samples, each held from its time to the next.",
    "me": "The FMU uses them as the importer gives them (continuous); `{model}_in.csv` holds each "
          "sample held to the next time by a step (two rows at each time).",
}

_NATIVE_NEEDS = "It needs no Python: C binaries for Linux and Windows, and their sources."


def _entry(out: Path, fmu: Path, fmi_version: str, platform: str, title: str, needs: str,
           interface: str = "cs", texts: Mapping[str, str] = _SECTION,
           references: Mapping[str, str] | None = None) -> CrossCheckEntry:
    """One entry; ``texts``: the README's ``about`` and ``reference`` paragraphs (and ``inputs``, default the
    section's for ``interface``); ``references``: the
    reference files by name (default: the section's, from the FMU's ``documentation/`` or, for
    model exchange, with a step at every sample)."""
    model = fmu.stem
    folder = out / "fmus" / fmi_version / interface / platform / TOOL / metadata.version("gustfmu") / model
    ensure_folder(folder)
    write_output(folder / f"{model}.fmu", fmu.read_bytes())
    if references is not None:
        files = {name: text.encode() for name, text in references.items()}
    elif interface == "cs":
        with zipfile.ZipFile(fmu) as z:
            files = {f"{model}{suffix}": z.read(f"documentation/{model}{suffix}")
                     for suffix in ("_in.csv", "_ref.csv", "_ref.opt")}
    else:  # the native FMU's configuration is the default one
        files = {name: text.encode() for name, text in reference_files(build_model(), model, stepped=True).items()}
    for name, data in files.items():
        write_output(folder / name, data)
    kind = {"cs": "co-simulation", "me": "model exchange"}[interface]
    write_output(folder / "README.md", _README.format(model=model, title=title, fmi_version=fmi_version,
                                                     platform=platform, needs=needs, tool=TOOL, kind=kind,
                                                     about=texts["about"], reference=texts["reference"],
                                                     inputs=texts.get("inputs", _INPUTS[interface]).format(model=model),
                                                     version=metadata.version("gustfmu")))
    return CrossCheckEntry(fmi_version, platform, model, folder, interface)


def write_cross_check_tree(out: str | Path, cache: Path | None = None) -> list[CrossCheckEntry]:
    """Build every FMU and write the cross-check tree under ``out``; returns its entries.

    Parameters
    ----------
    out : path
    cache : path, optional
        Where the native binaries are compiled (default ``~/.cache/gustfmu/native``).
    """
    out = Path(out)
    entries = []
    with tempfile.TemporaryDirectory(prefix="gustfmu_xc_") as tmp:
        tmp = Path(tmp)
        python_fmu = build_fmu(tmp / "python" / f"{PYTHON_MODEL}.fmu")
        entries.append(_entry(out, python_fmu, "2.0", "linux64", "the pythonfmu FMU",
                              "It needs Python 3.11 with numpy and scipy in the host's process."))
        controller = design_lqg().controller
        references = controller_reference_files(controller, CONTROLLER_IDENTIFIER, build_model())
        for version in (2, 3):
            fmu = export_native(out=tmp / f"native{version}" / f"{NATIVE_MODEL}.fmu", cache=cache, fmi_version=version)
            control = export_controller(controller, tmp / f"controller{version}" / f"{CONTROLLER_IDENTIFIER}.fmu", cache,
                                        version, summary="gustfmu design-gla at its defaults (the paper's section)")
            for platform in PLATFORMS.values():
                for interface in ("cs", "me"):
                    entries.append(_entry(out, fmu, f"{version}.0", platform.folders[version], "the native (C) FMU",
                                          _NATIVE_NEEDS, interface))
                entries.append(_entry(out, control, f"{version}.0", platform.folders[version],
                                      "a gust-load alleviation controller for the section", _NATIVE_NEEDS,
                                      texts=_CONTROLLER, references=references))
    return entries
