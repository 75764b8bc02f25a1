"""Many tuners on one storage, as real processes: started together on a new SQLite file or a
new PostgreSQL database (a server this module starts with pgserver), they run exactly the
trials asked for, none lost, twice or crashing a tuner; a live tuner's trials are never failed
as stale while its main thread is busy; a tuner survives another failing its trial.

Before the storage lock, two tuners started together failed in 14 of 25 attempts on SQLite (a
race creating the tables, ``UNIQUE constraint failed: alembic_version``, or 8 trials for 7)
and in 7 of 8 on PostgreSQL (``CREATE TYPE studydirection`` twice, or 8 trials); the busy and
the failed-trial cases crashed with ``UpdateFinishedTrialError``."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")

from hybrid_impedance.experiments.tune.storage import StorageLock  # noqa: E402

pytestmark = pytest.mark.corpus

STUDY = """\
name = "shared"
seed = 1
[base]
catalogue = "thesis"
duration = {duration}
[space]
"controller.c1[2]" = {{ low = 10.0, high = 40.0, log = true }}
[[objective]]
figure = "torque_rms"
reduce = "norm"
"""

TUNER = r"""
import sys, time
from hybrid_impedance.experiments import tune
from hybrid_impedance.experiments.tune import tuner   # imported before the start time
import optuna

file, out, trials, storage, start, heartbeat, workers, pause = sys.argv[1:9]
def progress(p):
    time.sleep(float(pause))            # the main thread busy for this long after each trial
time.sleep(max(0.0, float(start) - time.time()))
outcome = tune.tune(tune.load_tuning_file(file), out, trials=int(trials), workers=int(workers),
                    storage=storage, heartbeat=int(heartbeat), progress=progress)
print(outcome.executed)
for note in outcome.notes:
    print(note, file=sys.stderr)
"""


@pytest.fixture(scope="module")
def postgres(tmp_path_factory):
    """A PostgreSQL server of this module's own (pgserver); its URL for a new database."""
    try:
        import pgserver
        server = pgserver.get_server(tmp_path_factory.mktemp("pg"), cleanup_mode="stop")
    except Exception as err:         # no pgserver, or its server cannot start here
        if os.environ.get("CI"):
            pytest.fail(f"CI must run the PostgreSQL cases: pgserver did not start: {err}")
        pytest.skip(f"no PostgreSQL server: pgserver did not start ({type(err).__name__}: "
                    f"{err}); pip install -e '.[test]'")
    count = [0]

    def new_database() -> str:
        count[0] += 1
        server.psql(f"CREATE DATABASE tune{count[0]};")
        return server.get_uri().replace("postgresql://", "postgresql+psycopg://").replace(
            "/postgres?", f"/tune{count[0]}?")

    yield new_database
    server.cleanup()


def _storage(backend: str, folder: Path, postgres_factory) -> str:
    if backend == "sqlite":
        return f"sqlite:///{folder / 'shared.db'}"
    return postgres_factory()


def _start(folder: Path, storage: str, count: int, trials: int, *, duration: float = 0.05,
           heartbeat: int = 10, workers: int = 1, pause: float = 0.0) -> list[subprocess.Popen]:
    """``count`` tuners on ``storage``, each with its own --out, released at one instant once
    all have imported the tuner."""
    file = folder / "study.toml"
    file.write_text(STUDY.format(duration=duration))
    start = time.time() + 8.0
    return [subprocess.Popen(
        [sys.executable, "-c", TUNER, str(file), str(folder / f"out{i}"), str(trials), storage,
         str(start), str(heartbeat), str(workers), str(pause)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=os.environ.copy())
        for i in range(count)]


def _finish(tuners: list[subprocess.Popen]) -> list[tuple[int, str, str]]:
    """Each tuner's exit status, stdout and stderr, once it has exited."""
    outputs = [t.communicate(timeout=600) for t in tuners]
    return [(t.returncode, out, err) for t, (out, err) in zip(tuners, outputs, strict=True)]


def _states(storage: str) -> Counter:
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    return Counter(t.state.name for t in optuna.load_study(study_name="shared",
                                                           storage=storage).trials)


@pytest.mark.parametrize("backend", ["sqlite", "postgresql"])
def test_tuners_started_together_on_a_new_storage_run_exactly_the_trials_asked_for(
        backend, tmp_path, request):
    factory = request.getfixturevalue("postgres") if backend == "postgresql" else None
    for attempt in range(3):
        folder = tmp_path / str(attempt)
        folder.mkdir()
        storage = _storage(backend, folder, factory)
        results = _finish(_start(folder, storage, 3, 7))
        assert [code for code, _, _ in results] == [0, 0, 0], [err for _, _, err in results]
        assert sum(int(out.split()[-1]) for _, out, _ in results) == 7
        assert _states(storage) == {"COMPLETE": 7}


def test_a_busy_tuners_trials_are_never_failed_as_stale(tmp_path):
    """Tuner A keeps its main thread busy 5 s after every trial (longer than the 3 s grace
    period) while its second worker runs a trial; this process fails stale trials every 0.3 s,
    as another tuner does. A's heartbeats come from a thread of their own: nothing is failed."""
    storage = _storage("sqlite", tmp_path, None)
    (tuner,) = _start(tmp_path, storage, 1, 5, heartbeat=1, workers=2, pause=5.0)
    lock = StorageLock(storage)
    while tuner.poll() is None:
        time.sleep(0.3)
        try:
            with lock():
                optuna.storages.fail_stale_trials(optuna.load_study(
                    study_name="shared", storage=optuna.storages.RDBStorage(
                        storage, heartbeat_interval=1, grace_period=3)))
        except KeyError:                      # no study yet
            continue
    ((code, out, err),) = _finish([tuner])
    assert code == 0, err
    assert _states(storage) == {"COMPLETE": 5}


@pytest.mark.parametrize("backend", ["sqlite", "postgresql"])
def test_a_tuner_survives_another_failing_its_trial(backend, tmp_path, request):
    """Another tuner (here, this process) fails a running trial of tuner A: A drops that
    trial's outcome with a note, runs another in its place and ends with its trials."""
    factory = request.getfixturevalue("postgres") if backend == "postgresql" else None
    storage = _storage(backend, tmp_path, factory)
    (tuner,) = _start(tmp_path, storage, 1, 3, duration=0.3)
    failed = None
    lock = StorageLock(storage)
    deadline = time.monotonic() + 300
    while failed is None and tuner.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
        with lock():                          # as another tuner fails a trial
            try:
                study = optuna.load_study(study_name="shared", storage=storage)
            except KeyError:
                continue
            for trial in study.get_trials(states=(optuna.trial.TrialState.RUNNING,)):
                study._storage.set_trial_state_values(trial._trial_id,
                                                      optuna.trial.TrialState.FAIL)
                failed = trial.number
                break
    ((code, out, err),) = _finish([tuner])
    assert failed is not None and code == 0, err
    assert f"trial {failed} was failed by another tuner as stale" in err
    assert _states(storage) == {"COMPLETE": 3, "FAIL": 1}
