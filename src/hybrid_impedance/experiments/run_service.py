"""The run service: one function that runs a set of scenarios and returns what they gave.

:func:`run_scenarios` runs each scenario on its engine (every scenario is checked against its
engine before the first one runs), reports progress, and records a divergence instead of
raising it. Each :class:`Run` holds the in-process scenario, its result (up to the
divergence) and its figures (:func:`~hybrid_impedance.analysis.metrics.summary`, computed once
from the scenario's own controller parameters); a :class:`Comparison` holds the runs by name.

:func:`run_pair` runs a variable / constant pair (:class:`PairSpec`, and the literal variable
law of a contact-aware pair) and gives the figures of its ``metrics.json``
(:class:`PairFigures`, which also reads the files earlier versions wrote);
:func:`thesis_pair` and :func:`wall_pair` are the pairs of ``hybrid-impedance run``, with the
catalogue's defaults (:func:`~hybrid_impedance.experiments.scenarios.thesis`,
:func:`~hybrid_impedance.experiments.scenarios.wall`) for every option not given.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from ..analysis import metrics
from ..analysis.metrics import Figures
from ..model.errors import ParameterError
from ..model.robot import cached_loads
from ..model.serialization import check_bounds, read_value
from ..plant.simulation import ProgressCallback, SimulationDiverged, SimulationResult
from . import scenarios
from .engines import choose, execute
from .scenario import Scenario

__all__ = ["Comparison", "Divergence", "LITERAL", "PAIR", "Pair", "PairFigures", "PairSpec",
           "Run", "run_pair", "run_scenarios", "thesis_pair", "wall_pair"]

PAIR = ("variable", "constant")
"""The two runs of a pair: the variable (or contact-aware) c_2 and the constant c_2."""

LITERAL = "literal_variable"
"""The name of the seed's literal variable law in a contact-aware pair (and its key in
``metrics.json``)."""


@dataclass(frozen=True, slots=True)
class Divergence:
    """When (``time``, s) and why (``reason``) a run diverged."""

    time: float
    reason: str

    def __str__(self) -> str:
        return f"at t = {self.time:.4f} s: {self.reason}"


@dataclass(frozen=True, slots=True, eq=False)
class Run:
    """One scenario's run.

    Attributes
    ----------
    name : the scenario's key in its set.
    scenario : the scenario that ran (the in-process object, with its controller).
    result : the whole run, or the samples up to the divergence.
    figures : :func:`~hybrid_impedance.analysis.metrics.summary` of ``result``.
    diverged : None, or when and why the run diverged.
    """

    name: str
    scenario: Scenario
    result: SimulationResult
    figures: Figures
    diverged: Divergence | None = None

    @property
    def status(self) -> str:
        """``"ok"``, or ``"diverged at t = ... s: reason"``."""
        return "ok" if self.diverged is None else f"diverged {self.diverged}"


@dataclass(frozen=True, slots=True, eq=False)
class Comparison(Mapping[str, Run]):
    """The runs of a set of scenarios, by name, in the order they ran (a mapping name → run)."""

    runs: Mapping[str, Run]

    def __getitem__(self, name: str) -> Run:
        return self.runs[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.runs)

    def __len__(self) -> int:
        return len(self.runs)

    @property
    def figures(self) -> dict[str, Figures]:
        """Each run's figures, by name."""
        return {name: run.figures for name, run in self.runs.items()}

    @property
    def divergences(self) -> dict[str, Divergence]:
        """When and why each run that diverged did, by name."""
        return {name: run.diverged for name, run in self.runs.items()
                if run.diverged is not None}


def run_scenarios(scenarios: Mapping[str, Scenario], engine: str = "python", *,
                  engines: Mapping[str, str] | None = None,
                  progress: Callable[[str], ProgressCallback | None] | None = None,
                  memory_limit: int | str | None = None,
                  report: Callable[[Run], None] | None = None) -> Comparison:
    """Run every scenario in order; a divergence is recorded in its :class:`Run`, not raised.

    Parameters
    ----------
    scenarios
        ``{name: scenario}``; a comparison is fair when they differ in one field only (see
        :func:`~hybrid_impedance.experiments.compare.vary_controller`).
    engine
        What runs each scenario ("python", "compiled", "auto", ...; see
        :mod:`~hybrid_impedance.experiments.engines`); the one that ran is in each result's
        metadata. Every scenario is checked against its engine before the first one runs.
    engines
        ``{name: engine}`` for scenarios that run on another engine than ``engine``.
    progress
        ``progress(name)`` gives the progress callback of each run (t, duration in s), or None.
    memory_limit
        Bounds each run's log (:mod:`hybrid_impedance.model.resources`).
    report
        Called with each run as soon as it is known (e.g. to print its status).
    """
    chosen = {name: choose(scenario, (engines or {}).get(name, engine))
              for name, scenario in scenarios.items()}
    runs: dict[str, Run] = {}
    with cached_loads():                       # the scenarios' robots built once each
        for name, scenario in scenarios.items():
            watch = None if progress is None else progress(name)
            diverged = None
            try:
                result = execute(scenario, *chosen[name], watch, None, memory_limit)
            except SimulationDiverged as err:
                result, diverged = err.result, Divergence(err.time, err.reason)
            run = Run(name, scenario, result,
                      metrics.summary(result, params=scenario.controller), diverged)
            runs[name] = run
            if report is not None:
                report(run)
    return Comparison(runs)


# ---------------------------------------------------------------------- pairs
@dataclass(frozen=True, slots=True, eq=False)
class PairFigures:
    """The figures of a variable / constant pair: the content of ``metrics.json``.

    Attributes
    ----------
    variable, constant : each run's :class:`~hybrid_impedance.analysis.metrics.Figures`.
    impact_ratio_z : variable / constant peak z impact force (None without contact).
    diverged : ``{kind: "at t = ... s: reason"}`` of the runs that diverged.
    scenario : the options of the pair (duration, seed, ...), None for a scenario file's.
    literal_variable : the figures of the seed's literal variable law (a contact-aware pair).
    impact_ratio_z_literal : literal variable / constant peak z impact force.
    elbow_branch : the elbow branch at the end of each run (the thesis pair), written with
        its figures.
    task_axes : the task axes of each run (the wall pair), written with its figures.
    """

    variable: Figures
    constant: Figures
    impact_ratio_z: float | None
    diverged: Mapping[str, str] = field(default_factory=dict)
    scenario: Mapping[str, Any] | None = None
    literal_variable: Figures | None = None
    impact_ratio_z_literal: float | None = None
    elbow_branch: Mapping[str, str] | None = None
    task_axes: Mapping[str, tuple[str, ...]] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON data of ``metrics.json``."""
        out: dict[str, Any] = {kind: {**getattr(self, kind).to_dict(), **self._entries(kind)}
                               for kind in PAIR}
        out["impact_ratio_z"] = self.impact_ratio_z
        if self.diverged:
            out["diverged"] = dict(self.diverged)
        if self.scenario is not None:
            out["scenario"] = dict(self.scenario)
        if self.literal_variable is not None:
            out[LITERAL] = self.literal_variable.to_dict()
            out["impact_ratio_z_literal"] = self.impact_ratio_z_literal
        return out

    def _entries(self, kind: str) -> dict[str, Any]:
        """What ``metrics.json`` writes next to the figures of ``kind``."""
        out: dict[str, Any] = {}
        if self.elbow_branch is not None:
            out["elbow_branch"] = self.elbow_branch[kind]
        if self.task_axes is not None:
            out["task_axes"] = list(self.task_axes[kind])
        return out

    @classmethod
    def from_dict(cls, data: Any, where: str = "metrics") -> PairFigures:
        """The figures of a ``metrics.json`` (:meth:`to_dict`, or an earlier version's), read
        strictly (:meth:`~hybrid_impedance.analysis.metrics.Figures.from_dict`).

        Raises
        ------
        ParameterError
            In one line naming the entry by its dotted path from ``where``.
        """
        check_bounds(data, where)
        if not isinstance(data, dict):
            raise ParameterError(f"{where} must be a table (metrics.json), got {data!r:.80}")
        known = {*PAIR, "impact_ratio_z", "diverged", "scenario", LITERAL,
                 "impact_ratio_z_literal"}
        unknown = sorted(set(data) - known)
        missing = [key for key in (*PAIR, "impact_ratio_z") if key not in data]
        if unknown or missing:
            raise ParameterError(f"{where} has " + (f"no entries {unknown}" if unknown else
                                 f"no {', '.join(missing)}") + f"; known: {sorted(known)}")
        if (LITERAL in data) != ("impact_ratio_z_literal" in data):
            raise ParameterError(f"{where} must give {LITERAL} and impact_ratio_z_literal "
                                 "together")
        tables = {kind: _table(data[kind], f"{where}.{kind}") for kind in PAIR}
        entries = {name: _entry(tables, name, hint, where)
                   for name, hint in (("elbow_branch", str), ("task_axes", tuple[str, ...]))}
        diverged = data.get("diverged", {})
        if not isinstance(diverged, dict) or set(diverged) - {*PAIR, LITERAL}:
            raise ParameterError(f"{where}.diverged must be a table of {PAIR} or {LITERAL} "
                                 f"to when and why it diverged, got {diverged!r:.80}")
        scenario = data.get("scenario")
        if scenario is not None and not isinstance(scenario, dict):
            raise ParameterError(f"{where}.scenario must be a table, got {scenario!r:.80}")
        return cls(
            Figures.from_dict(tables["variable"], f"{where}.variable"),
            Figures.from_dict(tables["constant"], f"{where}.constant"),
            read_value(float | None, data["impact_ratio_z"], f"{where}.impact_ratio_z"),
            {kind: read_value(str, why, f"{where}.diverged.{kind}")
             for kind, why in diverged.items()},
            scenario,
            None if LITERAL not in data else Figures.from_dict(data[LITERAL],
                                                               f"{where}.{LITERAL}"),
            read_value(float | None, data.get("impact_ratio_z_literal"),
                       f"{where}.impact_ratio_z_literal"),
            **entries)


def _table(value: Any, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ParameterError(f"{where} must be a table of figures, got {value!r:.80}")
    return dict(value)


def _entry(tables: dict[str, dict[str, Any]], name: str, hint: Any,
           where: str) -> dict[str, Any] | None:
    """The entry ``name`` that ``metrics.json`` writes next to both runs' figures (taken out
    of ``tables``), by kind; None where neither has it."""
    given = [kind for kind in PAIR if name in tables[kind]]
    if not given:
        return None
    if len(given) != len(PAIR):
        absent = next(kind for kind in PAIR if kind not in given)
        raise ParameterError(f"{where}.{absent} has no {name} (the other run has one)")
    return {kind: read_value(hint, tables[kind].pop(name), f"{where}.{kind}.{name}")
            for kind in PAIR}


@dataclass(frozen=True, slots=True, eq=False)
class PairSpec:
    """What :func:`run_pair` runs and records.

    Attributes
    ----------
    scenarios : the pair, ``{"variable": ..., "constant": ...}``.
    literal : the seed's literal variable law, run too for a contact-aware pair (else None).
    options : the pair's options, written as ``scenario`` in ``metrics.json`` (None: not
        written).
    elbow_branch : record each run's elbow branch (the COOL arm).
    task_axes : record each run's task axes.
    """

    scenarios: Mapping[str, Scenario]
    literal: Scenario | None = None
    options: Mapping[str, Any] | None = None
    elbow_branch: bool = False
    task_axes: bool = False

    def __post_init__(self) -> None:
        if tuple(self.scenarios) != PAIR:
            raise ParameterError(f"a pair is the scenarios {PAIR}, got {tuple(self.scenarios)}")
        object.__setattr__(self, "scenarios", MappingProxyType(dict(self.scenarios)))

    def all(self) -> dict[str, Scenario]:
        """The scenarios to run, by kind (the literal law's last)."""
        return {**self.scenarios, **({} if self.literal is None else {LITERAL: self.literal})}


@dataclass(frozen=True, slots=True, eq=False)
class Pair:
    """A pair's runs (:class:`Comparison`: "variable", "constant" and, for a contact-aware
    pair, :data:`LITERAL`) and its figures (:class:`PairFigures`, ``metrics.json``)."""

    runs: Comparison
    figures: PairFigures

    @property
    def divergences(self) -> dict[str, Divergence]:
        """When and why each run that diverged did, by kind."""
        return self.runs.divergences


def run_pair(spec: PairSpec, engine: str = "python", *,
             progress: Callable[[str], ProgressCallback | None] | None = None,
             memory_limit: int | str | None = None,
             report: Callable[[Run], None] | None = None) -> Pair:
    """Run the pair of ``spec`` (and its literal law) with :func:`run_scenarios` (whose
    parameters these are) and compute its figures, each once."""
    runs = run_scenarios(spec.all(), engine, progress=progress, memory_limit=memory_limit,
                         report=report)
    figures = runs.figures
    literal = figures.get(LITERAL)
    return Pair(runs, PairFigures(
        figures["variable"], figures["constant"],
        metrics.impact_ratio(figures["variable"], figures["constant"]),
        {kind: str(why) for kind, why in runs.divergences.items()},
        spec.options, literal,
        None if literal is None else metrics.impact_ratio(literal, figures["constant"]),
        {kind: scenarios.elbow_branch(runs[kind].result.q[-1]) for kind in PAIR}
        if spec.elbow_branch else None,
        {kind: tuple(runs[kind].result.task_axes) for kind in PAIR}
        if spec.task_axes else None))


def thesis_pair(duration: float | None = None, blend: float | None = None,
                seed: int | None = None, contact_aware: bool = False) -> PairSpec:
    """The thesis pair (:func:`~hybrid_impedance.experiments.scenarios.thesis`, whose
    defaults every option left None takes): the variable (or, with ``contact_aware``, the
    contact-aware) and the constant c_2, and for a contact-aware pair the literal variable
    law."""
    options = scenarios.defaults(scenarios.thesis,
                                 {"duration": duration, "blend": blend, "seed": seed})

    return _pair(lambda variable, aware: scenarios.thesis(variable, contact_aware=aware,
                                                          **options),
                 contact_aware, options, elbow_branch=True)


def wall_pair(robot: str | None = None, duration: float | None = None,
              seed: int | None = None, payload: float | None = None,
              ee_frame: str | None = None, locked_joints: tuple[str, ...] | str | None = None,
              pose: bool = False, contact_aware: bool = False) -> PairSpec:
    """The wall pair (:func:`~hybrid_impedance.experiments.scenarios.wall`, whose defaults
    every option left None takes), as :func:`thesis_pair`."""
    options = scenarios.defaults(scenarios.wall, {"robot": robot, "duration": duration,
                                                  "seed": seed, "payload": payload})
    frame = scenarios.defaults(scenarios.wall,
                               {"ee_frame": ee_frame, "locked_joints": locked_joints})

    with cached_loads():                       # each wall() loads the arm: once for all
        return _pair(lambda variable, aware: scenarios.wall(
            variable_c2=variable, contact_aware=aware, pose=pose, **options, **frame),
            contact_aware, {**options, "pose": pose}, task_axes=True)


def _pair(scenario: Callable[[bool, bool], Scenario], contact_aware: bool,
          options: Mapping[str, Any], **record: bool) -> PairSpec:
    """The pair of ``scenario(variable_c2, contact_aware)``: the variable (or contact-aware)
    and the constant c_2, and for a contact-aware pair the literal variable law; ``options``
    with ``contact_aware`` as the pair records them."""
    return PairSpec({"variable": scenario(True, contact_aware), "constant": scenario(False, False)},
                    scenario(True, False) if contact_aware else None,
                    {**options, **({"contact_aware": True} if contact_aware else {})}, **record)
