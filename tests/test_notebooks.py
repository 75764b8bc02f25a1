"""The notebooks in notebooks/ run top to bottom (with short simulations) and are stored clean."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
DURATIONS = {"06_tuning": "3.0", "07_explore": "3.0"}
"""HI_DURATION of a notebook whose checks need more than 0.5 s: 07's wall arm touches the wall
at about 2.1 s (its panel's runs are compiled, a few tenths of a second each); 06's thesis
touches its wall at 2.1 s too, and a trial whose runs miss an intended face is infeasible, so
shorter runs leave no feasible trial and no best.toml."""


def test_the_notebooks_are_there():
    assert [p.name for p in NOTEBOOKS] == ["01_quickstart.ipynb",
                                           "02_variable_vs_constant_impedance.ipynb",
                                           "03_your_own_robot.ipynb",
                                           "04_your_own_controller.ipynb",
                                           "05_why_the_impact_halves.ipynb",
                                           "06_tuning.ipynb",
                                           "07_explore.ipynb"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_stored_without_outputs(path):
    notebook = nbformat.read(path, as_version=4)
    nbformat.validate(notebook)
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert all(cell.outputs == [] and cell.execution_count is None for cell in code)
    assert 'os.environ.get("HI_DURATION"' in code[0].source     # every run lasts DURATION


@pytest.mark.notebook
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_top_to_bottom(path, monkeypatch, tmp_path):
    """Run in a folder of its own: the notebooks write replay.html and out/ where they run."""
    monkeypatch.setenv("HI_DURATION", DURATIONS.get(path.stem, "0.5"))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    notebook = nbformat.read(path, as_version=4)
    NotebookClient(notebook, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = [out for cell in notebook.cells if cell.cell_type == "code" for out in cell.outputs]
    assert not [out for out in outputs if out.output_type == "error"]
    # the last cell shows the Meshcat replay inline, as a self-contained page in an iframe
    last = notebook.cells[-1].outputs
    if path.stem == "07_explore":         # the panels are widgets, their checks assertions
        views = [out for out in outputs if "application/vnd.jupyter.widget-view+json"
                 in out.get("data", {})]
        assert len(views) == 2
    assert last and "<iframe srcdoc=" in last[0]["data"]["text/html"]
