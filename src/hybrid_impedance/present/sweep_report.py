"""Summaries of a study's results: mean ± std tables and one plot per swept parameter.

For each sweep, each metric of the study and each *axis* parameter of the sweep (numeric, not a
seed, with at least two values) there is one panel: the metric against that parameter, one line
per combination of the sweep's *categorical* parameters (true/false or text, e.g.
``variable_c2``), each point the mean ± standard deviation over the runs with that value: over
the seeds and any other parameter of the sweep. Runs that did not finish with status ``"ok"`` are
left out of the mean and counted in ``failed``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..experiments.sweep.study_file import Study
from ..model.files import atomic_write
from ..plant.run_info import ran_on

__all__ = ["SEEDS", "Panel", "aggregate", "axis_label", "engines_line", "format_summary", "panels",
           "plot", "summary", "unit", "write_report"]

SEEDS = frozenset({"seed", "simulation.seed"})
"""Parameters averaged over rather than plotted against."""


@dataclass(frozen=True)
class Panel:
    """``metric`` against ``parameter`` in ``sweep``, one line per value of ``groups``."""

    sweep: str
    parameter: str
    metric: str
    groups: tuple[str, ...]


def _numeric(values: pd.Series) -> bool:
    return all(isinstance(v, (int, float, np.integer, np.floating))
               and not isinstance(v, (bool, np.bool_)) for v in values)


def panels(study: Study, table: pd.DataFrame) -> list[Panel]:
    """The panels of the study's results (see the module docstring)."""
    out = []
    for sweep in study.sweeps:
        rows = table[table["sweep"] == sweep.name]
        kinds = {p: _numeric(rows[p]) for p in sweep.parameters if p not in SEEDS}
        groups = tuple(p for p in sweep.parameters
                       if p not in SEEDS and not kinds[p] and rows[p].map(repr).nunique() > 1)
        axes = [p for p, numeric in kinds.items() if numeric and rows[p].nunique() > 1]
        out += [Panel(sweep.name, p, m, groups) for p in axes for m in study.metrics]
    return out


def _label(groups: Sequence[str], values: Sequence) -> str:
    return ", ".join(f"{g} = {v}" for g, v in zip(groups, values, strict=True)) or "all"


def aggregate(table: pd.DataFrame, panel: Panel) -> pd.DataFrame:
    """Columns ``value`` (of the parameter), ``group`` (label), ``n`` (runs averaged),
    ``failed``, ``mean`` and ``std`` (of the metric, sample standard deviation)."""
    rows = table[table["sweep"] == panel.sweep]
    metric = (pd.to_numeric(rows[panel.metric], errors="coerce") if panel.metric in rows
              else pd.Series(np.nan, index=rows.index))
    frame = pd.DataFrame({"value": rows[panel.parameter],
                          "group": [_label(panel.groups, v) for v in
                                    rows[list(panel.groups)].itertuples(index=False)],
                          "metric": metric.where(rows["status"] == "ok"),
                          "failed": rows["status"] != "ok"})
    return (frame.groupby(["group", "value"], sort=True)
            .agg(n=("metric", "count"), failed=("failed", "sum"), mean=("metric", "mean"),
                 std=("metric", "std"))
            .reset_index())


def summary(study: Study, table: pd.DataFrame) -> pd.DataFrame:
    """Every panel's :func:`aggregate`, stacked, with columns ``sweep``, ``metric`` and
    ``parameter`` first."""
    parts = [aggregate(table, p).assign(sweep=p.sweep, metric=p.metric, parameter=p.parameter)
             for p in panels(study, table)]
    if not parts:
        return pd.DataFrame(columns=["sweep", "metric", "parameter", "value", "group", "n",
                                     "failed", "mean", "std"])
    frame = pd.concat(parts, ignore_index=True)
    return frame[["sweep", "metric", "parameter", "value", "group", "n", "failed", "mean",
                  "std"]]


def engines_line(table: pd.DataFrame) -> str:
    """What ran the sweep's points, e.g. ``ran on: compiled (python law) 12 points``: each
    point's engine and how the compiled engine ran the controller (:func:`ran_on`)."""
    ran = [ran_on(engine, path if isinstance(path, str) else None)
           for engine, path in zip(table["engine"], table["engine_path"], strict=True)]
    counts = pd.Series(ran, dtype=object).value_counts(sort=False).sort_index()
    return "ran on: " + ", ".join(f"{name} {n} point{'s' if n != 1 else ''}"
                                  for name, n in counts.items())


def plot(panel: Panel, data: pd.DataFrame, title: str = "") -> Figure:
    """Mean ± std of the panel's metric against its parameter, one line per group."""
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for i, (group, part) in enumerate(data.groupby("group", sort=False)):
        line = ax.errorbar(part["value"], part["mean"], yerr=part["std"].fillna(0.0),
                           marker="o", capsize=3, label=group)
        for value, failed in zip(part["value"], part["failed"], strict=True):
            if failed:
                ax.annotate(f"{failed} not ok", (value, 0.03 + 0.05 * i),
                            xycoords=ax.get_xaxis_transform(), ha="center", fontsize=8,
                            color=line.lines[0].get_color())
    values = data["value"].astype(float)
    if (values > 0).all() and values.max() >= 50 * values.min():
        ax.set_xscale("log")
    runs = int(data["n"].max()) if len(data) else 0
    ax.set(xlabel=axis_label(panel.parameter),
           ylabel=f"{axis_label(panel.metric)}, mean ± std of ≤ {runs} runs",
           title=title or f"{panel.sweep}: {panel.metric} vs {panel.parameter}")
    ax.grid(True, alpha=0.3)
    if data["group"].nunique() > 1:
        ax.legend()
    return fig


_UNITS = (  # (words of a name, unit): the first rule with a word in the name wins
    ({"ratio", "fraction", "faces", "branch", "offs", "count", "seed"}, "1"),
    ({"torque", "tau"}, "N·m"),
    ({"stiffness"}, "N/m"),
    ({"damping"}, "N·s/m"),
    ({"force", "hat"}, "N"),
    ({"speed", "velocity"}, "m/s"),
    ({"mass", "payload", "inertia"}, "kg"),
    ({"duration", "time", "dt", "blend", "period", "settle"}, "s"),
    ({"tracking", "error", "rms", "radius", "position", "depth"}, "m"),
    ({"c1", "c2", "eta"}, "1/s"),
)


def unit(name: str) -> str:
    """The SI unit of a swept parameter or metric, from the words of its name (``"1"``: a
    pure number): ``obstacles[0].stiffness`` is N/m, ``peak_impact_force_z`` N,
    ``payload_mass`` kg."""
    words = set(re.sub(r"\[\d+\]", "", name.rsplit(".", 1)[-1]).lower().split("_"))
    return next((u for keys, u in _UNITS if keys & words), "1")


def axis_label(name: str) -> str:
    """``name (unit)`` for a plot axis."""
    return f"{name} ({unit(name)})"


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_")


def write_report(study: Study, table: pd.DataFrame, folder: str | Path,
                 plots: bool = True) -> list[Path]:
    """Write ``summary.csv`` and (with ``plots``) one PNG per panel into ``folder``; returns
    the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "summary.csv"
    with atomic_write(path) as handle:
        summary(study, table).to_csv(handle, index=False)
    written = [path]
    for panel in panels(study, table) if plots else []:
        png = folder / (f"{_slug(panel.sweep)}__{_slug(panel.metric)}_vs_"
                        f"{_slug(panel.parameter)}.png")
        figure = plot(panel, aggregate(table, panel),
                      f"{study.name} / {panel.sweep}: {panel.metric} vs {panel.parameter}")
        with atomic_write(png) as handle:
            figure.savefig(handle, format="png", dpi=120)
        written.append(png)
    return written


def format_summary(frame: pd.DataFrame, digits: int = 2) -> str:
    """:func:`summary` as text: per sweep, metric and parameter, a table of ``mean ± std (n)``
    (``[k not ok]`` appended where runs failed) with the parameter values as rows and the groups
    as columns."""
    blocks = []
    for (sweep, metric, parameter), part in frame.groupby(["sweep", "metric", "parameter"],
                                                          sort=False):
        cells = part.assign(cell=[
            (f"{m:.{digits}f} ± {0.0 if np.isnan(s) else s:.{digits}f} ({n})" if n else "—")
            + (f" [{f} not ok]" if f else "")
            for m, s, n, f in zip(part["mean"], part["std"], part["n"], part["failed"],
                                  strict=True)])
        pivot = cells.pivot(index="value", columns="group", values="cell")
        pivot.index = [f"{v:.6g}" for v in pivot.index]
        pivot.index.name, pivot.columns.name = parameter, None
        blocks.append(f"{sweep}: {metric}, mean ± std (runs)\n{pivot.to_string()}")
    return "\n\n".join(blocks)
