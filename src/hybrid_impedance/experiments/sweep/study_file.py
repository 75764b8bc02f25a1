"""Studies: a base scenario and sweeps (grids and random samples) over its parameters.

In Python::

    study = Study(base=scenarios.thesis(duration=2.0), sweeps=(
        Sweep("stiffness", grid={"obstacles[0].stiffness": np.geomspace(1e3, 1e5, 5),
                                 "variable_c2": [True, False], "seed": range(5)}),
        Sweep("gains", random={"controller.adaptation_gain": LogUniform(10.0, 1000.0)},
              samples=20, random_seed=1),
    ))

In TOML (:func:`load_study`)::

    name = "impact-force"               # label of the study
    # max_points = 200000               # refuse a study of more points (default 100 000)
    [base]                              # the scenario every point starts from:
    scenario = "thesis"                 #   a named scenario and its keyword arguments,
    duration = 10.0
    # file = "base.json"                #   or a Scenario.to_dict() JSON file (path relative
    #                                   #   to the TOML file)
    [base.set]                          # optional: parameters changed in the base
    "sensors.velocity_time_constant" = 0.002
    [plot]
    metrics = ["peak_impact_force_z"]   # result columns summarised and plotted (the default)

    [[sweep]]
    name = "stiffness"
    [sweep.grid]                        # every combination of the values is a point
    "obstacles[0].stiffness" = { geomspace = [1e3, 1e5, 5] }   # N/m
    variable_c2 = [true, false]
    seed = { range = [0, 5] }

    [[sweep]]
    name = "gains"
    samples = 20                        # random draws, each combined with every grid point
    random_seed = 1
    [sweep.random]
    "controller.adaptation_gain" = { loguniform = [10.0, 1000.0] }
    "controller.leakage" = { uniform = [0.0, 0.5] }

Grid values are a list, ``{ linspace = [start, stop, n] }``, ``{ geomspace = [start, stop, n] }``
(numbers rounded to 12 significant digits, so the middle of ``geomspace = [1e3, 1e5, 5]`` is
exactly 1e4) or ``{ range = [start, stop] }`` / ``[start, stop, step]`` (integers, stop
excluded). Distributions are ``uniform``, ``loguniform`` (``[low, high]``), ``integers``
(``[low, high]``, high excluded) and ``choice`` (a list). Parameter names are dotted names or
aliases (:mod:`hybrid_impedance.experiments.sweep.parameters`).

A study counts its points before building them and refuses more than ``max_points``
(:data:`MAX_POINTS` unless given), and a grid generator refuses more values than that before
generating them: a typo such as ``linspace = [0, 1, 1e12]`` fails at once instead of filling the
memory. Building the points (each a validated scenario) takes time too: :meth:`Study.points`
times the first ones and refuses, within about a second, a study whose points would take longer
than ``HI_MAX_EXPANSION_SECONDS`` (default :data:`~hybrid_impedance.model.resources.
MAX_EXPANSION_SECONDS`) to build, and reports its progress every second.
"""

from __future__ import annotations

import itertools
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...model.errors import ParameterError
from ...model.files import JSON, read_input, read_toml
from ...model.resources import EXPANSION, check_work
from ...model.serialization import checked_call
from .. import scenarios
from ..scenario import Scenario
from .parameters import distinct, set_parameters
from .records import scenario_hash

__all__ = ["Choice", "Distribution", "Integers", "LogUniform", "MAX_POINTS", "NAMED_SCENARIOS",
           "Point", "Study", "Sweep", "Uniform", "load_study"]

NAMED_SCENARIOS: dict[str, Callable[..., Scenario]] = {"thesis": scenarios.thesis,
                                                       "wall": scenarios.wall}
"""Base scenarios a TOML study can name (``[base] scenario = "thesis"``)."""

MAX_POINTS = 100_000
"""Default limit on the number of points of a study (:attr:`Study.max_points`)."""

_TIMED = 20
"""Points timed before the cost of building the others is estimated (or one second)."""

_RAISE = ("raise the limit (Study(max_points=...), max_points = N in the study file, "
          "--max-points N on the command line)")


def _check_limit(max_points: Any) -> int:
    if isinstance(max_points, bool) or not isinstance(max_points, int) or max_points < 1:
        raise ParameterError(f"max_points must be an integer >= 1, got {max_points!r}")
    return max_points


def _bounds(kind: str, low: float, high: float) -> None:
    for bound in (low, high):
        if isinstance(bound, (bool, np.bool_)) or not isinstance(
                bound, (int, float, np.integer, np.floating)):
            raise ParameterError(f"{kind} needs numbers [low, high], got [{low!r}, {high!r}]")
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ParameterError(f"{kind} needs finite low < high, got [{low}, {high}]")


@dataclass(frozen=True)
class Uniform:
    """Uniform on [low, high)."""

    low: float
    high: float

    def __post_init__(self) -> None:
        _bounds("uniform", self.low, self.high)

    def draw(self, rng: np.random.Generator, n: int) -> list[float]:
        return rng.uniform(self.low, self.high, n).tolist()


@dataclass(frozen=True)
class LogUniform:
    """Log-uniform on [low, high), 0 < low < high."""

    low: float
    high: float

    def __post_init__(self) -> None:
        _bounds("loguniform", self.low, self.high)
        if self.low <= 0:
            raise ParameterError(f"loguniform needs low > 0, got {self.low}")

    def draw(self, rng: np.random.Generator, n: int) -> list[float]:
        return np.exp(rng.uniform(np.log(self.low), np.log(self.high), n)).tolist()


@dataclass(frozen=True)
class Integers:
    """Integers uniform in [low, high)."""

    low: int
    high: int

    def __post_init__(self) -> None:
        for bound in (self.low, self.high):
            if isinstance(bound, bool) or not isinstance(bound, (int, np.integer)):
                raise ParameterError(f"integers needs integer bounds [low, high), got "
                                     f"[{self.low!r}, {self.high!r}]")
        _bounds("integers", self.low, self.high)

    def draw(self, rng: np.random.Generator, n: int) -> list[int]:
        return rng.integers(self.low, self.high, n).tolist()


@dataclass(frozen=True)
class Choice:
    """One of ``values``, each equally likely."""

    values: tuple[Any, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", tuple(self.values))
        if not self.values:
            raise ParameterError("choice needs at least one value")

    def draw(self, rng: np.random.Generator, n: int) -> list[Any]:
        return [self.values[i] for i in rng.integers(0, len(self.values), n)]


Distribution = Uniform | LogUniform | Integers | Choice


@dataclass(frozen=True)
class Point:
    """One point of a study: its parameters and the validated scenario they give.

    Attributes
    ----------
    sweep : name of its sweep. index : its position in the sweep.
    parameters : name → value as given. scenario : the base with them set.
    key : :func:`~hybrid_impedance.experiments.sweep.records.scenario_hash` of the scenario.
    """

    sweep: str
    index: int
    parameters: dict[str, Any]
    scenario: Scenario
    key: str


@dataclass(frozen=True)
class Sweep:
    """One sweep of a study.

    Parameters
    ----------
    name : label, the ``sweep`` column of the results (unique within a study).
    grid : parameter name → values; every combination is a point (the last name varies
        fastest). A ``range`` stays a range (counted, not expanded, by :attr:`size`).
    random : parameter name → distribution, drawn ``samples`` times; each draw is combined with
        every grid point.
    samples : number of random draws (> 0 exactly when ``random`` is given).
    random_seed : seed of the draws.
    """

    name: str
    grid: Mapping[str, Sequence[Any]] = field(default_factory=dict)
    random: Mapping[str, Distribution] = field(default_factory=dict)
    samples: int = 0
    random_seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "grid", {k: v if isinstance(v, range) else tuple(v)
                                          for k, v in self.grid.items()})
        object.__setattr__(self, "random", dict(self.random))
        if not self.grid and not self.random:
            raise ParameterError(f"sweep {self.name!r} has no parameters")
        empty = [k for k, v in self.grid.items() if not v]
        if empty:
            raise ParameterError(f"sweep {self.name!r}: no values for {empty}")
        both = sorted(set(self.grid) & set(self.random))
        if both:
            raise ParameterError(f"sweep {self.name!r}: {both} both in grid and random")
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"a sweep's name must be a non-empty string, got {self.name!r}")
        distinct(self.parameters, f"sweep {self.name!r}")
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or \
                self.samples < 0:
            raise ParameterError(f"sweep {self.name!r}: samples must be an integer >= 0, "
                                 f"got {self.samples!r}")
        if isinstance(self.random_seed, bool) or not isinstance(self.random_seed, int) or \
                self.random_seed < 0:
            raise ParameterError(f"sweep {self.name!r}: random_seed must be an integer >= 0, "
                                 f"got {self.random_seed!r}")
        if (self.samples > 0) != bool(self.random):
            raise ParameterError(f"sweep {self.name!r}: give samples > 0 exactly when there are "
                                 f"random parameters (samples = {self.samples})")

    @property
    def parameters(self) -> tuple[str, ...]:
        """Names of the swept parameters, grid first."""
        return (*self.grid, *self.random)

    @property
    def size(self) -> int:
        """Number of points, counted without building them."""
        return math.prod(len(v) for v in self.grid.values()) * max(self.samples, 1)

    def combinations(self) -> list[dict[str, Any]]:
        """Parameter values of every point: each random draw times the grid."""
        rng = np.random.default_rng(self.random_seed)
        draws = {name: dist.draw(rng, self.samples) for name, dist in self.random.items()}
        samples = [dict(zip(draws, values, strict=True))
                   for values in zip(*draws.values(), strict=True)] or [{}]
        grid = [dict(zip(self.grid, values, strict=True))
                for values in itertools.product(*self.grid.values())]
        return [{**g, **s} for s in samples for g in grid]


@dataclass(frozen=True)
class Study:
    """A base scenario and the sweeps over it.

    Parameters
    ----------
    base : the scenario every point starts from.
    sweeps : the sweeps; their rows are concatenated in the results.
    name : label.
    metrics : result columns the summary tables and plots show.
    max_points : :meth:`points` refuses a study of more points than this.
    """

    base: Scenario
    sweeps: tuple[Sweep, ...]
    name: str = "study"
    metrics: tuple[str, ...] = ("peak_impact_force_z",)
    max_points: int = MAX_POINTS

    def __post_init__(self) -> None:
        object.__setattr__(self, "sweeps", tuple(self.sweeps))
        object.__setattr__(self, "metrics", tuple(self.metrics))
        _check_limit(self.max_points)
        names = [s.name for s in self.sweeps]
        if not names or len(set(names)) != len(names):
            raise ParameterError(f"a study needs sweeps with distinct names, got {names}")

    @property
    def parameters(self) -> tuple[str, ...]:
        """Every swept parameter, in order of first appearance."""
        return tuple(dict.fromkeys(p for s in self.sweeps for p in s.parameters))

    @property
    def size(self) -> int:
        """Number of points, counted without building them."""
        return sum(sweep.size for sweep in self.sweeps)

    def points(self, progress: Callable[[int, int], None] | None = None) -> list[Point]:
        """Every point, validated.

        Parameters
        ----------
        progress : called as ``progress(built, total)`` once the first point is built, then
            about every second, and once all are.

        Raises
        ------
        ParameterError
            If the study has more than ``max_points`` points (before building any), or, naming
            the parameter, for the first point that cannot be built.
        ResourceLimitError
            Within about a second, if building every point would take longer than the
            expansion budget (``HI_MAX_EXPANSION_SECONDS``), estimated from the first ones.
        """
        if self.size > self.max_points:
            sizes = ", ".join(f"{s.name!r} {s.size:,}" for s in self.sweeps)
            raise ParameterError(f"study {self.name!r} has {self.size:,} points ({sizes}), more "
                                 f"than max_points = {self.max_points:,}: use fewer values or "
                                 f"samples, or {_RAISE}")
        out: list[Point] = []
        total, started = self.size, time.perf_counter()
        shown, estimated = -math.inf, False
        for sweep in self.sweeps:
            for index, values in enumerate(sweep.combinations()):
                try:
                    scenario = set_parameters(self.base, values)
                except ParameterError as err:
                    raise ParameterError(f"sweep {sweep.name!r}: {err}") from None
                out.append(Point(sweep.name, index, values, scenario, scenario_hash(scenario)))
                now = time.perf_counter()
                if not estimated and (len(out) >= _TIMED or now - started >= 1.0):
                    estimated = True
                    each = (now - started) / len(out)
                    check_work(f"building the {total:,} points of study {self.name!r} "
                               f"({each * 1e3:.3g} ms each)", each * total,
                               "use fewer values or samples", EXPANSION)
                if progress is not None and now - shown >= 1.0:
                    shown = now
                    progress(len(out), total)
        if progress is not None:
            progress(len(out), total)
        return out


# ---------------------------------------------------------------------------------- TOML
def _keys(table: Mapping[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ParameterError(f"{where}: unknown key(s) {unknown}; known: {sorted(allowed)}")


def _round(values: np.ndarray) -> list[float]:
    return [float(f"{v:.12g}") for v in values]


def _count(a: Any, b: Any, n: Any) -> int:
    """The number of values of a linspace or geomspace: an integer, never a truncated float,
    between finite real bounds."""
    if isinstance(n, bool) or not isinstance(n, int):
        raise ValueError(f"the number of values must be an integer, got {n!r}")
    for bound in (a, b):
        if isinstance(bound, bool) or not isinstance(bound, (int, float)) or not math.isfinite(
                bound):
            raise ValueError(f"the bounds must be finite numbers, got {bound!r}")
    return n


def _range_count(*args: Any) -> int:
    """The number of values of a range: its [start, stop] or [start, stop, step] integers
    (never a flag or a float), step ≠ 0, counted without building it (any size)."""
    if len(args) not in (2, 3):
        raise ValueError(f"give [start, stop] or [start, stop, step], got {len(args)} values")
    for value in args:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"start, stop and step must be integers, got {value!r}")
    start, stop, step = (*args, 1) if len(args) == 2 else args
    if step == 0:
        raise ValueError("the step must not be 0")
    return max(0, -((start - stop) // step))


_SPACES: dict[str, tuple[Callable[..., int], Callable[..., list[Any]]]] = {
    "linspace": (_count, lambda a, b, n: _round(np.linspace(a, b, n))),
    "geomspace": (_count, lambda a, b, n: _round(np.geomspace(a, b, n))),
    "range": (_range_count, lambda *args: list(range(*args))),
}
"""Grid generators: name → (number of values, values), both of the TOML arguments."""

_DISTRIBUTIONS: dict[str, Callable[[Any], Distribution]] = {
    "uniform": lambda a: Uniform(*a), "loguniform": lambda a: LogUniform(*a),
    "integers": lambda a: Integers(*a), "choice": lambda a: Choice(tuple(a))}


def _one(spec: Any, kinds: Mapping[str, Any], where: str) -> tuple[str, Any]:
    if not (isinstance(spec, dict) and len(spec) == 1 and next(iter(spec)) in kinds):
        raise ParameterError(f"{where} must be {{ {' | '.join(kinds)} = [...] }}, got {spec!r}")
    return next(iter(spec.items()))


def _grid_values(spec: Any, where: str, limit: int) -> list[Any]:
    """The values of a grid entry: a list, or a generator refused above ``limit`` values
    before it allocates them."""
    if isinstance(spec, list):
        return spec
    kind, args = _one(spec, _SPACES, where)
    count, generate = _SPACES[kind]
    n = _apply(count, kind, args, where)
    if n > limit:
        raise ParameterError(f"{where}: {kind} = {args!r} gives {n:,} values, more than "
                             f"max_points = {limit:,}: use fewer, or {_RAISE}")
    return _apply(generate, kind, args, where)


def _apply(function: Callable[..., Any], kind: str, args: Any, where: str) -> Any:
    """``function(*args)`` of a grid generator, its errors as a ParameterError."""
    try:
        return function(*args)
    except (TypeError, ValueError, OverflowError) as err:
        raise ParameterError(f"{where}: {kind} = {args!r}: {err}") from None


def _distribution(spec: Any, where: str) -> Distribution:
    kind, args = _one(spec, _DISTRIBUTIONS, where)
    try:
        return _DISTRIBUTIONS[kind](args)
    except (TypeError, ValueError) as err:
        raise ParameterError(f"{where}: {kind} = {args!r}: {err}") from None


def _sweep(spec: Mapping[str, Any], number: int, limit: int) -> Sweep:
    where = f"[[sweep]] {number}"
    _keys(spec, {"name", "grid", "random", "samples", "random_seed"}, where)
    name = spec.get("name", f"sweep{number}")
    grid = {k: _grid_values(v, f"sweep {name!r} grid {k!r}", limit)
            for k, v in spec.get("grid", {}).items()}
    random = {k: _distribution(v, f"sweep {name!r} random {k!r}")
              for k, v in spec.get("random", {}).items()}
    return Sweep(name, grid, random, spec.get("samples", 0), spec.get("random_seed", 0))


def _base_file(path: Path) -> Scenario:
    """The scenario of a ``Scenario.to_dict()`` JSON file.

    Raises
    ------
    ParameterError
        Naming the file, if it is not JSON or not a scenario.
    """
    try:
        data = json.loads(read_input(path, JSON))
    except json.JSONDecodeError as err:
        raise ParameterError(f"[base] file {path} is not JSON ({err.msg} at line {err.lineno} "
                             f"column {err.colno}): give a Scenario.to_dict() JSON file") from None
    except (UnicodeDecodeError, RecursionError) as err:
        raise ParameterError(f"[base] file {path} is not JSON text ({type(err).__name__}): "
                             "give a Scenario.to_dict() JSON file") from None
    try:
        return Scenario.from_dict(data)
    except (TypeError, ValueError) as err:            # ParameterError is a ValueError
        raise ParameterError(f"[base] file {path} is not a scenario: {err}") from None


def _base(spec: Mapping[str, Any], folder: Path) -> Scenario:
    options = dict(spec)
    overrides = options.pop("set", {})
    if "file" in options:
        _keys(options, {"file"}, "[base] with a file")
        base = _base_file(folder / options["file"])
    elif "scenario" in options:
        name = options.pop("scenario")
        if name not in NAMED_SCENARIOS:
            raise ParameterError(f"[base]: unknown scenario {name!r}; known: "
                                 f"{sorted(NAMED_SCENARIOS)}")
        base = checked_call(NAMED_SCENARIOS[name], options, "[base]")
    else:
        raise ParameterError("[base] needs 'scenario' (a named scenario) or 'file'")
    return set_parameters(base, overrides)


def load_study(path: str | Path, max_points: int | None = None) -> Study:
    """Read a study from a TOML file (format in the module docstring).

    Parameters
    ----------
    path : the TOML file.
    max_points : limit on the number of points; None for the file's ``max_points`` (default
        :data:`MAX_POINTS`).

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ParameterError
        For a malformed file, unknown keys or parameters, refused values, or a grid generator
        giving more than ``max_points`` values.
    """
    path = Path(path)
    data = read_toml(path)
    _keys(data, {"name", "base", "plot", "sweep", "max_points"}, str(path))
    _keys(data.get("plot", {}), {"metrics"}, "[plot]")
    if "base" not in data:
        raise ParameterError(f"{path}: no [base] table")
    limit = _check_limit(data.get("max_points", MAX_POINTS) if max_points is None
                         else max_points)
    sweeps = tuple(_sweep(s, i + 1, limit) for i, s in enumerate(data.get("sweep", [])))
    plot = data.get("plot", {})
    return Study(base=_base(data["base"], path.parent), sweeps=sweeps,
                 name=data.get("name", path.stem), max_points=limit,
                 **({"metrics": tuple(plot["metrics"])} if "metrics" in plot else {}))
