"""Two FMI hosts independent of fmpy, for cross-checks: OSP libcosim and the ecos command line.

* :func:`simulate_libcosim`: libcosimpy (OSP libcosim, C++), in this process.
* :func:`simulate_ecos_cli`: the ``ecos`` command-line host of the ``ecospy`` wheel, a
  native program without Python of its own. The pythonfmu FMU needs, in such a host,
  ``LD_PRELOAD`` of this interpreter's libpython and this venv's ``bin`` first on
  ``PATH``; ecos also needs the Debian packages libtbb12 and unzip. It takes the input
  through a scenario file (one action per step, at the step's start time) and writes
  a CSV with six decimals: the model is linear and starts at rest, so the input is
  scaled by ``scale`` and the outputs divided by it.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np

OUTPUTS = ("h", "alpha", "beta")


def simulate_libcosim(fmu: Path, inputs: dict[str, np.ndarray] | np.ndarray, dt_ns: int, start_values: dict[str, float],
                      outputs: tuple[str, ...] = OUTPUTS) -> np.ndarray:
    """Outputs (N + 1, len(outputs)) for ``inputs[name][k]`` (or a ``w_G`` array) held over step ``k`` of ``dt_ns`` ns."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    inputs = inputs if isinstance(inputs, dict) else {"w_G": np.asarray(inputs)}
    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(step_size=dt_ns)
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="gust"))
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
    for name, value in start_values.items():
        ex.real_initial_value(idx, vr[name], float(value))
    manipulator = CosimManipulator.create_override()
    ex.add_manipulator(manipulator=manipulator)
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer=observer)
    refs = [vr[k] for k in outputs]
    in_refs = [vr[k] for k in inputs]
    rows = []
    for k in range(len(next(iter(inputs.values())))):
        assert manipulator.slave_real_values(idx, in_refs, [float(v[k]) for v in inputs.values()])
        assert ex.step()
        if k == 0:
            rows.append([0.0] * len(refs))  # at rest before the first step
        rows.append(observer.last_real_values(idx, refs))
    return np.array(rows)


def ecos_environment() -> dict[str, str]:
    """Environment for a native host loading the pythonfmu FMU (see module notes)."""
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    return dict(os.environ, LD_PRELOAD=str(libpython), PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ["PATH"])


def ecos_binary(folder: Path) -> Path:
    """A runnable copy of ecospy's ``ecos`` (the wheel installs it without its execute bit)."""
    import ecospy

    src = Path(ecospy.__file__).parent / "binaries"
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("ecos", "proxyfmu"):
        dst = folder / name
        shutil.copy2(src / name, dst)
        dst.chmod(dst.stat().st_mode | stat.S_IXUSR)
    return folder / "ecos"


def simulate_ecos_cli(
    fmu: Path, w: np.ndarray, dt: float, work: Path, scale: float = 1e6, env: dict[str, str] | None = None
) -> tuple[np.ndarray, subprocess.CompletedProcess]:
    """Outputs (N + 1, 3) from the ecos command line, and its completed process.

    ``env`` defaults to :func:`ecos_environment` (what the pythonfmu FMU needs).
    """
    work.mkdir(parents=True, exist_ok=True)
    ecos = ecos_binary(work / "bin")
    actions = []
    previous = 0.0  # the input's start value
    for k, value in enumerate(w):
        if value != previous:
            actions.append(
                f'  <ecos:Action t="{k * dt!r}"><ecos:Variable id="instance::w_G">'
                f'<ecos:real value="{float(scale * value)!r}"/></ecos:Variable></ecos:Action>'
            )
            previous = value
    ns = 'xmlns:ecos="http://github.com/Ecos-platform/ecos"'
    (work / "scenario.xml").write_text(
        f'<?xml version="1.0" encoding="UTF-8"?>\n<ecos:Scenario {ns}>\n' + "\n".join(actions) + "\n</ecos:Scenario>\n"
    )
    variables = "".join(f'<ecos:variable name="{v}"/>' for v in OUTPUTS)
    (work / "csv.xml").write_text(
        f'<?xml version="1.0" encoding="UTF-8"?>\n<ecos:CsvConfig {ns}><ecos:components>'
        f'<ecos:component name="instance">{variables}</ecos:component></ecos:components></ecos:CsvConfig>\n'
    )
    local = work / fmu.name
    shutil.copy2(fmu, local)
    cmd = [str(ecos), "simulate", "--path", str(local), "--stopTime", repr((len(w) + 0.5) * dt), "--stepSize", repr(dt),
           "--noParallel", "--scenarioConfig", "scenario.xml", "--csvConfig", "csv.xml"]
    proc = subprocess.run(cmd, cwd=work, env=ecos_environment() if env is None else env, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        return np.empty((0, len(OUTPUTS))), proc
    raw = np.genfromtxt(work / f"{local.stem}.csv", delimiter=",", names=True, autostrip=True)
    columns = [f"instance{name}REAL" for name in OUTPUTS]  # "instance::h[REAL]" after genfromtxt's cleaning
    # half a step past the last point: ecos stops one step short at an exact stop time
    return np.column_stack([raw[c] for c in columns])[: len(w) + 1] / scale, proc
