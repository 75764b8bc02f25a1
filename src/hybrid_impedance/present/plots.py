"""Matplotlib figures of simulation results, in the spirit of the seed's Figures 3.3–3.6.

Every function takes ``{label: SimulationResult}`` (one or more runs drawn on the same axes) and
returns a :class:`matplotlib.figure.Figure`, which it neither shows nor saves: save it with
:func:`save_figure` (or ``fig.savefig``), show it with ``matplotlib.pyplot.show()``; a notebook
draws it inline. They work for any task (p = 3, p = 6, joints), any controller and runs of
different tasks together: each panel is one task axis, labelled with its unit, and each run is
drawn on the axes of its own task. Data a run lacks is noted, not drawn: a run without the
sliding variable is named in the legend as lacking it, and a figure no run has the data for
(no diagnostics, no contact) is a note saying so (:func:`lacking`), which :func:`save_all`
skips.

So that they read at a glance: each run has its colour and its line style (a run drawn over
another stays visible), the axes are fitted to the data, a run named in ``diverged`` is
labelled so and never sets the scale, a short spike (the torque at the start) is drawn off a
robust range with its value written in the panel instead of flattening the rest, and a line
is thinned to at most :data:`MAX_POINTS` points keeping each stretch's extremes (the figures
do not change at print resolution).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from ..analysis import metrics
from ..model.errors import ParameterError
from ..plant.contact import BoxObstacle
from ..plant.result import SimulationResult, atomic_write

__all__ = ["tracking", "forces", "torques", "paths", "sliding", "impedance", "first_contact",
           "save_all", "save_figure", "SavedFigures", "stacked_figure", "series_panels",
           "torque_panels", "joint_errors", "lacking", "thin", "STYLES", "MAX_POINTS"]

AXIS = "xyz"
Runs = Mapping[str, SimulationResult]
_UNITS = {"x": "m", "y": "m", "z": "m"}
"""The unit of the end-effector position's axes; every other task axis is in rad (an
orientation's rx, ry, rz, a revolute joint's q_i)."""
_PER_UNIT = {"s": {"m": "m/s", "rad": "rad/s"}, "k_hat": {"m": "N", "rad": "N·m"},
             "c2": {"m": "1/s", "rad": "1/s"}, "damping_d": {"m": "N·s/m", "rad": "N·m·s/rad"},
             "stiffness_d": {"m": "N/m", "rad": "N·m/rad"}}
"""The unit of each per-axis diagnostic on an axis in m and on one in rad."""
STYLES = ("-", "--", "-.", ":")
"""Line style of the i-th run (with the i-th colour of the cycle)."""
MAX_POINTS = 2000
"""Points drawn per line at most (min and max of each stretch: spikes kept)."""


def thin(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray,
                                                                              np.ndarray]:
    """``(t, y)`` with at most about ``max_points`` samples: the first and last sample and the
    largest and smallest of each of ``max_points / 2`` equal stretches, in time order, so that
    the envelope (and every peak) of a 1 kHz log survives."""
    n = len(t)
    if n <= max_points:
        return t, y
    stretches = max_points // 2
    size = -(-n // stretches)                              # ceil(n / stretches)
    padded = np.concatenate([y, np.full(stretches * size - n, y[-1])]).reshape(stretches, size)
    start = np.arange(stretches) * size
    keep = np.concatenate([[0, n - 1], start + padded.argmin(axis=1),
                           start + padded.argmax(axis=1)])
    index = np.unique(np.minimum(keep, n - 1))
    return t[index], y[index]


def _style(i: int) -> dict[str, Any]:
    return {"color": f"C{i % 10}", "ls": STYLES[i % len(STYLES)]}


def _label(name: str, diverged: Mapping[str, str]) -> str:
    return f"{name} ({diverged[name]})" if name in diverged else name


def _fit(ax: Axes, values: list[np.ndarray], robust: bool, unit: str,
         times: list[np.ndarray] | None = None) -> None:
    """Set the y range of ``ax`` from ``values`` (the runs that set the scale). With
    ``robust``, a spike above 3 times the 1st–99th percentile span is drawn off the range and
    its extreme (and time, from ``times``) written in the panel."""
    finite = [v[np.isfinite(v)] for v in values]
    data = np.concatenate(finite) if finite else np.zeros(0)
    if data.size == 0:
        return
    low, high = float(data.min()), float(data.max())
    if robust:
        p_low, p_high = (float(v) for v in np.percentile(data, [1.0, 99.0]))
        span = max(p_high - p_low, 1e-12)
        if high - low > 3.0 * span:
            notes = []
            for extreme, inside in ((high, high <= p_high + 0.5 * span),
                                    (low, low >= p_low - 0.5 * span)):
                if inside:
                    continue
                when = ""
                if times is not None:
                    for v, t in zip(values, times, strict=True):
                        hits = np.flatnonzero(v == extreme)
                        if hits.size:
                            when = f" at t = {t[hits[0]]:.3g} s"
                            break
                notes.append(f"{extreme:.4g} {unit}{when}")
            low, high = max(low, p_low - 0.5 * span), min(high, p_high + 0.5 * span)
            ax.text(0.99, 0.96, "off scale: " + ", ".join(notes), transform=ax.transAxes,
                    ha="right", va="top", fontsize=7,
                    bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})
    pad = 0.05 * max(high - low, 1e-9)
    ax.set_ylim(low - pad, high + pad)


def stacked_figure(rows: int, title: str, height: float = 2.4) -> tuple[Figure, list[Axes]]:
    """A figure of ``rows`` panels stacked over a shared time axis; returns (figure, panels).

    The margins are fixed (0.95 in left for the tick labels and the unit, 0.5 in below for
    the time axis, 0.45 in above for the title) rather than computed by a layout engine,
    which took a third of the time of writing each figure."""
    total = height * rows + 0.6
    fig, axes = plt.subplots(rows, 1, figsize=(8, total), sharex=True, squeeze=False)
    fig.subplots_adjust(left=0.95 / 8, right=1 - 0.15 / 8, bottom=0.5 / total,
                        top=1 - 0.45 / total, hspace=0.3 / height)
    fig.suptitle(title, y=1 - 0.12 / total)
    panels = list(axes[:, 0])
    panels[-1].set_xlabel("time (s)")
    return fig, panels


def _column(run: SimulationResult, series: np.ndarray, key: int | str) -> int | None:
    """The column of ``series`` (one of ``run``'s) that ``key`` names: an index, or the name of
    a task axis; None if the run has none."""
    if isinstance(key, str):
        return run.task_axes.index(key) if key in run.task_axes else None
    return key if key < series.shape[1] else None


def series_panels(runs: Runs, title: str, series: Callable[[SimulationResult], np.ndarray],
                  columns: Sequence[int | str], labels: Sequence[str], lw: float = 1.0,
                  reference: Callable[[SimulationResult], np.ndarray] | None = None,
                  diverged: Mapping[str, str] | None = None, robust: bool = False,
                  unit: str = "") -> Figure:
    """One panel per entry of ``columns``: a column index of ``series(run)`` or the name of
    a task axis, each run drawn on the panels it has the column of (and, black dotted, the
    ``reference`` of the first run that has it). The runs named in ``diverged`` (name: when)
    are labelled so and do not set the y range (unless every run diverged); ``robust`` draws
    a spike off the range (in ``unit``), noted in the panel."""
    diverged = dict(diverged or {})
    fig, panels = stacked_figure(len(columns), title)
    scale = [name for name in runs if name not in diverged] or list(runs)
    for ax, key, label in zip(panels, columns, labels, strict=True):
        values, times = [], []
        if reference is not None:
            for r in runs.values():
                desired = reference(r)
                i = _column(r, desired, key)
                if i is not None:
                    ax.plot(*thin(r.t, desired[:, i]), "k:", lw=1.4, label="desired")
                    values.append(desired[:, i])
                    times.append(r.t)
                    break
        for k, (name, r) in enumerate(runs.items()):
            data = series(r)
            i = _column(r, data, key)
            if i is None:
                continue
            column = data[:, i]
            ax.plot(*thin(r.t, column), lw=lw, label=_label(name, diverged), **_style(k))
            if name in scale:
                values.append(column)
                times.append(r.t)
        _fit(ax, values, robust, unit, times)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    panels[0].legend(loc="best", fontsize=8)
    return fig


def _unit(axis: str) -> str:
    """The unit of a task axis (:data:`_UNITS`)."""
    return _UNITS.get(axis, "rad")


def _task_axes(runs: Runs) -> list[str]:
    """Every task axis of the runs, in the order they first appear."""
    return list(dict.fromkeys(axis for r in runs.values() for axis in r.task_axes))


def _chosen_axes(runs: Runs, axes: Sequence[int | str] | None) -> list[str]:
    """The task axes named by ``axes`` (indices of the first run's task axes, or names of any
    run's; None: every task axis of every run)."""
    names = _task_axes(runs)
    if axes is None:
        return names
    first = next(iter(runs.values())).task_axes
    chosen = []
    for axis in axes:
        if isinstance(axis, str) and axis in names:
            chosen.append(axis)
        elif _is_index(axis, len(first)):
            chosen.append(first[int(axis)])
        else:
            raise ParameterError(f"axes: {axis!r} is neither an index of the first run's task "
                                 f"axes (0 to {len(first) - 1}) nor the name of one "
                                 f"({', '.join(names)}); give one of those")
    return chosen


def _is_index(value: object, size: int) -> bool:
    """Whether ``value`` is an integer (not a flag) in 0 … size − 1."""
    return (isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
            and 0 <= int(value) < size)


def _contact_axes(runs: Runs) -> list[int]:
    """The world axes along which some run has a nonzero contact force F_e."""
    return [i for i in range(3) if any(np.any(r.force[:, i] != 0.0) for r in runs.values())]


def lacking(runs: Runs, figure: str) -> str | None:
    """Why no run has the data of the figure named ``figure`` (a function of this module:
    ``"forces"`` needs a contact, ``"sliding"`` and ``"impedance"`` their diagnostics), or
    None if one has."""
    if figure == "forces":
        return None if _contact_axes(runs) else "no run touched anything (F_e = 0 throughout)"
    needs = _NEEDS.get(figure, ())
    if needs and not any(all(d in r.diagnostics for d in needs) for r in runs.values()):
        return f"no run has the diagnostics {list(needs)}"
    return None


def _skipped(title: str, reason: str) -> Figure:
    """A figure that says it was skipped and why, in place of empty panels."""
    fig, (ax,) = stacked_figure(1, title, 1.2)
    ax.set_axis_off()
    ax.text(0.5, 0.5, f"skipped: {reason}", transform=ax.transAxes, ha="center", va="center")
    return fig


def tracking(runs: Runs, axes: Sequence[int | str] | None = None,
             diverged: Mapping[str, str] | None = None) -> Figure:
    """Task position against the reference along the given task axes (indices of the first
    run's, or names; default every task axis of every run; seed Figure 3.3), each labelled
    with its unit and each run drawn on its own task's axes."""
    names = _chosen_axes(runs, axes)
    return series_panels(runs, "Trajectory tracking", lambda r: r.task_position, names,
                         [f"{axis} ({_unit(axis)})" for axis in names],
                         reference=lambda r: r.task_reference, diverged=diverged)


def forces(runs: Runs, axes: Sequence[int] | None = None,
           diverged: Mapping[str, str] | None = None) -> Figure:
    """Interaction force F_e on the environment along the given world axes (default every
    axis along which a run has contact; seed Figure 3.4), or a note if no run touched
    anything; the runs in ``diverged`` (name: when) are marked and do not set the scale."""
    title = "Interaction force F_e (force on the environment)"
    for axis in axes or ():
        if not _is_index(axis, 3):
            raise ParameterError(f"axes: {axis!r} is not a world axis; give 0, 1 or 2 (x, y, "
                                 "z)")
    if axes is None:
        reason = lacking(runs, "forces")
        if reason is not None:
            return _skipped(title, reason)
        axes = _contact_axes(runs)
    return series_panels(runs, title, lambda r: r.force, axes,
                         [f"F_{AXIS[i]} (N)" for i in axes], diverged=diverged)


def torques(runs: Runs, diverged: Mapping[str, str] | None = None) -> Figure:
    """Joint torque commands (seed Figure 3.5; every joint of every run), on a robust range:
    the start spike's extreme is written in the panel; the runs in ``diverged`` do not set
    the scale."""
    n = max(r.tau.shape[1] for r in runs.values())
    return series_panels(runs, "Joint torque commands", lambda r: r.tau, range(n),
                         [f"τ_{j + 1} (N·m)" for j in range(n)], lw=0.8, diverged=diverged,
                         robust=True, unit="N·m")


def paths(runs: Runs, obstacles: Sequence[BoxObstacle] = (),
          diverged: Mapping[str, str] | None = None) -> Figure:
    """End-effector paths in the x–y and y–z planes with the obstacles' sections (seed
    Figure 3.6); the desired path of the first run whose task has one (:attr:`SimulationResult.
    ee_reference`). The axes are fitted to the paths (equal scale on both, 15 % margin, at
    least 5 cm), not to the obstacles; the runs in ``diverged`` do not set them."""
    diverged = dict(diverged or {})
    fig, (ax_xy, ax_yz) = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    fig.suptitle("End-effector paths")
    desired = next((r.ee_reference for r in runs.values() if r.ee_reference is not None), None)
    scale = [r.x for name, r in runs.items() if name not in diverged] or \
        [r.x for r in runs.values()]
    points = np.concatenate([*scale, *([] if desired is None else [desired])])
    points = points[np.isfinite(points).all(axis=1)]
    for ax, (i, j) in ((ax_xy, (0, 1)), (ax_yz, (1, 2))):
        if desired is not None:
            ax.plot(desired[:, i], desired[:, j], "k:", lw=1.4, label="desired")
        for k, (label, r) in enumerate(runs.items()):
            ax.plot(r.x[:, i], r.x[:, j], lw=0.9, label=_label(label, diverged), **_style(k))
        ax.set_xlabel(f"{AXIS[i]} (m)")
        ax.set_ylabel(f"{AXIS[j]} (m)")
        ax.grid(alpha=0.3)
        low, high = points[:, [i, j]].min(axis=0), points[:, [i, j]].max(axis=0)
        half = max(0.575 * float(np.max(high - low)), 0.025)
        middle = 0.5 * (low + high)
        ax.set_xlim(middle[0] - half, middle[0] + half)
        ax.set_ylim(middle[1] - half, middle[1] + half)
        ax.set_aspect("equal", adjustable="box")
        for k, ob in enumerate(obstacles):
            lo, hi = ob.lower, ob.upper
            ax.add_patch(Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j],
                                   color=f"C{7 + k % 3}", alpha=0.25, label=ob.name))
    ax_xy.legend(loc="best", fontsize=8)
    return fig


def _per_axis(runs: Runs, title: str, figure: str, symbols: Sequence[str],
              ncol: int) -> Figure:
    """One panel per diagnostic the figure named ``figure`` needs (:data:`_NEEDS`, drawn as
    ``symbols``, with the units of the runs' axes), one line per run and task axis: the
    colour says the axis and the line style the run; the first run is a wide pale band under
    the others, so that equal lines of two runs (a constant gain) both show. A run that lacks
    the diagnostics is named so in the legend; if every run does, the figure is a note."""
    reason = lacking(runs, figure)
    if reason is not None:
        return _skipped(title, reason)
    names = _NEEDS[figure]
    fig, panels = stacked_figure(len(names), title)
    units = {_unit(axis) for r in runs.values() if all(d in r.diagnostics for d in names)
             for axis in r.task_axes}
    for k, (label, r) in enumerate(runs.items()):
        axes = r.task_axes
        missing = [d for d in names if d not in r.diagnostics]
        if missing:
            panels[0].plot([], [], lw=0, label=f"{label}: no {', '.join(missing)}")
            continue
        for ax, name in zip(panels, names, strict=True):
            series = r.diagnostics[name]
            for i in range(series.shape[1]):     # colour: the axis; line style: the run
                width, alpha = (3.0, 0.4) if k == 0 else (1.0, 1.0)
                ax.plot(*thin(r.t, series[:, i]), lw=width, alpha=alpha,
                        color=f"C{i % 10}", ls=STYLES[k % len(STYLES)],
                        label=f"{label} {axes[i]}")
    for ax, name, symbol in zip(panels, names, symbols, strict=True):
        per_unit = _PER_UNIT[name]
        shown = dict.fromkeys(per_unit[u] for u in ("m", "rad") if u in units)
        ax.set_ylabel(f"{symbol} ({', '.join(shown)})")
        ax.grid(alpha=0.3)
    panels[0].legend(loc="best", fontsize=7, ncol=ncol)
    return fig


def sliding(runs: Runs) -> Figure:
    """Sliding variable s(t) and adaptive gain k̂(t) per task axis (diagnostics ``s`` and
    ``k_hat``); a note where no run has them."""
    return _per_axis(runs, "Sliding variable and adaptive gain", "sliding", ("s", "k̂"), 3)


def impedance(runs: Runs) -> Figure:
    """c_2(t) and the realised damping B_d(t) and stiffness K_d(t) per task axis (diagnostics
    ``c2``, ``damping_d``, ``stiffness_d``); a note where no run has them."""
    return _per_axis(runs, "Variable impedance", "impedance", ("c_2", "B_d", "K_d"), 2)


def first_contact(runs: Runs, before: float = 0.1, after: float = 0.4) -> Figure:
    """The first impact on the surface, run by run: F_z, ż, s_z and K_d,z against the time
    since each run's first contact on an intended z face (:func:`~hybrid_impedance.analysis.
    metrics.intended_contact`), from ``before`` seconds ahead of it to ``after`` seconds past
    it. ż is the end-effector point's (true) velocity, finite-differenced; s and K_d are the
    ``s`` and ``stiffness_d`` diagnostics, drawn where a run has them. A run without a surface
    contact is left out with a note in the legend."""
    fig, panels = stacked_figure(4, "First contact with the surface", 2.0)
    panels[-1].set_xlabel("time since the first contact (s)")
    for name, r in runs.items():
        contact = metrics.intended_contact(r, 2)
        k0 = metrics.first_contact_index(r.force, 2, contact)
        if k0 is None:
            panels[0].plot([], [], label=f"{name} (no contact)")
            continue
        window = (r.t >= r.t[k0] - before) & (r.t <= r.t[k0] + after)
        t = r.t[window] - r.t[k0]
        velocity = np.gradient(r.x[:, 2], r.t)[window]
        peak = metrics.peak_impact_force(r.t, r.force, 2, 0.5, contact)
        panels[0].plot(t, r.force[window, 2], lw=0.9, label=f"{name}: peak {peak:.1f} N")
        panels[1].plot(t, velocity, lw=0.9)
        if "z" in r.task_axes:
            axis = r.task_axes.index("z")
            for panel, diagnostic in ((panels[2], "s"), (panels[3], "stiffness_d")):
                if diagnostic in r.diagnostics:
                    panel.plot(t, r.diagnostics[diagnostic][window, axis], lw=0.9)
    for ax, label in zip(panels, ("F_z (N)", "ż (m/s)", "s_z (m/s)", "K_d,z (N/m)"),
                         strict=True):
        ax.set_ylabel(label)
        ax.axvline(0.0, color="k", lw=0.6, ls=":")
        ax.grid(alpha=0.3)
    panels[0].legend(loc="best", fontsize=8)
    return fig


def torque_panels(runs: Runs, joint: int) -> Figure:
    """Torque of one joint, one panel per run on a common scale (the seed's Figure 3.2)."""
    period = next(iter(runs.values())).sample_period
    fig, panels = stacked_figure(len(runs), f"Input torque of joint {joint + 1} "
                                            f"(sample period {period * 1e3:g} ms)", 1.8)
    limit = max(np.abs(r.tau[:, joint]).max() for r in runs.values())
    for ax, (name, r) in zip(panels, runs.items(), strict=True):
        ax.plot(r.t, r.tau[:, joint], lw=0.6)
        ax.set_ylim(-1.05 * limit, 1.05 * limit)
        ax.set_ylabel("τ (N·m)")
        ax.set_title(name, fontsize=9, loc="left")
        ax.grid(alpha=0.3)
    return fig


def joint_errors(runs: Runs) -> Figure:
    """|task error| per task axis on a log scale (every task axis of every run, each run on
    its own task's axes)."""
    names = _task_axes(runs)
    fig, panels = stacked_figure(len(names), "Tracking error |e|")
    for ax, axis in zip(panels, names, strict=True):
        for name, r in runs.items():
            if axis in r.task_axes:
                j = r.task_axes.index(axis)
                ax.semilogy(r.t, np.abs(r.task_error[:, j]) + 1e-9, lw=0.7, label=name)
        ax.set_ylabel(f"|e_{axis}| ({_unit(axis)})")
        ax.grid(alpha=0.3, which="both")
    panels[0].legend(loc="best", fontsize=8)
    return fig


_NEEDS: dict[str, tuple[str, ...]] = {"sliding": ("s", "k_hat"),
                                      "impedance": ("c2", "damping_d", "stiffness_d")}


@dataclass(frozen=True)
class SavedFigures:
    """What :func:`save_all` wrote, and the figures it skipped with the reason."""

    written: list[Path] = field(default_factory=list)
    skipped: dict[str, str] = field(default_factory=dict)


def save_all(runs: Runs, folder: str | Path, obstacles: Sequence[BoxObstacle] = (),
             diverged: Mapping[str, str] | None = None) -> SavedFigures:
    """Write every figure some run has the data for as PNG into ``folder``, and skip the
    others (:func:`lacking`) with the reason; the runs in ``diverged`` (name: when) are marked
    and do not set the scales."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    makers: dict[str, Callable[[], Figure]] = {
        "tracking": lambda: tracking(runs, diverged=diverged),
        "forces": lambda: forces(runs, diverged=diverged),
        "torques": lambda: torques(runs, diverged=diverged),
        "paths": lambda: paths(runs, obstacles, diverged),
        "sliding": lambda: sliding(runs), "impedance": lambda: impedance(runs)}
    saved = SavedFigures()
    for name, make in makers.items():
        reason = lacking(runs, name)
        if reason is not None:
            saved.skipped[name] = reason
            continue
        saved.written.append(save_figure(make(), folder / f"{name}.png"))
    return saved


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as a PNG to ``path`` (atomically) and close it; returns the path."""
    path = Path(path)
    with atomic_write(path) as handle:
        fig.savefig(handle, format="png", dpi=110)
    plt.close(fig)
    return path
