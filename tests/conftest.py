"""Shared fixtures: the paper's parameters and flight point, and the FMUs built once per session: the pythonfmu
FMU and the native FMU of the paper's configuration, also as one fixture parametrised over
the back-ends (the contract suite)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from gustfmu_physics.parameters import SectionParameters
from tests.helpers import ALL_OUTPUTS, FMI_C_CODE, SCRIPTS

#: Scripts run as separate processes by the tests, not test modules.
collect_ignore = ["scripts"]


@pytest.fixture(scope="session", autouse=True)
def one_blas_thread():
    """One BLAS thread in the test process, as the command line runs (``gustfmu.cli.main``): the
    pythonfmu FMUs the tests load run their exponentials in this process, and with two threads on a
    loaded 2-core machine a test of 1,500 variable freeplay steps took 62 s instead of 2 s."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


@pytest.fixture
def paper_params() -> SectionParameters:
    return SectionParameters()


@pytest.fixture(scope="module")
def point():
    """The paper's section at sea level: the flight point of no settings."""
    from gustfmu_physics.flight_point import flight_point

    return flight_point({})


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


@pytest.fixture(scope="session")
def native_cache(tmp_path_factory) -> Path:
    """Where the native binary is compiled once per test session."""
    return tmp_path_factory.mktemp("native_cache")


@pytest.fixture(scope="session")
def native_fmu(tmp_path_factory, native_cache) -> Path:
    """The native FMI 2.0 FMU of the paper's configuration."""
    from gustfmu.native_export import export_native

    return export_native(out=tmp_path_factory.mktemp("native") / "GustSectionNative.fmu", cache=native_cache)


@pytest.fixture(scope="session")
def native_fmi3_fmu(tmp_path_factory, native_cache) -> Path:
    """The native FMI 3.0 FMU of the paper's configuration."""
    from gustfmu.native_export import export_native

    return export_native(out=tmp_path_factory.mktemp("native3") / "GustSectionNative.fmu", cache=native_cache,
                         fmi_version=3)


#: The FMU back-ends of the contract suite.
BACKENDS = ("pythonfmu", "native", "native-fmi3")


@pytest.fixture(scope="session", params=BACKENDS)
def backend(request, built_fmu, native_fmu, native_fmi3_fmu) -> tuple[str, Path]:
    """``(name, FMU path)`` of each back-end."""
    return request.param, {"pythonfmu": built_fmu, "native": native_fmu, "native-fmi3": native_fmi3_fmu}[request.param]


@pytest.fixture(scope="session")
def backend_session(backend):
    """One instance of each back-end's FMU under fmpy, recording every output."""
    from gustfmu.fmu_run import FmuSession

    with FmuSession(backend[1], outputs=ALL_OUTPUTS) as session:
        yield session


@pytest.fixture(scope="session")
def fmi_host(tmp_path_factory) -> Path:
    """The small FMI 2.0/3.0 host ``tests/scripts/fmi_host.c`` (no Python), built for Linux."""
    host = tmp_path_factory.mktemp("fmi_host") / "fmi_host"
    subprocess.run(["cc", "-std=c99", "-O1", f"-I{FMI_C_CODE}", str(SCRIPTS / "fmi_host.c"), "-o", str(host), "-ldl"],
                   check=True, capture_output=True)
    return host
