"""FMI 2.0 co-simulation slave ``GustSection``: the script pythonfmu builds the FMU from.

pythonfmu 0.7.0 executes this script again at every ``fmi2Instantiate`` and never frees
what that execution creates (measured: 58 kB an instance when the whole slave was here,
6 kB with this script). So the script only names the class, which pythonfmu finds by the
text ``class NAME(Fmi2Slave):``; constructing it returns an instance of the
implementation, :class:`gustfmu_slave.section_slave.SectionSlave`, whose module is
imported once. (Deriving the class here from that implementation instead corrupted the
heap at the third instantiation.)
"""

from typing import Any

from pythonfmu import Fmi2Slave


def implementation() -> type:
    """The class that implements the slave (imported once, then from ``sys.modules``)."""
    from gustfmu_slave.section_slave import SectionSlave

    return SectionSlave


class GustSection(Fmi2Slave):
    """The typical section with control surface (paper Fig. 2) as an FMI 2.0 slave."""

    def __new__(cls, **kwargs: Any) -> Fmi2Slave:
        return implementation()(**kwargs)

    def do_step(self, current_time: float, step_size: float) -> bool:
        raise NotImplementedError("GustSection() returns a SectionSlave, whose do_step runs")

    @staticmethod
    def _fmu_state_to_bytes(state: dict[str, Any]) -> bytes:
        return implementation()._fmu_state_to_bytes(state)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict[str, Any]:
        return implementation()._fmu_state_from_bytes(state)
