"""Structural damping, the plunge mass and the Conner et al. (1997) preset: the physics, both FMUs."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest

from gustfmu.configuration import CASES, apply_settings, parse_settings
from gustfmu.fmu_run import FmuSession
from gustfmu_contract.section import fmu_start_values
from gustfmu_physics.flutter import find_flutter
from gustfmu_physics.freeplay import FreeplayStepper
from gustfmu_physics.lti import HeldInputStepper
from gustfmu_physics.model import build_model
from gustfmu_physics.parameters import ModelOptions, SectionParameters

DT, COUNT = 1e-3, 1500
OUTPUTS = ("h", "alpha", "beta", "h_ddot", "lift", "M_alpha", "M_beta")

#: sha256 of the default model's A, B, C, D, M (C order, float64) before damping and m_T were added
#: (commit bab1aae, this platform's numpy): the defaults must keep the paper's section bit for bit.
BEFORE = {
    ModelOptions(): "768af1f2e6010c289bba52831d6f537c4d90cb97b33c7a61f9878ad389b30d0a",
    ModelOptions(dof=2): "c05a131d0975635133d7781a944b8edd629d71129ff8f0e3ca30762b245cc199",
    ModelOptions(hinge_gust_moment=False, gust_moment_sign="printed"):
        "c517a4b044043e6e9398461d940ed2d25464a859dd5178ab03b8f3991c5f795f",
}


def _conner(*changes: str) -> SectionParameters:
    return apply_settings(parse_settings(list(changes), case="conner1997"))[0]


def _inputs() -> np.ndarray:
    """A 1-cos gust of 2 m/s and a 1-cos flap command of 0.05 rad: both inputs, in and out of the band."""
    t = np.arange(COUNT) * DT
    w = np.where(t < 0.4, 1.0 - np.cos(2 * np.pi * t / 0.4), 0.0)
    c = np.where((t > 0.5) & (t < 0.8), 0.025 * (1.0 - np.cos(2 * np.pi * (t - 0.5) / 0.3)), 0.0)
    return np.column_stack([w, c])


@pytest.mark.parametrize("options", list(BEFORE))
def test_default_matrices_are_bit_identical_to_before(options):
    model = build_model(options=options)
    digest = hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes()
                                     for a in (model.A, model.B, model.C, model.D, model.M))).hexdigest()
    assert digest == BEFORE[options]


def test_plunge_mass_defaults_to_the_section_mass_and_follows_it():
    p = SectionParameters()
    assert p.m_T == p.m and p.replace(m=50.0).m_T == 50.0 and p.replace(m_T=60.0).replace(m=50.0).m_T == 60.0
    M, K = p.replace(m_T=60.0).structural_mass_matrix(), p.replace(m_T=60.0).structural_stiffness_matrix()
    assert M[0, 0] == 60.0 and K[0, 0] == 60.0 * p.omega_h**2 and M[0, 1] == p.S_alpha


def test_damping_ratios_are_checked():
    with pytest.raises(ValueError, match=r"`zeta_beta` = -0.1 is out of range: it must be in \[0, 10\)"):
        SectionParameters(zeta_beta=-0.1)
    assert SectionParameters(zeta_h=0.0).zeta_h == 0.0


def test_damping_ratios_enter_as_documented():
    """In vacuo, with the modes uncoupled (no static moments, a pitch inertia so large that the flap's
    reaction does not move the section), each mode's eigenvalue is -zeta omega +- i omega sqrt(1 - zeta^2)."""
    p = _conner("rho=1e-9", "U=1", "S_alpha=0", "S_beta=0")
    p = p.replace(I_alpha=p.I_alpha * 1e9)
    eig = build_model(p).eigenvalues
    eig = eig[eig.imag > 1.0]
    for name in ("h", "alpha", "beta"):
        omega, zeta = getattr(p, f"omega_{name}"), getattr(p, f"zeta_{name}")
        assert zeta > 0.01
        mode = eig[np.argmin(np.abs(eig.imag - omega))]
        assert mode.real == pytest.approx(-zeta * omega, rel=1e-8), name
        assert mode.imag == pytest.approx(omega * math.sqrt(1.0 - zeta * zeta), rel=1e-8), name


def test_the_appendix_matrix_carries_the_damping_and_the_plunge_mass():
    """Eq (39)'s A(p), written entry by entry, and the state space agree with damping and m_T (the
    p-k flutter method works on A(p))."""
    from gustfmu_physics.frequency import transfer_function

    p = _conner("U=15")
    omega = np.array([20.0, 40.0, 70.0])
    H = transfer_function(1j * omega * p.b / p.U, p)
    got = build_model(p).transfer(1j * omega, "w_G")[:, :3]
    np.testing.assert_allclose(H, got, rtol=1e-9)


def test_conner_preset_flutter_speed_is_the_published_one():
    """Conner et al. (1997): linear flutter at 23.9 m/s; with R.T. Jones' Wagner lags within 1 %."""
    result = find_flutter(_conner())
    assert result.flutter_speed == pytest.approx(23.9, rel=0.01)


def _fmu_outputs(fmu, params: SectionParameters, extra: dict | None = None) -> dict[str, np.ndarray]:
    u = _inputs()
    with FmuSession(fmu, outputs=OUTPUTS) as s:
        start = {**fmu_start_values(params, ModelOptions()), **(extra or {})}
        return s.simulate({"w_G": u[:, 0], "beta_c": u[:, 1]}, DT, start).outputs


def _compare(got: dict[str, np.ndarray], exact: np.ndarray, names: tuple[str, ...], tol: float) -> None:
    for name in OUTPUTS:
        reference = exact[:, names.index(name)]
        np.testing.assert_allclose(got[name][1:], reference, rtol=0, atol=tol * np.max(np.abs(reference)),
                                   err_msg=name)


def test_pythonfmu_fmu_equals_the_physics_with_damping_and_plunge_mass(built_fmu):
    params = _conner("U=15")
    model = build_model(params)
    _, y = HeldInputStepper(model).simulate(_inputs(), DT)
    _compare(_fmu_outputs(built_fmu, params), y[1:], model.output_names, 1e-9)


def test_pythonfmu_freeplay_fmu_equals_the_physics(built_fmu):
    params = _conner("U=15")
    delta = CASES["conner1997"].beta_freeplay
    fp = FreeplayStepper(build_model(params), delta)
    x, r, ys = np.zeros(12), 0, []
    for u in _inputs():
        x, r = fp.step(x, u, DT, r)
        ys.append(fp.outputs(x, u, r))
    _compare(_fmu_outputs(built_fmu, params, {"beta_freeplay": delta}), np.array(ys), fp.model.output_names, 1e-9)


def test_native_fmu_equals_the_physics_with_damping_and_plunge_mass(tmp_path, native_cache):
    from gustfmu.native_export import export_native

    params = _conner("U=15")
    fmu = export_native(params, ModelOptions(), tmp_path / "Conner.fmu", platforms=("linux",), cache=native_cache)
    model = build_model(params)
    _, y = HeldInputStepper(model).simulate(_inputs(), DT)
    _compare(_fmu_outputs(fmu, params), y[1:], model.output_names, 1e-9)
