"""The FMU provider (gustfmu.fmu_provider): the one answer to "which FMU for this configuration"."""

from __future__ import annotations

import pickle
import shutil
from pathlib import Path

import pytest

from gustfmu.fmu_build import built_digest, source_digest
from gustfmu.fmu_provider import FmuChoice, FmuKind, SectionFmus, controller_fmu, section_fmus
from gustfmu_physics.parameters import ModelOptions, SectionParameters


@pytest.mark.parametrize("text, expected", [
    (None, FmuChoice(FmuKind.BUILD)),
    ("native", FmuChoice(FmuKind.NATIVE)),
    ("dist/GustSection.fmu", FmuChoice(FmuKind.FILE, Path("dist/GustSection.fmu"))),
    (Path("native"), FmuChoice(FmuKind.NATIVE)),
    ("./native", FmuChoice(FmuKind.FILE, Path("native"))),
])
def test_fmu_option_is_parsed_into_a_typed_choice(text, expected):
    assert FmuChoice.parse(text) == expected


@pytest.mark.parametrize("kind, path", [(FmuKind.FILE, None), (FmuKind.NATIVE, Path("x.fmu")), (FmuKind.BUILD, Path("x"))])
def test_a_choice_has_a_path_exactly_when_it_is_a_file(kind, path):
    with pytest.raises(ValueError, match="path"):
        FmuChoice(kind, path)


@pytest.mark.parametrize("kwargs", [{}, {"fmu": Path("a.fmu"), "native_folder": Path("n")}])
def test_section_fmus_are_one_fmu_or_a_native_folder(kwargs):
    with pytest.raises(ValueError, match="exactly one"):
        SectionFmus(**kwargs)


def test_user_file_is_only_an_existing_file(tmp_path):
    assert FmuChoice.parse(str(tmp_path / "missing.fmu")).user_file is None
    assert FmuChoice.parse("native").user_file is None
    (tmp_path / "a.fmu").write_bytes(b"")
    assert FmuChoice.parse(str(tmp_path / "a.fmu")).user_file == tmp_path / "a.fmu"


def test_the_build_is_found_through_the_environment_and_used_when_fresh(tmp_path, monkeypatch, built_fmu):
    fresh = tmp_path / "env.fmu"
    shutil.copy(built_fmu, fresh)
    monkeypatch.setenv("GUSTFMU_FMU", str(fresh))
    fmus = section_fmus(FmuChoice())
    assert fmus == SectionFmus(fresh) and not fmus.per_configuration
    assert fmus.section(SectionParameters(U=10.0), ModelOptions()) == fresh  # one FMU for every configuration
    # a job's own folder wins over the environment (paper --out)
    own = tmp_path / "own" / "GustSection.fmu"
    own.parent.mkdir()
    shutil.copy(built_fmu, own)
    assert section_fmus(FmuChoice(), build=own).fmu == own


def test_a_foreign_file_is_used_as_it_is(tmp_path, native_fmu):
    foreign = tmp_path / "foreign.fmu"
    shutil.copy(native_fmu, foreign)
    assert section_fmus(FmuChoice.parse(str(foreign))).fmu == foreign
    assert built_digest(foreign) is None and foreign.read_bytes() == native_fmu.read_bytes()


def test_a_stale_build_at_a_user_path_is_built_again(tmp_path, built_fmu):
    import zipfile

    stale = tmp_path / "stale.fmu"
    with zipfile.ZipFile(built_fmu) as zin, zipfile.ZipFile(stale, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item.filename, b'{"source_digest": "old"}' if item.filename.endswith("gustfmu_build.json") else data)
    assert built_digest(stale) == "old"
    assert built_digest(section_fmus(FmuChoice.parse(str(stale))).fmu) == source_digest()


def test_native_fmus_are_one_per_configuration_and_cached(tmp_path, monkeypatch, native_cache):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    shutil.copytree(native_cache, tmp_path / "xdg" / "gustfmu" / "native")  # the compiled binary, not again
    fmus = section_fmus(FmuChoice(FmuKind.NATIVE))
    assert fmus.per_configuration and fmus.native_folder == tmp_path / "xdg" / "gustfmu" / "native-fmus"
    a = fmus.section(SectionParameters(U=20.0), ModelOptions())
    b = fmus.section(SectionParameters(U=21.0), ModelOptions())
    assert a != b and a.parent == fmus.native_folder
    stamp = a.stat().st_mtime_ns
    assert pickle.loads(pickle.dumps(fmus)).section(SectionParameters(U=20.0), ModelOptions()) == a  # a Dask worker's
    assert a.stat().st_mtime_ns == stamp  # not exported again


def test_the_controller_fmu_lives_in_the_folder_or_only_as_long_as_it_is_used(tmp_path, monkeypatch, native_cache):
    from gustfmu_physics.lti import StateSpace

    import numpy as np

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    shutil.copytree(native_cache, tmp_path / "xdg" / "gustfmu" / "native")
    gain = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[0.5]]), ("h_ddot",), ("beta_c",))
    with controller_fmu(gain, tmp_path, "a gain") as fmu:
        assert fmu == tmp_path / "GustController.fmu" and fmu.is_file()
    assert fmu.is_file()
    with controller_fmu(gain) as fmu:
        assert fmu.is_file()
    assert not fmu.exists()
