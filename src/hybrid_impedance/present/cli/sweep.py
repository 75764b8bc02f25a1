"""``hybrid-impedance sweep STUDY.toml --out DIR [--workers N | --scheduler ADDRESS]
[--max-points N] [--fresh]``.

Runs a study file (format: :mod:`hybrid_impedance.experiments.sweep.study_file`) on a local process
pool or a Dask cluster, resuming from the runs already in DIR, and writes ``results.csv``,
``results.parquet``, ``runs.jsonl``, ``summary.csv`` and one PNG per swept parameter into DIR.
A point that fails is recorded with its error. The exit status is 0 once the sweep is complete
and no point failed (a diverged point is a result: status "diverged", exit 0), 1 if any point
failed (status "error": the run raised, or its worker was lost; the tables are still written,
and the same command runs those points again), 130 after a Ctrl-C and 143 after a SIGTERM (the
finished runs are kept: the same command resumes), and 1 for an error before the runs (e.g. DIR
a file or in use by another sweep, a scheduler that cannot be reached). The tables and the
report are written while DIR is still locked. Lines of ``runs.jsonl`` that are not valid
records are reported as one warning (once: they are moved to ``runs.rejected.jsonl``) and their
points run again.

:func:`add_parser` adds the subcommand to the main parser; :func:`run` executes it.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
import warnings
from pathlib import Path
from typing import Any, TextIO

from ..text import end_progress_line, progress_line
from ._common import positive_count, scheduler_client

__all__ = ["add_parser", "run"]

MAX_POINTS = 100_000
"""The default bound on a study's points (``experiments.sweep.study_file.MAX_POINTS``, kept here
so that ``--help`` does not import the sweep machinery; a test holds them equal)."""


class _Progress:
    """``[######------]  45/90 runs  2 not ok  1m20s left`` on stderr, redrawn in place.

    The time left is the pace since the first finished run times the runs left: the first run
    also paid for starting the workers, and the workers finish their first runs together.
    """

    def __init__(self, width: int = 30) -> None:
        self.width, self.failed = width, 0
        self.first: tuple[int, float] | None = None

    def __call__(self, done: int, total: int, record: dict[str, Any] | None) -> None:
        now = time.perf_counter()
        if record is not None:
            self.failed += record["status"] != "ok"
            if self.first is None:
                self.first = (done, now)
        if self.first is None:
            left = "started"
        elif done > self.first[0]:
            seconds = int((now - self.first[1]) / (done - self.first[0]) * (total - done))
            left = f"{seconds // 60}m{seconds % 60:02d}s left"
        else:
            left = "estimating the time left"
        filled = self.width * done // max(total, 1)
        bar = "#" * filled + "-" * (self.width - filled)
        progress_line(f"[{bar}] {done:4d}/{total} runs  {self.failed} not ok  {left} ",
                      done == total)


def _building(built: int, total: int) -> None:
    """``building points  1200/100000`` on stderr, redrawn in place."""
    progress_line(f"building points {built:7d}/{total}", built == total)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to ``subparsers`` (from ``add_subparsers``)."""
    parser = subparsers.add_parser(
        "sweep", help="run a parameter study (TOML) locally or on a Dask cluster",
        description="Run a study file on a local process pool or a Dask cluster, resuming "
                    "from the runs already in DIR; write results.csv, results.parquet, "
                    "runs.jsonl, summary.csv, one PNG per swept parameter and index.html (the "
                    "summary and the plots on one page) into DIR. Exit status: 0 when every "
                    "point ran (a diverged point is a result), 1 when any point failed (status "
                    "error; the tables are written and the same command runs those points "
                    "again) or the sweep could not start, 130 after Ctrl-C, 143 after SIGTERM.")
    parser.add_argument("study", type=Path, help="study file (TOML), see studies/")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR",
                        help="output folder; runs already in it are not run again")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=positive_count, metavar="N",
                       help="local worker processes (default: one per core)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a Dask scheduler, e.g. tcp://10.0.0.5:8786 "
                            "(needs dask.distributed; workers need hybrid_impedance)")
    parser.add_argument("--fresh", action="store_true",
                        help="discard the runs already in DIR instead of resuming")
    parser.add_argument("--max-points", type=positive_count, metavar="N",
                        help="refuse a study of more than N points (default: the study file's "
                             f"max_points, else {MAX_POINTS})")
    parser.add_argument("--engine", default="python", metavar="NAME",
                        help="python (the reference; default), compiled where installed, or "
                             "auto (the fastest that can run each point)")
    parser.add_argument("--no-plots", action="store_true",
                        help="do not write the PNG per swept parameter")
    return parser


class _Terminated(KeyboardInterrupt):
    """A SIGTERM, stopping the sweep as a Ctrl-C does."""


def _terminate(signum: int, frame: Any) -> None:
    raise _Terminated


def _warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: TextIO | None = None, line: str | None = None) -> None:
    """``warnings.showwarning`` of the subcommand: one line on stderr."""
    print(f"hybrid-impedance sweep: warning: {message}", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    """Execute the ``sweep`` subcommand parsed by :func:`add_parser`; returns the exit status."""
    from ...experiments.sweep import FailedPointsWarning, load_study, run_study
    from ...experiments.sweep.workers import available_cores
    from ...model.files import writable_folder
    from ..index_page import write_index
    from ..sweep_report import engines_line, format_summary, summary, write_report

    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main else None
    try:
        writable_folder(args.out)
        study = load_study(args.study, args.max_points)
        with scheduler_client(args.scheduler) as client, warnings.catch_warnings():
            warnings.showwarning = _warning
            warnings.simplefilter("ignore", FailedPointsWarning)    # an error line says it
            where = (f"Dask scheduler {args.scheduler}" if client is not None
                     else f"{args.workers or available_cores()} local processes")
            print(f"study {study.name!r} from {args.study} on {where} -> {args.out}",
                  file=sys.stderr)
            outcome = run_study(study, args.out, client, workers=args.workers,
                                resume=not args.fresh, progress=_Progress(),
                                engine=args.engine, building=_building,
                                report=lambda table: write_report(study, table, args.out,
                                                                  plots=not args.no_plots))
    except KeyboardInterrupt as stop:
        end_progress_line()
        terminated = isinstance(stop, _Terminated)
        print(f"{'terminated (SIGTERM)' if terminated else 'interrupted'}: the finished runs "
              f"are in {args.out / 'runs.jsonl'}; run the same command again to resume",
              file=sys.stderr)
        return 143 if terminated else 130
    finally:
        if main:
            signal.signal(signal.SIGTERM, previous)
    table = outcome.table
    text = format_summary(summary(study, table)) + "\n" + engines_line(table)
    print(text)
    bad = table[table["status"] != "ok"]
    for row in bad.head(5).itertuples():
        print(f"  {row.sweep}[{row.point}] {row.status}: {row.error}",
              file=sys.stderr)
    print(f"{len(table)} points: {outcome.executed} runs now, {outcome.reused} from earlier, "
          f"{len(bad)} not ok")
    index = write_index(args.out, f"sweep {study.name}", text, outcome.files)
    for path in (*outcome.files, index):
        print(f"wrote {path}")
    if outcome.failed:
        print(f"hybrid-impedance sweep: error: {outcome.failed} of {len(table)} points failed "
              f"(status error, in {args.out / 'results.csv'}); fix the cause and run the same "
              "command again to run them again", file=sys.stderr)
        return 1
    return 0
