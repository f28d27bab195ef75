"""The README's two commands stay true: CI runs the test command verbatim."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_the_readme_test_command():
    lines = [line.strip() for line in (ROOT / "README.md").read_text().splitlines()[:10] if line.startswith("    ")]
    main_job, test_command = lines[0], lines[1]
    assert "pip install ." in main_job and "gustfmu" in main_job
    assert "pytest" in test_command
    assert test_command in (ROOT / ".ci" / "run").read_text()
