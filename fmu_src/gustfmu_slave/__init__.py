"""The FMU's slave: the script pythonfmu builds the FMU from (``GustSection.py``, copied into
the FMU's resources and loaded there by its own name) and its implementation
(:mod:`gustfmu_slave.section_slave`, bundled as this package)."""

from pathlib import Path

#: The slave script that pythonfmu builds the FMU from.
SLAVE_SCRIPT = Path(__file__).with_name("GustSection.py")
