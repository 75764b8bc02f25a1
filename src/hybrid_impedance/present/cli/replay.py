"""``hybrid-impedance replay RUN.npz [RUN.npz ...] [--html FILE] [--open] [--fps F]``: the runs
side by side, each arm in its legend colour."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from ...model.errors import ParameterError
from ._common import positive_number

__all__ = ["add_parser", "path_labels", "run", "replay_runs"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``replay`` subcommand to ``subparsers`` (from ``add_subparsers``)."""
    parser = subparsers.add_parser(
        "replay", help="replay saved runs in Meshcat",
        description="Replay saved runs side by side as a self-contained HTML page (default: "
                    "next to the first run, RUN.html) or in a live local Meshcat server.")
    parser.add_argument("runs", nargs="+", type=Path, help="NPZ files written by 'run'")
    parser.add_argument("--html", type=Path, metavar="FILE",
                        help="write the HTML replay here (default: the first run's name with "
                             ".html, unless --open)")
    parser.add_argument("--open", action="store_true",
                        help="serve the replay in a local Meshcat server until Ctrl-C")
    parser.add_argument("--fps", type=positive_number, default=30.0,
                        help="frames per simulated second (default: 30; at most the runs' "
                             "sample rate)")
    parser.add_argument("--memory-limit", metavar="SIZE", default=None,
                        help="memory the replay may plan to use, e.g. 2G (default: half of the "
                             "available memory, or HI_MEMORY_LIMIT)")
    return parser


def path_labels(paths: list[Path]) -> list[str]:
    """A label per file: its name without the suffix, with as many of its folders as tell it
    apart from the others of the same name (``a/run``, ``b/run``); a file given twice is
    numbered (``run (2)``)."""
    def label(path: Path, depth: int) -> str:
        parts = path.with_suffix("").parts
        return "/".join(parts[-depth:])

    depths = [1] * len(paths)
    while True:
        labels = [label(p, d) for p, d in zip(paths, depths, strict=True)]
        clash = [i for i, text in enumerate(labels)
                 if depths[i] < len(paths[i].with_suffix("").parts)
                 and any(other == text and paths[j] != paths[i]
                         for j, other in enumerate(labels))]
        if not clash:
            break
        for i in clash:
            depths[i] += 1
    seen: dict[str, int] = {}
    out = []
    for text in labels:
        seen[text] = seen.get(text, 0) + 1
        out.append(text if seen[text] == 1 else f"{text} ({seen[text]})")
    return out


def replay_runs(paths: list[Path], html: Path | None, serve: bool, fps: float,
                memory_limit: int | str | None = None) -> None:
    """Write and/or serve a Meshcat replay of saved runs (side by side when several)."""
    from ...plant.result import SimulationResult
    from ..viz import Replay, serve_replay

    runs = {label: SimulationResult.load(path)
            for label, path in zip(path_labels(paths), paths, strict=True)}
    if html is None and not serve:
        html = paths[0].with_suffix(".html")
    if html is not None and html.is_dir():
        raise ParameterError(f"--html {html} is a folder; give a file name, e.g. "
                             f"{html / 'replay.html'}")
    if html is not None and any(html.resolve() == path.resolve() for path in paths):
        raise ParameterError(f"--html {html} is a run to replay: the page would replace it; "
                             f"give another name, e.g. {html.with_suffix('.html')}")
    replay = Replay(runs, fps=fps, memory_limit=memory_limit)
    if replay.fps < fps:
        print(f"note: --fps {fps:g} is above the runs' sample rate; replaying at "
              f"{replay.fps:g} frames per second", file=sys.stderr)
    if html is not None:
        print(f"wrote {replay.save_html(html)}")
    if serve:
        server = serve_replay(runs, replay.fps)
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
    replay_runs(args.runs, args.html, args.open, args.fps, args.memory_limit)
    return 0
