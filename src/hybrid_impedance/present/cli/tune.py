"""``hybrid-impedance tune FILE.toml --out DIR [--trials N] [--workers K | --scheduler ADDRESS]
[--storage URL] [--engine NAME] [--set KEY=VALUE ...]``.

Runs (or continues) the tuning study of a tuning file (format:
:mod:`hybrid_impedance.experiments.tune.tuning_file`) and writes ``best.toml``, ``pareto.png``,
``importance.png``, ``trials.csv``, ``index.html`` (the figures of the base and the chosen
trial, the plots and links to the files on one page) and, by default, the storage ``tune.db``
into DIR. Running
the same command again continues the study up to N finished trials; no finished trial runs
again. Progress (trials done, best so far, time left) goes to stderr. The exit status is 0 once
the study has its trials and every output is written, 1 for an error (one line) or an output
that could not be written (a plot: the storage, ``trials.csv`` and ``best.toml`` are written
first and kept), 130 after a Ctrl-C (the finished trials are kept: the same command
continues).
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...model.errors import ParameterError
from ._common import check_robot, positive_count, scheduler_client

if TYPE_CHECKING:                 # the tuner loads in run(): --help stays light
    from ...experiments.tune import TuningFile
    from ...experiments.tune.tuner import TuneOutcome, TuneProgress

__all__ = ["add_parser", "run"]


class _Progress:
    """``[####------]  12/40 trials  1 pruned  9 feasible  best peak_impact_force_z 21.3 ...
    2m10s left`` on stderr, one line per trial."""

    def __init__(self, width: int = 20) -> None:
        self.width = width

    def __call__(self, p: TuneProgress) -> None:
        filled = self.width * min(p.done, p.target) // p.target
        bar = "#" * filled + "-" * (self.width - filled)
        best = "  ".join(f"{k} {v:.4g}" for k, v in p.best.items()) or "none feasible yet"
        left = "" if p.seconds_left is None else \
            f"  {int(p.seconds_left) // 60}m{int(p.seconds_left) % 60:02d}s left"
        print(f"[{bar}] {p.done:4d}/{p.target} trials  {p.pruned} pruned  {p.failed} failed  "
              f"{p.feasible} feasible  best: {best}{left}", file=sys.stderr, flush=True)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``tune`` subcommand to ``subparsers`` (from ``add_subparsers``)."""
    parser = subparsers.add_parser(
        "tune", help="tune a controller with Optuna (robust, multi-objective, resumable)",
        description="Run or continue the tuning study of FILE.toml; write best.toml, "
                    "pareto.png, importance.png, trials.csv, index.html (all of it on one "
                    "page) and the storage into DIR.")
    parser.add_argument("file", type=Path, help="tuning file (TOML), see studies/tune_*.toml")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR",
                        help="output folder (and the default SQLite storage DIR/tune.db)")
    parser.add_argument("--trials", type=positive_count, metavar="N",
                        help="finished trials the study reaches (default: the file's trials)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=positive_count, metavar="K",
                       help="trials run at once in local processes (default: one per core; "
                            "1 runs them in this process)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a Dask scheduler, e.g. tcp://10.0.0.5:8786 (needs "
                            "dask.distributed; workers need hybrid_impedance)")
    parser.add_argument("--storage", metavar="URL",
                        help="an Optuna database URL shared by many tuners, e.g. "
                             "postgresql://user@host/db (default: sqlite:///DIR/tune.db)")
    parser.add_argument("--engine", metavar="NAME", default=None,
                        help="python, compiled where installed, or auto (default: the "
                             "file's engine, else python)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        dest="overrides",
                        help="override a key of the file by its dotted name, e.g. "
                             "base.robot=kinova or robust.seeds=[0,1] (repeatable)")
    return parser


def run(args: argparse.Namespace) -> int:
    """Execute the ``tune`` subcommand parsed by :func:`add_parser`; returns the exit status."""
    try:
        import optuna  # noqa: F401
    except ImportError:
        raise ParameterError("tune needs Optuna: pip install 'hybrid-impedance[tune]' (or pip "
                             "install optuna)") from None
    from ...experiments.sweep.workers import available_cores
    from ...experiments.tune import RULE, load_tuning_file, tune

    file = load_tuning_file(args.file, args.overrides)
    robot = file.base.arguments.get("robot")
    if file.base.catalogue == "wall" and isinstance(robot, str):
        check_robot(robot, "base.robot")               # before the banner, as run wall does
    trials = args.trials or file.trials
    try:
        with scheduler_client(args.scheduler) as client:
            where = (f"Dask scheduler {args.scheduler}" if client is not None
                     else f"{args.workers or available_cores()} local process(es)")
            print(f"tuning {file.name!r} from {args.file}: {trials} trials x "
                  f"{len(file.robust.runs)} runs on {where} -> {args.out}", file=sys.stderr)
            outcome = tune(file, args.out, trials=args.trials, workers=args.workers,
                           executor=client, storage=args.storage, engine=args.engine,
                           progress=_Progress())
    except KeyboardInterrupt:
        print("\ninterrupted: the finished trials are in the storage; run the same command "
              "again to continue", file=sys.stderr)
        return 130
    runs = outcome.executed * len(file.robust.runs)
    rate = outcome.executed / outcome.seconds if outcome.seconds > 0 else 0.0
    print(f"{outcome.executed} trials now ({runs} runs at most, {rate:.2f} trials/s, "
          f"{outcome.seconds:.1f} s on engine {outcome.engine}), {outcome.reused} from earlier; "
          f"storage {outcome.storage}")
    if outcome.chosen is None:
        print("no feasible trial: best.toml not written; see trials.csv (constraint_* > 0 "
              "is violated)")
    else:
        print(f"best.toml: trial {outcome.chosen}, chosen {RULE}")
    from ..index_page import write_index

    index = write_index(args.out, f"tune {file.name}", trials_table(outcome, file),
                        outcome.files, outcome.unwritten)
    for path in (*outcome.files, index):
        print(f"wrote {path}")
    for note in outcome.notes:
        print(f"hybrid-impedance tune: note: {note}", file=sys.stderr)
    for problem in outcome.unwritten:
        print(f"hybrid-impedance tune: error: {problem}", file=sys.stderr)
    return 1 if outcome.unwritten else 0


def trials_table(outcome: TuneOutcome, file: TuningFile) -> str:
    """The table of ``index.html``: the figures of the base trial and of the trial in
    ``best.toml`` (each objective with its unit; each constraint, met when ≤ 0) and the
    number of finished trials."""
    from ...analysis import metrics
    from ...experiments.tune import RULE
    from ...experiments.tune.outputs import engines_of
    from ..text import columns

    trials = outcome.study.get_trials(deepcopy=False)
    shown = {"base": next((t for t in trials if t.user_attrs.get("base")), None),
             "best.toml": None if outcome.chosen is None else trials[outcome.chosen]}

    names = [f"{metrics.label(o.figure)}, {o.direction}" for o in file.objectives]
    names += [f"constraint {name} (met: ≤ 0)" for name in file.constraints.names]

    def figures(trial: Any) -> list[str]:
        """The trial's objective and constraint values ("—" for a trial without values)."""
        if trial is None or trial.values is None:
            return ["—"] * len(names)
        values = [*trial.values, *(trial.constraints.get(n) for n in file.constraints.names)]
        return ["—" if v is None else f"{v:.4g}" for v in values]

    rows = [("trial", *("—" if t is None else f"{t.number} ({t.state.name.lower()})"
                        for t in shown.values())),
            ("engine", *("—" if t is None else engines_of(t) or "—" for t in shown.values()))]
    rows += [(name, *cells) for name, *cells in zip(names, *map(figures, shown.values()),
                                                    strict=True)]
    finished = sum(t.state.is_finished() for t in trials)
    chosen = "none feasible: no best.toml" if outcome.chosen is None else f"chosen {RULE}"
    return columns(("figure", *shown), rows) + "\n" + textwrap.fill(
        f"{finished} finished trials; best.toml: {chosen}.", 100)
