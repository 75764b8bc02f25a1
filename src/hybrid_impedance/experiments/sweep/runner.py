"""Running a study on any :class:`concurrent.futures.Executor`.

Each distinct scenario of the study (points with the same scenario hash run once) is submitted
as ``executor.submit(evaluate, scenario)``: the scenario dataclass is pickled by the executor as
usual. The default executor is a local process pool with one worker per available core
(:mod:`~hybrid_impedance.experiments.sweep.workers`: spawned, and never outliving the sweep); a
``dask.distributed.Client`` is used through ``client.get_executor()`` (every worker needs
``hybrid_impedance`` installed). As with any process pool, a script that runs a sweep must do so
under ``if __name__ == "__main__":``.

With an output folder, the sweep holds the folder's lock
(:mod:`~hybrid_impedance.experiments.sweep.lock`) from start to end, and every finished run is
appended to ``runs.jsonl`` (scenario hash, the full scenario, the record) as soon as it is known,
so an interrupted or repeated sweep resumes: runs whose hash is already there in a valid record
with status ``"ok"`` or ``"diverged"`` are not run again. Lines that are not valid records are
reported (a :class:`CheckpointWarning` and :attr:`SweepOutcome.rejected`) and their points run
again. An exception in the sweep, e.g. a KeyboardInterrupt, stops the default pool at once:
runs not started are cancelled and the workers running the others are killed.
"""

from __future__ import annotations

import contextlib
import json
import math
import time
import warnings
from collections.abc import Callable
from concurrent.futures import Executor, Future, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from ...analysis import metrics
from ...plant.contact import FACE_NAMES
from ...plant.result import SimulationResult
from ...plant.simulation import SimulationDiverged
from ..engines import choose
from ..scenario import Scenario
from .lock import hold_folder
from .parameters import get_parameter
from .records import (
    FINISHED,
    Checkpoint,
    Rejected,
    append_run,
    flatten,
    load_checkpoint,
    write_table,
)
from .study import Point, Study
from .workers import available_cores, owned_pool, process_pool

__all__ = ["CheckpointWarning", "SweepOutcome", "available_cores", "evaluate", "process_pool",
           "run_study", "table"]

Progress = Callable[[int, int, dict], None]
"""Called as ``progress(done, total, record)`` after each run of a sweep."""

CHECKPOINT = "runs.jsonl"


class CheckpointWarning(UserWarning):
    """Lines of a sweep's checkpoint are not valid records; their points are run again."""


def _faces(scenario: Scenario, result: SimulationResult) -> dict[str, str]:
    """Faces of each obstacle touched during the run (SPEC §9: was every contact made from the
    intended side?), e.g. ``{"contact_faces_surface": "+z"}``; "" for none."""
    return {f"contact_faces_{ob.name}": ",".join(
                FACE_NAMES[f] for f in sorted(set(result.contact_face[:, i].tolist()) - {-1}))
            for i, ob in enumerate(scenario.obstacles)}


def evaluate(scenario: Scenario, engine: str = "python") -> dict[str, Any]:
    """Run one scenario on ``engine`` (:mod:`~hybrid_impedance.experiments.engines`) and return
    its record (see :mod:`~hybrid_impedance.experiments.sweep.records`).

    Never raises for a failing run: a :class:`~hybrid_impedance.SimulationDiverged` gives
    status ``"diverged"``, any other exception status ``"error"``, each with its message.
    """
    started = time.perf_counter()
    try:
        result = scenario.run(engine=engine)
        record = {"status": "ok", "error": None,
                  **flatten({**metrics.summary(result), "final_q": result.q[-1].tolist()},
                            result.task_axes),
                  **_faces(scenario, result)}
    except SimulationDiverged as err:
        record = {"status": "diverged", "error": str(err), "diverged_at": err.time}
    except Exception as err:  # one failing point must not stop the sweep
        record = {"status": "error", "error": f"{type(err).__name__}: {err}"}
    record["wall_time"] = round(time.perf_counter() - started, 3)
    return record


@dataclass
class SweepOutcome:
    """What :func:`run_study` did.

    Attributes
    ----------
    table : one row per point (:func:`table`).
    executed : runs computed by this call.
    reused : runs taken from the output folder's checkpoint (resumed).
    files : the tables written (CSV, Parquet); empty without an output folder.
    rejected : lines of the checkpoint that were not valid records (not trusted).
    """

    table: pd.DataFrame
    executed: int
    reused: int
    files: tuple[Path, ...] = ()
    rejected: tuple[Rejected, ...] = ()


def _executor(executor: Any, workers: int | None) -> contextlib.AbstractContextManager[Executor]:
    if executor is None:
        return owned_pool(workers)
    if workers is not None:
        raise ValueError("give either an executor or a number of workers, not both")
    if hasattr(executor, "get_executor"):           # a dask.distributed.Client
        return contextlib.nullcontext(executor.get_executor())
    return contextlib.nullcontext(executor)


def run_study(study: Study, out: str | Path | None = None, executor: Executor | Any = None, *,
              workers: int | None = None, resume: bool = True,
              progress: Progress | None = None, engine: str = "python") -> SweepOutcome:
    """Run every point of ``study``.

    Parameters
    ----------
    study : the study.
    out : output folder for ``runs.jsonl``, ``results.csv`` and ``results.parquet``; None
        keeps everything in memory (no resuming).
    executor : any ``concurrent.futures.Executor``, or a ``dask.distributed.Client``; None for
        a local process pool of ``workers`` processes (default one per core).
    workers : size of the default process pool.
    resume : reuse the finished runs of ``out``'s checkpoint; False starts it afresh.
    progress : called after each run, see :data:`Progress`.
    engine : what runs each point ("python", "compiled", "auto", ...; see
        :mod:`~hybrid_impedance.experiments.engines`).

    Raises
    ------
    ParameterError
        Before anything runs, if the study has too many points or a point cannot be built (the
        message names the parameter), or if ``engine`` does not exist or is not installed.
    UnsupportedError
        Before anything runs, if the named engine cannot run a point ("auto" falls back).
    FolderInUseError
        Before anything runs, if another sweep holds ``out``.
    """
    points = study.points()
    scenarios = {p.key: p.scenario for p in points}
    folder = None if out is None else Path(out)
    for scenario in scenarios.values():
        choose(scenario, engine)
    with _holding(folder):
        earlier = _earlier(folder, resume)
        done = {k: r for k, r in earlier.runs.items() if k in scenarios and r["status"] in FINISHED}
        todo = {k: s for k, s in scenarios.items() if k not in done}
        runs = {**done, **_execute(todo, _executor(executor, workers), progress,
                                   None if folder is None else folder / CHECKPOINT, engine)}
        result = table(study, points, runs)
        files = () if folder is None else write_table(result, folder)
    return SweepOutcome(result, executed=len(todo), reused=len(done), files=files,
                        rejected=earlier.rejected)


def _holding(folder: Path | None) -> contextlib.AbstractContextManager[None]:
    """The output folder, created, locked for the ``with`` block (nothing without one)."""
    if folder is None:
        return contextlib.nullcontext()
    folder.mkdir(parents=True, exist_ok=True)
    return hold_folder(folder)


def _earlier(folder: Path | None, resume: bool) -> Checkpoint:
    """The runs already in the folder's checkpoint, its rejected lines warned about; none
    without a folder, or without resuming (then the checkpoint is emptied)."""
    if folder is None:
        return Checkpoint({}, ())
    path = folder / CHECKPOINT
    if not resume:
        path.write_bytes(b"")
        return Checkpoint({}, ())
    earlier = load_checkpoint(path)
    if earlier.rejected:
        shown = "; ".join(map(str, earlier.rejected[:5]))
        more = len(earlier.rejected) - 5
        warnings.warn(f"{path}: {len(earlier.rejected)} line(s) ignored, not valid records (the "
                      f"points they held run again): {shown}"
                      + (f"; and {more} more" if more > 0 else ""), CheckpointWarning,
                      stacklevel=3)
    return earlier


def _execute(scenarios: dict[str, Scenario], pool: contextlib.AbstractContextManager[Executor],
             progress: Progress | None, checkpoint: Path | None,
             engine: str = "python") -> dict[str, dict]:
    """Run ``scenarios`` (hash → scenario) on the executor ``pool`` gives, on ``engine``,
    appending each record to the checkpoint as soon as it is known; their records by hash."""
    runs: dict[str, dict] = {}
    with pool as executor:
        futures = {executor.submit(evaluate, s, engine): k for k, s in scenarios.items()}
        try:
            for count, future in enumerate(as_completed(futures), 1):
                key = futures[future]
                runs[key] = record = _record(future)
                if checkpoint is not None:
                    append_run(checkpoint, key, scenarios[key], record)
                if progress is not None:
                    progress(count, len(futures), record)
        finally:
            for future in futures:
                future.cancel()
    return runs


def _record(future: Future) -> dict[str, Any]:
    """The record a finished run returned, or an ``"error"`` record if it was lost."""
    try:
        record: dict[str, Any] = future.result()
    except Exception as err:     # the worker died or the task was lost
        record = {"status": "error", "error": f"{type(err).__name__}: {err}",
                  "wall_time": math.nan}
    return record


def table(study: Study, points: list[Point], runs: dict[str, dict]) -> pd.DataFrame:
    """The tidy results: one row per point, with columns ``sweep``, ``point``, every swept
    parameter of the study (its value in that point's scenario, also where another sweep set
    it), ``scenario_hash``, ``status``, ``error``, the figures and ``wall_time`` (s) last.
    Points with the same scenario share its run. A parameter whose values are whole tables (a
    controller, a task) is shown by their type tag where the tags tell the values apart, else
    as canonical JSON."""
    rows = []
    for p in points:
        data = p.scenario.to_dict()
        record = {k: v for k, v in runs[p.key].items() if k != "scenario"}
        rows.append({"sweep": p.sweep, "point": p.index,
                     **{name: get_parameter(data, name) for name in study.parameters},
                     "scenario_hash": p.key, **record})
    for name in study.parameters:
        tables = [row[name] for row in rows if isinstance(row[name], dict)]
        if tables:
            text = {json.dumps(t, sort_keys=True) for t in tables}
            tags = {t.get("type") for t in tables}
            by_tag = None not in tags and len(tags) == len(text)
            for row in rows:
                if isinstance(row[name], dict):
                    row[name] = (row[name]["type"] if by_tag
                                 else json.dumps(row[name], sort_keys=True))
    frame = pd.DataFrame(rows)
    return frame[[c for c in frame.columns if c != "wall_time"]
                 + [c for c in frame.columns if c == "wall_time"]]
