"""Helpers the tests share: random valid parameter sets, the FMUs' output names, comparisons."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gustfmu_contract.section import section_interface
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import SectionParameters

#: Programs and scripts the tests run as separate processes.
SCRIPTS = Path(__file__).parent / "scripts"
#: The FMI headers shipped with fmpy.
FMI_C_CODE = Path(__import__("fmpy").__file__).parent / "c-code"
#: Every output of the FMUs, in order (the contract's).
ALL_OUTPUTS = tuple(v.name for v in section_interface(build_model()).outputs)


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest deviation of ``a`` from ``b`` relative to the largest ``|b|``."""
    return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))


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
