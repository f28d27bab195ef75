"""Running an FMU from Python (gustfmu.fmu_run): the run-length limit, the units, the refusals of a
bad run before any step, a short result, the FMU's warnings, and the clean-up of an FMU that
cannot be instantiated. What every back-end does is in the contract suite (test_fmu_contract.py)."""

from __future__ import annotations

import re
import zipfile

import numpy as np
import pytest

from gustfmu.fmu_run import (
    MAX_COMMUNICATION_STEPS,
    FmuSession,
    FmuSimulationError,
    check_run_length,
    simulate_fmu_checked,
    variable_units,
)

DT = 1e-3


def test_the_run_length_is_counted_and_refused_beyond_the_limit():
    """The steps of a run, rounded up; beyond the limit (or not finite) one line naming the count,
    the limit and the arguments to change."""
    assert MAX_COMMUNICATION_STEPS == 2_000_000
    assert check_run_length(1.0, 1e-3, "--duration") == 1000 and check_run_length(0.0105, 1e-3, "--duration") == 11
    message = ("the run would take 1e+12 communication steps of 0.001 (duration 1e+09); at most 2000000 are "
               "allowed: change --duration or --dt")
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        check_run_length(1e9, 1e-3, "--duration or --dt")
    with pytest.raises(ValueError, match=r"^the run would take nan communication steps .* change --n$"):
        check_run_length(float("nan"), 1e-3, "--n")


def test_the_units_of_the_section_s_variables(native_fmu):
    units = variable_units(native_fmu)
    assert (units["h"], units["alpha"], units["h_ddot"], units["lift"], units["M_beta"]) == ("m", "rad", "m/s2", "N/m",
                                                                                             "N.m/m")
    assert variable_units(native_fmu, "input") == {"w_G": "m/s", "beta_c": "rad"}


def test_a_bad_run_is_refused_before_any_step(native_fmu, built_fmu):
    """Unknown outputs, empty or ragged inputs, a bad step, a non-uniform time grid, a frozen or
    out-of-range parameter: each one line naming what is wrong."""
    with pytest.raises(ValueError, match=r"^unknown output\(s\) \['speed'\]; the FMU has \['w_G', 'beta_c', 'h',"):
        FmuSession(native_fmu, outputs=("speed",))
    with FmuSession(native_fmu) as session:
        with pytest.raises(ValueError, match="^`inputs` is empty: give the history of at least one of w_G, beta_c$"):
            session.simulate({}, DT)
        with pytest.raises(ValueError, match=r"^every input history must be 1-D and of the same length; got shapes"):
            session.simulate({"w_G": np.zeros((2, 2))}, DT)
        with pytest.raises(ValueError, match="^every communication step `dt` must be finite and > 0$"):
            session.simulate({"w_G": np.zeros(3)}, 0.0)
        with pytest.raises(ValueError, match=r"^`dt` has shape \(2,\); it must be a number or have the inputs' shape"):
            session.simulate({"w_G": np.zeros(3)}, np.ones(2))
        with pytest.raises(ValueError, match=r"^parameter 'U' is frozen at 28.6 in GustSectionNative.fmu \(requested "
                                             r"20.0\); export a native FMU with --set U=20.0$"):
            session.check_start_values({"U": 20.0})
    with FmuSession(built_fmu) as session:
        session.check_start_values({"U": 20.0, "hinge_gust_moment": False})
        with pytest.raises(ValueError, match=r"^`U` = 5000.0 is out of range: GustSection.fmu allows \[4.94066e-324, "
                                             r"1000\]$"):
            session.check_start_values({"U": 5000.0})
    with pytest.raises(ValueError, match="^`time` must hold at least two uniformly spaced points$"):
        simulate_fmu_checked(native_fmu, np.array([0.0, 0.1, 0.3]), {"w_G": np.zeros(3)})


def test_airspeed_above_flutter_speed_warns(fmu_session, built_fmu, tmp_path, capsys):
    """The FMU's warning reaches the Python API (an FmuWarning) and the command line (stderr)."""
    from gustfmu.cli import main
    from gustfmu.fmu_run import FmuWarning

    with pytest.warns(FmuWarning, match="GustSection.fmu: airspeed U = 40 m/s is at or above the flutter speed 36.5886"):
        result = fmu_session.simulate({"w_G": np.zeros(3)}, DT, {"U": 40.0})
    gust = tmp_path / "g.csv"
    gust.write_text("time,w_G\n0,0\n0.001,1\n")
    assert main(["simulate", "--gust", str(gust), "--out", str(tmp_path / "o.csv"), "--set", "U=40",
                 "--fmu", str(built_fmu)]) == 0
    assert "gustfmu: warning: GustSection.fmu: airspeed U = 40 m/s is at or above" in capsys.readouterr().err
    warnings = [m.message for m in result.messages if m.status == "warning"]
    assert len(warnings) == 1 and "flutter speed 36.5886 m/s" in warnings[0]
    assert not [m for m in fmu_session.simulate({"w_G": np.zeros(3)}, DT).messages if m.status == "warning"]


def test_short_result_is_a_failure(built_fmu):
    t = np.arange(501) * DT
    with pytest.raises(FmuSimulationError, match="stopped at t = 0.201 s before the stop time 0.5 s.*not finite"):
        simulate_fmu_checked(built_fmu, t, {"w_G": np.where(t > 0.2, np.nan, 1.0)})
    with FmuSession(built_fmu) as session:
        with pytest.raises(ValueError, match="unknown parameter 'speed'"):
            session.simulate({"w_G": np.zeros(2)}, DT, {"speed": 3.0})
        with pytest.raises(ValueError, match=r"unknown input\(s\) \['gust'\]; the FMU's inputs are w_G, beta_c"):
            session.simulate({"gust": np.zeros(2)}, DT)
        with pytest.raises(ValueError, match="same length"):
            session.simulate({"w_G": np.zeros(2), "beta_c": np.zeros(3)}, DT)


def test_an_fmu_that_cannot_be_instantiated_leaves_no_unzipped_folder(built_fmu, tmp_path, monkeypatch):
    import tempfile

    broken = tmp_path / "broken.fmu"  # a valid model description, no binary
    with zipfile.ZipFile(built_fmu) as zin, zipfile.ZipFile(broken, "w") as zout:
        for item in zin.infolist():
            if not item.filename.startswith("binaries/"):
                zout.writestr(item, zin.read(item.filename))
    temp = tmp_path / "tmp"
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    with pytest.raises(Exception):
        FmuSession(broken)
    assert not list(temp.iterdir())
