"""The pythonfmu FMU's own behaviour: the build, tunable parameters, options, faults at
initialisation. What every back-end shares is in the contract suite (test_fmu_contract.py)."""

from __future__ import annotations

import hashlib
import re
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from scipy import signal

from tests.helpers import rel, random_sections
from gustfmu.fmu_build import build_fmu, built_digest, ensure_fmu, source_digest
from gustfmu.fmu_run import FmuSession, FmuSimulationError
from gustfmu.pythonfmu_patch import INNER_LIBRARY, PATCHED_SHA256
from gustfmu_physics.lti import HeldInputStepper
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import ModelOptions, SectionParameters

DT = 1e-3


def _gusts(n: int, seed: int) -> dict[str, np.ndarray]:
    t = np.arange(n) * DT
    rng = np.random.default_rng(seed)
    phase = np.clip((t - 0.05) / 0.3, 0, 1)
    return {
        "step": np.where(t >= 0.02, 1.0, 0.0),
        "one_minus_cosine": 0.5 * 2.0 * (1 - np.cos(2 * np.pi * phase)),
        "random": rng.normal(scale=1.5, size=n),
    }


def _physics(params: SectionParameters, w: np.ndarray, options: ModelOptions | None = None) -> dict[str, np.ndarray]:
    model = build_model(params, options)
    _, y = HeldInputStepper(model.select(inputs="w_G")).simulate(w, DT)
    return dict(zip(model.output_names, y.T))


# ------------------------------------------------------------------- the build
def test_fmu_bundles_the_physics_and_the_contract(built_fmu):
    names = zipfile.ZipFile(built_fmu).namelist()
    assert {"resources/gustfmu_physics/model.py", "resources/gustfmu_contract/section.py", "documentation/index.html",
            "binaries/linux64/GustSection.so"} <= set(names)
    assert {f"documentation/GustSection_{s}" for s in ("in.csv", "ref.csv", "ref.opt")} <= set(names)
    page = zipfile.ZipFile(built_fmu).read("documentation/index.html").decode()
    assert "beta - beta_c" in page and "win64" in page and "LD_PRELOAD" in page


def test_the_linux_binary_is_a_guard_in_front_of_the_patched_pythonfmu_library(built_fmu, tmp_path):
    """The guard exports every FMI function pythonfmu's library does; the library beside it is the
    patched one. (What the guard refuses: the host-mistake table of test_fmu_contract.py.)"""
    with zipfile.ZipFile(built_fmu) as z:
        paths = [Path(z.extract(f"binaries/linux64/{name}", tmp_path)) for name in ("GustSection.so", INNER_LIBRARY)]
    assert hashlib.sha256(paths[1].read_bytes()).hexdigest() == PATCHED_SHA256

    def exported(path: Path) -> set[str]:
        table = subprocess.run(["nm", "-D", "--defined-only", str(path)], capture_output=True, text=True, check=True)
        return {line.split()[-1] for line in table.stdout.splitlines() if " T fmi2" in line}

    assert exported(paths[0]) == exported(paths[1]) and len(exported(paths[1])) == 34
    guid = read_model_description(str(built_fmu)).guid
    assert guid.encode() in paths[0].read_bytes()


def test_build_is_repeatable_and_stale_builds_are_rebuilt(built_fmu, tmp_path):
    other = build_fmu(tmp_path / "again.fmu")

    def description(path):
        xml = zipfile.ZipFile(path).read("modelDescription.xml").decode()
        return re.sub(r'(guid|generationDateAndTime)="[^"]*"', "", xml)

    assert description(other) == description(built_fmu)
    assert built_digest(other) == source_digest()
    stale = tmp_path / "stale.fmu"  # a stamped build of other sources: rebuilt
    with zipfile.ZipFile(other) as zin, zipfile.ZipFile(stale, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item, b'{"source_digest": "0"}' if item.filename == "resources/gustfmu_build.json" else data)
    assert built_digest(stale) == "0"
    assert built_digest(ensure_fmu(stale)) == source_digest()
    assert built_digest(ensure_fmu(tmp_path / "missing.fmu")) == source_digest()


def test_fmus_the_project_did_not_build_are_never_overwritten(tmp_path, native_fmu):
    """Only the project's own stamped builds are rebuilt: another FMU is used as it is, and a
    file that is no FMU is refused and left alone."""
    foreign = tmp_path / "N.fmu"
    foreign.write_bytes(native_fmu.read_bytes())
    assert ensure_fmu(foreign) == foreign and foreign.read_bytes() == native_fmu.read_bytes()
    junk = tmp_path / "notes.fmu"
    junk.write_bytes(b"not an fmu")
    with pytest.raises(ValueError, match="notes.fmu exists and is not an FMU: it is not overwritten"):
        ensure_fmu(junk)
    assert junk.read_bytes() == b"not an fmu"


# ---------------------------------------------------------- tunable parameters
@pytest.mark.parametrize("params", [SectionParameters()] + random_sections(10, seed=7), ids=lambda p: f"U{p.U:.1f}")
def test_fmu_equals_physics_stepping_and_lsim(fmu_session, params):
    n = 1500
    for kind, w in _gusts(n, seed=int(params.U * 1000)).items():
        result = fmu_session.simulate({"w_G": w}, DT, params.as_dict())
        y = _physics(params, w)
        model = build_model(params).select(inputs="w_G")
        _, y_lsim, _ = signal.lsim((model.A, model.B, model.C, model.D), np.append(w, w[-1]), result.time, interp=False)
        for j, name in enumerate(("h", "alpha", "beta")):
            assert rel(result[name], y[name]) <= 1e-10, (kind, name)
            assert rel(result[name], y_lsim[:, j]) <= 1e-8, (kind, name)


def test_options_and_loads_match_physics(fmu_session, paper_params):
    w = _gusts(800, seed=3)["random"]
    for start, options in [
        ({}, ModelOptions()),
        ({"hinge_gust_moment": False}, ModelOptions(hinge_gust_moment=False)),
        ({"printed_gust_moment_sign": True}, ModelOptions(gust_moment_sign="printed")),
    ]:
        result = fmu_session.simulate({"w_G": w}, DT, start)
        y = _physics(paper_params, w, options)
        for name in ("h", "alpha", "beta", "h_ddot", "lift", "M_alpha", "M_beta"):
            assert rel(result[name], y[name]) <= 1e-10, (start, name)


def test_parameters_set_before_initialisation_take_effect(fmu_session, paper_params):
    w = _gusts(600, seed=5)["one_minus_cosine"]
    changed = paper_params.replace(U=20.0, m=50.0, omega_beta=75.0)
    result = fmu_session.simulate({"w_G": w}, DT, {"U": 20.0, "m": 50.0, "omega_beta": 75.0})
    # I_alpha, I_beta, S_beta follow m as in the physics package
    assert rel(result["h"], _physics(changed, w)["h"]) <= 1e-10
    assert rel(result["h"], _physics(paper_params, w)["h"]) > 1e-2
    explicit = paper_params.replace(U=20.0, m=50.0, I_alpha=20.0)
    result = fmu_session.simulate({"w_G": w}, DT, {"U": 20.0, "m": 50.0, "I_alpha": 20.0})
    assert rel(result["h"], _physics(explicit, w)["h"]) <= 1e-10


def test_instances_are_independent(fmu_session, built_fmu):
    w = _gusts(500, seed=12)["random"]
    first = fmu_session.simulate({"w_G": w}, DT, {"U": 25.0})
    with FmuSession(built_fmu) as other:
        other.initialize({"U": 15.0})
        fmu_session.initialize({"U": 25.0})
        mixed_a, mixed_b = [], []
        for k, u in enumerate(w):  # interleaved steps
            fmu_session.step(k * DT, DT, {"w_G": u})
            other.step(k * DT, DT, {"w_G": -u})
            mixed_a.append(fmu_session.outputs()[0])
            mixed_b.append(other.outputs()[0])
    assert np.array_equal(np.array(mixed_a), first["h"][1:])
    alone = FmuSession(built_fmu)
    try:
        assert np.array_equal(alone.simulate({"w_G": -w}, DT, {"U": 15.0})["h"][1:], np.array(mixed_b))
    finally:
        alone.close()


# -------------------------------------------------------------------- faults
@pytest.mark.parametrize(
    "start, fragment",
    [
        ({"U": -3.0}, "`U` = -3.0 is out of range: it must be in (0, 1000)"),
        ({"a": 1.0}, "`a` = 1.0 is out of range: it must be in (-1, 1)"),
        ({"rho": float("nan")}, "`rho` = nan is out of range"),
        ({"S_alpha": 40.0}, "mass matrix of eq (18) is not positive definite"),
    ],
)
def test_bad_parameters_are_reported_at_initialisation(fmu_session, start, fragment):
    with pytest.raises(FmuSimulationError, match="initialisation failed") as info:
        fmu_session.initialize(start)
    assert fragment in str(info.value)
    with pytest.raises(FmuSimulationError, match="step refused: invalid parameters"):
        fmu_session.step(0.0, DT, {"w_G": 0.0})


def test_slave_does_not_load_scipys_uarray(built_fmu, tmp_path):
    """The slave's imports leave out scipy.optimize (and with it scipy's _uarray extension,
    whose teardown corrupts the heap when a native host finalises the embedded Python:
    the ecos host crashed at exit in 6 of 10 runs before)."""
    import sys

    zipfile.ZipFile(built_fmu).extractall(tmp_path)
    probe = ("import sys, GustSection; GustSection.GustSection(instance_name='x').exit_initialization_mode(); "
             "print(sorted(m for m in sys.modules if '_uarray' in m or m == 'scipy.optimize'))")
    proc = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path / "resources", capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "[]"


def test_zero_command_steps_the_gust_only_system_bit_for_bit(fmu_session, paper_params):
    """beta_c = 0 reproduces the gust-only FMU: the states (and h, alpha, beta, the energies) are
    the products of the gust-only step matrix, to the last bit (measured against the previous
    release's FMU, the loads differ by at most 2.4e-16 relative: its output rows were summed in
    another order)."""
    w = _gusts(800, seed=21)["random"]
    result = fmu_session.simulate({"w_G": w, "beta_c": np.zeros_like(w)}, DT)
    model = build_model(paper_params).select(inputs="w_G")
    M = HeldInputStepper(model).step_matrix(DT)
    n = model.n_states
    xuy = np.zeros(M.shape[0])
    h = [0.0]
    for u in w:
        xuy[n] = u
        xuy = np.dot(M, xuy[: n + 1])
        h.append(xuy[0])
    assert np.array_equal(result["h"], np.array(h))


def test_host_mistakes_then_free_do_not_crash_the_host(built_fmu, fmu_session):
    """Setting an output, an unknown value reference or a fixed parameter was fmi2Fatal, and the
    free after it crashed the host in 2 runs of 6: now six runs in a row exit 0."""
    import sys

    fmu_session.initialize()
    fmu_session.step(0.0, DT, {"w_G": 1.0})
    expected = f"{fmu_session.outputs()[0]:.6e}"  # the same step without the mistakes
    script = Path(__file__).parent / "scripts" / "host_mistakes.py"
    for _ in range(6):
        proc = subprocess.run([sys.executable, str(script), str(built_fmu)], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0 and proc.stdout.strip() == expected, proc.stderr[-2000:]


def test_a_freed_instance_leaves_nothing_behind(built_fmu):
    """pythonfmu 0.7.0 executes the slave script again at every fmi2Instantiate, adds the resources
    to sys.path again and releases a reference to the script's namespace that it does not own
    (gustfmu_slave/GustSection.py). After the first instance, another one changes none of these,
    and fmi2FreeInstance frees the slave at once, without waiting for the cyclic collector."""
    import gc
    import sys

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(built_fmu))
    unzipped = extract(str(built_fmu))

    def cycle() -> None:
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName="cycle")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.doStep(0.0, 1e-3)
        slave.terminate()
        slave.freeInstance()

    def slaves() -> int:
        return sum(type(o).__name__ == "SectionSlave" for o in gc.get_objects())

    cycle()
    namespace = sys.modules[md.coSimulation.modelIdentifier].__dict__
    before = (len(sys.path), sys.getrefcount(namespace), slaves())
    gc.disable()
    try:
        for _ in range(3):
            cycle()
        assert (len(sys.path), sys.getrefcount(namespace), slaves()) == before
    finally:
        gc.enable()
