"""Matplotlib figures of simulation results, in the spirit of the seed's Figures 3.3–3.6.

Every function takes ``{label: SimulationResult}`` (one or more runs drawn on the same axes) and
returns a :class:`matplotlib.figure.Figure`. They work for any task (p = 3, p = 6, joints) and
any controller; :func:`save_all` skips, with a note, a figure whose data a run lacks (the
sliding variable of a controller that has none, a Cartesian path of a joint task).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from ..analysis import metrics
from ..plant.contact import BoxObstacle
from ..plant.result import SimulationResult, atomic_write

__all__ = ["tracking", "forces", "torques", "paths", "sliding", "impedance", "first_contact",
           "save_all", "save_figure", "SavedFigures", "stacked_figure", "series_panels",
           "torque_panels", "joint_errors"]

AXIS = "xyz"
Runs = Mapping[str, SimulationResult]
_UNITS = {"x": "m", "y": "m", "z": "m"}


def stacked_figure(rows: int, title: str, height: float = 2.4) -> tuple[Figure, list[Axes]]:
    """A figure of ``rows`` panels stacked over a shared time axis; returns (figure, panels)."""
    fig, axes = plt.subplots(rows, 1, figsize=(8, height * rows + 0.6), sharex=True,
                             squeeze=False, constrained_layout=True)
    fig.suptitle(title)
    panels = list(axes[:, 0])
    panels[-1].set_xlabel("time (s)")
    return fig, panels


def series_panels(runs: Runs, title: str, series: Callable[[SimulationResult], np.ndarray],
                  columns: Sequence[int], labels: Sequence[str], lw: float = 1.0,
                  reference: Callable[[SimulationResult], np.ndarray] | None = None) -> Figure:
    """One panel per column of ``series(run)``, every run on each panel (and, dashed, the
    first run's ``reference``)."""
    fig, panels = stacked_figure(len(columns), title)
    first = next(iter(runs.values()))
    for ax, i, label in zip(panels, columns, labels, strict=True):
        if reference is not None:
            ax.plot(first.t, reference(first)[:, i], "k--", lw=1.2, label="desired")
        for name, r in runs.items():
            ax.plot(r.t, series(r)[:, i], lw=lw, label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    panels[0].legend(loc="best", fontsize=8)
    return fig


def _axis_label(axis: str) -> str:
    return f"{axis} ({_UNITS.get(axis, 'rad')})"


def tracking(runs: Runs, axes: Sequence[int] | None = None) -> Figure:
    """Task position against the reference along the given task axes (default the first two;
    seed Figure 3.3)."""
    names = next(iter(runs.values())).task_axes
    axes = range(min(2, len(names))) if axes is None else axes
    return series_panels(runs, "Trajectory tracking", lambda r: r.task_position, axes,
                         [_axis_label(names[i]) for i in axes],
                         reference=lambda r: r.task_reference)


def forces(runs: Runs, axes: Sequence[int] = (0, 2)) -> Figure:
    """Interaction force F_e on the environment along the given axes (seed Figure 3.4)."""
    return series_panels(runs, "Interaction force F_e (force on the environment)",
                         lambda r: r.force, axes, [f"F_{AXIS[i]} (N)" for i in axes])


def torques(runs: Runs) -> Figure:
    """Joint torque commands (seed Figure 3.5)."""
    n = next(iter(runs.values())).tau.shape[1]
    return series_panels(runs, "Joint torque commands", lambda r: r.tau, range(n),
                         [f"τ_{j + 1} (N·m)" for j in range(n)], lw=0.8)


def paths(runs: Runs, obstacles: Sequence[BoxObstacle] = ()) -> Figure:
    """End-effector paths in the x–y and y–z planes with the obstacles' sections (seed
    Figure 3.6); the desired path where the task has one (:attr:`SimulationResult.
    ee_reference`)."""
    fig, (ax_xy, ax_yz) = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    fig.suptitle("End-effector paths")
    desired = next(iter(runs.values())).ee_reference
    for ax, (i, j) in ((ax_xy, (0, 1)), (ax_yz, (1, 2))):
        if desired is not None:
            ax.plot(desired[:, i], desired[:, j], "k--", lw=1.2, label="desired")
        for label, r in runs.items():
            ax.plot(r.x[:, i], r.x[:, j], lw=0.9, label=label)
        ax.set_xlabel(f"{AXIS[i]} (m)")
        ax.set_ylabel(f"{AXIS[j]} (m)")
        ax.grid(alpha=0.3)
        ax.autoscale(False)
        for k, ob in enumerate(obstacles):
            lo, hi = ob.lower, ob.upper
            ax.add_patch(Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j],
                                   color=f"C{7 + k % 3}", alpha=0.25, label=ob.name))
    ax_xy.legend(loc="best", fontsize=8)
    return fig


def _per_axis(runs: Runs, title: str, names: Sequence[str], labels: Sequence[str],
              ncol: int) -> Figure:
    """One panel per diagnostic in ``names``, one line per run and task axis."""
    fig, panels = stacked_figure(len(names), title)
    for label, r in runs.items():
        axes = r.task_axes
        for ax, name in zip(panels, names, strict=True):
            series = r.diagnostics[name]
            for i in range(series.shape[1]):
                ax.plot(r.t, series[:, i], lw=0.8, label=f"{label} {axes[i]}")
    for ax, name in zip(panels, labels, strict=True):
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    panels[0].legend(loc="best", fontsize=7, ncol=ncol)
    return fig


def sliding(runs: Runs) -> Figure:
    """Sliding variable s(t) and adaptive gain k̂(t) per task axis (diagnostics ``s`` and
    ``k_hat``)."""
    return _per_axis(runs, "Sliding variable and adaptive gain", ("s", "k_hat"),
                     ("s (m/s)", "k̂ (N)"), 3)


def impedance(runs: Runs) -> Figure:
    """c_2(t) and the realised damping B_d(t) and stiffness K_d(t) per task axis (diagnostics
    ``c2``, ``damping_d``, ``stiffness_d``)."""
    return _per_axis(runs, "Variable impedance", ("c2", "damping_d", "stiffness_d"),
                     ("c_2 (1/s)", "B_d (N·s/m)", "K_d (N/m)"), 2)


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
    """|task error| per task axis on a log scale, every run on each panel."""
    first = next(iter(runs.values()))
    fig, panels = stacked_figure(len(first.task_axes), "Tracking error |e|")
    for j, ax in enumerate(panels):
        for name, r in runs.items():
            ax.semilogy(r.t, np.abs(r.task_error[:, j]) + 1e-9, lw=0.7, label=name)
        ax.set_ylabel(f"|e_{first.task_axes[j]}| ({_UNITS.get(first.task_axes[j], 'rad')})")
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


def save_all(runs: Runs, folder: str | Path,
             obstacles: Sequence[BoxObstacle] = ()) -> SavedFigures:
    """Write every figure the runs have the data for as PNG into ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    makers: dict[str, Callable[[], Figure]] = {
        "tracking": lambda: tracking(runs), "forces": lambda: forces(runs),
        "torques": lambda: torques(runs), "paths": lambda: paths(runs, obstacles),
        "sliding": lambda: sliding(runs), "impedance": lambda: impedance(runs)}
    saved = SavedFigures()
    for name, make in makers.items():
        lacking = sorted({d for r in runs.values() for d in _NEEDS.get(name, ())
                          if d not in r.diagnostics})
        if lacking:
            saved.skipped[name] = f"the runs lack the diagnostics {lacking}"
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
