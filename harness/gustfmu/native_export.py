"""Export the section as a native FMU (FMI 2.0 or 3.0): C sources and binaries, no Python on the host.

Each FMU offers co-simulation, model exchange or both (``interface``: ``cs``, ``me``,
``both``, the default), and exact directional derivatives in either.

The C code (``fmu_src/gustfmu_native``) is a generic piecewise-linear core
(``lti_core.c``), the instance lifecycle FMI 2.0 and 3.0 share (``fmi_instance.c``)
and the FMI glue beside it (``fmi2_glue.c``, ``fmi3_glue.c``); it holds no physics. At export time the physics package computes the state space of
the chosen configuration (with freeplay, the three regimes of
:class:`gustfmu_physics.freeplay.FreeplayStepper`), and this module writes it into the FMU as
``resources/lti_model.txt`` through :func:`gustfmu_native.model_file.model_file`. The model description, the documentation page and the
reference files come from the contract (:mod:`gustfmu_contract`), frozen at the
configuration's values: the native FMU lists the pythonfmu FMU's variables with their
names, units, causalities and descriptions, except that its parameters are
``constant`` (a back-end fact, stated in the model description and the documentation
page; setting them is refused).

Every FMU carries a Linux binary and, cross-compiled with Debian's MinGW-w64, a Windows
DLL that links its C runtime statically and imports only ``KERNEL32.dll`` and
``msvcrt.dll``. The binaries depend only on the C sources, so each is compiled once per
source version and cached; exporting another configuration only writes a new model file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import html
import math
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import fmpy
import gustfmu_native
import gustfmu_physics
from gustfmu_contract import fmi2, fmi3
from gustfmu_contract.crosscheck import reference_files
from gustfmu_contract.controller import CONTROLLER_TEXT, controller_interface
from gustfmu_contract.documentation import SECTION_TEXT, documentation_page
from gustfmu_contract.interface import FmuInterface
from gustfmu_contract.section import FREEPLAY, fmu_start_values, section_interface
from gustfmu_native.model_file import Region, Switching, model_file
from gustfmu_physics.dof import FLAP, check_complete
from gustfmu_physics.flutter import stability_warning
from gustfmu_physics.freeplay import FreeplayStepper
from gustfmu_physics.lti import StateSpace
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import ModelOptions, SectionParameters, check_limit

from .output_files import staged_output

__all__ = [
    "MODEL_IDENTIFIER", "DEFAULT_NATIVE_FMUS", "FMI_VERSIONS", "INTERFACES", "PLATFORMS", "Platform", "native_binary",
    "native_model_file", "export_native", "export_controller", "native_fmu_for", "CONTROLLER_IDENTIFIER", "source_digest",
    "FREEPLAY_REGIMES",
]

MODEL_IDENTIFIER = "GustSectionNative"
#: The freeplay FMU's regions of the core, in the order of the hinge deflection: the regimes of
#: :class:`gustfmu_physics.freeplay.FreeplayStepper` below the band, in it, above it.
FREEPLAY_REGIMES = (-1, 0, 1)
#: The model identifier of controller FMUs (:func:`export_controller`).
CONTROLLER_IDENTIFIER = "GustController"
#: Where :func:`export_native` writes by default, by FMI version: one name each, so that an FMI 3.0
#: export does not replace the FMI 2.0 one.
DEFAULT_NATIVE_FMUS: dict[int, Path] = {2: Path("dist") / f"{MODEL_IDENTIFIER}.fmu",
                                        3: Path("dist") / f"{MODEL_IDENTIFIER}-fmi3.fmu"}
FMI_VERSIONS = (2, 3)
#: The FMI interfaces an export offers: co-simulation, model exchange, or both in one FMU.
INTERFACES = ("cs", "me", "both")
#: The FMI headers the sources need, shipped inside the fmpy package.
_FMI_C_CODE = Path(fmpy.__file__).parent / "c-code"
_FMI_HEADERS = {
    2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
    3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"),
}
_FROZEN = "FROZEN at export: export again to change it"


@dataclass(frozen=True)
class Platform:
    """A binary platform: its folder names in FMI 2.0 and 3.0, the library suffix, the compiler."""

    name: str
    folders: dict[int, str]
    suffix: str
    compiler: tuple[str, ...]
    package: str  # the Debian package of the compiler, for the error message


#: The platforms every native FMU has a binary for.
PLATFORMS: dict[str, Platform] = {
    "linux": Platform("linux", {2: "linux64", 3: "x86_64-linux"}, ".so", ("cc", "-fPIC"), "gcc"),
    # MinGW-w64: the C runtime linked statically where it can be (libgcc), ANSI stdio so that
    # messages print NaN as on Linux; the DLL imports KERNEL32.dll and msvcrt.dll only
    "windows": Platform("windows", {2: "win64", 3: "x86_64-windows"}, ".dll",
                        ("x86_64-w64-mingw32-gcc", "-static-libgcc", "-D__USE_MINGW_ANSI_STDIO=1"),
                        "gcc-mingw-w64-x86-64-win32"),
}


def _source_files(fmi_version: int) -> list[Path]:
    """The FMU's ``sources/``: the core, the glue of ``fmi_version`` and its FMI headers."""
    return ([*gustfmu_native.CORE_SOURCES, *gustfmu_native.GLUE_SOURCES[fmi_version]]
            + [_FMI_C_CODE / n for n in _FMI_HEADERS[fmi_version]])


def _c_files(fmi_version: int) -> list[str]:
    return [p.name for p in _source_files(fmi_version) if p.suffix == ".c"]


def _cache_dir() -> Path:
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return root / "gustfmu" / "native"


def source_digest(fmi_version: int) -> str:
    """A digest of the native FMU's C sources for ``fmi_version`` (the key of every native cache)."""
    h = hashlib.sha256(f"fmi{fmi_version}".encode())
    for path in _source_files(fmi_version):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def compile_command(platform: Platform, sources: Path, c_files: list[str], target: Path) -> list[str]:
    """The compiler call that builds ``target`` from ``c_files`` in the folder ``sources``."""
    return [*platform.compiler, "-std=c99", "-shared", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
            f"-I{sources}", *[str(sources / name) for name in c_files], "-o", str(target), "-lm"]


def native_binary(fmi_version: int = 2, platform: str = "linux", cache: Path | None = None) -> Path:
    """The compiled library of the core and the glue of ``fmi_version`` for ``platform``.

    Built once per source version and cached, with all warnings as errors. The
    compiler's output is shown only when the build fails.

    Raises
    ------
    RuntimeError
        If the compiler is missing (the message names its Debian package) or fails.
    """
    target_platform = PLATFORMS[platform]
    cache = _cache_dir() if cache is None else Path(cache)
    target = cache / f"{MODEL_IDENTIFIER}-fmi{fmi_version}-{platform}-{source_digest(fmi_version)}{target_platform.suffix}"
    if target.is_file():
        return target
    if shutil.which(target_platform.compiler[0]) is None:
        raise RuntimeError(f"the {platform} binary needs the compiler {target_platform.compiler[0]} "
                           f"(Debian package {target_platform.package}); it is not on PATH")
    cache.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="gustfmu_native_", dir=cache) as tmp:
        sources = Path(tmp)
        for path in _source_files(fmi_version):
            shutil.copy2(path, sources / path.name)
        built = sources / f"{MODEL_IDENTIFIER}{target_platform.suffix}"
        command = compile_command(target_platform, sources, _c_files(fmi_version), built)
        proc = subprocess.run(command, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"building the native FMU failed ({' '.join(command)}):\n{proc.stdout}{proc.stderr}")
        os.replace(built, target)  # atomic: concurrent exports agree on the result
    return target


def native_model_file(
    system: StateSpace,
    interface: FmuInterface,
    token: str,
    warning: str | None,
    quadratic: tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray] | None = None,
    freeplay: FreeplayStepper | None = None,
) -> str:
    """The core's model file (:func:`gustfmu_native.model_file.model_file`) for ``system`` with
    ``interface``'s layout.

    Parameters
    ----------
    system : StateSpace
        The linear part. The core needs at least one state: a static gain gets one inert
        state (``A = B = C = 0``), which changes no output. The file holds a balanced
        realisation (the section's ``||A dt||`` drops 40-fold, an LQG controller's 600-fold,
        and the FMUs then agree with the physics package's stepping to 1e-11 instead of 1e-9
        over 10^4 steps).
    interface : FmuInterface
        Frozen (no parameters left). With continuous states (model exchange), they are
        ``system``'s, in its order, and the core shows them unbalanced.
    token : str
    warning : str or None
        Logged at initialisation.
    quadratic : (names, k, C_d, D_d), optional
        Quadratic outputs ``k_i (C_d x + D_d u)_i^2 / 2`` (the section's strain energies).
    freeplay : FreeplayStepper, optional
        The section ``system`` with hinge freeplay: three regions of the hinge spring's
        deflection (below the band, in it, above it), each regime of the stepper an affine
        system; the hinge's strain energy is ``K_beta dz(d)^2 / 2`` (none in the band).

    Raises
    ------
    ValueError
        If the interface's variables are not in the native core's value-reference layout
        (inputs, linear outputs, quadratic outputs, constants, then the states and their
        derivatives, if any), or freeplay is asked for with model exchange.
    """
    names, k, C_d, D_d = quadratic or ((), np.zeros(0), np.zeros((0, system.n_states)), np.zeros((0, system.n_inputs)))
    state_variables = [v.name for v in interface.states] + [v.name for v in interface.derivatives]
    if state_variables and len(interface.states) != system.n_states:
        raise ValueError(f"the interface has {len(interface.states)} states, the system {system.n_states}")
    if state_variables and freeplay is not None:
        raise ValueError("the native freeplay FMU is co-simulation only: it has no event indicators for its switches")
    A, B, C = system.A, system.B, system.C
    if system.n_states == 0:
        A, B, C = np.zeros((1, 1)), np.zeros((1, system.n_inputs)), np.zeros((system.n_outputs, 1))
        C_d = np.zeros((len(names), 1))
    layout = [*system.input_names, *system.output_names, *names]
    constants = [v for v in interface.variables if v.causality not in ("input", "output")
                 and v.name not in state_variables]
    if [v.name for v in interface.variables] != layout + [v.name for v in constants] + state_variables:
        raise ValueError("the interface's variables are not in the native core's value-reference layout")
    values = [bool(v.start) if v.type == "Boolean" else float(v.start) for v in constants]
    u_start = [float(interface[name].start) for name in system.input_names]
    linear = Region(A, B, C, system.D, Cq=C_d, Dq=D_d, kq=k)
    if freeplay is None:
        return model_file(token, system.input_names, [linear], u_start, values, len(interface.states), warning)
    regions, switching = _freeplay_regions(freeplay, linear, names.index(FLAP.energy))
    return model_file(token, system.input_names, regions, u_start, values, 0, warning, switching)


def _freeplay_regions(freeplay: FreeplayStepper, linear: Region, hinge: int) -> tuple[list[Region], Switching]:
    """The stepper's regimes as the core's regions, in the order of the deflection: below the
    band (-1), in it (0), above it (+1) (:data:`FREEPLAY_REGIMES`); the hinge energy ``hinge`` acts
    on the excess only."""
    m = freeplay.model.n_inputs
    regions = []
    for r in FREEPLAY_REGIMES:
        regime = freeplay.regimes[r]
        q0, kq = np.zeros(linear.kq.size), np.array(linear.kq, dtype=float)
        q0[hinge] = -r * freeplay.delta
        kq[hinge] = kq[hinge] if r else 0.0
        regions.append(Region(regime.A, regime.B[:, :m], regime.C, regime.D[:, :m], e=regime.B[:, m],
                              y0=regime.D[:, m], Cq=linear.Cq, Dq=linear.Dq, q0=q0, kq=kq))
    return regions, Switching(freeplay.c, freeplay.du, (-freeplay.delta, freeplay.delta))


def _configuration_digest(params: SectionParameters, options: ModelOptions, beta_freeplay: float = 0.0) -> str:
    """What a native FMU is made of: every parameter to the last bit, the options, the freeplay, and
    the physics package's sources (which compute its matrices); a cached export is reused only on equality."""
    configuration = (sorted(params.as_dict().items()), options) + ((beta_freeplay,) if beta_freeplay else ())
    h = hashlib.sha256(repr(configuration).encode())
    for path in sorted(Path(gustfmu_physics.__file__).parent.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:16]


def _summary(params: SectionParameters, options: ModelOptions, beta_freeplay: float = 0.0) -> str:
    values = ", ".join(f"{k}={v:.6g}" for k, v in params.as_dict().items())
    text = f"{values}; hinge_gust_moment={options.hinge_gust_moment}; gust_moment_sign={options.gust_moment_sign}"
    return text + (f"; beta_freeplay={beta_freeplay:.6g}" if beta_freeplay else "")


_INTERFACE_NAMES = {"cs": "co-simulation", "me": "model exchange", "both": "model exchange and co-simulation"}


def _documentation(interface: FmuInterface, identifier: str, summary: str, frozen_text: str, fmi_version: int,
                   platforms: tuple[str, ...], model_text: tuple[str, str], interfaces: str) -> str:
    c_files = " ".join(f"sources/{name}" for name in _c_files(fmi_version))
    derivative = "fmi2GetDirectionalDerivative" if fmi_version == 2 else \
        "fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative"
    sections = {
        "FROZEN configuration": f"<p>{frozen_text} {html.escape(summary)}</p>",
        "The C code": f"""<p>A generic core, <code>lti_core.c</code> (a piecewise-linear system, regions of one
switching function, advanced exactly for held inputs with a [6/6] Pade matrix exponential and each switch located on
the exact solution, or differentiated for the host's integrator; no physics, no FMI),
the instance lifecycle FMI 2.0 and 3.0 share, <code>fmi_instance.c</code> (one table of the modes every FMI
function is allowed in; with <code>live_instances.c</code>, a second free of an instance is ignored), and the FMI {fmi_version}.0 glue <code>{gustfmu_native.GLUE_SOURCES[fmi_version][0].name}</code>{
' (with <code>fmi2_strings.c</code>: the resources URI, the logger format strings)' if fmi_version == 2 else ''}
beside them. The state space of the configuration above was computed by the gustfmu physics package at export and
is stored in <code>resources/lti_model.txt</code>.</p>""",
        "Interfaces": f"""<p>{_INTERFACE_NAMES[interfaces].capitalize()}.{
" Model exchange: the continuous states <code>x.*</code> and their derivatives <code>der(x.*)</code> are "
"variables; the inputs are used as the host gives them at each evaluation (continuous, not held); the FMU has no "
"events." if interfaces != "cs" else ""}{
" Co-simulation: the inputs are held over each communication step and the state advanced exactly for them."
if interfaces != "me" else ""} {derivative} give the exact partial derivatives of the outputs{
" and state derivatives with respect to the inputs and states" if interfaces != "cs" else
" with respect to the inputs"} (the matrices A, B, C, D; a strain energy's gradient at the current point).</p>""",
        "Building on another platform": f"""<p><code>cc -std=c99 -shared -fPIC -O2 -Isources {c_files}
-o {identifier}.so -lm</code> (the FMI {fmi_version}.0 headers are in <code>sources/</code>{
", which also holds <code>buildDescription.xml</code>" if fmi_version == 3 else ""}).</p>""",
    }
    listed = {"linux": "Linux x86_64 (needs libc and libm only)",
              "windows": "Windows x86_64 (a MinGW-w64 DLL importing only KERNEL32.dll and msvcrt.dll)"}
    where = "; ".join(f"<code>binaries/{PLATFORMS[p].folders[fmi_version]}</code>: {listed[p]}" for p in platforms)
    text = (f"A native (C) FMU of gustfmu, FMI {fmi_version}.0 {_INTERFACE_NAMES[interfaces]}: C sources and "
            "binaries that need only the C runtime, no Python on the host.")
    return documentation_page(interface, text, sections, where, identifier, model_text)


_COMMON = {"needsExecutionTool": "false", "canBeInstantiatedOnlyOncePerProcess": "false"}
#: The attributes of CoSimulation and ModelExchange, by FMI version.
_CAPABILITIES = {
    2: {"cs": {**_COMMON, "canHandleVariableCommunicationStepSize": "true", "canInterpolateInputs": "false",
               "canNotUseMemoryManagementFunctions": "false", "canGetAndSetFMUstate": "true",
               "canSerializeFMUstate": "true", "providesDirectionalDerivative": "true"},
        "me": {**_COMMON, "completedIntegratorStepNotNeeded": "true", "canNotUseMemoryManagementFunctions": "false",
               "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true", "providesDirectionalDerivative": "true"}},
    3: {"cs": {**_COMMON, "canHandleVariableCommunicationStepSize": "true", "canGetAndSetFMUState": "true",
               "canSerializeFMUState": "true", "providesDirectionalDerivatives": "true",
               "providesAdjointDerivatives": "true", "providesIntermediateUpdate": "false",
               "canReturnEarlyAfterIntermediateUpdate": "false", "hasEventMode": "false"},
        "me": {**_COMMON, "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
               "providesDirectionalDerivatives": "true", "providesAdjointDerivatives": "true",
               "needsCompletedIntegratorStep": "false", "providesEvaluateDiscreteStates": "false"}},
}


def _check_target(fmi_version: int, platforms: tuple[str, ...], interfaces: str = "cs") -> None:
    if fmi_version not in FMI_VERSIONS:
        raise ValueError(f"`fmi_version` = {fmi_version!r} is not allowed: it must be 2 or 3")
    if interfaces not in INTERFACES:
        raise ValueError(f"`interface` = {interfaces!r} is not allowed: it must be one of {', '.join(INTERFACES)}")
    unknown = [p for p in platforms if p not in PLATFORMS]
    if unknown or not platforms:
        raise ValueError(f"`platforms` = {platforms!r}: each must be one of {', '.join(PLATFORMS)}, at least one")


def _token(kind: str, fmi_version: int, digest: str) -> str:
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"gustfmu-{kind}:{source_digest(fmi_version)}:{digest}")) + "}"


def _write_fmu(out: Path, interface: FmuInterface, token: str, model_file: str, page: str, fmi_version: int,
               platforms: tuple[str, ...], cache: Path | None, documents: dict[str, str], interfaces: str = "cs") -> Path:
    """Write a native FMU (atomically): the model description of ``interface`` for ``interfaces``
    (``cs``, ``me``, ``both``), the binaries and sources of the core, the model file, the
    documentation page and ``documents``."""
    identifier = interface.model_name
    binaries = {p: native_binary(fmi_version, p, cache) for p in platforms}
    offered = {kind: {"modelIdentifier": identifier, **_CAPABILITIES[fmi_version][kind]}
               if interfaces in (kind, "both") else None for kind in ("cs", "me")}
    tool = "gustfmu " + ("export-native" if identifier == MODEL_IDENTIFIER else "export-controller")
    if fmi_version == 2:
        description = fmi2.model_description(interface, {"guid": token, "generationTool": tool}, offered["cs"],
                                             source_files=_c_files(2), model_exchange=offered["me"])
    else:
        description = fmi3.model_description(interface, {"instantiationToken": token, "generationTool": tool},
                                             offered["cs"], model_exchange=offered["me"])
    with staged_output(out) as staged:
        with zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", fmi2.to_bytes(description))
            for platform, binary in binaries.items():
                target = PLATFORMS[platform]
                z.write(binary, f"binaries/{target.folders[fmi_version]}/{identifier}{target.suffix}")
            for path in _source_files(fmi_version):
                z.write(path, f"sources/{path.name}")
            if fmi_version == 3:
                z.writestr("sources/buildDescription.xml",
                           fmi2.to_bytes(fmi3.build_description(identifier, _c_files(3))))
            z.writestr("resources/lti_model.txt", model_file)
            z.writestr("documentation/index.html", page)
            for name, text in documents.items():
                z.writestr(f"documentation/{name}", text)
    return out


def export_native(
    params: SectionParameters | None = None,
    options: ModelOptions | None = None,
    out: str | Path | None = None,
    cache: Path | None = None,
    fmi_version: int = 2,
    platforms: tuple[str, ...] = tuple(PLATFORMS),
    interface: str | None = None,
    beta_freeplay: float = 0.0,
) -> Path:
    """Write the native FMU of one configuration of the section (atomically).

    Parameters
    ----------
    params : SectionParameters, optional
        Frozen into the FMU (default: the paper's).
    options : ModelOptions, optional
        3-DOF only; ``hinge_gust_moment`` and ``gust_moment_sign`` are frozen too.
    out : path, optional
        Default :data:`DEFAULT_NATIVE_FMUS` of ``fmi_version``.
    cache : path, optional
        Where the compiled binaries are kept (default ``~/.cache/gustfmu/native``).
    fmi_version : {2, 3}
    platforms : tuple of str
        Keys of :data:`PLATFORMS` to ship binaries for (default all: Linux and Windows).
    interface : {"both", "cs", "me"}, optional
        The FMI interfaces of :data:`INTERFACES`: model exchange adds the continuous
        states and their derivatives to the variables (after every other one). Default
        ``both``, and ``cs`` with freeplay (the only one it offers).
    beta_freeplay : float
        The control-surface freeplay half-width [rad], frozen in as the constant
        ``beta_freeplay`` (:class:`gustfmu_physics.freeplay.FreeplayStepper`: three regions
        of the hinge spring's deflection, each switch located on the exact solution);
        0 (the default) is the linear section, whose FMU lists no such variable.

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        For a target, an interface or a freeplay out of range, and for model exchange with
        freeplay (the FMU has no event indicators for the switches).
    """
    params = SectionParameters() if params is None else params
    options = ModelOptions() if options is None else options
    if not (math.isfinite(beta_freeplay) and beta_freeplay >= 0.0):
        raise ValueError(f"`beta_freeplay` = {beta_freeplay!r} is out of range: it must be finite and >= 0 [rad]")
    freeplay = beta_freeplay > 0.0
    interface = ("cs" if freeplay else "both") if interface is None else interface
    _check_target(fmi_version, platforms, interface)
    if freeplay and interface != "cs":
        raise ValueError(f"`interface` = {interface!r} is not available with `beta_freeplay` = {beta_freeplay:g}: the "
                         "native freeplay FMU is co-simulation only (no event indicators for its switches); use cs")
    check_complete(options.dof, "a native export")
    model = build_model(params, options)
    summary = _summary(params, options, beta_freeplay)
    token = _token(f"native-{interface}", fmi_version, _configuration_digest(params, options, beta_freeplay))
    contract = section_interface(model, freeplay=freeplay, model_exchange=interface != "cs")
    frozen = contract.frozen({**fmu_start_values(params, options), FREEPLAY.name: beta_freeplay}, _FROZEN)
    frozen = dataclasses.replace(frozen, model_name=MODEL_IDENTIFIER, description=(
        f"{contract.description}. Native (C) export, FROZEN configuration: {summary}"))
    model_file = native_model_file(model, frozen, token, stability_warning(params),
                                   (model.energy_names, *model.spring_deflections()),
                                   FreeplayStepper(model, beta_freeplay) if freeplay else None)
    frozen_text = ("The parameters are constants, not tunable parameters: to change one, export again "
                   "(<code>gustfmu export-native --set NAME=VALUE</code>). Its variables are those of the pythonfmu "
                   "FMU <code>GustSection</code> (names, units, descriptions, sign conventions), with the parameters "
                   "frozen. " + (
                       f"It has the control-surface freeplay <code>beta_freeplay</code> = {beta_freeplay:.6g} rad: "
                       "three regions of the hinge spring's deflection (below the band, in it, above it), each an "
                       "affine system stepped exactly, the switching function sampled at 8 points of each step and "
                       "each switch located on the exact solution (Brent's method), as the pythonfmu FMU does; it "
                       "offers co-simulation only."
                       if freeplay else
                       "It is linear: export with <code>--set beta_freeplay=RAD</code> for the control-surface "
                       "freeplay of the pythonfmu FMU."))
    model_text = (SECTION_TEXT[0], "<p>No reference result: the linear section's reference files do not apply "
                  "with freeplay.</p>") if freeplay else SECTION_TEXT
    page = _documentation(frozen, MODEL_IDENTIFIER, summary, frozen_text, fmi_version, platforms, model_text, interface)
    out = DEFAULT_NATIVE_FMUS[fmi_version] if out is None else Path(out)
    return _write_fmu(out, frozen, token, model_file, page, fmi_version, platforms, cache,
                      {} if freeplay else reference_files(model, MODEL_IDENTIFIER), interface)


def export_controller(
    controller: StateSpace,
    out: str | Path,
    cache: Path | None = None,
    fmi_version: int = 2,
    platforms: tuple[str, ...] = tuple(PLATFORMS),
    summary: str = "",
) -> Path:
    """Write a gust-load alleviation controller as a native FMU (atomically), on the same core.

    Parameters
    ----------
    controller : StateSpace
        Inputs: section outputs (the sensors); output ``beta_c``
        (:func:`gustfmu_contract.controller.controller_interface`).
    out : path
    cache, fmi_version, platforms
        As for :func:`export_native`.
    summary : str
        Where the controller comes from (its file, its design), for the documentation.

    Returns
    -------
    Path
    """
    _check_target(fmi_version, platforms)
    check_limit("controller_states", controller.n_states, "states")  # the C core refuses more at instantiation
    interface = controller_interface(controller, CONTROLLER_IDENTIFIER)
    digest = hashlib.sha256(repr([controller.input_names, *(np.asarray(m).tobytes() for m in
                                  (controller.A, controller.B, controller.C, controller.D))]).encode()).hexdigest()[:16]
    token = _token("controller", fmi_version, digest)
    model_file = native_model_file(controller, interface, token, None)
    frozen_text = "The matrices are the configuration: export again to change them."
    page = _documentation(interface, CONTROLLER_IDENTIFIER, summary or interface.description, frozen_text, fmi_version,
                          platforms, CONTROLLER_TEXT, "cs")
    return _write_fmu(Path(out), interface, token, model_file, page, fmi_version, platforms, cache, {})


def native_fmu_for(params: SectionParameters, options: ModelOptions, folder: Path, beta_freeplay: float = 0.0) -> Path:
    """The native FMI 2.0 FMU (Linux binary) of a configuration in ``folder``, exported unless it is there
    (co-simulation only with freeplay ``beta_freeplay`` > 0, both interfaces without)."""
    digest = _configuration_digest(params, options, beta_freeplay)
    key = hashlib.sha256((source_digest(2) + digest).encode()).hexdigest()[:16]
    path = Path(folder) / f"{MODEL_IDENTIFIER}-{key}.fmu"
    return path if path.is_file() else export_native(params, options, path, platforms=("linux",),
                                                     beta_freeplay=beta_freeplay)
