"""Hostile saved results and scenario data: tampered NPZ metadata and series are refused by the
one loader (``SimulationResult.load``) in one line before replay or metrics use them;
``Scenario.from_dict`` is strict on types and complete; same-named files replay side by side;
tampered figures and ``metrics.json`` files (``Figures.from_dict``, ``PairFigures.from_dict``)
are refused in one line naming the entry."""

from __future__ import annotations

import ast
import json
import re
import typing
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid_impedance import ParameterError, Scenario
from hybrid_impedance.analysis import metrics
from hybrid_impedance.analysis.metrics import Figures
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.run_service import PairFigures
from hybrid_impedance.model.errors import ResultFileError
from hybrid_impedance.plant.result import SimulationResult
from hybrid_impedance.present.cli import main
from hybrid_impedance.present.cli.replay import path_labels
from hybrid_impedance.present.viz import Replay

AGAIN = "write it again with 'run' (or re-run its scenario)"


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> Path:
    simulator, q0 = scenarios.thesis(duration=0.02).build()
    return simulator.run(q0).save(tmp_path_factory.mktemp("saved") / "run.npz")


def _tampered(saved: Path, tmp_path: Path, metadata=None, **series) -> Path:
    """A copy of ``saved`` with its metadata changed by ``metadata(meta)`` and some series
    replaced."""
    with np.load(saved) as npz:
        arrays = {name: npz[name] for name in npz.files}
    meta = json.loads(str(arrays.pop("metadata")))
    if metadata is not None:
        metadata(meta)
    arrays.update(series)
    path = tmp_path / "tampered.npz"
    np.savez(path, metadata=np.array(json.dumps(meta)), **arrays)
    return path


def _set(path: str, value):
    """A metadata change: the entry at ``path`` (keys separated by '/') set, or removed when
    ``value`` is ``...``."""
    def change(meta):
        *parents, last = path.split("/")
        node = meta
        for key in parents:
            node = node[int(key) if key.isdigit() else key]
        if value is ...:
            del node[last]
        else:
            node[last] = value
    return change


METADATA = {
    "no scenario": (_set("scenario", ...),
                    "no scenario in its metadata (the robot and the obstacles)"),
    "a scenario as a string": (_set("scenario", "thesis"),
                               "its scenario is a str, not a table"),
    "no robot": (_set("scenario/robot", ...), "its scenario has no robot (got None)"),
    "a robot as a number": (_set("scenario/robot", 3), "its scenario has no robot (got 3)"),
    "an ee_frame as a list": (_set("scenario/ee_frame", ["tool"]),
                              "its scenario's ee_frame is ['tool'], not a name"),
    "locked joints as a number": (_set("scenario/locked_joints", 1),
                                  "its scenario's locked_joints is 1, not 'auto' or joint names"),
    "obstacles as a string": (_set("scenario/obstacles", "abc"),
                              "its scenario's obstacles is a str, not a list"),
    "an unknown obstacle key": (_set("scenario/obstacles/0/colour", "red"),
                                "scenario.obstacles[0] has no parameter(s) ['colour']; "
                                "known: ['center', 'damping', 'half_extents', 'intended_face', "
                                "'name', 'stiffness']"),
    "an obstacle without stiffness": (_set("scenario/obstacles/0/stiffness", ...),
                                      "scenario.obstacles[0] has no stiffness; give every "
                                      "field without a default (name, center, half_extents, "
                                      "stiffness)"),
    "a NaN stiffness": (_set("scenario/obstacles/0/stiffness", float("nan")),
                        "scenario.obstacles[0].stiffness must be a finite number, got nan"),
    "a controller as a list": (_set("scenario/controller", [1]),
                               "its scenario's controller is a list, not a table"),
    "a string c1": (_set("scenario/controller/c1", "fast"),
                    "its controller's c1 is 'fast', not finite numbers"),
    # a c1 or M_d of another length than the task's axes was a raw NumPy broadcast
    # ValueError in metrics.summary (its Theorem 6 margins)
    "an impedance_inertia of two on three axes": (
        _set("scenario/controller/impedance_inertia", [1.0, 2.0]),
        "its controller's impedance_inertia is [1.0, 2.0], not a number, 3 numbers or a 3x3 "
        "diagonal matrix (the task has 3 axes)"),
    "a c1 of one on three axes": (
        _set("scenario/controller/c1", [30.0]),
        "its controller's c1 is [30.0], not a number, 3 numbers or a 3x3 diagonal matrix (the "
        "task has 3 axes)"),
    "a c1 of ragged rows": (
        _set("scenario/controller/c1", [[30.0], [40.0, 0.0], [20.0, 0.0, 1.0]]),
        "its controller's c1 is [[30.0], [40.0, 0.0], [20.0, 0.0, 1.0]], not a number, 3 "
        "numbers or a 3x3 diagonal matrix (the task has 3 axes)"),
    "control_dt of 0": (_set("control_dt", 0),
                        "control_dt = 0 in its metadata; it must be a number of seconds > 0"),
    "control_dt 'fast'": (_set("control_dt", "fast"), "control_dt = 'fast' in its metadata; it "
                                                      "must be a number of seconds > 0"),
    "control_dt true": (_set("control_dt", True), "control_dt = True in its metadata; it must "
                                                  "be a number of seconds > 0"),
    "no control_dt": (_set("control_dt", ...),
                      "no control_dt (the sample period) in its metadata"),
    "control_dt not the sample spacing": (_set("control_dt", 0.01),
                                          "control_dt = 0.01 s in its metadata but its samples "
                                          "are 0.001 s apart"),
    "physics_dt of -1": (_set("physics_dt", -1), "physics_dt = -1 in its metadata; it must be "
                                                 "a number of seconds > 0"),
    "an obstacle name too many": (_set("obstacles", ["surface", "wall", "ghost"]),
                                  "3 obstacle names in its metadata but contact_face has 2 "
                                  "columns"),
    "obstacle names as numbers": (_set("obstacles", [1, 2]),
                                  "its obstacles are [1, 2], not names"),
    "task axes of another task": (_set("task_axes", ["q1", "q2"]),
                                  "task_axes = ['q1', 'q2'] in its metadata; expected 3 axis "
                                  "names"),
    "an engine as a number": (_set("engine", 5),
                              "metadata.engine must be a string or none, got 5"),
    "a wall time as text": (_set("wall_time_s", "1 s"),
                            "metadata.wall_time_s must be a number or none, got '1 s'"),
    "an obstacle centre of two": (_set("scenario/obstacles/0/center", [0.1, 0.2]),
                                  "scenario.obstacles[0].center must be a list of 3 entries, "
                                  "got 2: [0.1, 0.2]"),
}


@pytest.mark.parametrize("case", METADATA)
def test_tampered_metadata_is_one_line_naming_the_entry(saved, tmp_path, case):
    change, problem = METADATA[case]
    path = _tampered(saved, tmp_path, change)
    with pytest.raises(ResultFileError) as caught:
        SimulationResult.load(path)
    assert str(caught.value) == f"{path}: {problem}; {AGAIN}"


def _series(saved: Path, name: str) -> np.ndarray:
    with np.load(saved) as npz:
        return npz[name].copy()


def _nan_at(a: np.ndarray, row: int) -> np.ndarray:
    a = a.astype(float)
    a[row, 0] = np.nan
    return a


SERIES = {
    "NaN t": (lambda s: {"t": np.where(np.arange(20) == 3, np.nan, _series(s, "t"))},
              "series 't' is not finite at sample 3 (t = nan s)"),
    "decreasing t": (lambda s: {"t": _series(s, "t")[::-1].copy()},
                     "time t does not increase at sample 1 (0.019 s, then 0.018 s)"),
    "repeated t": (lambda s: {"t": np.where(np.arange(20) == 5, 0.004, _series(s, "t"))},
                   "time t does not increase at sample 5 (0.004 s, then 0.004 s)"),
    "NaN q": (lambda s: {"q": _nan_at(_series(s, "q"), 7)},
              "series 'q' is not finite at sample 7 (t = 0.007 s)"),
    "inf diagnostic": (lambda s: {"diagnostics.k_hat": np.full((20, 3), np.inf)},
                       "series 'diagnostics.k_hat' is not finite at sample 0 (t = 0 s)"),
    "zero samples": (lambda s: {name: _series(s, name)[:0] for name in np.load(s).files
                                if name != "metadata"},
                     "has zero samples: nothing to show or measure"),
    "t as a table": (lambda s: {"t": _series(s, "t")[:, None]},
                     "series 't' has dtype float64 and shape (20, 1); expected one real time "
                     "per sample"),
    "complex q": (lambda s: {"q": _series(s, "q").astype(complex)},
                  "series 'q' has dtype complex128 and shape (20, 3); expected 20 rows of real "
                  "numbers"),
    "text force": (lambda s: {"force": np.full((20, 3), "x")},
                   "series 'force' has dtype <U1 and shape (20, 3); expected 20 rows of real "
                   "numbers"),
    "a short tau": (lambda s: {"tau": _series(s, "tau")[:10]},
                    "series 'tau' has dtype float64 and shape (10, 3); expected 20 rows of real "
                    "numbers"),
    "a fourth x column": (lambda s: {"x": np.zeros((20, 4))},
                          "series 'x' has 4 columns, not 3"),
    "q and q_measured of other robots": (lambda s: {"q_measured": np.zeros((20, 7))},
                                         "series 'q_measured' has 7 columns but 'q' has 3"),
    "a contact face out of range": (lambda s: {"contact_face": np.where(
        np.arange(20)[:, None] == 4, 9, _series(s, "contact_face")).astype(np.int8)},
        "series 'contact_face' is 9 at sample 4 (obstacle 0); a face is -1 (none) or 0 to "
        "5 (-x, +x, -y, +y, -z, +z)"),
    "float contact faces": (lambda s: {"contact_face": np.zeros((20, 2))},
                            "series 'contact_face' has dtype float64 and shape (20, 2); "
                            "expected 20 rows of real numbers"),
    "a contact face past the last": (
        lambda s: {"contact_face": np.where(np.arange(40).reshape(20, 2) == 7, 6, -1)},
        "series 'contact_face' is 6 at sample 3 (obstacle 1); a face is -1 (none) or 0 to 5 "
        "(-x, +x, -y, +y, -z, +z)"),
    "a contact face below none": (
        lambda s: {"contact_face": np.full((20, 2), -2, dtype=np.int8)},
        "series 'contact_face' is -2 at sample 0 (obstacle 0); a face is -1 (none) or 0 to 5 "
        "(-x, +x, -y, +y, -z, +z)"),
}


@pytest.mark.parametrize("case", SERIES)
def test_tampered_series_are_one_line_naming_the_series(saved, tmp_path, case):
    make, problem = SERIES[case]
    path = _tampered(saved, tmp_path, **make(saved))
    with pytest.raises(ResultFileError) as caught:
        SimulationResult.load(path)
    assert str(caught.value) == (f"{path} {problem}; {AGAIN}" if problem.startswith("has")
                                 else f"{path}: {problem}; {AGAIN}")


def test_a_contact_face_out_of_range_is_refused_before_replay_or_metrics(saved, tmp_path,
                                                                          capsys):
    make, problem = SERIES["a contact face past the last"]
    path = _tampered(saved, tmp_path, **make(saved))
    assert main(["replay", str(path), "--html", str(tmp_path / "r.html")]) == 1
    assert capsys.readouterr().err == (f"hybrid-impedance replay: error: {path}: {problem}; "
                                       f"{AGAIN}\n")


@pytest.mark.parametrize("case", ["no scenario", "control_dt 'fast'", "an unknown obstacle key"])
def test_replay_and_metrics_of_a_tampered_file_are_one_line(saved, tmp_path, capsys, case):
    change, problem = METADATA[case]
    path = _tampered(saved, tmp_path, change)
    assert main(["replay", str(path), "--html", str(tmp_path / "r.html")]) == 1
    err = capsys.readouterr().err
    assert err == f"hybrid-impedance replay: error: {path}: {problem}; {AGAIN}\n"
    assert not (tmp_path / "r.html").exists()


def test_an_untampered_file_loads_and_measures_as_saved(saved):
    result = SimulationResult.load(saved)
    figures = metrics.summary(result)
    assert figures.samples == 20 and figures.duration == pytest.approx(0.02)


def test_same_named_files_replay_side_by_side_labelled_by_their_folders(saved, tmp_path):
    for folder in ("variable", "constant"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "run.npz").write_bytes(saved.read_bytes())
    paths = [tmp_path / "variable" / "run.npz", tmp_path / "constant" / "run.npz"]
    assert path_labels(paths) == ["variable/run", "constant/run"]
    assert path_labels([paths[0], paths[0]]) == ["run", "run (2)"]
    assert main(["replay", *map(str, paths), "--html", str(tmp_path / "r.html")]) == 0
    page = (tmp_path / "r.html").read_text()
    assert "variable/run" in page and "constant/run" in page
    replay = Replay({label: SimulationResult.load(p)
                     for label, p in zip(path_labels(paths), paths, strict=True)})
    assert [run.label for run in replay.runs] == ["variable/run", "constant/run"]


# ---------------------------------------------------------------------- Scenario.from_dict
BASE = scenarios.thesis(duration=0.05).to_dict()


def _deep(levels: int):
    value: object = 1.0
    for _ in range(levels):
        value = [value]
    return value


FROM_DICT = {
    "obstacles as a string": ({"obstacles": "abc"}, "scenario.obstacles must be a list of "
                                                    "tables of BoxObstacle fields, got 'abc'"),
    "simulation as a string": ({"simulation": "fast"}, "scenario.simulation must be a table of "
                                                       "SimulationParams fields, got 'fast'"),
    "sensors as a list": ({"sensors": [1]}, "scenario.sensors must be a table of SensorParams "
                                            "fields, got [1]"),
    "an obstacle as a number": ({"obstacles": [1]}, "scenario.obstacles[0] must be a table of "
                                                    "BoxObstacle fields, got 1"),
    "a list as a type tag": ({"controller": {**BASE["controller"], "type": ["absmc-pid"]}},
                             "scenario.controller: the type of a controller must be a name (one "
                             "of ['absmc-pid']), got ['absmc-pid']"),
    "a task as a string": ({"task": "ee-position"},
                           "scenario.task: a task must be given as a table with a 'type' (one "
                           "of ['ee-pose', 'ee-position', 'joints']), got 'ee-position'"),
    "a schedule as a string": ({"controller": {**BASE["controller"], "variable_c2": "yes"}},
                               "scenario.controller.variable_c2 must be a table of VariableC2 "
                               "fields or none, got 'yes'"),
    "an unknown simulation key": ({"simulation": {**BASE["simulation"], "speed": 2}},
                                  "scenario.simulation has no parameter(s) ['speed']; known: "
                                  "['control_dt', 'duration', 'integrator', 'max_joint_speed', "
                                  "'physics_dt', 'seed']"),
    "very deep nesting": ({"q0": _deep(10_000)}, "scenario.q0 nests lists and tables deeper "
                                                  "than 32 levels; give it as Scenario.to_dict() "
                                                  "writes it"),
    "a reference as a number": ({"reference": 3}, "scenario.reference: a trajectory must be "
                                                  "given as a table with a 'type' (one of "
                                                  "['blended', 'cosine']), got 3"),
}


@pytest.mark.parametrize("case", FROM_DICT)
def test_from_dict_refuses_wrong_types_in_one_line_naming_the_field(case):
    change, message = FROM_DICT[case]
    with pytest.raises(ParameterError) as caught:
        Scenario.from_dict({**BASE, **change})
    listed = re.search(r"one of (\[[^]]*\])", message)
    if listed:                       # the family's classes registered so far are listed: the
        head, tail = message.split(listed[1], 1)     # shipped ones, and any a test defined
        shown = re.search(r"one of (\[[^]]*\])", str(caught.value))
        assert shown, str(caught.value)
        assert set(ast.literal_eval(listed[1])) <= set(ast.literal_eval(shown[1]))
        assert str(caught.value) == head + shown[1] + tail
    else:
        assert str(caught.value) == message


@pytest.mark.parametrize("section", ["simulation", "sensors", "obstacles", "task", "robot"])
def test_from_dict_of_an_incomplete_scenario_names_the_missing_section(section):
    data = {k: v for k, v in BASE.items() if k != section}
    with pytest.raises(ParameterError) as caught:
        Scenario.from_dict(data)
    assert str(caught.value) == (f"scenario has no {section!r} section; give every field "
                                 "Scenario.to_dict() writes (only 'mujoco' may be left out)")


def test_from_dict_of_a_complete_scenario_rebuilds_it():
    assert Scenario.from_dict(BASE).to_dict() == BASE
    assert Scenario.from_dict({k: v for k, v in BASE.items() if k != "mujoco"}).to_dict() == BASE


def test_a_field_that_moved_into_a_section_is_named_where_it_is_now():
    """``duration`` is ``simulation.duration`` since the time stepping became a section."""
    data = {**BASE, "duration": 3.0}
    with pytest.raises(ParameterError, match=r"^scenario has no parameter\(s\) \['duration'\]; "
                                             r"it is scenario\.simulation\.duration now; known: "):
        Scenario.from_dict(data)


# ---------------------------------------------------------------------- metrics.json, figures
SAVED_METRICS = Path(__file__).parent / "data" / "metrics_thesis_contact_aware.json"
"""``metrics.json`` of ``run thesis --contact-aware --duration 1.5`` as the version before the
typed records wrote it."""


@pytest.fixture(scope="module")
def figures_data():
    """The figures of a short thesis run, as ``metrics.json`` writes them."""
    scenario = scenarios.thesis(duration=0.3)
    return metrics.summary(scenario.run(), params=scenario.controller).to_dict()


_HINTS = typing.get_type_hints(Figures)
_WRONG: list[object] = ["1", True, [True], [1.0, "x"], None]
"""Values of another kind than a figure declares: a string, a flag, a list holding a flag or a
string, and None (right only where the declaration allows None)."""


def _allowed(name: str, value: object) -> bool:
    """Whether the declared type of figure ``name`` takes ``value``."""
    hint = _HINTS[name]
    if value is None:
        return type(None) in typing.get_args(hint)
    return value is True and hint is bool


@settings(max_examples=60, derandomize=True, deadline=None)
@given(name=st.sampled_from(sorted(_HINTS)), value=st.sampled_from(_WRONG))
def test_a_figure_of_the_wrong_kind_is_one_line_naming_it(figures_data, name, value):
    """Each field's declared type refuses values of another kind, with its dotted path."""
    data = dict(figures_data)
    data[name] = value
    if _allowed(name, value):
        assert getattr(Figures.from_dict(data), name) is value
        return
    with pytest.raises(ParameterError) as caught:
        Figures.from_dict(data, "metrics.variable")
    message = str(caught.value)
    assert message.startswith(f"metrics.variable.{name}") and "\n" not in message


def test_a_missing_or_unknown_figure_is_refused_in_one_line(figures_data):
    data = dict(figures_data)
    with pytest.raises(ParameterError, match=r"^figures has no parameter\(s\) \['peak_forse'\]"):
        Figures.from_dict({**data, "peak_forse": [1.0]})
    missing = dict(data)
    del missing["torque_rms"]
    with pytest.raises(ParameterError, match=r"^figures has no torque_rms; give every field"):
        Figures.from_dict(missing)
    with pytest.raises(ParameterError, match=r"^figures.impacts.surface.faces must be a string"):
        Figures.from_dict({**data, "impacts": {"surface": {**data["impacts"]["surface"],
                                                           "faces": 3}}})
    with pytest.raises(ParameterError, match=r"^figures.peak_force\[1\] must be a finite number, "
                                             r"got inf$"):
        Figures.from_dict({**data, "peak_force": [1.0, float("inf"), 0.0]})


def test_a_tampered_metrics_file_is_one_line_naming_the_entry():
    saved = json.loads(SAVED_METRICS.read_text())
    with pytest.raises(ParameterError, match=r"^metrics has no entries \['extra'\]"):
        PairFigures.from_dict({**saved, "extra": 1})
    with pytest.raises(ParameterError, match=r"^metrics.impact_ratio_z must be a number or "
                                             r"none, got '0.5'"):
        PairFigures.from_dict({**saved, "impact_ratio_z": "0.5"})
    one_sided = {**saved, "constant": {k: v for k, v in saved["constant"].items()
                                       if k != "elbow_branch"}}
    with pytest.raises(ParameterError, match=r"^metrics.constant has no elbow_branch"):
        PairFigures.from_dict(one_sided)
    without = {k: v for k, v in saved.items() if k != "impact_ratio_z_literal"}
    with pytest.raises(ParameterError, match="literal_variable and impact_ratio_z_literal"):
        PairFigures.from_dict(without)
    with pytest.raises(ParameterError, match=r"^metrics.literal_variable.samples must be a "
                                             r"whole number"):
        PairFigures.from_dict({**saved, "literal_variable": {**saved["literal_variable"],
                                                             "samples": 1.5}})


@pytest.mark.parametrize("entry", ["variable", "constant", "impact_ratio_z", "diverged", "scenario",
                                   "literal_variable", "impact_ratio_z_literal"])
@pytest.mark.parametrize("value", ["1", True, [1.0]])
def test_each_entry_of_a_metrics_file_of_the_wrong_kind_is_one_line_naming_it(entry, value):
    saved = json.loads(SAVED_METRICS.read_text())
    with pytest.raises(ParameterError) as caught:
        PairFigures.from_dict({**saved, entry: value})
    message = str(caught.value)
    assert message.startswith(f"metrics.{entry} must be ") and "\n" not in message
