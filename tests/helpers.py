"""Helpers the tests share: random valid parameter sets and the FMU's output names."""

from __future__ import annotations

import numpy as np

from gustfmu_physics.parameters import SectionParameters

#: Every output of the FMUs, in order.
ALL_OUTPUTS = ("h", "alpha", "beta", "lift", "M_alpha", "M_beta", "E_h", "E_alpha", "E_beta")


def random_section(rng: np.random.Generator) -> SectionParameters:
    """A random, physically valid section (rejection-sampled for a positive definite mass matrix)."""
    while True:
        b = rng.uniform(0.3, 3.0)
        m = rng.uniform(5.0, 120.0)
        e = rng.uniform(-0.6, 0.5)
        a = rng.uniform(max(e, -0.5) + 0.05, 0.95)
        try:
            return SectionParameters(
                b=b,
                e=e,
                a=a,
                m=m,
                I_alpha=rng.uniform(0.15, 0.6) * m * b * b,
                I_beta=rng.uniform(0.005, 0.03) * m * b * b,
                S_alpha=rng.uniform(-0.1, 0.3) * m * b,
                S_beta=rng.uniform(0.0, 0.08) * m * b,
                omega_h=rng.uniform(5.0, 80.0),
                omega_alpha=rng.uniform(20.0, 200.0),
                omega_beta=rng.uniform(10.0, 200.0),
                rho=rng.uniform(0.3, 1.3),
                U=rng.uniform(5.0, 150.0),
            )
        except ValueError:
            continue


def random_sections(count: int, seed: int) -> list[SectionParameters]:
    rng = np.random.default_rng(seed)
    return [random_section(rng) for _ in range(count)]
