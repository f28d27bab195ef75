"""The FMU contract suite: every back-end (pythonfmu, native FMI 2.0, native FMI 3.0) against the one contract.

Each test runs on both FMUs of the paper's configuration and expects the same outcome:
their variables, units and dependencies, exact stepping of both inputs, live direct
feedthrough, state handling, and the answer to a non-finite input or a bad step size.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from gustfmu.fmu_run import FmuSession, FmuSimulationError, simulate_fmu_checked
from gustfmu_contract.interface import MAX_STEP_SIZE
from gustfmu_contract.section import section_interface
from gustfmu_physics.lti import HeldInputStepper, held_input_matrices
from gustfmu_physics.model import build_model
from tests.helpers import ALL_OUTPUTS, rel

DT = 1e-3
MODEL = build_model()
CONTRACT = section_interface(MODEL)


def _inputs(n: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {"w_G": rng.normal(scale=1.5, size=n), "beta_c": rng.normal(scale=0.02, size=n)}


def _exact(inputs: dict[str, np.ndarray], dt: float | np.ndarray = DT) -> dict[str, np.ndarray]:
    """Every output of the physics package's exact held-input stepping, energies included."""
    u = np.column_stack([inputs.get(name, np.zeros(len(next(iter(inputs.values()))))) for name in MODEL.input_names])
    if np.ndim(dt) == 0:
        x, y = HeldInputStepper(MODEL).simulate(u, dt)
    else:  # variable steps, one exponential each
        x = np.zeros((u.shape[0] + 1, MODEL.n_states))
        for k, h in enumerate(dt):
            Phi, Gamma = held_input_matrices(MODEL.A, MODEL.B, h)
            x[k + 1] = Phi @ x[k] + Gamma @ u[k]
        y = x @ MODEL.C.T + np.vstack([np.zeros(2), u]) @ MODEL.D.T
    held = np.vstack([np.zeros(MODEL.n_inputs), u])
    return dict(zip(MODEL.output_names, y.T)) | dict(zip(MODEL.energy_names, MODEL.strain_energies(x, held).T))


def _run(session: FmuSession, inputs: dict[str, np.ndarray], start: int = 0) -> list[list[float]]:
    out = []
    for k in range(len(next(iter(inputs.values())))):
        session.step((start + k) * DT, DT, {name: float(v[k]) for name, v in inputs.items()})
        out.append(session.outputs())
    return out


# --------------------------------------------------------- model description
def test_fmu_validates(backend):
    _, fmu = backend
    assert validate_fmu(str(fmu)) == []
    fmutool = Path(sys.executable).with_name("fmutool")
    proc = subprocess.run([str(fmutool), "-input", str(fmu), "-check"], capture_output=True, text=True, timeout=120)
    log = proc.stdout + proc.stderr
    version = read_model_description(str(fmu)).fmiVersion[0]
    assert proc.returncode == 0 and f"seems to be compliant with FMI-{version}.0" in log, log
    assert f"No semantic error against the FMI-{version} standard" in log or "No semantic error" in log, log


def test_variables_are_the_contracts(backend):
    name, fmu = backend
    md = read_model_description(str(fmu))
    variables = [v for v in md.modelVariables if v.causality != "independent"]  # FMI 3.0's time
    contract = section_interface(MODEL, freeplay=name == "pythonfmu")  # the native FMU is linear
    assert [v.name for v in variables] == [v.name for v in contract.variables]
    units = {u.name for u in md.unitDefinitions}
    real = "Float64" if md.fmiVersion == "3.0" else "Real"
    for vr, (got, want) in enumerate(zip(variables, contract.variables)):
        assert got.valueReference == vr and got.type == (real if want.type == "Real" else want.type), want.name
        if want.type == "Real":
            assert got.unit == want.unit and got.unit in units, want.name
        frozen = name.startswith("native") and want.causality == "parameter"  # a back-end fact
        assert got.causality == ("local" if frozen else want.causality), want.name
        assert got.description.startswith(want.description) and (("FROZEN" in got.description) == frozen), want.name
    by_name = {v.name: v for v in md.modelVariables}
    if md.fmiVersion == "3.0":  # one independent time variable, past the contract's value references
        assert [(v.name, v.valueReference, v.unit) for v in md.modelVariables if v.causality == "independent"] == \
            [("time", len(CONTRACT.variables), "s")]
        assert md.instantiationToken
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate  # fmpy's names, both versions
    assert (by_name["w_G"].unit, by_name["beta_c"].unit, by_name["h_ddot"].unit) == ("m/s", "rad", "m/s2")
    assert [by_name[n].causality for n in ("w_G", "beta_c")] == ["input", "input"]
    # the physical ranges are open, FMI's min/max inclusive: the nearest doubles inside
    assert (float(by_name["a"].min), float(by_name["a"].max)) == (-1.0 + 2**-53, 1.0 - 2**-53)
    assert float(by_name["U"].start) == 28.6 and md.defaultExperiment.stepSize == "0.001"
    assert md.coSimulation.canHandleVariableCommunicationStepSize and not md.coSimulation.canInterpolateInputs


@pytest.mark.parametrize("other", ["native", "native-fmi3"])
def test_the_model_descriptions_agree_variable_by_variable(built_fmu, native_fmu, native_fmi3_fmu, other):
    python = read_model_description(str(built_fmu)).modelVariables
    native = [v for v in read_model_description(str({"native": native_fmu, "native-fmi3": native_fmi3_fmu}[other]))
              .modelVariables if v.causality != "independent"]
    assert python[-1].name == "beta_freeplay"  # the pythonfmu FMU's freeplay, last; the native FMU is linear
    python = python[:-1]
    assert len(python) == len(native)
    for a, b in zip(python, native):
        kind = "Float64" if b.type == "Float64" else a.type
        assert (a.name, a.valueReference, kind, a.unit) == (b.name, b.valueReference, b.type, b.unit), a.name
        if a.causality == "parameter":  # frozen in the native FMU: a local constant at the same value
            assert (b.causality, b.variability, b.start, b.min, b.max) == ("local", "constant", a.start, a.min, a.max)
            assert b.description == a.description + " (FROZEN at export: export again to change it)"
        else:
            assert (a.causality, a.description, a.start) == (b.causality, b.description, b.start), a.name


def test_dependencies_are_the_direct_feedthrough(backend):
    md = read_model_description(str(backend[1]))
    got = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    assert len(md.outputs) == len(got) == len(ALL_OUTPUTS)
    # from the matrices directly: D for the linear outputs, the spring deflections for the energies
    _, _, D_d = MODEL.spring_deflections()
    rows = dict(zip(MODEL.output_names, MODEL.D)) | dict(zip(MODEL.energy_names, D_d))
    want = {name: {u for u, d in zip(MODEL.input_names, row) if d != 0.0} for name, row in rows.items()}
    assert got == want
    assert got["h"] == set() and got["E_h"] == set()
    assert got["h_ddot"] == {"w_G", "beta_c"} and got["E_beta"] == {"beta_c"}
    assert {u.variable.name for u in md.initialUnknowns} == set(ALL_OUTPUTS)


# ------------------------------------------------------------------ stepping
def test_both_inputs_are_stepped_exactly(backend_session):
    inputs = _inputs(1500, seed=1)
    result = backend_session.simulate(inputs, DT)
    exact = _exact(inputs)
    for name in ALL_OUTPUTS:
        assert rel(result[name], exact[name]) <= 1e-10, name  # measured: 1e-16 (pythonfmu), 3e-12 (native)
    only_command = {"beta_c": inputs["beta_c"]}  # w_G left out: held at its start value
    result = backend_session.simulate(only_command, DT)
    for name in ("h", "beta", "h_ddot", "M_beta", "E_beta"):
        assert rel(result[name], _exact(only_command)[name]) <= 1e-10, name


def test_runs_of_equal_inputs_are_held_exactly(backend_session):
    """simulate sets an input row only when it changes: a gust that stops, a command held over
    runs of steps and a gust that starts again give the exact response all the same."""
    rng = np.random.default_rng(17)
    w = np.repeat(rng.normal(scale=1.5, size=60), 9)
    w[200:400] = 0.0
    inputs = {"w_G": w, "beta_c": np.repeat(rng.normal(scale=0.02, size=20), 27)}
    result = backend_session.simulate(inputs, DT)
    exact = _exact(inputs)
    for name in ("h", "alpha", "beta", "lift", "M_beta", "E_beta"):
        assert rel(result[name], exact[name]) <= 1e-10, name


def test_variable_communication_steps_are_exact(backend_session):
    rng = np.random.default_rng(11)
    steps = rng.uniform(0.2e-3, 3e-3, size=400)
    inputs = _inputs(400, seed=12)
    result = backend_session.simulate(inputs, steps)
    exact = _exact(inputs, steps)
    for name in ("h", "alpha", "beta", "lift", "M_beta"):
        assert rel(result[name], exact[name]) <= 1e-10, name


def test_direct_feedthrough_is_live(backend_session):
    """After fmi2SetReal of an input, an output that depends on it shows it at once; the others do not move."""
    session = backend_session
    session.initialize()
    D = dict(zip(MODEL.output_names, MODEL.D))
    at_rest = dict(zip(ALL_OUTPUTS, session.get_real(ALL_OUTPUTS)))
    assert all(v == 0.0 for v in at_rest.values())
    session.set_inputs({"w_G": 1.0})
    now = dict(zip(ALL_OUTPUTS, session.get_real(ALL_OUTPUTS)))
    assert now["lift"] == pytest.approx(D["lift"][0], rel=1e-12) and now["lift"] != 0.0
    assert now["h_ddot"] == pytest.approx(D["h_ddot"][0], rel=1e-12)
    assert now["h"] == now["beta"] == now["E_beta"] == 0.0
    session.set_inputs({"beta_c": 0.01})
    now = dict(zip(ALL_OUTPUTS, session.get_real(ALL_OUTPUTS)))
    assert now["h_ddot"] == pytest.approx(D["h_ddot"][0] + 0.01 * D["h_ddot"][1], rel=1e-12)
    assert now["M_beta"] == pytest.approx(D["M_beta"][0] + 0.01 * D["M_beta"][1], rel=1e-12)
    k_beta = MODEL.params.structural_stiffness_matrix()[2, 2]
    assert now["E_beta"] == pytest.approx(0.5 * k_beta * 0.01**2, rel=1e-12)  # the spring acts on beta - beta_c
    assert now["beta"] == 0.0 and now["h"] == 0.0


def test_reference_files_replay_through_fmpy(backend):
    """The FMU's own cross-check files (documentation/) through fmpy's simulate_fmu, within RelTol."""
    _, fmu = backend
    stem = read_model_description(str(fmu)).coSimulation.modelIdentifier
    with zipfile.ZipFile(fmu) as z:
        inputs = np.genfromtxt(z.open(f"documentation/{stem}_in.csv"), delimiter=",", names=True)
        ref = np.genfromtxt(z.open(f"documentation/{stem}_ref.csv"), delimiter=",", names=True)
        opt = dict(line.split(", ") for line in z.read(f"documentation/{stem}_ref.opt").decode().splitlines())
    assert inputs.dtype.names == ("time", "w_G", "beta_c") and ref.dtype.names == ("time", *ALL_OUTPUTS)
    assert np.max(np.abs(inputs["beta_c"])) > 0.0 and np.max(np.abs(inputs["w_G"])) > 0.0
    result = simulate_fmu_checked(fmu, inputs["time"], {"w_G": inputs["w_G"], "beta_c": inputs["beta_c"]},
                                  outputs=ALL_OUTPUTS)
    np.testing.assert_allclose(result.time, ref["time"], rtol=0, atol=1e-12)
    for name in ALL_OUTPUTS:
        assert rel(result[name], ref[name]) <= float(opt["RelTol"]), name


# --------------------------------------------------------------------- state
def test_rollback_serialisation_and_reset(backend_session, backend):
    inputs = _inputs(400, seed=9)
    first_half = {n: v[:200] for n, v in inputs.items()}
    second_half = {n: v[200:] for n, v in inputs.items()}
    reference = backend_session.simulate(inputs, DT)
    again = backend_session.simulate(inputs, DT)  # initialize() resets the instance
    assert all(np.array_equal(reference[n], again[n]) for n in ALL_OUTPUTS)
    backend_session.initialize()
    _run(backend_session, first_half)
    state = backend_session.get_state()
    blob = backend_session.serialize_state(state)
    rest = _run(backend_session, second_half, start=200)
    backend_session.set_state(state)
    backend_session.free_state(state)
    assert _run(backend_session, second_half, start=200) == rest
    assert np.array_equal(np.array([r[0] for r in rest]), reference["h"][201:])
    with FmuSession(backend[1], outputs=ALL_OUTPUTS) as fresh:
        fresh.initialize()
        restored = fresh.deserialize_state(blob)
        fresh.set_state(restored)
        fresh.free_state(restored)
        # the restored instance holds the inputs in force too: live outputs before any set
        assert fresh.outputs() == [reference[n][200] for n in ALL_OUTPUTS]
        assert _run(fresh, second_half, start=200) == rest


# -------------------------------------------------------------------- faults
@pytest.mark.parametrize("name", ["w_G", "beta_c"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf], ids=["nan", "inf", "-inf"])
def test_non_finite_input_is_discarded_and_state_kept(backend_session, name, bad):
    inputs = _inputs(300, seed=13)
    reference = backend_session.simulate(inputs, DT)
    backend_session.initialize()
    before = _run(backend_session, {n: v[:100] for n, v in inputs.items()})
    good = dict(zip(ALL_OUTPUTS, backend_session.outputs()))
    backend_session.set_inputs({name: bad})
    live = dict(zip(ALL_OUTPUTS, backend_session.outputs()))
    depends = {v.name: name in v.depends_on for v in CONTRACT.outputs}
    assert all(np.isnan(live[n]) or np.isinf(live[n]) if depends[n] else live[n] == good[n] for n in ALL_OUTPUTS)
    with pytest.raises(FmuSimulationError) as info:
        backend_session.step(100 * DT, DT, {name: bad})
    assert f"input {name} = {bad:g} at t = 0.1" in str(info.value) and "step discarded, state kept" in str(info.value)
    after = _run(backend_session, {n: v[100:] for n, v in inputs.items()}, start=100)  # from the last good state
    assert np.array_equal(np.array([row[0] for row in before + after]), reference["h"][1:])


@pytest.mark.parametrize("step", [0.0, -1e-3, np.nan, np.inf, MAX_STEP_SIZE * (1 + 1e-15), 1e300])
def test_bad_step_size_is_refused_and_state_kept(backend_session, step):
    inputs = _inputs(200, seed=14)
    reference = backend_session.simulate(inputs, DT)
    backend_session.initialize()
    before = _run(backend_session, {n: v[:50] for n, v in inputs.items()})
    message = f"communication step size {step:g} at t = 0.05 s must be > 0 and at most {MAX_STEP_SIZE:g} s"
    with pytest.raises(FmuSimulationError, match=re.escape(message)):
        backend_session.step(50 * DT, step, {n: float(v[50]) for n, v in inputs.items()})
    after = _run(backend_session, {n: v[50:] for n, v in inputs.items()}, start=50)
    assert np.array_equal(np.array([row[0] for row in before + after]), reference["h"][1:])


def test_the_longest_step_is_taken(backend_session, paper_params):
    """A step of MAX_STEP_SIZE is the stable section's steady state for the held inputs, in every back-end."""
    backend_session.initialize()
    backend_session.step(0.0, MAX_STEP_SIZE, {"w_G": 1.0, "beta_c": 0.0})
    outputs = dict(zip(ALL_OUTPUTS, backend_session.outputs()))
    x = -np.linalg.solve(MODEL.A, MODEL.B[:, 0])
    steady = dict(zip(MODEL.output_names, MODEL.C @ x + MODEL.D[:, 0]))
    assert rel([outputs[n] for n in ("h", "alpha", "beta")], np.array([steady[n] for n in ("h", "alpha", "beta")])) <= 1e-9


# ------------------------------------------------------------- host mistakes
def _set_real(session: FmuSession, vr: int, value: float) -> None:
    (session.fmu.setReal if session.fmi_version == 2 else session.fmu.setFloat64)([vr], [value])


def _refused_or_logged(session: FmuSession, call) -> str:
    """Run a call FMI forbids: the native FMU answers fmi2Error/fmi3Error, the pythonfmu FMU (which
    pythonfmu 0.7.0 lets answer only OK or Fatal) logs an error and ignores it; either way the
    message names the value reference and the instance stays usable."""
    from fmpy.fmi1 import FMICallException

    count = len(session.messages)
    try:
        call()
    except (FMICallException, FmuSimulationError):
        pass
    errors = [m.message for m in session.messages[count:] if m.status in ("error", "discard")]
    assert errors, "the mistake went unreported"
    return errors[-1]


def test_host_mistakes_are_errors_the_host_survives(backend_session):
    session = backend_session
    inputs = _inputs(60, seed=15)
    reference = session.simulate(inputs, DT)
    session.initialize()
    before = _run(session, {n: v[:30] for n, v in inputs.items()})
    message = _refused_or_logged(session, lambda: _set_real(session, session.variables["h"].valueReference, 1.0))
    assert f"value reference {session.variables['h'].valueReference}" in message
    assert "value reference 99999" in _refused_or_logged(session, lambda: _set_real(session, 99999, 1.0))
    U = session.variables["U"].valueReference
    assert f"value reference {U}" in _refused_or_logged(session, lambda: _set_real(session, U, 30.0)) or \
        "parameter U is fixed" in session.messages[-1].message
    after = _run(session, {n: v[30:] for n, v in inputs.items()}, start=30)  # usable, parameters unchanged
    assert np.array_equal(np.array([row[0] for row in before + after]), reference["h"][1:])
    session.fmu.terminate()
    _refused_or_logged(session, lambda: session.step(60 * DT, DT))  # no step after fmi2Terminate
    session.initialize()  # reset: usable again
    assert _run(session, {n: v[:30] for n, v in inputs.items()}) == before


# -------------------------------------------------------------------- memory
#: Growth of the resident memory over 1000 instantiate/run/free cycles after the first [MB].
#: pythonfmu 0.7.0's fmi2Instantiate keeps about 0.9 kB of Python objects an instance that no
#: slave can release (gustfmu_slave/GustSection.py): measured 1.3 MB, against 9.6 MB before the
#: slave script bound its class once and held the slave weakly. The native back-ends: 0.02 MB.
MEMORY_GROWTH_CAP_MB = {"pythonfmu": 2.0, "native": 1.0, "native-fmi3": 1.0}


def _run_c_host(backend, fmi_host: Path, folder: Path, *arguments: str,
                env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """The C host ``tests/scripts/fmi_host.c`` on the back-end's FMU, unzipped into ``folder``, with all
    outputs; the pythonfmu FMU gets this interpreter's libpython preloaded unless ``env`` is given."""
    from tests.second_hosts import ecos_environment

    name, fmu = backend
    if env is None and name == "pythonfmu":
        env = ecos_environment()
    md = read_model_description(str(fmu))
    unzipped = folder / "fmu"
    zipfile.ZipFile(fmu).extractall(unzipped)
    platform = "linux64" if md.fmiVersion == "2.0" else "x86_64-linux"
    library = unzipped / "binaries" / platform / f"{md.coSimulation.modelIdentifier}.so"
    resources = f"file://{unzipped}/resources" if md.fmiVersion == "2.0" else f"{unzipped}/resources/"
    first = CONTRACT.value_reference(ALL_OUTPUTS[0])
    return subprocess.run([str(fmi_host), md.fmiVersion[0], str(library), resources, md.guid, str(first),
                           str(len(ALL_OUTPUTS)), *arguments], capture_output=True, text=True, timeout=600, env=env)


#: Host mistakes: calls FMI forbids, made by the C host (``fmi_host --mistake NAME``), and what every
#: back-end answers. Before: pythonfmu's binary aborted (std::logic_error) or segfaulted on the
#: instantiations, accepted the wrong GUID, segfaulted on the NULL state, the pythonfmu FMU answered
#: the 1e300 s step with OK and a NaN state (the native ones with their steady state: now both refuse
#: steps above MAX_STEP_SIZE), and every FMU crashed on the second free.
#: A new case is a row here and a branch in fmi_host.c.
HOST_MISTAKES = {
    "null-resources": "instance: NULL",
    "empty-resources": "instance: NULL",
    "missing-resources": "instance: NULL",
    "http-resources": "instance: NULL",
    "null-name": "instance: NULL",
    "wrong-token": "instance: NULL",  # the GUID (FMI 2.0) or the instantiation token (FMI 3.0)
    "free-null-state": "instance: live\nfree NULL state: 0 0",  # ignored, as FMI says: OK
    "huge-step": "instance: live\nstep 1e300: 2, state kept: yes",  # discarded, then the next step is OK
    "double-free": "instance: live\nfreed twice",
}


@pytest.mark.parametrize("mistake", HOST_MISTAKES)
def test_host_mistakes_in_a_c_host_are_refused_and_survived(backend, fmi_host, tmp_path, mistake):
    proc = _run_c_host(backend, fmi_host, tmp_path, "--mistake", mistake)
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])
    assert proc.stdout.strip() == HOST_MISTAKES[mistake], proc.stderr[-2000:]
    if HOST_MISTAKES[mistake] == "instance: NULL":  # refused with an error message
        assert "[3 logStatusError]" in proc.stderr, proc.stderr[-2000:]


def test_a_host_without_python_is_told_why(built_fmu, fmi_host, tmp_path):
    """Without libpython in the process the pythonfmu FMU cannot run; the guard says so (the stock
    binary failed to load or crashed silently). The mistake named is never reached."""
    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    proc = _run_c_host(("pythonfmu", built_fmu), fmi_host, tmp_path, "--mistake", "double-free", env=env)
    assert proc.returncode == 0 and proc.stdout.strip() == "instance: NULL", proc.stderr[-2000:]
    assert "undefined symbol: _Py" in proc.stderr and "LD_PRELOAD of libpython3.11" in proc.stderr


def test_memory_per_instance_stays_flat(backend, fmi_host, tmp_path):
    """1001 cycles of instantiate, 10 steps, terminate and free in the C host, which has no Python
    garbage of its own to blur the measurement."""
    name = backend[0]
    table = tmp_path / "inputs.csv"
    table.write_text("".join(f"{DT},{w},{b}\n" for w, b in zip(*_inputs(10, seed=16).values())))
    proc = _run_c_host(backend, fmi_host, tmp_path, str(table), "1001")
    assert proc.returncode == 0, proc.stderr[-2000:]
    once, last = (float(v) for v in proc.stderr.strip().splitlines()[-1].removeprefix("resident MB:").split())
    assert last - once <= MEMORY_GROWTH_CAP_MB[name], (once, last)
