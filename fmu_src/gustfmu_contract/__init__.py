"""gustfmu_contract: the one description of the FMUs' interface, and what is generated from it.

Every back-end (the pythonfmu slave, the native FMI 2.0 export, and the FMI 3.0 export
that comes next) takes its variables, units, ranges, start values, output
dependencies, default experiment, documentation page and cross-check reference files
from here; the back-ends are thin adapters. The physics package stays free of XML and
files: this package turns its tables (``PARAMETER_INFO``, ``INPUT_INFO``,
``OUTPUT_INFO``) and the model's feedthrough matrix into an :class:`FmuInterface`.

* :mod:`.interface`: the generic types (:class:`Variable`, :class:`FmuInterface`), the
  unit table, value references, and the frozen form a native export uses.
* :mod:`.section`: the section's interface, its Boolean options, the reference experiment.
* :mod:`.fmi2`, :mod:`.fmi3`: the FMI 2.0 and FMI 3.0 model descriptions written from an interface
  (co-simulation, model exchange or both: an interface with model exchange lists the continuous
  states and their derivatives, with their dependencies read off the state space).
* :mod:`.documentation`: the documentation page (``documentation/index.html``).
* :mod:`.crosscheck`: the reference files of the FMI cross-check layout.

Adding a variable: an input or output goes into the physics model (its row of ``B``,
``C``, ``D``) with its unit and description in ``gustfmu_physics.model.INPUT_INFO`` or
``OUTPUT_INFO``; a parameter into ``SectionParameters`` with ``PARAMETER_INFO`` and
``PARAMETER_RANGES``. :func:`.section.section_interface` picks it up, and every
back-end, its model description, dependencies and documentation follow.

The FMU bundles this package beside the physics package (the slave registers its
variables from it at instantiation).
"""
