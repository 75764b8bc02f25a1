"""Scenario parameters by dotted name, e.g. ``obstacles[0].stiffness``, ``controller.leakage``.

A name is a path through :meth:`~hybrid_impedance.Scenario.to_dict`: field names separated by
dots, list entries as ``[i]`` (0-based), e.g. ``controller.variable_c2.eta[0]`` (η_x, 1/m²).
Setting parameters first checks each value's type against the field's annotation (a number for a
float, an integer for the seed, true/false for a flag, a list for a vector, ...), then rebuilds
the scenario with :meth:`~hybrid_impedance.Scenario.from_dict`, so every value is validated as if
the scenario had been written by hand. Errors are :class:`~hybrid_impedance.ParameterError`
naming the parameter.

Aliases
-------
``seed``
    ``simulation.seed``, the sensor-noise seed (int).
``duration``
    ``simulation.duration``, simulated time (s).
``variable_c2``
    true or false: ``true`` keeps the schedule of c_2 (3.77) of the scenario it modifies (the
    thesis's (3.96) on the thesis, η = (100, 100, 1) on ``wall``, the 6-D one on a pose task);
    ``false`` sets ``controller.variable_c2`` to ``None`` (constant c_2 = c̄_2). On a scenario
    whose controller has no schedule, ``true`` is refused: set ``controller.variable_c2``
    itself.
"""

from __future__ import annotations

import collections.abc
import dataclasses
import re
import types
import typing
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any, Literal, get_args, get_origin

import numpy as np

from ...model.errors import ParameterError
from ...model.serialization import field_hints, resolve_tagged, to_jsonable
from ..scenario import Scenario

__all__ = ["ALIASES", "Alias", "Resolved", "covers", "dataclass_at", "distinct", "get_parameter",
           "parse", "resolve", "set_parameters"]

_PART = re.compile(r"([A-Za-z_]\w*)((?:\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")
_KINDS = {bool: "true or false", int: "an integer", float: "a number", str: "a string",
          type(None): "none"}


def _value_as_given(value: Any, current: Any = None) -> Any:
    """An alias's value is the field's (the default of :class:`Alias`)."""
    return value


@dataclass(frozen=True)
class Alias:
    """A short parameter name standing for a scenario field.

    Parameters
    ----------
    target : dotted name of the field.
    to_field : (alias value, the field's value in the scenario being modified) → the field's
        new value (raises ParameterError on a bad value).
    from_field : field value → alias value.
    """

    target: str
    to_field: Callable[[Any, Any], Any] = _value_as_given
    from_field: Callable[[Any], Any] = _value_as_given

    @property
    def renames(self) -> bool:
        """Whether the alias is only another name of its field (its values are the field's)."""
        return self.to_field is _value_as_given and self.from_field is _value_as_given


def _own_schedule(on: Any, schedule: Any) -> Any:
    """``variable_c2``: the scenario's own schedule for true, None for false."""
    if not isinstance(on, (bool, np.bool_)):
        raise ParameterError(f"variable_c2 must be true or false, got {on!r}")
    if on and schedule is None:
        raise ParameterError("variable_c2 = true keeps the scenario's own schedule of c_2, and "
                             "its controller has none; set controller.variable_c2 = {selection "
                             "= [...], eta = [...]} instead")
    return schedule if on else None


ALIASES: dict[str, Alias] = {
    "seed": Alias("simulation.seed"),
    "duration": Alias("simulation.duration"),
    "variable_c2": Alias("controller.variable_c2", _own_schedule,
                         lambda schedule: schedule is not None),
}
"""Short names accepted wherever a dotted name is (see the module docstring)."""


def parse(name: str) -> tuple[str | int, ...]:
    """The path of a dotted name: field names (str) and list indices (int).

    Raises
    ------
    ParameterError
        If ``name`` is not of the form ``field[.field|[i]]...``.
    """
    tokens: list[str | int] = []
    for part in name.split("."):
        match = _PART.fullmatch(part)
        if match is None:
            raise ParameterError(f"{name!r} is not a parameter name: write fields separated by "
                                 "dots and list entries as [i], e.g. 'obstacles[0].stiffness'")
        tokens.append(match[1])
        tokens.extend(int(i) for i in _INDEX.findall(match[2]))
    return tuple(tokens)


def _render(tokens: tuple[str | int, ...]) -> str:
    return "".join(f"[{t}]" if isinstance(t, int) else f".{t}" for t in tokens).lstrip(".")


MAX_NAME = 200
"""The longest parameter name, characters (Optuna stores a parameter's name in 512)."""


@dataclass(frozen=True)
class Resolved:
    """A parameter name resolved to the one field it sets.

    Attributes
    ----------
    name : the canonical name: the dotted path written one way (``controller.c1[2]`` for
        ``controller.c1[02]`` or ``controller."c1"[2]``; ``simulation.duration`` for the alias
        ``duration``), or the alias itself where the alias converts its value
        (``variable_c2``, a flag standing for the schedule).
    field : the path of the scenario field it sets (field names and list indices).
    """

    name: str
    field: tuple[str | int, ...]

    @property
    def path(self) -> str:
        """The dotted path of :attr:`field`."""
        return _render(self.field)


def resolve(name: str) -> Resolved:
    """The canonical name and the field of the dotted name or alias ``name`` (double quotes
    around parts are dropped, list indices read as integers).

    Raises
    ------
    ParameterError
        If ``name`` is not a parameter name, or longer than :data:`MAX_NAME` characters.
    """
    if not isinstance(name, str):
        raise ParameterError(f"a parameter name must be a string, got {name!r}")
    if len(name) > MAX_NAME:
        raise ParameterError(f"parameter name {name[:40]!r}... has {len(name)} characters, more "
                             f"than the {MAX_NAME} a name may have")
    bare = name.replace('"', "")
    alias = ALIASES.get(bare)
    if alias is None:
        field = parse(bare)
        return Resolved(_render(field), field)
    field = parse(alias.target)
    return Resolved(_render(field) if alias.renames else bare, field)


def covers(outer: tuple[str | int, ...], inner: tuple[str | int, ...]) -> bool:
    """Whether setting the field ``outer`` sets the field ``inner`` (the same field, or one
    that holds it)."""
    return inner[:len(outer)] == outer


def distinct(names: Iterable[str], where: str) -> dict[str, Resolved]:
    """Each of ``names`` resolved, refusing two that set one field.

    Returns
    -------
    dict
        Each name as given → its :class:`Resolved`, in order.

    Raises
    ------
    ParameterError
        Naming both, when two names set the same field (``controller.c1[2]`` and
        ``controller.c1[02]``, ``duration`` and ``simulation.duration``).
    """
    out: dict[str, Resolved] = {}
    for name in names:
        try:
            this = resolve(name)
        except ParameterError as err:
            raise ParameterError(f"{where}: {err}") from None
        for other, seen in out.items():
            if seen.field == this.field:
                raise ParameterError(f"{where}: {other!r} and {name!r} are one field, "
                                     f"{this.path}; give it once")
        out[name] = this
    return out


def dataclass_at(hint: Any, node: Any) -> type | None:
    """The dataclass the annotation ``hint`` stands for at ``node`` (scenario data): a tagged
    family's member by the tag ``node`` gives, else ``hint`` itself or the first dataclass of
    its union; None if it names none."""
    cls = resolve_tagged(hint, node) if isinstance(node, dict) else None
    if cls is not None:
        return cls
    if dataclasses.is_dataclass(hint) and isinstance(hint, type):
        return hint
    return next((a for a in get_args(hint) if dataclasses.is_dataclass(a)
                 and isinstance(a, type)), None)


def _is_array(hint: Any) -> bool:
    """Whether ``hint`` is a NumPy array or a sequence of numbers (``Gain``'s vector forms)."""
    return hint is np.ndarray or get_origin(hint) in (np.ndarray, collections.abc.Sequence)


def _element(hint: Any, index: int) -> Any:
    """The annotation of entry ``index`` of a sequence annotated by ``hint``."""
    for option in (hint, *get_args(hint)):
        if get_origin(option) is tuple:
            args = get_args(option)
            if len(args) == 2 and args[1] is Ellipsis:
                return args[0]
            return args[index] if index < len(args) else Any
        if _is_array(option):
            return float | list
    return Any


def _conforms(hint: Any, value: Any) -> bool:
    """Whether ``value`` has the kind the annotation ``hint`` asks for (entries of sequences
    are left to the dataclass's own validation)."""
    origin = get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        return any(_conforms(arg, value) for arg in get_args(hint))
    if origin is Literal:
        return value in get_args(hint)
    if hint is type(None):
        return value is None
    if hint is bool:
        return isinstance(value, (bool, np.bool_))
    if hint is int:
        return isinstance(value, (int, np.integer)) and not isinstance(value, bool)
    if hint is float:
        return (isinstance(value, (int, float, np.integer, np.floating))
                and not isinstance(value, bool))
    if hint is str:
        return isinstance(value, str)
    if origin is tuple or _is_array(hint):
        return isinstance(value, (list, tuple, np.ndarray))
    if hint is list:
        return isinstance(value, (list, tuple, np.ndarray))
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return isinstance(value, (hint, Mapping))
    return True


def _describe(hint: Any) -> str:
    origin = get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(dict.fromkeys(_describe(arg) for arg in get_args(hint)))
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(hint))
    if origin is tuple or _is_array(hint) or hint is list:
        return "a list"
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return f"a table of {hint.__name__} fields"
    return _KINDS.get(hint, str(hint))


def _assign(node: Any, hint: Any, path: tuple[str | int, ...], depth: int, value: Any,
            name: str) -> Any:
    """Copy of ``node`` (to_dict data annotated by ``hint``) with ``path[depth:]`` set to
    ``value``."""
    if depth == len(path):
        if not _conforms(hint, value):
            raise ParameterError(f"parameter {name!r} must be {_describe(hint)}, got {value!r}")
        return _plain(value)
    token, here = path[depth], _render(path[:depth]) or "the scenario"
    if isinstance(token, str):
        cls = dataclass_at(hint, node)
        known = [] if cls is None else [f.name for f in dataclasses.fields(cls) if f.init]
        if token not in known:
            raise ParameterError(f"unknown parameter {name!r}: {here} has no field {token!r}"
                                 + (f"; its fields are {known}" if known else ""))
        if node is None:
            raise ParameterError(f"cannot set {name!r}: {here} is None in the base scenario; "
                                 f"set {here!r} as a whole")
        assert cls is not None
        out = dict(node)
        current = node[token] if token in node else _default(cls, token, name, here)
        out[token] = _assign(current, field_hints(cls)[token], path, depth + 1, value, name)
        return out
    if not isinstance(node, list) or token >= len(node):
        size = f"has {len(node)} entries" if isinstance(node, list) else "is not a list"
        raise ParameterError(f"unknown parameter {name!r}: {here} {size}")
    entries = list(node)
    entries[token] = _assign(node[token], _element(hint, token), path, depth + 1, value, name)
    return entries


def _default(cls: type, token: str, name: str, here: str) -> Any:
    """The data of field ``token``'s default in a table ``here`` that leaves it out (a table
    set as a whole before ``name``, e.g. ``controller = {type = ...}``)."""
    declared = next(f for f in dataclasses.fields(cls) if f.name == token)
    if declared.default is not dataclasses.MISSING:
        return to_jsonable(declared.default)
    if declared.default_factory is not dataclasses.MISSING:
        return to_jsonable(declared.default_factory())
    raise ParameterError(f"cannot set {name!r}: {here} gives no {token!r}, which has no default; "
                         f"give it in {here!r}")


def _plain(value: Any) -> Any:
    """``value`` as JSON-ready data (mappings, sequences, NumPy values and dataclasses)."""
    if isinstance(value, Mapping):
        return {key: _plain(v) for key, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return to_jsonable(value)


def _set(data: dict, name: str, value: Any) -> dict:
    resolved = resolve(name)
    alias = ALIASES.get(resolved.name)
    if alias is not None:
        value = alias.to_field(value, _current(data, resolved.field))
    return _assign(data, Scenario, resolved.field, 0, value, name)


def _current(data: Any, path: tuple[str | int, ...]) -> Any:
    """The value at ``path`` in scenario data, or None where the path does not exist."""
    for token in path:
        try:
            data = data[token]
        except (KeyError, IndexError, TypeError):
            return None
    return data


def set_parameters(base: Scenario, parameters: Mapping[str, Any]) -> Scenario:
    """``base`` with the named parameters set, validated.

    Parameters
    ----------
    base : the scenario to start from.
    parameters : dotted name or alias → value, applied in order.

    Raises
    ------
    ParameterError
        For an unknown name, two names of one field, a value of the wrong type, or a value the
        scenario refuses; the message names the parameter.
    """
    data = base.to_dict()
    for name, value in parameters.items():
        data = _set(data, name, value)
    distinct(parameters, "parameters")
    try:
        return Scenario.from_dict(data)
    except (ParameterError, TypeError, ValueError) as err:
        raise ParameterError(f"parameters {dict(parameters)} refused: {err}") from None


def get_parameter(data: dict, name: str) -> Any:
    """Value of parameter ``name`` (dotted name or alias) in scenario data ``data``
    (:meth:`~hybrid_impedance.Scenario.to_dict`); None below a field that is None."""
    resolved = resolve(name)
    alias = ALIASES.get(resolved.name)
    node: Any = data
    for token in resolved.field:
        node = None if node is None else node[token]
    return alias.from_field(node) if alias else node
