"""The FMU outside this test process: a second FMI host, plain user scripts, valgrind.

These tests install nothing: ``.ci/run`` installs the hosts (pip) and the system
libraries (libtbb12, unzip, valgrind) they need. They are not skipped.
"""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from gustfmu.pythonfmu_patch import INNER_LIBRARY, UNPATCHED_SHA256
from tests.second_hosts import OUTPUTS, simulate_ecos_cli, simulate_libcosim

SCRIPT = Path(__file__).parent / "scripts" / "plain_fmpy_user.py"
SUPPRESSIONS = Path(__file__).parent / "scripts" / "valgrind-ld.so.supp"
DT = 1e-3


def _gust(n: int) -> np.ndarray:
    t = np.arange(n) * DT
    rng = np.random.default_rng(42)
    return np.sin(25 * t) + 0.3 * rng.normal(size=n)


def _fmpy_outputs(fmu_session, w, start_values):
    result = fmu_session.simulate({"w_G": w}, DT, start_values)
    return np.column_stack([result[name] for name in OUTPUTS])


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize("start_values", [{}, {"U": 20.0, "omega_beta": 45.0}])
def test_libcosim_agrees_with_fmpy(built_fmu, fmu_session, start_values):
    w = _gust(1500)
    other = simulate_libcosim(built_fmu, w, 1_000_000, start_values)
    assert _rel(other, _fmpy_outputs(fmu_session, w, start_values)) <= 1e-6  # measured: 0 (bit-identical)


def test_ecos_native_host_agrees_with_fmpy(built_fmu, fmu_session, tmp_path):
    w = _gust(1000)
    other, proc = simulate_ecos_cli(built_fmu, w, DT, tmp_path / "ecos")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert other.shape == (1001, 3)
    assert _rel(other, _fmpy_outputs(fmu_session, w, {})) <= 1e-6  # measured: ~5e-10 (CSV rounding)


def _unpatched_copy(fmu: Path, out: Path) -> Path:
    """The same FMU with pythonfmu's stock binary behind the guard (the control for the exit-time checks)."""
    import pythonfmu

    stock = (Path(pythonfmu.__file__).parent / "resources/binaries/linux64/libpythonfmu-export.so").read_bytes()
    import hashlib

    assert hashlib.sha256(stock).hexdigest() == UNPATCHED_SHA256
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = stock if item.filename == f"binaries/linux64/{INNER_LIBRARY}" else zin.read(item.filename)
            zout.writestr(item.filename, data)
    return out


def test_fifty_plain_fmpy_scripts_exit_cleanly(built_fmu):
    """The exit-time heap corruption of pythonfmu 0.7.0 is gone: 50 consecutive runs of a
    plain fmpy script all exit 0 (the stock binary fails some of them with status 134)."""
    codes = []
    for _ in range(50):
        proc = subprocess.run([sys.executable, str(SCRIPT), str(built_fmu)], capture_output=True, text=True, timeout=120)
        codes.append(proc.returncode)
        assert proc.stdout.startswith("1.000 "), proc.stderr[-2000:]
    assert codes == [0] * 50


def _valgrind(fmu: Path) -> subprocess.Popen:
    cmd = ["valgrind", f"--suppressions={SUPPRESSIONS}", sys.executable, str(SCRIPT), str(fmu)]
    env = dict(os.environ, PYTHONMALLOC="malloc")  # let valgrind see every allocation
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def test_valgrind_sees_no_invalid_access_at_exit(built_fmu, tmp_path):
    """Deterministic check of the same fix: valgrind reports the stock binary's use after
    free in finalizePythonInterpreter at exit, and nothing for the patched one."""
    control = _unpatched_copy(built_fmu, tmp_path / "GustSection.fmu")
    patched, stock = _valgrind(built_fmu), _valgrind(control)
    out_p, err_p = patched.communicate(timeout=900)
    out_s, err_s = stock.communicate(timeout=900)
    assert "Invalid read" in err_s and "finalizePythonInterpreter" in err_s  # the check can fail
    for kind in ("Invalid read", "Invalid write", "Invalid free"):
        assert kind not in err_p, err_p[-3000:]
    assert patched.returncode == 0 and out_p.startswith("1.000 "), err_p[-3000:]
