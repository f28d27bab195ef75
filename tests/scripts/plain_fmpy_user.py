"""A plain fmpy script of the kind a user writes: simulate the FMU once and exit.

Usage: python plain_fmpy_user.py PATH/TO/GustSection.fmu
"""

import sys

import numpy as np
from fmpy import simulate_fmu

t = np.arange(0, 1001) * 1e-3
gust = np.array(list(zip(t, np.sin(20.0 * t), np.zeros_like(t))),
                dtype=[("time", float), ("w_G", float), ("beta_c", float)])
result = simulate_fmu(sys.argv[1], stop_time=1.0, output_interval=1e-3, input=gust, output=["h", "alpha", "beta"])
print(f"{result['time'][-1]:.3f} {result['h'][-1]:.6e}")
