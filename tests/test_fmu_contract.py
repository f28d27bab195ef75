"""The FMU contract suite: every back-end (pythonfmu, native FMI 2.0, native FMI 3.0) against the one contract.

Each test runs on both FMUs of the paper's configuration and expects the same outcome:
their variables, units and dependencies, exact stepping of both inputs, live direct
feedthrough, state handling, and the answer to a non-finite input or a bad step size.
"""

from __future__ import annotations

import ctypes
import os
import re
import subprocess
import sys
import urllib.parse
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from gustfmu.fmu_run import FmuSession, FmuSimulationError, simulate_fmu_checked
from gustfmu.native_export import export_native
from gustfmu_contract.interface import MAX_STEP_SIZE
from gustfmu_contract.section import section_interface, state_name
from gustfmu_physics.lti import HeldInputStepper, held_input_matrices
from gustfmu_physics.model import build_model
from tests.helpers import ALL_OUTPUTS, ModelExchange, rel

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
    # the native FMU is linear, and has model exchange: its states and their derivatives come last
    contract = section_interface(MODEL, freeplay=name == "pythonfmu", model_exchange=name != "pythonfmu")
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
            [("time", len(contract.variables), "s")]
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
    assert [v.name for v in native[len(python):]] == \
        [state_name(n) for n in MODEL.state_names] + [f"der({state_name(n)})" for n in MODEL.state_names]
    native = native[:len(python)]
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
    # on the inputs (the native FMUs' outputs depend on their states too: the model-exchange tests)
    got = {u.variable.name: {d.name for d in u.dependencies if d.causality == "input"} for u in md.outputs}
    assert len(md.outputs) == len(got) == len(ALL_OUTPUTS)
    # from the matrices directly: D for the linear outputs, the spring deflections for the energies
    _, _, D_d = MODEL.spring_deflections()
    rows = dict(zip(MODEL.output_names, MODEL.D)) | dict(zip(MODEL.energy_names, D_d))
    want = {name: {u for u, d in zip(MODEL.input_names, row) if d != 0.0} for name, row in rows.items()}
    assert got == want
    assert got["h"] == set() and got["E_h"] == set()
    assert got["h_ddot"] == {"w_G", "beta_c"} and got["E_beta"] == {"beta_c"}
    assert set(ALL_OUTPUTS) <= {u.variable.name for u in md.initialUnknowns}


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


def test_the_identification_realizes_the_section(backend):
    """The identification of each back-end (gustfmu.identification: linearity, the realization of 20 s
    at 10 ms, its check at the step) gives the section itself: its realization's impulse response at
    1 ms over 60 s, three times the record it was made from, equals the model's to 1e-10, and so
    does its frequency response (the Wagner and Kussner lags near -1.13 1/s, 0.6 % apart, are
    ill-conditioned as a pair: their poles alone may move by 5e-3 with the response unchanged)."""
    from gustfmu.identification import BlackBox, identify
    from gustfmu_physics.lti import held_discretisation

    outputs = ("h", "beta", "h_ddot", "M_beta")
    with BlackBox(backend[1], "w_G", outputs, {}) as box:
        ident = identify(box, dt=DT, duration=60.0)
    assert ident.checks["realization"]["used"] and ident.checks["realization"]["check"]["error"] <= 1e-10
    section = MODEL.select(outputs, "w_G")
    exact = held_discretisation(section, DT).impulse_response(ident.g.shape[0])
    assert np.max(np.abs(ident.g - exact) / np.max(np.abs(exact), axis=0)) <= 1e-10
    assert ident.realization.n_states == MODEL.A.shape[0]
    for omega in (0.5, 29.0, 130.0):
        expected = section.transfer(1j * omega)[:, 0]
        assert np.max(np.abs(ident.realization.transfer(1j * omega)[:, 0] / expected - 1)) <= 1e-8, omega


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
                env: dict[str, str] | None = None, resources: str | None = None) -> subprocess.CompletedProcess:
    """The C host ``tests/scripts/fmi_host.c`` on the back-end's FMU, unzipped into ``folder``, with all
    outputs; the pythonfmu FMU gets this interpreter's libpython preloaded unless ``env`` is given. The
    resource location is the FMU's own unless ``resources`` is given."""
    from tests.second_hosts import ecos_environment

    name, fmu = backend
    if env is None and name == "pythonfmu":
        env = ecos_environment()
    md = read_model_description(str(fmu))
    unzipped = folder / "fmu"
    zipfile.ZipFile(fmu).extractall(unzipped)
    platform = "linux64" if md.fmiVersion == "2.0" else "x86_64-linux"
    library = unzipped / "binaries" / platform / f"{md.coSimulation.modelIdentifier}.so"
    if resources is None:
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


def test_the_resource_location_is_read_as_a_file_uri(backend, fmi_host, tmp_path):
    """FMI 2.0's resource location is a file: URI (RFC 8089), read by one function for the pythonfmu and the
    native FMU (``fmi2_strings.c``): the FMU unzipped into a folder whose name holds a space and a '%'
    instantiates from each spelling of its percent-encoded URI; a location that names no local folder is
    refused (NULL) with the reason logged. Before, the native FMU decoded ``%zz`` as a NUL and read
    ``file://example.org/x`` as the path ``example.org/x``. (Windows' drive letters: the DLL's run under
    Wine in test_native_platforms.py.)"""
    if backend[0] == "native-fmi3":
        pytest.skip("FMI 3.0 takes the resources as a native path")
    folder = tmp_path / "a b%c"
    path = urllib.parse.quote(f"{folder}/fmu/resources")
    assert "%20" in path and "%25" in path
    for uri in (f"file://{path}", f"file://localhost{path}", f"FILE://LocalHost{path}", f"file:{path}",
                f"file://{path}/"):
        proc = _run_c_host(backend, fmi_host, folder, "--mistake", "none", resources=uri)
        assert proc.stdout.strip() == "instance: live", (uri, proc.stderr[-2000:])
    for uri, reason in ((f"file://example.org{path}", "names a host other than localhost"),
                        (f"file://{path[:-2]}%zz", "holds a bad %%-escape"),
                        (f"file://{path}%00", "holds a bad %%-escape"),
                        (path, "is not a file: URI of a local folder"),
                        ("file://localhost", "names no absolute path")):
        proc = _run_c_host(backend, fmi_host, folder, "--mistake", "none", resources=uri)
        assert proc.stdout.strip() == "instance: NULL", uri
        assert f"the resource location {uri.replace('%', '%%')} {reason}" in proc.stderr, (uri, proc.stderr[-2000:])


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


# ------------------------------------------ model exchange, directional derivatives
STATES = [state_name(n) for n in MODEL.state_names]
DERIVATIVES = [f"der({x})" for x in STATES]
LINEAR = list(MODEL.output_names)


def _native_only(backend) -> Path:
    """The native FMUs provide model exchange and directional derivatives; the pythonfmu FMU
    (pythonfmu 0.7.0 has neither) declares none, which is checked, then the test is skipped."""
    name, fmu = backend
    md = read_model_description(str(fmu))
    if name == "pythonfmu":
        assert md.modelExchange is None and not md.coSimulation.providesDirectionalDerivative
        pytest.skip("pythonfmu 0.7.0: co-simulation only, no directional derivatives (declared so)")
    assert md.modelExchange is not None and md.coSimulation is not None  # the default export has both
    return fmu


@pytest.fixture
def model_exchange(backend, tmp_path):
    instance = ModelExchange(_native_only(backend), tmp_path)
    yield instance
    instance.free()


def test_model_exchange_structure_is_the_state_space(backend):
    """12 continuous states with their derivatives, and every dependency read off A, B, C, D."""
    md = read_model_description(str(_native_only(backend)))
    assert md.numberOfContinuousStates == 12 and md.numberOfEventIndicators == 0
    assert [d.variable.name for d in md.derivatives] == DERIVATIVES
    assert [d.variable.derivative.name for d in md.derivatives] == STATES
    knowns = np.array(list(MODEL.input_names) + STATES)
    rows = np.hstack([np.vstack([MODEL.B, MODEL.D]), np.vstack([MODEL.A, MODEL.C])])
    want = dict(zip(DERIVATIVES + LINEAR, (set(knowns[row != 0.0]) for row in rows)))
    got = {u.variable.name: {d.name for d in u.dependencies} for u in md.derivatives + md.outputs}
    assert {k: got[k] for k in want} == want
    assert got["h"] == {"x.h"} and got["der(x.h)"] == {"x.h_dot"} and got["E_beta"] == {"x.beta", "beta_c"}
    assert {u.variable.name for u in md.initialUnknowns} == set(ALL_OUTPUTS) | set(DERIVATIVES)
    # the standards' names (fmpy 0.3.32 reads FMI 3.0's under FMI 2.0's singular and misses it)
    from xml.etree import ElementTree

    root = ElementTree.fromstring(zipfile.ZipFile(backend[1]).read("modelDescription.xml"))
    flags = {"2.0": {"providesDirectionalDerivative": "true"},
             "3.0": {"providesDirectionalDerivatives": "true", "providesAdjointDerivatives": "true"}}[md.fmiVersion]
    for element in (root.find("ModelExchange"), root.find("CoSimulation")):
        assert {k: element.get(k) for k in flags} == flags


def test_derivatives_and_outputs_are_the_state_space(model_exchange):
    rng = np.random.default_rng(21)
    k, C_d, D_d = MODEL.spring_deflections()
    for _ in range(5):
        x, u = rng.normal(size=12), rng.normal(size=2) * (1.0, 0.02)
        model_exchange.set(0.3, x, dict(zip(MODEL.input_names, u)))
        assert rel(model_exchange.derivatives(), MODEL.A @ x + MODEL.B @ u) <= 1e-14
        assert rel(model_exchange.get(DERIVATIVES), MODEL.A @ x + MODEL.B @ u) <= 1e-14
        assert rel(model_exchange.get(LINEAR), MODEL.C @ x + MODEL.D @ u) <= 1e-13
        assert rel(model_exchange.get(MODEL.energy_names), 0.5 * k * (C_d @ x + D_d @ u) ** 2) <= 1e-13
        assert np.array_equal(model_exchange.get(STATES), x)


def test_directional_derivatives_are_the_matrices_and_the_finite_differences(model_exchange):
    """In model exchange: d(der x, y)/d(x, u) = [[A, B], [C, D]] to 1e-12, and central finite
    differences of the derivatives and outputs to 1e-6 (the energies', quadratic, included)."""
    me = model_exchange
    rng = np.random.default_rng(22)
    x, u = rng.normal(size=12), rng.normal(size=2) * (1.0, 0.02)
    inputs = dict(zip(MODEL.input_names, u))
    me.set(0.1, x, inputs)
    unknowns, knowns = DERIVATIVES + list(ALL_OUTPUTS), STATES + list(MODEL.input_names)
    J = me.jacobian(unknowns, knowns)
    for rows, cols, block in (((0, 12), (0, 12), MODEL.A), ((0, 12), (12, 14), MODEL.B),
                              ((12, 22), (0, 12), MODEL.C), ((12, 22), (12, 14), MODEL.D)):
        got = J[rows[0]:rows[1], cols[0]:cols[1]]
        assert np.max(np.abs(got - block)) <= 1e-12 * np.max(np.abs(block)), (rows, cols)
    z0 = np.concatenate([x, u])
    for j in range(14):
        h = 1e-6 * max(1.0, abs(z0[j]))
        values = []
        for sign in (1.0, -1.0):
            z = z0.copy()
            z[j] += sign * h
            me.set(0.1, z[:12], dict(zip(MODEL.input_names, z[12:])))
            values.append(np.concatenate([me.derivatives(), me.get(ALL_OUTPUTS)]))
        difference = (values[0] - values[1]) / (2 * h)
        scale = np.maximum(np.abs(J[:, j]), 1e-300)
        close = np.abs(difference - J[:, j]) <= 1e-6 * np.maximum(scale, np.max(np.abs(J), axis=1))
        assert close.all(), (knowns[j], np.array(unknowns)[~close])
    if me.version == 3:  # the adjoint: J^T seed
        seed = rng.normal(size=len(unknowns))
        me.set(0.1, x, inputs)
        adjoint = me.fmu.getAdjointDerivative([me.vr[n] for n in unknowns], [me.vr[n] for n in knowns], list(seed),
                                              nSensitivity=len(knowns))
        assert rel(adjoint, J.T @ seed) <= 1e-13


def test_cosimulation_directional_derivatives_are_C_and_D(backend_session, backend):
    """In co-simulation: the outputs' derivatives with respect to the inputs (D) and the states (C) at the
    current state."""
    _native_only(backend)
    session = backend_session
    session.initialize()
    session.step(0.0, DT, {"w_G": 1.0, "beta_c": 0.01})
    vr = {n: session.variables[n].valueReference for n in (*LINEAR, *MODEL.input_names, *STATES)}
    for knowns, block in ((list(MODEL.input_names), MODEL.D), (STATES, MODEL.C)):
        J = np.column_stack([session.fmu.getDirectionalDerivative([vr[n] for n in LINEAR], [vr[n] for n in knowns],
                                                                  list(np.eye(len(knowns))[j]))
                             for j in range(len(knowns))])
        assert np.max(np.abs(J - block)) <= 1e-12 * np.max(np.abs(block))


def test_model_exchange_takes_continuous_inputs(model_exchange):
    """The inputs enter without sampling: integrated by a host that sets them at every evaluation
    (linear between samples 10 ms apart), the outputs equal the exact continuous response of the
    piecewise-linear input (scipy's lsim with interp=True) to 1e-6 relative."""
    from scipy import integrate, signal

    me = model_exchange
    t = np.arange(0, 1.0 + 1e-12, 0.01)
    rng = np.random.default_rng(23)
    u = np.column_stack([rng.normal(size=t.size), 0.02 * rng.normal(size=t.size)])
    u[0] = 0.0

    def inputs(time: float) -> dict[str, float]:
        return {name: float(np.interp(time, t, u[:, j])) for j, name in enumerate(MODEL.input_names)}

    def f(time: float, x: np.ndarray) -> np.ndarray:
        me.set(time, x, inputs(time))
        return me.derivatives()

    solution = integrate.solve_ivp(f, (0.0, t[-1]), np.zeros(12), method="DOP853", t_eval=t, rtol=1e-12, atol=1e-15)
    outputs = []
    for k, time in enumerate(t):
        me.set(time, solution.y[:, k], inputs(time))
        outputs.append(me.get(LINEAR))
    _, exact, _ = signal.lsim((MODEL.A, MODEL.B, MODEL.C, MODEL.D), u, t, interp=True)
    for j, name in enumerate(LINEAR):
        assert rel(np.array(outputs)[:, j], exact[:, j]) <= 1e-6, name  # measured: 2e-9


def test_cvode_in_fmpy_equals_cosimulation_for_held_inputs(backend):
    """fmpy's simulate_fmu of the model-exchange interface with CVode at tight tolerances, the input
    held over each step by a step at every sample (fmpy's input events), equals the co-simulation
    interface (and the exact held-input response) to 1e-6 relative."""
    fmu = _native_only(backend)
    steps = 400
    inputs = _inputs(steps, seed=24)
    t = np.arange(steps + 1) * DT
    rows = [(t[0], inputs["w_G"][0], inputs["beta_c"][0])]
    for k in range(1, steps):
        rows += [(t[k], inputs["w_G"][k - 1], inputs["beta_c"][k - 1]), (t[k], inputs["w_G"][k], inputs["beta_c"][k])]
    rows.append((t[-1], inputs["w_G"][-1], inputs["beta_c"][-1]))
    table = np.array(rows, dtype=[("time", float), ("w_G", float), ("beta_c", float)])
    from fmpy import simulate_fmu

    me = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-11, stop_time=t[-1],
                      output_interval=DT, input=table, output=list(ALL_OUTPUTS))
    _, first = np.unique(me["time"], return_index=True)  # at a step: the value before it, as co-simulation
    assert np.allclose(me["time"][first], t, rtol=0, atol=1e-12)
    cs = simulate_fmu_checked(fmu, t, {n: np.append(v, v[-1]) for n, v in inputs.items()}, outputs=ALL_OUTPUTS)
    exact = _exact(inputs)
    for name in ("h", "alpha", "beta", "h_dot", "E_h"):  # the states' outputs
        assert rel(me[name][first], cs[name]) <= 1e-6, name
        assert rel(me[name][first], exact[name]) <= 1e-6, name
    for name in ("lift", "M_alpha", "h_ddot", "E_beta"):  # direct feedthrough: after the first step
        assert rel(me[name][first][1:], cs[name][1:]) <= 1e-6, name


def _do_step(me: ModelExchange):
    """A co-simulation step on a model-exchange instance, straight through the binary (fmpy's FMU2Model
    and FMU3Model have no doStep); it must answer an error."""
    def call() -> None:
        flags = [ctypes.c_bool() for _ in range(3)]
        extra = [ctypes.byref(f) for f in flags] + [ctypes.byref(ctypes.c_double())] if me.version == 3 else []
        status = getattr(me.fmu.dll, f"fmi{me.version}DoStep")(ctypes.c_void_p(me.fmu.component), ctypes.c_double(0.0),
                                                                ctypes.c_double(DT), ctypes.c_int(1), *extra)
        assert status == 3  # fmi2Error, fmi3Error
    return call


def test_model_exchange_refuses_cleanly(model_exchange, backend, tmp_path):
    """What an instance is not for is an error it survives: a co-simulation step in model exchange, a
    state set outside continuous-time mode, a wrong state count, a parameter as a known; a non-finite
    input discards the derivatives; a co-simulation-only FMU refuses model exchange."""
    from fmpy.fmi1 import FMICallException

    me = model_exchange
    x = np.random.default_rng(25).normal(size=12)
    me.set(0.0, x, {"w_G": 0.5})
    calls = {
        "DoStep is not allowed in continuous-time mode of a model-exchange instance": _do_step(me),
        "is not allowed for value reference": lambda: me._set([me.vr["x.h"]], [1.0]),
        "13 continuous states given, the FMU has 12": lambda: me.fmu.setContinuousStates((ctypes.c_double * 13)(), 13),
        f"value reference {me.vr['U']} is not an input or a state":
            lambda: me.fmu.getDirectionalDerivative([me.vr["h"]], [me.vr["U"]], [1.0]),
        f"value reference {me.vr['w_G']} is not an output or a state derivative":
            lambda: me.fmu.getDirectionalDerivative([me.vr["w_G"]], [me.vr["x.h"]], [1.0]),
    }
    for message, call in calls.items():
        before = len(me.messages)
        try:
            call()
        except (FMICallException, Exception):
            pass
        assert any(message in m for m in me.messages[before:]), (message, me.messages[before:])
    assert rel(me.derivatives(), MODEL.A @ x + MODEL.B @ np.array([0.5, 0.0])) <= 1e-14  # still usable
    me.set(0.0, x, {"w_G": np.nan})
    with pytest.raises(FMICallException):
        me.derivatives()
    assert "input w_G = nan at t = 0 s is not finite" in me.messages[-1]
    cs_only = export_native(out=tmp_path / "cs.fmu", cache=tmp_path / "cache", platforms=("linux",),
                            interface="cs", fmi_version=me.version)
    assert read_model_description(str(cs_only)).modelExchange is None
    from fmpy import extract
    from fmpy.fmi2 import FMU2Model
    from fmpy.fmi3 import FMU3Model

    md = read_model_description(str(cs_only))
    refused = (FMU2Model if me.version == 2 else FMU3Model)(
        guid=md.guid, unzipDirectory=extract(str(cs_only), unzipdir=str(tmp_path / "cs")),
        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="refused")
    # our own logger: fmpy's default one may hold a callback of an earlier simulate_fmu that is gone
    with pytest.raises(Exception, match="nstantiate"):  # the binary returns NULL: fmpy raises
        refused.instantiate(**({"callbacks": me._callbacks} if me.version == 2 else
                               {"logMessage": lambda _e, _s, _c, message: me.messages.append(message.decode())}))
    assert "model exchange is not supported by this FMU: it was exported for co-simulation only" in me.messages[-1]
