"""``hybrid-impedance compare {joint-space,contact,engines} --out DIR [--duration S] [--seed N]
[--blend S] [--engine NAME]``.

``joint-space`` runs Yang et al.'s controller, IADSC, the joint-space ABSMC-PID and computed
torque on the 2-DoF arm (:func:`~hybrid_impedance.experiments.compare.joint_space_study`) and
writes ``table.csv``, ``table.json``, ``torques_joint1.png``, ``torques_joint2.png`` (the seed's
Figure 3.2), ``errors.png`` and one ``<controller>.npz`` per run into DIR. ``contact`` runs the
ABSMC-PID (variable and constant c_2), Cartesian impedance and operational-space impedance on the
thesis scenario and writes ``table.csv``, ``table.json``, ``forces.png``, ``torques.png`` and the
runs. Both print their table next to the seed's. ``engines`` runs the thesis pair (variable and
constant c_2) on the Python plant, on MuJoCo with the same penalty contact and on MuJoCo with its
native contact (:func:`~hybrid_impedance.experiments.compare.engine_study`; needs ``pip install
-e ".[mujoco]"``) and writes ``table.csv``, ``table.json`` (the figures of ``metrics.json`` per
run), ``forces_variable.png``, ``forces_constant.png`` (the three plants overlaid),
``replay.html`` (the three variable-c_2 runs side by side) and the runs. Every run's NPZ rebuilds
its own scenario; ``index.html`` shows the table, the plots and the replay on one page.

:func:`add_parser` adds the subcommand to the main parser; :func:`run` executes it (the studies
themselves are in :mod:`._compare_studies`).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ._common import non_negative, non_negative_integer, positive_number, reject_options

__all__ = ["add_parser", "run"]

_DESCRIPTION = """Compare controllers, or plants, on one plant, noise seed and payload, print
the table next to the seed's and write table.csv, table.json, the plots, the runs (NPZ) and
index.html into --out. joint-space: Yang et al., IADSC, the joint-space ABSMC-PID and computed
torque on the 2-DoF arm (seed Table 3.2, Figure 3.2). contact: the ABSMC-PID (variable and
constant c_2), Cartesian and operational-space impedance on the thesis scenario (seed Table
3.3). engines: the thesis pair on the Python plant, on MuJoCo with the same penalty contact and
on MuJoCo with its native contact (needs pip install -e ".[mujoco]"), with replay.html of the
three variable-c_2 runs."""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``compare`` subcommand to ``subparsers`` (from ``add_subparsers``)."""
    parser = subparsers.add_parser(
        "compare", help="compare controllers on one plant, noise seed and payload",
        description=" ".join(_DESCRIPTION.split()))
    parser.add_argument("study", choices=["joint-space", "contact", "engines"],
                        help="joint-space: 2-DoF arm (seed Table 3.2); contact: the thesis "
                             "scenario (seed Table 3.3); engines: the thesis pair on the "
                             "Python plant and on MuJoCo (penalty and native contact)")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    parser.add_argument("--duration", type=positive_number, default=None, metavar="SECONDS",
                        help="simulated time (default: 20 s joint-space, 10 s contact and "
                             "engines)")
    parser.add_argument("--seed", type=non_negative_integer, default=0,
                        help="sensor-noise seed (default: 0)")
    parser.add_argument("--blend", type=non_negative, default=None, metavar="SECONDS",
                        help="contact and engines only: blend the reference in from the start "
                             "pose over SECONDS (default: 0, the literal scenario; 1 s is the "
                             "documented variant)")
    parser.add_argument("--engine", default=None, metavar="NAME",
                        help="contact and joint-space only: python (the reference; default), "
                             "compiled where installed (it runs every controller of both "
                             "studies), or auto (the fastest that can run each scenario)")
    parser.add_argument("--no-replay", action="store_true",
                        help="engines only: do not write replay.html")
    return parser


def run(args: argparse.Namespace) -> int:
    """Execute the ``compare`` subcommand parsed by :func:`add_parser`; returns the exit status."""
    if args.study == "joint-space":
        reject_options(args, {"blend": "--blend", "no_replay": "--no-replay"},
                       "'compare joint-space'", "'compare contact' and 'compare engines'")
    elif args.study == "contact":
        reject_options(args, {"no_replay": "--no-replay"}, "'compare contact'",
                       "'compare engines'")
    else:
        reject_options(args, {"engine": "--engine"},
                       "'compare engines' (it runs each plant on its own engine)",
                       "'compare joint-space' and 'compare contact'")
    from ...model.files import writable_folder
    from ..index_page import write_index
    from ._compare_studies import STUDIES

    writable_folder(args.out)
    table, written = STUDIES[args.study](args)
    written.append(write_index(args.out, f"compare {args.study}", table, written))
    for path in written:
        print(f"wrote {path}")
    return 0
