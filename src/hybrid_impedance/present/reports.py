"""The experiments the command line runs, as functions a notebook can call too: a pair of
scenarios (variable and constant c_2) with their files.

``run_thesis(out)`` is ``hybrid-impedance run thesis --out OUT``; ``run_wall(out, "panda")`` is
``hybrid-impedance run wall --robot panda --out OUT``. Each writes ``variable.npz`` (or
``contact-aware.npz``), ``constant.npz`` (with ``.json`` metadata), ``metrics.json``, the PNG
plots, ``replay.html`` and ``index.html`` into the folder, and returns the figures and the text
table. A run that diverges is written up to its divergence before :class:`PairDiverged` says
so.

With ``contact_aware=True`` (``--contact-aware``) the "variable" run (saved, plotted and
replayed as "contact-aware") is the contact-aware configuration
(:func:`~hybrid_impedance.experiments.scenarios.contact_aware_options`), so
``impact_ratio_z`` is contact-aware / constant; the seed's literal variable law runs too, for
``first_contact.png`` (F_z, ż, s_z and K_d,z around the first contact of the three laws) and
the ``literal_variable`` and ``impact_ratio_z_literal`` entries of ``metrics.json``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..analysis import metrics
from ..experiments import scenarios
from ..experiments.scenario import Scenario
from ..experiments.seed_figures import SEED_FIGURES
from ..model.errors import HybridImpedanceError
from ..model.files import writable_folder
from ..model.robot import Robot
from ..plant.result import SimulationResult, atomic_write
from ..plant.simulation import ProgressCallback, SimulationDiverged
from . import plots
from .index_page import write_index
from .text import columns, end_progress_line, fmt, progress_line

__all__ = ["PairDiverged", "PairReport", "run_pair", "run_thesis", "run_wall", "thesis_table",
           "wall_table"]

PAIR = ("variable", "constant")
LITERAL = "literal_variable"
"""Key of the seed's literal variable law in ``metrics.json`` of a contact-aware pair."""


@dataclass(frozen=True)
class PairReport:
    """What :func:`run_pair` computed and wrote.

    Attributes
    ----------
    results : the two runs by kind ("variable", "constant"); a diverged run up to its last
        finite sample.
    figures : the content of ``metrics.json``: :func:`~hybrid_impedance.analysis.metrics.
        summary` of each run, ``impact_ratio_z`` (variable / constant, None without contact),
        ``diverged`` (kind: when and why) if a run diverged, and what the caller added.
    files : every file written.
    notes : figures skipped, and why.
    labels : the name of each kind's run in the plots, the replay and, unless ``run_pair``'s
        ``stems`` names them otherwise, the files ("contact-aware" for the variable kind of a
        contact-aware pair).
    """

    results: dict[str, SimulationResult]
    figures: dict[str, Any]
    files: list[Path]
    notes: list[str]
    labels: dict[str, str] = field(default_factory=dict)

    @property
    def diverged(self) -> dict[str, str]:
        """``{kind: "at t = ... s: reason"}`` of the runs that diverged."""
        return dict(self.figures.get("diverged", {}))


class PairDiverged(HybridImpedanceError, RuntimeError):
    """A run of the pair diverged; everything up to then was written (``.report``)."""

    def __init__(self, report: PairReport, out: Path) -> None:
        runs = "; ".join(f"the {report.labels.get(kind, kind)} run diverged {why}"
                         for kind, why in report.diverged.items())
        super().__init__(f"{runs}. The samples up to then, the plots and the replay are in "
                         f"{out} (open {out / 'index.html'}); check the gains, the velocity "
                         "filter time constant (docs/method.md §9) and the physics step")
        self.report = report


def run_pair(scenarios: Mapping[str, Scenario], out: str | Path,
             progress: Callable[[str], ProgressCallback] | None = None,
             extra: Callable[[dict[str, SimulationResult], dict[str, Any]], None] | None = None,
             memory_limit: int | str | None = None, engine: str = "python",
             labels: Mapping[str, str] | None = None, write_plots: bool = True,
             write_replay: bool = True, title: str = "",
             table: Callable[[dict[str, Any]], str] | None = None,
             more_plots: Callable[[Path], list[Path]] | None = None,
             stems: Mapping[str, str] | None = None) -> PairReport:
    """Run ``{"variable": ..., "constant": ...}`` and write both runs, ``metrics.json``, the
    plots, ``replay.html`` and ``index.html`` (the table, the plots and the replay on one page)
    into ``out``.

    ``progress(kind)`` makes the progress callback of each run; ``extra(results, figures)``
    may add figures to ``metrics.json`` before it is written. The folder is checked to be
    writable before the runs start, and every file is written under a temporary name and moved
    into place, so a failure leaves no half-written file; ``memory_limit`` bounds each run's log
    and the replay (:mod:`hybrid_impedance.model.resources`); ``engine`` runs them
    (:mod:`hybrid_impedance.experiments.engines`). ``labels`` names each kind's run in the
    files (``<label>.npz``; ``stems`` names the files instead, e.g. ``{"variable": "variable"}``
    when the label is not a file name), plots and replay (default: the kind). ``write_plots`` and
    ``write_replay`` False skip the PNGs and ``replay.html``. ``table(figures)`` is the text
    table of ``index.html`` (titled ``title``); ``more_plots(out)`` writes figures of the
    caller's and returns their paths (with the plots).

    Raises
    ------
    PairDiverged
        If a run diverged: the other run still ran, and everything was written first (the
        diverged run up to its last finite sample; marked in the plots, the replay and
        ``metrics.json``).
    """
    out = writable_folder(out)
    if write_replay:            # the replay's mesh budget, before the runs
        from .viz.scene import check_triangles

        for scenario in scenarios.values():
            check_triangles(Robot.load(scenario.robot, scenario.ee_frame,
                                       scenario.locked_joints))
    names = {kind: kind for kind in scenarios} | dict(labels or {})
    results: dict[str, SimulationResult] = {}
    figures: dict[str, Any] = {}
    diverged: dict[str, str] = {}
    for kind, scenario in scenarios.items():
        try:
            result = scenario.run(progress=None if progress is None else progress(names[kind]),
                                  memory_limit=memory_limit, engine=engine)
        except SimulationDiverged as err:
            end_progress_line()
            result, diverged[kind] = err.result, f"at t = {err.time:.4f} s: {err.reason}"
        results[kind] = result
        figures[kind] = metrics.summary(result)
    figures["impact_ratio_z"] = metrics.impact_ratio(figures["variable"], figures["constant"])
    if diverged:
        figures["diverged"] = diverged
    if extra is not None:
        extra(results, figures)
    stem = names | dict(stems or {})
    files = [r.save(out / f"{stem[kind]}.npz") for kind, r in results.items()]
    named = {names[kind]: r for kind, r in results.items()}
    marks = {names[kind]: f"diverged {why}" for kind, why in diverged.items()}
    notes: list[str] = []
    if write_plots:
        saved = plots.save_all(named, out, next(iter(scenarios.values())).obstacles,
                               diverged=marks)
        files += saved.written
        notes += [f"skipped {name}.png: {why}" for name, why in saved.skipped.items()]
        if more_plots is not None:
            files += more_plots(out)
    if write_replay:
        from .viz import Replay  # meshcat and Pinocchio's visualisers: only for a replay

        files.append(Replay(named, memory_limit=memory_limit, marks=marks).save_html(
            out / "replay.html"))
    with atomic_write(out / "metrics.json") as handle:
        handle.write((json.dumps(figures, indent=2) + "\n").encode())
    files.append(out / "metrics.json")
    text = "" if table is None else table(figures)
    files.append(write_index(out, title or ", ".join(named), text, files,
                             [f"the {label} run {why}" for label, why in marks.items()]))
    report = PairReport(results, figures, files, notes, names)
    if diverged:
        raise PairDiverged(report, out)
    return report


def _impact(figures: dict[str, Any], kind: str) -> str:
    peak = figures[kind]["peak_impact_force_z"]
    return f"{peak:.1f}" if figures[kind]["first_contact_time_z"] is not None else "no contact"


def _number(value: float | None, digits: int = 2) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def _impact_rows(v: dict[str, Any], c: dict[str, Any]) -> list[tuple[str, str, str]]:
    """The approach speed and K_d,z at the first surface contact, and the intended faces."""
    return [("approach speed at contact (m/s)", _number(v["impact_speed_z"]),
             _number(c["impact_speed_z"])),
            ("K_d,z at contact / at peak (N/m)",
             f"{_number(v['impact_stiffness_d_z'], 1)} / "
             f"{_number(v['impact_stiffness_d_peak_z'], 1)}",
             f"{_number(c['impact_stiffness_d_z'], 1)} / "
             f"{_number(c['impact_stiffness_d_peak_z'], 1)}"),
            ("every contact on its intended face", str(v["contacts_on_intended_faces"]),
             str(c["contacts_on_intended_faces"]))]


def _label(figures: dict[str, Any]) -> str:
    return "contact-aware" if LITERAL in figures else "variable c2"


def thesis_table(figures: dict[str, Any], branches: dict[str, str]) -> str:
    """The thesis pair's figures next to the seed's (docs/method.md §8)."""
    seed = SEED_FIGURES
    v, c = figures["variable"], figures["constant"]
    ratio = figures["impact_ratio_z"]
    short = "aware" if LITERAL in figures else "var"
    rows = [
        ("peak z impact force (N)", _impact(figures, "variable"), _impact(figures, "constant"),
         "26 / 52"),
        (f"impact ratio z ({short}/const)", "—" if ratio is None else f"{ratio:.2f}", "",
         "0.50"),
        *[(*row, "—") for row in _impact_rows(v, c)],
        ("peak |F_e| x / y / z (N)", fmt(v["peak_force"]), fmt(c["peak_force"]), "≤ 30 (x)"),
        ("‖u‖ joints 1/2/3 (N·m)", fmt(v["torque_norm"]), fmt(c["torque_norm"]),
         f"{fmt(seed['torque_norm']['variable'])} | {fmt(seed['torque_norm']['constant'])}"),
        ("TV joints 1/2/3 (N·m)", fmt(v["torque_tv"], 0), fmt(c["torque_tv"], 0),
         f"{fmt(seed['torque_tv']['variable'], 0)} | {fmt(seed['torque_tv']['constant'], 0)}"),
        ("RMS τ joints 1/2/3 (N·m)", fmt(v["torque_rms"], 2), fmt(c["torque_rms"], 2), "—"),
        ("peak |τ| joints 1/2/3 (N·m)", fmt(v["torque_peak"]), fmt(c["torque_peak"]),
         "≈ 50 (fig.)"),
        ("free tracking RMS x / y (mm)", fmt(v["tracking_rms_free"][:2], 2, 1e3),
         fmt(c["tracking_rms_free"][:2], 2, 1e3), "alike"),
        ("elbow branch at the end", branches["variable"], branches["constant"], "—"),
    ]
    if LITERAL in figures:
        literal = figures["impact_ratio_z_literal"]
        rows.insert(2, ("impact ratio z (literal var/const)",
                        "—" if literal is None else f"{literal:.2f}", "", "0.50"))
    head = ("figure", _label(figures), "constant c2", "seed (var / const)")
    return (columns(head, rows) + f"\n(sample period {v['sample_period'] * 1e3:g} ms; the "
            "seed's is not stated)")


def wall_table(figures: dict[str, Any], label: str | None = None) -> str:
    """The wall pair's figures; ``label`` heads the first law's column (default: "contact-aware"
    or "variable c2", from the figures)."""
    v, c = figures["variable"], figures["constant"]
    axes = "/".join(v.get("task_axes", ["x", "y", "z"]))
    rows = [("peak z impact force (N)", _impact(figures, "variable"),
             _impact(figures, "constant")),
            *_impact_rows(v, c),
            ("peak |F_e| x / y / z (N)", fmt(v["peak_force"]), fmt(c["peak_force"])),
            ("RMS τ per joint (N·m)", fmt(v["torque_rms"], 2), fmt(c["torque_rms"], 2)),
            ("peak |τ| per joint (N·m)", fmt(v["torque_peak"]), fmt(c["torque_peak"])),
            ("saturated fraction per joint", fmt(v["torque_saturated_fraction"], 2),
             fmt(c["torque_saturated_fraction"], 2)),
            (f"free tracking RMS {axes} (mm, mrad)", fmt(v["tracking_rms_free"], 2, 1e3),
             fmt(c["tracking_rms_free"], 2, 1e3))]
    return columns(("figure", label or _label(figures), "constant c2"), rows)


def _with_literal(literal: Scenario | None, out: str | Path,
                  progress: Callable[[str], ProgressCallback] | None,
                  memory_limit: int | str | None, engine: str = "python") -> tuple[
        dict[str, SimulationResult], Callable[[dict[str, SimulationResult], dict[str, Any]],
                                              None]]:
    """For a contact-aware pair: the literal variable law's run (none for ``literal=None``),
    made once ``out`` is known to be writable, and the ``extra`` step that adds its figures to
    ``metrics.json``."""
    if literal is not None:
        writable_folder(out)
    runs = {} if literal is None else {LITERAL: literal.run(
        progress=None if progress is None else progress("literal"), memory_limit=memory_limit,
        engine=engine)}

    def add(results: dict[str, SimulationResult], figures: dict[str, Any]) -> None:
        if not runs:
            return
        figures[LITERAL] = metrics.summary(runs[LITERAL])
        figures["impact_ratio_z_literal"] = metrics.impact_ratio(figures[LITERAL],
                                                                 figures["constant"])

    return runs, add


def _first_contact_plot(literal: dict[str, SimulationResult],
                        results: dict[str, SimulationResult]) -> Callable[[Path], list[Path]]:
    """The ``more_plots`` step of :func:`run_pair` for a pair: ``first_contact.png`` of the
    three laws when ``literal`` holds the literal law's run (a contact-aware pair), else
    nothing. ``results`` is filled with the pair's runs before the step runs."""
    def write(out: Path) -> list[Path]:
        if not literal:
            return []
        runs = {"constant c2": results["constant"], "literal variable c2": literal[LITERAL],
                "contact-aware": results["variable"]}
        return [plots.save_figure(plots.first_contact(runs), out / "first_contact.png")]
    return write


def _labels(contact_aware: bool) -> dict[str, str]:
    """The run names of a pair: the contact-aware law is "contact-aware", not "variable"."""
    return {"variable": "contact-aware" if contact_aware else "variable", "constant": "constant"}


def run_thesis(out: str | Path, duration: float = 10.0, blend: float = 0.0, seed: int = 0,
               progress: Callable[[str], ProgressCallback] | None = None,
               memory_limit: int | str | None = None,
               engine: str = "python",
               contact_aware: bool = False, write_plots: bool = True,
               write_replay: bool = True) -> tuple[PairReport, str]:
    """The thesis scenario (docs/method.md §7), variable (or, with ``contact_aware``, contact-aware)
    and constant c_2; returns the report and the table with the seed's figures alongside.
    ``write_plots``, ``write_replay``: see :func:`run_pair`."""
    def scenario(kind: str, aware: bool = False) -> Scenario:
        return scenarios.thesis(kind == "variable", blend=blend, duration=duration, seed=seed,
                                contact_aware=aware)

    pair = {kind: scenario(kind, contact_aware and kind == "variable") for kind in PAIR}
    literal, add_literal = _with_literal(scenario("variable") if contact_aware else None, out,
                                         progress, memory_limit, engine)
    branches: dict[str, str] = {}
    results: dict[str, SimulationResult] = {}

    def extra(runs: dict[str, SimulationResult], figures: dict[str, Any]) -> None:
        results.update(runs)
        for kind, r in runs.items():
            branches[kind] = figures[kind]["elbow_branch"] = scenarios.elbow_branch(r.q[-1])
        figures["scenario"] = {"duration": duration, "blend": blend, "seed": seed}
        if contact_aware:
            figures["scenario"]["contact_aware"] = True
        add_literal(runs, figures)

    report = run_pair(pair, out, progress, extra, memory_limit, engine, _labels(contact_aware),
                      write_plots, write_replay,
                      f"{pair['variable'].name} and {pair['constant'].name}",
                      lambda figures: thesis_table(figures, branches),
                      _first_contact_plot(literal, results))
    return report, thesis_table(report.figures, branches)


def run_wall(out: str | Path, robot: str = "panda", duration: float = 5.0, seed: int = 0,
             payload: float = 0.5, ee_frame: str | None = None,
             locked_joints: tuple[str, ...] | str = "auto", pose: bool = False,
             progress: Callable[[str], ProgressCallback] | None = None,
             memory_limit: int | str | None = None,
             engine: str = "python",
             contact_aware: bool = False, write_plots: bool = True,
             write_replay: bool = True) -> tuple[PairReport, str]:
    """"Push against a wall" (:func:`~hybrid_impedance.experiments.scenarios.wall`) on any
    fixed-base arm, variable (or, with ``contact_aware``, contact-aware) and constant c_2;
    returns the report and its table. ``write_plots``, ``write_replay``: see
    :func:`run_pair`."""
    def scenario(kind: str, aware: bool = False) -> Scenario:
        return scenarios.wall(robot, ee_frame=ee_frame, locked_joints=locked_joints,
                              variable_c2=kind == "variable", duration=duration, seed=seed,
                              payload=payload, pose=pose, contact_aware=aware)

    pair = {kind: scenario(kind, contact_aware and kind == "variable") for kind in PAIR}
    literal, add_literal = _with_literal(scenario("variable") if contact_aware else None, out,
                                         progress, memory_limit, engine)
    results: dict[str, SimulationResult] = {}

    def extra(runs: dict[str, SimulationResult], figures: dict[str, Any]) -> None:
        results.update(runs)
        figures["scenario"] = {"robot": robot, "duration": duration, "seed": seed,
                               "payload": payload, "pose": pose}
        if contact_aware:
            figures["scenario"]["contact_aware"] = True
        for kind, r in runs.items():
            figures[kind]["task_axes"] = list(r.task_axes)
        add_literal(runs, figures)

    report = run_pair(pair, out, progress, extra, memory_limit, engine, _labels(contact_aware),
                      write_plots, write_replay,
                      f"{pair['variable'].name} and {pair['constant'].name}", wall_table,
                      _first_contact_plot(literal, results))
    return report, wall_table(report.figures)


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
