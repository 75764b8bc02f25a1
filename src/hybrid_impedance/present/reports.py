"""The experiments the command line runs, as functions a notebook can call too: a pair of
scenarios (variable and constant c_2) with their files.

``run_thesis(out)`` is ``hybrid-impedance run thesis --out OUT``; ``run_wall(out, "panda")`` is
``hybrid-impedance run wall --robot panda --out OUT``. Each writes ``variable.npz``,
``constant.npz`` (with ``.json`` metadata), ``metrics.json``, the PNG plots and ``replay.html``
into the folder, and returns the figures and the text table.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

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
        figures[kind]["torque_saturated_fraction"] = np.mean(
            result.tau != result.tau_applied, axis=0).tolist()
    const_peak = figures["constant"]["peak_impact_force_z"]
    figures["impact_ratio_z"] = (figures["variable"]["peak_impact_force_z"] / const_peak
                                 if const_peak else None)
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


def thesis_table(figures: dict[str, Any], branches: dict[str, str]) -> str:
    """The thesis pair's figures next to the seed's (SPEC §8)."""
    seed = SEED_FIGURES
    v, c = figures["variable"], figures["constant"]
    ratio = figures["impact_ratio_z"]
    rows = [
        ("peak z impact force (N)", _impact(figures, "variable"), _impact(figures, "constant"),
         "26 / 52"),
        ("impact ratio z (var/const)", "—" if ratio is None else f"{ratio:.2f}", "", "0.50"),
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
    head = ("figure", "variable c2", "constant c2", "seed (var / const)")
    return (columns(head, rows) + f"\n(sample period {v['sample_period'] * 1e3:g} ms; the "
            "seed's is not stated)")


def wall_table(figures: dict[str, Any]) -> str:
    """The wall pair's figures."""
    v, c = figures["variable"], figures["constant"]
    axes = "/".join(v.get("task_axes", ["x", "y", "z"]))
    rows = [("peak z impact force (N)", _impact(figures, "variable"),
             _impact(figures, "constant")),
            ("peak |F_e| x / y / z (N)", fmt(v["peak_force"]), fmt(c["peak_force"])),
            ("RMS τ per joint (N·m)", fmt(v["torque_rms"], 2), fmt(c["torque_rms"], 2)),
            ("peak |τ| per joint (N·m)", fmt(v["torque_peak"]), fmt(c["torque_peak"])),
            ("saturated fraction per joint", fmt(v["torque_saturated_fraction"], 2),
             fmt(c["torque_saturated_fraction"], 2)),
            (f"free tracking RMS {axes} (mm, mrad)", fmt(v["tracking_rms_free"], 2, 1e3),
             fmt(c["tracking_rms_free"], 2, 1e3))]
    return columns(("figure", "variable c2", "constant c2"), rows)


def run_thesis(out: str | Path, duration: float = 10.0, blend: float = 0.0, seed: int = 0,
               progress: Callable[[str], ProgressCallback] | None = None,
               memory_limit: int | str | None = None,
               engine: str = "python") -> tuple[PairReport, str]:
    """The thesis scenario (SPEC §7), variable and constant c_2; returns the report and the
    table with the seed's figures alongside."""
    pair = {kind: catalogue.thesis(kind == "variable", blend=blend, duration=duration,
                                   seed=seed) for kind in PAIR}
    branches: dict[str, str] = {}

    def extra(results: dict[str, SimulationResult], figures: dict[str, Any]) -> None:
        for kind, r in results.items():
            branches[kind] = figures[kind]["elbow_branch"] = catalogue.elbow_branch(r.q[-1])
        figures["scenario"] = {"duration": duration, "blend": blend, "seed": seed}

    report = run_pair(pair, out, progress, extra, memory_limit, engine)
    return report, thesis_table(report.figures, branches)


def run_wall(out: str | Path, robot: str = "panda", duration: float = 5.0, seed: int = 0,
             payload: float = 0.5, ee_frame: str | None = None,
             locked_joints: tuple[str, ...] | str = "auto", pose: bool = False,
             progress: Callable[[str], ProgressCallback] | None = None,
             memory_limit: int | str | None = None,
             engine: str = "python") -> tuple[PairReport, str]:
    """"Push against a wall" (:func:`~hybrid_impedance.experiments.catalogue.wall`) on any
    fixed-base arm, variable and constant c_2; returns the report and its table."""
    pair = {kind: catalogue.wall(robot, ee_frame=ee_frame, locked_joints=locked_joints,
                                 variable_c2=kind == "variable", duration=duration, seed=seed,
                                 payload=payload, pose=pose) for kind in PAIR}

    def extra(results: dict[str, SimulationResult], figures: dict[str, Any]) -> None:
        figures["scenario"] = {"robot": robot, "duration": duration, "seed": seed,
                               "payload": payload, "pose": pose}
        for kind, r in results.items():
            figures[kind]["task_axes"] = list(r.task_axes)

    report = run_pair(pair, out, progress, extra, memory_limit, engine)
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
