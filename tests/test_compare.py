"""The comparison harness and the ``compare`` command: shared ABSMC-PID code, same plant and noise
for every controller, bit-for-bit reproducibility, divergences recorded, the files written."""

import argparse
import csv
import json
from dataclasses import dataclass

import numpy as np
import pytest

from hybrid_impedance import (
    ABSMCPID,
    ControllerParams,
    ControlOutput,
    Measurement,
    Reference,
    Robot,
    Scenario,
    SimulationResult,
)
from hybrid_impedance.control.tasks import EndEffectorTask, JointTask
from hybrid_impedance.experiments import compare, scenarios, tables
from hybrid_impedance.experiments.run_service import run_scenarios
from hybrid_impedance.present.cli import compare as compare_cli


def test_joint_and_task_space_absmc_pid_share_the_surface_and_adaptive_law():
    """Fed the same error sequence, the joint-space law (x = q) and the task-space law
    (x = end-effector position) compute the same s and k̂: one implementation of (3.64)–(3.74)."""
    params = scenarios.thesis_controller(variable_c2=True)       # exercises (3.77) as well
    task_space = ABSMCPID(Robot.load("cool_arm_3dof"), params, 1e-3)
    joint_space = ABSMCPID(Robot.load("cool_arm_3dof"), params, 1e-3,
                           task=JointTask(Robot.load("cool_arm_3dof")))
    probe = EndEffectorTask(Robot.load("cool_arm_3dof"))
    rng = np.random.default_rng(7)
    zero = np.zeros(3)
    for k in range(300):
        t = k * 1e-3
        q = np.array([0.8, 0.9, -1.2]) + 0.2 * np.sin([t, 2 * t, 3 * t])
        v = 0.2 * np.cos([t, 2 * t, 3 * t]) * [1, 2, 3]
        e, e_dot = 0.02 * rng.standard_normal(3), 0.2 * rng.standard_normal(3)
        probe.update(q, v)
        out_task = task_space.step(Measurement(t, q.copy(), v.copy(), zero),
                                   Reference(probe.x - e, probe.xdot - e_dot, zero))
        out_joint = joint_space.step(Measurement(t, q.copy(), v.copy(), zero),
                                     Reference(q - e, v - e_dot, zero))
        dj, dt = out_joint.diagnostics, out_task.diagnostics
        np.testing.assert_allclose(dj["s"], dt["s"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(dj["k_hat"], dt["k_hat"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(dj["c2"], dt["c2"], rtol=1e-9)
    assert np.all(joint_space.k_hat > 0)                         # the adaptive law did run
    assert not np.allclose(out_joint.tau, out_task.tau)          # but the dynamics differ


@pytest.fixture(scope="module")
def short_study():
    return compare.joint_space_study(duration=0.3, seed=5)


def test_joint_space_runs_repeat_bit_for_bit_and_share_the_noise(short_study):
    first, again = run_scenarios(short_study), run_scenarios(short_study)
    other = run_scenarios(compare.joint_space_study(duration=0.3, seed=6))
    noise = {}
    for name in first:
        for series in ("q", "q_measured", "v_measured", "tau", "task_error"):
            assert np.array_equal(getattr(first[name].result, series),
                                  getattr(again[name].result, series)), (name, series)
        for key, series in first[name].result.diagnostics.items():
            assert np.array_equal(series, again[name].result.diagnostics[key]), (name, key)
        assert not np.array_equal(first[name].result.q_measured, other[name].result.q_measured)
        noise[name] = first[name].result.q_measured - first[name].result.q
    # every controller saw the same U(±1e-4 rad) noise sequence (the same seed, fresh sensors)
    reference = noise["yang"]
    assert np.abs(reference).max() <= 1e-4 and np.abs(reference).max() > 9e-5
    for name, n in noise.items():
        np.testing.assert_allclose(n, reference, atol=1e-12, err_msg=name)


def test_contact_runs_repeat_bit_for_bit_and_rebuild_from_their_metadata():
    study = compare.contact_study(duration=0.2, seed=3)
    runs = [run_scenarios(study) for _ in range(2)]
    assert list(runs[0]) == ["absmc-pid-variable", "absmc-pid-constant", "cartesian-impedance",
                             "operational-space"]
    for name in runs[0]:
        a, b = runs[0][name].result, runs[1][name].result
        assert np.array_equal(a.tau, b.tau) and np.array_equal(a.force, b.force), name
        rebuilt = Scenario.from_dict(a.metadata["scenario"])
        assert rebuilt.to_dict() == study[name].to_dict()   # the run's own controller
        assert np.array_equal(rebuilt.run().tau, a.tau), name


class _RunawayLaw:
    """A controller that commands 10 kN·m on every joint."""

    diagnostics: dict = {}

    def __init__(self, n: int) -> None:
        self.dim = n

    def reset(self) -> None:
        pass

    def step(self, measurement: Measurement, reference: Reference) -> ControlOutput:
        return ControlOutput(np.full(self.dim, 1e4), np.zeros(self.dim), {})


@dataclass(frozen=True)
class Runaway(ControllerParams, tag="test-runaway"):
    def build(self, model, control_dt, task):
        return _RunawayLaw(task.dim)


def test_a_diverging_controller_is_recorded_not_raised(short_study):
    study = {"runaway": short_study["yang"].replace(controller=Runaway()),
             "yang": short_study["yang"]}
    outcomes = run_scenarios(study)
    assert outcomes["runaway"].diverged is not None
    assert outcomes["runaway"].status.startswith("diverged at t = ")
    assert len(outcomes["runaway"].result) < 300
    assert outcomes["yang"].status == "ok" and len(outcomes["yang"].result) == 300
    rows = tables.joint_space_table(outcomes, settle=2.0)
    assert [r["status"].split(" ")[0] for r in rows] == ["diverged", "diverged", "ok", "ok"]
    assert rows[0]["tracking_rms"] is None                 # it never got past the transient


def _cli(*argv: str) -> int:
    parser = argparse.ArgumentParser(prog="hybrid-impedance")
    compare_cli.add_parser(parser.add_subparsers(dest="command", required=True))
    return compare_cli.run(parser.parse_args(["compare", *argv]))


def test_compare_joint_space_writes_the_table_plots_and_runs(tmp_path, capsys):
    assert _cli("joint-space", "--out", str(tmp_path), "--duration", "0.5", "--seed", "2") == 0
    printed = capsys.readouterr().out
    assert "seed ‖u‖" in printed and "2.9e+05" in printed       # the seed's Table 3.2 alongside
    with (tmp_path / "table.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    table = json.loads((tmp_path / "table.json").read_text())
    assert [(r["controller"], int(r["joint"])) for r in rows] == [
        (name, j) for name in ("yang", "iadsc", "absmc-pid", "computed-torque") for j in (1, 2)]
    assert table["seed"] == 2
    for row, saved in zip(rows, table["rows"], strict=True):
        result = SimulationResult.load(tmp_path / f"{row['controller']}.npz")
        tau = result.tau[:, saved["joint"] - 1]
        assert len(result) == 500 and saved["sample_period"] == 0.001
        assert result.metadata["scenario"]["simulation"]["seed"] == 2
        assert saved["torque_rms"] == pytest.approx(np.sqrt(np.mean(tau ** 2)), rel=1e-12)
        assert saved["torque_tv_decimated"] == pytest.approx(np.abs(np.diff(tau[::10])).sum())
        assert saved["decimated_period"] == pytest.approx(0.01)
        assert float(row["torque_norm"]) == pytest.approx(saved["torque_norm"])
    names = {p.name for p in tmp_path.glob("*.png")}
    assert names == {"torques_joint1.png", "torques_joint2.png", "errors.png"}


def test_compare_contact_writes_one_table(tmp_path, capsys):
    assert _cli("contact", "--out", str(tmp_path), "--duration", "0.3", "--blend", "1") == 0
    printed = capsys.readouterr().out
    assert "peak impact F z (N)" in printed and "26 / 52" in printed
    table = json.loads((tmp_path / "table.json").read_text())
    assert table["blend"] == 1.0 and len(table["rows"]) == 4
    for row in table["rows"]:
        assert row["status"] == "ok" and row["sample_period"] == 0.001
        assert row["contact_faces_ok"] is True
        assert all(f"{key}_j{j}" in row for key in ("torque_norm", "torque_tv")
                   for j in (1, 2, 3))
    assert {p.name for p in tmp_path.glob("*.png")} == {"forces.png", "torques.png"}


def test_compare_errors_are_clear(tmp_path, capsys):
    from hybrid_impedance.present.cli import main

    assert main(["compare", "joint-space", "--out", str(tmp_path), "--blend", "1"]) == 1
    assert ("--blend applies to 'compare contact' and 'compare engines' only, not to 'compare "
            "joint-space'; drop it") in capsys.readouterr().err
    assert main(["compare", "contact", "--out", str(tmp_path), "--duration", "-1"]) == 1
    assert "argument --duration: must be a finite number > 0, got -1" in capsys.readouterr().err
