"""The FMU's slave script, shipped as package data so that the FMU can be built after
a plain ``pip install``. It is not imported as part of this package: pythonfmu copies
``GustSection.py`` into the FMU's resources, where the FMU loads it by its own name."""

from pathlib import Path

#: The slave script that pythonfmu builds the FMU from.
SLAVE_SCRIPT = Path(__file__).with_name("GustSection.py")
