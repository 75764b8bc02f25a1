"""What the explore panel draws: the force and tracking plot and the figures table.

:class:`ForceTrackingPlot` is an SVG of two panels, the interaction force F_e on the
environment (N, per world axis) and the task error (mm or mrad, per task axis), each series
thinned to :data:`POINTS` points (the extremes of each stretch kept,
:func:`~hybrid_impedance.present.plots.thin`), so a redraw costs about the same whatever the
run's length. The explored run is drawn solid, the comparison dashed, and the runs before the
last change of each faintly behind them.

:func:`figures` reads the figures the table shows from a run, in one place
(:func:`~hybrid_impedance.analysis.metrics.summary`); :func:`table_html` lays them out.
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...analysis import metrics
from ...control.base import ControllerParams
from ...plant.result import SimulationResult
from ..plots import AXIS, thin

__all__ = ["POINTS", "Figures", "ForceTrackingPlot", "figures", "nice_ticks", "table_html"]

POINTS = 400
"""Points drawn per line at most."""

COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c")
"""The colour of task or world axis 0, 1, 2 (Matplotlib's first three)."""
FAINT = 0.28
"""Opacity of the runs before the last change."""


@dataclass(frozen=True)
class Figures:
    """The figures of one run the panel's table shows (SI units unless named otherwise).

    Attributes
    ----------
    peak_impact_force_z : the first impact's peak force along z, N.
    peak_impact_force : the first impact's peak force on each obstacle's intended face, N
        (None for one not touched).
    first_contact_time_z : when it began, s (None without contact).
    lift_off_time : time off an obstacle's intended face after touching it, s, per obstacle
        (the bounces: less damping, more of it).
    damping_z : the mean impedance damping B_d along z that the law realised over the run,
        N·s/m (the ``damping_d`` diagnostic; None for a law that does not log it or a task
        without a z axis).
    tracking_rms_free : the free-motion tracking RMS per task axis, m or rad (None on an axis
        without free motion).
    torque_rms : the RMS torque of each joint, N·m.
    """

    peak_impact_force_z: float
    peak_impact_force: dict[str, float | None]
    first_contact_time_z: float | None
    lift_off_time: dict[str, float]
    damping_z: float | None
    tracking_rms_free: list[float | None]
    torque_rms: list[float]


def figures(result: SimulationResult, params: ControllerParams | None = None) -> Figures:
    """The table's figures of ``result`` (the one place that reads the metrics' summary);
    ``params`` are the in-process scenario's controller parameters."""
    summary = metrics.summary(result, params=params)
    damping, axes = result.diagnostics.get("damping_d"), result.task_axes
    return Figures(
        peak_impact_force_z=summary.peak_impact_force_z,
        peak_impact_force={name: entry.peak_impact_force
                           for name, entry in summary.impacts.items()},
        first_contact_time_z=summary.first_contact_time_z,
        lift_off_time=dict(summary.lift_off_time),
        damping_z=None if damping is None or "z" not in axes or not len(damping)
        else float(np.mean(damping[:, axes.index("z")])),
        tracking_rms_free=[None if np.isnan(v) else float(v) for v in summary.tracking_rms_free],
        torque_rms=[float(v) for v in summary.torque_rms])


def _number(value: float | None, scale: float = 1.0, digits: int = 4) -> str:
    return "–" if value is None else f"{value * scale:.{digits}g}"


def _rows(fig: Figures) -> list[tuple[str, str]]:
    """(label with unit, value) of each figure."""
    rows = [("peak impact force F_z (N)", _number(fig.peak_impact_force_z)),
            ("first contact along z (s)", _number(fig.first_contact_time_z)),
            ("mean damping B_d,z (N·s/m)", _number(fig.damping_z))]
    rows += [(f"peak impact force, {name} (N)", _number(value))
             for name, value in fig.peak_impact_force.items()]
    rows += [(f"lift-off time, {name} (s)", _number(value))
             for name, value in fig.lift_off_time.items()]
    rows += [(f"free tracking RMS, axis {i} (mm or mrad)", _number(value, 1e3))
             for i, value in enumerate(fig.tracking_rms_free)]
    rows.append(("largest joint RMS torque (N·m)", _number(max(fig.torque_rms, default=None))))
    return rows


def table_html(columns: Mapping[str, Figures | None]) -> str:
    """An HTML table of the figures, one column per run (``{heading: figures or None}``; None
    is an empty column: a run not made yet, or refused)."""
    present = [f for f in columns.values() if f is not None]
    if not present:
        return "<p>no run yet</p>"
    labels = [label for label, _ in _rows(present[0])]
    cells = {heading: dict(_rows(f)) if f is not None else {}
             for heading, f in columns.items()}
    head = "".join(f"<th style='padding:0 8px'>{html.escape(h)}</th>" for h in columns)
    body = "".join(
        f"<tr><td>{html.escape(label)}</td>" + "".join(
            f"<td style='text-align:right;padding:0 8px'>{cells[h].get(label, '')}</td>"
            for h in columns) + "</tr>" for label in labels)
    return (f"<table class='hi-figures' style='font-size:12px'><tr><th></th>{head}</tr>"
            f"{body}</table>")


def nice_ticks(low: float, high: float, count: int = 5) -> np.ndarray:
    """About ``count`` round tick values (1, 2 or 5 times a power of ten apart) covering
    [low, high]."""
    span = high - low if high > low else max(abs(high), 1.0)
    raw = span / max(count - 1, 1)
    power = 10.0 ** np.floor(np.log10(raw))
    step = power * min(m for m in (1.0, 2.0, 5.0, 10.0) if m * power >= raw)
    return np.arange(np.floor(low / step), np.ceil(high / step) + 0.5) * step


@dataclass
class _Panel:
    """One panel of the plot: its title (with unit), pixel box and data range."""

    title: str
    top: float
    height: float
    low: float = 0.0
    high: float = 1.0


class ForceTrackingPlot:
    """The panel's plot as SVG: F_e and the task error of the explored run and its comparison,
    with the runs before the last change faint.

    The browser draws it; Python only lays out the axes and writes each line's points, a few
    milliseconds (Matplotlib's render and PNG encoding took 0.5–1 s per redraw on the loaded
    2-core machine).

    Parameters
    ----------
    width, height : pixels.
    """

    LEFT, RIGHT, GAP, BOTTOM, TOP = 62.0, 12.0, 30.0, 34.0, 40.0

    def __init__(self, width: int = 640, height: int = 400) -> None:
        self.width, self.height = width, height
        inner = (height - self.TOP - self.BOTTOM - self.GAP) / 2
        self.panels = {"force": _Panel("F_e, force on the environment (N)", self.TOP, inner),
                       "error": _Panel("task error (mm; mrad on rotation or joint axes)",
                                       self.TOP + inner + self.GAP, inner)}

    def svg(self, runs: Mapping[str, SimulationResult | None], labels: Mapping[str, str]
            ) -> str:
        """The plot of ``runs`` by role (``"explored"``, ``"explored before"``,
        ``"comparison"``, ``"comparison before"``; None: not drawn); ``labels`` name the
        explored and comparison runs in the legend."""
        drawn = {role: r for role, r in runs.items() if r is not None and len(r)}
        series = {role: {"force": r.force, "error": 1e3 * r.task_error}
                  for role, r in drawn.items()}
        t_end = max((float(r.t[-1]) for r in drawn.values()), default=1.0) or 1.0
        parts = [f"<svg xmlns='http://www.w3.org/2000/svg' class='hi-plot' width='{self.width}' "
                 f"height='{self.height}' style='background:#fff;font:11px sans-serif'>"]
        for name, panel in self.panels.items():
            values = [v[name][np.isfinite(v[name])] for v in series.values()]
            data = np.concatenate([v.ravel() for v in values]) if values else np.zeros(0)
            low, high = (float(data.min()), float(data.max())) if data.size else (0.0, 1.0)
            ticks = nice_ticks(low, high)
            panel.low, panel.high = float(ticks[0]), float(ticks[-1])
            parts.append(self._frame(panel, ticks, t_end, name == "error"))
            for role in ("explored before", "comparison before", "comparison", "explored"):
                if role in series:
                    parts += self._lines(panel, drawn[role].t, series[role][name], role, t_end)
        parts.append(self._legend(labels))
        parts.append("</svg>")
        return "".join(parts)

    def _x(self, t: np.ndarray | float, t_end: float) -> Any:
        return self.LEFT + (self.width - self.LEFT - self.RIGHT) * np.asarray(t) / t_end

    def _y(self, panel: _Panel, v: np.ndarray | float) -> Any:
        span = panel.high - panel.low or 1.0
        return panel.top + panel.height * (1.0 - (np.asarray(v) - panel.low) / span)

    def _frame(self, panel: _Panel, ticks: np.ndarray, t_end: float, time_axis: bool) -> str:
        right = self.width - self.RIGHT
        out = [f"<text x='{self.LEFT}' y='{panel.top - 6:.1f}'>{html.escape(panel.title)}"
               "</text>",
               f"<rect x='{self.LEFT}' y='{panel.top:.1f}' width='{right - self.LEFT:.1f}' "
               f"height='{panel.height:.1f}' fill='none' stroke='#999'/>"]
        for tick in ticks:
            y = self._y(panel, tick)
            out.append(f"<line x1='{self.LEFT}' x2='{right}' y1='{y:.1f}' y2='{y:.1f}' "
                       f"stroke='#eee'/><text x='{self.LEFT - 4}' y='{y + 4:.1f}' "
                       f"text-anchor='end'>{tick:.4g}</text>")
        if time_axis:
            bottom = panel.top + panel.height
            for tick in nice_ticks(0.0, t_end):
                if tick <= t_end + 1e-9:
                    x = self._x(tick, t_end)
                    out.append(f"<text x='{x:.1f}' y='{bottom + 14:.1f}' "
                               f"text-anchor='middle'>{tick:.3g}</text>")
            out.append(f"<text x='{right}' y='{bottom + 28:.1f}' text-anchor='end'>t (s)</text>")
        return "".join(out)

    def _lines(self, panel: _Panel, t: np.ndarray, values: np.ndarray, role: str,
               t_end: float) -> list[str]:
        faint = role.endswith("before")
        style = (f"stroke-width='{0.8 if faint else 1.4}' opacity='{FAINT if faint else 1}'"
                 + (" stroke-dasharray='5,3'" if role.startswith("comparison") else ""))
        out = []
        for i in range(values.shape[1]):
            ts, ys = thin(t, values[:, i], POINTS)
            keep = np.isfinite(ys)
            xy = np.column_stack([self._x(ts[keep], t_end), self._y(panel, ys[keep])])
            points = " ".join(map(str, np.rint(10.0 * xy).astype(int).ravel().tolist()))
            out.append(f"<polyline class='{role.replace(' ', '-')}' data-axis='{i}' "
                       f"points='{points}' transform='scale(0.1)' "
                       "vector-effect='non-scaling-stroke' "
                       f"fill='none' stroke='{COLOURS[i % 3]}' {style}/>")
        return out

    def _legend(self, labels: Mapping[str, str]) -> str:
        """One line at the top right: the axes' colours and the runs' line styles."""
        colours = " ".join(f"<tspan fill='{COLOURS[i]}'>{AXIS[i]}</tspan>" for i in range(3))
        runs = "".join(f" · {html.escape(labels[role])} {kind}" for role, kind in (
            ("explored", "solid"), ("comparison", "dashed")) if role in labels)
        return (f"<text x='{self.width - self.RIGHT}' y='12' text-anchor='end' "
                f"fill='#444'>axes {colours}{runs} · faint: before the change</text>")
