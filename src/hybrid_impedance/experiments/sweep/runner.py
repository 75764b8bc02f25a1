"""Running a study on any :class:`concurrent.futures.Executor`.

Each distinct scenario of the study (points with the same scenario hash run once) is submitted
as ``executor.submit(evaluate, scenario)``: the scenario dataclass is pickled by the executor as
usual. The default executor is a local process pool with one worker per available core
(:mod:`~hybrid_impedance.experiments.sweep.workers`: spawned, and never outliving the sweep); a
``dask.distributed.Client`` is used through ``client.get_executor()`` (every worker needs
``hybrid_impedance`` installed). As with any process pool, a script that runs a sweep must do so
under ``if __name__ == "__main__":``; the default pool refuses, before anything runs, to start
from a script's top level outside it (:func:`~hybrid_impedance.experiments.sweep.workers.
refuse_unguarded_main`).

With an output folder, the sweep holds the folder's lock
(:mod:`~hybrid_impedance.experiments.sweep.lock`) from start to end, and every finished run is
appended to ``runs.jsonl`` (scenario hash, the full scenario, the record) as soon as it is known,
so an interrupted or repeated sweep resumes: runs whose hash is already there in a valid record
with status ``"ok"`` or ``"diverged"``, run on the same engine, are not run again (a sweep
resumed on another engine says so and runs them again). Lines that are not valid records are
reported once (a :class:`CheckpointWarning` and :attr:`SweepOutcome.rejected`; they are moved
to ``runs.rejected.jsonl``) and their points run again. The tables, and the report a caller
writes (``report=``), are written before the lock is released. An exception in the sweep, e.g.
a KeyboardInterrupt, stops the default pool at once: runs not started are cancelled and the
workers running the others are killed.
"""

from __future__ import annotations

import contextlib
import json
import math
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from ...analysis import metrics
from ...model.errors import ParameterError
from ...model.files import atomic_write, writable_folder
from ...plant.contact import FACE_NAMES
from ...plant.result import SimulationResult
from ...plant.simulation import SimulationDiverged
from ..engines import choose, execute
from ..scenario import Scenario
from .lock import hold_folder
from .parameters import get_parameter, resolve
from .records import (
    FINISHED,
    REJECTED,
    Checkpoint,
    Rejected,
    append_run,
    flatten,
    load_checkpoint,
    write_table,
)
from .study_file import Point, Study
from .workers import available_cores, check_workers, owned_pool, process_pool, refuse_unguarded_main

__all__ = ["CheckpointWarning", "FailedPointsWarning", "SweepOutcome", "available_cores",
           "evaluate", "process_pool", "run_study", "table"]

Progress = Callable[[int, int, "dict | None"], None]
"""Called as ``progress(0, total, None)`` when the runs start, then as
``progress(done, total, record)`` after each run of a sweep."""

CHECKPOINT = "runs.jsonl"


class CheckpointWarning(UserWarning):
    """Lines of a sweep's checkpoint are not valid records; their points are run again."""


class FailedPointsWarning(UserWarning):
    """Points of a sweep failed (status ``"error"``; :attr:`SweepOutcome.failed`): their
    errors are in the table, and a resumed sweep runs them again."""


def _faces(scenario: Scenario, result: SimulationResult) -> dict[str, str]:
    """Faces of each obstacle touched during the run (docs/method.md §9: was every contact made
    from the intended side?), e.g. ``{"contact_faces_surface": "+z"}``; "" for none."""
    return {f"contact_faces_{ob.name}": ",".join(
                FACE_NAMES[f] for f in sorted(set(result.contact_face[:, i].tolist()) - {-1}))
            for i, ob in enumerate(scenario.obstacles)}


def evaluate(scenario: Scenario, engine: str = "python") -> dict[str, Any]:
    """Run one scenario on ``engine`` (:mod:`~hybrid_impedance.experiments.engines`) and return
    its record (see :mod:`~hybrid_impedance.experiments.sweep.records`), whose ``engine`` is
    the engine that ran it (for "auto", the one chosen) and ``engine_path`` how the compiled
    engine ran its controller (``result.info.engine_path``; None on another engine or for a
    run that raised an error).

    Never raises for a failing run: a :class:`~hybrid_impedance.SimulationDiverged` gives
    status ``"diverged"``, any other exception status ``"error"``, each with its message.
    """
    started = time.perf_counter()
    ran, path = engine, None
    try:
        chosen, note = choose(scenario, engine)
        ran = chosen.name
        result = execute(scenario, chosen, note)
        path = result.info.engine_path
        record = {"status": "ok", "error": None,
                  **flatten({**metrics.summary(result, params=scenario.controller).to_dict(),
                             "final_q": result.q[-1].tolist()},
                            result.task_axes),
                  **_faces(scenario, result)}
    except SimulationDiverged as err:
        path = err.result.info.engine_path
        record = {"status": "diverged", "error": str(err), "diverged_at": err.time}
    except Exception as err:  # one failing point must not stop the sweep
        record = {"status": "error", "error": f"{type(err).__name__}: {err}"}
    record["wall_time"] = round(time.perf_counter() - started, 3)
    record["engine"], record["engine_path"] = ran, path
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

    @property
    def failed(self) -> int:
        """Points whose run failed (status ``"error"``: it raised, or its worker was lost); a
        diverged point is a result, not a failure."""
        return int((self.table["status"] == "error").sum()) if len(self.table) else 0


def _executor(executor: Any, workers: int | None) -> contextlib.AbstractContextManager[Executor]:
    if executor is None:
        return owned_pool(workers)
    if workers is not None:
        raise ValueError("give either an executor or a number of workers, not both")
    if hasattr(executor, "get_executor"):           # a dask.distributed.Client
        return contextlib.nullcontext(executor.get_executor())
    return contextlib.nullcontext(executor)


Report = Callable[[pd.DataFrame], Sequence[Path]]
"""Called as ``report(table)`` with the results while the output folder is still locked; it
writes its files (e.g. :func:`~hybrid_impedance.present.sweep_report.write_report`) and
returns their paths."""


def run_study(study: Study, out: str | Path | None = None, executor: Executor | Any = None, *,
              workers: int | None = None, resume: bool = True,
              progress: Progress | None = None, engine: str = "python",
              report: Report | None = None,
              building: Callable[[int, int], None] | None = None) -> SweepOutcome:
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
        :mod:`~hybrid_impedance.experiments.engines`); a run is reused only from a record of
        the same engine.
    report : see :data:`Report`; its files are added to :attr:`SweepOutcome.files`.

    Returns
    -------
    SweepOutcome
        With :attr:`SweepOutcome.failed` the points whose run failed (status ``"error"``),
        each with its error in the table, and a :class:`FailedPointsWarning` saying how many
        and the first error when there are any; a diverged point (status ``"diverged"``) is a
        result, not a failure.
    building : called as ``building(built, total)`` while the points are built
        (:meth:`Study.points`), from the first point on.

    Raises
    ------
    ParameterError
        Before anything runs, if the study has too many points or a point cannot be built (the
        message names the parameter), if ``engine`` does not exist or is not installed, or if
        a swept parameter is one the engine does not read (``mujoco.solref`` on the
        Python engine).
    UnsupportedError
        Before anything runs, if the named engine cannot run a point ("auto" falls back), or
        if the default process pool would be started from the top level of a script outside
        ``if __name__ == "__main__":`` (the workers would import it and run it again).
    ParameterError
        Before the points are built, if ``out`` is a file, a name the file system refuses or
        a folder that cannot be written (a folder this call created is removed again when the
        study is refused before its runs).
    FolderInUseError
        Before anything runs, if another sweep holds ``out``.
    ResourceLimitError
        Within about a second, if building the points would take longer than the expansion
        budget (:meth:`Study.points`).
    """
    if executor is None:
        refuse_unguarded_main()
        check_workers(workers)
    folder = None if out is None else Path(out)
    with _new_folder(folder):
        points = study.points(building)
        scenarios = {p.key: p.scenario for p in points}
        chosen = {key: choose(scenario, engine)[0] for key, scenario in scenarios.items()}
        _refuse_ignored(study, {e.name: e for e in chosen.values()})
    engines = {key: e.name for key, e in chosen.items()}
    with _holding(folder):
        earlier = _earlier(folder, resume)
        done = {key: earlier.runs[key, name] for key, name in engines.items()
                if earlier.runs.get((key, name), {}).get("status") in FINISHED}
        _warn_other_engines(earlier, engines, done, folder)
        todo = {k: s for k, s in scenarios.items() if k not in done}
        runs = {**done, **_execute(todo, engines, _executor(executor, workers), progress,
                                   None if folder is None else folder / CHECKPOINT)}
        result = table(study, points, runs)
        files: tuple[Path, ...] = () if folder is None else write_table(result, folder)
        if report is not None:
            files = (*files, *report(result))
    outcome = SweepOutcome(result, executed=len(todo), reused=len(done), files=files,
                           rejected=earlier.rejected)
    if outcome.failed:
        first = result[result["status"] == "error"].iloc[0]
        warnings.warn(f"{outcome.failed} of {len(result)} points of study {study.name!r} failed "
                      f"(status error; the first, {first['sweep']}[{first['point']}]: "
                      f"{first['error']}); their errors are in the outcome's table, and "
                      "run_study on the same out runs them again", FailedPointsWarning,
                      stacklevel=2)
    return outcome


def _refuse_ignored(study: Study, engines: dict[str, Any]) -> None:
    """A swept parameter an engine running the study does not read is an error: every point
    would run the same.

    Raises
    ------
    ParameterError
        Naming the sweep, the parameter and the engine.
    """
    for sweep in study.sweeps:
        for name in sweep.parameters:
            path = resolve(name).path
            for engine in engines.values():
                for prefix in getattr(engine, "ignored", ()):
                    if path == prefix or path.startswith((prefix + ".", prefix + "[")):
                        raise ParameterError(
                            f"sweep {sweep.name!r} varies {name!r}, which the {engine.name} "
                            "engine does not read: every point would run the same; sweep it "
                            "on an engine that reads it or remove it from the study")


def _warn_other_engines(earlier: Checkpoint, engines: dict[str, str], done: dict[str, dict],
                        folder: Path | None) -> None:
    """Say so when finished runs of the study's points in the checkpoint ran on another engine
    than this sweep's (they are not reused)."""
    other = sorted({name for (key, name), record in earlier.runs.items()
                    if key in engines and key not in done and name != engines[key]
                    and record["status"] in FINISHED})
    if other:
        count = sum(1 for key in engines if key not in done and any(
            (key, name) in earlier.runs for name in other))
        warnings.warn(f"{folder}: {count} point(s) finished on the {', '.join(other)} engine; "
                      f"this sweep runs them again on {', '.join(sorted(set(engines.values())))} "
                      "(a run is reused only on the engine that made it)", CheckpointWarning,
                      stacklevel=3)


@contextlib.contextmanager
def _new_folder(folder: Path | None) -> Iterator[None]:
    """The output folder checked and created (:func:`writable_folder`) for the ``with``
    block, and removed again if the block fails and the folder it created is still empty."""
    if folder is None:
        yield
        return
    try:
        created = not folder.exists()
    except OSError:
        created = False
    writable_folder(folder)
    try:
        yield
    except BaseException:
        if created and not any(folder.iterdir()):
            folder.rmdir()
        raise


def _holding(folder: Path | None) -> contextlib.AbstractContextManager[None]:
    """The output folder (checked and created by :func:`_new_folder`) locked for the ``with``
    block (nothing without one)."""
    if folder is None:
        return contextlib.nullcontext()
    return hold_folder(folder)


def _earlier(folder: Path | None, resume: bool) -> Checkpoint:
    """The runs already in the folder's checkpoint, its rejected lines warned about; none
    without a folder, or without resuming (then the checkpoint is emptied)."""
    if folder is None:
        return Checkpoint({}, ())
    path = folder / CHECKPOINT
    if not resume:
        with atomic_write(path):
            pass
        return Checkpoint({}, ())
    earlier = load_checkpoint(path)
    if earlier.rejected:
        shown = "; ".join(map(str, earlier.rejected[:5]))
        more = len(earlier.rejected) - 5
        warnings.warn(f"{path}: {len(earlier.rejected)} line(s) ignored, not valid records "
                      f"(moved to {REJECTED}; the points they held run again): {shown}"
                      + (f"; and {more} more" if more > 0 else ""), CheckpointWarning,
                      stacklevel=3)
    return earlier


def _execute(scenarios: dict[str, Scenario], engines: dict[str, str],
             pool: contextlib.AbstractContextManager[Executor], progress: Progress | None,
             checkpoint: Path | None) -> dict[str, dict]:
    """Run ``scenarios`` (hash → scenario) on the executor ``pool`` gives, each on its engine
    (hash → engine name), appending each record to the checkpoint as soon as it is known;
    their records by hash."""
    runs: dict[str, dict] = {}
    with pool as executor:
        futures = {executor.submit(evaluate, s, engines[k]): k for k, s in scenarios.items()}
        if progress is not None:
            progress(0, len(futures), None)
        try:
            for count, future in enumerate(as_completed(futures), 1):
                key = futures[future]
                runs[key] = record = _record(future, engines[key])
                if checkpoint is not None:
                    append_run(checkpoint, key, scenarios[key], record)
                if progress is not None:
                    progress(count, len(futures), record)
        finally:
            for future in futures:
                future.cancel()
    return runs


def _record(future: Future, engine: str) -> dict[str, Any]:
    """The record a finished run returned, or an ``"error"`` record if it was lost."""
    try:
        record: dict[str, Any] = future.result()
    except Exception as err:     # the worker died or the task was lost
        record = {"status": "error", "error": f"{type(err).__name__}: {err}",
                  "wall_time": math.nan, "engine": engine, "engine_path": None}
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
