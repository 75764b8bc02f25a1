"""``index.html`` in every output folder (``run``, ``run FILE.toml``, ``compare``, ``sweep``,
``tune``): the command's table, the runs' own labels, and every picture and file it links is
in the folder; ``pareto.png``'s axes carry the figures' units."""

from __future__ import annotations

import html
import re
from pathlib import Path

import pytest

from hybrid_impedance.analysis import metrics
from hybrid_impedance.present.cli import main

SCENARIO = """\
[scenario]
catalogue = "thesis"
contact_aware = true
duration = 0.05
[scenario.set]
"controller.c1[2]" = 18.0
"""

TUNING = """\
name = "pages"
seed = 1
[base]
catalogue = "thesis"
contact_aware = true
duration = 0.05
[space]
"controller.c1[2]" = { low = 10.0, high = 40.0, log = true }
[robust]
seeds = [0]
payloads = [0.0]
[[objective]]
figure = "peak_impact_force_z"
[[objective]]
figure = "torque_rms"
reduce = "norm"
[constraints]
theorem6_negative_time = 1.0
"""


def _page(folder: Path, title: str, *texts: str) -> str:
    """``folder/index.html``, checked to be headed ``title``, to show each of ``texts`` and to
    link only files that are in ``folder`` (every PNG of the folder among them)."""
    page = (folder / "index.html").read_text(encoding="utf-8")
    assert f"<h1>{html.escape(title)}</h1>" in page
    for text in texts:
        assert html.escape(text) in page, text
    links = set(re.findall(r'(?:src|href)="([^"]+)"', page))
    assert links, "the page links nothing"
    assert all((folder / html.unescape(link)).is_file() for link in links), links
    assert {p.name for p in folder.glob("*.png")} <= links
    return page


def _table(printed: str) -> str:
    """The table the command printed: its lines up to the first ``wrote`` line."""
    lines = printed.splitlines()
    end = next((i for i, line in enumerate(lines) if line.startswith("wrote ")), len(lines))
    assert end > 2, printed
    return "\n".join(lines[:end]).strip("\n")


@pytest.mark.parametrize("argv, title, labels", [
    (["run", "thesis"], "thesis-variable and thesis-constant", ["variable", "constant"]),
    (["run", "thesis", "--contact-aware"], "thesis-contact-aware and thesis-constant",
     ["contact-aware", "constant"]),
    (["run", "wall", "--robot", "ur5"], "wall-ur5-variable and wall-ur5-constant",
     ["variable", "constant"]),
])
def test_a_named_run_has_its_page_with_its_table_and_labels(argv, title, labels, tmp_path,
                                                            capsys):
    out = tmp_path / "out"
    assert main([*argv, "--duration", "0.05", "--out", str(out)]) == 0
    page = _page(out, title, _table(capsys.readouterr().out))
    assert all(f'href="{label}.npz"' in page for label in labels)


def test_run_file_names_its_runs_by_the_file_and_constant_c2(tmp_path, capsys):
    path = tmp_path / "tuned.toml"
    path.write_text(SCENARIO)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert printed.splitlines()[0].split()[1:] == ["tuned.toml", "constant", "c2"]
    page = _page(out, "tuned.toml against constant c_2", _table(printed))
    assert "variable, constant" not in page
    assert {p.name for p in out.glob("*.npz")} == {"variable.npz", "constant.npz"}
    replay = (out / "replay.html").read_text(encoding="utf-8")
    assert "tuned.toml" in replay and "constant c_2" in replay     # the runs' own labels


def test_compare_has_its_page(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["compare", "joint-space", "--duration", "0.05", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    _page(out, "compare joint-space", _table(printed))


def test_sweep_has_its_page(tmp_path, capsys):
    study = tmp_path / "study.toml"
    study.write_text('[base]\nscenario = "thesis"\nduration = 0.05\n[[sweep]]\nname = "s"\n'
                     "[sweep.grid]\nseed = [0, 1]\n")
    out = tmp_path / "out"
    assert main(["sweep", str(study), "--out", str(out), "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    summary = printed.split("\n2 points:")[0].strip("\n")
    _page(out, "sweep study", summary)


def test_tune_has_its_page_with_the_trials_figures(tmp_path, capsys):
    pytest.importorskip("optuna")
    file = tmp_path / "pages.toml"
    file.write_text(TUNING)
    out = tmp_path / "out"
    assert main(["tune", str(file), "--out", str(out), "--trials", "2", "--workers", "1"]) == 0
    assert f"wrote {out / 'index.html'}" in capsys.readouterr().out
    page = _page(out, "tune pages", "peak_impact_force_z (N), minimize",
                 "torque_rms (N·m), minimize", "constraint theorem6_negative_time",
                 "2 finished trials")
    assert re.search(r"trial +0 \(complete\) +\d+ \(complete\)", page)
    assert {"pareto.png", "importance.png", "trials.csv", "best.toml"} <= set(
        re.findall(r'(?:src|href)="([^"]+)"', page))


def test_pareto_axes_carry_the_units_metrics_declares(tmp_path, monkeypatch):
    pytest.importorskip("optuna")
    from hybrid_impedance.experiments.tune import load_tuning_file, outputs, tune

    figures = []
    monkeypatch.setattr(outputs, "_save", lambda fig, path: figures.append(fig) or path)
    file = tmp_path / "pages.toml"
    file.write_text(TUNING)
    outcome = tune(load_tuning_file(file), tmp_path / "out", trials=1, workers=1)
    assert outcome.chosen == 0                          # the base trial, drawn
    ax = figures[0].axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("peak_impact_force_z (N)", "torque_rms (N·m)")


@pytest.mark.parametrize("figure, shown", [
    ("peak_impact_force_z", "peak_impact_force_z (N)"), ("torque_rms", "torque_rms (N·m)"),
    ("torque_rms[2]", "torque_rms[2] (N·m)"), ("tracking_rms_free[1]",
                                               "tracking_rms_free[1] (m)"),
    ("impact_speed_z", "impact_speed_z (m/s)"), ("torque_saturated_any", "torque_saturated_any"),
    ("lift_offs", "lift_offs")])
def test_a_figure_label_has_its_declared_unit_or_none(figure, shown):
    assert metrics.label(figure) == shown


def test_every_declared_unit_is_a_figure_of_summary():
    from hybrid_impedance.experiments import scenarios

    figures = metrics.summary(scenarios.thesis(duration=0.02).run())
    assert set(metrics.UNITS) <= set(figures.to_dict())
