"""The slider of each explored parameter: its kind and range, from the field's declaration and
its current value.

A parameter is a dotted name of :mod:`~hybrid_impedance.experiments.sweep.parameters`
(``controller.c1[2]``, ``obstacles[0].stiffness``, ``variable_c2``). Its declaration is the
annotation of the field it sets (walked through the scenario's dataclasses by the same type
hints the sweep's checks use) and, on a controller's parameters, the field's declared
:class:`~hybrid_impedance.control.base.Check`:

===============================================  ===============================================
declaration (current value v)                    slider
===============================================  ===============================================
``bool`` (or the alias ``variable_c2``)          a checkbox
``Literal[...]``                                 a drop-down of its values
``int``                                          integers from 0 (or v / 2) to max(10, 2 v)
a gain > 0 (``Gain``, ``PositiveFloat``), or a   logarithmic, v / 10 to 10 v
number whose value is > 0
a gain ≥ 0 (``NonNegativeGain``), or a number    linear, 0 to 2 v (0 to 1 for v = 0)
whose value is 0
a negative number                                linear, 2 v to 0
===============================================  ===============================================

The selection Σ of the variable c_2 (``controller.variable_c2.selection[i]``), whose entries
:class:`~hybrid_impedance.control.impedance.VariableC2` accepts as 0 or 1 only, is a drop-down
of 0 and 1 (:data:`CHOICES`). A range given by the caller (``(low, high)``, or a list of
choices) replaces the derived one.
The slider only proposes values: each is set through
:func:`~hybrid_impedance.experiments.sweep.parameters.set_parameters`, so the scenario's own
validation decides (a selection Σ of 0.5 on a linear slider from 0 to 1 is refused there, in one
line).
"""

from __future__ import annotations

import math
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, get_args, get_origin

from ...control.base import ControllerParams
from ...control.impedance import VariableC2
from ...experiments.scenario import Scenario
from ...experiments.sweep.parameters import ALIASES, dataclass_at, get_parameter, resolve
from ...model.errors import ParameterError
from ...model.serialization import field_hints

__all__ = ["Declaration", "Range", "declaration", "derived_range", "range_of", "ranges"]

Kind = Literal["flag", "choice", "integer", "log", "linear"]

CHOICES: dict[tuple[type, str], tuple[float, ...]] = {(VariableC2, "selection"): (0.0, 1.0)}
"""Fields whose entries take a few values only, (class, field) → the values."""

MAX_CHOICES = 100
"""The most values a drop-down may offer."""


@dataclass(frozen=True)
class Declaration:
    """What the field a parameter sets is declared as.

    Attributes
    ----------
    hint : the field's annotation (of the entry, for ``c1[2]``), without ``Annotated`` extras.
    choices : the few values the field takes (:data:`CHOICES`), else empty.
    non_negative : the field is declared ≥ 0 (a ``NonNegativeGain``).
    """

    hint: Any
    choices: tuple[Any, ...] = ()
    non_negative: bool = False


@dataclass(frozen=True)
class Range:
    """A slider's kind and values.

    Attributes
    ----------
    kind : ``"flag"``, ``"choice"``, ``"integer"``, ``"log"`` or ``"linear"``.
    low, high : the bounds of a slider (unused for a flag or a choice).
    choices : the values of a drop-down.
    """

    kind: Kind
    low: float = 0.0
    high: float = 1.0
    choices: tuple[Any, ...] = ()

    def __post_init__(self) -> None:
        if self.kind in ("integer", "log", "linear"):
            if not (math.isfinite(self.low) and math.isfinite(self.high)
                    and self.low < self.high):
                raise ParameterError(f"a slider needs finite bounds low < high, got "
                                     f"[{self.low}, {self.high}]")
            if self.kind == "log" and self.low <= 0:
                raise ParameterError(f"a logarithmic slider needs low > 0, got {self.low}")

    def contains(self, value: Any) -> bool:
        """Whether the slider can show ``value``."""
        if self.kind == "flag":
            return isinstance(value, bool)
        if self.kind == "choice":
            return any(type(value) is type(c) and value == c for c in self.choices)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        if self.kind == "integer" and not isinstance(value, int):
            return False
        return self.low <= value <= self.high

    def describe(self) -> str:
        """The range in words, for an error."""
        if self.kind == "flag":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        return f"[{self.low:g}, {self.high:g}]" + (" (integers)" if self.kind == "integer"
                                                   else "")


def _entry_hint(hint: Any) -> Any:
    """The annotation of one entry of a sequence (a gain's entries are numbers)."""
    for option in (hint, *get_args(hint)):
        if get_origin(option) is tuple:
            return get_args(option)[0]
    return float


def declaration(scenario: Scenario, name: str) -> Declaration:
    """The declaration of the field the parameter ``name`` sets in ``scenario``.

    Raises
    ------
    ParameterError
        For a name that is not a parameter, or that names no field of ``scenario``.
    """
    resolved = resolve(name)
    alias = ALIASES.get(resolved.name)
    if alias is not None and not alias.renames:
        return Declaration(bool)
    node: Any = scenario.to_dict()
    hint: Any = Scenario
    owner: type | None = None
    leaf, here = "", "the scenario"
    for token in resolved.field:
        if isinstance(token, int):
            if not isinstance(node, list) or token >= len(node):
                size = f"{len(node)} entries" if isinstance(node, list) else "no entries"
                raise ParameterError(f"unknown parameter {name!r}: {here} has {size}, no "
                                     f"entry [{token}]")
            node, hint, here = node[token], _entry_hint(hint), f"{here}[{token}]"
            continue
        cls = dataclass_at(hint, node)
        if cls is None or not isinstance(node, dict) or token not in field_hints(cls):
            raise ParameterError(f"unknown parameter {name!r}: {here} has no field {token!r} "
                                 "(or is None in this scenario)")
        owner, leaf = cls, token
        here = token if here == "the scenario" else f"{here}.{token}"
        node, hint = node[token], field_hints(cls)[token]
    check = (owner.checks().get(leaf) if owner is not None
             and issubclass(owner, ControllerParams) else None)
    return Declaration(hint, CHOICES.get((owner, leaf), ()) if owner else (),
                       non_negative=check is not None and check.allow_zero)


def derived_range(declared: Declaration, value: Any) -> Range:
    """The slider of a field declared ``declared`` whose current value is ``value`` (rules in
    the module docstring).

    Raises
    ------
    ParameterError
        For a value no slider shows (a list, a text, None): name an entry (``c1[2]``) or a
        number inside it instead.
    """
    hint = declared.hint
    if isinstance(value, bool):
        return Range("flag")
    if declared.choices:
        return Range("choice", choices=declared.choices)
    options = get_args(hint) if get_origin(hint) in (typing.Union, types.UnionType) else (hint,)
    literal = next((o for o in options if get_origin(o) is Literal), None)
    if literal is not None:
        return Range("choice", choices=get_args(literal))
    if isinstance(value, int) and int in options:
        return Range("integer", max(0, value // 2), max(10, 2 * value))
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"a slider shows one number or a flag, and this parameter is "
                             f"{value!r}; name one entry of it (e.g. 'controller.c1[2]')")
    value = float(value)
    if value > 0 and not declared.non_negative:
        return Range("log", value / 10.0, value * 10.0)
    if value > 0:
        return Range("linear", 0.0, 2.0 * value)
    if value == 0:
        return Range("linear", 0.0, 1.0)
    return Range("linear", 2.0 * value, 0.0)


def _given_range(name: str, given: Any) -> Range:
    """The caller's range: ``(low, high)`` numbers, or a list of choices."""
    if isinstance(given, tuple) and len(given) == 2 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in given):
        low, high = float(given[0]), float(given[1])
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ParameterError(f"parameters[{name!r}] = {given!r}: give finite bounds "
                                 "(low, high) with low < high")
        return Range("log" if low > 0 and high / low >= 100 else "linear", low, high)
    if isinstance(given, list) and 0 < len(given) <= MAX_CHOICES:
        return Range("choice", choices=tuple(given))
    raise ParameterError(f"parameters[{name!r}] = {given!r}: give None (a range from the "
                         f"field's declaration), (low, high), or a list of at most "
                         f"{MAX_CHOICES} choices")


def range_of(scenario: Scenario, name: str, given: Any = None) -> tuple[Range, Any]:
    """The slider of parameter ``name`` on ``scenario`` and its current value: the caller's
    ``given`` range if any, else :func:`derived_range`.

    Raises
    ------
    ParameterError
        For an unknown parameter, a value no slider shows, a bad ``given``, or a current
        value outside the given range.
    """
    declared = declaration(scenario, name)
    value = get_parameter(scenario.to_dict(), name)
    found = derived_range(declared, value) if given is None else _given_range(name, given)
    if not found.contains(value):
        raise ParameterError(f"parameters[{name!r}]: the scenario's value {value!r} is outside "
                             f"the range {found.describe()}; give a range that holds it")
    return found, value


def ranges(scenario: Scenario, parameters: Sequence[str] | Mapping[str, Any]
           ) -> dict[str, tuple[Range, Any]]:
    """:func:`range_of` each parameter (a list of names, or name → range or None), by name."""
    if isinstance(parameters, str) or not isinstance(parameters, (Sequence, Mapping)):
        raise ParameterError(f"parameters must be a list of dotted names or a dict of name → "
                             f"range, got {parameters!r}")
    given = parameters if isinstance(parameters, Mapping) else dict.fromkeys(parameters)
    if not given:
        raise ParameterError("parameters is empty: name at least one, e.g. "
                             "['controller.c2_bar[2]']")
    return {name: range_of(scenario, name, spec) for name, spec in given.items()}
