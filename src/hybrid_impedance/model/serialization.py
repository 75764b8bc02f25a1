"""Frozen parameter dataclasses to and from JSON-ready dictionaries (no pickling), with type
tags for fields that hold one of several classes (any controller, any task).

A *family* is a base class declared with ``class ControllerParams(Tagged, family="controller")``;
each concrete class of it registers under a tag (``class ABSMCPIDParams(ControllerParams,
tag="absmc-pid")``, or ``module.QualName`` when none is given). :func:`to_jsonable` writes such
an object as ``{"type": tag, **fields}`` and :func:`from_dict` finds the class again by its tag,
so a class of a user's own round-trips as soon as the module defining it has been imported.
Nothing is ever imported by name from a file.

A family may also stand for a protocol (``stands_for=``): a dataclass field annotated with that
protocol (``Scenario.reference: Trajectory``) is then rebuilt from the family's tags.
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing
from typing import Any, ClassVar, get_args, get_origin, get_type_hints

import numpy as np

from .errors import ParameterError
from .lookup import before_lookup

__all__ = ["MAX_DEPTH", "Tagged", "field_hints", "to_jsonable", "from_dict", "from_tagged",
           "registered"]

_REGISTRY: dict[str, dict[str, type]] = {}
_PROTOCOLS: dict[Any, str] = {}
"""Protocol → the family whose classes a field annotated with it holds."""


class Tagged:
    """Base of the families of interchangeable parameter classes (see the module docstring)."""

    family: ClassVar[str]
    tag: ClassVar[str]

    def __init_subclass__(cls, *, family: str | None = None, tag: str | None = None,
                          abstract: bool = False, stands_for: Any = None,
                          **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if family is not None:
            cls.family = family
            _REGISTRY.setdefault(family, {})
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


def registered(family: str) -> dict[str, type]:
    """Tag → class of every class of ``family`` defined so far (the package's own always)."""
    before_lookup()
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
    before_lookup()
    family = _family_of(hint)
    if family is None:
        return None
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


def _depth_exceeds(data: Any, limit: int) -> bool:
    """Whether lists and tables in ``data`` nest deeper than ``limit`` (without recursing)."""
    stack = [(data, 1)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, (dict, list, tuple)):
            if depth > limit:
                return True
            stack.extend((v, depth + 1) for v in (node.values() if isinstance(node, dict)
                                                  else node))
    return False


def _is_table(hint: Any) -> bool:
    return isinstance(hint, type) and dataclasses.is_dataclass(hint)


def _build(hint: Any, value: Any, where: str) -> Any:
    """``value`` (JSON data) as the annotation ``hint`` of the field ``where`` asks for:
    tables for dataclasses and tagged families, lists for tuples; other values are left to the
    dataclass's own validation."""
    if value is None:
        return None
    try:
        concrete = resolve_tagged(hint, value)
    except ParameterError as err:
        raise ParameterError(f"{where}: {err}") from None
    if concrete is not None:
        return from_dict(concrete, value, where)
    origin = get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in get_args(hint) if a is not type(None)]
        tables = [a for a in options if _is_table(a) or _family_of(a)]
        if isinstance(value, dict) and tables:
            return _build(tables[0], value, where)
        if tables and len(tables) == len(options):         # e.g. VariableC2 | None
            raise ParameterError(f"{where} must be a table of {tables[0].__name__} fields or "
                                 f"none, got {value!r:.80}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ParameterError(f"{where} must be a list, got {value!r:.80}")
        args = get_args(hint)
        if args and (_is_table(args[0]) or _family_of(args[0])):
            return tuple(_build(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        return tuple(value)
    if _is_table(hint):
        if not isinstance(value, dict):
            raise ParameterError(f"{where} must be a table of {hint.__name__} fields, got "
                                 f"{value!r:.80}")
        return from_dict(hint, value, where)
    return value


def from_dict(cls: type, data: dict, where: str | None = None,
              required: frozenset[str] = frozenset()) -> Any:
    """Rebuild dataclass ``cls`` from :func:`to_jsonable` output, validating on the way: a
    field that holds a table or a list must be given one, and the fields ``required`` must
    be given (the others take their defaults).

    Parameters
    ----------
    cls : the dataclass.
    data : its fields (JSON data, nested no deeper than :data:`MAX_DEPTH`).
    where : the field's name in the messages (default the class's name).
    required : fields that must be in ``data``.
    """
    where = where or cls.__name__
    if not isinstance(data, dict):
        raise ParameterError(f"{where} must be given as a table of its fields, "
                             f"got {data!r:.80}")
    if _depth_exceeds(data, MAX_DEPTH):
        raise ParameterError(f"{where} nests lists and tables deeper than {MAX_DEPTH} levels; "
                             "give it as Scenario.to_dict() writes it")
    data = dict(data)
    tag = data.pop("type", None)
    if isinstance(cls, type) and issubclass(cls, Tagged) and tag is not None and (
            not isinstance(tag, str) or tag != cls.tag):
        raise ParameterError(f"{cls.__name__} has type {cls.tag!r}, not {tag!r:.80}")
    hints = field_hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(k for k in data if k not in names)
    if unknown:
        raise ParameterError(f"{where} has no parameter(s) {unknown}; "
                             f"known: {sorted(names)}")
    missing = sorted(required - set(data))
    if missing:
        optional = sorted(names - required)
        raise ParameterError(f"{where} has no {', '.join(repr(m) for m in missing)} "
                             f"section; give every field {cls.__name__}.to_dict() writes"
                             + (f" (only {', '.join(map(repr, optional))} may be left out)"
                                if optional else ""))
    try:
        return cls(**{k: _build(hints[k], v, f"{where}.{k}") for k, v in data.items()})
    except TypeError as err:
        raise ParameterError(f"{cls.__name__}: {err}") from None
