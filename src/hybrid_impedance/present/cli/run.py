"""``hybrid-impedance run {thesis,wall} --out DIR ...``: a named scenario, variable (or, with
``--contact-aware``, contact-aware) and constant c_2, with its files
(:mod:`hybrid_impedance.present.reports`).

``hybrid-impedance run FILE.toml --out DIR``: a scenario file
(:mod:`hybrid_impedance.experiments.tune.scenario_file`, e.g. the tuner's ``best.toml``) as the
"variable" run, against its catalogue's constant c_2 with the thesis gains on the same scenario
(same arm, seed, payload and duration), with the same files as ``run wall``; the other options
are unused but ``--engine`` and ``--memory-limit``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ...experiments.sweep.study import NAMED_SCENARIOS
from ...experiments.tune.scenario_file import load_scenario_file
from ...model.errors import ParameterError
from ..reports import Progress, run_pair, run_thesis, run_wall, wall_table

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``run`` subcommand to ``subparsers`` (from ``add_subparsers``)."""
    parser = subparsers.add_parser("run", help="run a named scenario")
    parser.add_argument("scenario", metavar="{thesis,wall,FILE.toml}",
                        help="thesis: SPEC §7 on the COOL arm; wall: push against a wall, any "
                             "arm; FILE.toml: a scenario file (e.g. the tuner's best.toml)")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated time, s (default 10 for thesis, 5 for wall)")
    parser.add_argument("--blend", type=float, default=0.0, metavar="SECONDS",
                        help="thesis: blend the reference in from the start pose over SECONDS "
                             "(0: the literal scenario)")
    parser.add_argument("--robot", default="panda",
                        help="wall: a URDF path or an example-robot-data name (panda, ur5, ...)")
    parser.add_argument("--payload", type=float, default=0.5, help="wall: payload mass, kg")
    parser.add_argument("--ee-frame", default=None,
                        help="wall: end-effector frame (default: picked by name)")
    parser.add_argument("--lock", default="auto", metavar="JOINTS",
                        help="wall: comma-separated joints to lock, 'auto' (those named "
                             "*finger* or *gripper*) or 'none'")
    parser.add_argument("--pose", action="store_true",
                        help="wall: control the tool's orientation too (a 6-D task)")
    parser.add_argument("--contact-aware", action="store_true",
                        help="run the contact-aware ABSMC-PID (sensed selection and approach "
                             "shaping) against the constant c_2, and the literal variable c_2 "
                             "for first_contact.png")
    parser.add_argument("--seed", type=int, default=0, help="sensor-noise seed")
    parser.add_argument("--engine", default="python", metavar="NAME",
                        help="python (the reference), a compiled or MuJoCo engine where "
                             "installed, or auto (the fastest that can run the scenario)")
    parser.add_argument("--memory-limit", metavar="SIZE", default=None,
                        help="memory a run may plan to use, e.g. 2G (default: half of the "
                             "available memory, or HI_MEMORY_LIMIT)")
    return parser


def run(args: argparse.Namespace) -> int:
    """Execute the ``run`` subcommand parsed by :func:`add_parser`; returns the exit status."""
    if args.scenario.endswith(".toml"):
        return _run_file(args)
    if args.scenario not in ("thesis", "wall"):
        raise ParameterError(f"unknown scenario {args.scenario!r}: give thesis, wall or a "
                             "scenario file FILE.toml")
    if args.scenario == "thesis":
        duration = 10.0 if args.duration is None else args.duration
        if 0 < duration < args.blend:              # a bad duration: the scenario says so
            raise ParameterError(f"--blend {args.blend:g} s is longer than the run ({duration:g} "
                                 "s): the reference would still be blending in when it ends; "
                                 "give a blend of at most --duration, or 0 for none")
        report, table = run_thesis(args.out, duration, args.blend, args.seed, Progress,
                                   args.memory_limit, args.engine, args.contact_aware)
    else:
        lock = ("auto" if args.lock == "auto" else () if args.lock == "none"
                else tuple(args.lock.split(",")))
        duration = 5.0 if args.duration is None else args.duration
        report, table = run_wall(args.out, args.robot, duration, args.seed, args.payload,
                                 args.ee_frame, lock, args.pose, Progress, args.memory_limit,
                                 args.engine, args.contact_aware)
    print(table)
    for note in report.notes:
        print(note, file=sys.stderr)
    kind = "contact-aware" if args.contact_aware else "variable"
    print(f"wrote {args.out}/metrics.json, variable.npz ({kind}), constant.npz, replay.html and "
          "plots")
    return 0


def _run_file(args: argparse.Namespace) -> int:
    """``run FILE.toml``: the file's scenario against its catalogue's constant c_2."""
    spec, scenario = load_scenario_file(args.scenario)
    constant = NAMED_SCENARIOS[spec.catalogue](
        **{**spec.arguments, "variable_c2": False, "contact_aware": False}).controller
    pair = {"variable": scenario, "constant": scenario.replace(controller=constant)}
    report = run_pair(pair, args.out, Progress, memory_limit=args.memory_limit,
                      engine=args.engine)
    print(wall_table(report.figures))
    for note in report.notes:
        print(note, file=sys.stderr)
    print(f"wrote {args.out}/metrics.json, variable.npz ({args.scenario}), constant.npz "
          "(constant c2), replay.html and plots")
    return 0
