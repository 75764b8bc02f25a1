"""The type checker and the linter are part of the test command: ``mypy`` on ``src/`` and
``ruff check`` on the repository (both configured in pyproject.toml) report no error."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_mypy_reports_no_error_on_the_package():
    run = subprocess.run([sys.executable, "-m", "mypy"], cwd=ROOT, capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:]


def test_ruff_reports_no_error_on_the_repository():
    run = subprocess.run([sys.executable, "-m", "ruff", "check", "."], cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:]


def test_the_tools_that_judge_the_code_are_pinned_exactly():
    """A range (``mypy>=1.10``) installs the newest mypy on a new machine, which may report
    what CI's did not: every checker, linter and stub package of the test extra is ``==``."""
    try:
        import tomllib
    except ModuleNotFoundError:                    # Python 3.10
        import tomli as tomllib

    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]["test"]
    judges = {"mypy", "ruff", "pandas-stubs"}
    pins = {spec.split("==")[0]: spec for spec in extra if "==" in spec}
    assert judges <= set(pins), f"not pinned with ==: {sorted(judges - set(pins))}"
