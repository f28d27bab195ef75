"""The native FMU on every host: FMI 2.0 and 3.0, Linux and Windows binaries, the Windows DLL
run under Wine, and binaries rebuilt from the FMU's own sources.

The tools come from Debian's packages that ``.ci/run`` installs (MinGW-w64, Wine, binutils);
none of these tests is skipped when one is missing: they fail and say which.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.model_description import read_build_description

from gustfmu.fmu_run import FmuSession, simulate_fmu_checked
from gustfmu.native_export import MODEL_IDENTIFIER, PLATFORMS, compile_command
from tests.helpers import ALL_OUTPUTS, FMI_C_CODE, SCRIPTS, rel

WINE = "/usr/lib/wine/wine64"
FIRST_OUTPUT = 2  # the value reference of h: the inputs w_G and beta_c come first


def _tool(name: str) -> str:
    path = shutil.which(name) or (name if Path(name).is_file() else None)
    assert path, f"{name} is missing: .ci/run installs it from Debian's packages"
    return path


@pytest.fixture(scope="module")
def fmus(native_fmu, native_fmi3_fmu) -> dict[int, Path]:
    return {2: native_fmu, 3: native_fmi3_fmu}


def _binary(fmu: Path, version: int, platform: str, folder: Path) -> Path:
    target = PLATFORMS[platform]
    name = f"binaries/{target.folders[version]}/{MODEL_IDENTIFIER}{target.suffix}"
    with zipfile.ZipFile(fmu) as z:
        z.extract(name, folder)
    return folder / name


def _required_functions(version: int) -> set[str]:
    """The functions FMI requires of an FMU with model exchange and co-simulation, from the standard's
    own header: every function of the API (FMI 3.0's of the interfaces the FMU lacks refuse)."""
    text = (FMI_C_CODE / f"fmi{version}Functions.h").read_text()
    body = text[text.rindex("Common Functions"):] if version == 2 else text
    return set(re.findall(rf"FMI{version}_Export\s+\w+TYPE\s+(\w+);", body))


@pytest.mark.parametrize("version", [2, 3])
def test_windows_dll_exports_fmi_and_imports_only_system_dlls(fmus, version, tmp_path):
    dll = _binary(fmus[version], version, "windows", tmp_path)
    dump = subprocess.run([_tool("x86_64-w64-mingw32-objdump"), "-p", str(dll)], capture_output=True, text=True,
                          check=True).stdout
    imports = set(re.findall(r"DLL Name: (\S+)", dump))
    assert imports == {"KERNEL32.dll", "msvcrt.dll"}
    table = dump[dump.index("[Ordinal/Name Pointer] Table"):]
    exported = set(re.findall(r"\]\s+(fmi\w+)", table))
    required = _required_functions(version)
    assert len(required) == (44 if version == 2 else 75)  # 25 common + 10 model exchange + 9 co-simulation; FMI 3.0
    assert required <= exported, sorted(required - exported)


@pytest.mark.parametrize("version", [2, 3])
def test_linux_binary_exports_fmi_and_needs_only_libc_and_libm(fmus, version, tmp_path):
    so = _binary(fmus[version], version, "linux", tmp_path)
    symbols = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True).stdout
    assert _required_functions(version) <= set(re.findall(r" T (fmi\w+)", symbols))
    dynamic = subprocess.run(["readelf", "-d", str(so)], capture_output=True, text=True, check=True).stdout
    assert sorted(re.findall(r"\(NEEDED\)\s+Shared library: \[(.+?)\]", dynamic)) == ["libc.so.6", "libm.so.6"]


def _inputs(n: int, seed: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    rng = np.random.default_rng(seed)
    steps = rng.uniform(0.5e-3, 2e-3, n)  # variable communication steps
    return steps, {"w_G": rng.normal(size=n), "beta_c": 0.02 * rng.normal(size=n)}


def _host_run(host: list[str], version: int | str, library: str, resources: str, token: str, table: Path,
              *extra: str) -> np.ndarray:
    proc = subprocess.run([*host, str(version), library, resources, token, str(FIRST_OUTPUT), str(len(ALL_OUTPUTS)),
                           str(table), *extra], capture_output=True, text=True, timeout=600,
                          env=dict(os.environ, WINEDEBUG="-all"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    return np.loadtxt(proc.stdout.splitlines(), delimiter=",")


@pytest.fixture(scope="module")
def hosts(tmp_path_factory, fmi_host) -> dict[str, list[str]]:
    """The same small FMI host (tests/scripts/fmi_host.c), built for Linux and for Windows."""
    windows = tmp_path_factory.mktemp("hosts") / "fmi_host.exe"
    source = SCRIPTS / "fmi_host.c"
    subprocess.run([_tool("x86_64-w64-mingw32-gcc"), "-std=c99", "-O1", "-static-libgcc", "-D__USE_MINGW_ANSI_STDIO=1",
                    f"-I{FMI_C_CODE}", str(source), "-o", str(windows)], check=True, capture_output=True)
    os.environ.setdefault("WINEPREFIX", str(tmp_path_factory.mktemp("wine")))  # a fresh prefix, made on first use
    return {"linux": [str(fmi_host)], "windows": [_tool(WINE), str(windows)]}


def _unzipped(fmu: Path, version: int, folder: Path) -> tuple[dict[str, str], dict[str, str]]:
    """The FMU unzipped into ``folder``: the resource location and the library of each platform, as
    its host names them (the Windows host under Wine sees the Linux file system as drive Z:)."""
    zipfile.ZipFile(fmu).extractall(folder)
    folders = {p: PLATFORMS[p].folders[version] for p in PLATFORMS}
    resources = {"linux": f"file://{folder}/resources" if version == 2 else f"{folder}/resources/",
                 "windows": f"file:///Z:{folder}/resources" if version == 2 else f"Z:{folder}/resources/".replace("/", "\\")}
    library = {"linux": str(folder / "binaries" / folders["linux"] / f"{MODEL_IDENTIFIER}.so"),
               "windows": "Z:" + str(folder / "binaries" / folders["windows"] / f"{MODEL_IDENTIFIER}.dll").replace("/", "\\")}
    return resources, library


def _table(path: Path, steps: np.ndarray, inputs: dict[str, np.ndarray]) -> Path:
    """The host's input file, in hexadecimal floats (which every C runtime reads to the same bits)."""
    path.write_text("".join(f"{float(h).hex()},{float(w).hex()},{float(b).hex()}\n"
                            for h, w, b in zip(steps, inputs["w_G"], inputs["beta_c"])))
    return path


@pytest.mark.parametrize("version", [2, 3])
def test_windows_dll_under_wine_equals_the_linux_binary(fmus, hosts, version, tmp_path):
    """The DLL really runs: a Windows FMI host (MinGW-w64) under Wine against the DLL, and the
    same host built for Linux against the .so, on the same inputs."""
    resources, library = _unzipped(fmus[version], version, tmp_path / "fmu")
    token = read_model_description(str(fmus[version])).guid
    steps, inputs = _inputs(1500, seed=version)
    table = _table(tmp_path / "inputs.csv", steps, inputs)
    linux = _host_run(hosts["linux"], version, library["linux"], resources["linux"], token, table)
    windows = _host_run(hosts["windows"], version, library["windows"], resources["windows"], token, table)
    assert linux.shape == windows.shape == (1501, len(ALL_OUTPUTS))
    assert rel(windows, linux) <= 1e-12  # measured: 0, bit for bit
    # and the Linux host agrees with fmpy
    with FmuSession(fmus[version], outputs=ALL_OUTPUTS) as session:
        result = session.simulate(inputs, steps)
    assert rel(np.column_stack([result[n] for n in ALL_OUTPUTS]), linux) <= 1e-12


@pytest.fixture(scope="module")
def freeplay_fmus(native_cache, tmp_path_factory) -> dict[int, Path]:
    """The native freeplay FMU (the Conner et al. 1997 section at 15 m/s), Linux and Windows binaries."""
    from gustfmu.configuration import CASES, apply_settings
    from gustfmu.native_export import export_native
    from gustfmu_physics.parameters import ModelOptions

    params, _ = apply_settings({**CASES["conner1997"].values, "U": 15.0})
    folder = tmp_path_factory.mktemp("freeplay")
    return {v: export_native(params, ModelOptions(), folder / f"fp{v}.fmu", native_cache, fmi_version=v,
                             beta_freeplay=CASES["conner1997"].beta_freeplay) for v in (2, 3)}


@pytest.mark.parametrize("version", [2, 3])
def test_windows_freeplay_dll_under_wine_equals_the_linux_binary(freeplay_fmus, hosts, version, tmp_path):
    """The piecewise-linear core in the DLL: the same switches, the Linux binary's outputs bit for bit. (FMI
    2.0: the resources as ``file://Z:/...``, the drive letter in the authority, as some Windows hosts send it.)"""
    resources, library = _unzipped(freeplay_fmus[version], version, tmp_path / "fmu")
    resources["windows"] = resources["windows"].replace("file:///Z:", "file://Z:")
    token = read_model_description(str(freeplay_fmus[version])).guid
    steps, inputs = _inputs(1500, seed=20 + version)
    inputs["beta_c"] *= 3.0  # through the band and back (|beta_c| up to ~0.2 rad, the band 0.037 rad)
    table = _table(tmp_path / "inputs.csv", steps, inputs)
    linux = _host_run(hosts["linux"], version, library["linux"], resources["linux"], token, table)
    windows = _host_run(hosts["windows"], version, library["windows"], resources["windows"], token, table)
    assert linux.shape == windows.shape == (1501, len(ALL_OUTPUTS))
    assert np.array_equal(windows, linux)
    energy = linux[:, ALL_OUTPUTS.index("E_beta")]
    assert np.count_nonzero(np.diff(energy > 0.0)) > 100  # it switched


@pytest.mark.parametrize("version", [2, 3])
def test_windows_dll_model_exchange_under_wine_equals_the_linux_binary(fmus, hosts, version, tmp_path):
    """Model exchange of the DLL under Wine: the C host integrates the FMU's derivatives itself (the
    classical Runge-Kutta method, inputs held over each 0.1 ms step) and gets the Linux binary's
    outputs bit for bit; both are the exact held-input response to the method's accuracy."""
    resources, library = _unzipped(fmus[version], version, tmp_path / "fmu")
    token = read_model_description(str(fmus[version])).guid
    _, inputs = _inputs(2000, seed=10 + version)
    steps = np.full(2000, 1e-4)
    table = _table(tmp_path / "inputs.csv", steps, inputs)
    states = str(read_model_description(str(fmus[version])).numberOfContinuousStates)
    linux = _host_run(hosts["linux"], f"me{version}", library["linux"], resources["linux"], token, table, states)
    windows = _host_run(hosts["windows"], f"me{version}", library["windows"], resources["windows"], token, table, states)
    assert linux.shape == windows.shape == (2001, len(ALL_OUTPUTS))
    assert np.array_equal(windows, linux)  # bit for bit
    with FmuSession(fmus[version], outputs=ALL_OUTPUTS) as session:  # co-simulation: exact for held inputs
        exact = session.simulate(inputs, steps)
    for j, name in enumerate(ALL_OUTPUTS):
        assert rel(linux[1:, j], exact[name][1:]) <= 1e-7, name  # measured: up to 5e-9


def test_fmi3_equals_fmi2_under_fmpy(fmus):
    t = np.arange(3001) * 1e-3
    _, inputs = _inputs(t.size, seed=7)
    two = simulate_fmu_checked(fmus[2], t, inputs, outputs=ALL_OUTPUTS)
    three = simulate_fmu_checked(fmus[3], t, inputs, outputs=ALL_OUTPUTS)
    for name in ALL_OUTPUTS:
        assert rel(three[name], two[name]) <= 1e-12, name  # measured: 0


def _build_files(fmu: Path, version: int) -> list[str]:
    """The C files a build from the FMU's sources compiles: the model description's (2.0) or
    ``sources/buildDescription.xml``'s (3.0, validated against the standard's schema)."""
    if version == 2:
        configurations = read_model_description(str(fmu)).buildConfigurations
    else:
        configurations = read_build_description(str(fmu), validate=True)
    assert [c.modelIdentifier for c in configurations] in (([MODEL_IDENTIFIER],) if version == 3 else ([None], [MODEL_IDENTIFIER]))
    return configurations[0].sourceFileSets[0].sourceFiles


@pytest.mark.parametrize("version", [2, 3])
def test_the_fmus_own_sources_build_the_same_fmu(fmus, version, tmp_path):
    """Only the FMU's sources/, in a clean folder: the rebuilt binary gives the same results."""
    fmu = fmus[version]
    sources = tmp_path / "clean"
    with zipfile.ZipFile(fmu) as z:
        for name in z.namelist():
            if name.startswith("sources/"):
                target = sources / Path(name).name
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(z.read(name))
    files = _build_files(fmu, version)
    assert files == ["lti_core.c", "fmi_instance.c", "live_instances.c", f"fmi{version}_glue.c",
                     *(["fmi2_strings.c"] if version == 2 else [])]
    built = tmp_path / f"{MODEL_IDENTIFIER}.so"
    proc = subprocess.run(compile_command(PLATFORMS["linux"], sources, files, built), capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    rebuilt = tmp_path / "rebuilt.fmu"
    binary = f"binaries/{PLATFORMS['linux'].folders[version]}/{MODEL_IDENTIFIER}.so"
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(rebuilt, "w") as zout:
        for item in zin.infolist():
            zout.writestr(item, built.read_bytes() if item.filename == binary else zin.read(item.filename))
    steps, inputs = _inputs(1000, seed=11)
    with FmuSession(fmu, outputs=ALL_OUTPUTS) as a, FmuSession(rebuilt, outputs=ALL_OUTPUTS) as b:
        ra, rb = a.simulate(inputs, steps), b.simulate(inputs, steps)
    for name in ALL_OUTPUTS:
        assert rel(rb[name], ra[name]) <= 1e-12, name


def test_a_missing_cross_compiler_is_named(tmp_path, monkeypatch):
    from gustfmu.native_export import export_native

    monkeypatch.setenv("PATH", str(tmp_path))  # no compiler at all
    with pytest.raises(RuntimeError, match=r"needs the compiler x86_64-w64-mingw32-gcc \(Debian package "
                                           r"gcc-mingw-w64-x86-64-win32\)"):
        export_native(out=tmp_path / "x.fmu", cache=tmp_path / "cache", platforms=("windows",))
    assert not (tmp_path / "x.fmu").exists()
