"""The outputs of a tuning study: the chosen trial as ``best.toml``, ``pareto.png``,
``importance.png`` and ``trials.csv``.

**The selection rule** (:func:`choose_trial`; also in ``best.toml``'s header): among the
feasible Pareto-optimal trials (complete, every constraint met, no other feasible trial at least
as good in every objective and better in one), keep those no worse than the base trial in any
objective (when the base trial is feasible; it is itself kept unless another dominates it), and
choose the one with the smallest sum of its objectives, each scaled to [0, 1] over the kept
trials (best 0, worst 1): the equal-weight compromise. Ties go to the earlier trial.

Every file is written atomically (:class:`~hybrid_impedance.model.files.atomic_write`), the
data first: ``trials.csv`` after every finished trial and at the end, then ``best.toml``, then
the plots; a plot that fails is reported and never costs the data. Names reach the plots as
text, drawn literally (no mathtext: a ``$`` is a dollar sign).

``best.toml`` is a scenario file
(:mod:`~hybrid_impedance.experiments.tune.scenario_file`): the base's catalogue call and settings,
the chosen trial's parameters, and the seed and payload of the run that set that trial's value
of the first objective (its worst run, with the default quantile), so ``hybrid-impedance run
best.toml`` reproduces that run's figures.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ...analysis import metrics
from ...model.errors import one_line
from ...model.files import atomic_write
from ...plant.run_info import ran_on
from .scenario_file import write_scenario_file
from .trial import run_settings
from .tuning_file import RunSpec, TuningFile

__all__ = ["RULE", "Written", "choose_trial", "engines_of", "pareto_front", "write_outputs",
           "write_trials_csv"]

RULE = ("among the feasible Pareto-optimal trials no worse than the base trial in any objective "
        "(all feasible Pareto-optimal trials when the base is infeasible or pruned), the one "
        "with the smallest sum of its objectives each scaled to [0, 1] over those trials")
"""The selection rule of ``best.toml``, in one sentence."""


def _feasible(trial: Any) -> bool:
    from optuna.trial import TrialState

    return trial.state == TrialState.COMPLETE and all(c <= 0 for c in trial.constraints.values())


def _costs(trials: Sequence[Any], file: TuningFile) -> np.ndarray:
    """(trials, objectives) values, each signed so that lower is better."""
    sign = np.array([1.0 if o.direction == "minimize" else -1.0 for o in file.objectives])
    return np.array([t.values for t in trials], dtype=float).reshape(len(trials),
                                                                     len(sign)) * sign


def pareto_front(trials: Sequence[Any], file: TuningFile) -> list[Any]:
    """The non-dominated trials of ``trials`` (all complete)."""
    costs = _costs(trials, file)
    return [t for i, t in enumerate(trials)
            if not np.any(np.all(costs <= costs[i], axis=1) & np.any(costs < costs[i], axis=1))]


def choose_trial(study: Any, file: TuningFile) -> Any | None:
    """The trial :data:`RULE` chooses, or None if no trial is feasible."""
    trials = study.get_trials(deepcopy=False)
    front = pareto_front([t for t in trials if _feasible(t)], file)
    if not front:
        return None
    base = next((t for t in trials if t.user_attrs.get("base") and _feasible(t)), None)
    kept = front
    if base is not None:
        reference = _costs([base], file)[0]
        kept = [t for t, c in zip(front, _costs(front, file), strict=True)
                if np.all(c <= reference)] or front
    costs = _costs(kept, file)
    low, high = costs.min(axis=0), costs.max(axis=0)
    span = np.where(high > low, high - low, 1.0)
    with np.errstate(invalid="ignore"):
        scaled = np.where(np.isfinite(costs), (costs - low) / span, 1.0)
    return kept[int(np.argmin(scaled.sum(axis=1)))]


def _defining_run(trial: Any) -> RunSpec:
    """The run of ``trial`` whose first objective is the trial's value (its worst run)."""
    runs = trial.user_attrs["runs"]
    index = int(np.argmin([abs(r["values"][0] - trial.values[0]) for r in runs]))
    return RunSpec(runs[index]["seed"], runs[index]["payload"])


def _best_toml(study: Any, file: TuningFile, trial: Any, folder: Path) -> Path:
    run = _defining_run(trial)
    spec = replace(file.base, settings={**file.base.settings, **run_settings(trial.params, run)})
    runs = trial.user_attrs["runs"]
    figures = ", ".join(f"{o.figure} = {v:.6g}" for o, v in zip(file.objectives, trial.values,
                                                                 strict=True))
    header = "\n".join([
        f"best.toml of the tuning study {file.name!r}: trial {trial.number} of "
        f"{sum(t.state.is_finished() for t in study.get_trials(deepcopy=False))}",
        f"chosen {RULE}.",
        f"Its figures over its {len(runs)} runs (quantile {file.robust.quantile:g} towards the "
        f"bad side): {figures}.",
        f"This scenario is its run with seed {run.seed} and payload {run.payload:g} kg, the one "
        f"that set {file.objectives[0].figure}.",
        "Run it with: hybrid-impedance run best.toml --out DIR"])
    return write_scenario_file(folder / "best.toml", spec, header)


def _scatter(ax: Any, trials: dict[str, list[Any]], i: int, j: int, file: TuningFile) -> None:
    styles = {"infeasible": dict(marker="x", color="tab:red", alpha=0.5, s=18),
              "feasible": dict(marker="o", color="0.6", s=18),
              "Pareto front": dict(marker="o", color="tab:blue", s=28),
              "base": dict(marker="s", color="black", s=50, facecolors="none"),
              "best.toml": dict(marker="*", color="tab:orange", s=160)}
    for label, group in trials.items():
        if group:
            ax.scatter([t.values[i] for t in group], [t.values[j] for t in group],
                       label=label, **styles[label])
    ax.set_xlabel(metrics.label(file.objectives[i].figure), parse_math=False)
    ax.set_ylabel(metrics.label(file.objectives[j].figure), parse_math=False)
    for k, axis in ((i, "x"), (j, "y")):            # a wide positive range: a log axis
        values = np.array([t.values[k] for group in trials.values() for t in group])
        finite = values[np.isfinite(values)]
        if finite.size and finite.min() > 0 and finite.max() > 30 * finite.min():
            (ax.set_xscale if axis == "x" else ax.set_yscale)("log")
    ax.grid(alpha=0.3, which="both")


def _pareto_png(study: Any, file: TuningFile, chosen: Any | None, folder: Path) -> Path:
    from optuna.trial import TrialState

    complete = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    feasible = [t for t in complete if _feasible(t)]
    front = pareto_front(feasible, file)
    groups = {"infeasible": [t for t in complete if not _feasible(t)],
              "feasible": [t for t in feasible if t not in front], "Pareto front": front,
              "base": [t for t in complete if t.user_attrs.get("base")],
              "best.toml": [chosen] if chosen is not None else []}
    m = len(file.objectives)
    pairs = [(i, j) for i in range(m) for j in range(i + 1, m)]
    fig = Figure(figsize=(5.0 * max(len(pairs), 1), 4.2), layout="constrained")
    axes = fig.subplots(1, max(len(pairs), 1), squeeze=False)[0]
    if not pairs:                                   # one objective: its value per trial
        ax = axes[0]
        for label, group in groups.items():
            if group:
                ax.scatter([t.number for t in group], [t.values[0] for t in group], label=label)
        ax.set_xlabel("trial")
        ax.set_ylabel(metrics.label(file.objectives[0].figure), parse_math=False)
    for ax, (i, j) in zip(axes, pairs, strict=False):
        _scatter(ax, groups, i, j, file)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{file.name}: {len(complete)} complete trials, {len(front)} on the feasible "
                 "Pareto front", parse_math=False)
    return _save(fig, folder / "pareto.png")


def _target(index: int, sign: float) -> Callable[[Any], float]:
    """Objective ``index`` of a trial, signed so that lower is better."""
    return lambda trial: sign * float(trial.values[index])


def _importance_png(study: Any, file: TuningFile, folder: Path) -> Path:
    import optuna

    fig = Figure(figsize=(6.5, 1.0 + 0.45 * len(file.space.parameters) * len(file.objectives)),
                 layout="constrained")
    ax = fig.subplots()
    names = list(file.space.names)
    notes = []
    height = 0.8 / len(file.objectives)
    for i, objective in enumerate(file.objectives):
        sign = 1.0 if objective.direction == "minimize" else -1.0
        try:
            with warnings.catch_warnings():     # few trials: "importances will be equal"
                warnings.simplefilter("ignore", UserWarning)
                scores = optuna.importance.get_param_importances(
                    study, target=_target(i, sign), params=names)
        except (RuntimeError, ValueError) as err:
            notes.append(f"{objective.figure}: {' '.join(str(err).split())[:80]}")
            continue
        ax.barh(np.arange(len(names)) + i * height, [scores.get(n, 0.0) for n in names],
                height, label=objective.figure)
    ax.set_yticks(np.arange(len(names)) + 0.4 - height / 2, names, fontsize=8,
                  parse_math=False)
    ax.set_xlabel("importance (Optuna's PED-ANOVA, normalised per objective)")
    ax.invert_yaxis()
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    if notes:
        ax.set_title("not computed: " + "; ".join(notes), fontsize=7, parse_math=False)
    return _save(fig, folder / "importance.png")


def _save(fig: Figure, path: Path) -> Path:
    """``fig`` as the PNG ``path``, written atomically."""
    with atomic_write(path) as handle:
        fig.savefig(handle, format="png", dpi=110)
    return path


def _trials_csv(study: Any, file: TuningFile, chosen: Any | None, folder: Path) -> Path:
    from optuna.trial import TrialState

    trials = study.get_trials(deepcopy=False)
    complete = [t for t in trials if _feasible(t)]
    front = {t.number for t in pareto_front(complete, file)}
    rows = []
    for t in trials:
        constraints = t.constraints
        row: dict[str, Any] = {"trial": t.number, "state": t.state.name.lower(),
                               "base": bool(t.user_attrs.get("base")), **t.params}
        for k, o in enumerate(file.objectives):
            row[o.figure] = t.values[k] if t.state == TrialState.COMPLETE else math.nan
        for name in file.constraints.names:
            row[f"constraint_{name}"] = (constraints.get(name, math.nan)
                                         if t.state == TrialState.COMPLETE else math.nan)
        row.update(feasible=_feasible(t), pareto=t.number in front,
                   chosen=chosen is not None and t.number == chosen.number,
                   runs=len(t.user_attrs.get("runs", [])),
                   engines=engines_of(t),
                   wall_time=t.user_attrs.get("wall_time", math.nan),
                   message=t.user_attrs.get("message", ""))
        rows.append(row)
    path = folder / "trials.csv"
    with atomic_write(path) as handle:
        handle.write(pd.DataFrame(rows).to_csv(index=False).encode())
    return path


def engines_of(trial: Any) -> str:
    """What ran the runs of ``trial`` (a frozen Optuna trial), e.g. ``compiled (python law)``:
    each run's engine and, where the run recorded it, how the compiled engine ran the
    controller; "" for a trial without runs."""
    return ", ".join(sorted({ran_on(run["engine"], run.get("engine_path"))
                             for run in trial.user_attrs.get("runs", [])}))


def write_trials_csv(study: Any, file: TuningFile, folder: Path) -> Path:
    """Write ``trials.csv`` of the study as it is now (the tuner calls it after every finished
    trial, so a later failure never loses it)."""
    return _trials_csv(study, file, choose_trial(study, file), folder)


@dataclass(frozen=True)
class Written:
    """What :func:`write_outputs` wrote.

    Attributes
    ----------
    files : the files written. chosen : the number of the trial in ``best.toml`` (None: no
    feasible trial). problems : one line per output that could not be written (a plot).
    """

    files: tuple[Path, ...]
    chosen: int | None
    problems: tuple[str, ...] = ()


def write_outputs(study: Any, file: TuningFile, folder: Path) -> Written:
    """Write ``trials.csv``, ``best.toml`` (when a trial is feasible), then ``pareto.png`` and
    ``importance.png`` into ``folder``, each atomically; a plot that fails is reported in
    :attr:`Written.problems`, after the data are written."""
    chosen = choose_trial(study, file)
    files = [_trials_csv(study, file, chosen, folder)]
    if chosen is not None:
        files.append(_best_toml(study, file, chosen, folder))
    problems = []
    plots: dict[str, Callable[[], Path]] = {
        "pareto.png": lambda: _pareto_png(study, file, chosen, folder),
        "importance.png": lambda: _importance_png(study, file, folder)}
    for name, draw in plots.items():
        try:
            files.append(draw())
        except Exception as err:      # a plot is a view of the data written above
            problems.append(f"{folder / name} not written: {type(err).__name__}: "
                            f"{one_line(err)}")
    return Written(tuple(files), None if chosen is None else chosen.number, tuple(problems))
