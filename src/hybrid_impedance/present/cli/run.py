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
import ast
import functools
import re
import sys
from pathlib import Path
from typing import Any

from ...model.errors import ParameterError
from ...model.files import SCRIPT, read_input
from ._common import (
    check_robot,
    joint_names,
    non_negative,
    non_negative_integer,
    positive_number,
    reject_options,
)

__all__ = ["add_parser", "catalogue_default", "run"]

_WALL_ONLY = {"robot": "--robot", "payload": "--payload", "ee_frame": "--ee-frame",
              "lock": "--lock", "pose": "--pose", "tuned": "--tuned"}
_THESIS_ONLY = {"blend": "--blend"}


_CATALOGUE = Path(__file__).parents[2] / "experiments" / "scenarios.py"


@functools.cache
def _catalogue_source() -> ast.Module:
    """The catalogue's source, parsed once per process."""
    return ast.parse(read_input(_CATALOGUE, SCRIPT).decode("utf-8"))


@functools.cache
def catalogue_default(scenario: str, option: str) -> Any:
    """The default of ``option`` of the catalogue's ``scenario`` function ("thesis", "wall"),
    read from the signature in its source, the one place it is written
    (:func:`~hybrid_impedance.experiments.scenarios.default` reads the same), without
    importing the catalogue (NumPy, Pinocchio) for a flag's help or check."""
    function = next(node for node in _catalogue_source().body
                    if isinstance(node, ast.FunctionDef) and node.name == scenario)
    arguments = function.args
    named = arguments.args[len(arguments.args) - len(arguments.defaults):]
    pairs = [*zip(named, arguments.defaults, strict=True),
             *zip(arguments.kwonlyargs, arguments.kw_defaults, strict=True)]
    return next(ast.literal_eval(value) for argument, value in pairs
                if argument.arg == option and value is not None)


class _CatalogueDefaults(argparse.HelpFormatter):
    """Writes the catalogue's default of each option into its help (``{thesis.duration}``,
    :func:`catalogue_default`)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = super()._get_help_string(action)
        if text is None or "{" not in text:
            return text

        def shown(match: re.Match[str]) -> str:
            value = catalogue_default(match[1], match[2])
            return f"{value:g}" if isinstance(value, float) else str(value)

        return re.sub(r"\{(thesis|wall)\.(\w+)\}", shown, text)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``run`` subcommand to ``subparsers`` (from ``add_subparsers``)."""
    parser = subparsers.add_parser(
        "run", help="run a named scenario (variable and constant c_2) and write its files",
        description="Run a named scenario twice (the variable c_2, or with --contact-aware the "
                    "contact-aware law, and the constant c_2) and write the runs (NPZ), "
                    "metrics.json, the plots, replay.html and index.html (all of it on one "
                    "page) into --out.", formatter_class=_CatalogueDefaults)
    parser.add_argument("scenario", metavar="{thesis,wall,FILE.toml}",
                        help="thesis: docs/method.md §7 on the COOL arm; wall: push against a "
                             "table and a wall, any fixed-base arm (--robot); FILE.toml: a "
                             "scenario file (e.g. the tuner's best.toml) against its "
                             "catalogue's constant c_2")
    parser.add_argument("--out", type=Path, default=Path("out"), metavar="DIR",
                        help="output folder (default: ./out)")
    parser.add_argument("--duration", type=positive_number, default=None, metavar="SECONDS",
                        help="simulated time, s (default: {thesis.duration} for thesis, "
                             "{wall.duration} for wall, the file's for FILE.toml, which this "
                             "overrides)")
    parser.add_argument("--seed", type=non_negative_integer, default=None,
                        help="sensor-noise seed (default: {thesis.seed}, or the file's for "
                             "FILE.toml, which this overrides)")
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
                             "(default: {thesis.blend}, the literal scenario)")
    wall = parser.add_argument_group("wall only")
    wall.add_argument("--robot", default=None, metavar="NAME",
                      help="a URDF path, a bundled arm or an example-robot-data arm "
                           "(default: {wall.robot}; 'hybrid-impedance robots' lists them)")
    wall.add_argument("--payload", type=non_negative, default=None, metavar="KG",
                      help="payload mass, kg (default: {wall.payload})")
    wall.add_argument("--ee-frame", default=None, metavar="FRAME",
                      help="end-effector frame (default: picked by name)")
    wall.add_argument("--lock", type=joint_names, default=None, metavar="JOINTS",
                      help="comma-separated joints to lock, '{wall.locked_joints}' (those "
                           "named *finger* or *gripper*; default) or 'none'")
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
        _check_blend(args, catalogue_default("thesis", "duration"),
                     catalogue_default("thesis", "blend"))
    else:
        reject_options(args, _THESIS_ONLY, "'run wall' (it always blends in over 1 s)",
                       "'run thesis'")
        check_robot(args.robot or catalogue_default("wall", "robot"))
        if args.tuned:
            return _run_tuned(args)
    from ..reports import PairDiverged, Progress, run_thesis, run_wall

    try:
        if args.scenario == "thesis":
            report, table = run_thesis(args.out, args.duration, args.blend, args.seed,
                                       Progress, args.memory_limit, args.engine,
                                       args.contact_aware, not args.no_plots,
                                       not args.no_replay)
        else:
            report, table = run_wall(args.out, args.robot, args.duration, args.seed,
                                     args.payload, args.ee_frame, args.lock, args.pose,
                                     Progress, args.memory_limit, args.engine,
                                     args.contact_aware, not args.no_plots, not args.no_replay)
    except PairDiverged as err:
        print(err.report.table)
        raise
    print(table)
    for note in report.notes:
        print(note, file=sys.stderr)
    runs = ", ".join(f"{report.labels[kind]}.npz" for kind in ("variable", "constant"))
    extras = [name for name, skip in (("plots", args.no_plots), ("replay.html", args.no_replay))
              if not skip]
    print(f"wrote {args.out}/index.html, metrics.json, {runs}"
          + "".join(f", {name}" for name in extras))
    return 0


def _check_blend(args: argparse.Namespace, duration: float, blend: float) -> None:
    """Refuse a ``--blend`` longer than the run (``duration`` and ``blend``: the defaults of
    the flags not given)."""
    duration = duration if args.duration is None else args.duration
    blend = blend if args.blend is None else args.blend
    if duration < blend:
        raise ParameterError(f"--blend {blend:g} s is longer than the run ({duration:g} "
                             "s): the reference would still be blending in when it ends; "
                             "give a blend of at most --duration, or 0 for none")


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
    from ...experiments.tuned import tuned_file, tuned_wall
    from ...model.robot import cached_loads

    robot = args.robot or catalogue_default("wall", "robot")
    path = tuned_file(robot)
    given = {"duration": args.duration, "seed": args.seed, "payload": args.payload}
    with cached_loads():                   # the arm parsed once for the two scenarios
        scenario = tuned_wall(robot, **given)
        constant = _constant_law("wall", {"robot": robot, **{
            name: value for name, value in given.items() if value is not None}})
    return _run_pair(args, scenario, constant, f"tuned {robot}", str(path))


def _constant_law(catalogue: str, arguments: dict[str, Any]) -> Any:
    """The constant c_2 law of the ``catalogue`` scenario with ``arguments`` (its gains, the
    thesis's scaled to the arm), the law a scenario file's or a tuned run is set against."""
    from ...experiments.sweep.study_file import NAMED_SCENARIOS
    from ...model.serialization import checked_call

    return checked_call(NAMED_SCENARIOS[catalogue],
                        {**arguments, "variable_c2": False, "contact_aware": False},
                        "[scenario]").controller


def _run_file(args: argparse.Namespace) -> int:
    """``run FILE.toml``: the file's scenario (the "variable" run; ``--duration`` and
    ``--seed`` override the file's) against its catalogue's constant c_2 with the thesis gains
    (:func:`_run_pair`)."""
    from ...experiments.tune.scenario_file import load_scenario_file
    from ...model.robot import cached_loads

    overrides = {name: value for name, value in (("duration", args.duration),
                                                 ("seed", args.seed)) if value is not None}
    with cached_loads():                   # the arm parsed once for the two scenarios
        spec, scenario = load_scenario_file(args.scenario, overrides)
        constant = _constant_law(spec.catalogue, dict(spec.arguments))
    return _run_pair(args, scenario, constant, Path(args.scenario).name, args.scenario)


def _run_pair(args: argparse.Namespace, scenario: Any, constant: Any, name: str,
              source: str) -> int:
    """``scenario`` (from the file ``source``) against the ``constant`` c_2 law on the same
    scenario (same arm, seed, payload and duration), with the files ``run wall`` writes:
    ``variable.npz`` and ``constant.npz``, the runs labelled ``name`` and "constant c_2" in
    the plots, the replay and ``index.html`` (with the table printed here)."""
    from ...experiments.run_service import PairSpec
    from ..reports import PairDiverged, Progress, run_file

    pair = PairSpec({"variable": scenario, "constant": scenario.replace(controller=constant)})
    try:
        report, table = run_file(pair, name, args.out, Progress, args.memory_limit,
                                 args.engine, not args.no_plots, not args.no_replay)
    except PairDiverged as err:
        print(err.report.table)
        raise
    print(table)
    for note in report.notes:
        print(note, file=sys.stderr)
    print(f"wrote {args.out}/index.html, metrics.json, variable.npz ({source}), "
          "constant.npz (constant c_2)")
    return 0
