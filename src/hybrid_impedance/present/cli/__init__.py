"""The ``hybrid-impedance`` command line: one module per subcommand, one error boundary.

Every subcommand module has ``add_parser(subparsers)`` and ``run(args) -> int``. :func:`main`
turns any :class:`~hybrid_impedance.HybridImpedanceError` and any ``OSError`` on the user's
paths into one line on stderr that names the problem and the fix, with exit status 1.
"""

from __future__ import annotations

import argparse
import sys

from ...model.errors import HybridImpedanceError
from . import compare, replay, run, sweep, tune

__all__ = ["main"]

_COMMANDS = {"run": run, "replay": replay, "compare": compare, "sweep": sweep, "tune": tune}


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hybrid-impedance",
        description="Robust variable hybrid impedance control (ABSMC-PID) of robot arms")
    commands = parser.add_subparsers(dest="command", required=True)
    for module in _COMMANDS.values():
        module.add_parser(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        return _COMMANDS[args.command].run(args)
    except HybridImpedanceError as err:
        message = str(err)
    except OSError as err:                     # a path of the user's: missing, read-only, ...
        where = f": {err.filename}" if err.filename else ""
        message = f"{err.strerror or err}{where}; check the path and its permissions"
    print(f"hybrid-impedance {args.command}: error: {message}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
