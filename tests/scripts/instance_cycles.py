"""Instantiate, initialise, step and free an FMU many times; print the resident memory [MB]
after the first cycle and after the last.

Usage: python instance_cycles.py PATH/TO/GustSection.fmu CYCLES
"""

import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def resident_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 1e6


fmu, cycles = sys.argv[1], int(sys.argv[2])
md = read_model_description(fmu)
unzipped = extract(fmu)
for k in range(cycles):
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="cycle")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(0.0, 1e-3)
    slave.terminate()
    slave.freeInstance()
    if k == 0:
        first = resident_mb()
print(f"{first:.2f} {resident_mb():.2f}")
