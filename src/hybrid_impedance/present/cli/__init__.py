"""The ``hybrid-impedance`` command line: one module per subcommand, one error boundary.

Every subcommand module has ``add_parser(subparsers)`` and ``run(args) -> int`` and imports
its heavy modules (NumPy, Pinocchio, matplotlib, meshcat, pandas) inside ``run``, so that
``--help`` and every error found in the arguments answer at once. A new subcommand is one more
module in :data:`COMMANDS`.

:func:`main` turns any :class:`~hybrid_impedance.HybridImpedanceError` and any ``OSError`` on
the user's paths into one line on stderr that names the problem and the fix, in the command
line's words (flags, not keyword arguments), with exit status 1; a bad argument (a typo'd flag,
a missing value) exits with status 1 too. An output folder that the failed command created and
left empty is removed.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from types import ModuleType

from ...model.errors import HybridImpedanceError
from ..text import end_progress_line
from . import compare, replay, robots, run, sweep, tune
from ._common import flag_words

__all__ = ["main", "COMMANDS"]

COMMANDS: dict[str, ModuleType] = {"run": run, "replay": replay, "compare": compare,
                                   "sweep": sweep, "tune": tune, "robots": robots}
"""The subcommands by name, in the order ``--help`` lists them."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, as every other error, and exit with
    status 1 (every bad input is 1)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(1, f"{self.prog}: error: {message}; see '{self.prog} --help'\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="hybrid-impedance",
        description="Robust variable hybrid impedance control (ABSMC-PID) of robot arms. "
                    "'hybrid-impedance COMMAND --help' describes each command.")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMANDS.values():
        module.add_parser(commands)
    return parser


def _new_folder(args: argparse.Namespace) -> Path | None:
    """The ``--out`` folder of the command if it does not exist yet."""
    out = getattr(args, "out", None)          # os.path: a name too long is no error here
    return out if isinstance(out, Path) and not os.path.lexists(out) else None


def _remove_if_empty(folder: Path | None) -> None:
    if folder is not None and os.path.isdir(folder) and not any(folder.iterdir()):
        folder.rmdir()


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (``--help`` 0, a bad argument 1)."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as done:             # --help, or a usage error (printed already)
        return done.code if isinstance(done.code, int) else 1
    created = _new_folder(args)
    try:
        return int(COMMANDS[args.command].run(args))
    except HybridImpedanceError as err:
        message = err.worded(flag_words(args))
    except OSError as err:                     # a path of the user's: missing, read-only, ...
        where = f": {err.filename}" if err.filename else ""
        message = f"{err.strerror or err}{where}; check the path and its permissions"
    finally:
        end_progress_line()
    _remove_if_empty(created)
    print(f"hybrid-impedance {args.command}: error: {message}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
