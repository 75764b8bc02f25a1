"""Parameter sweeps: same rows on every executor, failures recorded, resuming, refusals, CLI."""

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from sweep_helpers import CountingExecutor

from hybrid_impedance import ParameterError
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.sweep import (
    FailedPointsWarning,
    LogUniform,
    Study,
    Sweep,
    get_parameter,
    load_study,
    run_study,
    scenario_hash,
    set_parameters,
)
from hybrid_impedance.present.cli import main
from hybrid_impedance.present.cli import sweep as sweep_cli

STUDIES = Path(__file__).resolve().parents[1] / "studies"


@pytest.fixture(scope="module")
def base():
    return scenarios.thesis(duration=0.4)


@pytest.fixture(scope="module")
def small(base):
    return Study(base, (Sweep("k", grid={"obstacles[0].stiffness": [5e3, 2e4],
                                         "variable_c2": [True, False]}),))


@pytest.fixture(scope="module")
def serial_table(small):
    with CountingExecutor() as pool:
        return run_study(small, executor=pool).table


def _same_rows(a: pd.DataFrame, b: pd.DataFrame) -> None:
    pd.testing.assert_frame_equal(a.drop(columns="wall_time"), b.drop(columns="wall_time"))


def test_dotted_names_and_aliases_rebuild_the_frozen_scenario(base):
    s = set_parameters(base, {"obstacles[0].stiffness": 3e3, "controller.variable_c2.eta[0]": 50,
                              "controller.adaptation_gain": 20.0, "seed": 7})
    assert s.obstacles[0].stiffness == 3e3 and s.obstacles[1] == base.obstacles[1]
    assert s.controller.variable_c2.eta.tolist() == [50.0, 1.0, 1.0]
    assert s.controller.adaptation_gain == 20.0 and s.simulation.seed == 7
    assert base.obstacles[0].stiffness == 1e4                      # the base is untouched
    off = set_parameters(base, {"variable_c2": False})
    assert off.controller.variable_c2 is None
    assert get_parameter(off.to_dict(), "variable_c2") is False
    assert set_parameters(base, {"variable_c2": True}).to_dict() == base.to_dict()
    with pytest.raises(ParameterError, match="^variable_c2 = true keeps the scenario's own "
                                             "schedule of c_2, and its controller has none"):
        set_parameters(off, {"variable_c2": True})
    assert scenario_hash(set_parameters(base, {"payload_mass": 1})) == \
        scenario_hash(set_parameters(base, {"payload_mass": 1.0}))


def test_a_field_below_a_table_given_without_it_starts_from_its_default(base):
    """``task = {type = ...}`` leaves ``damping`` to its default; ``task.damping.threshold``
    after it sets that default's threshold (it was a KeyError)."""
    task = set_parameters(base, {"task": {"type": "ee-position"},
                                 "task.damping.threshold": 0.05}).task
    assert (task.damping.threshold, task.damping.max_damping) == (0.05, 0.001)
    assert set_parameters(base, {"task": {"type": "ee-position"}}).task == base.task
    with pytest.raises(ParameterError, match=r"^cannot set 'obstacles\[0\]\.stiffness': "
                       r"obstacles\[0\] gives no 'stiffness', which has no default; give it in "
                       r"'obstacles\[0\]'$"):
        set_parameters(base, {"obstacles": [{"name": "x"}], "obstacles[0].stiffness": 1.0})


@pytest.mark.parametrize("parameters, named", [
    ({"controller.eta": 1.0}, "controller.eta"),
    ({"obstacles[2].stiffness": 1e4}, "obstacles[2].stiffness"),
    ({"simulation.seed": 1.5}, "simulation.seed"),
    ({"seed": "one"}, "seed"),
    ({"payload_mass": "heavy"}, "payload_mass"),
    ({"variable_c2": 1}, "variable_c2"),
    ({"simulation.integrator": "euler"}, "simulation.integrator"),
    ({"obstacles[0].stiffness": -1.0}, "obstacles[0].stiffness"),
])
def test_unknown_names_and_bad_values_are_refused_before_any_run(base, parameters, named):
    name, value = next(iter(parameters.items()))
    study = Study(base, (Sweep("ok", grid={"seed": [0]}), Sweep("bad", grid={name: [value]})))
    with CountingExecutor() as pool, pytest.raises(ParameterError, match=named.replace(
            "[", r"\[").replace("]", r"\]")):
        run_study(study, executor=pool)
    assert pool.submitted == 0


@pytest.mark.slow
def test_process_pool_gives_the_serial_rows(small, serial_table):
    assert len(serial_table) == 4 and (serial_table["status"] == "ok").all()
    assert serial_table["peak_impact_force_z"].gt(0).all()
    assert {"peak_force_z", "torque_rms_j3", "tracking_rms_free_x"} <= set(serial_table)
    assert (serial_table["contact_faces_surface"] == "+z").all()
    _same_rows(run_study(small, workers=2).table, serial_table)


@pytest.mark.slow
def test_dask_local_cluster_gives_the_serial_rows(small, serial_table):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        _same_rows(run_study(small, executor=client).table, serial_table)


def test_failing_points_are_recorded_and_the_others_finish(base, tmp_path):
    study = Study(base, (Sweep("speed", grid={"simulation.max_joint_speed": [1e-3, 50.0]}),
                         Sweep("q0", grid={"q0": [[0.0, 0.0]]})))
    with CountingExecutor() as pool, pytest.warns(FailedPointsWarning) as caught:
        out = run_study(study, tmp_path, executor=pool)
    assert str(caught[0].message).startswith(
        "1 of 3 points of study 'study' failed (status error; the first, q0[0]: ParameterError: ")
    assert out.failed == 1                          # the diverged point is a result
    rows = out.table.set_index("sweep")
    assert list(out.table["status"]) == ["diverged", "ok", "error"]
    diverged = out.table.iloc[0]
    assert "max_joint_speed" in diverged["error"] and diverged["diverged_at"] > 0
    assert np.isnan(diverged["peak_impact_force_z"])
    assert "q0 has 2 entries" in rows.loc["q0", "error"]
    assert pd.read_parquet(tmp_path / "results.parquet")["status"].tolist() == \
        ["diverged", "ok", "error"]
    with CountingExecutor() as pool, pytest.warns(FailedPointsWarning):   # retries the error
        again = run_study(study, tmp_path, executor=pool)
    assert pool.submitted == 1 and (again.executed, again.reused) == (1, 2)


def test_resuming_skips_finished_points(base, tmp_path):
    first = Study(base, (Sweep("s", grid={"seed": [0, 1]}),))
    with CountingExecutor() as pool:
        run_study(first, tmp_path, executor=pool)
    assert pool.submitted == 2
    more = Study(base, (Sweep("s", grid={"seed": [0, 1, 2]}),))
    with CountingExecutor() as pool:
        out = run_study(more, tmp_path, executor=pool)
    assert pool.submitted == 1 and (out.executed, out.reused) == (1, 2)
    assert out.table["seed"].tolist() == [0, 1, 2] and (out.table["status"] == "ok").all()
    assert len((tmp_path / "runs.jsonl").read_text().splitlines()) == 3
    assert pd.read_csv(tmp_path / "results.csv")["scenario_hash"].tolist() == \
        out.table["scenario_hash"].tolist()
    with CountingExecutor() as pool:
        run_study(more, tmp_path, executor=pool, resume=False)
    assert pool.submitted == 3


def test_random_sample_is_reproducible_and_crossed_with_the_grid(base):
    sweep = Sweep("gains", grid={"seed": [0, 1]}, samples=3, random_seed=4,
                  random={"controller.adaptation_gain": LogUniform(10.0, 1000.0)})
    points = Study(base, (sweep,)).points()
    gains = [p.scenario.controller.adaptation_gain for p in points]
    assert len(points) == 6 and gains[0::2] == gains[1::2] and len(set(gains)) == 3
    assert all(10.0 <= g < 1000.0 for g in gains)
    assert [p.key for p in points] == [p.key for p in Study(base, (sweep,)).points()]


def test_example_study_file(base):
    study = load_study(STUDIES / "impact_force.toml")
    points = study.points()
    stiffness = sorted({p.scenario.obstacles[0].stiffness for p in points})
    assert stiffness == [1e3, 3162.27766017, 1e4, 31622.7766017, 1e5]
    assert sorted({p.scenario.payload_mass for p in points}) == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert len(points) == 100 and len({p.key for p in points}) == 90   # shared base point
    assert {p.scenario.simulation.seed for p in points} == set(range(5))


def test_study_file_errors_name_the_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[base]\nscenario = "thesis"\n[[sweep]]\nname = "a"\nstep = 1\n'
                    '[sweep.grid]\nseed = [0]\n')
    with pytest.raises(ParameterError, match="step"):
        load_study(path)
    path.write_text('[base]\nscenario = "thesis"\n[[sweep]]\n[sweep.grid]\n'
                    '"controller.leakge" = [0.1]\n')
    with pytest.raises(ParameterError, match="controller.leakge"):
        load_study(path).points()


def test_cli_writes_tables_and_plots(tmp_path, capsys):
    study = tmp_path / "study.toml"
    study.write_text('name = "cli"\n[base]\nscenario = "thesis"\nduration = 0.3\n'
                     '[[sweep]]\nname = "payload"\n[sweep.grid]\npayload_mass = [0.0, 1.0]\n'
                     'variable_c2 = [true, false]\n')
    parser = argparse.ArgumentParser(prog="hybrid-impedance")
    sweep_cli.add_parser(parser.add_subparsers(dest="command", required=True))
    out = tmp_path / "out"
    assert sweep_cli.run(parser.parse_args(["sweep", str(study), "--out", str(out),
                                            "--workers", "1"])) == 0
    captured = capsys.readouterr()
    assert "payload: peak_impact_force_z" in captured.out and "4/4 runs" in captured.err
    assert len(pd.read_parquet(out / "results.parquet")) == 4
    (png,) = out.glob("payload__*.png")
    assert f'src="{png.name}"' in (out / "index.html").read_text()
    assert sweep_cli.run(parser.parse_args(["sweep", str(study), "--out", str(out)])) == 0
    assert "0 runs now, 4 from earlier" in capsys.readouterr().out
    assert json.loads((out / "runs.jsonl").read_text().splitlines()[0])["scenario"]["name"]
    assert main(["sweep", str(tmp_path / "missing.toml"), "--out", str(out)]) == 1
    assert "missing.toml" in capsys.readouterr().err


def test_sweep_axes_state_their_units():
    from hybrid_impedance.present.sweep_report import Panel, axis_label, plot

    data = pd.DataFrame({"group": ["all", "all"], "value": [0.0, 1.0], "n": [2, 2],
                         "failed": [0, 0], "mean": [30.0, 40.0], "std": [1.0, 2.0]})
    ax = plot(Panel("payload", "payload_mass", "peak_impact_force_z", ()), data).axes[0]
    assert ax.get_xlabel() == "payload_mass (kg)"
    assert ax.get_ylabel() == "peak_impact_force_z (N), mean ± std of ≤ 2 runs"
    assert [axis_label(n) for n in ("obstacles[0].stiffness", "blend_duration",
                                    "impact_ratio_z", "controller.impedance.damping")] == [
        "obstacles[0].stiffness (N/m)", "blend_duration (s)", "impact_ratio_z (1)",
        "controller.impedance.damping (N·s/m)"]
