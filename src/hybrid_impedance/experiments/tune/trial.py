"""The robust trial: one set of parameters run over the file's seeds and payloads.

:func:`evaluate_trial` runs in a worker process (a local process or a Dask worker): it sets the
trial's parameters, the seed and the payload in the base scenario, runs each, and returns the
figures of every run and the trial's objective values (each at the file's quantile of its runs,
towards the bad side: the worst run by default) and constraint values (the worst run). The first
run that diverges ends the trial: it is pruned, its other runs are not run, and nothing of it is
averaged into the objectives.

Building a scenario loads its robot twice (the controller's model and the plant), 0.5–0.8 s for
an example-robot-data arm, more than a short run. The runs are made inside
:func:`~hybrid_impedance.model.robot.cached_loads`, so each worker process parses and checks a
robot's URDF once, at its first run, and every later run of that process copies the Pinocchio
model instead (under 1 ms).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...analysis import metrics
from ...model.errors import TuningError
from ...model.robot import cached_loads
from ...plant.simulation import SimulationDiverged
from ..scenario import Scenario
from ..sweep.parameters import set_parameters
from .objectives import Constraints, Objective
from .tuning_file import RunSpec

__all__ = ["TrialJob", "evaluate_trial", "run_settings"]


@dataclass(frozen=True)
class TrialJob:
    """What a worker needs to score one trial.

    Parameters
    ----------
    base : the base scenario.
    params : the trial's parameters (dotted name → value).
    runs : the seeds and payloads to run.
    objectives, constraints : what to score.
    quantile : see :class:`~hybrid_impedance.experiments.tune.tuning_file.Robust`.
    effort_limit : the arm's joint effort limits, N·m (0: none), for the effort constraint.
    engine : what runs each scenario.
    target_stiffness : the base law's K_F per task axis, N/m, for the contact-force constraint
        (None without it).
    """

    base: Scenario
    params: Mapping[str, Any]
    runs: tuple[RunSpec, ...]
    objectives: tuple[Objective, ...]
    constraints: Constraints
    quantile: float
    effort_limit: tuple[float, ...]
    engine: str = "python"
    target_stiffness: tuple[float, ...] | None = None


def run_settings(params: Mapping[str, Any], run: RunSpec) -> dict[str, Any]:
    """The dotted settings of one run of a trial: its parameters, seed and payload."""
    return {**params, "simulation.seed": run.seed, "payload_mass": run.payload}


def evaluate_trial(job: TrialJob) -> dict[str, Any]:
    """Score one trial (see the module docstring); never raises.

    Returns
    -------
    dict
        ``status`` ("ok", "pruned" after a divergence, "error" for a run that failed
        otherwise, or "config" for an error of the tuning file, e.g. an unknown figure), the
        ``runs`` (seed, payload kg, objective and constraint values of each), ``values`` and
        ``constraints`` of the trial (for "ok"), ``message`` (otherwise) and ``wall_time`` (s).
    """
    started = time.perf_counter()
    limit = np.asarray(job.effort_limit, dtype=float)
    stiffness = None if job.target_stiffness is None else np.asarray(job.target_stiffness)
    runs: list[dict[str, Any]] = []
    out: dict[str, Any] = {"runs": runs}
    try:
        with cached_loads():
            for run in job.runs:
                scenario = set_parameters(job.base, run_settings(job.params, run))
                try:
                    result = scenario.run(engine=job.engine)
                except SimulationDiverged as err:
                    out.update(status="pruned", message=f"seed {run.seed}, payload "
                               f"{run.payload:g} kg: {err}")
                    break
                figures = metrics.summary(result, params=scenario.controller)
                runs.append({"seed": run.seed, "payload": run.payload,
                             "values": [o.value(figures) for o in job.objectives],
                             "constraints": job.constraints.values(result, figures, limit,
                                                                     stiffness),
                             "engine": result.metadata.get("engine", job.engine),
                             "engine_path": result.info.engine_path})
            else:
                values = [o.aggregate([r["values"][i] for r in runs], job.quantile)
                          for i, o in enumerate(job.objectives)]
                undefined = [o.figure for o, v in zip(job.objectives, values, strict=True)
                             if np.isnan(v)]
                out.update(status="ok", values=values, constraints=np.max(
                    [r["constraints"] for r in runs], axis=0).tolist()
                    if job.constraints.names else [])
                if undefined:
                    out.update(status="error", message=f"objective {undefined[0]} is NaN (e.g. "
                               "free tracking of a run no longer than its 1 s settling time)")
    except TuningError as err:
        out.update(status="config", message=str(err))
    except Exception as err:  # one failing trial must not stop the study
        out.update(status="error", message=f"{type(err).__name__}: {err}")
    out["wall_time"] = time.perf_counter() - started
    return out
