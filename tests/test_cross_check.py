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

EXPECTED = {("2.0", "linux64", "GustSection")} | {
    (version, platform, model) for version, platforms in (("2.0", ("linux64", "win64")),
                                                          ("3.0", ("x86_64-linux", "x86_64-windows")))
    for platform in platforms for model in ("GustSectionNative", "GustController")}


@pytest.fixture(scope="module")
def tree(tmp_path_factory, native_cache):
    return write_cross_check_tree(tmp_path_factory.mktemp("xc"), cache=native_cache)


def test_the_tree_has_every_fmu_and_each_entry_validates(tree):
    assert {(e.fmi_version, e.platform, e.model) for e in tree} == EXPECTED
    for entry in tree:
        assert validate_test_fmu(str(entry.folder)) == [], entry.folder
        assert {p.name for p in entry.folder.iterdir()} == {f"{entry.model}{s}" for s in
                                                              (".fmu", "_in.csv", "_ref.csv", "_ref.opt")} | {"README.md"}


def _replay(entry):
    inputs = np.genfromtxt(entry.folder / f"{entry.model}_in.csv", delimiter=",", names=True)
    ref = np.genfromtxt(entry.folder / f"{entry.model}_ref.csv", delimiter=",", names=True)
    opt = read_ref_opt_file(str(entry.folder / f"{entry.model}_ref.opt"))
    return inputs, ref, opt


@pytest.mark.parametrize("index", range(len(EXPECTED)))
def test_each_entry_replays_through_fmpy_and_libcosim(tree, index):
    """The controller's entry too: its sensor inputs (the section's reference outputs) give its
    command to RelTol through its own FMU."""
    entry = sorted(tree, key=lambda e: (e.fmi_version, e.platform, e.model))[index]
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


def test_cross_check_command(tmp_path, capsys, monkeypatch, native_cache):
    monkeypatch.setenv("XDG_CACHE_HOME", str(native_cache.parent / "xdg"))
    assert main(["cross-check", "-o", str(tmp_path / "xc")]) == 0
    assert "wrote 9 cross-check entries" in capsys.readouterr().out
    assert (tmp_path / "xc/fmus/3.0/cs/x86_64-windows/gustfmu").is_dir()
