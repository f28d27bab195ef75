"""The settings of the command line (gustfmu.configuration): ``NAME=VALUE`` items on top of a named
case, their one-line refusals, and the ``NAME=START:STOP:STEP`` sweeps."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from gustfmu.configuration import CASES, apply_settings, parse_settings, parse_sweep
from gustfmu_physics.parameters import GustParameters, SectionParameters


def test_conner_preset_values_and_set_on_top():
    case = CASES["conner1997"]
    values = parse_settings(["U=12", "zeta_h=0"], case="conner1997")
    assert values["U"] == 12.0 and values["zeta_h"] == 0.0 and values["b"] == 0.127
    assert values["omega_h"] == pytest.approx(math.sqrt(2818.8 / 3.39298))
    assert "beta_freeplay" not in values
    assert parse_settings([], case="conner1997", freeplay=True)["beta_freeplay"] == pytest.approx(math.radians(2.12))
    assert case.values["e"] == -0.5 and case.values["a"] == 0.5  # Conner's elastic axis a and hinge c
    with pytest.raises(ValueError, match="unknown case 'nope'"):
        parse_settings([], case="nope")


@pytest.mark.parametrize("items, message", [
    (["U"], "setting 'U' is not of the form NAME=VALUE"),
    (["speed=3"], "unknown parameter 'speed'; valid names: b, e, a, m,"),
    (["U=fast"], "`U`: 'fast' is not a number"),
    (["U=1_0"], "`U`: '1_0' is not a number"),  # Python's digit separators are not numbers here
])
def test_a_bad_setting_is_one_line_naming_it(items, message):
    with pytest.raises(ValueError, match="^" + re.escape(message)) as info:
        parse_settings(items)
    assert "\n" not in str(info.value)


def test_settings_go_to_the_section_or_the_gust_and_are_checked_there():
    """A later item wins; the gust's L goes to the gust parameters, U to the section; a value out of
    range is refused in one line naming the parameter, the value and the range; a name the project
    does not know passes with known_names=False (the FMU session checks it)."""
    settings = parse_settings(["U=30", "L=500", "U=20"])
    assert settings == {"U": 20.0, "L": 500.0}
    params, gust = apply_settings(settings)
    assert params == SectionParameters().replace(U=20.0) and gust == GustParameters().replace(L=500.0)
    with pytest.raises(ValueError, match=r"^`U` = -3.0 is out of range: it must be in \(0, 1000\)$"):
        apply_settings(parse_settings(["U=-3"]))
    with pytest.raises(ValueError, match=r"^`L` = -1.0 is out of range: it must be in \(0, 100000\)$"):
        apply_settings(parse_settings(["L=-1"]))
    assert parse_settings(["speed=3"], known_names=False) == {"speed": 3.0}


def test_a_sweep_includes_its_stop_and_refuses_bad_bounds():
    name, values = parse_sweep("omega_beta=5:120:5")
    assert name == "omega_beta" and values.size == 24 and values[-1] == 120.0
    np.testing.assert_array_equal(parse_sweep("U=0.1:0.3:0.1")[1], 0.1 + 0.1 * np.arange(3))
    for text, message in [
        ("omega_beta=5:120", "sweep 'omega_beta=5:120' is not of the form NAME=START:STOP:STEP"),
        ("omega_beta=5:120:0", "sweep of `omega_beta`: STEP = 0.0 must be finite and > 0"),
        ("omega_beta=5:1:1", "sweep of `omega_beta`: STOP = 1.0 must be >= START = 5.0"),
        ("omega_beta=1:1e5:1", "`--sweep points` = 100000.0 is out of range: it must be in [1, 1000]"),
        ("speed=1:2:1", "unknown parameter 'speed'"),
    ]:
        with pytest.raises(ValueError, match="^" + re.escape(message)):
            parse_sweep(text)
