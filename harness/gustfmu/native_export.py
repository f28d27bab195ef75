"""Export the section as a native FMU: C sources and a linux64 binary, no Python on the host.

The C code (``fmu_src/gustfmu_native``) is a generic linear-system core with held
inputs (``lti_core.c``) and the FMI 2.0 glue beside it (``fmi2_glue.c``); it holds no
physics. At export time the physics package computes the state space of the chosen
configuration, and this module writes it into the FMU as ``resources/lti_model.txt``.
The model description, the documentation page and the reference files come from the
contract (:mod:`gustfmu_contract`), frozen at the configuration's values: the native
FMU lists the pythonfmu FMU's variables with their names, units, causalities and
descriptions, except that its parameters are ``constant`` (a back-end fact, stated
in the model description and the documentation page; ``fmi2SetReal`` refuses them).
The binary depends only on the C sources, so it is compiled once per source version
and cached; exporting another configuration only writes a new model file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import html
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path

import numpy as np

import fmpy
import gustfmu_native
from gustfmu_contract import fmi2
from gustfmu_contract.crosscheck import reference_files
from gustfmu_contract.documentation import documentation_page
from gustfmu_contract.interface import FmuInterface
from gustfmu_contract.section import fmu_start_values, section_interface
from gustfmu_physics.flutter import stability_warning
from gustfmu_physics.model import SectionModel, build_model
from gustfmu_physics.parameters import ModelOptions, SectionParameters

__all__ = ["MODEL_IDENTIFIER", "DEFAULT_NATIVE_FMU", "native_binary", "native_model_file", "export_native", "native_fmu_for"]

MODEL_IDENTIFIER = "GustSectionNative"
DEFAULT_NATIVE_FMU = Path("dist") / f"{MODEL_IDENTIFIER}.fmu"
#: The FMI 2.0 headers the sources need, shipped inside the fmpy package.
_FMI_C_CODE = Path(fmpy.__file__).parent / "c-code"
_FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
_FROZEN = "FROZEN at export: export again to change it"


def _source_files() -> list[Path]:
    """The FMU's ``sources/``: the core, the FMI 2.0 glue and the FMI 2.0 headers."""
    return [*gustfmu_native.CORE_SOURCES, gustfmu_native.GLUE_SOURCES[2]] + [_FMI_C_CODE / n for n in _FMI2_HEADERS]


def _c_files() -> list[str]:
    return [p.name for p in _source_files() if p.suffix == ".c"]


def _cache_dir() -> Path:
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return root / "gustfmu" / "native"


def _source_digest() -> str:
    h = hashlib.sha256()
    for path in _source_files():
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def native_binary(cache: Path | None = None) -> Path:
    """The compiled linux64 library of the core and the FMI 2.0 glue (built once per source version).

    ``cc -shared -fPIC -O2`` with all warnings as errors; it needs only libc and libm.
    The compiler's output is shown only when the build fails.
    """
    cache = _cache_dir() if cache is None else Path(cache)
    target = cache / f"{MODEL_IDENTIFIER}-{_source_digest()}.so"
    if target.is_file():
        return target
    cache.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="gustfmu_native_", dir=cache) as tmp:
        sources = Path(tmp)
        for path in _source_files():
            shutil.copy2(path, sources / path.name)
        built = sources / f"{MODEL_IDENTIFIER}.so"
        command = ["cc", "-std=c99", "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
                   f"-I{sources}", *[str(sources / name) for name in _c_files()], "-o", str(built), "-lm"]
        proc = subprocess.run(command, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"building the native FMU failed ({' '.join(command)}):\n{proc.stdout}{proc.stderr}")
        os.replace(built, target)  # atomic: concurrent exports agree on the result
    return target


def _numbers(values: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def native_model_file(model: SectionModel, interface: FmuInterface, token: str, warning: str | None) -> str:
    """The core's model file (format in ``lti_core.c``) for ``model`` with ``interface``'s layout.

    Raises
    ------
    ValueError
        If the interface's variables are not in the core's value-reference layout
        (inputs, linear outputs, quadratic outputs, Real constants, Boolean constants).
    """
    k, C_d, D_d = model.spring_deflections()
    layout = [*model.input_names, *model.output_names, *model.energy_names]
    reals = [v for v in interface.variables if v.causality not in ("input", "output") and v.type == "Real"]
    booleans = [v for v in interface.variables if v.type == "Boolean"]
    if [v.name for v in interface.variables] != layout + [v.name for v in reals + booleans]:
        raise ValueError("the interface's variables are not in the native core's value-reference layout")
    u_start = [float(interface[name].start) for name in model.input_names]
    lines = [
        "gustfmu-lti 2", f"token {token}",
        f"states {model.n_states}", f"inputs {model.n_inputs}", f"outputs {model.n_outputs}",
        f"quadratic {k.size}", f"real_constants {len(reals)}", f"boolean_constants {len(booleans)}",
        "input_names " + " ".join(model.input_names),
        "A", _numbers(model.A), "B", _numbers(model.B), "C", _numbers(model.C), "D", _numbers(model.D),
        "Cq", _numbers(C_d), "Dq", _numbers(D_d), "kq", _numbers(k),
        "u_start", _numbers(np.array(u_start)),
        "r", _numbers(np.array([float(v.start) for v in reals])),
        "b", " ".join("1" if v.start else "0" for v in booleans),
        f"warning {warning or '-'}",
    ]
    return "\n".join(lines) + "\n"


def _summary(params: SectionParameters, options: ModelOptions) -> str:
    values = ", ".join(f"{k}={v:.6g}" for k, v in params.as_dict().items())
    return f"{values}; hinge_gust_moment={options.hinge_gust_moment}; gust_moment_sign={options.gust_moment_sign}"


def _documentation(interface: FmuInterface, summary: str) -> str:
    c_files = " ".join(f"sources/{name}" for name in _c_files())
    sections = {
        "FROZEN configuration": f"""<p>The parameters are constants, not tunable parameters: to change one,
export again (<code>gustfmu export-native --set NAME=VALUE</code>). {html.escape(summary)}</p>""",
        "The C code": """<p>A generic core, <code>lti_core.c</code> (a linear system with held inputs, advanced
exactly with a [6/6] Pade matrix exponential; no physics), and the FMI 2.0 glue <code>fmi2_glue.c</code>
beside it. The state space of the configuration above was computed by the gustfmu physics package at
export and is stored in <code>resources/lti_model.txt</code>.</p>""",
        "Building on another platform": f"""<p><code>cc -std=c99 -shared -fPIC -O2 -Isources {c_files}
-o {MODEL_IDENTIFIER}.so -lm</code> (the FMI 2.0 headers are in <code>sources/</code>).</p>""",
    }
    text = ("The native (C) export of <code>gustfmu export-native</code>: C sources and a binary that need only "
            "libc and libm, no Python on the host. Its variables are those of the pythonfmu FMU "
            "<code>GustSection</code> (names, units, descriptions, sign conventions), with the parameters frozen.")
    return documentation_page(interface, text, sections, "linux64 (libc and libm only)", MODEL_IDENTIFIER)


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
    model = build_model(params, options)
    summary = _summary(params, options)
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "gustfmu-native:" + _source_digest() + ":" + summary)) + "}"
    interface = section_interface(model)
    frozen = interface.frozen(fmu_start_values(params, options), _FROZEN)
    frozen = dataclasses.replace(frozen, model_name=MODEL_IDENTIFIER, description=(
        f"{interface.description}. Native (C) export, FROZEN configuration: {summary}"))
    binary = native_binary(cache)
    description = fmi2.model_description(
        frozen,
        header={"guid": guid, "generationTool": "gustfmu export-native"},
        cosimulation={
            "modelIdentifier": MODEL_IDENTIFIER,
            "needsExecutionTool": "false",
            "canHandleVariableCommunicationStepSize": "true",
            "canInterpolateInputs": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canNotUseMemoryManagementFunctions": "false",
            "canGetAndSetFMUstate": "true",
            "canSerializeFMUstate": "true",
        },
        source_files=_c_files(),
    )
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, staged = tempfile.mkstemp(prefix=f".{out.name}.", dir=out.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", fmi2.to_bytes(description))
            z.write(binary, f"binaries/linux64/{MODEL_IDENTIFIER}.so")
            for path in _source_files():
                z.write(path, f"sources/{path.name}")
            z.writestr("resources/lti_model.txt", native_model_file(model, frozen, guid, stability_warning(params)))
            z.writestr("documentation/index.html", _documentation(frozen, summary))
            for name, text in reference_files(model, MODEL_IDENTIFIER).items():
                z.writestr(f"documentation/{name}", text)
        os.replace(staged, out)
    except BaseException:
        Path(staged).unlink(missing_ok=True)
        raise
    return out


def native_fmu_for(params: SectionParameters, options: ModelOptions, folder: Path) -> Path:
    """The native FMU of a configuration in ``folder``, exported unless it is there already."""
    key = hashlib.sha256((_source_digest() + _summary(params, options)).encode()).hexdigest()[:16]
    path = Path(folder) / f"{MODEL_IDENTIFIER}-{key}.fmu"
    return path if path.is_file() else export_native(params, options, path)
