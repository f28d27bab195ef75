"""Names and units of the commands' JSON documents (gustfmu.document_keys): one table over the commands,
the README's table of deprecated keys, and the covering rule itself.

The costly documents (loads, gla, lco, the paper job's results.json, the controller file) are checked
where their tests already make them, with the same helper (tests.helpers.check_document).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from gustfmu.cli import main
from gustfmu.document_keys import DEPRECATED_KEYS, DOCUMENTS, DeprecatedKey, document_units, uncovered, unit_of
from gustfmu_physics.parameters import SectionParameters
from tests.helpers import check_document

ROOT = Path(__file__).resolve().parents[1]

#: (document, convention, argv): ``{native}`` and ``{pythonfmu}`` are the FMUs of the paper's point.
COMMANDS = [
    ("flutter", None, ["flutter", "--json"]),
    ("flutter", None, ["flutter", "--json", "--sweep", "omega_beta=40:60:10"]),
    ("frequency-response", "consistent", ["frequency-response", "--json", "--points", "20"]),
    ("frequency-response", "consistent", ["frequency-response", "--json", "--points", "20", "--input", "beta_c"]),
    ("mft", "consistent", ["mft", "--json", "--fmu", "{native}"]),
    ("mft", "paper", ["mft", "--json", "--convention", "paper", "--fmu", "{pythonfmu}"]),
    ("one-minus-cosine", "consistent", ["one-minus-cosine", "--json", "--n", "1", "--fmu", "{native}"]),
    ("worst-case", None, ["worst-case", "--json", "--fmu", "{native}", "--input", "w_G", "--output", "h,lift",
                          "--dt", "0.01"]),
]


@pytest.mark.parametrize("document, convention, argv", COMMANDS, ids=[" ".join(c[2][:3]) for c in COMMANDS])
def test_every_document_has_its_units_and_its_deprecated_keys(document, convention, argv, capsys, native_fmu,
                                                               built_fmu):
    argv = [a.format(native=native_fmu, pythonfmu=built_fmu) for a in argv]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    check_document(document, doc, convention)
    units, p = doc["units"], SectionParameters()
    if document in ("mft", "one-minus-cosine"):  # seconds, and reduced time tau = U t / b under paper
        tau = doc["tau_peak"] if convention == "paper" else doc["t_peak"] * p.U / p.b
        assert doc["t_peak"] == pytest.approx(tau * p.b / p.U, rel=1e-12) and units["t_peak"] == "s"
        assert units["tau_peak"] == ("tau" if convention == "paper" else "s")
        assert units["outputs"] == {"h": "m"} and units["energy"] == "J/m"
    if document == "mft":
        assert doc["A_bar"] == doc["sigma_hy"] / doc["gust"]["sigma_g"] and doc["K"] <= doc["sigma_hy"]
        assert doc["t0"] == pytest.approx(80 * p.b / p.U if convention == "paper" else 60.0, rel=1e-12)
    if document == "worst-case":
        assert units["outputs"] == {"h": "m", "lift": "N/m"} and units["A_bar"] == "output unit per m/s TAS"
        assert doc["A_bar"]["h"] == pytest.approx(0.0084423, rel=1e-3)  # mft's sigma_hy, sigma_g = 1 m/s
    if "beta_c" in argv:
        assert units["input"] == "rad" and units["outputs"]["lift"] == "N/m"


def test_mft_A_bar_is_per_unit_rms_gust(capsys, native_fmu):
    """sigma_hy, K and the peak grow with sigma_g; A_bar (per unit RMS gust velocity) does not."""
    assert main(["mft", "--json", "--fmu", str(native_fmu)]) == 0
    one = json.loads(capsys.readouterr().out)
    assert main(["mft", "--json", "--fmu", str(native_fmu), "--set", "sigma_g=2"]) == 0
    two = json.loads(capsys.readouterr().out)
    assert two["sigma_hy"] == pytest.approx(2 * one["sigma_hy"], rel=1e-9)
    assert two["peak"] == pytest.approx(2 * one["peak"], rel=1e-9)
    assert two["A_bar"] == pytest.approx(one["A_bar"], rel=1e-9) and one["A_bar"] == one["sigma_hy"]


def test_each_document_is_checked_somewhere():
    """Every document of gustfmu.document_keys is checked: in COMMANDS above, or by check_document in the
    test that makes it."""
    checked = {c[0] for c in COMMANDS}
    for path in (ROOT / "tests").glob("test_*.py"):
        checked |= set(re.findall(r'check_document\("([a-z-]+)"', path.read_text()))
    assert checked >= set(DOCUMENTS), set(DOCUMENTS) - checked


def test_the_readme_table_of_deprecated_keys_is_the_code_table():
    text = (ROOT / "README.md").read_text()
    table = text.split("**Deprecated keys**", 1)[1].split("\n\n", 2)[1]
    rows = [[cell.strip().strip("`") for cell in line.strip().strip("|").split("|")]
            for line in table.splitlines()[2:]]
    assert [DeprecatedKey(doc, old, new, None if convention == "any" else convention)
            for doc, old, new, convention in rows] == list(DEPRECATED_KEYS)


def test_the_covering_rule():
    """A number is covered by its key, by a scope on its path, not by units["outputs"]; a key without a
    unit is reported."""
    units = {"A_bar": "output unit per m/s TAS", "outputs": {"lift": "N/m"},
             "actuator": {"beta": "rad", "beta_rate": "rad/s"}, "max": "output unit"}
    assert unit_of(units, ("continuous", "A_bar", "lift")) == "output unit per m/s TAS"
    assert unit_of(units, ("actuator", "closed", "beta_rate", "largest")) == "rad/s"
    assert unit_of(units, ("discrete", "outputs", "lift", "max")) == "output unit"
    assert unit_of(units, ("discrete", "outputs", "lift", "H_max")) is None
    doc = {"A_bar": {"lift": 1.0}, "stable": True, "H_max": [1.0, 2.0], "note": "text", "units": units}
    assert uncovered(doc) == ["H_max"]
    loads = document_units("loads", {"lift": "N/m"})
    assert loads["Fg"] == "1" and loads["flight_point"]["F_g"] == "1" and loads["parameters"]["b"] == "m"
