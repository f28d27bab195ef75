"""A host that makes FMI mistakes, then frees the instance and exits (it must not crash).

Usage: python host_mistakes.py PATH/TO/GustSection.fmu
"""

import sys

from gustfmu.fmu_run import FmuSession

with FmuSession(sys.argv[1], outputs=("h",)) as session:
    session.initialize()
    vr = session.variables
    session.fmu.setReal([vr["h"].valueReference], [1.0])  # an output
    session.fmu.setReal([99999], [1.0])  # no such variable
    session.fmu.setReal([vr["U"].valueReference], [30.0])  # a fixed parameter after initialisation
    session.step(0.0, 1e-3, {"w_G": 1.0})
    print(f"{session.outputs()[0]:.6e}")
