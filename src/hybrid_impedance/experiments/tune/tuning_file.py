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
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ...model.errors import TuningError
from .objectives import Constraints, Objective
from .scenario_file import ScenarioSpec, read_toml
from .space import SearchSpace

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

__all__ = ["Robust", "RunSpec", "TuningFile", "load_tuning_file", "override"]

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
        object.__setattr__(self, "payloads", tuple(float(p) for p in self.payloads))
        if not self.seeds or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                     for s in self.seeds):
            raise TuningError(f"[robust] seeds must be a non-empty list of integers >= 0, got "
                              f"{list(self.seeds)}")
        if not self.payloads or not all(math.isfinite(p) and p >= 0 for p in self.payloads):
            raise TuningError(f"[robust] payloads must be masses >= 0 kg, got "
                              f"{list(self.payloads)}")
        if self.combine not in ("zip", "product"):
            raise TuningError(f"[robust] combine must be 'zip' or 'product', got "
                              f"{self.combine!r}")
        sizes = {len(self.seeds), len(self.payloads)} - {1}
        if self.combine == "zip" and len(sizes) > 1:
            raise TuningError(f"[robust] combine = 'zip' pairs {len(self.seeds)} seeds with "
                              f"{len(self.payloads)} payloads: give as many of each (or one), "
                              "or combine = 'product'")
        if isinstance(self.quantile, bool) or not isinstance(self.quantile, (int, float)) \
                or not 0 < self.quantile <= 1:
            raise TuningError(f"[robust] quantile must be in (0, 1] (1: the worst run), got "
                              f"{self.quantile!r}")

    @classmethod
    def from_table(cls, table: Any) -> Robust:
        known = {"seeds", "payloads", "combine", "quantile"}
        if not isinstance(table, Mapping) or set(table) - known:
            raise TuningError(f"[robust] takes {sorted(known)}, got {table!r}")
        options = dict(table)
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
    same draws for every trial)."""
    if isinstance(spec, list):
        if not all(isinstance(p, (int, float)) and not isinstance(p, bool) for p in spec):
            raise TuningError(f"[robust] payloads must be numbers (kg), got {spec!r}")
        return tuple(float(p) for p in spec)
    if not (isinstance(spec, Mapping) and set(spec) <= {"uniform", "draws", "seed"}
            and {"uniform", "draws"} <= set(spec)):
        raise TuningError(f"[robust] payloads must be a list of kg or {{ uniform = [low, high], "
                          f"draws = N[, seed = S] }}, got {spec!r}")
    bounds, draws, seed = spec["uniform"], spec["draws"], spec.get("seed", 0)
    if not (isinstance(bounds, list) and len(bounds) == 2 and 0 <= bounds[0] <= bounds[1]
            and isinstance(draws, int) and draws >= 1 and isinstance(seed, int)):
        raise TuningError(f"[robust] payloads: uniform = [low, high] with 0 <= low <= high kg, "
                          f"draws an integer >= 1, seed an integer; got {spec!r}")
    values = np.random.default_rng(seed).uniform(bounds[0], bounds[1], draws)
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
        if isinstance(self.trials, bool) or not isinstance(self.trials, int) or self.trials < 1:
            raise TuningError(f"trials must be an integer >= 1, got {self.trials!r}")
        if self.sampler not in ("tpe", "nsga2"):
            raise TuningError(f"sampler must be 'tpe' or 'nsga2', got {self.sampler!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise TuningError(f"seed must be an integer, got {self.seed!r}")
        if not isinstance(self.name, str) or not self.name:
            raise TuningError(f"name must be a non-empty string, got {self.name!r}")

    @property
    def config(self) -> str:
        """What a resumed study must match: everything but ``trials`` and ``engine``."""
        return repr((self.name, self.base, self.space, self.objectives, self.constraints,
                     self.robust, self.sampler, self.seed))


def _value(text: str) -> Any:
    """A ``--set`` value: TOML (``0.5``, ``true``, ``[0, 1]``, ``"x"``), else the bare text."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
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
            node[rest] = _value(value) if isinstance(value, str) else value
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
    for key, value in items:
        data = override(data, key, value)
    try:
        return _parse(data, path)
    except TuningError as err:
        raise TuningError(f"{path}: {err}") from None
    except TypeError as err:
        raise TuningError(f"{path}: {err}") from None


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
