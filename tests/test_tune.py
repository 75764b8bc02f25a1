"""Tuning with Optuna: a small study on the thesis arm writes its storage, best.toml and plots;
best.toml reproduces its trial's run; rerunning continues; a killed tuner resumes; bad files
get one-line errors."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

optuna = pytest.importorskip("optuna")

from hybrid_impedance.experiments import tune  # noqa: E402
from hybrid_impedance.experiments.run_service import PairFigures  # noqa: E402
from hybrid_impedance.present.cli import main  # noqa: E402

SMALL = """\
name = "small"
seed = 1
[base]
catalogue = "thesis"
contact_aware = true
duration = 0.3
blend = 0.2
[space]
"controller.c1[2]" = { low = 10.0, high = 40.0, log = true }
"controller.approach.contact_speed" = { low = 0.02, high = 0.2 }
[robust]
seeds = [0, 1]
payloads = [0.0, 0.5]
[[objective]]
figure = "peak_impact_force_z"
[[objective]]
figure = "torque_rms"
reduce = "norm"
[constraints]
theorem6_negative_time = 1.0
"""


@pytest.fixture
def small(tmp_path: Path) -> Path:
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    return path


def _tune(file: Path, out: Path, trials: int, *extra: str) -> int:
    return main(["tune", str(file), "--out", str(out), "--trials", str(trials), "--workers",
                 "1", *extra])


def _study(out: Path):
    return optuna.load_study(study_name="small", storage=f"sqlite:///{out / 'tune.db'}")


def _states(out: Path) -> list[str]:
    """The trials' states in the tuner's storage, read only: opening it with Optuna would
    create its tables, racing the tuner creating them under its lock ("table trials already
    exists"); [] while it has no file or no tables yet."""
    import sqlite3

    if not (out / "tune.db").is_file():
        return []
    try:
        with contextlib.closing(sqlite3.connect(f"file:{out / 'tune.db'}?mode=ro", uri=True,
                                                timeout=5)) as db:
            return [row[0] for row in db.execute("SELECT state FROM trials ORDER BY number")]
    except sqlite3.Error:                                 # no tables yet, or busy
        return []


def test_a_small_study_writes_its_storage_best_toml_and_plots(small, tmp_path):
    out = tmp_path / "out"
    assert _tune(small, out, 3) == 0
    assert {p.name for p in out.iterdir()} >= {"tune.db", "best.toml", "pareto.png",
                                              "importance.png", "trials.csv"}
    trials = _study(out).trials
    assert [t.state.name for t in trials] == ["COMPLETE"] * 3
    assert trials[0].user_attrs["base"] and trials[0].params == {
        "controller.c1[2]": 20.0, "controller.approach.contact_speed": 0.05}  # the thesis's
    assert [(r["seed"], r["payload"]) for r in trials[0].user_attrs["runs"]] == [(0, 0.0),
                                                                                (1, 0.5)]
    worst = max(r["values"][1] for r in trials[0].user_attrs["runs"])
    assert trials[0].values[1] == worst                           # the worst case of the runs
    table = pd.read_csv(out / "trials.csv")
    assert list(table["trial"]) == [0, 1, 2] and table["chosen"].sum() == 1
    assert list(table["engines"]) == ["python"] * 3             # what ran each trial's runs
    assert "chosen among the feasible Pareto-optimal trials" in (out / "best.toml").read_text()


def test_run_best_toml_reproduces_its_trial(small, tmp_path, capsys):
    out = tmp_path / "out"
    assert _tune(small, out, 3) == 0
    spec, scenario = tune.load_scenario_file(out / "best.toml")
    chosen = pd.read_csv(out / "trials.csv").query("chosen")["trial"].item()
    trial = _study(out).trials[chosen]
    run = next(r for r in trial.user_attrs["runs"]
               if r["seed"] == scenario.simulation.seed and r["payload"] == scenario.payload_mass)
    capsys.readouterr()
    assert main(["run", str(out / "best.toml"), "--out", str(tmp_path / "run")]) == 0
    header = next(line for line in capsys.readouterr().out.splitlines()
                  if line.startswith("figure"))
    assert header.split()[1:] == ["best.toml", "constant", "c2"]     # the file's law, named
    figures = json.loads((tmp_path / "run" / "metrics.json").read_text())["variable"]
    assert figures["peak_impact_force_z"] == run["values"][0]
    assert np.linalg.norm(figures["torque_rms"]) == pytest.approx(run["values"][1], rel=1e-12)


def test_rerunning_continues_the_study(small, tmp_path):
    out = tmp_path / "out"
    assert _tune(small, out, 2) == 0
    before = [(t.params, t.values, t.datetime_complete) for t in _study(out).trials]
    assert _tune(small, out, 2) == 0                       # complete: nothing runs again
    assert len(_study(out).trials) == 2
    assert _tune(small, out, 4) == 0
    after = _study(out).trials
    assert len(after) == 4 and [(t.params, t.values, t.datetime_complete)
                                for t in after[:2]] == before


def test_a_killed_tuner_resumes(small, tmp_path):
    out = tmp_path / "out"
    command = [sys.executable, "-m", "hybrid_impedance", "tune", str(small), "--out", str(out),
               "--trials", "6", "--workers", "1"]
    log = tmp_path / "tuner.log"
    with log.open("w") as stream:
        tuner = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=stream,
                                 env=os.environ.copy())
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            time.sleep(0.2)
            states = _states(out)
            if "COMPLETE" in states and states[-1] == "RUNNING":
                break
        tuner.send_signal(signal.SIGKILL)
    finally:
        tuner.wait()
    assert (out / "tune.db").is_file(), log.read_text()[-3000:]
    try:
        killed = _study(out).trials
    except KeyError:
        raise AssertionError(f"no study after the tuner ran: {log.read_text()[-3000:]}") from None
    finished = [(t.number, t.params, t.values) for t in killed if t.state.name == "COMPLETE"]
    lost = [t.number for t in killed if t.state.name == "RUNNING"]
    assert finished and len(lost) <= 1 and len(finished) + len(lost) == len(killed)
    assert _tune(small, out, 6) == 0
    resumed = _study(out).trials
    assert [resumed[n].state.name for n in lost] == ["FAIL"] * len(lost)  # lost, run afresh
    assert sum(t.state.name == "COMPLETE" for t in resumed) == 6 == len(resumed) - len(lost)
    assert [(t.number, t.params, t.values) for t in resumed[:len(killed)]
            if t.state.name == "COMPLETE"] == finished


def test_a_trial_left_by_a_tuner_killed_within_its_claim_is_failed_on_resume(small, tmp_path):
    # a tuner killed between Optuna's ask and recording the trial's owner and first heartbeat
    # (all under the storage's lock) leaves a running trial that no heartbeat can show stale:
    # the next tuner fails it instead of waiting for it for ever
    out = tmp_path / "out"
    assert _tune(small, out, 2) == 0
    orphan = _study(out).ask()                          # running, no owner, no heartbeat
    assert _tune(small, out, 3) == 0
    trials = _study(out).trials
    assert trials[orphan.number].state.name == "FAIL"
    assert sum(t.state.name == "COMPLETE" for t in trials) == 3


@pytest.mark.parametrize(("edit", "message"), [
    ({"space": '"controller.cx" = { low = 1.0, high = 2.0 }'},
     "[space]: unknown parameter 'controller.cx': controller has no field 'cx'"),
    ({"space": '"controller.c1[2]" = { low = 40.0, high = 10.0 }'},
     'small.toml: space."controller.c1[2]" needs finite bounds low < high, got [40.0, 10.0]'),
    ({"space": '"controller.c1" = { low = 10.0, high = 40.0 }'},
     'space."controller.c1": the base value is [30.0, 40.0, 20.0], not one '
     "number; search its entries (controller.c1[0], ...)"),
    ({"constraints": "theorem6_negative_time = -1.0"},
     "small.toml: [constraints] theorem6_negative_time = -1.0 can never hold: give a time >= 0 "
     "s (0: margins never negative)"),
    ({"constraints": "torque = true"},
     "small.toml: [constraints]: unknown constraint(s) ['torque']; known: ['contact_force', "
     "'effort_limits', 'intended_faces', 'theorem6_negative_time']"),
    ({"constraints": "contact_force = -0.1"},
     "small.toml: [constraints] contact_force = -0.1: give the tolerance as a number >= 0 (0.2: "
     "at most 1.2 x the target force)"),
    ({"constraints": 'contact_force = "0.2"'},
     "small.toml: [constraints] contact_force = '0.2': give the tolerance as a number >= 0"),
    ({"constraints": "contact_force = true"},
     "small.toml: [constraints] contact_force = True: give the tolerance as a number >= 0"),
    ({"constraints": "contact_force = nan"},
     "small.toml: [constraints] contact_force = nan: give the tolerance as a number >= 0"),
    ({"top": "trails = 5"}, "small.toml: unknown key(s) ['trails']"),
    ({"top": "name = [1"}, "small.toml is not TOML"),
])
def test_bad_files_get_one_line_errors(small, tmp_path, capsys, edit, message):
    text = SMALL
    if "top" in edit:
        text = edit["top"] + "\n" + text
    if "constraints" in edit:
        text = text.replace("theorem6_negative_time = 1.0", edit["constraints"])
    if "space" in edit:
        text = text.replace("[space]\n", f"[space]\n{edit['space']}\n", 1)
        if "cx" not in edit["space"]:
            text = text.replace('"controller.c1[2]" = { low = 10.0, high = 40.0, log = true }\n',
                                "", 1)
    small.write_text(text)
    assert _tune(small, tmp_path / "out", 2) == 1
    last = capsys.readouterr().err.strip().splitlines()[-1]      # after the "tuning ..." line
    assert last.startswith("hybrid-impedance tune: error: ") and message in last, last


def test_set_overrides_keys_by_dotted_name_and_refuses_unknown_ones(small, tmp_path, capsys):
    file = tune.load_tuning_file(small, ["base.duration=0.2", 'space."controller.c1[2]".high=30',
                                         "robust.seeds=[3]"])
    assert file.base.arguments["duration"] == 0.2 and file.space.parameters[0].high == 30
    assert [(r.seed, r.payload) for r in file.robust.runs] == [(3, 0.0), (3, 0.5)]
    assert _tune(small, tmp_path / "out", 2, "--set", "bogus.robot=ur5") == 1
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        "hybrid-impedance tune: error: --set bogus.robot: there is no table 'bogus' in the "
        "file; its keys there are ['base', 'constraints', 'name', 'objective', 'robust', "
        "'seed', 'space']")


def test_an_impossible_constraint_stops_the_study_with_one_line(small, tmp_path, capsys):
    cartesian = ('controller = { type = "cartesian-impedance", impedance = { inertia = 0.2, '
                 'damping = [10.0, 16.0, 8.0], stiffness = [120.0, 320.0, 80.0] } }')
    small.write_text(SMALL.replace("contact_aware = true", "contact_aware = false")
                     .replace("[space]\n", f"[base.set]\n{cartesian}\n[space]\n")
                     .replace('"controller.c1[2]" = { low = 10.0, high = 40.0, log = true }',
                              '"controller.impedance.stiffness[2]" = { low = 40.0, high = 160.0 }')
                     .replace('"controller.approach.contact_speed" = { low = 0.02, high = 0.2 }',
                              ""))
    assert _tune(small, tmp_path / "out", 2) == 1
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        "hybrid-impedance tune: error: constraint theorem6_negative_time is impossible here: "
        "this controller has no Theorem 6 margins (it needs ABSMC-PID's c_1, M_d and c_2); "
        "remove it from [constraints]")


def test_a_diverging_trial_is_pruned_at_its_first_run(small, tmp_path):
    speed = '"controller.approach.contact_speed" = { low = 0.02, high = 0.2 }'
    small.write_text(SMALL.replace(speed, '"simulation.max_joint_speed" = { low = 1e-4, '
                                          'high = 2e-4 }'))           # rad/s: diverges at once
    assert _tune(small, tmp_path / "out", 2) == 0
    base, slow = _study(tmp_path / "out").trials
    assert base.state.name == "COMPLETE" and len(base.user_attrs["runs"]) == 2
    assert slow.state.name == "PRUNED" and slow.user_attrs["runs"] == []   # nothing averaged
    assert slow.user_attrs["message"].startswith("seed 0, payload 0 kg: ")
    assert "max_joint_speed" in slow.user_attrs["message"]
    assert pd.read_csv(tmp_path / "out" / "trials.csv")["chosen"].tolist() == [True, False]


def test_trials_that_never_touch_the_intended_faces_are_infeasible_not_best(small, tmp_path,
                                                                           capsys):
    # the small base never reaches the surface in 0.3 s: its best first impact is 0 N, which
    # was "best"; with intended_faces no such trial is feasible, none is chosen or on the front
    small.write_text(SMALL.replace("theorem6_negative_time = 1.0", "intended_faces = true"))
    assert _tune(small, tmp_path / "out", 2) == 0
    trials = _study(tmp_path / "out").trials
    assert [t.values[0] for t in trials] == [0.0, 0.0]                      # no impact ...
    assert [t.constraints for t in trials] == [{"intended_faces": 2.0}] * 2   # two missed
    table = pd.read_csv(tmp_path / "out" / "trials.csv")
    assert not table["feasible"].any() and not table["pareto"].any()
    assert not (tmp_path / "out" / "best.toml").exists()
    out = capsys.readouterr()
    assert "no feasible trial: best.toml not written" in out.out
    assert "none feasible yet" in out.err and "best: peak_impact_force_z" not in out.err


def test_a_contact_force_constraint_on_a_law_without_a_target_stops_the_study(small, tmp_path,
                                                                            capsys):
    osc = ('controller = { type = "operational-space", impedance = { inertia = 0.2, '
           'damping = [10.0, 16.0, 8.0], stiffness = [120.0, 320.0, 80.0] } }')
    small.write_text(SMALL.replace("contact_aware = true", "contact_aware = false")
                     .replace("[space]\n", f"[base.set]\n{osc}\n[space]\n")
                     .replace('"controller.c1[2]" = { low = 10.0, high = 40.0, log = true }',
                              '"controller.impedance.stiffness[2]" = { low = 40.0, high = 160.0 }')
                     .replace('"controller.approach.contact_speed" = { low = 0.02, high = 0.2 }',
                              "")
                     .replace("theorem6_negative_time = 1.0", "contact_force = 0.2"))
    assert _tune(small, tmp_path / "out", 2) == 1
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        "hybrid-impedance tune: error: constraint contact_force is impossible: the base law "
        "OperationalSpaceParams has no target stiffness (only ABSMC-PID and the Cartesian "
        "impedance baseline give one); remove it from [constraints]")
    assert not (tmp_path / "out").exists()


def test_trials_on_a_dask_cluster_are_those_of_local_processes(small, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    file = tune.load_tuning_file(small)
    local = tune.tune(file, tmp_path / "local", trials=2, workers=1)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        dask = tune.tune(file, tmp_path / "dask", trials=2, executor=client)
    assert [(t.params, t.values) for t in dask.study.trials] == \
        [(t.params, t.values) for t in local.study.trials]
    assert (tmp_path / "dask" / "best.toml").read_text() == \
        (tmp_path / "local" / "best.toml").read_text()


def test_robots_are_built_once_per_process_inside_cached_loads(tmp_path):
    from hybrid_impedance.model.robot import Robot, bundled_urdf, cached_loads

    urdf = tmp_path / "arm.urdf"
    urdf.write_text(bundled_urdf("cool_arm_3dof").read_text())
    with cached_loads():
        first, second = Robot.load(str(urdf)), Robot.load(str(urdf))
        assert first.model is not second.model and first.data is not second.data
        assert first.model == second.model
        urdf.write_text(urdf.read_text().replace('effort="60"', 'effort="60.5"', 1))
        edited = Robot.load(str(urdf))                     # a changed file is read again
    assert list(first.effort_limit) == [60.0, 60.0, 40.0]
    assert list(edited.effort_limit) == [60.5, 60.0, 40.0]


def test_the_shipped_tuning_files_share_their_budget_runs_and_objectives():
    from hybrid_impedance.experiments.tune.tuner import _base_values

    studies = Path(__file__).resolve().parents[1] / "studies"
    aware, cartesian = (tune.load_tuning_file(studies / name, ["base.duration=0.2"])
                        for name in ("tune_wall.toml", "tune_wall_cartesian.toml"))
    assert aware.trials == cartesian.trials == 200
    assert aware.robust == cartesian.robust and len(aware.robust.runs) == 5
    assert all(0.0 <= r.payload <= 0.5 for r in aware.robust.runs)
    assert aware.objectives == cartesian.objectives
    assert _base_values(aware, aware.base.scenario())["controller.c1[1]"] == 40.0  # thesis c_1
    assert _base_values(cartesian, cartesian.base.scenario()) == {
        **{f"controller.impedance.damping[{i}]": b for i, b in enumerate((10.0, 16.0, 8.0))},
        **{f"controller.impedance.stiffness[{i}]": k for i, k in enumerate((120.0, 320.0,
                                                                           80.0))}}


def test_objectives_take_the_stated_quantile_towards_the_bad_side():
    runs = [1.0, 5.0, 2.0, 4.0, 3.0]
    impact, gain = tune.Objective("peak_impact_force_z"), tune.Objective("x", "maximize")
    assert (impact.aggregate(runs, 1.0), impact.aggregate(runs, 0.8)) == (5.0, 4.0)
    assert (gain.aggregate(runs, 1.0), gain.aggregate(runs, 0.8)) == (1.0, 2.0)
    saved = json.loads((Path(__file__).parent / "data" / "metrics_wall_pose.json").read_text())
    figures = dataclasses.replace(PairFigures.from_dict(saved).constant,
                                  tracking_rms_free=np.array([np.nan, 0.002, 0.001]),
                                  torque_rms=np.array([3.0, 4.0]))
    assert tune.Objective("tracking_rms_free").value(figures) == 0.002   # axes without a value
    assert tune.Objective("torque_rms", reduce="norm").value(figures) == 5.0
    assert tune.Objective("torque_rms[1]").value(figures) == 4.0
