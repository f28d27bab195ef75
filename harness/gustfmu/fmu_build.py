"""Build ``dist/GustSection.fmu`` with pythonfmu from ``fmu_src/``.

The FMU bundles the physics package :mod:`gustfmu_physics` as it is (no second copy of
the physics) and the slave script of :mod:`gustfmu_slave`. The build

* adds a documentation page and a reference result in the FMI cross-check layout
  (``GustSection_in.csv``, ``GustSection_ref.csv``, ``GustSection_ref.opt``, computed by
  the physics package's own exact stepping), also written next to the FMU;
* replaces pythonfmu 0.7.0's linux64 binary by a patched copy that does not corrupt the
  heap at process exit (:mod:`gustfmu.pythonfmu_patch`);
* stamps the FMU with a hash of everything it is built from, so :func:`ensure_fmu`
  rebuilds it when it is missing or stale.

Same sources give the same ``modelDescription.xml`` apart from the GUID and the date.
"""

from __future__ import annotations

import hashlib
import html
import json
import os
import tempfile
import zipfile
from importlib import metadata
from pathlib import Path

import numpy as np

import gustfmu_physics
import gustfmu_slave
from gustfmu_physics.discrete_gust import one_minus_cosine
from gustfmu_physics.lti import HeldInputStepper
from gustfmu_physics.model import INPUT_INFO, OUTPUT_INFO, build_model
from gustfmu_physics.parameters import PARAMETER_INFO, SectionParameters

from . import pythonfmu_patch

__all__ = ["MODEL_IDENTIFIER", "DEFAULT_FMU", "source_digest", "build_fmu", "ensure_fmu", "reference_result"]

MODEL_IDENTIFIER = "GustSection"
DEFAULT_FMU = Path("dist") / f"{MODEL_IDENTIFIER}.fmu"
STAMP = "resources/gustfmu_build.json"

#: The reference experiment: a 1-cos gust of 1 m/s over 0.5 s, then free response.
REFERENCE = {"stop_time": 2.0, "step_size": 1e-3, "gust_start": 0.1, "gust_length": 0.5, "gust_peak": 1.0}


def _source_files() -> list[tuple[str, Path]]:
    physics = Path(gustfmu_physics.__file__).parent
    files = [(f"gustfmu_physics/{p.name}", p) for p in sorted(physics.glob("*.py"))]
    files.append((f"{MODEL_IDENTIFIER}.py", gustfmu_slave.SLAVE_SCRIPT))
    files.append(("build/fmu_build.py", Path(__file__)))
    files.append(("build/fmu_documentation.html", Path(__file__).with_name("fmu_documentation.html")))
    files.append(("build/pythonfmu_patch.py", Path(pythonfmu_patch.__file__)))
    return files


def source_digest() -> str:
    """SHA-256 of the FMU's sources, this builder and the pythonfmu version."""
    h = hashlib.sha256(f"pythonfmu {metadata.version('pythonfmu')}\n".encode())
    for name, path in _source_files():
        h.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def reference_result() -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """The reference experiment computed by the physics package's exact stepping.

    Returns ``(time, w_G, outputs)``: the input held from each time to the next, and the
    outputs (``h, alpha, beta, L, M_alpha, M_beta``) at each time, for the paper's
    parameters and the FMU's default options.
    """
    r = REFERENCE
    n = int(round(r["stop_time"] / r["step_size"]))
    t = np.arange(n + 1) * r["step_size"]
    w = one_minus_cosine(t - r["gust_start"], r["gust_length"], 0.5 * r["gust_peak"]).value
    model = build_model(SectionParameters())
    _, y = HeldInputStepper(model).simulate(w[:-1], r["step_size"])
    return t, w, dict(zip(model.output_names, y.T))


def _write_reference(folder: Path) -> list[Path]:
    t, w, outputs = reference_result()
    names = list(outputs)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / f"{MODEL_IDENTIFIER}_{s}" for s in ("in.csv", "ref.csv", "ref.opt")]
    np.savetxt(paths[0], np.column_stack([t, w]), delimiter=",", header="time,w_G", comments="", fmt="%.17g")
    np.savetxt(paths[1], np.column_stack([t] + [outputs[k] for k in names]), delimiter=",",
               header=",".join(["time"] + names), comments="", fmt="%.17g")
    paths[2].write_text(
        f"StartTime, 0.0\nStopTime, {REFERENCE['stop_time']}\nStepSize, {REFERENCE['step_size']}\nRelTol, 1e-10\n"
    )
    return paths


def _variable_rows() -> str:
    defaults = SectionParameters()
    rows = []
    for kind, info in (("input", INPUT_INFO), ("output", OUTPUT_INFO), ("parameter", PARAMETER_INFO)):
        for name, (unit, text) in info.items():
            start = f"{getattr(defaults, name):.6g}" if kind == "parameter" else ("0" if kind == "input" else "")
            rows.append(f"<tr><td><code>{name}</code></td><td>{kind}</td><td>{html.escape(unit)}</td>"
                        f"<td>{start}</td><td>{html.escape(text)}</td></tr>")
    return "\n".join(rows)


def _write_documentation(folder: Path) -> None:
    template = (Path(__file__).with_name("fmu_documentation.html")).read_text()
    page = template.replace("{{VARIABLES}}", _variable_rows())
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "index.html").write_text(page)
    _write_reference(folder)


def build_fmu(out: str | Path = DEFAULT_FMU) -> Path:
    """Build the FMU to ``out`` (written atomically) and the reference files beside it.

    Returns
    -------
    Path
        The FMU.
    """
    from pythonfmu.builder import FmuBuilder

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="gustfmu_build_") as tmp:
        tmp = Path(tmp)
        docs = tmp / "documentation"
        _write_documentation(docs)
        built = FmuBuilder.build_FMU(
            gustfmu_slave.SLAVE_SCRIPT,
            dest=tmp / "fmu",
            project_files=[Path(gustfmu_physics.__file__).parent],
            documentation_folder=docs,
            canGetAndSetFMUstate=True,
            canSerializeFMUstate=True,
        )
        staged = tmp / f"{MODEL_IDENTIFIER}.fmu"
        stamp = {"source_digest": source_digest(), "pythonfmu": metadata.version("pythonfmu")}
        with zipfile.ZipFile(built) as zin, zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == f"binaries/linux64/{MODEL_IDENTIFIER}.so":
                    data = pythonfmu_patch.patch_exit_destructor(data)
                zout.writestr(item.filename, data)
            zout.writestr(STAMP, json.dumps(stamp, indent=1))
        os.replace(staged, out)
    _write_reference(out.parent)
    return out


def built_digest(fmu: str | Path) -> str | None:
    """The source digest stamped into an FMU, or None if it has none (or is unreadable)."""
    try:
        with zipfile.ZipFile(fmu) as z:
            return json.loads(z.read(STAMP))["source_digest"]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def ensure_fmu(fmu: str | Path = DEFAULT_FMU) -> Path:
    """Return ``fmu``, building it first if it is missing or stale."""
    fmu = Path(fmu)
    if built_digest(fmu) != source_digest():
        build_fmu(fmu)
    return fmu
