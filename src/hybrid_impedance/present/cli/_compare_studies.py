"""The body of ``hybrid-impedance compare`` (:mod:`.compare` parses and dispatches here, so
that the heavy imports below load only for a run): each study's runs, text table, CSV/JSON
table, figures, replay and ``index.html``."""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from ...experiments import compare, tables
from ...experiments.run_service import Comparison, Run, run_scenarios
from ...experiments.scenario import Scenario
from ...experiments.scenarios import defaults
from ...experiments.seed_figures import SEED_FIGURES, SEED_TABLE_3_2
from ...model.serialization import to_jsonable
from ...plant.run_info import ran_on
from .. import plots
from ..text import columns
from ..viz import Replay

__all__ = ["STUDIES"]


def _report(outcome: Run) -> None:
    info = outcome.result.info
    wall = float("nan") if info.wall_time_s is None else info.wall_time_s
    engine = ran_on(info.engine or "python", info.engine_path)
    print(f"  {outcome.name:<20} {outcome.status}  ({wall:.1f} s wall, {engine})",
          file=sys.stderr)


def _run(scenarios: Mapping[str, Scenario], engine: str | None) -> Comparison:
    """Run a study's scenarios (on Python unless ``--engine`` says), a status line each."""
    return run_scenarios(scenarios, engine or "python", report=_report)


def _cell(value: Any, scale: float = 1.0, digits: int = 3) -> str:
    if value is None:
        return "—"
    if isinstance(value, (bool, str)):
        return str(value)
    return f"{value * scale:.{digits}g}"


def _write_table(rows: list[dict[str, Any]], out: Path, about: dict[str, Any]) -> list[Path]:
    """``table.csv`` (one line per row) and ``table.json`` (``about`` and the rows)."""
    names = list(dict.fromkeys(key for row in rows for key in row))
    csv_path, json_path = out / "table.csv", out / "table.json"
    with csv_path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=names)
        writer.writeheader()
        writer.writerows(rows)
    json_path.write_text(json.dumps({**about, "rows": rows}, indent=2) + "\n")
    return [csv_path, json_path]


def _save_runs(outcomes: Mapping[str, Run], out: Path) -> list[Path]:
    return [o.result.save(out / f"{name}.npz") for name, o in outcomes.items()]


def _save(fig: Figure, path: Path) -> Path:
    return plots.save_figure(fig, path)


def _marks(outcomes: Mapping[str, Run]) -> dict[str, str]:
    """``{name: "diverged at ..."}`` of the runs that diverged (marked in plots and replay)."""
    return {name: o.status for name, o in outcomes.items() if o.diverged is not None}


def _joint_space_figures(outcomes: Mapping[str, Run], out: Path) -> list[Path]:
    """Torques per joint, one panel per controller (the seed's Figure 3.2), and |q − q_d|."""
    results = {name: o.result for name, o in outcomes.items()}
    n = next(iter(results.values())).tau.shape[1]
    written = [_save(plots.torque_panels(results, j), out / f"torques_joint{j + 1}.png")
               for j in range(n)]
    written.append(_save(plots.joint_errors(results), out / "errors.png"))
    return written


def _joint_space_text(rows: list[dict[str, Any]]) -> str:
    seed = SEED_TABLE_3_2
    header = ["controller", "joint", "RMS e (mrad)", "max e (mrad)", "‖u‖", "TV", "RMS τ",
              "peak τ", "‖u‖ @10ms", "TV @10ms", "seed ‖u‖", "seed TV", "status"]
    body = []
    for r in rows:
        ref = seed.get(r["controller"])
        j = r["joint"] - 1
        body.append([r["controller"], str(r["joint"]), _cell(r["tracking_rms"], 1e3),
                     _cell(r["max_error"], 1e3), _cell(r["torque_norm"]), _cell(r["torque_tv"]),
                     _cell(r["torque_rms"]), _cell(r["torque_peak"]),
                     _cell(r["torque_norm_decimated"]), _cell(r["torque_tv_decimated"]),
                     _cell(ref and ref["torque_norm"][j]), _cell(ref and ref["torque_tv"][j]),
                     r["status"]])
    r0 = rows[0]
    return (columns(header, body) + f"\n(torques in N·m at a sample period of "
            f"{r0['sample_period'] * 1e3:g} ms, '@10ms' on every "
            f"{round(r0['decimated_period'] / r0['sample_period'])}th sample; errors after "
            f"t = {r0['settle']:g} s; the seed's sample period is not stated)")


def _contact_text(rows: list[dict[str, Any]]) -> str:
    seed = SEED_FIGURES
    lines = [("status", "status", 1.0), ("peak impact F x (N)", "peak_impact_force_x", 1.0),
             ("peak impact F z (N)", "peak_impact_force_z", 1.0),
             ("steady F_x, last 2 s (N)", "steady_force_x", 1.0),
             ("steady F_z, last 2 s (N)", "steady_force_z", 1.0),
             *((f"free tracking RMS {a} (mm)", f"tracking_rms_free_{a}", 1e3) for a in "xyz"),
             *((f"{label} joint {j} (N·m)", f"{key}_j{j}", 1.0)
               for label, key in (("‖u‖", "torque_norm"), ("TV", "torque_tv"),
                                  ("RMS τ", "torque_rms"), ("peak |τ|", "torque_peak"))
               for j in (1, 2, 3)),
             ("elbow branch at the end", "elbow_branch", 1.0),
             ("contacts on intended faces", "contact_faces_ok", 1.0)]
    seeds = {"peak_impact_force_z": "26 / 52", "peak_impact_force_x": "≤ 30",
             **{f"torque_norm_j{j + 1}": f"{seed['torque_norm']['variable'][j]:g} / "
                f"{seed['torque_norm']['constant'][j]:g}" for j in range(3)},
             **{f"torque_tv_j{j + 1}": f"{seed['torque_tv']['variable'][j]:g} / "
                f"{seed['torque_tv']['constant'][j]:g}" for j in range(3)}}
    header = ["figure", *(r["controller"] for r in rows), "seed (var / const)"]
    body = [[label, *(_cell(r[key], scale) for r in rows), seeds.get(key, "")]
            for label, key, scale in lines]
    return (columns(header, body) + f"\n(sample period {rows[0]['sample_period'] * 1e3:g} "
            "ms; F_e is the force on the environment: pressing on the surface is F_z < 0; the "
            "seed's sample period is not stated)")


def _run_joint_space(args: argparse.Namespace) -> tuple[str, list[Path]]:
    duration = defaults(compare.joint_space_study, {"duration": args.duration})["duration"]
    outcomes = _run(compare.joint_space_study(duration, args.seed), args.engine)
    rows = tables.joint_space_table(outcomes, compare.JOINT_SPACE_SETTLE)
    about = {"study": "joint-space", "duration": duration, "seed": args.seed,
             "seed_table_3_2": SEED_TABLE_3_2}
    text = _joint_space_text(rows)
    print(text)
    return text, [*_write_table(rows, args.out, about),
                  *_joint_space_figures(outcomes, args.out), *_save_runs(outcomes, args.out)]


def _run_contact(args: argparse.Namespace) -> tuple[str, list[Path]]:
    duration, blend = defaults(compare.contact_study, {"duration": args.duration,
                                                       "blend": args.blend}).values()
    outcomes = _run(compare.contact_study(blend, duration, args.seed), args.engine)
    rows = tables.contact_table(outcomes)
    about = {"study": "contact", "duration": duration, "blend": blend,
             "seed": args.seed,
             "seed_figures": SEED_FIGURES}
    text = _contact_text(rows)
    print(text)
    runs = {name: o.result for name, o in outcomes.items()}
    marks = _marks(outcomes)
    return text, [*_write_table(rows, args.out, about),
                  _save(plots.forces(runs, diverged=marks), args.out / "forces.png"),
                  _save(plots.torques(runs, diverged=marks), args.out / "torques.png"),
                  *_save_runs(outcomes, args.out)]


_ENGINE_LINES = (
    ("status", "status", 1.0, 3), ("peak impact F_z (N)", "peak_impact_force_z", 1.0, 3),
    ("impact ratio z (var/const)", "impact_ratio_z", 1.0, 2),
    *((f"peak |F_e| {a} (N)", f"peak_force_{a}", 1.0, 3) for a in "xyz"),
    *((f"steady F_{a}, last 2 s (N)", f"steady_force_{a}", 1.0, 3) for a in "xyz"),
    ("surface lift-offs", "surface_lift_offs", 1.0, 3),
    *((f"{label} joint {j} (N·m)", f"{key}_j{j}", 1.0, 4)
      for label, key in (("‖u‖", "torque_norm"), ("TV", "torque_tv"), ("peak |τ|", "torque_peak"))
      for j in (1, 2, 3)),
    *((f"free tracking RMS {a} (mm)", f"tracking_rms_free_{a}", 1e3, 3) for a in "xyz"),
    ("elbow branch at the end", "elbow_branch", 1.0, 3),
    ("contacts on intended faces", "contact_faces_ok", 1.0, 3),
    ("wall time (s)", "wall_time_s", 1.0, 3))


def _engine_text(rows: list[dict[str, Any]]) -> str:
    plants = list(dict.fromkeys(r["engine"] for r in rows))
    blocks = []
    for kind in ("variable", "constant"):
        by_plant = {r["engine"]: r for r in rows if r["c2"] == kind}
        body = [[label, *(_cell(by_plant[p].get(key), scale, digits) if p in by_plant else "—"
                          for p in plants)] for label, key, scale, digits in _ENGINE_LINES]
        body[0][1:] = [status.split(":")[0] for status in body[0][1:]]   # the reason: in the log
        blocks.append(columns([f"{kind} c2", *plants], body))
    return ("\n\n".join(blocks) + f"\n(sample period {rows[0]['sample_period'] * 1e3:g} ms; F_e is "
            "the force on the environment: pressing on the surface is F_z < 0)")


def _run_engines(args: argparse.Namespace) -> tuple[str, list[Path]]:
    duration, blend = defaults(compare.engine_study, {"duration": args.duration,
                                                      "blend": args.blend}).values()
    scenarios, engines = compare.engine_study(blend, duration, args.seed)
    outcomes = run_scenarios(scenarios, engines=engines, report=_report)
    rows = tables.engine_table(outcomes)
    about = {"study": "engines", "duration": duration, "blend": blend,
             "seed": args.seed,
             "plants": {label: {"engine": engine, "mujoco": to_jsonable(settings)}
                        for label, (engine, settings) in compare.ENGINE_PLANTS.items()}}
    text = _engine_text(rows)
    print(text)
    written = _write_table(rows, args.out, about)
    for kind in ("variable", "constant"):
        chosen = {name.rsplit("-", 1)[0]: o for name, o in outcomes.items()
                  if name.endswith(kind)}
        runs = {name: o.result for name, o in chosen.items()}
        marks = _marks(chosen)
        written.append(_save(plots.forces(runs, axes=(0, 1, 2), diverged=marks),
                             args.out / f"forces_{kind}.png"))
        if kind == "variable" and not args.no_replay:
            written.append(Replay(runs, marks=marks).save_html(args.out / "replay.html"))
    return text, [*written, *_save_runs(outcomes, args.out)]


STUDIES = {"joint-space": _run_joint_space, "contact": _run_contact, "engines": _run_engines}
"""Each study's runs and files: ``STUDIES[name](args)`` returns its text table and the files
written."""
