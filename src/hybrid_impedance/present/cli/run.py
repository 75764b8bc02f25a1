"""``hybrid-impedance run {thesis,wall} [--out DIR] ...``: a named scenario, variable (or, with
``--contact-aware``, contact-aware) and constant c_2, with its files
(:mod:`hybrid_impedance.present.reports`).

A run that diverges still writes what it has (its samples up to then, the plots and the replay,
marked) and exits with status 1; options of the other scenario are refused.

With a scenario file (``run FILE.toml``) every flag either overrides the file or is refused,
never dropped: ``--duration`` and ``--seed`` override the file's (they are applied after its
``[scenario.set]``, to both runs of the pair); ``--contact-aware`` and the options of ``thesis``
and ``wall`` (``--blend``, ``--robot``, ...) are refused, since the file's ``[scenario]`` table
says them (``contact_aware = true``); ``--engine``, ``--memory-limit``, ``--out``,
``--no-plots`` and ``--no-replay`` apply as to any run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ...model.errors import ParameterError
from ._common import (
    check_robot,
    joint_names,
    non_negative,
    non_negative_integer,
    positive_number,
    reject_options,
)

__all__ = ["add_parser", "run"]

_WALL_ONLY = {"robot": "--robot", "payload": "--payload", "ee_frame": "--ee-frame",
              "lock": "--lock", "pose": "--pose", "tuned": "--tuned"}
_THESIS_ONLY = {"blend": "--blend"}


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``run`` subcommand to ``subparsers`` (from ``add_subparsers``)."""
    parser = subparsers.add_parser(
        "run", help="run a named scenario (variable and constant c_2) and write its files",
        description="Run a named scenario twice (the variable c_2, or with --contact-aware the "
                    "contact-aware law, and the constant c_2) and write the runs (NPZ), "
                    "metrics.json, the plots, replay.html and index.html (all of it on one "
                    "page) into --out.")
    parser.add_argument("scenario", metavar="{thesis,wall,FILE.toml}",
                        help="thesis: docs/method.md §7 on the COOL arm; wall: push against a "
                             "table and a wall, any fixed-base arm (--robot); FILE.toml: a "
                             "scenario file (e.g. the tuner's best.toml) against its "
                             "catalogue's constant c_2")
    parser.add_argument("--out", type=Path, default=Path("out"), metavar="DIR",
                        help="output folder (default: ./out)")
    parser.add_argument("--duration", type=positive_number, default=None, metavar="SECONDS",
                        help="simulated time, s (default: 10 for thesis, 5 for wall, the "
                             "file's for FILE.toml, which this overrides)")
    parser.add_argument("--seed", type=non_negative_integer, default=None,
                        help="sensor-noise seed (default: 0, or the file's for FILE.toml, "
                             "which this overrides)")
    parser.add_argument("--contact-aware", action="store_true",
                        help="run the contact-aware ABSMC-PID (sensed selection and approach "
                             "shaping) against the constant c_2, and the literal variable c_2 "
                             "for first_contact.png (not with FILE.toml: write "
                             "contact_aware = true in its [scenario])")
    parser.add_argument("--engine", default="python", metavar="NAME",
                        help="python (the reference; default), compiled or mujoco where "
                             "installed, or auto (the fastest that can run the scenario)")
    parser.add_argument("--memory-limit", metavar="SIZE", default=None,
                        help="memory a run may plan to use, e.g. 2G (default: half of the "
                             "available memory, or HI_MEMORY_LIMIT)")
    parser.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    parser.add_argument("--no-replay", action="store_true", help="do not write replay.html")
    thesis = parser.add_argument_group("thesis only")
    thesis.add_argument("--blend", type=non_negative, default=None, metavar="SECONDS",
                        help="blend the reference in from the start pose over SECONDS "
                             "(default: 0, the literal scenario)")
    wall = parser.add_argument_group("wall only")
    wall.add_argument("--robot", default=None, metavar="NAME",
                      help="a URDF path, a bundled arm or an example-robot-data arm "
                           "(default: panda; 'hybrid-impedance robots' lists them)")
    wall.add_argument("--payload", type=non_negative, default=None, metavar="KG",
                      help="payload mass, kg (default: 0.5)")
    wall.add_argument("--ee-frame", default=None, metavar="FRAME",
                      help="end-effector frame (default: picked by name)")
    wall.add_argument("--lock", type=joint_names, default=None, metavar="JOINTS",
                      help="comma-separated joints to lock, 'auto' (those named *finger* or "
                           "*gripper*; default) or 'none'")
    wall.add_argument("--pose", action="store_true",
                      help="control the tool's orientation too (a 6-D task)")
    wall.add_argument("--tuned", action="store_true",
                      help="run the contact-aware ABSMC-PID with the settings tuned for this "
                           "arm (shipped in the package's data/tuned/ARM.toml) against the "
                           "constant c_2")
    return parser


def run(args: argparse.Namespace) -> int:
    """Execute the ``run`` subcommand parsed by :func:`add_parser`; returns the exit status."""
    if args.scenario.endswith(".toml"):
        reject_options(args, {**_WALL_ONLY, **_THESIS_ONLY}, "'run FILE.toml' (the file's "
                       "[scenario] table says the scenario)", "'run thesis' and 'run wall'")
        if args.contact_aware:
            raise ParameterError("--contact-aware does not apply to 'run FILE.toml': write "
                                 "contact_aware = true in the file's [scenario] table, or "
                                 "drop the flag")
        return _run_file(args)
    if args.scenario not in ("thesis", "wall"):
        raise ParameterError(f"unknown scenario {args.scenario!r}: give thesis, wall or a "
                             "scenario file FILE.toml")
    if args.scenario == "thesis":
        reject_options(args, _WALL_ONLY, "'run thesis' (the COOL arm)", "'run wall'")
        duration, blend = args.duration or 10.0, args.blend or 0.0
        if duration < blend:
            raise ParameterError(f"--blend {blend:g} s is longer than the run ({duration:g} "
                                 "s): the reference would still be blending in when it ends; "
                                 "give a blend of at most --duration, or 0 for none")
    else:
        reject_options(args, _THESIS_ONLY, "'run wall' (it always blends in over 1 s)",
                       "'run thesis'")
        check_robot(args.robot or "panda")
        if args.tuned:
            return _run_tuned(args)
    from ..reports import PairDiverged, Progress, run_thesis, run_wall

    seed = 0 if args.seed is None else args.seed
    try:
        if args.scenario == "thesis":
            report, table = run_thesis(args.out, args.duration or 10.0, args.blend or 0.0,
                                       seed, Progress, args.memory_limit, args.engine,
                                       args.contact_aware, not args.no_plots,
                                       not args.no_replay)
        else:
            report, table = run_wall(args.out, args.robot or "panda", args.duration or 5.0,
                                     seed, 0.5 if args.payload is None else args.payload,
                                     args.ee_frame, args.lock or "auto", args.pose, Progress,
                                     args.memory_limit, args.engine, args.contact_aware,
                                     not args.no_plots, not args.no_replay)
    except PairDiverged as err:
        print(_table(args.scenario, err.report))
        raise
    print(table)
    for note in report.notes:
        print(note, file=sys.stderr)
    runs = ", ".join(f"{label}.npz" for label in report.labels.values())
    extras = [name for name, skip in (("plots", args.no_plots), ("replay.html", args.no_replay))
              if not skip]
    print(f"wrote {args.out}/index.html, metrics.json, {runs}"
          + "".join(f", {name}" for name in extras))
    return 0


def _table(scenario: str, report: Any) -> str:
    """The table of a pair that diverged (the elbow branch of the thesis from its figures)."""
    from ..reports import thesis_table, wall_table

    if scenario == "thesis":
        return thesis_table(report.figures, {kind: report.figures[kind]["elbow_branch"]
                                             for kind in ("variable", "constant")})
    return wall_table(report.figures)


def _run_tuned(args: argparse.Namespace) -> int:
    """``run wall --robot ARM --tuned``: the arm's shipped tuned settings
    (:func:`~hybrid_impedance.experiments.tuned.tuned_wall`, with ``--duration``, ``--seed``
    and ``--payload``) against the constant c_2, as ``run FILE.toml`` runs a file."""
    for flag, given in (("--contact-aware", args.contact_aware), ("--pose", args.pose),
                        ("--ee-frame", args.ee_frame is not None),
                        ("--lock", args.lock is not None)):
        if given:
            raise ParameterError(f"{flag} does not apply with --tuned: the tuned settings are "
                                 "the contact-aware law on the arm's default 3-D wall "
                                 "scenario; drop one of them")
    from ...experiments.catalogue import wall
    from ...experiments.tuned import tuned_file, tuned_wall

    robot = args.robot or "panda"
    path = tuned_file(robot)
    scenario = tuned_wall(robot, duration=args.duration or 5.0,
                          seed=0 if args.seed is None else args.seed,
                          payload=0.5 if args.payload is None else args.payload)
    constant = wall(robot, variable_c2=False).controller
    return _run_scenario(args, scenario, constant, f"tuned {robot}", str(path))


def _run_file(args: argparse.Namespace) -> int:
    """``run FILE.toml``: the file's scenario (the "variable" run; ``--duration`` and
    ``--seed`` override the file's) against its catalogue's constant c_2 (:func:`_run_scenario`).
    """
    from ...experiments.sweep.study import NAMED_SCENARIOS
    from ...experiments.tune.scenario_file import load_scenario_file
    from ...model.serialization import checked_call

    overrides = {name: value for name, value in (("duration", args.duration),
                                                 ("seed", args.seed)) if value is not None}
    spec, scenario = load_scenario_file(args.scenario, overrides)
    constant = checked_call(NAMED_SCENARIOS[spec.catalogue],
                            {**spec.arguments, "variable_c2": False, "contact_aware": False},
                            "[scenario]").controller
    return _run_scenario(args, scenario, constant, Path(args.scenario).name, args.scenario)


def _run_scenario(args: argparse.Namespace, scenario: Any, constant: Any, name: str,
                  source: str) -> int:
    """``scenario`` (from ``source``) against the ``constant`` c_2 law (its catalogue's, with
    the thesis gains) on the same scenario (same arm, seed, payload and duration), with the
    files ``run wall`` writes: ``variable.npz`` and ``constant.npz``, the runs labelled
    ``name`` and "constant c_2" in the plots, the replay and ``index.html`` (with the table
    printed here)."""
    from ..reports import Progress, run_pair, wall_table

    pair = {"variable": scenario, "constant": scenario.replace(controller=constant)}

    def table(figures: dict[str, Any]) -> str:
        return wall_table(figures, name)

    report = run_pair(pair, args.out, Progress, memory_limit=args.memory_limit,
                      engine=args.engine, labels={"variable": name, "constant": "constant c_2"},
                      write_plots=not args.no_plots, write_replay=not args.no_replay,
                      title=f"{name} against constant c_2", table=table,
                      stems={"variable": "variable", "constant": "constant"})
    print(table(report.figures))
    for note in report.notes:
        print(note, file=sys.stderr)
    print(f"wrote {args.out}/index.html, metrics.json, variable.npz ({source}), "
          "constant.npz (constant c_2)")
    return 0
