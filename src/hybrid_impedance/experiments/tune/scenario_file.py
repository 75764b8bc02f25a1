"""Scenario files: a scenario as a catalogue call and dotted settings, in TOML.

The tuner writes the scenario it chose as one (``best.toml``), ``hybrid-impedance run
FILE.toml`` runs one, and the ``[base]`` table of a tuning file has the same form::

    [scenario]
    catalogue = "wall"          # a named scenario (thesis, wall) ...
    robot = "panda"             # ... and its keyword arguments
    contact_aware = true
    duration = 5.0              # s
    [scenario.set]              # then parameters set by dotted name (experiments.sweep)
    seed = 3
    payload_mass = 0.25         # kg
    "controller.c1[0]" = 35.5   # 1/s

A controller (or task, or reference) of a user's own is named by its type tag once the module
that defines it is imported: ``modules = ["my_laws"]`` in the table imports each named module
(from ``sys.path``: the folder it is in on ``PYTHONPATH``) before the settings are read, so
``"controller" = { type = "task-pd", stiffness = 400.0 }`` in ``[scenario.set]`` sets it, and
a tuning file's ``[base]`` tunes it (``"controller.stiffness"`` in ``[space]``).

The file is read by :func:`~hybrid_impedance.model.files.read_toml` (a regular file of at most
1 MiB). The catalogue's arguments are read strictly by the annotations of the catalogue
function (``contact_aware = "false"`` is refused, not true; a table such as ``impedance = {...}``
must give every field of its class), and every dotted setting is checked as the sweeps check it
(:func:`~hybrid_impedance.experiments.sweep.set_parameters`): a wrong name or type is a one-line
:class:`~hybrid_impedance.TuningError` naming the file and the key (``[scenario].blend``).
A field is set in one place: a catalogue argument (``duration``) and a setting of the same
field (``"simulation.duration"``, or the ``simulation`` table whole) are refused together.
"""

from __future__ import annotations

import importlib
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ...control import baselines  # noqa: F401  (registers the baselines' type tags)
from ...model import files
from ...model.errors import ParameterError, TuningError
from ...model.files import atomic_write
from ...model.serialization import checked_call, read_arguments
from ..scenario import Scenario
from ..sweep.parameters import Resolved, covers, resolve, set_parameters
from ..sweep.study_file import NAMED_SCENARIOS
from .checks import dotted

__all__ = ["ScenarioSpec", "load_scenario_file", "read_toml", "toml_value", "write_scenario_file"]

_BARE = re.compile(r"[A-Za-z0-9_-]+")

CATALOGUE_FIELDS = {"seed": "simulation.seed", "duration": "simulation.duration",
                    "payload": "payload_mass", "variable_c2": "controller.variable_c2",
                    "impedance": "controller.impedance", "robot": "robot",
                    "ee_frame": "ee_frame", "locked_joints": "locked_joints"}
"""The catalogue's arguments (``thesis``, ``wall``) that set one scenario field each; the
others (``contact_aware``, ``pose``, ``radius``, ``blend``) shape several."""


@dataclass(frozen=True)
class ScenarioSpec:
    """A scenario as a catalogue call and dotted settings.

    Parameters
    ----------
    catalogue : a named scenario (``"thesis"``, ``"wall"``).
    arguments : its keyword arguments (e.g. ``robot``, ``contact_aware``, ``duration``).
    settings : dotted parameter name → value, applied in order to the catalogue's scenario.
    modules : the modules imported before the settings are read (a user's classes register
        their type tags on import), dotted names.
    """

    catalogue: str
    arguments: Mapping[str, Any] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)
    modules: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.catalogue not in NAMED_SCENARIOS:
            raise TuningError(f"unknown catalogue scenario {self.catalogue!r}; known: "
                              f"{sorted(NAMED_SCENARIOS)}")
        object.__setattr__(self, "arguments", dict(self.arguments))
        object.__setattr__(self, "settings", dict(self.settings))

    @classmethod
    def from_table(cls, table: Any, where: str) -> ScenarioSpec:
        """The spec of a TOML table ``{catalogue = ..., <arguments>, set = {...}}``."""
        if not isinstance(table, Mapping):
            raise TuningError(f"{where} must be a table with catalogue = \"wall\" (or "
                              f"\"thesis\") and its arguments, got {table!r}")
        options = dict(table)
        settings = options.pop("set", {})
        modules = import_modules(options.pop("modules", []), f"{where}.modules")
        if "catalogue" not in options:
            raise TuningError(f"{where} needs catalogue = one of {sorted(NAMED_SCENARIOS)}")
        if not isinstance(settings, Mapping):
            raise TuningError(f"{where}.set must be a table of dotted names, got {settings!r}")
        try:
            spec = cls(options.pop("catalogue"), options, settings, modules)
        except TuningError as err:
            raise TuningError(f"{where}: {err}") from None
        try:
            read_arguments(NAMED_SCENARIOS[spec.catalogue], spec.arguments, where)
        except ParameterError as err:
            raise TuningError(str(err)) from None
        return spec

    def scenario(self, extra: Mapping[str, Any] | None = None) -> Scenario:
        """The scenario: the catalogue call (its arguments read strictly by the catalogue
        function's annotations, :func:`~hybrid_impedance.model.serialization.read_arguments`),
        then :attr:`settings`, then ``extra``.

        Raises
        ------
        TuningError
            For arguments the catalogue refuses, an unknown dotted name or a refused value.
        """
        try:
            base = checked_call(NAMED_SCENARIOS[self.catalogue], self.arguments,
                                f"catalogue scenario {self.catalogue!r}")
        except ParameterError as err:
            raise TuningError(f"catalogue scenario {self.catalogue!r}: {err}") from None
        try:
            return set_parameters(base, {**self.settings, **(extra or {})})
        except ParameterError as err:
            raise TuningError(str(err)) from None

    def fields(self, table: str) -> tuple[list[tuple[str, Resolved]], list[tuple[str, Resolved]]]:
        """Where this spec sets scenario fields, as (its dotted path in the file's ``table``,
        the field): the catalogue arguments that set one field each
        (:data:`CATALOGUE_FIELDS`), and the settings.

        Raises
        ------
        ParameterError
            For a setting that names no field.
        """
        arguments = [(dotted(table, k), resolve(v)) for k, v in CATALOGUE_FIELDS.items()
                     if k in self.arguments]
        return arguments, [(dotted(table, "set", k), resolve(k)) for k in self.settings]

    def to_table(self) -> dict[str, Any]:
        """The TOML table of this spec (:meth:`from_table` reads it back)."""
        modules = {"modules": list(self.modules)} if self.modules else {}
        return {"catalogue": self.catalogue, **modules, **self.arguments,
                "set": dict(self.settings)}


_MODULE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*")

MAX_MODULES = 16
"""The most modules a scenario table imports."""


def import_modules(names: Any, where: str) -> tuple[str, ...]:
    """Import the modules ``names`` (a list of dotted module names, at most
    :data:`MAX_MODULES`) and return them.

    Raises
    ------
    TuningError
        In one line naming ``where`` (``[scenario].modules[0]``): for a value that is not a
        list of dotted names, or a module that cannot be imported (with its error).
    """
    if not isinstance(names, list) or len(names) > MAX_MODULES:
        raise TuningError(f"{where} must be a list of at most {MAX_MODULES} module names "
                          f"(\"my_laws\"), got {names!r:.80}")
    for i, name in enumerate(names):
        if not isinstance(name, str) or len(name) > 200 or not _MODULE.fullmatch(name):
            raise TuningError(f"{where}[{i}] = {name!r:.80} is not a module name; give a "
                              "dotted name such as \"my_laws\" or \"package.laws\"")
        try:
            importlib.import_module(name)
        except Exception as err:          # the module's own code may raise anything
            text = " ".join(str(err).split()) or type(err).__name__
            raise TuningError(f"{where}[{i}]: cannot import {name!r} ({text:.200}); put the "
                              "folder that holds it on PYTHONPATH") from None
    return tuple(names)


def read_toml(path: str | Path) -> dict[str, Any]:
    """The TOML document at ``path`` (:func:`~hybrid_impedance.model.files.read_toml`: a
    regular file of at most 1 MiB); a malformed one is a one-line TuningError."""
    try:
        return files.read_toml(path)
    except ParameterError as err:
        raise TuningError(str(err)) from None


def load_scenario_file(path: str | Path, extra: Mapping[str, Any] | None = None,
                       arguments: Mapping[str, Any] | None = None
                       ) -> tuple[ScenarioSpec, Scenario]:
    """The spec and the scenario of a scenario file (format in the module docstring), with the
    dotted settings ``extra`` applied last (the command line's overrides) and the catalogue
    ``arguments`` set over the file's (checked with them: one place per field).

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    TuningError
        For a malformed file, unknown keys or parameters, or refused values.
    """
    data = read_toml(path)
    unknown = sorted(set(data) - {"scenario"})
    if unknown or "scenario" not in data:
        raise TuningError(f"{path}: a scenario file has one [scenario] table (catalogue, its "
                          f"arguments, and [scenario.set]); found {sorted(data)}")
    spec = ScenarioSpec.from_table(data["scenario"], f"{path} [scenario]")
    if arguments:
        spec = replace(spec, arguments={**spec.arguments, **arguments})
    _one_place(path, spec)
    try:
        return spec, spec.scenario(extra)
    except TuningError as err:
        raise TuningError(f"{path}: {err}") from None


def _one_place(path: str | Path, spec: ScenarioSpec) -> None:
    """A field is set once: by a catalogue argument or by [scenario.set], not both (the
    settings were applied last and won, silently).

    Raises
    ------
    TuningError
        Naming both places and the field.
    """
    try:
        arguments, settings = spec.fields("scenario")
    except ParameterError as err:
        raise TuningError(f"{path}: {err}") from None
    for where, argument in arguments:
        for other, setting in settings:
            if covers(argument.field, setting.field) or covers(setting.field, argument.field):
                raise TuningError(f"{path}: {where} and {other} both set {argument.name}: a "
                                  "parameter is set in one place only; remove one")


def _string(text: str) -> str:
    """``text`` as a TOML basic string: JSON's escapes, and DEL escaped too (TOML refuses it
    raw, JSON does not escape it)."""
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def toml_key(key: str) -> str:
    """``key`` bare where TOML allows it, else quoted."""
    return key if _BARE.fullmatch(key) else _string(key)


def toml_value(value: Any) -> str:
    """``value`` (a bool, number, string, list or table) written as a TOML value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) \
            + " }"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


def write_scenario_file(path: str | Path, spec: ScenarioSpec, header: str = "") -> Path:
    """Write ``spec`` as a scenario file, ``header`` as its leading comment lines."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    lines += ["[scenario]", f"catalogue = {toml_value(spec.catalogue)}"]
    if spec.modules:
        lines.append(f"modules = {toml_value(list(spec.modules))}")
    lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in spec.arguments.items()]
    lines += ["", "[scenario.set]"]
    lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in spec.settings.items()]
    path = Path(path)
    with atomic_write(path) as handle:
        handle.write(("\n".join(lines) + "\n").encode())
    return path
