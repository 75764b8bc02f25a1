"""Properties of every reader, generated from the readers' own declared types.

The strategies walk ``dataclasses.fields`` and ``typing.get_type_hints(include_extras=True)`` of
:class:`Scenario` and of every registered controller, task and trajectory class, and the
signatures of the catalogue functions: for each field (by its dotted path) they draw values of
the declared type and hostile values of another type (a string for a number, 1 for a flag,
2.5 for a whole number, NaN, inf, a string of 5000 characters, a list of 20 000 entries, an
unknown key, nesting 40 deep). Each value is fed to :meth:`Scenario.from_dict`, to a scenario
TOML file (written with ``toml_value``), to a catalogue's arguments and to the command line
in-process, and each outcome must be a scenario that holds the value as given, or ONE line of
:class:`ParameterError` that names the field; a value that is not of the declared type is
never accepted.
"""

from __future__ import annotations

import collections.abc
import copy
import dataclasses
import inspect
import math
import re
import types
import typing
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hybrid_impedance import ParameterError, Scenario
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.scenarios import thesis, wall
from hybrid_impedance.experiments.sweep import load_study
from hybrid_impedance.experiments.tune.scenario_file import (
    ScenarioSpec,
    load_scenario_file,
    toml_key,
    toml_value,
)
from hybrid_impedance.model.serialization import MAX_DEPTH, MAX_ITEMS, MAX_TEXT, registered
from hybrid_impedance.present.cli import _parser, main

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])

BASE = scenarios.thesis(duration=0.05, contact_aware=True).to_dict()
"""A valid scenario with every kind of section (the contact-aware options too)."""


# ---------------------------------------------------------------------- the declared types
def _strip(hint: Any) -> Any:
    return get_args(hint)[0] if get_origin(hint) is typing.Annotated else hint


def _is_union(hint: Any) -> bool:
    return get_origin(hint) in (typing.Union, types.UnionType)


def _is_array(hint: Any) -> bool:
    return hint is np.ndarray or get_origin(hint) in (np.ndarray, collections.abc.Sequence)


def _is_table(hint: Any) -> bool:
    return isinstance(hint, type) and dataclasses.is_dataclass(hint)


_FAMILIES = {}
for _family in ("controller", "task", "trajectory"):
    for _cls in registered(_family).values():
        _FAMILIES[_cls] = _family


def _family(hint: Any) -> str | None:
    """The tagged family a field annotated ``hint`` holds (a base class or a protocol)."""
    names = {"ControllerParams": "controller", "TaskSpec": "task", "Trajectory": "trajectory",
             "TrajectorySpec": "trajectory"}
    return names.get(getattr(hint, "__name__", ""))


def fields_of(cls: type) -> dict[str, Any]:
    """Init field → annotation (with its extras) of dataclass ``cls``."""
    hints = typing.get_type_hints(cls, include_extras=True)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.init}


def leaves(data: Any, cls: type, path: tuple = ()) -> list[tuple[tuple, Any]]:
    """(path, annotation) of every field of the scenario data ``data`` (of dataclass ``cls``),
    the fields of nested tables and of tables in lists included (their own entries too)."""
    found = []
    for name, hint in fields_of(cls).items():
        here = (*path, name)
        found.append((here, hint))
        value = data.get(name) if isinstance(data, dict) else None
        for option in (_strip(hint), *get_args(_strip(hint))):
            inner = _class_of(option, value)
            if inner is not None and isinstance(value, dict):
                found += leaves(value, inner, here)
            if get_origin(option) is tuple and isinstance(value, list):
                entry = get_args(option)[0]
                for i, item in enumerate(value):
                    inner = _class_of(entry, item)
                    if inner is not None and isinstance(item, dict):
                        found += leaves(item, inner, (*here, i))
    return found


def _class_of(hint: Any, value: Any) -> type | None:
    if _family(hint) is not None and isinstance(value, dict):
        return registered(_family(hint)).get(value.get("type"))
    return hint if _is_table(hint) else None


FIELDS = leaves(BASE, Scenario)
"""Every (dotted path, annotation) of the base scenario: about 70 fields."""


def dotted(path: tuple) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path).lstrip(".")


# ---------------------------------------------------------------------- valid values, by type
POSITIVE = st.floats(1e-3, 1e3)


def valid(hint: Any, depth: int = 0) -> st.SearchStrategy[Any]:
    """JSON data of the declared type ``hint`` (of any value the class may still refuse by
    its range: a gain's sign, a reference's space)."""
    hint = _strip(hint)
    if _is_union(hint):
        return st.one_of([valid(a, depth) for a in get_args(hint)])
    if hint is type(None):
        return st.none()
    if hint is bool:
        return st.booleans()
    if hint is int:
        return st.integers(0, 2**31)
    if hint is float:
        return POSITIVE
    if hint is str:
        return st.text("abcxyz_-+", min_size=1, max_size=8)
    if get_origin(hint) is Literal:
        return st.sampled_from(get_args(hint))
    if get_origin(hint) is tuple:
        args = get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return st.lists(valid(args[0], depth + 1), min_size=3, max_size=3)
        return st.tuples(*(valid(a, depth + 1) for a in args)).map(list)
    if _is_array(hint):
        return st.lists(POSITIVE, min_size=3, max_size=3)
    family = _family(hint)
    if family is not None:
        return st.sampled_from(sorted(registered(family))).flatmap(
            lambda tag: table(registered(family)[tag], depth + 1).map(
                lambda t, tag=tag: {"type": tag, **t}))
    if _is_table(hint):
        return table(hint, depth + 1)
    return st.nothing()


def table(cls: type, depth: int = 0) -> st.SearchStrategy[dict]:
    """A table of dataclass ``cls``: every field without a default, and some of the others."""
    required, optional = {}, {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        hint = fields_of(cls)[f.name]
        has_default = not (f.default is dataclasses.MISSING
                           and f.default_factory is dataclasses.MISSING)
        (optional if has_default else required)[f.name] = valid(hint, depth)
    if depth > 3:                               # a blended trajectory of blended ones
        optional = {}
    return st.fixed_dictionaries(required, optional=optional)


# ---------------------------------------------------------------------- hostile values
HOSTILE = [True, False, 1, 0, 2.5, -1.0, "1", "false", "true", None, math.nan, math.inf,
           -math.inf, [1.0], ["a"], [[1.0]], {"a": 1}, "x" * (MAX_TEXT + 1), 2**70, 10**400,
           [1.0] * (MAX_ITEMS + 1)]
"""Values a user or a file may give where a field asks for something else."""


def refused(hint: Any, value: Any) -> bool | None:
    """Whether ``value`` is not of the declared type ``hint`` whatever the class does (the
    specification the reader is held to; None where it depends on the class: a table for a
    table, a list for an array)."""
    hint = _strip(hint)
    if _is_union(hint):
        outcomes = [refused(a, value) for a in get_args(hint)]
        return False if False in outcomes else None if None in outcomes else True
    if hint is type(None):
        return value is not None
    if isinstance(value, list) and len(value) > MAX_ITEMS:
        return True
    if isinstance(value, str) and len(value) > MAX_TEXT:
        return True
    if hint is bool:
        return not isinstance(value, bool)
    if hint is int:
        return isinstance(value, bool) or not isinstance(value, int) or abs(value) >= 2**63
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return True
        return not (abs(value) < 1e308 and math.isfinite(value))
    if hint is str:
        return not isinstance(value, str)
    if get_origin(hint) is Literal:
        return not any(type(value) is type(a) and value == a for a in get_args(hint))
    if get_origin(hint) is tuple:
        if not isinstance(value, list):
            return True
        args = get_args(hint)
        entries = [args[0]] * len(value) if args[-1] is Ellipsis else list(args)
        if len(entries) != len(value):
            return True
        outcomes = [refused(a, v) for a, v in zip(entries, value, strict=True)]
        return True if True in outcomes else None if None in outcomes else False
    if _is_array(hint):
        return None if isinstance(value, list) else True
    if _family(hint) is not None or _is_table(hint):
        return None if isinstance(value, dict) else True
    return None


def _set(data: dict, path: tuple, value: Any) -> dict:
    data = copy.deepcopy(data)
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


def _get(data: Any, path: tuple) -> Any:
    for key in path:
        data = data[key]
    return data


def _one_line(err: Exception) -> str:
    message = str(err)
    assert message and "\n" not in message, message
    return message


def _same(given: Any, kept: Any) -> bool:
    """Whether ``kept`` (as to_dict wrote it back) is the value ``given``, as data: a flag
    stays a flag, a number the same number (a whole number may come back as its float, a
    scalar as one entry per coordinate where the class broadcasts it, a cosine's phase, and a
    diagonal as its matrix, M̂_T)."""
    if isinstance(kept, list) and not isinstance(given, list):
        return len(kept) > 0 and all(_same(given, k) for k in kept)
    if (isinstance(given, list) and given and not isinstance(given[0], list)
            and isinstance(kept, list) and kept and isinstance(kept[0], list)):
        return _same(np.diag(given).tolist(), kept)
    if isinstance(given, dict):
        return isinstance(kept, dict) and all(_same(v, kept.get(k)) for k, v in given.items())
    if isinstance(given, list):
        return isinstance(kept, list) and len(given) == len(kept) and all(
            _same(a, b) for a, b in zip(given, kept, strict=True))
    if isinstance(given, bool) or isinstance(kept, bool):
        return given is kept
    return bool(given == kept)


# ---------------------------------------------------------------------- Scenario.from_dict
@SETTINGS
@given(st.data())
def test_from_dict_holds_a_value_of_the_declared_type_or_refuses_it_in_one_line(data):
    path, hint = data.draw(st.sampled_from(FIELDS), label="field")
    value = data.draw(valid(hint), label="value")
    try:
        scenario = Scenario.from_dict(_set(BASE, path, value))
    except ParameterError as err:                # a range the class refuses (a sign, ...)
        _one_line(err)
        return
    kept = _get(scenario.to_dict(), path)
    assert _same(value, kept) or isinstance(value, dict), (dotted(path), value, kept)


@SETTINGS
@given(st.data())
def test_from_dict_refuses_every_value_of_another_type_naming_its_field(data):
    path, hint = data.draw(st.sampled_from(FIELDS), label="field")
    value = data.draw(st.sampled_from(HOSTILE), label="value")
    verdict = refused(hint, value)
    try:
        Scenario.from_dict(_set(BASE, path, value))
    except ParameterError as err:
        message = _one_line(err)
        assert message.startswith(f"scenario.{dotted(path)}") or verdict is not True, message
        return
    assert verdict is not True, (dotted(path), value)


@settings(SETTINGS, max_examples=60)
@given(family=st.sampled_from(["controller", "task", "reference"]), data=st.data())
def test_every_registered_class_drawn_from_its_fields_is_read_or_refused_in_one_line(family,
                                                                                      data):
    hint = fields_of(Scenario)[family]
    drawn = data.draw(valid(hint), label=family)
    try:
        scenario = Scenario.from_dict({**BASE, family: drawn})
    except ParameterError as err:
        message = _one_line(err)
        assert message.startswith("scenario"), message
        return
    assert getattr(scenario, family).tag == drawn["type"]
    assert Scenario.from_dict(scenario.to_dict()).to_dict() == scenario.to_dict()


@pytest.mark.parametrize("change, message", [
    ({"name": "x" * (MAX_TEXT + 1)}, f"scenario.name is a string of {MAX_TEXT + 1} characters; "
                                     f"at most {MAX_TEXT} are read"),
    ({"obstacles": [{}] * (MAX_ITEMS + 1)}, f"scenario.obstacles has {MAX_ITEMS + 1} entries; at "
                                            f"most {MAX_ITEMS} are read"),
    ({"q0": [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[0.0]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]},
     f"scenario.q0 nests lists and tables deeper than {MAX_DEPTH} levels; give it as "
     "Scenario.to_dict() writes it"),
    ({"simulation": {**BASE["simulation"], "colour": 1}},
     "scenario.simulation has no parameter(s) ['colour']; known: ['control_dt', 'duration', "
     "'integrator', 'max_joint_speed', 'physics_dt', 'seed']"),
    ({"locked_joints": 5}, "scenario.locked_joints must be a list of strings or a string, got 5"),
    ({"reference": {**BASE["reference"], "offset": [0.1, 0.2]}},
     "scenario.reference.amplitude has 3 entries but offset has 2; give 2 entries (one per "
     "coordinate) or one for all"),
    ({"reference": {**BASE["reference"], "phase": [0.0, 1.0]}},
     "scenario.reference.phase has 2 entries but offset has 3; give 3 entries (one per coordinate) "
     "or one for all"),
])
def test_the_bounds_and_the_shape_are_one_line_naming_the_field(change, message):
    with pytest.raises(ParameterError) as caught:
        Scenario.from_dict({**BASE, **change})
    assert str(caught.value) == message


# ---------------------------------------------------------------------- the catalogue's arguments
def _signature(func: Any) -> dict[str, Any]:
    hints = typing.get_type_hints(func)
    return {name: hints[name] for name in inspect.signature(func).parameters}


CATALOGUE = [(name, func, argument, hint) for name, func in (("thesis", thesis), ("wall", wall))
             for argument, hint in _signature(func).items()]


@SETTINGS
@given(st.data())
def test_a_catalogue_argument_of_another_type_is_refused_naming_it(data):
    name, func, argument, hint = data.draw(st.sampled_from(CATALOGUE), label="argument")
    value = data.draw(st.sampled_from([v for v in HOSTILE if v is not None]), label="value")
    verdict = refused(hint, value)
    try:
        ScenarioSpec.from_table({"catalogue": name, argument: value}, "[scenario]")
    except ParameterError as err:
        message = _one_line(err)
        assert message.startswith(f"[scenario].{argument}") or verdict is not True, message
        return
    assert verdict is not True, (argument, value)


@settings(SETTINGS, max_examples=60)
@given(reader=st.sampled_from(["scenario file", "study file"]), data=st.data())
def test_a_catalogue_argument_of_another_type_in_a_toml_file_is_refused_naming_it(
        tmp_path, reader, data):
    name, func, argument, hint = data.draw(st.sampled_from(
        [c for c in CATALOGUE if c[0] == "thesis"]), label="argument")
    value = data.draw(st.sampled_from([v for v in HOSTILE if v is not None
                                       and refused(hint, v) is True]), label="value")
    path = tmp_path / "file.toml"
    table = "scenario" if reader == "scenario file" else "base"
    key = "catalogue" if reader == "scenario file" else "scenario"
    path.write_text(f'[{table}]\n{key} = "{name}"\n{argument} = {toml_value(value)}\n'
                    + ("" if reader == "scenario file" else
                       '[[sweep]]\nname = "a"\n[sweep.grid]\nseed = [0]\n'))
    with pytest.raises(ParameterError) as caught:
        load_scenario_file(path) if reader == "scenario file" else load_study(path)
    message = _one_line(caught.value)
    assert f"[{table}].{argument}" in message, message


@pytest.mark.parametrize("argument, value, message", [
    ("contact_aware", "false", "[scenario].contact_aware must be true or false, got 'false'"),
    ("blend", "x", "[scenario].blend must be a number, got 'x'"),
    ("seed", 2.5, "[scenario].seed must be a whole number, got 2.5"),
    ("duration", True, "[scenario].duration must be a number, got True"),
    ("impedance", {"inertia": 1.0}, "[scenario].impedance has no damping, stiffness; give "
                                    "every field without a default (inertia, damping, "
                                    "stiffness)"),
    ("locked_joints", 5, "[scenario].locked_joints must be a list of strings or a string, got "
                         "5"),
    ("speed", 1.0, "[scenario] has no argument(s) ['speed']; known: ['robot', 'ee_frame', "
                   "'locked_joints', 'variable_c2', 'impedance', 'payload', 'radius', "
                   "'duration', 'seed', 'pose', 'contact_aware']"),
])
def test_the_issues_catalogue_arguments_are_one_line_naming_them(argument, value, message):
    catalogue = "thesis" if argument in ("blend",) else "wall"
    with pytest.raises(ParameterError) as caught:
        ScenarioSpec.from_table({"catalogue": catalogue, argument: value}, "[scenario]")
    assert str(caught.value) == message


# ---------------------------------------------------------------------- scenario files, CLI
SETTABLE = [(path, hint) for path, hint in FIELDS
            if path[0] not in ("controller", "task", "reference", "mujoco")
            or len(path) == 2 and path[0] == "controller"
            and isinstance(BASE["controller"].get(path[1]), (int, float, bool, list))]
"""Fields a scenario file sets by dotted name on the thesis (``[scenario.set]``)."""


def _writable(value: Any) -> bool:
    """Whether TOML can say ``value`` (it has no none, at any depth)."""
    if isinstance(value, dict):
        return all(_writable(v) for v in value.values())
    if isinstance(value, list):
        return all(_writable(v) for v in value)
    return value is not None


def _file(tmp_path: Path, settings_: dict[str, Any]) -> Path:
    lines = ["[scenario]", 'catalogue = "thesis"', "duration = 0.05", "", "[scenario.set]"]
    lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in settings_.items()]
    path = tmp_path / "scenario.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


@SETTINGS
@given(data=st.data())
def test_a_scenario_file_holds_a_value_of_the_declared_type_or_refuses_it(tmp_path, data):
    path, hint = data.draw(st.sampled_from(SETTABLE), label="field")
    hostile = data.draw(st.booleans(), label="hostile")
    value = data.draw(st.sampled_from([v for v in HOSTILE if v is not None]) if hostile
                      else valid(hint).filter(_writable), label="value")
    name = dotted(path)
    file = _file(tmp_path, {name: value})
    verdict = refused(hint, value) if hostile else False
    try:
        _, scenario = load_scenario_file(file)
    except ParameterError as err:
        message = _one_line(err)
        assert message.startswith(str(file)), message
        assert name in message or verdict is not True, message
        return
    assert verdict is not True, (name, value)
    assert hostile or _same(value, _get(scenario.to_dict(), path)), (name, value)


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_the_command_line_refuses_a_file_value_of_another_type_in_one_line(tmp_path, capsys,
                                                                             data):
    path, hint = data.draw(st.sampled_from(SETTABLE), label="field")
    value = data.draw(st.sampled_from([v for v in HOSTILE if v is not None
                                       and refused(hint, v) is True]), label="value")
    file = _file(tmp_path, {dotted(path): value})
    out = tmp_path / "out"
    assert main(["run", str(file), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"hybrid-impedance run: error: {file}") and err.count("\n") == 1, err
    assert not out.exists()


PARSER = _parser()


FLAGS = {"--duration": (["run", "thesis"], float), "--seed": (["run", "thesis"], int),
         "--blend": (["run", "thesis"], float), "--fps": (["replay", "r.npz"], float),
         "--workers": (["sweep", "s.toml", "--out", "o"], int),
         "--max-points": (["sweep", "s.toml", "--out", "o"], int)}
"""Flags whose values are numbers: the command before them and the number's type."""


@settings(max_examples=300, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(flag=st.sampled_from(sorted(FLAGS)),
       text=st.one_of(st.text(max_size=12), st.from_regex(r"[+-]?[0-9]{1,4}(\.[0-9]*)?",
                                                          fullmatch=True)))
def test_a_flag_value_is_read_exactly_or_refused_in_one_line(flag, text, capsys):
    command, kind = FLAGS[flag]
    try:
        args = PARSER.parse_args([*command, flag, text])
    except SystemExit as done:
        err = capsys.readouterr().err
        assert done.code == 1 and err.count("\n") == 1 and f"argument {flag}" in err, err
        return
    value = getattr(args, flag[2:].replace("-", "_"))
    grammar = (r"[+-]?[0-9]+" if kind is int
               else r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")
    assert re.fullmatch(grammar, text) and value == kind(text), (flag, text, value)
