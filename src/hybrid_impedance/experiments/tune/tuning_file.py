"""The tuning file: what to tune, over which runs, for which objectives, under which
constraints (TOML).

::

    name = "tune-wall"              # the study's name in the storage
    trials = 200                    # finished trials the study reaches (--trials overrides)
    sampler = "tpe"                 # "tpe" (default) or "nsga2", both constrained samplers
    seed = 0                        # the sampler's seed
    engine = "python"               # what runs each scenario (--engine overrides)

    [base]                          # the base scenario: a catalogue call (scenario_file)
    catalogue = "wall"
    robot = "panda"
    contact_aware = true
    [base.set]                      # optional dotted settings of the base
    "simulation.duration" = 5.0

    [space]                         # the searched parameters (space)
    "controller.c1[2]" = { low = 5.0, high = 80.0, log = true }

    [robust]                        # the runs of every trial
    seeds = [0, 1, 2, 3, 4]         # sensor-noise seeds
    payloads = { uniform = [0.0, 0.5], draws = 5, seed = 0 }   # kg, or a list [0.0, 0.5]
    combine = "zip"                 # "zip": seed i with payload i; "product": every pair
    quantile = 1.0                  # score each objective at this quantile of its runs
                                    # towards the bad side: 1.0 is the worst case

    [[objective]]                   # one or more (objectives)
    figure = "peak_impact_force_z"

    [constraints]                   # optional (objectives)
    effort_limits = true

Any key can be overridden by its dotted name, as ``hybrid-impedance tune --set`` does
(:func:`override`): ``base.robot=kinova``, ``robust.seeds=[0, 1]``,
``space."controller.c1[2]".high=60`` or, the same, ``space.controller.c1[2].high=60`` (quotes
are dropped; a key of a table is matched whole, dots included, before the name is split
further).
"""

from __future__ import annotations

import copy
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ...model.errors import ParameterError, TuningError
from ..sweep.parameters import Resolved, covers, distinct, resolve
from .checks import dotted, integer, number, text
from .objectives import Constraints, Objective
from .scenario_file import ScenarioSpec, read_toml
from .space import SearchSpace

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

__all__ = ["MAX_ENTRIES", "MAX_PAYLOAD", "MAX_RUNS", "MAX_SEED", "MAX_TRIALS", "Robust",
           "RunSpec", "TuningFile", "load_tuning_file", "override"]

MAX_TRIALS = 100_000
"""The most trials a study may be run to."""
MAX_ENTRIES = 1000
"""The most seeds, payloads or payload draws of ``[robust]``."""
MAX_RUNS = 10_000
"""The most runs a trial may have (seeds x payloads with ``combine = "product"``)."""
MAX_SEED = 2**32 - 1
"""The largest seed (sensor noise, payload draws, the sampler: NumPy's legacy generator,
which Optuna's samplers use, takes seeds below 2^32)."""
MAX_PAYLOAD = 1000.0
"""The heaviest payload, kg."""

ROBUST_FIELDS = {"robust.seeds": "simulation.seed", "robust.payloads": "payload_mass"}
"""The fields ``[robust]`` sets on every run (:func:`~.trial.run_settings`)."""

_TOP = {"name", "trials", "sampler", "seed", "engine", "base", "space", "robust", "objective",
        "constraints"}


@dataclass(frozen=True)
class RunSpec:
    """One run of every trial: a sensor-noise seed and a payload mass (kg)."""

    seed: int
    payload: float


@dataclass(frozen=True)
class Robust:
    """The runs of every trial and how their figures are combined.

    Parameters
    ----------
    seeds : sensor-noise seeds.
    payloads : payload masses, kg.
    combine : ``"zip"`` pairs seed i with payload i (a single seed or payload goes with every
        entry of the other list); ``"product"`` runs every pair.
    quantile : each objective is scored at this quantile of its runs' values towards the bad
        side, in (0, 1]; 1 is the worst case. Constraints must hold in every run.
    """

    seeds: tuple[int, ...] = (0,)
    payloads: tuple[float, ...] = (0.5,)
    combine: Literal["zip", "product"] = "zip"
    quantile: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "seeds", tuple(self.seeds))
        object.__setattr__(self, "payloads", tuple(self.payloads))
        for name, values in (("seeds", self.seeds), ("payloads", self.payloads)):
            if not 1 <= len(values) <= MAX_ENTRIES:
                raise TuningError(f"robust.{name} has {len(values)} entries: give 1 to "
                                  f"{MAX_ENTRIES}")
        for i, seed in enumerate(self.seeds):
            integer(f"robust.seeds[{i}]", seed, 0, MAX_SEED)
        object.__setattr__(self, "payloads", tuple(
            number(f"robust.payloads[{i}]", p, 0.0, MAX_PAYLOAD, "kg")
            for i, p in enumerate(self.payloads)))
        if self.combine not in ("zip", "product"):
            raise TuningError(f"robust.combine must be 'zip' or 'product', got "
                              f"{self.combine!r}")
        sizes = {len(self.seeds), len(self.payloads)} - {1}
        if self.combine == "zip" and len(sizes) > 1:
            raise TuningError(f"robust.combine = 'zip' pairs {len(self.seeds)} seeds with "
                              f"{len(self.payloads)} payloads: give as many of each (or one), "
                              "or combine = 'product'")
        runs = len(self.seeds) * len(self.payloads) if self.combine == "product" else max(
            len(self.seeds), len(self.payloads))
        if runs > MAX_RUNS:
            raise TuningError(f"robust: {len(self.seeds)} seeds x {len(self.payloads)} payloads "
                              f"(combine = 'product') make {runs} runs a trial, more than "
                              f"{MAX_RUNS}: give fewer, or combine = 'zip'")
        if isinstance(self.quantile, bool) or not isinstance(self.quantile, (int, float)) \
                or not 0 < self.quantile <= 1:
            raise TuningError(f"robust.quantile = {self.quantile!r}: must be in (0, 1] (1: the "
                              "worst run)")

    @classmethod
    def from_table(cls, table: Any) -> Robust:
        known = {"seeds", "payloads", "combine", "quantile"}
        if not isinstance(table, Mapping) or set(table) - known:
            raise TuningError(f"[robust] takes {sorted(known)}, got {table!r}")
        options = dict(table)
        if not isinstance(options.get("seeds", []), list):
            raise TuningError(f"robust.seeds must be a list of integers, got "
                              f"{options['seeds']!r}")
        if "payloads" in options:
            options["payloads"] = _payloads(options["payloads"])
        return cls(**options)

    @property
    def runs(self) -> tuple[RunSpec, ...]:
        """Every run of a trial, in order."""
        if self.combine == "product":
            return tuple(RunSpec(s, p) for s in self.seeds for p in self.payloads)
        n = max(len(self.seeds), len(self.payloads))
        seeds = self.seeds * n if len(self.seeds) == 1 else self.seeds
        payloads = self.payloads * n if len(self.payloads) == 1 else self.payloads
        return tuple(RunSpec(s, p) for s, p in zip(seeds, payloads, strict=True))


def _payloads(spec: Any) -> tuple[float, ...]:
    """A list of masses, or ``{ uniform = [low, high], draws = N, seed = S }`` drawn once (the
    same draws for every trial); each mass in [0, :data:`MAX_PAYLOAD`] kg."""
    if isinstance(spec, list):
        return tuple(spec)
    if not (isinstance(spec, Mapping) and set(spec) <= {"uniform", "draws", "seed"}
            and {"uniform", "draws"} <= set(spec)):
        raise TuningError(f"robust.payloads must be a list of kg or {{ uniform = [low, high], "
                          f"draws = N[, seed = S] }}, got {spec!r}")
    bounds = spec["uniform"]
    if not (isinstance(bounds, list) and len(bounds) == 2):
        raise TuningError(f"robust.payloads.uniform must be [low, high] in kg, got {bounds!r}")
    low, high = (number(f"robust.payloads.uniform[{i}]", v, 0.0, MAX_PAYLOAD, "kg")
                 for i, v in enumerate(bounds))
    if low > high:
        raise TuningError(f"robust.payloads.uniform = {bounds}: needs low <= high")
    draws = integer("robust.payloads.draws", spec["draws"], 1, MAX_ENTRIES)
    seed = integer("robust.payloads.seed", spec.get("seed", 0), 0, MAX_SEED)
    values = np.random.default_rng(seed).uniform(low, high, draws)
    return tuple(float(f"{v:.6g}") for v in values)


@dataclass(frozen=True)
class TuningFile:
    """A tuning file, read and checked (format in the module docstring).

    Parameters
    ----------
    name : the study's name in the storage.
    base : the base scenario as a catalogue call and settings.
    space : the searched parameters.
    objectives : the objectives, in order (the Pareto front's axes).
    constraints : the constraints.
    robust : the runs of every trial.
    trials : finished trials (complete or pruned) the study reaches.
    sampler : ``"tpe"`` or ``"nsga2"``.
    seed : the sampler's seed.
    engine : what runs each scenario (:mod:`~hybrid_impedance.experiments.engines`).
    """

    name: str
    base: ScenarioSpec
    space: SearchSpace
    objectives: tuple[Objective, ...]
    constraints: Constraints = field(default_factory=Constraints)
    robust: Robust = field(default_factory=Robust)
    trials: int = 100
    sampler: Literal["tpe", "nsga2"] = "tpe"
    seed: int = 0
    engine: str = "python"

    def __post_init__(self) -> None:
        object.__setattr__(self, "objectives", tuple(self.objectives))
        if not self.objectives:
            raise TuningError("no [[objective]]: give at least one figure to optimise")
        figures = [o.figure for o in self.objectives]
        if len(set(figures)) != len(figures):
            raise TuningError(f"an objective is given twice: {figures}")
        integer("trials", self.trials, 1, MAX_TRIALS)
        if self.sampler not in ("tpe", "nsga2"):
            raise TuningError(f"sampler must be 'tpe' or 'nsga2', got {self.sampler!r}")
        integer("seed", self.seed, 0, MAX_SEED)
        text("name", self.name)
        if not isinstance(self.engine, str):
            raise TuningError(f"engine must be a string, got {self.engine!r}")
        try:
            settings = distinct(self.base.settings, "[base.set]")
        except ParameterError as err:
            raise TuningError(str(err)) from None
        object.__setattr__(self, "base", replace(self.base, settings={
            settings[k].name: v for k, v in self.base.settings.items()}))
        _one_place(self.base, self.space)

    @property
    def config(self) -> str:
        """What a resumed study must match: everything but ``trials`` and ``engine``."""
        return repr((self.name, self.base, self.space, self.objectives, self.constraints,
                     self.robust, self.sampler, self.seed))


def _places(base: ScenarioSpec, space: SearchSpace) -> list[tuple[str, str, Resolved]]:
    """Where the file sets each field: (table, its dotted path in the file, the field), the
    base's catalogue arguments and settings first, then [robust], then [space]."""
    arguments, settings = base.fields("base")
    places = [("base", where, one) for where, one in (*arguments, *settings)]
    places += [("robust", k, resolve(v)) for k, v in ROBUST_FIELDS.items()]
    places += [("space", dotted("space", p.name), resolve(p.name)) for p in space.parameters]
    return places


def _one_place(base: ScenarioSpec, space: SearchSpace) -> None:
    """A parameter is set in one place only: the base (its catalogue arguments or its
    settings), [robust] (seeds and payloads, on every run) or [space]. The one overlap allowed
    is a field of a table the base sets as a whole searched in [space] (the base's value is the
    first trial's).

    Raises
    ------
    TuningError
        Naming both places and the field.
    """
    places = _places(base, space)
    for i, (table, where, one) in enumerate(places):
        for other_table, other, two in places[i + 1:]:
            if not (covers(one.field, two.field) or covers(two.field, one.field)):
                continue
            if table == other_table == "base" and where.startswith("base.set") \
                    and other.startswith("base.set") and one.field != two.field:
                continue                       # a table set whole, then one of its fields
            if table == "base" and other_table == "space" and one.field != two.field \
                    and covers(one.field, two.field):
                continue
            inner = two if covers(one.field, two.field) else one
            raise TuningError(f"{where} and {other} both set {inner.name}: a parameter is "
                              f"set in one place only ({_why(table, other_table)}); remove one")


def _why(table: str, other: str) -> str:
    """Why a field set in ``table`` and ``other`` belongs to one of them."""
    if "robust" in (table, other):
        return "the runs' seeds and payloads are [robust]'s"
    if other == "space":
        return "a searched parameter's first value is the base's"
    return "the base sets it once"


def _value(key: str, text: str) -> Any:
    """The ``--set KEY=TEXT`` value: TOML (``0.5``, ``true``, ``[0, 1]``, ``"x"``), else the
    bare text (``base.robot=ur5``); a text that opens a TOML list, table or string and is none
    is an error, not a name made of its characters.

    Raises
    ------
    TuningError
        Naming the flag, for such a text and for one nested deeper than the parser reads.
    """
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except RecursionError:
        raise TuningError(f"--set {key}: the value nests lists or tables too deeply for the "
                          "TOML parser; give a value of a few levels") from None
    except tomllib.TOMLDecodeError as err:
        if text.lstrip()[:1] in ("[", "{", '"', "'"):
            why = str(err).split(" (at line")[0]           # its column is of "v = TEXT"
            raise TuningError(f"--set {key}={text!r:.80} is not a TOML value ({why}); write a "
                              'list as [0, 1], a table as { low = 1.0 } and a text as "x"'
                              ) from None
        return text


def override(data: Mapping[str, Any], key: str, value: Any) -> dict[str, Any]:
    """A copy of the file's ``data`` with the dotted ``key`` set to ``value`` (a string is read
    as a TOML value where it is one). A key of a table is matched whole where it exists (the
    dotted names of ``[space]`` and ``[base.set]``), else the name is split at its first dot;
    the last part may be a new key of an existing table.

    Raises
    ------
    TuningError
        If a part of ``key`` names no table of the file.
    """
    out = copy.deepcopy(dict(data))
    node: dict[str, Any] = out
    rest = key.replace('"', "")
    while True:
        if rest in node or "." not in rest:
            node[rest] = _value(key, value) if isinstance(value, str) else value
            return out
        parts = rest.split(".")
        for cut in range(len(parts) - 1, 0, -1):
            head = ".".join(parts[:cut])
            if head in node:
                break
        else:
            raise TuningError(f"--set {key}: there is no table {parts[0]!r} in the file; "
                              f"its keys there are {sorted(node)}")
        if not isinstance(node[head], dict):
            raise TuningError(f"--set {key}: {head!r} is a value, not a table")
        node, rest = node[head], ".".join(parts[cut:])


def load_tuning_file(path: str | Path, overrides: Sequence[str] | Mapping[str, Any] = (),
                     ) -> TuningFile:
    """Read and check a tuning file.

    Parameters
    ----------
    path : the TOML file.
    overrides : ``"KEY=VALUE"`` strings (as ``--set`` gives them) or a mapping of dotted key →
        value, applied in order (:func:`override`).

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    TuningError
        For a malformed file, an unknown key, or a value that cannot be used; one line naming
        the file and the key.
    """
    path = Path(path)
    data = read_toml(path)
    items = overrides.items() if isinstance(overrides, Mapping) else [
        _split(text) for text in overrides]
    parsed = _parsed(data, path, str(path))          # the file's own errors name the file
    for key, value in items:                         # an override's, its flag
        data = override(data, key, value)
        parsed = _parsed(data, path, f"--set {key}={value}" if isinstance(value, str)
                         else f"--set {key}")
    return parsed


def _parsed(data: dict[str, Any], path: Path, where: str) -> TuningFile:
    """:func:`_parse`, its errors prefixed with ``where`` (the file, or the flag that set the
    value)."""
    try:
        return _parse(data, path)
    except (TuningError, TypeError) as err:
        raise TuningError(f"{where}: {err}") from None


def _split(text: str) -> tuple[str, str]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise TuningError(f"--set {text!r}: write KEY=VALUE, e.g. base.robot=kinova")
    return key.strip(), value.strip()


def _parse(data: dict[str, Any], path: Path) -> TuningFile:
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise TuningError(f"unknown key(s) {unknown}; known: {sorted(_TOP)}")
    for table in ("base", "space", "objective"):
        if table not in data:
            raise TuningError(f"no [{table}]" if table != "objective" else "no [[objective]]")
    objectives = data["objective"]
    if not isinstance(objectives, list):
        raise TuningError("objectives are [[objective]] tables (an array), not one [objective]")
    return TuningFile(
        name=data.get("name", path.stem), base=ScenarioSpec.from_table(data["base"], "[base]"),
        space=SearchSpace.from_table(data["space"]),
        objectives=tuple(Objective.from_table(o) for o in objectives),
        constraints=Constraints.from_table(data.get("constraints", {})),
        robust=Robust.from_table(data.get("robust", {})), trials=data.get("trials", 100),
        sampler=data.get("sampler", "tpe"), seed=data.get("seed", 0),
        engine=data.get("engine", "python"))
