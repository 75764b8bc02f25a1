"""Running a study on any :class:`concurrent.futures.Executor`.

Each distinct scenario of the study (points with the same scenario hash run once) is submitted
as ``executor.submit(evaluate, scenario)``: the scenario dataclass is pickled by the executor as
usual. The default executor is a local process pool with one worker per available core (``spawn``
start method, safe in a process that already runs threads); a ``dask.distributed.Client`` is used
through ``client.get_executor()`` (every worker needs ``hybrid_impedance`` installed). As with
any process pool, a script that runs a sweep must do so under ``if __name__ == "__main__":``.

With an output folder, every finished run is appended to ``runs.jsonl`` (scenario hash, the full
scenario, the record) as soon as it is known, so an interrupted or repeated sweep resumes: runs
whose hash is already there with status ``"ok"`` or ``"diverged"`` are not run again.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import time
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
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
from .parameters import get_parameter
from .records import FINISHED, append_run, flatten, read_runs, write_table
from .study import Point, Study

__all__ = ["SweepOutcome", "available_cores", "evaluate", "process_pool", "run_study", "table"]

Progress = Callable[[int, int, dict], None]
"""Called as ``progress(done, total, record)`` after each run of a sweep."""

CHECKPOINT = "runs.jsonl"


def available_cores() -> int:
    """Cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def process_pool(workers: int | None = None) -> ProcessPoolExecutor:
    """The default executor: ``workers`` processes (default one per available core), spawned."""
    return ProcessPoolExecutor(workers or available_cores(),
                               mp_context=multiprocessing.get_context("spawn"))


def _faces(scenario: Scenario, result: SimulationResult) -> dict[str, str]:
    """Faces of each obstacle touched during the run (SPEC §9: was every contact made from the
    intended side?), e.g. ``{"contact_faces_surface": "+z"}``; "" for none."""
    return {f"contact_faces_{ob.name}": ",".join(
                FACE_NAMES[f] for f in sorted(set(result.contact_face[:, i].tolist()) - {-1}))
            for i, ob in enumerate(scenario.obstacles)}


def evaluate(scenario: Scenario, engine: str = "python") -> dict[str, Any]:
    """Run one scenario on ``engine`` (:mod:`~hybrid_impedance.experiments.engines`) and return
    its record (see :mod:`~hybrid_impedance.sweep.records`).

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
    """

    table: pd.DataFrame
    executed: int
    reused: int
    files: tuple[Path, ...] = ()


def _executor(executor: Any, workers: int | None) -> contextlib.AbstractContextManager:
    if executor is None:
        return process_pool(workers)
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
        Before anything runs, if a point cannot be built (the message names the parameter),
        or if ``engine`` does not exist or is not installed.
    UnsupportedError
        Before anything runs, if the named engine cannot run a point ("auto" falls back).
    """
    points = study.points()
    scenarios = {p.key: p.scenario for p in points}
    folder = None if out is None else Path(out)
    checkpoint = None if folder is None else folder / CHECKPOINT
    done: dict[str, dict] = {}
    if checkpoint is not None:
        folder.mkdir(parents=True, exist_ok=True)
        if resume:
            done = {k: r for k, r in read_runs(checkpoint).items()
                    if k in scenarios and r["status"] in FINISHED}
        else:
            checkpoint.write_text("")
    runs = dict(done)
    for scenario in scenarios.values():
        choose(scenario, engine)
    with _executor(executor, workers) as pool:
        futures = {pool.submit(evaluate, s, engine): k for k, s in scenarios.items()
                   if k not in done}
        try:
            for count, future in enumerate(as_completed(futures), 1):
                key = futures[future]
                try:
                    record = future.result()
                except Exception as err:     # the worker died or the task was lost
                    record = {"status": "error", "error": f"{type(err).__name__}: {err}"}
                runs[key] = record
                if checkpoint is not None:
                    append_run(checkpoint, key, scenarios[key], record)
                if progress is not None:
                    progress(count, len(futures), record)
        finally:
            for future in futures:
                future.cancel()
    result = table(study, points, runs)
    files = () if folder is None else write_table(result, folder)
    return SweepOutcome(result, executed=len(futures), reused=len(done), files=files)


def table(study: Study, points: list[Point], runs: dict[str, dict]) -> pd.DataFrame:
    """The tidy results: one row per point, with columns ``sweep``, ``point``, every swept
    parameter of the study (its value in that point's scenario, also where another sweep set
    it), ``scenario_hash``, ``status``, ``error``, the figures and ``wall_time`` (s) last.
    Points with the same scenario share its run."""
    rows = []
    for p in points:
        data = p.scenario.to_dict()
        record = {k: v for k, v in runs[p.key].items() if k != "scenario"}
        rows.append({"sweep": p.sweep, "point": p.index,
                     **{name: get_parameter(data, name) for name in study.parameters},
                     "scenario_hash": p.key, **record})
    frame = pd.DataFrame(rows)
    return frame[[c for c in frame.columns if c != "wall_time"]
                 + [c for c in frame.columns if c == "wall_time"]]
