"""Frozen parameter dataclasses to and from JSON-ready dictionaries (no pickling), with type
tags for fields that hold one of several classes (any controller, any task).

A *family* is a base class declared with ``class ControllerParams(Tagged, family="controller")``;
each concrete class of it registers under a tag (``class ABSMCPIDParams(ControllerParams,
tag="absmc-pid")``, or ``module.QualName`` when none is given). :func:`to_jsonable` writes such
an object as ``{"type": tag, **fields}`` and :func:`from_dict` finds the class again by its tag,
so a class of a user's own round-trips as soon as the module defining it has been imported.
Nothing is ever imported by name from a file.

The family's base names the modules that define the package's own members (``shipped=``,
relative to the base's package): they are imported on the family's first look-up
(:func:`registered`, and reading a tagged table), so every shipped tag is known whenever one is
looked up, whatever was imported before, and importing the package stays light.

A family may also stand for a protocol (``stands_for=``): a dataclass field annotated with that
protocol (``Scenario.reference: Trajectory``) is then rebuilt from the family's tags.

This is also the one strict reader of every table the toolkit is given: :func:`from_dict` (a
dataclass), :func:`read_arguments` and :func:`strict_arguments` (a function's keyword
arguments, the catalogue's) read each value by its declared annotation (:func:`read_value`: no
coercion, numbers finite), within :func:`check_bounds` (:data:`MAX_DEPTH`, :data:`MAX_ITEMS`,
:data:`MAX_TEXT`, :data:`MAX_INT`), and every error is one line naming the field by its dotted
path from the root (``scenario.controller.variable_c2.eta``).
"""

from __future__ import annotations

import collections.abc
import dataclasses
import functools
import importlib
import inspect
import math
import re
import types
import typing
from collections.abc import Callable, Mapping
from typing import Any, ClassVar, Literal, get_args, get_origin, get_type_hints

import numpy as np

from .errors import ParameterError

__all__ = ["MAX_DEPTH", "MAX_INT", "MAX_ITEMS", "MAX_TEXT", "Tagged", "check_bounds",
           "checked_call", "describe", "field_hints", "from_dict", "from_tagged", "read_arguments",
           "read_value", "registered", "section_of", "strict_arguments", "to_jsonable"]

_REGISTRY: dict[str, dict[str, type]] = {}
_PROTOCOLS: dict[Any, str] = {}
"""Protocol → the family whose classes a field annotated with it holds."""
_SHIPPED: dict[str, tuple[str, tuple[str, ...]]] = {}
"""Family → (its base's package, the modules there that define the package's own members)."""
_LOADED: set[str] = set()
"""The families whose shipped modules are imported."""


class Tagged:
    """Base of the families of interchangeable parameter classes (see the module docstring)."""

    family: ClassVar[str]
    tag: ClassVar[str]

    def __init_subclass__(cls, *, family: str | None = None, tag: str | None = None,
                          abstract: bool = False, stands_for: Any = None,
                          shipped: tuple[str, ...] = (), **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if family is not None:
            cls.family = family
            _REGISTRY.setdefault(family, {})
            _SHIPPED[family] = (cls.__module__.rpartition(".")[0], shipped)
            if stands_for is not None:
                _PROTOCOLS[stands_for] = family
            return
        if abstract:                     # an intermediate base of a family, never built
            return
        tag = tag or f"{cls.__module__}.{cls.__qualname__}"
        known = _REGISTRY[cls.family]
        old = known.get(tag)
        if old is not None and (old.__module__, old.__qualname__) != (cls.__module__,
                                                                      cls.__qualname__):
            raise ParameterError(f"{cls.family} type {tag!r} is taken by "
                                 f"{old.__module__}.{old.__qualname__}; give "
                                 f"{cls.__qualname__} another tag=")
        known[tag] = cls                 # a redefinition (a re-run notebook cell) replaces
        cls.tag = tag


@functools.cache
def field_hints(cls: type) -> dict[str, Any]:
    """``typing.get_type_hints(cls)``, evaluated once per class (it dominates the cost of
    building a scenario from a table). Do not change the returned dict."""
    return get_type_hints(cls)


def _import_shipped(family: str) -> None:
    """Import the modules the base of ``family`` names ``shipped`` (at its first look-up; later
    none, and a thread looking up meanwhile waits for the import)."""
    if family in _LOADED or family not in _SHIPPED:    # done, or its base not imported yet
        return
    package, modules = _SHIPPED[family]
    for module in modules:
        importlib.import_module(f".{module}", package)
    _LOADED.add(family)


def registered(family: str) -> dict[str, type]:
    """Tag → class of every class of ``family`` defined so far (the package's own always,
    once the family's base is imported: ``registered(ControllerParams.family)``)."""
    _import_shipped(family)
    return dict(_REGISTRY.get(family, {}))


def to_jsonable(obj: Any) -> Any:
    """Nested dataclasses, tuples and arrays as dicts, lists and numbers; tagged classes with
    their ``"type"``."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        fields = {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                  if f.init}                     # init=False fields are derived state
        return {"type": obj.tag, **fields} if isinstance(obj, Tagged) else fields
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, (tuple, list)):
        return [to_jsonable(a) for a in obj]
    return obj


def _family_of(hint: Any) -> str | None:
    if isinstance(hint, type) and issubclass(hint, Tagged) and "family" in hint.__dict__:
        return hint.family
    try:
        return _PROTOCOLS.get(hint)
    except TypeError:                    # an unhashable annotation is no family
        return None


def resolve_tagged(hint: Any, value: Any) -> type | None:
    """The concrete class a tagged family annotation ``hint`` stands for in ``value`` (a dict
    with a ``"type"``), or None if ``hint`` is not a family.

    Raises
    ------
    ParameterError
        If the tag is missing or unknown.
    """
    family = _family_of(hint)
    if family is None:
        return None
    _import_shipped(family)
    if not isinstance(value, dict) or "type" not in value:
        raise ParameterError(f"a {family} must be given as a table with a 'type' (one of "
                             f"{sorted(_REGISTRY[family])}), got {value!r:.80}")
    if not isinstance(value["type"], str):
        raise ParameterError(f"the type of a {family} must be a name (one of "
                             f"{sorted(_REGISTRY[family])}), got {value['type']!r:.80}")
    cls = _REGISTRY[family].get(value["type"])
    if cls is None:
        raise ParameterError(
            f"unknown {family} type {value['type']!r}; known: {sorted(_REGISTRY[family])}. A "
            f"{family} of your own is known once the module that defines it is imported")
    return cls


def from_tagged(family: type, data: Any) -> Any:
    """The object of the tagged ``family`` (a family base class or the protocol it stands
    for) that ``data`` (:func:`to_jsonable` output with its ``"type"``) describes.

    Raises
    ------
    ParameterError
        If the tag is missing or unknown, or a field is wrong.
    """
    concrete = resolve_tagged(family, data)
    if concrete is None:
        raise ParameterError(f"{getattr(family, '__name__', family)} is not a tagged family")
    return from_dict(concrete, data)


MAX_DEPTH = 32
"""Deepest nesting of lists and tables :func:`from_dict` reads (a scenario needs about 6)."""

MAX_ITEMS = 10_000
"""Most entries of one list or table :func:`from_dict` reads (obstacles, q0, a gain)."""

MAX_TEXT = 4096
"""Longest string :func:`from_dict` reads, characters (a path is at most 4096 bytes)."""

MAX_INT = 2**63 - 1
"""Largest magnitude of an integer field (a seed): what a 64-bit integer holds."""


def _render(path: tuple[str | int, ...]) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path)


def check_bounds(data: Any, where: str) -> None:
    """Refuse ``data`` (JSON data) nested deeper than :data:`MAX_DEPTH`, with a list or table
    of more than :data:`MAX_ITEMS` entries, or a string (or key) longer than
    :data:`MAX_TEXT`, naming the first place by its dotted path; without recursing.

    Raises
    ------
    ParameterError
        In one line, naming the place and the limit.
    """
    stack: list[tuple[Any, tuple[str | int, ...]]] = [(data, ())]
    while stack:
        node, path = stack.pop()
        if isinstance(node, str):
            if len(node) > MAX_TEXT:
                raise ParameterError(f"{where}{_render(path)} is a string of {len(node)} "
                                     f"characters; at most {MAX_TEXT} are read")
            continue
        if not isinstance(node, (dict, list, tuple)):
            continue
        if len(path) >= MAX_DEPTH:
            raise ParameterError(f"{where}{_render(path[:1])} nests lists and tables deeper "
                                 f"than {MAX_DEPTH} levels; give it as Scenario.to_dict() "
                                 "writes it")
        if len(node) > MAX_ITEMS:
            raise ParameterError(f"{where}{_render(path)} has {len(node)} entries; at most "
                                 f"{MAX_ITEMS} are read")
        if isinstance(node, dict):
            for key, value in node.items():
                if not isinstance(key, str) or len(key) > MAX_TEXT:
                    raise ParameterError(f"{where}{_render(path)} has a key {key!r:.60} that "
                                         f"is not a name of at most {MAX_TEXT} characters")
                stack.append((value, (*path, key)))
        else:
            stack.extend((value, (*path, i)) for i, value in enumerate(node))


def _is_table(hint: Any) -> bool:
    return isinstance(hint, type) and dataclasses.is_dataclass(hint)


def _is_array(hint: Any) -> bool:
    """Whether ``hint`` is an array or a sequence of numbers (a gain's vector or matrix forms,
    whose entries the class validates)."""
    origin = get_origin(hint)
    return hint is np.ndarray or origin is np.ndarray or origin is collections.abc.Sequence


def _union(hint: Any) -> bool:
    return get_origin(hint) in (typing.Union, types.UnionType)


_NAMES = {bool: "true or false", int: "a whole number", float: "a number", str: "a string",
          type(None): "none"}


def describe(hint: Any) -> str:
    """What a value of the annotation ``hint`` is, in words ("a list of strings or a
    string")."""
    if get_origin(hint) is typing.Annotated:
        return describe(get_args(hint)[0])
    if _union(hint):
        return " or ".join(dict.fromkeys(describe(a) for a in get_args(hint)))
    if get_origin(hint) is Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(hint))
    if get_origin(hint) is tuple:
        args = get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return _list_of(describe(args[0]))
        return f"a list of {len(args)} entries"
    if _is_array(hint):
        return "a number or a list of numbers"
    family = _family_of(hint)
    if family is not None:
        return f"a {family} table with a 'type'"
    if _is_table(hint):
        return f"a table of {hint.__name__} fields"
    return _NAMES.get(hint, getattr(hint, "__name__", str(hint)))


def _list_of(entries: str) -> str:
    """"a list of strings" for the entries "a string", "a list of tables of X fields" for "a
    table of X fields"."""
    if entries.startswith("a table"):
        return "a list of tables" + entries[len("a table"):]
    if entries.startswith("a ") and " or " not in entries and " of " not in entries:
        return f"a list of {entries[2:]}s"
    return f"a list, each entry {entries}"


def _same_kind(hint: Any, value: Any) -> bool:
    """Whether ``value`` is of the kind (table, list, text, number, flag) ``hint`` asks for."""
    if isinstance(value, dict):
        return (_is_table(hint) or _family_of(hint) is not None or hint in (dict, Mapping)
                or get_origin(hint) in (dict, collections.abc.Mapping))
    if isinstance(value, (list, tuple, np.ndarray)):
        return get_origin(hint) is tuple or _is_array(hint)
    if isinstance(value, str):
        return hint is str or get_origin(hint) is Literal
    if isinstance(value, (bool, np.bool_)):
        return hint is bool
    return hint in (int, float)


def _wrong(hint: Any, value: Any, where: str) -> ParameterError:
    return ParameterError(f"{where} must be {describe(hint)}, got {value!r:.80}", field=where,
                          value=value)


Reader = Callable[[Any, str], Any]
"""A field's reader: (value, dotted path) → the value read (:func:`read_value`)."""


def read_value(hint: Any, value: Any, where: str) -> Any:
    """``value`` (JSON data) read strictly as the annotation ``hint`` of the field ``where``
    declares: tables as dataclasses or tagged families, lists as tuples of their entries'
    type, and no coercion (true is no number, "1" is no number, 1 is no flag, 2.5 is no
    integer, 5 is no string); numbers finite, integers within :data:`MAX_INT`. An annotation
    it does not know (an array, a type of a user's own) leaves the value to the class.

    Raises
    ------
    ParameterError
        In one line naming ``where`` and what it must be.
    """
    try:
        reader = _reader(hint)
    except TypeError:                    # an unhashable annotation: not cached
        reader = _make_reader(hint)
    return reader(value, where)


@functools.cache
def _reader(hint: Any) -> Reader:
    """The reader of annotation ``hint``, made once (the dispatch on the annotation costs more
    than the reading)."""
    return _make_reader(hint)


def _make_reader(hint: Any) -> Reader:
    if get_origin(hint) is typing.Annotated:
        return _make_reader(get_args(hint)[0])
    if hint is Any:
        return lambda value, where: value
    if _union(hint):
        return functools.partial(_read_union, hint)
    if _family_of(hint) is not None:
        return functools.partial(_read_tagged, hint)
    if _is_table(hint):
        return functools.partial(_read_table, hint)
    if get_origin(hint) is tuple:
        return functools.partial(_read_tuple, hint)
    if get_origin(hint) is Literal:
        return functools.partial(_read_choice, hint)
    kind = {bool: _read_flag, int: _read_int, float: _read_float, str: _read_text,
            type(None): _read_none}.get(hint)
    if kind is not None:
        return kind
    if _is_array(hint):
        return functools.partial(_read_array, hint)
    if hint in (dict, Mapping) or get_origin(hint) in (dict, collections.abc.Mapping):
        return _read_mapping
    return lambda value, where: value


def _read_mapping(value: Any, where: str) -> Any:
    """A table whose keys are free (its entries are read by whoever uses them)."""
    if not isinstance(value, Mapping):
        raise ParameterError(f"{where} must be a table, got {value!r:.80}", field=where,
                             value=value)
    return value


def _read_tagged(hint: Any, value: Any, where: str) -> Any:
    if isinstance(value, Tagged):
        if isinstance(hint, type) and not isinstance(value, hint):
            raise _wrong(hint, value, where)
        return value
    try:
        concrete = resolve_tagged(hint, value)
    except ParameterError as err:
        raise ParameterError(f"{where}: {err}") from None
    assert concrete is not None                   # _make_reader saw a family
    return _from_table(concrete, value, where, frozenset())


def _read_table(hint: type, value: Any, where: str) -> Any:
    if isinstance(value, hint):
        return value
    if not isinstance(value, dict):
        raise _wrong(hint, value, where)
    return _from_table(hint, value, where, frozenset())


def _read_union(hint: Any, value: Any, where: str) -> Any:
    options = get_args(hint)
    if value is None:
        if type(None) in options:
            return None
        raise _wrong(hint, value, where)
    matching = [a for a in options if a is not type(None) and _same_kind(a, value)]
    if not matching and any(isinstance(a, type) and isinstance(value, a)
                            and a not in (bool, int, float, str) for a in options):
        return value                       # an object of a listed class
    error: ParameterError | None = None
    for option in matching:
        try:
            return read_value(option, value, where)
        except ParameterError as err:
            error = err
    if error is not None and len(matching) == 1:
        raise error
    raise _wrong(hint, value, where)


def _read_none(value: Any, where: str) -> None:
    if value is not None:
        raise _wrong(type(None), value, where)


def _read_flag(value: Any, where: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise _wrong(bool, value, where)
    return bool(value)


def _read_int(value: Any, where: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise _wrong(int, value, where)
    if abs(int(value)) > MAX_INT:
        raise ParameterError(f"{where} must be a whole number of magnitude at most 2**63 - 1, "
                             f"got {value}", field=where, value=value)
    return int(value)


def _read_float(value: Any, where: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, (int, float, np.integer, np.floating)):
        raise _wrong(float, value, where)
    try:
        number = float(value)
    except OverflowError:                # an integer beyond the floats
        number = math.inf
    if not math.isfinite(number):
        raise ParameterError(f"{where} must be a finite number, got {value!r:.40}",
                             field=where, value=value)
    return number


def _read_text(value: Any, where: str) -> str:
    if not isinstance(value, str):
        raise _wrong(str, value, where)
    return value


def _read_choice(hint: Any, value: Any, where: str) -> Any:
    if not any(type(value) is type(a) and value == a for a in get_args(hint)):
        raise _wrong(hint, value, where)
    return value


def _read_array(hint: Any, value: Any, where: str) -> Any:
    """A list of numbers (or lists of them) for an array field; the class checks the
    numbers (:func:`~hybrid_impedance.model.validation.real_numbers`)."""
    if not isinstance(value, (list, tuple, np.ndarray)):
        raise _wrong(hint, value, where)
    return value


def _read_tuple(hint: Any, value: Any, where: str) -> tuple[Any, ...]:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        raise _wrong(hint, value, where)
    args = get_args(hint)
    if len(args) == 2 and args[1] is Ellipsis:
        entries = [args[0]] * len(value)
    elif len(args) != len(value):
        raise ParameterError(f"{where} must be a list of {len(args)} entries, got "
                             f"{len(value)}: {value!r:.80}", field=where, value=value)
    else:
        entries = list(args)
    return tuple(read_value(entry, v, f"{where}[{i}]")
                 for i, (entry, v) in enumerate(zip(entries, value, strict=True)))


def section_of(owner: Any, name: str) -> str | None:
    """``SECTION.name`` where ``name`` is not a field of the dataclass ``owner`` (a class, or
    an instance: then each section's own class, e.g. the controller's) but one of its fields is
    a dataclass that has it (``Scenario``'s ``duration`` is ``simulation.duration``), else
    None: where a field that moved into a section is now."""
    cls = owner if isinstance(owner, type) else type(owner)
    names, _ = _init_fields(cls)
    if name in names:
        return None
    for section, hint in field_hints(cls).items():
        kind: Any = hint if isinstance(owner, type) else type(getattr(owner, section, None))
        if section in names and _is_table(kind) and name in _init_fields(kind)[0]:
            return f"{section}.{name}"
    return None


def from_dict(cls: type, data: dict, where: str | None = None,
              required: frozenset[str] = frozenset()) -> Any:
    """Rebuild dataclass ``cls`` from :func:`to_jsonable` output, reading every field strictly
    by its declared type (:func:`read_value`) within the bounds of :func:`check_bounds`: the
    fields without a default, and the fields ``required``, must be given (the others take
    their defaults), and an unknown field is refused.

    Parameters
    ----------
    cls : the dataclass.
    data : its fields (JSON data).
    where : the field's name in the messages, the root of every dotted path (default the
        class's name).
    required : fields that must be in ``data``.

    Raises
    ------
    ParameterError
        In one line naming the field by its dotted path from ``where``.
    """
    where = where or cls.__name__
    check_bounds(data, where)
    return _from_table(cls, data, where, required)


def _from_table(cls: type, data: Any, where: str, required: frozenset[str]) -> Any:
    """:func:`from_dict` below its root (the bounds are checked once, there)."""
    if not isinstance(data, dict):
        raise ParameterError(f"{where} must be given as a table of its fields, "
                             f"got {data!r:.80}")
    data = dict(data)
    tag = data.pop("type", None)
    if isinstance(cls, type) and issubclass(cls, Tagged) and tag is not None and (
            not isinstance(tag, str) or tag != cls.tag):
        raise ParameterError(f"{where} has type {cls.tag!r}, not {tag!r:.80}")
    hints = field_hints(cls)
    names, needed = _init_fields(cls)
    unknown = sorted(k for k in data if k not in names)
    if unknown:
        moved = [f"{where}.{path}" for path in map(lambda k: section_of(cls, k), unknown) if path]
        raise ParameterError(f"{where} has no parameter(s) {unknown}; "
                             + (f"it is {', '.join(moved)} now; " if moved else "")
                             + f"known: {sorted(names)}")
    missing = sorted(required - set(data))
    if missing:
        optional = sorted(set(names) - required)
        raise ParameterError(f"{where} has no {', '.join(repr(m) for m in missing)} "
                             f"section; give every field {cls.__name__}.to_dict() writes"
                             + (f" (only {', '.join(map(repr, optional))} may be left out)"
                                if optional else ""))
    missing = [n for n in needed if n not in data]
    if missing:
        raise ParameterError(f"{where} has no {', '.join(missing)}; give every field without "
                             f"a default ({', '.join(needed)})")
    values = {k: read_value(hints[k], v, f"{where}.{k}") for k, v in data.items()}
    try:
        return cls(**values)
    except ParameterError as err:
        message, field = _located(where, str(err), names)
        value = data.get(field[len(where) + 1:], err.value)
        raise type(err)(message, field=field, value=value) from None
    except TypeError as err:
        raise ParameterError(f"{where}: {err}") from None


@functools.cache
def _init_fields(cls: type) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The init fields of dataclass ``cls`` and those of them without a default."""
    init = [f for f in dataclasses.fields(cls) if f.init]
    return (tuple(f.name for f in init),
            tuple(f.name for f in init if f.default is dataclasses.MISSING
                  and f.default_factory is dataclasses.MISSING))


def _located(where: str, message: str, names: tuple[str, ...]) -> tuple[str, str]:
    """A class's own error ``message`` under the dotted path ``where``, and the field it is
    about: ``where.c1 must be > 0`` and ``where.c1`` when it starts with a field's name, else
    ``where: message`` and ``where``."""
    head = re.match(r"[A-Za-z_]\w*", message)
    if head is not None and head[0] in names and message[head.end():head.end() + 1] in " [.":
        return f"{where}.{message}", f"{where}.{head[0]}"
    return f"{where}: {message}", where


def read_arguments(func: Callable[..., Any], arguments: Mapping[str, Any], where: str
                   ) -> dict[str, Any]:
    """The keyword ``arguments`` of ``func`` (a file's values for a catalogue scenario) read
    strictly by the annotations of its parameters (:func:`read_value`, within
    :func:`check_bounds`; a table becomes the dataclass its parameter declares).

    Raises
    ------
    ParameterError
        In one line naming ``where.NAME``: an argument ``func`` does not take, one it needs
        that is missing, or a value of the wrong type.
    """
    check_bounds(dict(arguments), where)
    hints, names, needed = _signature(func)
    unknown = sorted(set(arguments) - set(names))
    if unknown:
        raise ParameterError(f"{where} has no argument(s) {unknown}; known: {list(names)}",
                             field=f"{where}.{unknown[0]}", value=arguments[unknown[0]])
    missing = [n for n in needed if n not in arguments]
    if missing:
        raise ParameterError(f"{where} needs {', '.join(missing)}", field=f"{where}.{missing[0]}")
    return {k: read_value(hints.get(k, Any), v, f"{where}.{k}") for k, v in arguments.items()}


def checked_call(func: Callable[..., Any], arguments: Mapping[str, Any], where: str) -> Any:
    """``func(**arguments)`` with the arguments read by :func:`read_arguments`."""
    return func(**read_arguments(func, arguments, where))


F = typing.TypeVar("F", bound=Callable[..., Any])


def strict_arguments(func: F) -> F:
    """``func`` with every argument it is given read by its parameter's annotation
    (:func:`read_value`; errors name ``func().NAME``), for a function a user calls with plain
    values: ``thesis(contact_aware="false")`` is an error, not a truthy flag."""
    where = f"{func.__name__}()"

    @functools.wraps(func)
    def checked(*args: Any, **kwargs: Any) -> Any:
        bound = inspect.signature(func).bind(*args, **kwargs)
        hints = _signature(func)[0]
        for name, value in bound.arguments.items():
            bound.arguments[name] = read_value(hints.get(name, Any), value, f"{where}.{name}")
        return func(*bound.args, **bound.kwargs)

    return typing.cast(F, checked)


@functools.cache
def _signature(func: Callable[..., Any]) -> tuple[dict[str, Any], tuple[str, ...],
                                                  tuple[str, ...]]:
    """The annotations, keyword parameters and parameters without a default of ``func``."""
    parameters = [p for p in inspect.signature(func).parameters.values()
                  if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    return (get_type_hints(func), tuple(p.name for p in parameters),
            tuple(p.name for p in parameters if p.default is inspect.Parameter.empty))
