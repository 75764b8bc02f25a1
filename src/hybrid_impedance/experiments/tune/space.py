"""The search space: scenario parameters by dotted name, each with bounds and a scale.

In a tuning file::

    [space]
    "controller.c1[2]" = { low = 5.0, high = 80.0, log = true }    # 1/s, log scale
    "controller.approach.contact_speed" = { low = 0.01, high = 0.2 } # m/s, linear
    "controller.contact_selection.dwell" = { low = 0.05, high = 0.5 }
    "controller.integral.at_touch" = { choices = ["keep", "reset"] }
    "some.count" = { low = 1, high = 5, integer = true }

Names are those of :mod:`hybrid_impedance.experiments.sweep.parameters` (fields separated by
dots, list entries as ``[i]``). Each trial draws one value per parameter (Optuna's
``suggest_float``, ``suggest_int`` or ``suggest_categorical``) and sets it in the base scenario.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...model.errors import ParameterError, TuningError
from ..sweep.parameters import covers, distinct
from .checks import LIMIT, MAX_TEXT, dotted, integer, number, text

__all__ = ["MAX_CHOICES", "Parameter", "SearchSpace"]

MAX_CHOICES = 1000
"""The most choices a categorical parameter may have."""


def _check_choices(where: str, choices: tuple[Any, ...]) -> None:
    """Choices are numbers, flags or printable texts (what Optuna stores and TOML writes back),
    at most :data:`MAX_CHOICES`, each once.

    Raises
    ------
    TuningError
        Naming the entry by its path (``space."x".choices[2]``).
    """
    if len(choices) > MAX_CHOICES:
        raise TuningError(f"{where} has {len(choices)} entries, more than {MAX_CHOICES}")
    for i, choice in enumerate(choices):
        if isinstance(choice, str):
            text(f"{where}[{i}]", choice)
        elif isinstance(choice, bool):
            continue
        elif isinstance(choice, (int, float)):
            number(f"{where}[{i}]", choice, -LIMIT, LIMIT)
        else:
            raise TuningError(f"{where}[{i}] = {choice!r}: a choice is a number, true/false or "
                              f"a text of at most {MAX_TEXT} characters")
    keys = [(type(c), c) for c in choices]
    if len(set(keys)) != len(keys):
        raise TuningError(f"{where} = {list(choices)} gives a choice twice")


@dataclass(frozen=True)
class Parameter:
    """One searched parameter.

    Parameters
    ----------
    name : dotted name in the scenario.
    low, high : bounds (inclusive), in the parameter's unit; unused for ``choices``.
    log : sample on a log scale (needs 0 < low).
    integer : an integer parameter.
    choices : the values of a categorical parameter (then no bounds).
    """

    name: str
    low: float = math.nan
    high: float = math.nan
    log: bool = False
    integer: bool = False
    choices: tuple[Any, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "choices", tuple(self.choices))
        where = dotted("space", self.name)
        if self.choices:
            if self.log or self.integer:
                raise TuningError(f"{where}: give either choices or bounds, not both")
            _check_choices(f"{where}.choices", self.choices)
            return
        for bound in ("low", "high"):
            if self.integer:
                integer(f"{where}.{bound}", getattr(self, bound), -int(LIMIT), int(LIMIT))
            else:
                number(f"{where}.{bound}", getattr(self, bound), -LIMIT, LIMIT)
        if not self.low < self.high:
            raise TuningError(f"{where} needs finite bounds low < high, got "
                              f"[{self.low}, {self.high}]")
        if self.log and self.low <= 0:
            raise TuningError(f"{where}: a log scale needs low > 0, got low = {self.low}")

    @classmethod
    def from_table(cls, name: str, spec: Any) -> Parameter:
        """The parameter of a ``[space]`` entry ``name = { low, high[, log, integer] }`` or
        ``{ choices = [...] }``, named as given (:class:`SearchSpace` gives it its canonical
        name)."""
        where = dotted("space", name)
        keys = {"low", "high", "log", "integer", "choices"}
        if not isinstance(spec, Mapping) or not spec or set(spec) - keys:
            raise TuningError(f"{where} must be {{ low = ..., high = ...[, log = true]"
                              f"[, integer = true] }} or {{ choices = [...] }}, got {spec!r}")
        if "choices" in spec:
            if set(spec) != {"choices"} or not isinstance(spec["choices"], list) \
                    or not spec["choices"]:
                raise TuningError(f"{where}.choices must be a non-empty list, alone")
            return cls(name, choices=tuple(spec["choices"]))
        if not {"low", "high"} <= set(spec):
            raise TuningError(f"{where} needs low and high")
        for flag in ("log", "integer"):
            if not isinstance(spec.get(flag, False), bool):
                raise TuningError(f"{where}.{flag} must be true or false, got "
                                  f"{spec[flag]!r}")
        return cls(name, spec["low"], spec["high"], spec.get("log", False),
                   spec.get("integer", False))

    def suggest(self, trial: Any) -> Any:
        """This parameter's value for the Optuna ``trial``."""
        if self.choices:
            return trial.suggest_categorical(self.name, list(self.choices))
        if self.integer:
            return trial.suggest_int(self.name, int(self.low), int(self.high), log=self.log)
        return trial.suggest_float(self.name, float(self.low), float(self.high), log=self.log)

    def base_value(self, value: Any) -> Any:
        """The base scenario's ``value`` of this parameter as the one number (or choice) a
        trial gives it.

        Raises
        ------
        TuningError
            If it is a list whose entries differ (search its entries ``name[i]`` instead), or
            not a value this parameter can take.
        """
        where = dotted("space", self.name)
        if isinstance(value, (list, tuple)):
            if not value or any(v != value[0] for v in value):
                raise TuningError(f"{where}: the base value is {list(value)}, not "
                                  f"one number; search its entries ({self.name}[0], ...)")
            value = value[0]
        if self.choices:
            if value not in self.choices:
                raise TuningError(f"{where}: the base value {value!r} is not one of "
                                  f"the choices {list(self.choices)}; add it")
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            raise TuningError(f"{where}: the base value is {value!r}, not a number; "
                              "search a numeric field")
        return int(value) if self.integer else float(value)


@dataclass(frozen=True)
class SearchSpace:
    """The searched parameters, in file order, each under its canonical name
    (:func:`~hybrid_impedance.experiments.sweep.parameters.resolve`); two names of one field,
    or of a field and a part of it, are refused."""

    parameters: tuple[Parameter, ...]

    def __post_init__(self) -> None:
        if not self.parameters:
            raise TuningError("[space] is empty: give at least one parameter to tune")
        try:
            names = distinct([p.name for p in self.parameters], "[space]")
        except ParameterError as err:
            raise TuningError(str(err)) from None
        for a, b in ((a, b) for a in names for b in names if a != b):
            if covers(names[a].field, names[b].field):
                raise TuningError(f"[space]: {a!r} holds {b!r}; search the field or its parts, "
                                  "not both")
        object.__setattr__(self, "parameters", tuple(
            dataclasses.replace(p, name=names[p.name].name) for p in self.parameters))

    @classmethod
    def from_table(cls, table: Any) -> SearchSpace:
        """The space of the ``[space]`` table.

        Raises
        ------
        TuningError
            For a malformed entry, or two names of one field (``controller.c1[2]`` and
            ``controller.c1[02]``) or of a field and a part of it (``controller.c1`` and
            ``controller.c1[0]``), naming both.
        """
        if not isinstance(table, Mapping):
            raise TuningError(f"[space] must be a table of dotted names, got {table!r}")
        return cls(tuple(Parameter.from_table(k, v) for k, v in table.items()))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def suggest(self, trial: Any) -> dict[str, Any]:
        """One value per parameter for the Optuna ``trial``."""
        return {p.name: p.suggest(trial) for p in self.parameters}
