"""``hybrid-impedance replay RUN.npz [RUN.npz ...] [--html FILE] [--open] [--fps F]``."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from ...plant.result import SimulationResult
from ..viz import serve_replay, write_replay_html

__all__ = ["add_parser", "run", "replay_runs"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``replay`` subcommand to ``subparsers`` (from ``add_subparsers``)."""
    parser = subparsers.add_parser("replay", help="replay saved runs in Meshcat")
    parser.add_argument("runs", nargs="+", type=Path, help="NPZ files written by 'run'")
    parser.add_argument("--html", type=Path, help="write a self-contained HTML replay here")
    parser.add_argument("--open", action="store_true",
                        help="serve the replay in a local Meshcat server until Ctrl-C")
    parser.add_argument("--fps", type=float, default=30.0, help="frames per simulated second")
    return parser


def replay_runs(paths: list[Path], html: Path | None, serve: bool, fps: float) -> None:
    """Write and/or serve a Meshcat replay of saved runs (side by side when several)."""
    runs = {path.stem: SimulationResult.load(path) for path in paths}
    if html is None and not serve:
        html = paths[0].with_suffix(".html")
    if html is not None:
        print(f"wrote {write_replay_html(runs, html, fps)}")
    if serve:
        server = serve_replay(runs, fps)
        print(f"Meshcat replay at {server.url} (Ctrl-C to stop)")
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        finally:
            server.close()


def run(args: argparse.Namespace) -> int:
    """Execute the ``replay`` subcommand parsed by :func:`add_parser`."""
    replay_runs(args.runs, args.html, args.open, args.fps)
    return 0
