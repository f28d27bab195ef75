"""The native FMU's C source, shipped as package data (``gustfmu export-native`` compiles it).

The C code is a generic exact stepper of a linear system with a held input; the
physics is computed at export by :mod:`gustfmu_physics` (see ``gustfmu.native_export``).
"""

from pathlib import Path

#: The C source of the native FMU.
C_SOURCE = Path(__file__).with_name("held_input_lti.c")
