"""Shared fixtures: the paper's parameters and the FMU built once per session."""

from __future__ import annotations

from pathlib import Path

import pytest

from gustfmu_physics.parameters import SectionParameters
from tests.helpers import ALL_OUTPUTS

#: Scripts run as separate processes by the tests, not test modules.
collect_ignore = ["scripts"]


@pytest.fixture
def paper_params() -> SectionParameters:
    return SectionParameters()


@pytest.fixture(scope="session")
def built_fmu(tmp_path_factory) -> Path:
    """The FMU built once per test session, into a temporary folder."""
    from gustfmu.fmu_build import build_fmu

    return build_fmu(tmp_path_factory.mktemp("fmu") / "GustSection.fmu")


@pytest.fixture(scope="session")
def fmu_session(built_fmu):
    """One FMU instance under fmpy, reused (reset) across tests."""
    from gustfmu.fmu_run import FmuSession

    with FmuSession(built_fmu, outputs=ALL_OUTPUTS) as session:
        yield session
