"""The experiments the command line runs, as functions a notebook can call too: a pair of
scenarios (variable and constant c_2) with their files.

``run_thesis(out)`` is ``hybrid-impedance run thesis --out OUT``; ``run_wall(out, "panda")`` is
``hybrid-impedance run wall --robot panda --out OUT``; ``run_file`` is ``hybrid-impedance run
FILE.toml``. Each runs its pair with the run service
(:func:`~hybrid_impedance.experiments.run_service.run_pair`, which computes every figure once)
and renders it (:func:`write_pair`): ``variable.npz`` (or ``contact-aware.npz``),
``constant.npz`` (with ``.json`` metadata), ``metrics.json``, the PNG plots, ``replay.html``
and ``index.html`` into the folder; each returns the report and the text table. A run that
diverges is written up to its divergence before :class:`PairDiverged` says so.

With ``contact_aware=True`` (``--contact-aware``) the "variable" run (saved, plotted and
replayed as "contact-aware") is the contact-aware configuration
(:func:`~hybrid_impedance.experiments.scenarios.contact_aware_options`), so
``impact_ratio_z`` is contact-aware / constant; the seed's literal variable law runs too, for
``first_contact.png`` (F_z, ż, s_z and K_d,z around the first contact of the three laws) and
the ``literal_variable`` and ``impact_ratio_z_literal`` entries of ``metrics.json``.

Every option left None takes the catalogue's default
(:func:`~hybrid_impedance.experiments.run_service.thesis_pair`, :func:`~hybrid_impedance.
experiments.run_service.wall_pair`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..analysis.metrics import Figures
from ..experiments.run_service import (
    LITERAL,
    PAIR,
    Pair,
    PairFigures,
    PairSpec,
    Run,
    run_pair,
    thesis_pair,
    wall_pair,
)
from ..experiments.seed_figures import SEED_FIGURES
from ..model.errors import HybridImpedanceError
from ..model.files import writable_folder
from ..model.robot import Robot, cached_loads
from ..plant.result import atomic_write
from ..plant.simulation import ProgressCallback
from . import plots
from .index_page import engine_lines, write_index
from .text import columns, end_progress_line, fmt, progress_line

__all__ = ["PairDiverged", "PairReport", "run_file", "run_thesis", "run_wall", "thesis_table",
           "wall_table", "write_pair"]

Progresses = Callable[[str], ProgressCallback | None]
"""Makes the progress callback of a run from its label."""


@dataclass(frozen=True)
class PairReport:
    """What a pair's run computed and wrote.

    Attributes
    ----------
    pair : the runs (with their scenarios) and the figures (:class:`~hybrid_impedance.
        experiments.run_service.Pair`); a diverged run up to its last finite sample.
    table : the text table of the figures (``index.html``'s, as ``run`` prints it).
    files : every file written.
    notes : figures skipped, and why.
    labels : the name of each kind's run in the plots, the replay and, unless
        :func:`write_pair`'s ``stems`` names them otherwise, the files ("contact-aware" for
        the variable kind of a contact-aware pair).
    """

    pair: Pair
    table: str
    files: list[Path]
    notes: list[str]
    labels: dict[str, str] = field(default_factory=dict)

    @property
    def figures(self) -> PairFigures:
        """The figures, as ``metrics.json`` holds them."""
        return self.pair.figures

    @property
    def diverged(self) -> dict[str, str]:
        """``{kind: "at t = ... s: reason"}`` of the runs that diverged."""
        return dict(self.pair.figures.diverged)


class PairDiverged(HybridImpedanceError, RuntimeError):
    """A run of the pair diverged; everything up to then was written (``.report``)."""

    def __init__(self, report: PairReport, out: Path) -> None:
        runs = "; ".join(f"the {report.labels.get(kind, kind)} run diverged {why}"
                         for kind, why in report.diverged.items())
        super().__init__(f"{runs}. The samples up to then, the plots and the replay are in "
                         f"{out} (open {out / 'index.html'}); check the gains, the velocity "
                         "filter time constant (docs/method.md §9) and the physics step")
        self.report = report


def _labels(contact_aware: bool) -> dict[str, str]:
    """The run names of a pair: the contact-aware law is "contact-aware", not "variable"."""
    return {"variable": "contact-aware" if contact_aware else "variable", "constant": "constant",
            LITERAL: "literal variable"}


def _end_line(run: Run) -> None:
    """Ends the progress line a diverged run left open."""
    if run.diverged is not None:
        end_progress_line()


def _run(spec: PairSpec, out: str | Path, labels: Mapping[str, str],
         progress: Progresses | None, memory_limit: int | str | None, engine: str,
         write_replay: bool) -> tuple[Pair, Path]:
    """Check that ``out`` is writable and (for a replay) the arms' mesh budget, then run the
    pair; returns it and the folder."""
    folder = writable_folder(out)
    if write_replay:            # the replay's mesh budget, before the runs
        from .viz.scene import check_triangles

        arms = {(s.robot, s.ee_frame, s.locked_joints) for s in spec.scenarios.values()}
        with cached_loads():    # the runs then build each arm from the same load
            for robot, ee_frame, locked_joints in arms:
                check_triangles(Robot.load(robot, ee_frame, locked_joints))
    watch = None if progress is None else lambda kind: progress(labels.get(kind, kind))
    return run_pair(spec, engine, progress=watch, memory_limit=memory_limit,
                    report=_end_line), folder


def write_pair(pair: Pair, out: Path, table: str, labels: Mapping[str, str],
               stems: Mapping[str, str] | None = None, write_plots: bool = True,
               write_replay: bool = True, title: str = "",
               memory_limit: int | str | None = None) -> PairReport:
    """Write ``pair``'s two runs, ``metrics.json``, the plots, ``replay.html`` and
    ``index.html`` (the text ``table``, the plots and the replay on one page, titled
    ``title``) into the folder ``out``.

    Every file is written under a temporary name and moved into place, so a failure leaves no
    half-written file; ``memory_limit`` bounds the replay
    (:mod:`hybrid_impedance.model.resources`). ``labels`` names each kind's run in the files
    (``<label>.npz``; ``stems`` names the files instead, e.g. ``{"variable": "variable"}``
    when the label is not a file name), plots and replay. ``write_plots`` and ``write_replay``
    False skip the PNGs and ``replay.html``. With the literal law's run (a contact-aware
    pair), ``first_contact.png`` shows the three laws.

    Raises
    ------
    PairDiverged
        If a run diverged, after everything was written (the diverged run up to its last
        finite sample; marked in the plots, the replay and ``metrics.json``).
    """
    names = {kind: labels.get(kind, kind) for kind in PAIR}
    every = {**names, LITERAL: labels.get(LITERAL, "literal variable")}
    stem = names | dict(stems or {})
    runs = pair.runs
    files = [runs[kind].result.save(out / f"{stem[kind]}.npz") for kind in PAIR]
    named = {names[kind]: runs[kind].result for kind in PAIR}
    marks = {names[kind]: runs[kind].status for kind in pair.divergences if kind in names}
    notes: list[str] = []
    if write_plots:
        saved = plots.save_all(named, out, runs["variable"].scenario.obstacles, diverged=marks)
        files += saved.written
        notes += [f"skipped {name}.png: {why}" for name, why in saved.skipped.items()]
        if LITERAL in runs:
            laws = {"constant c2": runs["constant"].result,
                    "literal variable c2": runs[LITERAL].result,
                    "contact-aware": runs["variable"].result}
            files.append(plots.save_figure(plots.first_contact(laws), out / "first_contact.png"))
    if write_replay:
        from .viz import Replay  # meshcat and Pinocchio's visualisers: only for a replay

        files.append(Replay(named, memory_limit=memory_limit, marks=marks).save_html(
            out / "replay.html"))
    with atomic_write(out / "metrics.json") as handle:
        handle.write((json.dumps(pair.figures.to_dict(), indent=2) + "\n").encode())
    files.append(out / "metrics.json")
    warnings = [f"the {every[kind]} run {runs[kind].status}" for kind in pair.divergences]
    files.append(write_index(out, title or ", ".join(named), table, files, warnings,
                             engine_lines(named)))
    report = PairReport(pair, table, files, notes, every)
    if pair.divergences:
        raise PairDiverged(report, out)
    return report


def _impact(figures: Figures) -> str:
    peak = figures.peak_impact_force_z
    return f"{peak:.1f}" if figures.first_contact_time_z is not None else "no contact"


def _number(value: float | None, digits: int = 2) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def _impact_rows(v: Figures, c: Figures) -> list[tuple[str, str, str]]:
    """The approach speed and K_d,z at the first surface contact, and the intended faces."""
    return [("approach speed at contact (m/s)", _number(v.impact_speed_z),
             _number(c.impact_speed_z)),
            ("K_d,z at contact / at peak (N/m)",
             f"{_number(v.impact_stiffness_d_z, 1)} / {_number(v.impact_stiffness_d_peak_z, 1)}",
             f"{_number(c.impact_stiffness_d_z, 1)} / {_number(c.impact_stiffness_d_peak_z, 1)}"),
            ("every contact on its intended face", str(v.contacts_on_intended_faces),
             str(c.contacts_on_intended_faces))]


def _label(figures: PairFigures) -> str:
    return "contact-aware" if figures.literal_variable is not None else "variable c2"


def thesis_table(figures: PairFigures) -> str:
    """The thesis pair's figures next to the seed's (docs/method.md §8)."""
    seed = SEED_FIGURES
    v, c = figures.variable, figures.constant
    ratio = figures.impact_ratio_z
    short = "aware" if figures.literal_variable is not None else "var"
    branches = figures.elbow_branch or {}
    rows = [
        ("peak z impact force (N)", _impact(v), _impact(c), "26 / 52"),
        (f"impact ratio z ({short}/const)", _number(ratio), "", "0.50"),
        *[(*row, "—") for row in _impact_rows(v, c)],
        ("peak |F_e| x / y / z (N)", fmt(v.peak_force), fmt(c.peak_force), "≤ 30 (x)"),
        ("‖u‖ joints 1/2/3 (N·m)", fmt(v.torque_norm), fmt(c.torque_norm),
         f"{fmt(seed['torque_norm']['variable'])} | {fmt(seed['torque_norm']['constant'])}"),
        ("TV joints 1/2/3 (N·m)", fmt(v.torque_tv, 0), fmt(c.torque_tv, 0),
         f"{fmt(seed['torque_tv']['variable'], 0)} | {fmt(seed['torque_tv']['constant'], 0)}"),
        ("RMS τ joints 1/2/3 (N·m)", fmt(v.torque_rms, 2), fmt(c.torque_rms, 2), "—"),
        ("peak |τ| joints 1/2/3 (N·m)", fmt(v.torque_peak), fmt(c.torque_peak),
         "≈ 50 (fig.)"),
        ("free tracking RMS x / y (mm)", fmt(v.tracking_rms_free[:2], 2, 1e3),
         fmt(c.tracking_rms_free[:2], 2, 1e3), "alike"),
        ("elbow branch at the end", branches.get("variable", "—"),
         branches.get("constant", "—"), "—"),
    ]
    if figures.literal_variable is not None:
        rows.insert(2, ("impact ratio z (literal var/const)",
                        _number(figures.impact_ratio_z_literal), "", "0.50"))
    head = ("figure", _label(figures), "constant c2", "seed (var / const)")
    return (columns(head, rows) + f"\n(sample period {v.sample_period * 1e3:g} ms; the "
            "seed's is not stated)")


def wall_table(figures: PairFigures, axes: Sequence[str], label: str | None = None) -> str:
    """The wall pair's figures, the free tracking on the task ``axes``; ``label`` heads the
    first law's column (default: "contact-aware" or "variable c2", from the figures)."""
    v, c = figures.variable, figures.constant
    rows = [("peak z impact force (N)", _impact(v), _impact(c)),
            *_impact_rows(v, c),
            ("peak |F_e| x / y / z (N)", fmt(v.peak_force), fmt(c.peak_force)),
            ("RMS τ per joint (N·m)", fmt(v.torque_rms, 2), fmt(c.torque_rms, 2)),
            ("peak |τ| per joint (N·m)", fmt(v.torque_peak), fmt(c.torque_peak)),
            ("saturated fraction per joint", fmt(v.torque_saturated_fraction, 2),
             fmt(c.torque_saturated_fraction, 2)),
            (f"free tracking RMS {'/'.join(axes)} (mm, mrad)",
             fmt(v.tracking_rms_free, 2, 1e3), fmt(c.tracking_rms_free, 2, 1e3))]
    return columns(("figure", label or _label(figures), "constant c2"), rows)


def _axes(pair: Pair) -> tuple[str, ...]:
    return tuple(pair.runs["variable"].result.task_axes)


def run_thesis(out: str | Path, duration: float | None = None, blend: float | None = None,
               seed: int | None = None, progress: Progresses | None = None,
               memory_limit: int | str | None = None, engine: str = "python",
               contact_aware: bool = False, write_plots: bool = True,
               write_replay: bool = True) -> tuple[PairReport, str]:
    """The thesis scenario (docs/method.md §7), variable (or, with ``contact_aware``,
    contact-aware) and constant c_2 (:func:`~hybrid_impedance.experiments.run_service.
    thesis_pair`); returns the report and the table with the seed's figures alongside.
    ``write_plots``, ``write_replay``: see :func:`write_pair`."""
    spec = thesis_pair(duration, blend, seed, contact_aware)
    labels = _labels(contact_aware)
    pair, folder = _run(spec, out, labels, progress, memory_limit, engine, write_replay)
    text = thesis_table(pair.figures)
    report = write_pair(pair, folder, text, labels, None, write_plots, write_replay,
                        _title(spec), memory_limit)
    return report, text


def run_wall(out: str | Path, robot: str | None = None, duration: float | None = None,
             seed: int | None = None, payload: float | None = None,
             ee_frame: str | None = None, locked_joints: tuple[str, ...] | str | None = None,
             pose: bool = False, progress: Progresses | None = None,
             memory_limit: int | str | None = None, engine: str = "python",
             contact_aware: bool = False, write_plots: bool = True,
             write_replay: bool = True) -> tuple[PairReport, str]:
    """"Push against a wall" (:func:`~hybrid_impedance.experiments.scenarios.wall`) on any
    fixed-base arm, variable (or, with ``contact_aware``, contact-aware) and constant c_2
    (:func:`~hybrid_impedance.experiments.run_service.wall_pair`); returns the report and its
    table. ``write_plots``, ``write_replay``: see :func:`write_pair`."""
    spec = wall_pair(robot, duration, seed, payload, ee_frame, locked_joints, pose,
                     contact_aware)
    labels = _labels(contact_aware)
    pair, folder = _run(spec, out, labels, progress, memory_limit, engine, write_replay)
    text = wall_table(pair.figures, _axes(pair))
    report = write_pair(pair, folder, text, labels, None, write_plots, write_replay,
                        _title(spec), memory_limit)
    return report, text


def run_file(spec: PairSpec, name: str, out: str | Path, progress: Progresses | None = None,
             memory_limit: int | str | None = None, engine: str = "python",
             write_plots: bool = True, write_replay: bool = True) -> tuple[PairReport, str]:
    """A scenario file's pair (``spec``: the file's scenario as "variable" against its
    catalogue's constant c_2), labelled by the file's ``name`` and "constant c_2", written
    to ``variable.npz`` and ``constant.npz``; returns the report and its table."""
    labels = {"variable": name, "constant": "constant c_2"}
    pair, folder = _run(spec, out, labels, progress, memory_limit, engine, write_replay)
    text = wall_table(pair.figures, _axes(pair), name)
    report = write_pair(pair, folder, text, labels, {"variable": "variable",
                                                     "constant": "constant"},
                        write_plots, write_replay, f"{name} against constant c_2", memory_limit)
    return report, text


def _title(spec: PairSpec) -> str:
    return f"{spec.scenarios['variable'].name} and {spec.scenarios['constant'].name}"


class Progress:
    """One-line progress on stderr: label, percent of simulated time, wall time."""

    def __init__(self, label: str, stream: Any = None) -> None:
        self.label, self.started, self.last = label, time.perf_counter(), -1
        self.stream = stream

    def __call__(self, t: float, duration: float) -> None:
        percent = int(100 * t / duration)
        if percent // 5 != self.last // 5 or percent == 100:
            self.last = percent
            wall = time.perf_counter() - self.started
            progress_line(f"  {self.label:<13} {percent:3d} %  t = {t:5.2f} s  "
                          f"({wall:4.1f} s wall)", percent >= 100, self.stream)
