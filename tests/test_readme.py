"""The README's two commands stay true: CI runs the test command verbatim."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_the_readme_test_command():
    lines = [line.strip() for line in (ROOT / "README.md").read_text().splitlines()[:10] if line.startswith("    ")]
    main_job, test_command = lines[0], lines[1]
    assert "pip install ." in main_job and "gustfmu" in main_job
    assert "pytest" in test_command
    assert test_command in (ROOT / ".ci" / "run").read_text()


def _python_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text()
    return [block.split("```", 1)[0] for block in text.split("```python\n")[1:]]


def test_every_python_block_runs_as_written(tmp_path, built_fmu):
    """Each ```python block of the README runs in a fresh interpreter, in a folder whose dist/ holds the
    project's build (so ensure_fmu finds it fresh, not stale), and prints something."""
    import shutil
    import subprocess
    import sys

    blocks = _python_blocks()
    assert len(blocks) >= 2
    (tmp_path / "dist").mkdir()
    shutil.copy(built_fmu, tmp_path / "dist" / "GustSection.fmu")
    for block in blocks:
        proc = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0 and proc.stdout.strip(), (block, proc.stderr[-2000:])


def test_a_session_without_the_loads_outputs_is_one_line(built_fmu):
    """run_loads on a session opened as the first README block opens it (the study's outputs): refused at
    once, naming the missing outputs."""
    import pytest

    from gustfmu.fmu_run import FmuSession
    from gustfmu.loads import run_loads
    from gustfmu.paper import fmu_outputs
    from gustfmu_physics.flight_point import flight_point

    with FmuSession(built_fmu, outputs=fmu_outputs) as session:
        with pytest.raises(ValueError, match=r"not h_ddot, lift, M_alpha, M_beta: open it with outputs="):
            run_loads(flight_point({}), session, step=0.01)
