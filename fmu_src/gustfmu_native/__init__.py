"""The native FMUs' C sources, shipped as package data (``gustfmu export-native`` compiles them).

As in the Reference FMUs, the model's mathematics is apart from the FMI plumbing:

* ``lti_core.h`` / ``lti_core.c``: a generic piecewise-linear system (regions of one scalar
  switching function, each affine; one region is a linear system), advanced exactly for held
  inputs with each switch located on the exact solution, or differentiated for a host's
  integrator (linear algebra, the matrix exponential, the partial derivatives, the model
  file). No physics, no FMI.
* ``model_file.py``: the one Python writer of the model file the core reads, with the format's
  name and version taken from ``lti_core.h``.
* ``saved_state.py``: the one Python reader and writer of the core's serialised FMU state (its
  layout version and magic number taken from ``lti_core.h``), through which a state moves
  between native FMUs of the same layout (the section at another airspeed).
* ``fmi_instance.h`` / ``fmi_instance.c``: the instance lifecycle FMI 2.0 and 3.0 share (model
  exchange and co-simulation), with the one table of the modes each FMI function is allowed in.
* ``live_instances.h`` / ``live_instances.c``: the set of live instances, so that a second
  ``fmi2FreeInstance``/``fmi3FreeInstance`` of one instance is ignored.
* ``fmi2_glue.c``, ``fmi3_glue.c``: the FMI 2.0 and FMI 3.0 functions over them, side by side.
* ``fmi2_strings.h`` / ``fmi2_strings.c``: the strings an FMI 2.0 library exchanges with its host (the
  resources' file: URI, the loggers' format strings), for the FMI 2.0 glue and the pythonfmu FMU's guard.

The physics is computed at export by :mod:`gustfmu_physics` (see ``gustfmu.native_export``).
"""

import re
from pathlib import Path

_HERE = Path(__file__).parent

#: The generic core, the shared lifecycle and the live instances: headers and sources.
CORE_SOURCES = (_HERE / "lti_core.h", _HERE / "lti_core.c", _HERE / "fmi_instance.h", _HERE / "fmi_instance.c",
                _HERE / "live_instances.h", _HERE / "live_instances.c")
#: The FMI glue of each FMI version, by version: the glue first, then what only it needs (FMI 2.0's file: URI
#: of the resources and its loggers' format strings, ``fmi2_strings``, which the pythonfmu FMU's guard shares).
GLUE_SOURCES = {2: (_HERE / "fmi2_glue.c", _HERE / "fmi2_strings.h", _HERE / "fmi2_strings.c"),
                3: (_HERE / "fmi3_glue.c",)}


def header_define(name: str) -> str:
    """The value of ``#define name VALUE`` in ``lti_core.h`` (quotes stripped): the numbers the
    Python readers and writers of the core's files share with the C code."""
    found = re.search(rf"^#define {name} (\S+)", (_HERE / "lti_core.h").read_text(), re.MULTILINE)
    if found is None:
        raise RuntimeError(f"lti_core.h defines no {name}")
    return found.group(1).strip('"')
