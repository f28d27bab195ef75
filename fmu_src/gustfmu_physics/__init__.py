"""gustfmu_physics: the typical section with control surface in a gust.

Pure numpy/scipy, no I/O. The FMU slave and the fmpy harness both import it.
"""
