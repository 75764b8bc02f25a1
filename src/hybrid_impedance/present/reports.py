"""The experiments the command line runs, as functions a notebook can call too: a pair of
scenarios (variable and constant c_2) with their files.

``run_thesis(out)`` is ``hybrid-impedance run thesis --out OUT``; ``run_wall(out, "panda")`` is
``hybrid-impedance run wall --robot panda --out OUT``. Each writes ``variable.npz``,
``constant.npz`` (with ``.json`` metadata), ``metrics.json``, the PNG plots and ``replay.html``
into the folder, and returns the figures and the text table.

With ``contact_aware=True`` (``--contact-aware``) the "variable" run is the contact-aware
configuration (:func:`~hybrid_impedance.experiments.catalogue.contact_aware_options`), so
``impact_ratio_z`` is contact-aware / constant; the seed's literal variable law runs too, for
``first_contact.png`` (F_z, ż, s_z and K_d,z around the first contact of the three laws) and
the ``literal_variable`` and ``impact_ratio_z_literal`` entries of ``metrics.json``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..analysis import metrics
from ..experiments import catalogue
from ..experiments.scenario import Scenario
from ..experiments.seed_figures import SEED_FIGURES
from ..plant.result import SimulationResult, atomic_write, writable_folder
from ..plant.simulation import ProgressCallback
from . import plots
from .text import columns, fmt
from .viz import Replay

__all__ = ["PairReport", "run_pair", "run_thesis", "run_wall", "thesis_table", "wall_table"]

PAIR = ("variable", "constant")
LITERAL = "literal_variable"
"""Key of the seed's literal variable law in ``metrics.json`` of a contact-aware pair."""


@dataclass(frozen=True)
class PairReport:
    """What :func:`run_pair` computed and wrote.

    Attributes
    ----------
    results : the two runs by kind ("variable", "constant").
    figures : the content of ``metrics.json``: :func:`~hybrid_impedance.analysis.metrics.
        summary` of each run, ``impact_ratio_z`` (variable / constant, None without contact)
        and what the caller added.
    files : every file written.
    notes : figures skipped, and why.
    """

    results: dict[str, SimulationResult]
    figures: dict[str, Any]
    files: list[Path]
    notes: list[str]


def run_pair(scenarios: Mapping[str, Scenario], out: str | Path,
             progress: Callable[[str], ProgressCallback] | None = None,
             extra: Callable[[dict[str, SimulationResult], dict[str, Any]], None] | None = None,
             memory_limit: int | str | None = None, engine: str = "python") -> PairReport:
    """Run ``{"variable": ..., "constant": ...}`` and write both runs, ``metrics.json``, the
    plots and ``replay.html`` into ``out``.

    ``progress(kind)`` makes the progress callback of each run; ``extra(results, figures)``
    may add figures to ``metrics.json`` before it is written. The folder is checked to be
    writable before the runs start, and every file is written under a temporary name and moved
    into place, so a failure leaves no half-written file; ``memory_limit`` bounds each run's log
    and the replay (:mod:`hybrid_impedance.model.resources`); ``engine`` runs them
    (:mod:`hybrid_impedance.experiments.engines`).
    """
    out = writable_folder(out)
    results: dict[str, SimulationResult] = {}
    figures: dict[str, Any] = {}
    for kind, scenario in scenarios.items():
        result = scenario.run(progress=None if progress is None else progress(kind),
                              memory_limit=memory_limit, engine=engine)
        results[kind] = result
        figures[kind] = metrics.summary(result)
    figures["impact_ratio_z"] = metrics.impact_ratio(figures["variable"], figures["constant"])
    if extra is not None:
        extra(results, figures)
    files = [r.save(out / f"{kind}.npz") for kind, r in results.items()]
    saved = plots.save_all(results, out, next(iter(scenarios.values())).obstacles)
    files += saved.written
    files.append(Replay(results, memory_limit=memory_limit).save_html(out / "replay.html"))
    with atomic_write(out / "metrics.json") as handle:
        handle.write((json.dumps(figures, indent=2) + "\n").encode())
    files.append(out / "metrics.json")
    notes = [f"skipped {name}.png: {why}" for name, why in saved.skipped.items()]
    return PairReport(results, figures, files, notes)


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
    """The thesis pair's figures next to the seed's (SPEC §8)."""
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


def wall_table(figures: dict[str, Any]) -> str:
    """The wall pair's figures."""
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
    return columns(("figure", _label(figures), "constant c2"), rows)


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


def _first_contact_figure(report: PairReport, literal: dict[str, SimulationResult],
                          out: str | Path) -> None:
    """Write ``first_contact.png`` of the three laws of a contact-aware pair."""
    if literal:
        runs = {"constant c2": report.results["constant"],
                "literal variable c2": literal[LITERAL],
                "contact-aware": report.results["variable"]}
        report.files.append(plots.save_figure(plots.first_contact(runs),
                                              Path(out) / "first_contact.png"))


def run_thesis(out: str | Path, duration: float = 10.0, blend: float = 0.0, seed: int = 0,
               progress: Callable[[str], ProgressCallback] | None = None,
               memory_limit: int | str | None = None,
               engine: str = "python",
               contact_aware: bool = False) -> tuple[PairReport, str]:
    """The thesis scenario (SPEC §7), variable (or, with ``contact_aware``, contact-aware)
    and constant c_2; returns the report and the table with the seed's figures alongside."""
    def scenario(kind: str, aware: bool = False) -> Scenario:
        return catalogue.thesis(kind == "variable", blend=blend, duration=duration, seed=seed,
                                contact_aware=aware)

    pair = {kind: scenario(kind, contact_aware and kind == "variable") for kind in PAIR}
    literal, add_literal = _with_literal(scenario("variable") if contact_aware else None, out,
                                         progress, memory_limit, engine)
    branches: dict[str, str] = {}

    def extra(results: dict[str, SimulationResult], figures: dict[str, Any]) -> None:
        for kind, r in results.items():
            branches[kind] = figures[kind]["elbow_branch"] = catalogue.elbow_branch(r.q[-1])
        figures["scenario"] = {"duration": duration, "blend": blend, "seed": seed}
        if contact_aware:
            figures["scenario"]["contact_aware"] = True
        add_literal(results, figures)

    report = run_pair(pair, out, progress, extra, memory_limit, engine)
    _first_contact_figure(report, literal, out)
    return report, thesis_table(report.figures, branches)


def run_wall(out: str | Path, robot: str = "panda", duration: float = 5.0, seed: int = 0,
             payload: float = 0.5, ee_frame: str | None = None,
             locked_joints: tuple[str, ...] | str = "auto", pose: bool = False,
             progress: Callable[[str], ProgressCallback] | None = None,
             memory_limit: int | str | None = None,
             engine: str = "python",
             contact_aware: bool = False) -> tuple[PairReport, str]:
    """"Push against a wall" (:func:`~hybrid_impedance.experiments.catalogue.wall`) on any
    fixed-base arm, variable (or, with ``contact_aware``, contact-aware) and constant c_2;
    returns the report and its table."""
    def scenario(kind: str, aware: bool = False) -> Scenario:
        return catalogue.wall(robot, ee_frame=ee_frame, locked_joints=locked_joints,
                              variable_c2=kind == "variable", duration=duration, seed=seed,
                              payload=payload, pose=pose, contact_aware=aware)

    pair = {kind: scenario(kind, contact_aware and kind == "variable") for kind in PAIR}
    literal, add_literal = _with_literal(scenario("variable") if contact_aware else None, out,
                                         progress, memory_limit, engine)

    def extra(results: dict[str, SimulationResult], figures: dict[str, Any]) -> None:
        figures["scenario"] = {"robot": robot, "duration": duration, "seed": seed,
                               "payload": payload, "pose": pose}
        if contact_aware:
            figures["scenario"]["contact_aware"] = True
        for kind, r in results.items():
            figures[kind]["task_axes"] = list(r.task_axes)
        add_literal(results, figures)

    report = run_pair(pair, out, progress, extra, memory_limit, engine)
    _first_contact_figure(report, literal, out)
    return report, wall_table(report.figures)


class Progress:
    """One-line progress on stderr: label, percent of simulated time, wall time."""

    def __init__(self, label: str, stream: Any = None) -> None:
        import sys

        self.label, self.started, self.last = label, time.perf_counter(), -1
        self.stream = sys.stderr if stream is None else stream

    def __call__(self, t: float, duration: float) -> None:
        percent = int(100 * t / duration)
        if percent // 5 != self.last // 5 or percent == 100:
            self.last = percent
            wall = time.perf_counter() - self.started
            end = "\n" if percent >= 100 else ""
            print(f"\r  {self.label:<10} {percent:3d} %  t = {t:5.2f} s  ({wall:4.1f} s wall)",
                  end=end, file=self.stream, flush=True)
