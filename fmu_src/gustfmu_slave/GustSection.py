"""FMI 2.0 co-simulation slave ``GustSection``: the script pythonfmu builds the FMU from.

Constructing :class:`GustSection` returns an instance of the implementation,
:class:`gustfmu_slave.section_slave.SectionSlave`, whose module is imported once per
process. (Deriving the class here from that implementation instead corrupted the heap at
the third instantiation.)

pythonfmu 0.7.0's ``fmi2Instantiate`` (``PySlaveInstance.cpp``, ``findClass``) executes
this script again at every instantiation, with this module's namespace as globals and a
new dictionary as locals, and then:

* keeps every class it finds among those locals for good (the list of its MRO and the
  text of each entry are never released), with the functions and code objects the
  class holds: 58 kB an instance when the whole slave was here, 7 kB with a class
  defined here at every execution;
* releases one reference to this module's namespace that it does not own (it
  ``Py_DECREF``s the borrowed result of ``PyModule_GetDict``): without a new reference
  in its place the namespace is freed under the module, which crashed the second
  instantiation of a script that defined no functions;
* inserts the resource folder at the front of ``sys.path`` again.

So a second execution defines nothing and imports nothing: it binds the existing class
(the only class among the locals, whose MRO the binary then reads), keeps one reference
to the namespace for the one the binary releases, and removes the repeated ``sys.path``
entry. What remains is the binary's own few hundred bytes an instance.
"""

if "GustSection" in globals():  # executed again by fmi2Instantiate
    import sys

    GustSection = globals()["GustSection"]
    NAMESPACE_REFERENCES.append(globals())
    if sys.path.count(sys.path[0]) > 1:
        del sys.path[0]
else:  # imported
    from typing import Any

    from pythonfmu import Fmi2Slave

    #: One reference to this namespace per execution by ``fmi2Instantiate``, for the one it releases.
    NAMESPACE_REFERENCES: list[dict[str, Any]] = []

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
