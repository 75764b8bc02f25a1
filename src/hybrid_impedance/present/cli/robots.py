"""``hybrid-impedance robots [--pose | --position] [--why]``: the example-robot-data arms that
the wall scenario fits (``run wall --robot NAME``), with and without ``--pose``, and with
``--why`` the reason it refuses the others.

"yes" is the verdict of :func:`~hybrid_impedance.experiments.arms.wall_fit` (builds, no
divergence, every contact on its intended face, no saturated step, with either c_2 law), the
same check that makes ``wall()`` refuse an arm; its answers for every fixed-base arm of
example-robot-data ship with the package (``data/wall_arms.json``, written by
``scripts/write_wall_survey.py``), so this answers without loading a robot. The bundled arms and any
URDF file of a fixed-base arm are accepted by ``--robot`` too.
"""

from __future__ import annotations

import argparse
from typing import Any

from ..text import columns
from ._common import bundled_arms, wall_arms

__all__ = ["add_parser", "run"]

_COMMAND = {"position": "run wall", "pose": "run wall --pose"}


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``robots`` subcommand to ``subparsers`` (from ``add_subparsers``)."""
    parser = subparsers.add_parser(
        "robots", help="list the arms the wall scenario fits",
        description="List the example-robot-data arms the wall scenario fits ('run wall "
                    "--robot NAME', and with --pose: no divergence, every contact on its "
                    "intended face, no saturated step), and the arms bundled with the package.")
    task = parser.add_mutually_exclusive_group()
    task.add_argument("--pose", action="store_true",
                      help="only the arms that run the 6-D task (run wall --pose)")
    task.add_argument("--position", action="store_true",
                      help="only the arms that run the 3-D task (run wall without --pose)")
    parser.add_argument("--why", action="store_true",
                        help="also list the fixed-base arms it does not fit, and why")
    return parser


def run(args: argparse.Namespace) -> int:
    """Execute the ``robots`` subcommand parsed by :func:`add_parser`; returns the exit status."""
    keys = ("pose",) if args.pose else ("position",) if args.position else ("position", "pose")
    rows, refused = [], []
    for name, verdict in sorted(wall_arms().items()):
        if any(verdict[key] is None for key in keys):
            rows.append((name, "yes" if verdict["position"] is None else "no",
                         "yes" if verdict["pose"] is None else "no"))
            refused += [(f"{name} ({_COMMAND[key]})", str(found["reason"])) for key in keys
                        if (found := verdict[key]) is not None]
        else:
            refused.append((name, next(str(found["reason"]) for key in keys
                                       if (found := verdict[key]) is not None)))
    print(columns(("arm", _COMMAND["position"], _COMMAND["pose"]), rows))
    print(f"\nbundled: {', '.join(bundled_arms())} (run wall --robot NAME, or a URDF path)")
    if args.why and refused:
        print("\nthe wall scenario does not fit:")
        for name, why in refused:
            print(f"  {name}: {why}")
    return 0
