"""The native (C) FMU's own behaviour: the frozen configuration, equality with the pythonfmu
FMU in other configurations, frozen parameters refused, valgrind, a host without Python, and
the main job on it. What every back-end shares is in the contract suite (test_fmu_contract.py)."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from tests.helpers import ALL_OUTPUTS, SCRIPTS, rel
from gustfmu.fmu_run import FmuSession, FmuSimulationError
from gustfmu.native_export import export_native
from gustfmu_contract.section import fmu_start_values
from gustfmu_physics.parameters import ModelOptions, SectionParameters
from tests.second_hosts import OUTPUTS, simulate_ecos_cli

DT = 1e-3
CONFIGS = {
    "paper": (SectionParameters(), ModelOptions()),
    "custom": (SectionParameters(U=20.0, omega_beta=80.0, m=50.0), ModelOptions(gust_moment_sign="printed", hinge_gust_moment=False)),
}


@pytest.fixture(scope="module")
def cache(native_cache):
    return native_cache


@pytest.fixture(scope="module")
def native(cache, tmp_path_factory):
    folder = tmp_path_factory.mktemp("native")
    return {name: export_native(p, o, folder / f"{name}.fmu", cache) for name, (p, o) in CONFIGS.items()}


def _gusts(n: int) -> dict[str, np.ndarray]:
    t = np.arange(n) * DT
    phase = np.clip((t - 0.05) / 0.3, 0, 1)
    return {"step": np.where(t >= 0.02, 1.0, 0.0), "one_minus_cosine": 1 - np.cos(2 * np.pi * phase),
            "random": np.random.default_rng(5).normal(size=n)}


def test_native_fmu_validates_and_states_its_frozen_configuration(native):
    for name, path in native.items():
        assert validate_fmu(str(path)) == []
        md = read_model_description(str(path))
        assert md.coSimulation.modelIdentifier == "GustSectionNative" and not md.coSimulation.needsExecutionTool
        assert md.buildConfigurations[0].sourceFileSets[0].sourceFiles == ["lti_core.c", "fmi_instance.c",
                                                                            "live_instances.c", "fmi2_glue.c",
                                                                            "fmi2_strings.c"]
        assert "FROZEN configuration" in md.description and f"U={CONFIGS[name][0].U:g}" in md.description
        by_name = {v.name: v for v in md.modelVariables}
        assert by_name["U"].variability == "constant" and float(by_name["U"].start) == CONFIGS[name][0].U
        assert "FROZEN" in by_name["omega_beta"].description
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
            assert {"binaries/linux64/GustSectionNative.so", "sources/lti_core.c", "sources/lti_core.h",
                    "sources/fmi2_glue.c", "sources/fmi2Functions.h", "resources/lti_model.txt",
                    "documentation/index.html", "documentation/GustSectionNative_ref.csv"} <= names
            assert "FROZEN configuration" in z.read("documentation/index.html").decode()


@pytest.mark.parametrize("interface", ["cs", "me", "both"])
@pytest.mark.parametrize("version", [2, 3])
def test_each_interface_validates_in_fmpy_and_fmutool(cache, tmp_path, version, interface):
    """Co-simulation, model exchange, or both in one FMU: fmpy's validation and fmutool's checks are
    clean, and the model description declares exactly the interfaces exported."""
    path = export_native(out=tmp_path / f"{interface}.fmu", cache=cache, fmi_version=version, platforms=("linux",),
                         interface=interface)
    assert validate_fmu(str(path)) == []
    fmutool = Path(sys.executable).with_name("fmutool")
    proc = subprocess.run([str(fmutool), "-input", str(path), "-check"], capture_output=True, text=True, timeout=120)
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0 and f"seems to be compliant with FMI-{version}.0" in log, log
    assert f"No semantic error against the FMI-{version} standard" in log, log
    md = read_model_description(str(path))
    assert (md.coSimulation is not None, md.modelExchange is not None) == (interface != "me", interface != "cs")
    assert md.numberOfContinuousStates == (0 if interface == "cs" else 12)


def test_export_refuses_an_unknown_interface(cache, tmp_path):
    with pytest.raises(ValueError, match="`interface` = 'de' is not allowed: it must be one of cs, me, both"):
        export_native(out=tmp_path / "x.fmu", cache=cache, interface="de")


def test_binary_needs_only_libc_and_libm(native, tmp_path):
    with zipfile.ZipFile(native["paper"]) as z:
        z.extract("binaries/linux64/GustSectionNative.so", tmp_path)
    dynamic = subprocess.run(["readelf", "-d", str(tmp_path / "binaries/linux64/GustSectionNative.so")],
                             capture_output=True, text=True, check=True).stdout
    needed = sorted(line.split("[")[1].rstrip("]") for line in dynamic.splitlines() if "(NEEDED)" in line)
    assert needed == ["libc.so.6", "libm.so.6"]


@pytest.mark.parametrize("config", list(CONFIGS))
def test_native_equals_pythonfmu_under_fmpy(native, fmu_session, config):
    params, options = CONFIGS[config]
    with FmuSession(native[config], outputs=ALL_OUTPUTS) as session:
        for kind, w in _gusts(2000).items():
            inputs = {"w_G": w, "beta_c": 0.01 * w[::-1]}
            a = session.simulate(inputs, DT, fmu_start_values(params, options))
            b = fmu_session.simulate(inputs, DT, fmu_start_values(params, options))
            for name in ALL_OUTPUTS:
                assert rel(a[name], b[name]) <= 1e-10, (kind, name)  # measured ~1e-11
        steps = np.random.default_rng(8).uniform(0.2e-3, 3e-3, 400)
        w = {"w_G": _gusts(400)["random"]}
        assert rel(session.simulate(w, steps)["h"], fmu_session.simulate(w, steps, fmu_start_values(params, options))["h"]) <= 1e-10


def test_frozen_parameters_are_refused(native):
    with FmuSession(native["paper"]) as s:
        with pytest.raises(ValueError, match="parameter 'U' is frozen at 28.6 .* export a native FMU with --set U=30"):
            s.simulate({"w_G": np.zeros(2)}, DT, {"U": 30.0})
        from fmpy.fmi1 import FMICallException

        with pytest.raises(FMICallException):
            s.fmu.setReal([s.variables["U"].valueReference], [30.0])
        assert "parameters are frozen at export" in s.messages[-1].message


def test_flutter_warning_is_baked_in(cache, tmp_path):
    path = export_native(SectionParameters(U=40.0), ModelOptions(), tmp_path / "fast.fmu", cache)
    with FmuSession(path) as s:
        result = s.simulate({"w_G": np.zeros(2)}, DT, {})
    assert any(m.status == "warning" and "flutter speed 36.5886 m/s" in m.message for m in result.messages)


def test_an_overflowing_step_is_discarded_by_both_fmus(cache, tmp_path, fmu_session):
    """Above the flutter speed (U = 40 m/s) a long step within the bound overflows: both FMUs
    discard it with the same message and keep the state; a shorter one still steps."""
    native = export_native(SectionParameters(U=40.0), ModelOptions(), tmp_path / "fast.fmu", cache)
    with FmuSession(native) as other:
        for session, start in ((other, {}), (fmu_session, {"U": 40.0})):
            session.initialize(start)
            session.step(0.0, DT, {"w_G": 1.0})
            kept = session.outputs()
            with pytest.raises(FmuSimulationError, match="communication step size 1e[+]06 at t = 0.001 s is too long: "
                                                         "its state transition is not finite"):
                session.step(DT, 1e6, {"w_G": 1.0})
            assert session.outputs() == kept
            session.step(DT, 100.0, {"w_G": 1.0})
            assert np.isfinite(session.outputs()).all()


@pytest.mark.parametrize("config", ["paper", "freeplay"])
def test_valgrind_native_host_has_no_errors_or_leaks(native, cache, tmp_path, config):
    """The C host's run (steps, FMU state serialised and restored, a NaN input discarded) on the
    linear FMU and on the freeplay FMU (the Conner et al. 1997 section at 15 m/s, whose flap switches)."""
    if config == "paper":
        fmu = native["paper"]
    else:
        from gustfmu.configuration import CASES, apply_settings

        params, _ = apply_settings({**CASES["conner1997"].values, "U": 15.0})
        fmu = export_native(params, ModelOptions(), tmp_path / "freeplay.fmu", cache, platforms=("linux",),
                            beta_freeplay=CASES["conner1997"].beta_freeplay)
    unzipped = tmp_path / "fmu"
    zipfile.ZipFile(fmu).extractall(unzipped)
    host = tmp_path / "native_host"
    subprocess.run(["gcc", "-std=c99", "-O1", "-g", f"-I{unzipped / 'sources'}", str(SCRIPTS / "native_host.c"), "-o", str(host), "-ldl", "-lm"],
                   check=True, capture_output=True)
    proc = subprocess.run(["valgrind", "--leak-check=full", "--errors-for-leak-kinds=all", "--error-exitcode=99", str(host), str(unzipped)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr and "All heap blocks were freed" in proc.stderr


def test_ecos_runs_the_native_fmu_without_python(native, fmu_session, tmp_path):
    """Drop-in: the native host ecos, in a clean environment without LD_PRELOAD or a venv."""
    w = _gusts(1000)["random"]
    clean = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    out, proc = simulate_ecos_cli(native["paper"], w, DT, tmp_path / "ecos", env=clean)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = fmu_session.simulate({"w_G": w}, DT)
    reference = np.column_stack([result[n] for n in OUTPUTS])
    assert rel(out, reference) <= 1e-8  # ecos writes 6 decimals; scaled by 1e6: measured ~5e-10


def test_paper_job_on_the_native_fmu_gives_the_same_results(tmp_path, built_fmu):
    from gustfmu.fmu_provider import FmuChoice, FmuKind
    from gustfmu.paper import run_paper

    native_run = run_paper(tmp_path / "native", ("paper",), jobs=2, fmu=FmuChoice(FmuKind.NATIVE), progress=lambda line: None)
    python_run = run_paper(tmp_path / "python", ("paper",), jobs=2, fmu=FmuChoice.parse(built_fmu), progress=lambda line: None)
    a, b = native_run["conventions"]["paper"], python_run["conventions"]["paper"]
    assert all(c["passed"] for c in native_run["checks"])
    for key in ("peak", "K", "R", "tau_peak"):
        assert a["mft"][key] == pytest.approx(b["mft"][key], rel=1e-9)
    for key in ("n_tuned", "peak", "x_prime_energy"):
        assert a["one_minus_cosine"][key] == pytest.approx(b["one_minus_cosine"][key], rel=1e-6)
    for x, y in zip(a["omega_beta_sweep"]["rows"], b["omega_beta_sweep"]["rows"]):
        assert x["mft_energy"]["h"] == pytest.approx(y["mft_energy"]["h"], rel=1e-9)


def test_export_native_command(tmp_path, capsys, monkeypatch, cache):
    from gustfmu.cli import main

    monkeypatch.setenv("XDG_CACHE_HOME", str(cache.parent / "xdg"))
    out = tmp_path / "n.fmu"
    assert main(["export-native", "--set", "U=22", "--printed-gust-moment-sign", "-o", str(out)]) == 0
    assert "configuration frozen" in capsys.readouterr().out
    by_name = {v.name: v for v in read_model_description(str(out)).modelVariables}
    assert float(by_name["U"].start) == 22.0 and by_name["printed_gust_moment_sign"].start == "true"
    assert main(["export-native", "--set", "U=-1", "-o", str(tmp_path / "bad.fmu")]) == 2
    assert "`U` = -1.0 is out of range" in capsys.readouterr().err and not (tmp_path / "bad.fmu").exists()
    three = tmp_path / "n3.fmu"
    assert main(["export-native", "--fmi-version", "3", "--no-windows", "-o", str(three)]) == 0
    assert "FMI 3.0 model exchange and co-simulation, C sources and linux binaries" in capsys.readouterr().out
    assert read_model_description(str(three)).fmiVersion == "3.0"
    names = set(zipfile.ZipFile(three).namelist())
    assert "binaries/x86_64-linux/GustSectionNative.so" in names and not any("windows" in n for n in names)
    assert main(["export-native", "--fmi-version", "4", "-o", str(tmp_path / "n4.fmu")]) == 2
    assert "argument --fmi-version: invalid choice: 4" in capsys.readouterr().err
    me = tmp_path / "me.fmu"
    assert main(["export-native", "--interface", "me", "--no-windows", "-o", str(me)]) == 0
    assert "FMI 2.0 model exchange, C sources" in capsys.readouterr().out
    assert read_model_description(str(me)).coSimulation is None
    assert main(["export-native", "--interface", "de", "-o", str(tmp_path / "de.fmu")]) == 2
    assert "argument --interface: invalid choice: 'de'" in capsys.readouterr().err


def test_the_default_names_of_the_two_fmi_versions_differ(tmp_path, capsys, monkeypatch, cache):
    """Without -o, an FMI 3.0 export has a name of its own and leaves the FMI 2.0 one in place."""
    from gustfmu.cli import main

    monkeypatch.setenv("XDG_CACHE_HOME", str(cache.parent / "xdg"))
    monkeypatch.chdir(tmp_path)
    assert main(["export-native", "--no-windows"]) == 0
    assert main(["export-native", "--fmi-version", "3", "--no-windows"]) == 0
    assert sorted(p.name for p in (tmp_path / "dist").iterdir()) == ["GustSectionNative-fmi3.fmu", "GustSectionNative.fmu"]
    assert read_model_description("dist/GustSectionNative.fmu").fmiVersion == "2.0"
    assert read_model_description("dist/GustSectionNative-fmi3.fmu").fmiVersion == "3.0"
    assert "exported dist/GustSectionNative-fmi3.fmu" in capsys.readouterr().out


def test_exports_are_reused_only_for_the_same_configuration(tmp_path, cache):
    """The cached export of a configuration is keyed on every parameter to the last bit (and the
    physics sources): two values equal to 6 digits are two FMUs."""
    from gustfmu.native_export import native_fmu_for

    a = native_fmu_for(SectionParameters(U=20.0), ModelOptions(), tmp_path)
    b = native_fmu_for(SectionParameters(U=20.0000001), ModelOptions(), tmp_path)
    assert a != b and native_fmu_for(SectionParameters(U=20.0), ModelOptions(), tmp_path) == a
