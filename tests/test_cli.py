"""The command line: stable JSON keys, plots, and one-line errors with exit status 2."""

import json
import subprocess
import sys

import numpy as np
import pytest

from gustfmu.cli import main


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_flutter_json_keys(capsys):
    out = _json(capsys, ["flutter", "--json", "--dof", "2"])
    assert {"flutter_speed", "flutter_frequency", "parameters"} <= set(out)
    assert out["flutter_speed"] == pytest.approx(136.58, abs=0.01)
    assert out["exact_theodorsen"]["flutter_speed"] == pytest.approx(135.17, abs=0.01)
    assert out["parameters"]["omega_beta"] == 60.0 and out["dof"] == 2


def test_flutter_set_and_no_flutter(capsys):
    out = _json(capsys, ["flutter", "--json", "--set", "omega_beta=50", "--set", "U=3"])
    assert out["parameters"]["omega_beta"] == 50.0
    assert out["flutter_speed"] == pytest.approx(21.127, abs=0.01)
    out = _json(capsys, ["flutter", "--json", "--dof", "2", "--U-stop", "100"])
    assert out["flutter_speed"] is None and out["status"] == "none"
    assert main(["flutter", "--dof", "2", "--U-stop", "100"]) == 0
    assert "no flutter between U = 0.1 and 100 m/s" in capsys.readouterr().out


def test_flutter_sweep_json_and_plot(capsys, tmp_path):
    png = tmp_path / "fig3a.png"
    out = _json(capsys, ["flutter", "--json", "--sweep", "omega_beta=10:30:10", "--plot", str(png)])
    assert out["omega_beta"] == [10.0, 20.0, 30.0]
    assert len(out["flutter_speed"]) == 3 and out["flutter_speed"][1] < 1.0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_flutter_plot_fig3b_and_fig4(capsys, tmp_path):
    assert main(["flutter", "--plot", str(tmp_path / "f3b.png")]) == 0
    assert "flutter at U = 36.5886 m/s" in capsys.readouterr().out
    out = _json(capsys, ["frequency-response", "--json", "--convention", "paper", "--plot", str(tmp_path / "f4.png")])
    peaks = out["GH_peaks"]["h"]  # [omega, |G H_h|]: the plunge peak and the flap-pitch mode's
    assert peaks[0][0] == pytest.approx(27.247, abs=0.01) and peaks[0][1] == pytest.approx(0.05231, abs=1e-5)
    assert peaks[-1][0] == pytest.approx(129.93, abs=0.01)
    assert (tmp_path / "f3b.png").stat().st_size > 10_000 and (tmp_path / "f4.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv, message",
    [
        (["flutter", "--set", "foo=1"], "unknown parameter 'foo'; valid names: b, e, a, m"),
        (["flutter", "--set", "U"], "setting 'U' is not of the form NAME=VALUE"),
        (["flutter", "--set", "U=fast"], "`U`: 'fast' is not a number"),
        (["flutter", "--set", "a=1.5"], "`a` = 1.5 is out of range: it must be in (-1, 1)"),
        (["flutter", "--dof", "4"], "argument --dof: invalid choice: 4"),
        (["flutter", "--sweep", "omega_beta=5:1:1"], "STOP = 1.0 must be >= START = 5.0"),
        (["flutter", "--sweep", "omega_beta=5:10"], "is not of the form NAME=START:STOP:STEP"),
        (["flutter", "--U-stop", "-3"], "argument --U-stop: '-3' must be a finite number > 0"),
        (["frequency-response", "--omega-min", "10", "--omega-max", "5"], "--omega-max 5.0 must be > --omega-min 10.0"),
        (["nonsense"], "invalid choice: 'nonsense'"),
        (["loads", "--altitude", "-1e5"], "argument --altitude: expected one argument (a value that starts with '-', "
                                          "such as -1e5, is written --altitude=VALUE)"),
        (["loads", "--altitude=-1e5"], "`altitude` = -100000.0 m is out of range: it must be in [0, 18288] m"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_console_script_runs_without_traceback():
    proc = subprocess.run([sys.executable, "-m", "gustfmu.cli", "flutter", "--set", "rho=-1"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "gustfmu: error: `rho` = -1.0 is out of range: it must be in (0, 2000)"


def test_exact_theodorsen_where_two_modes_nearly_coincide(capsys):
    """omega_beta = 20: flutter at 0.3 m/s, k ~ 120; the p-k method converges there."""
    out = _json(capsys, ["flutter", "--json", "--set", "omega_beta=20"])
    assert out["flutter_speed"] == pytest.approx(0.2974, abs=1e-3)
    assert out["exact_theodorsen"]["flutter_speed"] == pytest.approx(0.3254, abs=1e-3)


def test_sweeping_the_airspeed_is_refused(capsys):
    assert main(["flutter", "--sweep", "U=10:30:10"]) == 2
    assert "cannot sweep 'U': the flutter speed is searched over U" in capsys.readouterr().err


def test_frequency_response_to_the_control_surface_command(capsys, tmp_path):
    """Every output's response to beta_c: at low frequency the static deflection of the state space,
    and the same numbers as the Python API."""
    from gustfmu_physics.frequency import frequency_response
    from gustfmu_physics.model import build_model
    from gustfmu_physics.parameters import SectionParameters

    png = tmp_path / "beta_c.png"
    out = _json(capsys, ["frequency-response", "--json", "--input", "beta_c", "--omega-min", "1e-4",
                         "--plot", str(png)])
    assert out["input"] == "beta_c" and out["GH"] is None and out["GH_peaks"] is None
    model = build_model(SectionParameters())
    assert set(out["H"]) == set(model.output_names)
    static = dict(zip(model.output_names, np.abs(model.transfer(np.array([1e-4j]), "beta_c")[0])))
    for name in model.output_names:
        assert out["H"][name][0] == pytest.approx(static[name], rel=1e-9), name
    assert out["H"]["beta"][0] == pytest.approx(0.9569, abs=1e-4)  # the aerodynamic hinge moment takes 4.3 %
    peak = max(out["H_peaks"]["beta"], key=lambda p: p[1])
    assert peak[0] == pytest.approx(129.93, abs=0.01)  # the lightly damped flap-pitch mode
    api = frequency_response(np.array([peak[0]]), SectionParameters(), "beta_c")
    assert abs(api["beta"][0]) == pytest.approx(peak[1], rel=1e-9)
    assert png.read_bytes()[:4] == b"\x89PNG"
    gust = _json(capsys, ["frequency-response", "--json"])
    assert gust["input"] == "w_G" and gust["GH_peaks"]["h"][0][0] == pytest.approx(27.2, abs=0.5)
    assert main(["frequency-response", "--input", "beta_c", "--dof", "2"]) == 2
    assert "--input beta_c needs the control surface" in capsys.readouterr().err


def test_unstable_airspeeds_warn_on_stderr(capsys, tmp_path):
    """An airspeed at or above the flutter speed: one warning line with the flutter speed, from
    every command that computes at that airspeed (simulate's comes from the FMU: test_fmu_run.py)."""
    for argv in (["flutter", "--set", "U=200"], ["frequency-response", "--set", "U=200"],
                 ["export-native", "--set", "U=200", "--no-windows", "-o", str(tmp_path / "n.fmu")]):
        assert main(argv) == 0
        err = capsys.readouterr().err
        assert "gustfmu: warning: airspeed U = 200 m/s is at or above the flutter speed 36.5886 m/s" in err, argv
    assert main(["flutter"]) == 0 and "warning" not in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["flutter", "--sweep", "omega_beta=1:inf:1"], "sweep of `omega_beta`: STOP = inf must be finite"),
        (["flutter", "--set", "U=1_0"], "`U`: '1_0' is not a number"),
        (["flutter", "--set", "U=inf"], "`U` = inf is out of range: it must be in (0, 1000)"),
    ],
)
def test_numbers_are_read_strictly(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_the_parser_s_convention_names_are_the_conventions():
    from gustfmu_physics.conventions import CONVENTIONS
    from gustfmu_physics.flutter import FLUTTER_DEFAULTS
    from gustfmu_physics.parameters import CONVENTION_NAMES
    from gustfmu_physics import parameters

    assert tuple(CONVENTIONS) == CONVENTION_NAMES
    assert FLUTTER_DEFAULTS is parameters.FLUTTER_DEFAULTS


def test_no_function_of_the_command_line_is_over_60_lines():
    """The CLI parses, calls and prints: every function of the gustfmu.cli package stays short."""
    import ast
    from pathlib import Path

    import gustfmu.cli

    long = []
    for path in sorted(Path(gustfmu.cli.__file__).parent.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > 60:
                long.append(f"{path.name}:{node.name} ({node.end_lineno - node.lineno + 1} lines)")
    assert long == []


def test_help_imports_neither_scipy_nor_the_fmu_machinery():
    """`gustfmu --help` builds the parser from constants alone (the parameter and degree-of-freedom tables);
    each command group's module (and scipy, the model, fmpy) is imported when its command runs."""
    code = ("import sys\nfrom gustfmu.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            "heavy = ('scipy', 'fmpy', 'matplotlib', 'distributed', 'gustfmu_contract')\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in heavy or m.startswith('gustfmu_physics.')\n"
            "             and m not in ('gustfmu_physics.parameters', 'gustfmu_physics.dof') or m.startswith('gustfmu.cli.')\n"
            "             and m.split('.')[2] not in ('common', 'main', 'parser')), file=sys.stderr)\n"
            "import gustfmu.cli.stability\n"
            "print('scipy' in sys.modules, file=sys.stderr)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "usage: gustfmu" in proc.stdout
    assert "The gustfmu command line: worst-case gust loads of a typical section" in proc.stdout
    assert proc.stderr.splitlines() == ["[]", "True"]  # and the check can see a heavy import
