"""Export the section as a native FMU: C sources and a linux64 binary, no Python on the host.

The C code (``fmu_src/gustfmu_native/held_input_lti.c``) is a generic exact stepper
for a linear system with a held input; it holds no physics. At export time the
physics package computes the state space of the chosen configuration, and this
module writes it into the FMU as ``resources/lti_model.txt`` with the configuration's
parameters as constants. The binary, compiled with fmpy's CMake project (cmake and
gcc), depends only on the C source, so it is compiled once per source version and
cached; exporting another configuration only writes a new model file.

The native FMU has the same input and outputs (names, units, descriptions) as the
pythonfmu FMU. Its parameters are frozen: they are ``constant`` variables, stated in
the model description and the documentation page, and ``fmi2SetReal`` refuses them.
"""

from __future__ import annotations

import hashlib
import html
import os
import shutil
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.dom import minidom
from xml.etree.ElementTree import Element, SubElement, tostring

import numpy as np

import fmpy
import gustfmu_native
from gustfmu_physics.fmi_metadata import OPTION_INFO, fmu_start_values, unit_definitions_element
from gustfmu_physics.flutter import find_flutter
from gustfmu_physics.model import INPUT_INFO, OUTPUT_INFO, build_model
from gustfmu_physics.parameters import PARAMETER_INFO, ModelOptions, SectionParameters

__all__ = ["MODEL_IDENTIFIER", "DEFAULT_NATIVE_FMU", "native_binary", "export_native", "native_fmu_for"]

MODEL_IDENTIFIER = "GustSectionNative"
DEFAULT_NATIVE_FMU = Path("dist") / f"{MODEL_IDENTIFIER}.fmu"
#: fmpy's CMake project for source FMUs, with the FMI 2.0 headers the sources need.
_FMI_C_CODE = Path(fmpy.__file__).parent / "c-code"
_FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")


def _source_files() -> list[tuple[str, Path]]:
    """The FMU's ``sources/``: the C stepper and the FMI headers, as (name, path)."""
    return [(gustfmu_native.C_SOURCE.name, gustfmu_native.C_SOURCE)] + [(n, _FMI_C_CODE / n) for n in _FMI_HEADERS]


def _cache_dir() -> Path:
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return root / "gustfmu" / "native"


def _source_digest() -> str:
    h = hashlib.sha256()
    for _, path in _source_files():
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def native_binary(cache: Path | None = None) -> Path:
    """The compiled linux64 library of the generic stepper (built once per source version).

    Uses fmpy's CMake project for source FMUs (its settings, its CMakeLists.txt), with
    all warnings on; libm is linked explicitly (fmpy's CMake file does not). cmake's
    output is shown only when the build fails.
    """
    import subprocess

    from fmpy.build import create_cmake_settings

    cache = _cache_dir() if cache is None else Path(cache)
    target = cache / f"{MODEL_IDENTIFIER}-{_source_digest()}.so"
    if target.is_file():
        return target
    cache.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="gustfmu_native_") as tmp:
        unzipdir = Path(tmp) / "fmu"
        sources = unzipdir / "sources"
        sources.mkdir(parents=True)
        for name, path in _source_files():
            shutil.copy2(path, sources / name)
        (unzipdir / "modelDescription.xml").write_bytes(_model_description(_dummy_layout(), "{00000000-0000-0000-0000-000000000000}"))
        build = Path(tmp) / "build"
        build.mkdir()
        create_cmake_settings(unzipdir, build, all_warnings=True,
                              cmake_options={"CMAKE_C_STANDARD_LIBRARIES:STRING": "-lm"})
        for command in (["cmake", "-S", str(_FMI_C_CODE), "-B", str(build)],
                        ["cmake", "--build", str(build), "--target", "install", "--config", "Release"]):
            proc = subprocess.run(command, capture_output=True, text=True)
            if proc.returncode != 0:
                raise RuntimeError(f"building the native FMU failed ({' '.join(command)}):\n{proc.stdout}{proc.stderr}")
        fd, staged = tempfile.mkstemp(prefix=f".{target.name}.", dir=cache)
        os.close(fd)
        shutil.copy2(unzipdir / "binaries" / "linux64" / f"{MODEL_IDENTIFIER}.so", staged)
        os.replace(staged, target)  # atomic: concurrent exports agree on the result
    return target


def _frozen(params: SectionParameters, options: ModelOptions) -> tuple[dict[str, float], dict[str, bool]]:
    """The frozen values (those the pythonfmu FMU takes as parameters), split by type."""
    values = fmu_start_values(params, options)
    return ({k: v for k, v in values.items() if k not in OPTION_INFO},
            {k: bool(v) for k, v in values.items() if k in OPTION_INFO})


def _dummy_layout() -> tuple[dict[str, float], dict[str, bool], str]:
    reals, booleans = _frozen(SectionParameters(), ModelOptions())
    return reals, booleans, ""


def _model_description(layout: tuple[dict[str, float], dict[str, bool], str], guid: str) -> bytes:
    reals, booleans, summary = layout
    root = Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": MODEL_IDENTIFIER,
        "guid": guid,
        "description": "3-DOF typical section in a gust, native (C) export: a linear system with the input held over "
                       "each communication step, advanced exactly. FROZEN configuration: " + (summary or "-"),
        "generationTool": "gustfmu export-native",
        "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0",
    })
    cs = SubElement(root, "CoSimulation", {
        "modelIdentifier": MODEL_IDENTIFIER,
        "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "false",
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true",
    })
    files = SubElement(cs, "SourceFiles")
    SubElement(files, "File", {"name": gustfmu_native.C_SOURCE.name})
    root.append(unit_definitions_element())
    categories = SubElement(root, "LogCategories")
    for name, text in (("logStatusWarning", "warnings"), ("logStatusDiscard", "discarded steps"),
                       ("logStatusError", "errors"), ("logAll", "everything")):
        SubElement(categories, "Category", {"name": name, "description": text})
    SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stopTime": "10.0", "stepSize": "0.001"})
    variables = SubElement(root, "ModelVariables")

    def real(name: str, vr: int, attrs: dict[str, str], unit: str, text: str, start: float | None = None) -> None:
        sv = SubElement(variables, "ScalarVariable", {"name": name, "valueReference": str(vr), "description": text, **attrs})
        r = {"unit": unit}
        if start is not None:
            r["start"] = repr(float(start))
        SubElement(sv, "Real", r)

    (name, (unit, text)), = INPUT_INFO.items()
    real(name, 0, {"causality": "input", "variability": "continuous"}, unit, text, 0.0)
    for vr, (name, (unit, text)) in enumerate(OUTPUT_INFO.items(), start=1):
        real(name, vr, {"causality": "output", "variability": "continuous", "initial": "calculated"}, unit, text)
    base = 1 + len(OUTPUT_INFO)
    frozen = {"causality": "local", "variability": "constant", "initial": "exact"}
    for k, (name, value) in enumerate(reals.items()):
        unit, text = PARAMETER_INFO[name]
        real(name, base + k, frozen, unit, f"{text} (FROZEN at export: export again to change it)", value)
    for k, (name, value) in enumerate(booleans.items()):
        sv = SubElement(variables, "ScalarVariable", {
            "name": name, "valueReference": str(k), "description": f"{OPTION_INFO[name][1]} (FROZEN at export)", **frozen})
        SubElement(sv, "Boolean", {"start": "true" if value else "false"})
    structure = SubElement(root, "ModelStructure")
    outputs = SubElement(structure, "Outputs")
    initial = SubElement(structure, "InitialUnknowns")
    for index in range(2, 2 + len(OUTPUT_INFO)):  # 1-based indices of the outputs in ModelVariables
        SubElement(outputs, "Unknown", {"index": str(index)})
        SubElement(initial, "Unknown", {"index": str(index)})
    return minidom.parseString(tostring(root, "UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")


def _model_file(params: SectionParameters, options: ModelOptions, guid: str, warning: str) -> str:
    model = build_model(params, options)
    reals, booleans = _frozen(params, options)
    n, p = model.n_states, model.C.shape[0]
    energy_gain = np.diag(params.structural_stiffness_matrix())

    def numbers(values: np.ndarray) -> str:
        return " ".join(repr(float(v)) for v in np.ravel(values))

    lines = [
        "gustfmu-lti 1", f"guid {guid}", f"states {n}", f"outputs {p}", "quadratic 3",
        f"real_constants {len(reals)}", f"boolean_constants {len(booleans)}",
        "A", numbers(model.A), "B", numbers(model.B[:, 0]), "C", numbers(model.C), "D", numbers(model.D[:, 0]),
        "q", " ".join(f"{j} {repr(float(energy_gain[j]))}" for j in range(3)),
        "r", numbers(np.array(list(reals.values()))),
        "b", " ".join("1" if v else "0" for v in booleans.values()),
        f"warning {warning or '-'}",
    ]
    return "\n".join(lines) + "\n"


def _documentation(reals: dict[str, float], booleans: dict[str, bool], summary: str) -> str:
    rows = "\n".join(
        f"<tr><td><code>{name}</code></td><td>{html.escape(PARAMETER_INFO[name][0])}</td><td>{value:.10g}</td>"
        f"<td>{html.escape(PARAMETER_INFO[name][1])}</td></tr>" for name, value in reals.items()
    )
    rows += "\n" + "\n".join(f"<tr><td><code>{n}</code></td><td>Boolean</td><td>{str(v).lower()}</td><td>{html.escape(OPTION_INFO[n][1])}</td></tr>" for n, v in booleans.items())
    outputs = "\n".join(f"<tr><td><code>{n}</code></td><td>{html.escape(u)}</td><td>{html.escape(t)}</td></tr>" for n, (u, t) in {**INPUT_INFO, **OUTPUT_INFO}.items())
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{MODEL_IDENTIFIER}</title></head><body>
<h1>{MODEL_IDENTIFIER}</h1>
<p>The typical section with control surface in a vertical gust, exported by <code>gustfmu export-native</code>
as a native FMU: C sources and a linux64 binary that need only libc and libm, no Python on the host.
Input and outputs are those of the pythonfmu FMU <code>GustSection</code> (same names, units, descriptions,
sign conventions: h, w_G and lift positive down, alpha nose up, beta trailing edge down).</p>
<p>The C code is a generic stepper of a linear system with the input held over each communication step,
advanced exactly; the state space of the configuration below was computed by the gustfmu physics package
at export and is stored in <code>resources/lti_model.txt</code>. Variable communication steps, FMU state
get/set/serialise and reset work; a non-finite input makes the step return fmi2Discard and keeps the state.</p>
<h2>FROZEN configuration</h2>
<p>These are constants, not tunable parameters: to change one, export again
(<code>gustfmu export-native --set NAME=VALUE</code>). {html.escape(summary)}</p>
<table border="1"><tr><th>name</th><th>unit</th><th>value</th><th>description</th></tr>
{rows}
</table>
<h2>Input and outputs</h2>
<table border="1"><tr><th>name</th><th>unit</th><th>description</th></tr>
{outputs}
</table>
<h2>Building on another platform</h2>
<p><code>cc -shared -fPIC -O2 -Isources sources/{gustfmu_native.C_SOURCE.name} -o {MODEL_IDENTIFIER}.so -lm</code>
(the FMI 2.0 headers are in <code>sources/</code>).</p>
</body></html>
"""


def _summary(params: SectionParameters, options: ModelOptions) -> str:
    values = ", ".join(f"{k}={v:.6g}" for k, v in params.as_dict().items())
    return f"{values}; hinge_gust_moment={options.hinge_gust_moment}; gust_moment_sign={options.gust_moment_sign}"


def export_native(
    params: SectionParameters | None = None,
    options: ModelOptions | None = None,
    out: str | Path = DEFAULT_NATIVE_FMU,
    cache: Path | None = None,
) -> Path:
    """Write the native FMU of one configuration (atomically).

    Parameters
    ----------
    params : SectionParameters, optional
        Frozen into the FMU (default: the paper's).
    options : ModelOptions, optional
        3-DOF only; ``hinge_gust_moment`` and ``gust_moment_sign`` are frozen too.
    out : path
    cache : path, optional
        Where the compiled binary is kept (default ``~/.cache/gustfmu/native``).

    Returns
    -------
    Path
    """
    params = SectionParameters() if params is None else params
    options = ModelOptions() if options is None else options
    if options.dof != 3:
        raise ValueError("`dof` = 2 is not exported: the FMU's outputs include beta and M_beta")
    summary = _summary(params, options)
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "gustfmu-native:" + _source_digest() + ":" + summary)) + "}"
    flutter = find_flutter(params, U_stop=params.U) if params.U > 0.1 else None
    warning = ""
    if flutter is not None and flutter.status != "none":
        speed = "below 0.1 m/s" if flutter.flutter_speed is None else f"{flutter.flutter_speed:.6g} m/s"
        warning = f"airspeed U = {params.U:g} m/s is at or above the flutter speed {speed} of these parameters: the response will grow"
    binary = native_binary(cache)
    reals, booleans = _frozen(params, options)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, staged = tempfile.mkstemp(prefix=f".{out.name}.", dir=out.parent)
    os.close(fd)
    with zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", _model_description((reals, booleans, summary), guid))
        z.write(binary, f"binaries/linux64/{MODEL_IDENTIFIER}.so")
        for name, path in _source_files():
            z.write(path, f"sources/{name}")
        z.writestr("resources/lti_model.txt", _model_file(params, options, guid, warning))
        z.writestr("documentation/index.html", _documentation(reals, booleans, summary))
    os.replace(staged, out)
    return out


def native_fmu_for(params: SectionParameters, options: ModelOptions, folder: Path) -> Path:
    """The native FMU of a configuration in ``folder``, exported unless it is there already."""
    key = hashlib.sha256((_source_digest() + _summary(params, options)).encode()).hexdigest()[:16]
    path = Path(folder) / f"{MODEL_IDENTIFIER}-{key}.fmu"
    return path if path.is_file() else export_native(params, options, path)
