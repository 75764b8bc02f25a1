"""The tuning file and the tuner's outputs, as a hostile user writes them: a parameter set in
two places, one field under two spellings, out-of-range values, names with control characters
or TeX, a robot model changed under a study, a plot that fails; and property tests generated
from the tuning file's own declared types."""

from __future__ import annotations

import dataclasses
import math
import sys
import typing
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

optuna = pytest.importorskip("optuna")

from hybrid_impedance import ParameterError  # noqa: E402
from hybrid_impedance.experiments import scenarios, tune  # noqa: E402
from hybrid_impedance.experiments.sweep import Sweep  # noqa: E402
from hybrid_impedance.experiments.sweep.parameters import resolve, set_parameters  # noqa: E402
from hybrid_impedance.experiments.tune import outputs  # noqa: E402
from hybrid_impedance.experiments.tune.objectives import Constraints, Objective  # noqa: E402
from hybrid_impedance.experiments.tune.scenario_file import toml_key, toml_value  # noqa: E402
from hybrid_impedance.experiments.tune.space import Parameter  # noqa: E402
from hybrid_impedance.experiments.tune.tuning_file import Robust  # noqa: E402
from hybrid_impedance.model.errors import TuningError  # noqa: E402
from hybrid_impedance.model.robot import bundled_urdf  # noqa: E402
from hybrid_impedance.present.cli import main  # noqa: E402

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

FAST = """\
name = "fast"
[base]
catalogue = "thesis"
duration = 0.05
[base.set]
"sensors.velocity_time_constant" = 0.002
[space]
"controller.c1[2]" = { low = 10.0, high = 40.0, log = true }
[robust]
seeds = [0]
payloads = [0.5]
[[objective]]
figure = "torque_rms"
reduce = "norm"
"""


@pytest.fixture
def fast(tmp_path: Path) -> Path:
    path = tmp_path / "fast.toml"
    path.write_text(FAST)
    return path


def _refused(path: Path, overrides: list[str], *words: str, space: str = "") -> str:
    """The one-line error of the file at ``path`` with ``space`` added to its [space] and the
    ``overrides``, holding each of ``words``: named by the file, or by the last override (the
    flag that made the file wrong, ``--set KEY=VALUE``)."""
    if space:
        path.write_text(path.read_text().replace("[space]\n", f"[space]\n{space}\n"))
    with pytest.raises(TuningError) as caught:
        tune.load_tuning_file(path, overrides)
    message = str(caught.value)
    where = f"--set {overrides[-1]}" if overrides else str(path)
    assert "\n" not in message and message.startswith(f"{where}: "), message
    for word in words:
        assert word in message, message
    return message


ONE_PLACE = {
    "the payload searched and run by [robust]": (
        ["space.payload_mass={low=0.5,high=2.2}"],
        ('robust.payloads and space.payload_mass both set payload_mass', "remove one")),
    "the seed searched and run by [robust]": (
        ["space.seed={low=0,high=5,integer=true}"],
        ('robust.seeds and space."simulation.seed" both set simulation.seed',)),
    "a catalogue seed and [robust]": (
        ["base.seed=3"], ("base.seed and robust.seeds both set simulation.seed",)),
    "a set payload and [robust]": (
        ['base.set.payload_mass=1.0'],
        ("base.set.payload_mass and robust.payloads both set payload_mass",)),
    "the whole simulation set and [robust]": (
        ['base.set.simulation={dt=0.001}'],
        ("base.duration and base.set.simulation both set simulation.duration",)),
    "a catalogue duration searched": (
        ["space.duration={low=0.05,high=0.1}"],
        ('base.duration and space."simulation.duration" both set simulation.duration',
         "a searched parameter's first value is the base's")),
    "a set value searched": (
        ['"sensors.velocity_time_constant" = { low = 0.001, high = 0.01 }'],
        ('base.set."sensors.velocity_time_constant" and space."sensors.velocity_time_constant"'
         ' both set sensors.velocity_time_constant',)),
    "two spellings searched": (
        ['"controller.c1[02]" = { low = 10.0, high = 40.0 }'],
        ("[space]: 'controller.c1[02]' and 'controller.c1[2]' are one field, "
         "controller.c1[2]; give it once",)),
    "a field and its entry searched": (
        ['"controller.c1" = { low = 10.0, high = 40.0 }'],
        ("[space]: 'controller.c1' holds 'controller.c1[2]'",)),
}


@pytest.mark.parametrize("change, words", ONE_PLACE.values(), ids=ONE_PLACE)
def test_a_parameter_is_set_in_one_place_only(fast, change, words):
    if change[0].startswith('"'):
        _refused(fast, [], *words, space=change[0])
    else:
        _refused(fast, change, *words)


def test_two_spellings_in_base_set_are_one_field(fast):
    fast.write_text(FAST.replace("duration = 0.05\n", "").replace(
        "[base.set]\n", '[base.set]\nduration = 0.05\n"simulation.duration" = 0.1\n'))
    _refused(fast, [], "[base.set]: 'duration' and 'simulation.duration' are one field, "
                       "simulation.duration; give it once")


def test_a_table_set_whole_may_have_its_fields_searched(tmp_path):
    cartesian = tune.load_tuning_file(
        Path(__file__).resolve().parents[1] / "studies" / "tune_wall_cartesian.toml")
    assert cartesian.space.names[0] == "controller.impedance.damping[0]"


def test_names_are_canonical_in_the_study_trials_csv_and_best_toml(fast, tmp_path):
    fast.write_text(FAST.replace('"controller.c1[2]"', '"controller.c1[02]"').replace(
        "duration = 0.05\n", "").replace("[base.set]\n", '[base.set]\nduration = 0.05\n'))
    file = tune.load_tuning_file(fast)
    assert file.space.names == ("controller.c1[2]",)
    assert list(file.base.settings) == ["simulation.duration", "sensors.velocity_time_constant"]
    assert main(["tune", str(fast), "--out", str(tmp_path / "out"), "--trials", "2",
                 "--workers", "1"]) == 0
    assert "controller.c1[2]" in pd.read_csv(tmp_path / "out" / "trials.csv").columns
    settings = tomllib.loads((tmp_path / "out" / "best.toml").read_text())["scenario"]["set"]
    assert list(settings) == ["simulation.duration", "sensors.velocity_time_constant",
                              "controller.c1[2]", "simulation.seed", "payload_mass"]


def test_a_sweep_with_two_spellings_of_one_field_is_refused():
    with pytest.raises(ParameterError, match=r"^sweep 's': 'duration' and "
                       r"'simulation\.duration' are one field, simulation\.duration; give it "
                       r"once$"):
        Sweep("s", grid={"duration": [0.1], "simulation.duration": [0.2]})
    with pytest.raises(ParameterError, match=r"one field, controller\.c1\[0\]"):
        set_parameters(scenarios.thesis(duration=0.05),
                            {"controller.c1[0]": 1.0, 'controller."c1"[00]': 2.0})


OUT_OF_RANGE = {
    "an infinite payload bound": (["robust.payloads={uniform=[0,inf],draws=3}"],
                                  "robust.payloads.uniform[1] = inf: must be a finite number "
                                  "in [0, 1000] kg"),
    "a billion draws": (["robust.payloads={uniform=[0,1],draws=1e9}"],
                        "robust.payloads.draws = 1000000000.0: must be an integer in [1, 1000]"),
    "a billion draws as an integer": (["robust.payloads={uniform=[0,1],draws=1000000000}"],
                                      "robust.payloads.draws = 1000000000: must be an integer "
                                      "in [1, 1000]"),
    "a negative draw seed": (["robust.payloads={uniform=[0,1],draws=2,seed=-1}"],
                             "robust.payloads.seed = -1: must be an integer in [0, 4294967295]"),
    "a NaN payload": (["robust.payloads=[0.5,nan]"],
                      "robust.payloads[1] = nan: must be a finite number in [0, 1000] kg"),
    "a flag as a seed": (["robust.seeds=[true]"],
                         "robust.seeds[0] = True: must be an integer in [0, 4294967295]"),
    "a product of a million runs": (
        ["robust.seeds=" + str(list(range(1000))), "robust.payloads=" + str([0.5] * 1000),
         'robust.combine="product"'],
        "make 1000000 runs a trial, more than 10000"),
    "a sampler seed beyond NumPy's": (["seed=4294967296"],
                                      "seed = 4294967296: must be an integer in [0, 4294967295]"),
    "too many trials": (["trials=100001"], "trials = 100001: must be an integer in [1, 100000]"),
    "an infinite bound": (['space."controller.c1[2]".high=inf'],
                          'space."controller.c1[2]".high = inf: must be a finite number in '
                          "[-1e+15, 1e+15]"),
    "float bounds of an integer": (['space.seed2={low=1.0,high=3.0,integer=true}'],
                                   "space.seed2.low = 1.0: must be an integer in "
                                   "[-1000000000000000, 1000000000000000]"),
    "a nested choice": (['space.x={choices=[[1],2]}'],
                        "space.x.choices[0] = [1]: a choice is a number, true/false or a text"),
    "a repeated choice": (['space.x={choices=["keep","keep"]}'],
                          "space.x.choices = ['keep', 'keep'] gives a choice twice"),
    "a control character in a choice": (['space.x={choices=["a\\u0007"]}'],
                                        "space.x.choices[0] = 'a\\x07' holds the control "
                                        "character '\\x07'"),
    "a control character in the name": (['name="a\\u007fb"'],
                                        "name = 'a\\x7fb' holds the control character '\\x7f'"),
    "a line break in the name": (['name="a\\nb"'], "name = 'a\\nb' holds the control"),
    "a name too long": (['name="' + "n" * 201 + '"'],
                        "name has 201 characters, more than 200"),
    "a parameter name too long": (['space.' + "p" * 201 + '={low=0,high=1}'],
                                  "characters, more than the 200 a name may have"),
}


@pytest.mark.parametrize("overrides, words", OUT_OF_RANGE.values(), ids=OUT_OF_RANGE)
def test_out_of_range_values_are_one_line_errors_naming_their_path(fast, overrides, words):
    _refused(fast, overrides, words)


def test_a_tex_name_is_drawn_literally_and_every_output_written(fast, tmp_path, capsys):
    assert main(["tune", str(fast), "--out", str(tmp_path / "out"), "--trials", "2",
                 "--workers", "1", "--set", r"name='$\foo$ 50% _x^2_'"]) == 0
    assert {p.name for p in (tmp_path / "out").iterdir()} >= {
        "best.toml", "pareto.png", "importance.png", "trials.csv"}
    assert r"'$\\foo$ 50% _x^2_'" in (tmp_path / "out" / "best.toml").read_text()


def test_a_failing_plot_is_reported_after_the_data_are_written(fast, tmp_path, capsys,
                                                               monkeypatch):
    def broken(*args):
        raise ValueError("no\nfont")
    monkeypatch.setattr(outputs, "_pareto_png", broken)
    assert main(["tune", str(fast), "--out", str(tmp_path / "out"), "--trials", "2",
                 "--workers", "1"]) == 1
    assert len(pd.read_csv(tmp_path / "out" / "trials.csv")) == 2
    tune.load_scenario_file(tmp_path / "out" / "best.toml")
    assert (tmp_path / "out" / "importance.png").is_file()
    assert not (tmp_path / "out" / "pareto.png").exists()
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"hybrid-impedance tune: error: {tmp_path / 'out' / 'pareto.png'} not written: "
        "ValueError: no font")


def test_trials_csv_is_written_after_every_finished_trial(fast, tmp_path):
    rows = []

    def progress(p):
        rows.append((p.done, len(pd.read_csv(tmp_path / "out" / "trials.csv").query(
            "state == 'complete'"))))
    tune.tune(tune.load_tuning_file(fast), tmp_path / "out", trials=3, workers=1,
              progress=progress)
    assert rows == [(1, 1), (2, 2), (3, 3)]


def test_a_changed_urdf_refuses_to_continue_the_study(fast, tmp_path, capsys):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(bundled_urdf("cool_arm_3dof").read_text())
    fast.write_text(FAST.replace('catalogue = "thesis"', f'catalogue = "wall"\nrobot = "{urdf}"'))
    command = ["tune", str(fast), "--out", str(tmp_path / "out"), "--workers", "1"]
    assert main([*command, "--trials", "1"]) == 0
    assert main([*command, "--trials", "1"]) == 0               # unchanged: continues
    text = urdf.read_text()
    mass = text.index('<mass value="') + len('<mass value="')
    urdf.write_text(text[:mass] + "9" + text[mass:])             # a heavier first link
    capsys.readouterr()
    assert main([*command, "--trials", "2"]) == 1
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"hybrid-impedance tune: error: the robot model of study 'fast' has changed since it "
        f"started ({urdf}: its URDF, inertias, joints or limits differ, or the study predates "
        "robot checks): its trials describe another arm; give another --out (or --storage, or "
        "name) to start a new study")
    assert len(optuna.load_study(study_name="fast", storage=f"sqlite:///{tmp_path}/out/tune.db")
               .trials) == 1


@pytest.mark.parametrize("text", ["a\x7fb", "tab\there", "é\u2028", 'q"uo\\te', "\x00\x1f"])
def test_any_text_is_written_as_toml_that_reads_back(text):
    assert tomllib.loads(f"{toml_key(text)} = {toml_value(text)}") == {text: text}


# ---- property tests, generated from the declared types of the tuning file's tables ----

HOSTILE = st.one_of(st.none(), st.booleans(), st.integers(-2**70, 2**70),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5),
                    st.lists(st.integers(-3, 3), max_size=3))


def _strategy(hint: typing.Any) -> st.SearchStrategy:
    """Values of the annotation ``hint``, valid or not: the type's own values (hypothesis's
    ``from_type``, numbers at their edges) mixed with hostile ones of other kinds."""
    origin = typing.get_origin(hint)
    if origin is tuple:
        return st.lists(st.one_of(_strategy(typing.get_args(hint)[0]), HOSTILE), max_size=4)
    if origin is typing.Literal:
        return st.one_of(st.sampled_from(typing.get_args(hint)), HOSTILE)
    if hint is float:
        return st.one_of(st.floats(-1e16, 1e16), st.sampled_from([0.0, 1e-300, 1000.0, 1e15]),
                         HOSTILE)
    if hint is int:
        return st.one_of(st.integers(-5, 2**33), HOSTILE)
    if hint is typing.Any:                     # a categorical choice: any TOML value
        return HOSTILE
    return st.one_of(st.from_type(hint), HOSTILE)


def _table(cls: type, skip: tuple[str, ...] = ()) -> st.SearchStrategy:
    """A TOML table of ``cls``'s declared fields (each optional), from their annotations."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: _strategy(hints[f.name]) for f in dataclasses.fields(cls)
              if f.name not in skip}
    return st.fixed_dictionaries({}, optional=fields)


def _toml(data: dict) -> str:
    """``data`` (tables of values) as a TOML document, or None where TOML cannot hold it."""
    lines = []
    for key, value in data.items():
        if isinstance(value, dict) and key != "space":
            lines.append(f"[{key}]")
            lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()
                      if v is not None]
    lines.append("[space]")
    lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in data["space"].items()]
    return "\n".join(lines) + '\n[[objective]]\nfigure = "torque_rms"\n'


PROPERTY = settings(max_examples=40, derandomize=True, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])
SPACE = {"controller.c1[2]": {"low": 10.0, "high": 40.0}}


def _load(tmp_path: Path, data: dict) -> tune.TuningFile | None:
    """The tuning file of ``data`` (base: the thesis), or None for a one-line TuningError
    naming the file (or data TOML cannot hold); any other exception fails the test."""
    path = tmp_path / "generated.toml"
    try:
        path.write_text(_toml({"base": {"catalogue": "thesis", "duration": 0.05}, **data}))
    except (TypeError, UnicodeEncodeError):
        return None                            # TOML cannot hold it (None in a list)
    try:
        return tune.load_tuning_file(path)
    except TuningError as err:
        assert "\n" not in str(err) and str(err).startswith(f"{path}: "), str(err)
        return None


@PROPERTY
@given(robust=_table(Robust))
def test_generated_robust_tables_load_within_bounds_or_fail_in_one_line(tmp_path, robust):
    file = _load(tmp_path, {"robust": {k: v for k, v in robust.items() if v is not None},
                            "space": SPACE})
    if file is None:
        return
    assert 1 <= len(file.robust.runs) <= 10_000
    for run in file.robust.runs:
        assert type(run.seed) is int and 0 <= run.seed < 2**32
        assert type(run.payload) is float and 0 <= run.payload <= 1000
    assert 0 < file.robust.quantile <= 1


@PROPERTY
@given(parameter=st.one_of(_table(Parameter, skip=("name",)), st.fixed_dictionaries(
           {"low": st.floats(0.1, 1.0), "high": st.floats(2.0, 3.0)},
           optional={"log": st.booleans()})),
       name=st.one_of(st.sampled_from(["controller.c1[2]", "controller.c1[02]",
                                       'controller."c1"[2]', "duration", "controller.c1"]),
                      st.text(max_size=8)))
def test_generated_space_entries_load_canonical_and_bounded_or_fail_in_one_line(
        tmp_path, parameter, name):
    parameter = {k: v for k, v in parameter.items() if v is not None}
    if not isinstance(parameter.get("choices", []), list):
        parameter["choices"] = [parameter["choices"]]
    file = _load(tmp_path, {"space": {name: parameter}})
    if file is None:
        return
    (searched,) = file.space.parameters
    assert searched.name == resolve(name).name            # canonical
    if searched.choices:
        assert all(type(c) in (bool, int, float, str) for c in searched.choices)
        assert len(set(map(repr, searched.choices))) == len(searched.choices)
    else:
        assert -1e15 <= searched.low < searched.high <= 1e15


@PROPERTY
@given(objective=_table(Objective), constraints=_table(Constraints))
def test_generated_objectives_and_constraints_load_or_fail_in_one_line(tmp_path, objective,
                                                                        constraints):
    objective = {"figure": "torque_rms", **{k: v for k, v in objective.items() if v is not None}}
    path = tmp_path / "generated.toml"
    try:
        text = _toml({"base": {"catalogue": "thesis", "duration": 0.05},
                      "constraints": {k: v for k, v in constraints.items() if v is not None},
                      "space": SPACE}).replace('figure = "torque_rms"\n', "".join(
                          f"{toml_key(k)} = {toml_value(v)}\n" for k, v in objective.items()))
        path.write_text(text)
    except (TypeError, UnicodeEncodeError):
        return
    try:
        file = tune.load_tuning_file(path)
    except TuningError as err:
        assert "\n" not in str(err) and str(err).startswith(f"{path}: "), str(err)
        return
    (loaded,) = file.objectives
    assert loaded.direction in ("minimize", "maximize") and len(loaded.figure) <= 200
    for bound in (file.constraints.theorem6_negative_time, file.constraints.contact_force):
        assert bound is None or (type(bound) in (int, float) and math.isfinite(bound)
                                 and bound >= 0)


@pytest.mark.parametrize("text, message", [
    ("[" * 3000, r"^--set trials: the value nests lists or tables too deeply for the TOML "
                 r"parser; give a value of a few levels$"),
    ("[0,x]", r"^--set robust\.seeds='\[0,x\]' is not a TOML value \(Invalid value\); write a "
              r"list as \[0, 1\], a table as \{ low = 1\.0 \} and a text as \"x\"$"),
    ('"unclosed', r"^--set base\.robot='\"unclosed' is not a TOML value "),
])
def test_a_set_value_that_opens_toml_and_is_none_is_one_line(text, message):
    """A deep list was a RecursionError traceback; ``[0,x]`` became the text "[0,x]", whose
    characters the seeds' check then listed."""
    key = ("trials" if text.startswith("[[") else "robust.seeds" if text.startswith("[")
           else "base.robot")
    with pytest.raises(TuningError, match=message):
        tune.load_tuning_file(Path(__file__).resolve().parents[1] / "studies" / "tune_wall.toml",
                              [f"{key}={text}"])


@pytest.mark.parametrize("url, words", [
    ("nope://x", "the tuner shares a storage safely on SQLite and PostgreSQL only, not nope; "
                 "give a sqlite:/// or postgresql+psycopg:// URL"),
    ("::", "Could not parse SQLAlchemy URL from given URL string"),
])
def test_a_refused_storage_url_leaves_no_output_folder(fast, tmp_path, capsys, url, words):
    """The URL is checked before --out is made (it left DIR/.lock, so the folder stayed)."""
    assert main(["tune", str(fast), "--out", str(tmp_path / "out"), "--workers", "1",
                 "--storage", url]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[-1].startswith(f"hybrid-impedance tune: error: --storage {url!r}: ")
    assert words in err[-1] and len(err) == 2         # the "tuning ..." line, then the error
    assert not (tmp_path / "out").exists()


def test_a_reduce_of_one_entry_of_a_figure_is_refused_not_ignored(fast):
    """reduce = "norm" with torque_rms[0] was silently ignored (the entry is one number)."""
    fast.write_text(FAST.replace('figure = "torque_rms"', 'figure = "torque_rms[0]"'))
    message = _refused(fast, [], "[[objective]] 'torque_rms[0]': reduce applies to a whole "
                       "vector figure, not to one of its entries; drop reduce, or the index "
                       "([0])")
    assert message == (f"{fast}: [[objective]] 'torque_rms[0]': reduce applies to a whole "
                       "vector figure, not to one of its entries; drop reduce, or the index "
                       "([0])")


def test_too_many_trials_on_the_command_line_name_the_flag(fast, tmp_path, capsys):
    """It said "trials = 100001", the file's key, though the file says none."""
    assert main(["tune", str(fast), "--out", str(tmp_path / "out"), "--workers", "1",
                 "--trials", "100001"]) == 1
    assert capsys.readouterr().err.splitlines()[-1] == (
        "hybrid-impedance tune: error: --trials 100001: must be an integer in [1, 100000]")
    assert not (tmp_path / "out").exists()


def test_a_set_flag_is_named_by_the_flag_and_its_robot_checked_before_the_banner(tmp_path,
                                                                                capsys):
    """``--set base.robott=ur3`` blamed the tuning file; ``--set base.robot=ur33`` printed the
    trial banner, then suggested arms the wall scenario refuses."""
    wall = Path(__file__).resolve().parents[1] / "studies" / "tune_wall.toml"
    with pytest.raises(TuningError, match=r"^--set base\.robott=ur3: \[base\] has no "
                                          r"argument\(s\) \['robott'\]; known: \['robot', "):
        tune.load_tuning_file(wall, ["base.robott=ur3"])
    assert main(["tune", str(wall), "--out", str(tmp_path / "out"),
                 "--set", "base.robot=ur33"]) == 1
    err = capsys.readouterr().err
    assert err == ("hybrid-impedance tune: error: base.robot ur33: no such URDF file, bundled "
                   "arm or fixed-base example-robot-data arm; did you mean ur3? "
                   "'hybrid-impedance robots' lists the arms the wall scenario fits\n")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("figure, words", [
    ("no_such_figure", "objective 'no_such_figure' is not a figure of metrics.summary for this "
                       "scenario; figures: duration, "),
    ("torque_rms[7]", "objective 'torque_rms[7]': torque_rms has no entry 7"),
])
def test_an_objective_the_scenario_has_no_figure_for_is_refused_before_any_trial(
        fast, tmp_path, figure, words):
    """It was found by the first trial, after the storage and the output folder were made."""
    fast.write_text(FAST.replace('figure = "torque_rms"\nreduce = "norm"', f'figure = "{figure}"'))
    assert f'figure = "{figure}"' in fast.read_text()
    with pytest.raises(TuningError) as caught:
        tune.tune(tune.load_tuning_file(fast), tmp_path / "out", workers=1)
    assert str(caught.value).startswith(words) and "\n" not in str(caught.value)
    assert not (tmp_path / "out").exists()
