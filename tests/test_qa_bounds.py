"""Every bound of the command line, one row each: refused in one line naming the argument, the
value and the range, with exit status 2, before any work (so every row is fast).

A new command or argument with a bound joins by adding a row to :data:`BOUNDS` (``{fmu}``,
``{controller}``, ``{gust}``, ``{cases}`` and ``{out}`` are filled in by the test).
"""

from __future__ import annotations

import pytest

from gustfmu.cli import main
from gustfmu_physics.parameters import ANALYSIS_LIMITS, CLOSED_BELOW, PARAMETER_RANGES

WORST = ["worst-case", "--fmu", "{fmu}", "--input", "w_G", "--output", "h"]
GLA = ["gla", "--controller", "{controller}"]

#: (argv, what the one line must say)
BOUNDS = [
    (["flutter", "--set", "U=1e8"], "`U` = 100000000.0 is out of range: it must be in (0, 1000)"),
    (["simulate", "--gust", "{gust}", "--out", "{out}/o.csv", "--set", "U=1e8"], "`U` = 100000000.0 is out of range"),
    (["flutter", "--set", "U=1e9"], "`U` = 1000000000.0 is out of range: it must be in (0, 1000)"),
    (["flutter", "--U-stop", "1e9"], "`U_stop` = 1000000000.0 is out of range: it must be in [0, 1000]"),
    (["flutter", "--U-step", "1e-9"], "`U_step` = 1e-09 makes 4e+11 search steps"),
    (["flutter", "--sweep", "omega_beta=1:1e5:1"], "`--sweep points` = 100000.0 is out of range: it must be in [1, 1000]"),
    (["loads", "--H-points", "10000000"], "`--H-points` = 10000000 is out of range: it must be in [2, 1000]"),
    ([*GLA, "--H-points", "10000000"], "`--H-points` = 10000000 is out of range: it must be in [2, 1000]"),
    ([*GLA, "--H-points", "0"], "`--H-points` = 0 is out of range"),
    ([*GLA, "--H-points", "-5"], "`--H-points` = -5 is out of range"),
    ([*GLA, "--H-points", "1"], "`--H-points` = 1 is out of range"),
    (["sweep", "{cases}", "--out", "{out}/s", "--H-points", "10000000"], "`--H-points` = 10000000 is out of range"),
    (["frequency-response", "--points", "2000000"], "`--points` = 2000000 is out of range: it must be in [2, 20000]"),
    ([*WORST, "--duration", "1e9"], "at most 2000000 are allowed: change --duration or --dt"),
    ([*WORST, "--dt", "1e-12"], "`--dt` = 1e-12 is out of range: it must be in [1e-06, 10]"),
    ([*WORST, "--dt", "1e9"], "`--dt` = 1000000000.0 is out of range: it must be in [1e-06, 10]"),
    ([*WORST, "--dt", "0.01", "--duration", "0.01"], "`--duration` = 0.01 s must cover at least two steps"),
    ([*WORST, "--search", "ssb", "--records", "1000000000"], "`--records` = 1000000000 is out of range: it must be in [1, 1000]"),
    ([*WORST, "--search", "ssb", "--record-length", "1e9"], "at most 2000000 are allowed: change --record-length or --dt"),
    (["design-gla", "-o", "{out}/c.json", "--weight", "lift=1e308"], "`--weight lift` = 1e+308 is out of range: it must be in [0, 1e+09]"),
    (["design-gla", "-o", "{out}/c.json", "--sensor-noise", "1e308"], "`--sensor-noise` = 1e+308 is out of range"),
    (["one-minus-cosine", "--H", "10", "--peak-velocity", "1e308"], "`--peak-velocity` = 1e+308 is out of range: it must be in [-100, 100]"),
    (["one-minus-cosine", "--n", "1e-9"], "`--n` = 1e-09 is out of range: it must be in [0.01, 1000]"),
    # issue 23: the commands added since issue 24 (before, each of these ran: for ever, or to exit 0 or 1)
    (["loads", "--step", "1e-9"], "`--step` = 1e-09 is out of range: it must be in [1e-06, 10]"),
    (["loads", "--step", "1e9"], "`--step` = 1000000000.0 is out of range: it must be in [1e-06, 10]"),
    (["sweep", "{cases}", "--out", "{out}/s", "--fmu", "{fmu}", "--step", "1e-9"], "`--step` = 1e-09 is out of range"),
    (["sweep", "{cases}", "--out", "{out}/s", "--fmu", "{fmu}", "--workers", "100000"],
     "`workers` = 100000 is out of range: it must be in [1, 64]"),
    ([*GLA, "--energy-fraction", "1e-9"], "`--energy-fraction` = 1e-09 is out of range: it must be in [0.5, 0.999999]"),
    ([*WORST, "--energy-fraction", "1e-12"], "`--energy-fraction` = 1e-12 is out of range"),
    ([*WORST, "--amplitude", "1e308"], "`--amplitude` = 1e+308 is out of range: it must be in [1e-09, 1e+06]"),
    ([*WORST, "--U", "1e9"], "`--U` = 1000000000.0 is out of range: it must be in (0, 1000)"),
    ([*WORST, "--search", "ssb", "--intensity", "1e308"], "`--intensity` = 1e+308 is out of range: it must be in [-100, 100]"),
    ([*WORST, "--search", "ssb", "--seed", "-1"], "`--seed` = -1 is out of range: it must be an integer >= 0"),
    ([*WORST, "--search", "mfb", "--levels", "1e308"], "`--levels` = 1e+308 is out of range: it must be in [-100, 100]"),
    ([*WORST, "--search", "mfb", "--levels", ""], "`--levels`: '' is not a number"),
    ([*WORST, "--levels", "nan"], "--levels 'nan' goes with --search mfb"),
]

#: Every command with --set: an overflowing parameter is a range error in each (the FMU's range in worst-case).
SET_COMMANDS = [
    ["paper", "--out", "{out}/p"], ["mft"], ["one-minus-cosine"], ["simulate", "--gust", "{gust}", "--out", "{out}/o.csv"],
    ["flutter"], ["frequency-response"], ["loads"], ["export-native", "-o", "{out}/n.fmu"],
    ["design-gla", "-o", "{out}/c.json"], GLA, WORST,
]


@pytest.fixture
def files(tmp_path, built_fmu) -> dict[str, str]:
    """The placeholders' files: the FMU, a static-gain controller, a gust file, a case matrix."""
    (tmp_path / "ctrl.json").write_text('{"inputs": ["alpha_dot"], "outputs": ["beta_c"], "A": [], "B": [], "C": [], '
                                        '"D": [[-0.05]]}')
    (tmp_path / "gust.csv").write_text("time,w_G\n0,0\n0.001,1\n")
    (tmp_path / "cases.csv").write_text("case_id,U\na,20\n")
    return {"fmu": str(built_fmu), "controller": str(tmp_path / "ctrl.json"), "gust": str(tmp_path / "gust.csv"),
            "cases": str(tmp_path / "cases.csv"), "out": str(tmp_path)}


def _refused(capsys, argv: list[str], files: dict[str, str]) -> str:
    argv = [a.format(**files) for a in argv]
    assert main(argv) == 2, argv
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("argv, message", BOUNDS, ids=[" ".join(a[:1] + a[-2:]) for a, _ in BOUNDS])
def test_each_bound_is_refused_in_one_line(capsys, files, argv, message):
    assert message in _refused(capsys, argv, files)


@pytest.mark.parametrize("command", SET_COMMANDS, ids=[c[0] for c in SET_COMMANDS])
def test_an_overflowing_parameter_is_a_range_error_in_every_command(capsys, files, command):
    err = _refused(capsys, [*command, "--set", "omega_h=1e200"], files)
    assert "`omega_h` = 1e+200 is out of range" in err


def test_every_parameter_range_and_limit_is_finite_and_listed_in_the_readme():
    """The bounds are data in one place; the README's table lists each of them with its numbers."""
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    for name, (low, high) in PARAMETER_RANGES.items():
        assert -1e12 <= low < high <= 1e12, name
        assert f"| `{name}` | {'[' if name in CLOSED_BELOW else '('}{low:g}, {high:g}) |" in readme, name
    for name, (low, high, _) in ANALYSIS_LIMITS.items():
        assert f"| `{name}` | [{low:g}, {high:g}] |" in readme, name


def test_an_identification_run_is_refused_before_its_input_is_made(monkeypatch, native_fmu):
    """The run limit is checked before an identification's input is made (at a step of 1e-9 s the
    input alone took gigabytes before ``BlackBox.run`` refused it); lowered here to 1000 steps, so
    that the 20 s impulse response at 0.01 s (2000 steps) is refused and the 1 s linearity record
    (100 steps) is not."""
    import gustfmu.fmu_run
    from gustfmu.identification import BlackBox, identify

    monkeypatch.setattr(gustfmu.fmu_run, "MAX_COMMUNICATION_STEPS", 1000)
    with BlackBox(native_fmu, "w_G", ["h"], {}) as box:
        with pytest.raises(ValueError, match=r"communication steps of 0.01 .duration 20.; at most 1000 are allowed"):
            identify(box, dt=0.01)
        assert box.runs == 4  # the linearity record's: scaling and superposition, two runs each
