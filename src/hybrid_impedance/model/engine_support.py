"""Which engines run a parameter field, declared next to the field and checked on values.

The Python engine runs every scenario. Another engine (the compiled one) runs a field only
where the field's annotation says so::

    @dataclass(frozen=True)
    class ContactSelection:
        force_on: Annotated[float, COMPILED] = 1.0     # the compiled engine runs any value
        new_option: float = 0.0                        # it runs the default 0.0 only

and :func:`unsupported_value` checks a scenario against those declarations: a declared field
may hold any value (a nested parameter object is checked in turn, and must be of a class the
engine runs), an undeclared field must hold its default. So an option added to a class runs
everywhere while it is off, and a run that turns it on is refused by name on an engine that
does not have it, instead of running without it.
"""

from __future__ import annotations

import dataclasses
import functools
import reprlib
from collections.abc import Collection
from dataclasses import dataclass
from typing import Annotated, Any, get_args, get_origin, get_type_hints

import numpy as np

__all__ = ["COMPILED", "COMPILED_WHOLE", "Runs", "fields_run_by", "unsupported_value"]


@dataclass(frozen=True)
class Runs:
    """In a field's annotation: the engines besides Python that run the field's values.

    Parameters
    ----------
    engines : the engines' names.
    whole : the engine takes the value as it is (evaluated in Python before its loop, e.g. a
        reference trajectory it samples, or settings it ignores as the Python engine does):
        its nested objects are not checked.
    """

    engines: frozenset[str]
    whole: bool = False


COMPILED = Runs(frozenset({"compiled"}))
"""The compiled engine runs every value of this field (``Annotated[Gain, COMPILED]``)."""

COMPILED_WHOLE = Runs(frozenset({"compiled"}), whole=True)
"""The compiled engine runs every value of this field, taken as it is (see :class:`Runs`)."""


@functools.cache
def _declared(cls: type) -> dict[str, Runs]:
    """The field name → its :class:`Runs` declaration, of the fields of ``cls`` that have one
    (a class's annotations do not change, and resolving them took most of the 5.7 ms a
    scenario's check cost: once per run of a tuning study)."""
    hints = get_type_hints(cls, include_extras=True)
    out = {}
    for name, hint in hints.items():
        if get_origin(hint) is Annotated:
            runs = [a for a in get_args(hint)[1:] if isinstance(a, Runs)]
            if runs:
                out[name] = runs[0]
    return out


def fields_run_by(cls: type, engine: str) -> tuple[str, ...]:
    """The init fields of the dataclass ``cls`` that ``engine`` runs at any value (declared
    for it next to the field), in the order of the class's fields."""
    declared = _declared(cls)
    return tuple(f.name for f in dataclasses.fields(cls)
                 if f.init and f.name in declared and engine in declared[f.name].engines)


def _default(f: dataclasses.Field[Any]) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def _same(a: Any, b: Any) -> bool:
    """Whether two field values are equal (arrays entry by entry, objects field by field)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.shape(a) == np.shape(b) and np.array_equal(a, b))
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return type(a) is type(b) and all(
            _same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    return type(a) is type(b) and bool(a == b)


def _nested(value: Any) -> list[Any]:
    """The parameter objects a field's value holds: itself, or the items of a tuple."""
    items = value if isinstance(value, tuple) else (value,)
    return [v for v in items if dataclasses.is_dataclass(v) and not isinstance(v, type)]


def unsupported_value(value: Any, engine: str, classes: Collection[type],
                      path: str = "scenario", whole: Collection[str] = ()) -> str | None:
    """Why ``engine`` does not run the parameter object ``value``, in one line, or None.

    Parameters
    ----------
    value : a dataclass instance (the scenario, or a part of it).
    engine : the engine's name, as the :class:`Runs` declarations name it.
    classes : the classes the engine runs (exactly: a subclass may change what a method does).
    path : the dotted name of ``value`` in the messages.
    whole : the dotted names of fields the engine takes as they are, of any class (what it
        hands to Python: the compiled engine's law written in Python and its task).
    """
    if type(value) not in classes:
        family = getattr(type(value), "family", None)      # a tagged class: its peers
        peers = ([c for c in classes if family and getattr(c, "family", None) == family]
                 or [c for c in classes if isinstance(value, c)])    # else its parent
        kind = (f"of its kind it runs {', '.join(sorted(c.__name__ for c in peers))} only"
                if peers else "it runs no class of its kind")
        return (f"{path} is a {type(value).__name__}, which the {engine} engine does not run "
                f"({kind}); run it on Python")
    declared = _declared(type(value))  # type: ignore[arg-type]  # mypy: type[Any] hashes
    for f in dataclasses.fields(value):
        name = f"{path}.{f.name}"
        if not f.init or name in whole:
            continue
        item = getattr(value, f.name)
        runs = declared.get(f.name)
        if runs is None or engine not in runs.engines:
            default = _default(f)
            if default is dataclasses.MISSING or not _same(item, default):
                shown = "no default" if default is dataclasses.MISSING else f"{default!r}"
                return (f"{name} = {reprlib.repr(item)}: the {engine} engine runs this field at "
                        f"its default only ({shown}); run it on Python")
        elif not runs.whole:
            for nested in _nested(item):
                reason = unsupported_value(nested, engine, classes, name, whole)
                if reason is not None:
                    return reason
    return None
