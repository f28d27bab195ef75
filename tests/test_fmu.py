"""The GustSection FMU under fmpy: build, model description, exact stepping, state, faults."""

from __future__ import annotations

import re
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from scipy import signal

from tests.helpers import ALL_OUTPUTS, random_sections
from gustfmu.fmu_build import build_fmu, built_digest, ensure_fmu, source_digest
from gustfmu.fmu_run import FmuSession, FmuSimulationError, simulate_fmu_checked
from gustfmu_physics.lti import HeldInputStepper, held_input_matrices
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import PARAMETER_INFO, ModelOptions, SectionParameters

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


def _physics(params: SectionParameters, w: np.ndarray, options: ModelOptions | None = None) -> np.ndarray:
    _, y = HeldInputStepper(build_model(params, options)).simulate(w, DT)
    return y


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _start_values(params: SectionParameters) -> dict[str, float]:
    return params.as_dict()


# ------------------------------------------------------------------- the build
def test_fmu_validates(built_fmu):
    assert validate_fmu(str(built_fmu)) == []
    fmutool = Path(sys.executable).with_name("fmutool")
    proc = subprocess.run([str(fmutool), "-input", str(built_fmu), "-check"], capture_output=True, text=True, timeout=120)
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0 and "seems to be compliant with FMI-2.0" in log and "No semantic error" in log, log


def test_model_description_has_units_limits_and_initial_unknowns(built_fmu):
    md = read_model_description(str(built_fmu))
    assert md.coSimulation.modelIdentifier == "GustSection"
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert not md.coSimulation.canInterpolateInputs
    units = {u.name for u in md.unitDefinitions}
    by_name = {v.name: v for v in md.modelVariables}
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit in units, v.name
    assert by_name["w_G"].causality == "input" and by_name["w_G"].unit == "m/s"
    assert [by_name[n].unit for n in ("h", "alpha", "beta")] == ["m", "rad", "rad"]
    # the physical ranges are open, FMI's min/max inclusive: the nearest doubles inside
    assert by_name["U"].unit == "m/s" and by_name["U"].start == "28.6" and float(by_name["U"].min) == 5e-324
    assert (float(by_name["a"].min), float(by_name["a"].max)) == (-1.0 + 2**-53, 1.0 - 2**-53)
    assert set(PARAMETER_INFO) | {"hinge_gust_moment", "printed_gust_moment_sign"} <= {
        v.name for v in md.modelVariables if v.causality == "parameter"
    }
    assert {u.variable.name for u in md.initialUnknowns} == set(ALL_OUTPUTS)
    assert md.defaultExperiment.stepSize == "0.001"
    names = zipfile.ZipFile(built_fmu).namelist()
    assert "documentation/index.html" in names and "resources/gustfmu_physics/model.py" in names
    assert {f"documentation/GustSection_{s}" for s in ("in.csv", "ref.csv", "ref.opt")} <= set(names)


def test_build_is_repeatable_and_stale_builds_are_rebuilt(built_fmu, tmp_path):
    other = build_fmu(tmp_path / "again.fmu")

    def description(path):
        xml = zipfile.ZipFile(path).read("modelDescription.xml").decode()
        return re.sub(r'(guid|generationDateAndTime)="[^"]*"', "", xml)

    assert description(other) == description(built_fmu)
    assert built_digest(other) == source_digest()
    stale = tmp_path / "stale.fmu"
    stale.write_bytes(b"not an fmu")
    assert built_digest(stale) is None
    assert built_digest(ensure_fmu(stale)) == source_digest()


# ----------------------------------------------------------- exact stepping
@pytest.mark.parametrize("params", [SectionParameters()] + random_sections(10, seed=7), ids=lambda p: f"U{p.U:.1f}")
def test_fmu_equals_physics_stepping_and_lsim(fmu_session, params):
    n = 1500
    for kind, w in _gusts(n, seed=int(params.U * 1000)).items():
        result = fmu_session.simulate(w, DT, _start_values(params))
        y = _physics(params, w)
        model = build_model(params)
        _, y_lsim, _ = signal.lsim((model.A, model.B, model.C, model.D), np.append(w, w[-1]), result.time, interp=False)
        for j, name in enumerate(("h", "alpha", "beta")):
            assert _rel(result[name], y[:, j]) <= 1e-10, (kind, name)
            assert _rel(result[name], y_lsim[:, j]) <= 1e-8, (kind, name)


def test_options_and_loads_match_physics(fmu_session, paper_params):
    w = _gusts(800, seed=3)["random"]
    for start, options in [
        ({}, ModelOptions()),
        ({"hinge_gust_moment": False}, ModelOptions(hinge_gust_moment=False)),
        ({"printed_gust_moment_sign": True}, ModelOptions(gust_moment_sign="printed")),
    ]:
        result = fmu_session.simulate(w, DT, start)
        y = _physics(paper_params, w, options)
        for j, name in enumerate(("h", "alpha", "beta", "lift", "M_alpha", "M_beta")):
            assert _rel(result[name], y[:, j]) <= 1e-10, (start, name)
        k = np.diag(paper_params.structural_stiffness_matrix())
        for j, name in enumerate(("E_h", "E_alpha", "E_beta")):
            assert _rel(result[name], 0.5 * k[j] * y[:, j] ** 2) <= 1e-10, name


def test_variable_communication_steps_are_exact(fmu_session, paper_params):
    rng = np.random.default_rng(11)
    steps = rng.uniform(0.2e-3, 3e-3, size=600)
    w = rng.normal(size=600)
    result = fmu_session.simulate(w, steps)
    model = build_model(paper_params)
    x = np.zeros(model.n_states)
    h = [0.0]
    for dt, u in zip(steps, w):
        Phi, Gamma = held_input_matrices(model.A, model.B, dt)
        x = Phi @ x + Gamma[:, 0] * u
        h.append(x[0])
    assert _rel(result["h"], np.array(h)) <= 1e-10


def test_parameters_set_before_initialisation_take_effect(fmu_session, paper_params):
    w = _gusts(600, seed=5)["one_minus_cosine"]
    changed = paper_params.replace(U=20.0, m=50.0, omega_beta=75.0)
    result = fmu_session.simulate(w, DT, {"U": 20.0, "m": 50.0, "omega_beta": 75.0})
    # I_alpha, I_beta, S_beta follow m as in the physics package
    assert _rel(result["h"], _physics(changed, w)[:, 0]) <= 1e-10
    assert _rel(result["h"], _physics(paper_params, w)[:, 0]) > 1e-2
    explicit = paper_params.replace(U=20.0, m=50.0, I_alpha=20.0)
    result = fmu_session.simulate(w, DT, {"U": 20.0, "m": 50.0, "I_alpha": 20.0})
    assert _rel(result["h"], _physics(explicit, w)[:, 0]) <= 1e-10


def test_reference_result_replays_through_fmpy(built_fmu):
    with zipfile.ZipFile(built_fmu) as z:
        inputs = np.genfromtxt(z.open("documentation/GustSection_in.csv"), delimiter=",", names=True)
        ref = np.genfromtxt(z.open("documentation/GustSection_ref.csv"), delimiter=",", names=True)
        opt = dict(line.split(", ") for line in z.read("documentation/GustSection_ref.opt").decode().splitlines())
    assert float(opt["StepSize"]) == 1e-3 and float(opt["StopTime"]) == 2.0
    outputs = ("h", "alpha", "beta", "lift", "M_alpha", "M_beta")
    result = simulate_fmu_checked(built_fmu, inputs["time"], inputs["w_G"], outputs=outputs)
    np.testing.assert_allclose(result.time, ref["time"], rtol=0, atol=1e-12)
    for name in outputs:
        assert _rel(result[name], ref[name]) <= 1e-10, name


# --------------------------------------------------------------------- state
def _run_steps(session: FmuSession, w: np.ndarray, start: int = 0) -> list[list[float]]:
    out = []
    for k, u in enumerate(w, start=start):
        session.step(k * DT, DT, u)
        out.append(session.outputs())
    return out


def test_rollback_to_saved_state_is_bit_identical(fmu_session):
    w = _gusts(400, seed=9)["random"]
    fmu_session.initialize()
    _run_steps(fmu_session, w[:200])
    state = fmu_session.fmu.getFMUstate()
    first = _run_steps(fmu_session, w[200:], start=200)
    fmu_session.fmu.setFMUstate(state)
    second = _run_steps(fmu_session, w[200:], start=200)
    fmu_session.fmu.freeFMUstate(state)
    assert first == second


def test_serialized_state_continues_in_a_fresh_instance(fmu_session, built_fmu):
    w = _gusts(400, seed=10)["random"]
    fmu_session.initialize({"U": 22.0, "printed_gust_moment_sign": True})
    _run_steps(fmu_session, w[:150])
    state = fmu_session.fmu.getFMUstate()
    blob = fmu_session.fmu.serializeFMUstate(state)
    fmu_session.fmu.freeFMUstate(state)
    expected = _run_steps(fmu_session, w[150:], start=150)
    with FmuSession(built_fmu, outputs=ALL_OUTPUTS) as fresh:
        fresh.initialize()
        restored = fresh.fmu.deSerializeFMUstate(blob)
        fresh.fmu.setFMUstate(restored)
        fresh.fmu.freeFMUstate(restored)
        assert _run_steps(fresh, w[150:], start=150) == expected


def test_reset_and_rerun_is_identical_and_instances_are_independent(fmu_session, built_fmu):
    w = _gusts(500, seed=12)["random"]
    first = fmu_session.simulate(w, DT, {"U": 25.0})
    second = fmu_session.simulate(w, DT, {"U": 25.0})  # initialize() resets the instance
    assert np.array_equal(first["h"], second["h"])
    with FmuSession(built_fmu) as other:
        other.initialize({"U": 15.0})
        fmu_session.initialize({"U": 25.0})
        mixed_a, mixed_b = [], []
        for k, u in enumerate(w):  # interleaved steps
            fmu_session.step(k * DT, DT, u)
            other.step(k * DT, DT, -u)
            mixed_a.append(fmu_session.outputs()[0])
            mixed_b.append(other.outputs()[0])
    assert np.array_equal(np.array(mixed_a), first["h"][1:])
    alone = FmuSession(built_fmu)
    try:
        assert np.array_equal(alone.simulate(-w, DT, {"U": 15.0})["h"][1:], np.array(mixed_b))
    finally:
        alone.close()


# -------------------------------------------------------------------- faults
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input_is_discarded_and_state_kept(fmu_session, bad):
    w = _gusts(300, seed=13)["random"]
    reference = fmu_session.simulate(w, DT)
    fmu_session.initialize()
    before = _run_steps(fmu_session, w[:100])
    with pytest.raises(FmuSimulationError) as info:
        fmu_session.step(100 * DT, DT, bad)
    message = str(info.value)
    assert "w_G" in message and repr(float(bad)) in message and "t = 0.1" in message
    assert "discard" in message
    after = _run_steps(fmu_session, w[100:], start=100)  # continues from the last good state
    got = np.array([row[0] for row in before + after])
    assert np.array_equal(got, reference["h"][1:])


@pytest.mark.parametrize(
    "start, fragment",
    [
        ({"U": -3.0}, "`U` = -3.0 is out of range: it must be > 0"),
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
        fmu_session.step(0.0, DT, 0.0)


def test_airspeed_above_flutter_speed_warns(fmu_session):
    result = fmu_session.simulate(np.zeros(3), DT, {"U": 40.0})
    warnings = [m.message for m in result.messages if m.status == "warning"]
    assert len(warnings) == 1 and "flutter speed 36.5886 m/s" in warnings[0]
    assert not [m for m in fmu_session.simulate(np.zeros(3), DT).messages if m.status == "warning"]


def test_parameters_are_fixed_after_initialisation(fmu_session):
    fmu_session.initialize()
    fmu_session.step(0.0, DT, 1.0)
    fmu_session.fmu.setReal([fmu_session.variables["U"].valueReference], [30.0])
    with pytest.raises(FmuSimulationError, match="parameters are fixed"):
        fmu_session.step(DT, DT, 1.0)


def test_short_result_is_a_failure(built_fmu):
    t = np.arange(501) * DT
    with pytest.raises(FmuSimulationError, match="stopped at t = 0.201 s before the stop time 0.5 s.*not finite"):
        simulate_fmu_checked(built_fmu, t, np.where(t > 0.2, np.nan, 1.0))
    with pytest.raises(ValueError, match="unknown parameter 'speed'"):
        FmuSession(built_fmu).simulate(np.zeros(2), DT, {"speed": 3.0})


def test_model_description_xml_is_well_formed(built_fmu):
    root = ElementTree.fromstring(zipfile.ZipFile(built_fmu).read("modelDescription.xml"))
    order = [child.tag for child in root]
    assert order.index("UnitDefinitions") == order.index("CoSimulation") + 1
