"""The native freeplay FMU: the piecewise-linear core against the pythonfmu freeplay FMU and the
physics (gustfmu_physics.freeplay.FreeplayStepper) over a limit-cycle history of the Conner et
al. 1997 section that switches hundreds of times, and the model file the writer and the C
reader share (gustfmu_native.model_file, lti_core.c)."""

from __future__ import annotations

import math
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from gustfmu.configuration import CASES, apply_settings
from gustfmu.fmu_file import FmuFileError
from gustfmu.fmu_run import FmuSession
from gustfmu.native_export import FREEPLAY_REGIMES, export_native
from gustfmu_native.model_file import FORMAT_NAME, FORMAT_VERSION, Region, Switching, model_file
from gustfmu_native.saved_state import STATE_MAGIC, STATE_VERSION, SavedState
from gustfmu_physics.freeplay import FreeplayStepper
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import ModelOptions
from tests.helpers import ALL_OUTPUTS, rel

DT = 1e-3
CASE = CASES["conner1997"]
DELTA = CASE.beta_freeplay
#: Below the linear flutter speed (23.9 m/s): the gust leaves the flap in a limit cycle.
PARAMS, _ = apply_settings({**CASE.values, "U": 15.0})
START = {**PARAMS.as_dict(), "beta_freeplay": DELTA}


@pytest.fixture(scope="module")
def freeplay_fmus(native_cache, tmp_path_factory) -> dict[int, Path]:
    folder = tmp_path_factory.mktemp("native_freeplay")
    return {v: export_native(PARAMS, ModelOptions(), folder / f"fp{v}.fmu", native_cache, fmi_version=v,
                             platforms=("linux",), beta_freeplay=DELTA) for v in (2, 3)}


def _gust(n: int) -> np.ndarray:
    """A 1-cos gust of 0.2 s, then nothing: the flap beats through the band in a limit cycle."""
    t = np.arange(n) * DT
    return np.where(t < 0.2, 1.5 * (1.0 - np.cos(2 * np.pi * t / 0.2)), 0.0)


def _switches(result) -> int:
    """How often the hinge left or entered the band: its strain energy is zero inside only."""
    return int(np.count_nonzero(np.diff(np.asarray(result["E_beta"]) > 0.0)))


def _physics(w: np.ndarray, beta_c: np.ndarray) -> dict[str, np.ndarray]:
    """The same history through the physics' stepper: the outputs at each communication point."""
    stepper = FreeplayStepper(build_model(PARAMS, ModelOptions()), DELTA)
    model = stepper.model
    x, r = np.zeros(model.n_states), 0
    rows = []
    for k in range(w.size):  # u[k] held over step k, the outputs after it with u[k] in force
        u = np.array([w[k], beta_c[k]])
        x, r = stepper.step(x, u, DT, r)
        rows.append(stepper.outputs(x, u, stepper.regime(x, u, r)))
    return {name: np.array(rows)[:, j] for j, name in enumerate(model.output_names)}


@pytest.mark.parametrize("version", [2, 3])
def test_native_freeplay_equals_pythonfmu_and_physics_over_a_limit_cycle(freeplay_fmus, fmu_session, version):
    n = 6000
    w = _gust(n)
    inputs = {"w_G": w, "beta_c": np.zeros(n)}
    with FmuSession(freeplay_fmus[version], outputs=ALL_OUTPUTS) as session:
        native = session.simulate(inputs, DT, START)
    python = fmu_session.simulate(inputs, DT, START)
    assert _switches(python) > 200  # measured 235: a limit cycle, |beta| up to 2.2 delta
    for name in ALL_OUTPUTS:
        assert rel(native[name], python[name]) <= 1e-9, name  # measured 3e-12
    physics = _physics(w, np.zeros(n))
    for name, values in physics.items():  # the FMUs' first row is the start
        assert rel(np.asarray(native[name])[1:], values) <= 1e-9, name


def test_native_freeplay_follows_variable_steps_and_a_flap_command(freeplay_fmus, fmu_session):
    """Variable communication steps and a flap command through the band: still the pythonfmu FMU's."""
    rng = np.random.default_rng(4)
    steps = rng.uniform(0.3e-3, 3e-3, 1500)
    t = np.concatenate([[0.0], np.cumsum(steps)[:-1]])
    inputs = {"w_G": 0.5 * rng.normal(size=steps.size), "beta_c": 2.5 * DELTA * np.sin(2 * np.pi * 3 * t)}
    with FmuSession(freeplay_fmus[2], outputs=ALL_OUTPUTS) as session:
        native = session.simulate(inputs, steps, START)
    python = fmu_session.simulate(inputs, steps, START)
    assert _switches(python) > 20
    for name in ALL_OUTPUTS:
        assert rel(native[name], python[name]) <= 1e-9, name


@pytest.mark.parametrize("dt", [0.01, 0.05])
def test_long_steps_switch_several_times_each(freeplay_fmus, fmu_session, dt):
    """Steps of 10 and 50 ms, several switches in one step: the core's root search runs on the local
    series of the exact solution (sub-intervals of 1.25 ms: ||A L|| <= 0.43 in every region) or on
    exponentials (6.25 ms: ||A L|| up to 2.1, beyond the series' 1/2); both are the pythonfmu FMU's."""
    n = int(round(8.0 / dt))
    t = np.arange(n) * dt
    inputs = {"w_G": np.where(t < 0.2, 1.5 * (1.0 - np.cos(2 * np.pi * t / 0.2)), 0.0)}
    with FmuSession(freeplay_fmus[2], outputs=ALL_OUTPUTS) as session:
        native = session.simulate(inputs, dt, START)
    python = fmu_session.simulate(inputs, dt, START)
    assert _switches(python) > 40
    for name in ALL_OUTPUTS:
        assert rel(native[name], python[name]) <= 1e-9, name  # measured ~2e-12


def test_an_fmu_state_restores_the_region(freeplay_fmus):
    """FMU state get/set inside a limit cycle: the continuation repeats to the last bit."""
    with FmuSession(freeplay_fmus[2], outputs=ALL_OUTPUTS) as session:
        session.initialize(START)
        session.advance({"w_G": _gust(2000)}, DT)
        state = session.get_state()
        first = session.advance({"w_G": np.zeros(500)}, DT, 2.0)
        session.set_state(state)
        again = session.advance({"w_G": np.zeros(500)}, DT, 2.0)
        session.free_state(state)
    for name in ALL_OUTPUTS:
        assert np.array_equal(first[name], again[name]), name
    assert _switches(first) > 5


def test_the_serialised_state_is_the_models_own_and_moves_to_another_airspeed(freeplay_fmus, native_cache, tmp_path):
    """The serialised state's layout (gustfmu_native.saved_state, lti_core.h): after a gust, its ``x`` is the
    physics stepper's state (unbalanced) and its region the stepper's regime; deserialised into the native FMU
    at 18 m/s (another balancing), the motion continues as the physics at 18 m/s does from that state; a
    state of another layout version is refused, by the reader and by the core."""
    n = 1500
    physics = FreeplayStepper(build_model(PARAMS, ModelOptions()), DELTA)
    x, r = np.zeros(physics.model.n_states), 0
    for w in _gust(n):
        x, r = physics.step(x, np.array([w, 0.0]), DT, r)
    faster, _ = apply_settings({**CASE.values, "U": 18.0})
    other = export_native(faster, ModelOptions(), tmp_path / "fp18.fmu", native_cache, platforms=("linux",),
                          beta_freeplay=DELTA)
    with FmuSession(freeplay_fmus[2], outputs=ALL_OUTPUTS) as session:
        session.initialize(START)
        session.advance({"w_G": _gust(n)}, DT)
        state = session.get_state()
        blob = session.serialize_state(state)
        session.free_state(state)
    saved = SavedState.from_bytes(blob)
    assert (saved.regions, saved.time, FREEPLAY_REGIMES[saved.region]) == (3, pytest.approx(n * DT), r)
    assert rel(saved.x, x) <= 1e-9 and abs(x[2]) > DELTA  # measured 1.6e-13; outside the band
    assert saved.to_bytes() == blob  # the writer's bytes are the core's
    stepper = FreeplayStepper(build_model(faster, ModelOptions()), DELTA)
    expected = []
    for _ in range(500):
        x, r = stepper.step(x, np.zeros(2), DT, r)
        expected.append(x[2])
    with FmuSession(other, outputs=ALL_OUTPUTS) as session:
        session.initialize({**faster.as_dict(), "beta_freeplay": DELTA})
        restored = session.deserialize_state(blob)
        session.set_state(restored)
        session.free_state(restored)
        moved = session.advance({"w_G": np.zeros(500)}, DT, n * DT)
        assert rel(moved["beta"][1:], np.array(expected)) <= 1e-9  # measured 8.6e-13
        newer = bytearray(blob)
        newer[4:8] = (STATE_VERSION + 1).to_bytes(4, sys.byteorder)
        with pytest.raises(Exception):
            session.deserialize_state(bytes(newer))
        assert "another layout version" in session.messages[-1].message
    assert int.from_bytes(blob[:4], sys.byteorder) == STATE_MAGIC
    with pytest.raises(ValueError, match=f"version {STATE_VERSION + 1}; the native core's layout is magic "
                                         f"{STATE_MAGIC:#x}, version {STATE_VERSION}"):
        SavedState.from_bytes(bytes(newer))


def test_the_freeplay_fmu_validates_and_states_its_freeplay(freeplay_fmus):
    for version, path in freeplay_fmus.items():
        assert validate_fmu(str(path)) == []
        fmutool = Path(sys.executable).with_name("fmutool")
        proc = subprocess.run([str(fmutool), "-input", str(path), "-check"], capture_output=True, text=True, timeout=120)
        assert f"No semantic error against the FMI-{version} standard" in proc.stdout + proc.stderr
        md = read_model_description(str(path))
        assert md.modelExchange is None and md.coSimulation is not None
        by_name = {v.name: v for v in md.modelVariables}
        assert by_name["beta_freeplay"].variability == "constant" and float(by_name["beta_freeplay"].start) == DELTA
        page = zipfile.ZipFile(path).read("documentation/index.html").decode()
        assert "beta_freeplay</code> = 0.037001 rad" in page and "co-simulation only" in page
        assert "No reference result" in page and "documentation/GustSectionNative_ref.csv" not in zipfile.ZipFile(path).namelist()


def test_directional_derivatives_are_those_of_the_current_region(freeplay_fmus):
    """At rest the hinge is in the band; a flap command of 3 delta puts it below the band at once
    (live feedthrough): the outputs' derivatives with respect to beta_c follow the region's D, and
    the hinge energy's is k (d + delta) dd/dbeta_c = 2 k delta there (0 in the band)."""
    stepper = FreeplayStepper(build_model(PARAMS, ModelOptions()), DELTA)
    names = stepper.model.output_names
    with FmuSession(freeplay_fmus[2], outputs=ALL_OUTPUTS) as session:
        session.initialize(START)
        refs = [session.variables[n].valueReference for n in (*names, "E_beta")]
        known = [session.variables["beta_c"].valueReference]
        band = session.fmu.getDirectionalDerivative(refs, known, [1.0])
        session.set_inputs({"beta_c": 3.0 * DELTA})
        below = session.fmu.getDirectionalDerivative(refs, known, [1.0])
    for values, regime, energy in ((band, 0, 0.0), (below, -1, 2.0 * stepper.k * DELTA)):
        np.testing.assert_allclose(values[:-1], stepper.regimes[regime].D[:, 1], rtol=1e-12, atol=1e-12)
        assert values[-1] == pytest.approx(energy, rel=1e-12, abs=1e-300)
    assert not np.allclose(band[:-1], below[:-1])


def test_the_model_file_carries_the_cores_format_version(freeplay_fmus, tmp_path):
    """The writer's header is the one lti_core.h defines, and the compiled core refuses another
    version with a logged error that names the version it reads."""
    header = Path(__import__("gustfmu_native").__file__).with_name("lti_core.h").read_text()
    assert f'#define LTI_FORMAT_NAME "{FORMAT_NAME}"' in header and f"#define LTI_FORMAT_VERSION {FORMAT_VERSION}" in header
    text = zipfile.ZipFile(freeplay_fmus[2]).read("resources/lti_model.txt").decode()
    assert text.splitlines()[0] == f"{FORMAT_NAME} {FORMAT_VERSION}" and "regions 3" in text
    older = tmp_path / "older.fmu"
    with zipfile.ZipFile(freeplay_fmus[2]) as zin, zipfile.ZipFile(older, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "resources/lti_model.txt":
                data = data.replace(f"{FORMAT_NAME} {FORMAT_VERSION}".encode(), f"{FORMAT_NAME} {FORMAT_VERSION - 1}".encode(), 1)
            zout.writestr(item, data)
    with pytest.raises(FmuFileError, match=f"not a model file of format {FORMAT_NAME} version {FORMAT_VERSION}, the "
                                           "version this FMU's core reads"):
        FmuSession(older)


def test_the_writer_refuses_regions_without_their_edges_or_of_other_shapes():
    one = Region(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)))
    with pytest.raises(ValueError, match="2 regions need 1 edges of the switching function, not 0"):
        model_file("{x}", ["u"], [one, one], [0.0], [], 0, None)
    other = Region(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((2, 1)), np.zeros((2, 1)))
    with pytest.raises(ValueError, match="the regions' matrices must have the same shapes"):
        model_file("{x}", ["u"], [one, other], [0.0], [], 0, None, Switching(np.ones(1), np.zeros(1), (0.0,)))


def test_export_native_command_with_freeplay(tmp_path, capsys, monkeypatch, native_cache):
    from gustfmu.cli import main

    monkeypatch.setenv("XDG_CACHE_HOME", str(native_cache.parent / "xdg"))
    out = tmp_path / "fp.fmu"
    assert main(["export-native", "--case", "conner1997", "--set", "U=15", "--no-windows", "-o", str(out)]) == 0
    assert "FMI 2.0 co-simulation, C sources and linux binaries" in capsys.readouterr().out
    by_name = {v.name: v for v in read_model_description(str(out)).modelVariables}
    assert math.isclose(float(by_name["beta_freeplay"].start), math.radians(2.12), rel_tol=1e-15)
    for interface in ("me", "both"):
        assert main(["export-native", "--set", "beta_freeplay=0.01", "--interface", interface, "--no-windows",
                     "-o", str(tmp_path / "me.fmu")]) == 2
        assert (f"--interface {interface} is not available with --set beta_freeplay=0.01: the native freeplay FMU is "
                "co-simulation only (no event indicators for its switches)") in capsys.readouterr().err
    assert main(["export-native", "--set", "beta_freeplay=-0.01", "--no-windows", "-o", str(tmp_path / "n.fmu")]) == 2
    assert "`beta_freeplay` = -0.01 is out of range: it must be finite and >= 0 [rad]" in capsys.readouterr().err
    assert not (tmp_path / "me.fmu").exists() and not (tmp_path / "n.fmu").exists()


def test_a_linear_export_has_one_region_and_no_freeplay(native_fmu):
    text = zipfile.ZipFile(native_fmu).read("resources/lti_model.txt").decode()
    assert "regions 1" in text and "region 1" not in text
    assert "beta_freeplay" not in {v.name for v in read_model_description(str(native_fmu)).modelVariables}
