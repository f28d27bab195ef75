"""Build ``dist/GustSection.fmu`` with pythonfmu from ``fmu_src/``.

The FMU bundles the physics package :mod:`gustfmu_physics` and the contract
:mod:`gustfmu_contract` as they are (no second copy of either) and the slave script of
:mod:`gustfmu_slave`, whose model description the contract writes. The build

* adds the contract's documentation page and reference result in the FMI cross-check
  layout (``documentation/GustSection_in.csv``, ``_ref.csv``, ``_ref.opt``, computed by
  the physics package's own exact stepping; ``gustfmu cross-check`` lays them out);
* replaces pythonfmu 0.7.0's linux64 binary by a patched copy that does not corrupt the
  heap at process exit, behind a guard that refuses the host mistakes the binary crashes
  on (:mod:`gustfmu.pythonfmu_patch`; the guard is compiled with ``cc``);
* stamps the FMU with a hash of everything it is built from, so :func:`ensure_fmu`
  rebuilds it when it is missing or stale.

Same sources give the same ``modelDescription.xml`` apart from the GUID and the date.
"""

from __future__ import annotations

import hashlib
import json
import tempfile
import zipfile
from importlib import metadata
from pathlib import Path
from xml.etree import ElementTree

import gustfmu_contract
import gustfmu_physics
import gustfmu_slave
from gustfmu_contract.crosscheck import write_reference_files
from gustfmu_contract.documentation import documentation_page
from gustfmu_contract.section import section_interface
from gustfmu_physics.model import build_model

from . import pythonfmu_patch
from .input_files import open_input
from .output_files import staged_output

__all__ = ["MODEL_IDENTIFIER", "DEFAULT_FMU", "BUNDLED_PACKAGES", "source_digest", "build_fmu", "ensure_fmu"]

MODEL_IDENTIFIER = "GustSection"
DEFAULT_FMU = Path("dist") / f"{MODEL_IDENTIFIER}.fmu"
STAMP = "resources/gustfmu_build.json"

#: The packages the FMU bundles in its resources.
BUNDLED_PACKAGES = (gustfmu_physics, gustfmu_contract, gustfmu_slave)


def _source_files() -> list[tuple[str, Path]]:
    files = []
    for package in BUNDLED_PACKAGES:
        folder = Path(package.__file__).parent
        files += [(f"{folder.name}/{p.name}", p) for p in sorted(folder.iterdir()) if p.suffix in (".py", ".html")]
    files.append((f"{MODEL_IDENTIFIER}.py", gustfmu_slave.SLAVE_SCRIPT))
    files.append(("build/fmu_build.py", Path(__file__)))
    files.append(("build/pythonfmu_patch.py", Path(pythonfmu_patch.__file__)))
    files += [(f"build/{p.name}", p) for p in pythonfmu_patch.GUARD_SOURCES]
    return files


def source_digest() -> str:
    """SHA-256 of the FMU's sources, this builder and the pythonfmu version."""
    h = hashlib.sha256(f"pythonfmu {metadata.version('pythonfmu')}\n".encode())
    for name, path in _source_files():
        h.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


_SUMMARY = ("The pythonfmu build: the model runs in Python (numpy, scipy) inside the host's process, with "
            "every parameter tunable before initialisation.")

_SECTIONS = {
    "Options and parameters": """<p>All parameters are <code>fixed</code>: set them before
<code>fmi2ExitInitializationMode</code>, where the model is built and checked. Values outside the physical
range (non-finite, <code>b, m, I, rho, U, omega &lt;= 0</code>, <code>|a|, |e| &gt;= 1</code>, a mass matrix
that is not positive definite) are reported in an error message that names the parameter, its value and
the allowed range; every following <code>fmi2DoStep</code> returns <code>fmi2Discard</code>. (pythonfmu 0.7.0
cannot return <code>fmi2Error</code> from Python code.) An airspeed at or above the flutter speed gives a
warning at initialisation.</p>""",
    "Loading from a host without Python": """<p>The binary is pythonfmu's: it runs the model in an embedded
Python interpreter and does not link libpython. A native (C/C++) host on Linux needs a Python 3.11 with
numpy and scipy, and must be started with</p>
<pre>LD_PRELOAD=/path/to/libpython3.11.so.1.0 PATH=/path/to/venv/bin:$PATH host ...</pre>
<p>(the embedded interpreter finds its home through <code>python3</code> on <code>PATH</code>;
<code>PYTHONHOME</code>/<code>PYTHONPATH</code> work too). Without it: <code>undefined symbol:
_Py_NoneStruct</code> or a silent crash. The FMU's linux64 binary is pythonfmu 0.7.0's
(<code>libpythonfmu-export.so</code>) with a one-instruction patch that stops a heap corruption at process
exit, behind a small guard library (<code>GustSection.so</code>) that refuses, with an error message, the
host mistakes pythonfmu's binary crashes on: a NULL instance name, a resource location that is not the
<code>file:</code> URI of this FMU's resources folder, a wrong GUID, <code>fmi2FreeFMUstate</code> of a NULL
state (ignored) and a second <code>fmi2FreeInstance</code> (ignored). Without Python's symbols in the process
its <code>fmi2Instantiate</code> names the cause and returns NULL. For hosts without Python, use the native
FMU (<code>gustfmu export-native</code>).</p>""",
}

_PLATFORMS = ("linux64 (tested): Python 3.11 with numpy and scipy in the host's process (see above). win64: "
              "pythonfmu's stock binary, which needs a Python 3.11 with numpy and scipy installed on the Windows "
              "host and found on its PATH; it is not tested here (nothing here runs it), and the exit-time patch "
              "and the guard are for linux64 only. Prefer the native FMU on hosts without Python.")


def _write_documentation(folder: Path) -> None:
    model = build_model()
    page = documentation_page(section_interface(model), _SUMMARY, _SECTIONS, _PLATFORMS, MODEL_IDENTIFIER)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "index.html").write_text(page)
    write_reference_files(model, MODEL_IDENTIFIER, folder)


def build_fmu(out: str | Path = DEFAULT_FMU) -> Path:
    """Build the FMU to ``out``: staged beside it and renamed into place (:mod:`gustfmu.output_files`).

    Returns
    -------
    Path
        The FMU.
    """
    from pythonfmu.builder import FmuBuilder

    out = Path(out)
    with staged_output(out) as staged, tempfile.TemporaryDirectory(prefix="gustfmu_build_") as tmp:
        tmp = Path(tmp)
        docs = tmp / "documentation"
        _write_documentation(docs)
        built = FmuBuilder.build_FMU(
            gustfmu_slave.SLAVE_SCRIPT,
            dest=tmp / "fmu",
            project_files=[Path(package.__file__).parent for package in BUNDLED_PACKAGES],
            documentation_folder=docs,
            canGetAndSetFMUstate=True,
            canSerializeFMUstate=True,
        )
        stamp = {"source_digest": source_digest(), "pythonfmu": metadata.version("pythonfmu")}
        linux = f"binaries/linux64/{MODEL_IDENTIFIER}.so"
        with zipfile.ZipFile(built) as zin, zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as zout:
            guid = ElementTree.fromstring(zin.read("modelDescription.xml")).get("guid")
            for item in zin.infolist():
                if item.filename == linux:
                    binaries = pythonfmu_patch.guarded_linux_binaries(zin.read(linux), guid, MODEL_IDENTIFIER)
                    for name, data in binaries.items():
                        zout.writestr(f"binaries/linux64/{name}", data)
                else:
                    zout.writestr(item.filename, zin.read(item.filename))
            zout.writestr(STAMP, json.dumps(stamp, indent=1))
    return out


def built_digest(fmu: str | Path) -> str | None:
    """The source digest stamped into an FMU, or None if it has none (or is unreadable)."""
    try:
        with zipfile.ZipFile(fmu) as z:
            return json.loads(z.read(STAMP))["source_digest"]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def ensure_fmu(fmu: str | Path = DEFAULT_FMU) -> Path:
    """Return ``fmu``, building it first if it is missing or a stale build of this project.

    An FMU that this project did not build (no build stamp: a native export, another
    tool's FMU) is used as it is and never overwritten.

    Raises
    ------
    ValueError
        If ``fmu`` exists but is not an FMU (it is left alone).
    """
    fmu = Path(fmu)
    if fmu.exists():
        open_input(fmu, "the FMU").close()  # a FIFO or a device: refused, not read (a read would block)
        digest = built_digest(fmu)
        if digest == source_digest():
            return fmu
        if digest is None:
            try:
                with zipfile.ZipFile(fmu) as z:
                    z.getinfo("modelDescription.xml")
            except (OSError, KeyError, zipfile.BadZipFile):
                raise ValueError(f"{fmu} exists and is not an FMU: it is not overwritten; give another path") from None
            return fmu
    build_fmu(fmu)
    return fmu
