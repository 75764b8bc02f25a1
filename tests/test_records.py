"""Typed results: the figures record (``metrics.Figures``), the pair's ``metrics.json``
(``run_service.PairFigures``, which reads the files of earlier versions), the run service (one
loop, one divergence format, every figure computed once) and the catalogue as the one place
of the defaults. (Tampered figures and ``metrics.json`` files: tests/test_hostile_metadata.py.)"""

from __future__ import annotations

import dataclasses
import inspect
import json
from pathlib import Path

import numpy as np
import pytest

from hybrid_impedance.analysis import metrics
from hybrid_impedance.analysis.metrics import Figures, Impact
from hybrid_impedance.experiments import run_service, scenarios
from hybrid_impedance.experiments.run_service import (
    Divergence,
    PairFigures,
    run_scenarios,
    thesis_pair,
    wall_pair,
)
from hybrid_impedance.model.errors import ParameterError
from hybrid_impedance.present import reports

DATA = Path(__file__).parent / "data"
SAVED = {name: json.loads((DATA / f"metrics_{name}.json").read_text())
         for name in ("thesis_contact_aware", "wall_pose")}
"""``metrics.json`` of ``run thesis --contact-aware --duration 1.5`` and ``run wall --pose
--duration 1`` as the version before the typed records wrote them."""


@pytest.fixture(scope="module")
def short_run():
    scenario = scenarios.thesis(duration=0.3)
    return scenario, scenario.run()


@pytest.mark.parametrize("name", sorted(SAVED))
def test_a_metrics_file_of_the_previous_version_loads_and_writes_back_unchanged(name):
    figures = PairFigures.from_dict(SAVED[name])
    assert json.dumps(figures.to_dict()) == json.dumps(SAVED[name])       # order included
    assert figures.variable.peak_force.shape == (3,)
    assert figures.variable.torque_rms.dtype == float


def test_the_saved_files_give_their_typed_figures():
    aware = PairFigures.from_dict(SAVED["thesis_contact_aware"])
    assert aware.literal_variable is not None and aware.elbow_branch == {
        "variable": "down", "constant": "down"}
    assert aware.impact_ratio_z == pytest.approx(
        aware.variable.peak_impact_force_z / aware.constant.peak_impact_force_z)
    assert aware.variable.impacts["surface"].intended_face == "+z"
    wall = PairFigures.from_dict(SAVED["wall_pose"])
    assert wall.task_axes == {kind: ("x", "y", "z", "rx", "ry", "rz")
                              for kind in ("variable", "constant")}
    assert wall.variable.theorem6_min_margin_ii is not None
    assert len(wall.variable.theorem6_min_margin_ii) == 6


def test_the_figures_are_attributes_in_si_units_with_read_only_arrays(short_run):
    scenario, result = short_run
    figures = metrics.summary(result, params=scenario.controller)
    assert isinstance(figures.impacts["surface"], Impact)
    assert figures.samples == 300 and figures.sample_period == 1e-3
    assert np.isnan(figures.tracking_rms_free).all()      # no free sample after 1 s of 0.3 s
    assert figures.to_dict()["tracking_rms_free"] == [None, None, None]
    with pytest.raises(ValueError, match="read-only"):
        figures.torque_rms[0] = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        figures.samples = 1                                                # type: ignore[misc]
    # the in-process parameters and those rebuilt from the saved scenario agree
    assert json.dumps(figures.to_dict()) == json.dumps(metrics.summary(result).to_dict())
    assert set(metrics.UNITS) <= set(figures.names())


def test_a_figure_a_controller_does_not_define_is_none_and_left_out_of_the_file(short_run):
    scenario, result = short_run
    figures = metrics.summary(result, params=scenario.controller)
    bare = dataclasses.replace(figures, theorem6_min_margin_i=None)
    assert "theorem6_min_margin_i" not in bare.to_dict()
    assert "theorem6_min_margin_i" not in bare.names()
    assert Figures.from_dict(bare.to_dict()).theorem6_min_margin_i is None


def test_one_divergence_format():
    assert str(Divergence(0.12345, "non-finite state")) == "at t = 0.1235 s: non-finite state"


def test_the_run_service_keeps_each_scenario_with_its_run_and_figures():
    study = {"a": scenarios.thesis(duration=0.05), "b": scenarios.thesis(False, duration=0.05)}
    seen: list[str] = []
    labels: list[str] = []
    comparison = run_scenarios(study, report=lambda run: seen.append(run.name),
                               progress=lambda name: labels.append(name) or None)
    assert list(comparison) == seen == labels == ["a", "b"]
    assert comparison["a"].scenario is study["a"]          # the in-process object, not rebuilt
    assert comparison.figures["b"] is comparison["b"].figures
    assert comparison.divergences == {} and comparison["a"].status == "ok"


def test_a_pair_computes_each_figure_once_and_writes_metrics_json(tmp_path, monkeypatch):
    calls: list[int] = []
    summary = metrics.summary

    def counted(*args, **kwargs):
        calls.append(1)
        return summary(*args, **kwargs)

    monkeypatch.setattr(metrics, "summary", counted)
    tables: list[int] = []
    table = reports.thesis_table
    monkeypatch.setattr(reports, "thesis_table", lambda f: tables.append(1) or table(f))
    report, text = reports.run_thesis(tmp_path, duration=0.05, contact_aware=True,
                                      write_plots=False, write_replay=False)
    assert len(calls) == 3 and len(tables) == 1           # variable, constant, literal; one table
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert saved == report.figures.to_dict()
    assert saved["scenario"] == {"duration": 0.05, "blend": 0.0, "seed": 0,
                                 "contact_aware": True}
    assert "impact ratio z (literal var/const)" in text


def test_the_pairs_take_every_default_from_the_catalogue():
    spec = thesis_pair()
    assert spec.options == {name: scenarios.default(scenarios.thesis, name)
                            for name in ("duration", "blend", "seed")}
    assert spec.scenarios["variable"].simulation.duration == scenarios.default(
        scenarios.thesis, "duration")
    wall = wall_pair(duration=0.5)
    assert wall.options == {"robot": scenarios.default(scenarios.wall, "robot"),
                            "duration": 0.5, "seed": 0,
                            "payload": scenarios.default(scenarios.wall, "payload"),
                            "pose": False}
    assert wall.scenarios["constant"].payload_mass == scenarios.default(scenarios.wall,
                                                                        "payload")
    with pytest.raises(ParameterError, match=r"a pair is the scenarios \('variable', "
                                             r"'constant'\), got \('variable',\)"):
        run_service.PairSpec({"variable": spec.scenarios["variable"]})


def test_the_command_line_help_shows_the_catalogues_defaults(capsys):
    from hybrid_impedance.present.cli import main

    assert main(["run", "--help"]) == 0
    shown = " ".join(capsys.readouterr().out.split())
    duration = scenarios.default(scenarios.thesis, "duration")
    assert f"(default: {duration:g} for thesis, " \
           f"{scenarios.default(scenarios.wall, 'duration'):g} for wall" in shown
    assert f"(default: {scenarios.default(scenarios.wall, 'payload'):g})" in shown
    assert "{" not in shown.replace("{thesis,wall,FILE.toml}", "")


def test_the_command_line_reads_the_same_defaults_without_importing_the_catalogue():
    from hybrid_impedance.present.cli.run import catalogue_default

    for function in (scenarios.thesis, scenarios.wall):
        for name, parameter in inspect.signature(function).parameters.items():
            if parameter.default is not inspect.Parameter.empty and not isinstance(
                    parameter.default, scenarios.Impedance):
                assert catalogue_default(function.__name__, name) == parameter.default, name
