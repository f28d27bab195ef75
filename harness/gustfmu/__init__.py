"""gustfmu: worst-case gust response of a typical section with control surface.

The physics lives in :mod:`gustfmu_physics` (bundled into the FMU); this package
drives the FMU with fmpy, post-processes the responses and holds the command line.
"""
