"""Limit cycles of the freeplay section: homogeneity, the energy balance of a cycle, the describing
function against time marching through the FMU, the native sweep against the pythonfmu sweep, and
``gustfmu lco``."""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from gustfmu.cli import main
from gustfmu.configuration import CASES, apply_settings, parse_settings
from gustfmu.fmu_provider import SectionFmus, user_cache
from gustfmu.lco import classify, lco_sweep
from gustfmu_physics.freeplay import FreeplayStepper
from gustfmu_physics.lco import amplitude_ratio, dead_zone_gain, describing_function
from gustfmu_physics.model import build_model
from tests.helpers import check_document

DELTA = CASES["conner1997"].beta_freeplay
DT = 2e-3


def _conner(U: float):
    return apply_settings(parse_settings([f"U={U}"], case="conner1997"))[0]


@pytest.fixture(scope="module")
def native_fmus(native_cache, tmp_path_factory):
    """The native freeplay FMUs of the configurations, exported into a user cache that holds the compiled
    binary (the command line's default finds them there too)."""
    root = tmp_path_factory.mktemp("xdg")
    shutil.copytree(native_cache, root / "gustfmu" / "native")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("XDG_CACHE_HOME", str(root))
        yield SectionFmus(native_folder=user_cache() / "native-fmus")


def _march(stepper: FreeplayStepper, x: np.ndarray, dt: float, count: int) -> tuple[np.ndarray, np.ndarray, int]:
    """States and outputs at each step from ``x`` with no input; the final regime."""
    u, r = np.zeros(2), 0
    xs, ys = [x], [stepper.outputs(x, u, r)]
    for _ in range(count):
        x, r = stepper.step(x, u, dt, r)
        xs.append(x)
        ys.append(stepper.outputs(x, u, r))
    return np.array(xs), np.array(ys), r


def _window(model, y: np.ndarray) -> dict[str, np.ndarray]:
    return {name: y[:, model.output_names.index(name)] for name in ("h", "alpha", "beta")}


def test_dead_zone_describing_function():
    assert float(dead_zone_gain(1.0)) == 0.0 and float(dead_zone_gain(0.0)) == 1.0
    # the first harmonic of the dead zone of a sinusoid of amplitude 2 delta, by quadrature
    theta = np.linspace(0.0, 2.0 * np.pi, 200001)
    d = 2.0 * np.sin(theta)
    dz = np.where(np.abs(d) > 1.0, d - np.sign(d), 0.0)
    integrand = dz * np.sin(theta)
    first = np.sum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(theta)) / np.pi / 2.0
    assert float(dead_zone_gain(0.5)) == pytest.approx(first, rel=1e-8)
    assert amplitude_ratio(float(dead_zone_gain(0.25))) == pytest.approx(4.0, rel=1e-12)


@pytest.mark.parametrize("shape, kind, period", [
    (lambda w, t: np.sin(w * t), "lco_symmetric", 1),
    (lambda w, t: 0.2 + np.sin(w * t), "lco_asymmetric", 1),
    (lambda w, t: np.sin(w * t) + 0.3 * np.sin(0.5 * w * t), "lco_period_n", 2),
    (lambda w, t: np.sin(w * t) + 0.3 * np.sin(np.sqrt(2.0) * w * t), "not_settled", 0),
])
def test_classify_a_window(shape, kind, period):
    """Synthetic windows: the kinds, the half peak-to-peak amplitude and the frequency of the fast oscillation."""
    t = np.arange(0.0, 4.0, 1e-3)
    omega = 2.0 * np.pi * 5.0
    beta = 0.01 * shape(omega, t)
    found, amplitude, mean, frequency, n = classify(t, {"h": 1e-3 * beta, "alpha": 0.1 * beta, "beta": beta}, 0.01)
    assert (found, n) == (kind, period)
    assert amplitude["beta"] == pytest.approx(0.5 * (beta.max() - beta.min()), rel=1e-4)
    if kind == "lco_symmetric":
        assert amplitude["beta"] == pytest.approx(0.01, rel=1e-6) and frequency == pytest.approx(5.0, rel=1e-3)
        assert abs(mean["beta"]) < 1e-6
    if kind == "lco_asymmetric":
        assert mean["beta"] == pytest.approx(0.002, rel=1e-3)


def test_homogeneity_in_the_freeplay():
    """Zero input: the piecewise-linear system scales with delta, so beta/delta and the frequency are the same
    for delta and 0.3 delta from the same scaled initial state."""
    model = build_model(_conner(15.0))
    found = []
    for delta in (DELTA, 0.3 * DELTA):
        x0 = np.zeros(model.n_states)
        x0[2] = 2.0 * delta
        xs, ys, _ = _march(FreeplayStepper(model, delta), x0, DT, 3000)
        t = np.arange(ys.shape[0]) * DT
        last = slice(-1000, None)
        kind, amplitude, _, frequency, _ = classify(t[last], {k: v[last] for k, v in _window(model, ys).items()}, delta)
        found.append((kind, amplitude["beta"] / delta, frequency, xs / delta))
    (kind_a, ratio_a, f_a, xa), (kind_b, ratio_b, f_b, xb) = found
    assert kind_a == kind_b == "lco_symmetric"
    assert ratio_b == pytest.approx(ratio_a, rel=1e-6) and f_b == pytest.approx(f_a, rel=1e-6)
    assert np.max(np.abs(xa - xb)) < 1e-9 * np.max(np.abs(xa))


def test_energy_balance_over_one_settled_cycle():
    """Over one period of a settled limit cycle the aerodynamic and damping forces do no net work (the hinge
    spring with freeplay is conservative): zero to 1e-3 of the cycle's largest strain energy."""
    params = _conner(15.0)
    model = build_model(params)
    stepper = FreeplayStepper(model, DELTA)
    x0 = np.zeros(model.n_states)
    x0[2] = 2.0 * DELTA
    xs, _, _ = _march(stepper, x0, DT, 10000)  # 20 s: settled
    fine = 5e-5
    xs, ys, _ = _march(stepper, xs[-1], fine, 4000)  # two cycles at 11 Hz, finely sampled
    beta = xs[:, 2]
    up = np.flatnonzero((beta[:-1] < 0.0) & (beta[1:] >= 0.0))
    cycle = slice(up[0] + 1, up[1] + 2)
    names = model.output_names
    loads = ys[cycle][:, [names.index(n) for n in ("lift", "M_alpha", "M_beta")]]
    rates = xs[cycle][:, 3:6]
    D_s = params.structural_damping_matrix()
    power = np.sum(loads * rates, axis=1) - np.einsum("ki,ij,kj->k", rates, D_s, rates)
    work = np.sum(0.5 * (power[1:] + power[:-1])) * fine
    aero = np.sum(loads * rates, axis=1)
    aero_work = np.sum(0.5 * (aero[1:] + aero[:-1])) * fine
    k = np.diag(params.structural_stiffness_matrix())
    strain = [0.5 * k[0] * x[0] ** 2 + 0.5 * k[1] * x[1] ** 2 + stepper.hinge_energy(x, np.zeros(2)) for x in xs[cycle]]
    assert aero_work > 1e-3 * max(strain)  # the flow feeds the cycle what the damping takes
    assert abs(work) < 1e-3 * max(strain)


def test_describing_function_of_the_conner_section():
    """Stable cycles on the main branch from about 4 m/s to the linear flutter speed; none below 3 m/s."""
    points = describing_function(_conner(10.0), np.array([3.0, 9.0, 18.0]))
    by_speed = {U: [p for p in points if p.U == U] for U in (3.0, 9.0, 18.0)}
    assert by_speed[3.0] == []
    for U in (9.0, 18.0):
        stable = [p for p in by_speed[U] if p.stable]
        assert len(stable) == 1 and 1.0 < stable[0].beta_over_delta < 3.0


def test_describing_function_agrees_with_time_marching_through_the_fmu(native_fmus):
    """The main branch at 15 and 18 m/s: the FMU's limit cycle within 10 % of the harmonic balance."""
    params = _conner(15.0)
    result = lco_sweep(native_fmus, params, DELTA, [15.0, 18.0], "up")
    assert result.flutter_speed == pytest.approx(23.9, rel=0.01)
    for point in result.points:
        assert point.kind == "lco_symmetric"
        df = [p for p in result.describing_function if p.U == point.U and p.stable]
        assert len(df) == 1
        assert point.amplitude["beta"] / DELTA == pytest.approx(df[0].beta_over_delta, rel=0.1)
        assert point.frequency == pytest.approx(df[0].frequency, rel=0.1)
    doc = result.to_json()
    assert set(doc) >= {"case", "delta", "flutter_speed", "points", "describing_function"}
    assert set(doc["points"][0]) >= {"U", "direction", "kind", "amplitude", "frequency", "mean"}
    assert set(doc["points"][0]["amplitude"]) == {"h", "alpha", "beta"}


def test_the_sweep_continues_from_the_previous_state(native_fmus):
    """Rest is stable at 5 m/s but a limit cycle exists there: the up sweep from rest-like motion decays,
    the down sweep from the cycle at 8 m/s keeps cycling (hysteresis)."""
    params = _conner(5.0)
    result = lco_sweep(native_fmus, params, DELTA, [5.0, 8.0], "both", initial={"beta": 0.5 * DELTA})
    kinds = [(p.U, p.direction, p.kind) for p in result.points]
    assert kinds[0] == (5.0, "up", "decay")
    assert kinds[1][2].startswith("lco") and kinds[2][2].startswith("lco")
    assert kinds[3][:2] == (5.0, "down") and kinds[3][2].startswith("lco")


def test_the_native_sweep_equals_the_pythonfmu_sweep(native_fmus, built_fmu):
    """The Conner section up and down over 5 and 8 m/s, short windows: a decay, a limit cycle and unsettled
    motions, each airspeed continued from the last, through the native FMU of each airspeed (the state moved
    between instances) and through one pythonfmu FMU (``U`` set in each instance): the same kinds, and the
    amplitudes, frequencies and means to 1e-9 (measured 7e-14)."""
    params, quick = _conner(5.0), {"window": 0.5, "time_limit": 4.0}
    native, python = (lco_sweep(fmus, params, DELTA, [5.0, 8.0], "both", initial={"beta": 0.5 * DELTA},
                                settings=quick) for fmus in (native_fmus, SectionFmus(built_fmu)))
    assert (native.fmu_model, python.fmu_model) == ("GustSectionNative", "GustSection")
    assert len(native.fmu_files) == 2 and python.fmu_files == [str(built_fmu)]
    kinds = [p.kind for p in native.points]
    assert kinds == [p.kind for p in python.points] and {"decay", "lco_symmetric"} <= set(kinds)
    for a, b in zip(native.points, python.points):
        assert (a.U, a.direction, a.steps, a.period) == (b.U, b.direction, b.steps, b.period)
        for name in ("h", "alpha", "beta"):
            assert a.amplitude[name] == pytest.approx(b.amplitude[name], rel=1e-9, abs=0.0), (a.U, name)
            assert abs(a.mean[name] - b.mean[name]) <= 1e-9 * b.amplitude[name], (a.U, name)
        assert (a.frequency is None) == (b.frequency is None)
        if a.frequency is not None:
            assert a.frequency == pytest.approx(b.frequency, rel=1e-9)


def test_cli_lco_json(native_fmus, capsys, tmp_path):
    """Without --fmu: the native freeplay FMU of the airspeed, named in the JSON and the progress."""
    status = main(["lco", "--case", "conner1997", "--U", "15:15:1", "--direction", "up", "--json",
                   "--out", str(tmp_path / "lco")])
    assert status == 0
    out, err = capsys.readouterr()
    doc = json.loads(out)
    assert doc["case"] == "conner1997" and doc["delta"] == pytest.approx(math.radians(2.12))
    assert doc["points"][0]["kind"] == "lco_symmetric"
    assert doc["fmu"]["model"] == "GustSectionNative" and len(doc["fmu"]["files"]) == 1
    assert doc["fmu"]["files"][0].startswith(str(native_fmus.native_folder)) and "(GustSectionNative-" in err
    check_document("lco", doc)
    assert doc["units"]["delta"] == "rad" and doc["units"]["amplitude"]["beta"] == "rad"
    assert {p.name for p in (tmp_path / "lco").iterdir() if not p.name.startswith(".gustfmu")} == {
        "lco.json", "bifurcation.png", "history_lco_symmetric.png", "phase_lco_symmetric.png"}


def test_cli_lco_refuses_a_native_fmu_of_another_airspeed(native_fmus, capsys):
    """A native FMU given by path is frozen at its airspeed: the sweep at another is a one-line error."""
    fmu = native_fmus.section(_conner(15.0), beta_freeplay=DELTA)
    assert main(["lco", "--case", "conner1997", "--U", "5:5:1", "--fmu", str(fmu)]) == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(errors) == 1 and errors[0].startswith("gustfmu: error: parameter 'U' is frozen at 15.0 in "), errors
    assert errors[0].endswith("(requested 5.0); export a native FMU with --set U=5.0")


@pytest.mark.parametrize("argv, message", [
    (["lco", "--U", "5:10:1"], "lco needs the freeplay half-width"),
    (["lco", "--case", "conner1997", "--U", "10:5:1"], "STOP = 5.0 must be >= START = 10.0"),
    (["lco", "--case", "conner1997", "--U", "5:10:1", "--initial", "gamma=1"], "unknown initial state(s) ['gamma']"),
    (["lco", "--case", "conner1997", "--U", "5:10:1", "--set", "beta_freeplay=0"], "`beta_freeplay` = 0.0 must be"),
])
def test_cli_lco_refuses_bad_arguments(argv, message, built_fmu, capsys):
    assert main([*argv, "--fmu", str(built_fmu)]) == 2
    assert message in capsys.readouterr().err
