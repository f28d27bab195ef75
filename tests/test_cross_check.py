"""The FMI cross-check tree (``gustfmu cross-check``): every entry validates, and its inputs
replayed through every host that runs here give its reference result within its RelTol."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
from fmpy.util import read_ref_opt_file

from gustfmu.cli import main
from gustfmu.cross_check import write_cross_check_tree
from gustfmu.fmu_run import simulate_fmu_checked
from tests.helpers import ALL_OUTPUTS, rel
from tests.second_hosts import simulate_libcosim

EXPECTED = {("2.0", "cs", "linux64", "GustSection")} | {
    (version, interface, platform, "GustSectionNative") for interface in ("cs", "me")
    for version, platform in (("2.0", "linux64"), ("2.0", "win64"), ("3.0", "x86_64-linux"), ("3.0", "x86_64-windows"))} | {
    (version, "cs", platform, "GustController")
    for version, platform in (("2.0", "linux64"), ("2.0", "win64"), ("3.0", "x86_64-linux"), ("3.0", "x86_64-windows"))}


@pytest.fixture(scope="module")
def tree(tmp_path_factory, native_cache):
    return write_cross_check_tree(tmp_path_factory.mktemp("xc"), cache=native_cache)


def test_the_tree_has_every_fmu_and_each_entry_validates(tree):
    assert {(e.fmi_version, e.interface, e.platform, e.model) for e in tree} == EXPECTED
    for entry in tree:
        assert validate_test_fmu(str(entry.folder)) == [], entry.folder
        assert {p.name for p in entry.folder.iterdir()} == {f"{entry.model}{s}" for s in
                                                              (".fmu", "_in.csv", "_ref.csv", "_ref.opt")} | {"README.md"}


def _replay(entry):
    inputs = np.genfromtxt(entry.folder / f"{entry.model}_in.csv", delimiter=",", names=True)
    ref = np.genfromtxt(entry.folder / f"{entry.model}_ref.csv", delimiter=",", names=True)
    opt = read_ref_opt_file(str(entry.folder / f"{entry.model}_ref.opt"))
    return inputs, ref, opt


def _sorted(tree):
    return sorted(tree, key=lambda e: (e.fmi_version, e.interface, e.platform, e.model))


@pytest.mark.parametrize("index", range(len([e for e in EXPECTED if e[1] == "cs"])))
def test_each_entry_replays_through_fmpy_and_libcosim(tree, index):
    """The controller's entries too: its sensor inputs (the section's reference outputs) give its
    command to RelTol through its own FMU."""
    entry = [e for e in _sorted(tree) if e.interface == "cs"][index]
    inputs, ref, opt = _replay(entry)
    assert opt["RelTol"] == 1e-10 and opt["StepSize"] == 1e-3
    histories = {name: inputs[name] for name in inputs.dtype.names[1:]}
    outputs = ref.dtype.names[1:]
    expected = ({"h_ddot", "alpha_dot"}, ("beta_c",)) if entry.model == "GustController" else ({"w_G", "beta_c"}, ALL_OUTPUTS)
    assert (set(histories), outputs) == expected
    result = simulate_fmu_checked(entry.folder / f"{entry.model}.fmu", inputs["time"], histories, outputs=outputs)
    for name in outputs:
        assert rel(result[name], ref[name]) <= opt["RelTol"], (entry.folder, name)
    if entry.fmi_version == "2.0":  # OSP libcosim loads FMI 2.0 only
        other = simulate_libcosim(entry.folder / f"{entry.model}.fmu", {k: v[:-1] for k, v in histories.items()},
                                  1_000_000, {}, outputs)
        for j, name in enumerate(outputs):
            assert rel(other[:, j], ref[name]) <= opt["RelTol"], (entry.folder, name)


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_each_model_exchange_entry_replays_through_fmpy_cvode(tree, version):
    """The model-exchange entries' inputs (a step at every sample) through fmpy's CVode at the
    entry's RelTol: the reference result, the states' outputs to 1e-6 (at a step, the value before it)."""
    from fmpy import simulate_fmu

    entry = next(e for e in _sorted(tree) if e.interface == "me" and e.fmi_version == version)
    inputs, ref, opt = _replay(entry)
    assert list(inputs["time"][:3]) == [0.0, 0.001, 0.001] and inputs["w_G"][1] == inputs["w_G"][0]
    assert opt["RelTol"] == 1e-12
    result = simulate_fmu(str(entry.folder / f"{entry.model}.fmu"), fmi_type="ModelExchange", solver="CVode",
                          relative_tolerance=opt["RelTol"], stop_time=opt["StopTime"], output_interval=opt["StepSize"],
                          input=inputs, output=list(ALL_OUTPUTS))
    _, first = np.unique(result["time"], return_index=True)
    assert np.allclose(result["time"][first], ref["time"], rtol=0, atol=1e-12)
    for name in ("h", "alpha", "beta", "h_dot", "alpha_dot", "beta_dot"):
        assert rel(result[name][first], ref[name]) <= 1e-6, name


def test_cross_check_command(tmp_path, capsys, monkeypatch, native_cache):
    monkeypatch.setenv("XDG_CACHE_HOME", str(native_cache.parent / "xdg"))
    assert main(["cross-check", "-o", str(tmp_path / "xc")]) == 0
    assert "wrote 13 cross-check entries" in capsys.readouterr().out
    assert (tmp_path / "xc/fmus/3.0/cs/x86_64-windows/gustfmu").is_dir()
    assert (tmp_path / "xc/fmus/3.0/me/x86_64-windows/gustfmu").is_dir()
