"""The study runner: Optuna's ask-and-tell over a pool of workers, resumable.

The tuner process holds the Optuna study; it asks the sampler for a trial, sends the trial's
parameters to a worker (:func:`~hybrid_impedance.experiments.tune.trial.evaluate_trial`), and
tells the study the outcome when it comes back, keeping as many trials in flight as there are
workers. Only the tuner writes the storage, so the workers need no access to it: a local process
pool (``workers`` processes; one runs in the tuner's own process) or a Dask cluster (a
``dask.distributed.Client``, as the sweeps use it) run them alike.

* **Sampler**: Optuna's TPE (``sampler = "tpe"``, multivariate, with the constant liar for the
  trials in flight) or NSGA-II (``"nsga2"``), both multi-objective and constrained: each
  constraint is stored with its trial (``Trial.set_constraint``, which replaced the samplers'
  ``constraints_func`` in Optuna 5; feasible when every value is ≤ 0) and the samplers use them
  as Optuna does (constrained domination, feasibility-weighted TPE); they are not a penalty on
  the objectives. A pruned trial (a run diverged) has no objective values; it is
  never on the Pareto front.
* **First trial**: the base scenario's values of the searched parameters
  (``study.enqueue_trial``), so the tuned result can be compared with, and is never worse
  than, the base.
* **Storage**: SQLite ``DIR/tune.db`` by default, or a SQLite or PostgreSQL URL shared by any
  number of tuners (:mod:`~hybrid_impedance.experiments.tune.storage`: the lock, heartbeats and
  owners that keep every trial once). ``trials`` is the number of finished trials (complete,
  pruned, or failed by an error of their own) the study reaches, over all its tuners: each
  claims a trial only while the finished and running ones are fewer, and waits for the others'
  running trials (taking over any that are lost) until the study has them. Running the same
  command again continues the study up to it, and no finished trial runs again. A trial that
  was running when its tuner was killed is failed and run afresh: at once when that tuner was
  a process of this machine, else once its heartbeat (recorded every ``heartbeat`` s) is older
  than three heartbeats. A resumed study must come from the same tuning file (the file's
  content is stored with the study; ``trials`` and ``engine`` may change) and the same robot
  model (:func:`robot_model`).
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import time
import warnings
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...model.errors import Argument, ParameterError, TuningError
from ...model.robot import Robot, cached_loads
from ..engines import choose
from ..scenario import Scenario
from ..sweep.lock import hold_folder
from ..sweep.parameters import get_parameter, set_parameters
from ..sweep.workers import available_cores, check_workers, owned_pool
from .checks import integer
from .storage import Heartbeats, StorageLock, alive, open_storage, owner
from .trial import TrialJob, evaluate_trial, run_settings
from .tuning_file import MAX_TRIALS, TuningFile

__all__ = ["STORAGE", "TuneOutcome", "TuneProgress", "tune"]

STORAGE = "tune.db"
"""The default storage's file name in the output folder."""

HEARTBEAT = 10
"""Seconds between two heartbeats of a running trial (the default of :func:`tune`)."""

OWNER = "tuner"
"""The user attribute of a trial naming the tuner that runs it (:func:`.storage.owner`)."""


@dataclass(frozen=True)
class TuneProgress:
    """The state of a study after a trial finished.

    Attributes
    ----------
    done : finished trials in the study (complete, pruned, failed by an error).
    target : finished trials the study is run to.
    pruned : trials pruned (a run diverged). failed : trials whose runs failed otherwise.
    feasible : complete trials meeting every constraint.
    best : objective → its best value over the feasible trials so far.
    seconds_left : estimate of the wall time left, s (None before the first trial of this call).
    """

    done: int
    target: int
    pruned: int
    failed: int
    feasible: int
    best: dict[str, float]
    seconds_left: float | None


Progress = Callable[[TuneProgress], None]


@dataclass(frozen=True)
class TuneOutcome:
    """What :func:`tune` did.

    Attributes
    ----------
    study : the Optuna study.
    executed : trials finished by this call. reused : trials finished before it.
    seconds : wall time of this call, s.
    files : the outputs written (:mod:`~hybrid_impedance.experiments.tune.outputs`).
    chosen : number of the trial written as ``best.toml`` (None if no trial is feasible).
    engine : the engine the runs asked for.
    storage : the storage's database URL.
    unwritten : one line per output that could not be written (a plot; the data are written
        first).
    notes : one line per trial whose outcome was dropped (another tuner had failed it).
    """

    study: Any
    executed: int
    reused: int
    seconds: float
    files: tuple[Path, ...] = ()
    chosen: int | None = None
    engine: str = "python"
    storage: str = ""
    unwritten: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()


@contextlib.contextmanager
def _thread() -> Iterator[Executor]:
    """One worker thread: the trial runs in this process while the tuner's thread keeps its
    heartbeat; an exception (a Ctrl-C) cancels what has not started and does not wait."""
    pool = ThreadPoolExecutor(1, thread_name_prefix="trial")
    try:
        yield pool
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _pool(executor: Any, workers: int | None) -> tuple[
        contextlib.AbstractContextManager[Executor], int]:
    """The executor to run trials on and how many trials to keep in flight."""
    if executor is None:
        count = workers or available_cores()
        if count == 1:
            return _thread(), 1
        return owned_pool(count), count
    if hasattr(executor, "get_executor"):              # a dask.distributed.Client
        threads = sum(executor.nthreads().values()) or 1
        return contextlib.nullcontext(executor.get_executor()), workers or threads
    return contextlib.nullcontext(executor), workers or available_cores()


def _base_values(file: TuningFile, base: Scenario) -> dict[str, Any]:
    """The base scenario's value of every searched parameter, each name checked."""
    data = base.to_dict()
    values = {}
    for p in file.space.parameters:
        try:
            value = get_parameter(data, p.name)
        except (KeyError, IndexError, TypeError):
            probe = p.choices[0] if p.choices else p.low
            try:
                set_parameters(base, {p.name: probe})
            except ParameterError as err:
                raise TuningError(f"[space]: {err}") from None
            raise TuningError(f"[space]: cannot read {p.name!r} in the base scenario") from None
        values[p.name] = p.base_value(value)
    try:
        set_parameters(base, values)
    except ParameterError as err:
        raise TuningError(f"[space]: {err}") from None
    return values


def _check_objectives(file: TuningFile, base: Scenario) -> None:
    """Read each objective from the figures of a run of ``base`` two control periods long, so
    that a figure the scenario's metrics do not have is refused before the storage and the
    output folder are made (the first trial found it, after both).

    Raises
    ------
    TuningError
        Naming the objective and the figures there are.
    """
    from ...analysis import metrics

    with cached_loads():
        probe = base.with_duration(2 * base.simulation.control_dt).run()
    figures = metrics.summary(probe, params=base.controller)
    for objective in file.objectives:
        objective.value(figures)


def _robot(file: TuningFile, base: Scenario) -> tuple[tuple[float, ...], str]:
    """The arm's effort limits, N·m (checked against the effort constraint), and its
    :func:`robot_model`."""
    with cached_loads():
        robot = Robot.load(base.robot, base.ee_frame, base.locked_joints)
    limit = robot.effort_limit
    if file.constraints.effort_limits and not np.any(limit > 0):
        raise TuningError(f"constraint effort_limits is impossible: {robot.name} has no effort "
                          "limits in its URDF; remove it from [constraints] or give the joints "
                          "<limit effort>")
    return tuple(float(v) for v in limit), robot_model(robot)


def _target_stiffness(file: TuningFile, base: Scenario) -> tuple[float, ...] | None:
    """The base law's K_F per task axis, N/m (``target_stiffness``), when the contact force is
    constrained.

    Raises
    ------
    TuningError
        If the base law has no target stiffness.
    """
    if file.constraints.contact_force is None:
        return None
    with cached_loads():
        robot = Robot.load(base.robot, base.ee_frame, base.locked_joints)
    stiffness = base.controller.target_stiffness(len(base.task.axis_names(robot)))
    if stiffness is None:
        raise TuningError(f"constraint contact_force is impossible: the base law "
                          f"{type(base.controller).__name__} has no target stiffness (only "
                          "ABSMC-PID and the Cartesian impedance baseline give one); remove it "
                          "from [constraints]")
    return tuple(float(v) for v in stiffness)


def _sampler(file: TuningFile, offset: int) -> Any:
    import optuna

    seed = (file.seed + offset) % 2**32             # NumPy's legacy generator: below 2^32
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if file.sampler == "nsga2":
            return optuna.samplers.NSGAIISampler(seed=seed)
        return optuna.samplers.TPESampler(seed=seed, multivariate=True, constant_liar=True)


def _finished(trial: Any) -> bool:
    """Whether a trial counts towards the target: complete, pruned, or failed by its runs
    (not by a killed tuner)."""
    from optuna.trial import TrialState

    return trial.state in (TrialState.COMPLETE, TrialState.PRUNED) or (
        trial.state == TrialState.FAIL and "message" in trial.user_attrs)


def robot_model(robot: Robot) -> str:
    """A digest of everything the simulation reads of ``robot``'s model: its joints (kind,
    placement, limits, damping, friction, armature), its bodies' inertias, its frames and its
    reference configuration, so a study continues only on the robot it was started on (an
    edited URDF, mesh-free or not, an example-robot-data arm of another version)."""
    model = robot.model
    digest = hashlib.sha256()

    def add(*values: Any) -> None:
        for value in values:
            digest.update(repr(value).encode() if isinstance(value, str) else
                          np.ascontiguousarray(value, dtype=float).tobytes())

    add(str(model.nq), str(model.nv), model.gravity.linear)
    for j in range(model.njoints):
        inertia = model.inertias[j]
        add(model.names[j], model.joints[j].shortname(), str(model.parents[j]),
            model.jointPlacements[j].homogeneous, inertia.mass, inertia.lever, inertia.inertia)
    add(model.lowerPositionLimit, model.upperPositionLimit, model.velocityLimit,
        model.effortLimit, model.damping, model.friction, model.armature, robot.reference_q)
    for frame in model.frames:
        add(frame.name, str(frame.parentJoint), frame.placement.homogeneous)
    return digest.hexdigest()


def _open_study(file: TuningFile, storage: Any, lock: StorageLock, model: str,
                base_values: dict[str, Any]) -> Any:
    """The study of ``file`` in ``storage``, created or resumed under ``lock``: its tuning file
    and robot model checked (or recorded), the trials of dead tuners of this host failed, the
    base trial enqueued if the study has none."""
    import optuna
    from optuna.trial import TrialState

    directions = [o.direction for o in file.objectives]
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with lock():
        study = optuna.create_study(storage=storage, study_name=file.name,
                                    directions=directions, load_if_exists=True)
        stored = study.user_attrs.get("config")
        if stored is None:
            study.set_user_attr("config", file.config)
            study.set_user_attr("robot_model", model)
        elif stored != file.config:
            raise TuningError(f"the storage holds a study {file.name!r} tuned with another "
                              "tuning file (or other --set values); give another --out (or "
                              "--storage), or the same file and settings to continue it")
        elif study.user_attrs.get("robot_model") != model:
            raise TuningError(f"the robot model of study {file.name!r} has changed since it "
                              f"started ({file.base.scenario().robot}: its URDF, inertias, "
                              "joints or limits differ, or the study predates robot checks): its "
                              "trials describe another arm; give another --out (or --storage, "
                              "or name) to start a new study")
        if [d.name.lower() for d in study.directions] != directions:
            raise TuningError(f"the stored study {file.name!r} has other objectives; give "
                              "another --out")
        _fail_lost(study, storage)
        if not any(t.user_attrs.get("base") and (t.state != TrialState.FAIL or _finished(t))
                   for t in study.get_trials(deepcopy=False)):
            study.enqueue_trial(base_values, user_attrs={"base": True})
    return study


def _fail_lost(study: Any, storage: Any) -> None:
    """Fail the running trials no tuner runs any more: those of a dead process of this host,
    those whose heartbeat is older than the grace period, and those without an owner (call
    under the storage's lock: a claim records the trial's owner and first heartbeat under it,
    so a running trial without one was left by a tuner killed in the middle of its claim)."""
    import optuna
    from optuna.trial import TrialState

    for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        recorded = trial.user_attrs.get(OWNER)
        if recorded is None or not alive(recorded):
            with contextlib.suppress(optuna.exceptions.UpdateFinishedTrialError):
                storage.set_trial_state_values(trial._trial_id, state=TrialState.FAIL)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)


@contextlib.contextmanager
def _folder(out: Path) -> Iterator[None]:
    out.mkdir(parents=True, exist_ok=True)
    with hold_folder(out):
        yield


def tune(file: TuningFile, out: str | Path, *, trials: int | None = None,
         workers: int | None = None, executor: Any = None, storage: str | None = None,
         engine: str | None = None, progress: Progress | None = None,
         heartbeat: int = HEARTBEAT) -> TuneOutcome:
    """Run (or continue) the study of ``file`` and write its outputs into ``out``.

    Parameters
    ----------
    file : the tuning file (:func:`~hybrid_impedance.experiments.tune.load_tuning_file`).
    out : output folder: the default storage, ``best.toml``, ``pareto.png``,
        ``importance.png``, ``trials.csv``.
    trials : finished trials to reach (default: the file's ``trials``).
    workers : trials run at once (default one per core; 1 runs them in a thread of this
        process).
    executor : a ``dask.distributed.Client`` (or any ``concurrent.futures.Executor``) to run
        trials on instead of local processes.
    storage : an Optuna database URL (default ``sqlite:///OUT/tune.db``).
    engine : what runs each scenario (default: the file's ``engine``).
    progress : called after each finished trial with a :class:`TuneProgress`.
    heartbeat : seconds between two heartbeats of a running trial.

    Raises
    ------
    TuningError
        Before anything runs, for an unknown parameter, a base value that is not one number, an
        impossible constraint, a storage that cannot be opened or holds another study; during
        the study, for an objective the figures do not have.
    ParameterError, UnsupportedError
        Before anything runs, for an engine that does not exist or cannot run the scenario.
    FolderInUseError
        If another tuner (or sweep) holds ``out``.
    """
    from optuna.trial import TrialState

    from .outputs import write_outputs, write_trials_csv

    started = time.perf_counter()
    folder = Path(out)
    target = integer(Argument("trials"), file.trials if trials is None else trials, 1, MAX_TRIALS)
    engine = file.engine if engine is None else engine
    base = file.base.scenario()
    base_values = _base_values(file, base)
    effort_limit, model = _robot(file, base)
    target_stiffness = _target_stiffness(file, base)
    _check_objectives(file, base)
    runs = file.robust.runs
    choose(set_parameters(base, run_settings(base_values, runs[0])), engine)
    url = storage or f"sqlite:///{(folder / STORAGE).resolve()}"
    lock = StorageLock(url)                  # a URL it refuses creates no folder
    if executor is None and (workers or available_cores()) > 1:
        check_workers(workers)
    with _folder(folder):
        rdb = open_storage(url, lock, heartbeat, storage is None)
        study = _open_study(file, rdb, lock, model, base_values)
        earlier = sum(map(_finished, study.get_trials(deepcopy=False)))
        study.sampler = _sampler(file, len(study.get_trials(deepcopy=False)))
        pool, capacity = _pool(executor, workers)
        executed = 0
        notes: list[str] = []
        running: dict[Future, Any] = {}
        me = owner()

        def job(params: dict[str, Any]) -> TrialJob:
            return TrialJob(base, params, runs, file.objectives, file.constraints,
                            file.robust.quantile, effort_limit, engine, target_stiffness)

        def claim(beats: Heartbeats) -> Any | None:
            """A new trial of this tuner, or None once the finished and running trials of the
            study (any tuner's) reach the target."""
            with lock():
                trials_now = study.get_trials(deepcopy=False)
                busy = sum(t.state == TrialState.RUNNING for t in trials_now)
                if sum(map(_finished, trials_now)) + busy >= target:
                    return None
                with warnings.catch_warnings():
                    warnings.filterwarnings("ignore", "Heartbeat of storage")
                    trial = study.ask()
                trial.set_user_attr(OWNER, me)
                beats.add(trial._trial_id)            # no public id in ask-and-tell
            return trial

        with pool as pool_executor, Heartbeats(rdb, heartbeat) as beats:
            try:
                while True:
                    while len(running) < capacity and (trial := claim(beats)) is not None:
                        running[pool_executor.submit(evaluate_trial,
                                                     job(file.space.suggest(trial)))] = trial
                    if not running and sum(map(_finished, study.get_trials(
                            deepcopy=False))) >= target:
                        break
                    if running:
                        done, _ = wait(running, timeout=heartbeat, return_when=FIRST_COMPLETED)
                    else:                        # other tuners' trials: wait for them
                        done = set()
                        time.sleep(min(heartbeat, 1.0))
                    for future in done:
                        trial = running.pop(future)
                        beats.discard(trial._trial_id)
                        note = _tell(study, lock, trial, future, file)
                        if note:
                            notes.append(note)
                            continue
                        executed += 1
                        write_trials_csv(study, file, folder)
                        if progress is not None:
                            progress(_progress(study, file, target, executed,
                                               time.perf_counter() - started))
                    with lock():
                        _fail_lost(study, rdb)
            except BaseException:
                for trial in running.values():
                    with contextlib.suppress(Exception):
                        study.tell(trial, state=TrialState.FAIL)
                raise
        written = write_outputs(study, file, folder)
    return TuneOutcome(study, executed, earlier, time.perf_counter() - started, written.files,
                       written.chosen, engine, url, written.problems, tuple(notes))


def _tell(study: Any, lock: StorageLock, trial: Any, future: Future, file: TuningFile) -> str:
    """Store a finished trial's outcome and tell the study, under the storage's ``lock``; what
    went wrong if another tuner failed the trial first (it found it stale: this tuner was
    stopped for longer than the grace period), else ``""``."""
    from optuna.trial import TrialState

    try:
        outcome = future.result()
    except Exception as err:         # the worker died or the task was lost
        outcome = {"status": "error", "message": f"{type(err).__name__}: {err}", "runs": []}
    with lock():
        if study._storage.get_trial(trial._trial_id).state != TrialState.RUNNING:
            return (f"trial {trial.number} was failed by another tuner as stale (this tuner did "
                    "not beat for longer than the grace period); its outcome is dropped and "
                    "the study runs another trial in its place")
        _store(study, trial, outcome, file)
    return ""


def _store(study: Any, trial: Any, outcome: dict[str, Any], file: TuningFile) -> None:
    """Tell the study the ``outcome`` of ``trial`` (:func:`.trial.evaluate_trial`)."""
    from optuna.trial import TrialState

    trial.set_user_attr("runs", outcome["runs"])
    trial.set_user_attr("wall_time", round(outcome.get("wall_time", math.nan), 3))
    status = outcome["status"]
    if status == "ok":
        for name, value in zip(file.constraints.names, outcome["constraints"], strict=True):
            trial.set_constraint(name, value)
        study.tell(trial, outcome["values"])
        return
    trial.set_user_attr("message", outcome["message"])
    if status == "pruned":                # infeasible for the samplers, never on the front
        for name in file.constraints.names:
            trial.set_constraint(name, 1.0)
        study.tell(trial, state=TrialState.PRUNED)
        return
    study.tell(trial, state=TrialState.FAIL)
    if status == "config":
        raise TuningError(outcome["message"])


def _progress(study: Any, file: TuningFile, target: int, executed: int,
              elapsed: float) -> TuneProgress:
    from optuna.trial import TrialState

    trials = study.get_trials(deepcopy=False)
    done = sum(map(_finished, trials))
    feasible = [t for t in trials if t.state == TrialState.COMPLETE
                and all(c <= 0 for c in t.constraints.values())]
    best = {}
    for i, o in enumerate(file.objectives):
        if feasible:
            pick = min if o.direction == "minimize" else max
            best[o.figure] = pick(t.values[i] for t in feasible)
    left = max(target - done, 0)
    return TuneProgress(done, target, sum(t.state == TrialState.PRUNED for t in trials),
                        sum(t.state == TrialState.FAIL and "message" in t.user_attrs
                            for t in trials),
                        len(feasible), best, elapsed / executed * left if executed else None)
