"""Hostile and careless input: every bad parameter set, result file and command line ends in a
HybridImpedanceError (one line on the command line, exit status 1, no traceback, nothing
half-written), never in a silently different run or a crash."""

from __future__ import annotations

import dataclasses
import json
import os
import re
import subprocess
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import hybrid_impedance as hi
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.model import serialization
from hybrid_impedance.present.viz import Replay

SRC = Path(hi.__file__).resolve().parents[1]


def _cli(*argv: str, env: dict | None = None) -> subprocess.CompletedProcess:
    """``hybrid-impedance ARGV`` in a subprocess, as a user runs it."""
    environment = {**os.environ, "PYTHONPATH": str(SRC), **(env or {})}
    return subprocess.run([sys.executable, "-m", "hybrid_impedance", *argv],
                          capture_output=True, text=True, timeout=300, env=environment)


def _one_line_error(run: subprocess.CompletedProcess, fragment: str) -> None:
    assert run.returncode == 1, run.stderr
    assert "Traceback" not in run.stderr
    lines = [line for line in run.stderr.strip().splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("hybrid-impedance "), run.stderr
    assert fragment in lines[0], lines[0]


# ---------------------------------------------------------------------- parameter sets
BASE = scenarios.thesis(duration=0.05)


def _sim(**changes):
    return BASE.replace(simulation=BASE.simulation.__class__(
        **{**{f: getattr(BASE.simulation, f) for f in ("duration", "physics_dt", "control_dt",
                                                       "integrator", "seed")}, **changes}))


BAD_PARAMETERS = {
    "duration as a string": (lambda: _sim(duration="10"), "duration must be a number"),
    "duration zero": (lambda: _sim(duration=0.0), "duration must be a finite number > 0"),
    "duration nan": (lambda: _sim(duration=float("nan")), "finite number > 0"),
    "duration inf": (lambda: _sim(duration=float("inf")), "finite number > 0"),
    "duration below one period": (lambda: _sim(duration=5e-4), "shorter than one control"),
    "negative seed": (lambda: _sim(seed=-1), "seed must be a non-negative integer"),
    "float seed": (lambda: _sim(seed=1.5), "seed must be a non-negative integer"),
    "string seed": (lambda: _sim(seed="3"), "seed must be a non-negative integer"),
    "flag seed": (lambda: _sim(seed=True), "seed must be a non-negative integer"),
    "no seed": (lambda: _sim(seed=None), "seed must be a non-negative integer"),
    "unknown integrator": (lambda: _sim(integrator="verlet"), "integrator must be"),
    "flag as a string": (lambda: BASE.replace(torque_limits="no"), "torque_limits must be true"),
    "negative payload": (lambda: BASE.replace(payload_mass=-1.0), "payload_mass must be"),
    "payload as a string": (lambda: BASE.replace(payload_mass="1"), "payload_mass must be"),
    "nan in q0": (lambda: BASE.replace(q0=(0.0, float("nan"), 0.0)), "q0 must be a list of"),
    "controller as a dict": (lambda: BASE.replace(controller={"c1": 1}), "controller must be"),
    "task as a string": (lambda: BASE.replace(task="pose"), "task must be a task"),
    "one locked joint as a string": (lambda: BASE.replace(locked_joints="j1"),
                                     "locked_joints must be 'auto' or a list"),
    "robot as a number": (lambda: BASE.replace(robot=3), "robot must be a string"),
    "negative gain": (lambda: hi.ABSMCPIDParams(c1=-1.0, c2_bar=1.0, impedance_inertia=1.0),
                      "c1 must be > 0"),
    "gain as a string": (lambda: hi.ABSMCPIDParams(c1="30", c2_bar=1.0, impedance_inertia=1.0),
                         "c1 must be a number"),
    "gain as a flag": (lambda: hi.ABSMCPIDParams(c1=True, c2_bar=1.0, impedance_inertia=1.0),
                       "c1 must be a number"),
    "exact rate as a string": (lambda: scenarios.thesis_controller(exact_c2_rate="yes"),
                               "exact_c2_rate must be true or false"),
    "inertia estimate not positive": (lambda: scenarios.thesis_controller(
        inertia_estimate=np.diag([1.0, -1.0, 1.0])), "inertia_estimate must be"),
    "selection of one half": (lambda: hi.VariableC2(selection=0.5, eta=1.0),
                              "selection entries must be 0 or 1"),
    "obstacle without stiffness": (lambda: hi.BoxObstacle("b", (0, 0, 0), (1, 1, 1), 0.0),
                                   "stiffness must be a finite number > 0"),
    "obstacle inside out": (lambda: hi.BoxObstacle("b", (0, 0, 0), (1, -1, 1), 1e3),
                            "half_extents must be > 0"),
    "obstacle named by a number": (lambda: hi.BoxObstacle(7, (0, 0, 0), (1, 1, 1), 1e3),
                                   "obstacle name must be a string"),
    "filter without time constant": (lambda: hi.SensorParams(velocity_time_constant=0.0),
                                     "velocity_time_constant must be"),
    "underdamped impedance": (lambda: hi.Impedance(1.0, 1.0, 100.0).gains(), "underdamped"),
    "negative blend": (lambda: BASE.replace(blend_duration=-1.0), "blend_duration must be"),
    "too stiff adaptation": (lambda: scenarios.thesis_controller(adaptation_gain=1e5,
                                                                 leakage=100.0)
                             .build(hi.Robot.load("cool_arm_3dof"), 1e-3,
                                    hi.EndEffectorPosition().build(
                                        hi.Robot.load("cool_arm_3dof"))),
                             "must be < 1 for the adaptive law"),
    "wrong q0 length": (lambda: BASE.replace(q0=(0.0, 0.0)).build(), "q0 has 2 entries"),
    "pose task on a 3-joint arm": (lambda: BASE.replace(
        task=hi.EndEffectorPose(), reference=hi.CosineTrajectory(
            (0.2, 0.2, 0.3, 0.0, 0.0, 0.0), (0.0,) * 6, space="ee-pose")).build(),
        "has 3 joints but the end-effector task has 6"),
    "position reference on a pose task": (lambda: BASE.replace(task=hi.EndEffectorPose()),
                                          "the reference is in 'ee-position' coordinates but "
                                          "the task is 'ee-pose'"),
    "unknown controller type": (lambda: hi.Scenario.from_dict(
        {**BASE.to_dict(), "controller": {"type": "magic"}}), "unknown controller type"),
    "unknown field": (lambda: hi.Scenario.from_dict({**BASE.to_dict(), "speed": 1}),
                      "has no parameter"),
}


@pytest.mark.parametrize("case", BAD_PARAMETERS)
def test_a_bad_parameter_is_a_parameter_error_naming_it(case):
    make, fragment = BAD_PARAMETERS[case]
    with pytest.raises(hi.HybridImpedanceError, match=re.escape(fragment)):
        make()


def test_a_start_outside_the_joint_limits_warns():
    with pytest.warns(hi.JointLimitWarning, match="outside the joint limits"):
        BASE.replace(q0=(0.0, 0.0, 10.0)).build()


def test_a_log_beyond_the_memory_budget_is_refused_before_it_is_allocated():
    with pytest.raises(hi.ResourceLimitError, match=r"needs about .* above the limit of 1 MiB"):
        scenarios.thesis(duration=10.0).run(memory_limit="1M")


# ------------------------------------------------------- a user's task, its rates badly shaped
@dataclasses.dataclass(frozen=True)
class _FlatRatesTask(hi.EndEffectorPosition, tag="test-hostile-flat-rates"):
    """The position task whose reference_rates give one row, or the accelerations a list."""

    as_list: bool = False

    def reference_rates(self, positions, velocities, accelerations):
        if self.as_list:
            return velocities, accelerations.tolist()
        return velocities[0], accelerations[0]


@pytest.mark.parametrize("task, message", [
    (_FlatRatesTask(), "_FlatRatesTask.reference_rates gave float64 (3,) and float64 (3,); it "
                       "must give two float arrays of the positions' shape (200, 3)"),
    (_FlatRatesTask(as_list=True), "_FlatRatesTask.reference_rates gave float64 (200, 3) and "
                                   "list (200, 3); it must give two float arrays"),
], ids=("one row", "a list"))
def test_reference_rates_of_the_wrong_shape_are_refused_before_the_run(task, message):
    scenario = scenarios.thesis(duration=0.2).replace(task=task, reference=dataclasses.replace(
        hi.thesis_reference(), space="test-hostile-flat-rates"))
    with pytest.raises(hi.ParameterError, match=f"^{re.escape(message)}"):
        scenario.run()


# ---------------------------------------------------------------------- result files
@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    folder = tmp_path_factory.mktemp("results")
    return BASE.run().save(folder / "good.npz")


def _bad_results(folder: Path, good: Path) -> dict[str, tuple[Path, str]]:
    files = {}
    (folder / "notes.npz").write_text("a text file")
    files["text"] = (folder / "notes.npz", "not an NPZ (zip) file")
    (folder / "image.npz").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(64))
    files["png"] = (folder / "image.npz", "not an NPZ (zip) file")
    (folder / "meta.npz").write_text(json.dumps({"format": "hybrid-impedance result"}))
    files["json"] = (folder / "meta.npz", "not an NPZ (zip) file")
    (folder / "empty.npz").write_bytes(b"")
    files["empty"] = (folder / "empty.npz", "an empty file")
    data = good.read_bytes()
    (folder / "cut.npz").write_bytes(data[: len(data) // 2])
    files["truncated"] = (folder / "cut.npz", "is not a hybrid-impedance result")
    with np.load(good) as npz:
        arrays = {k: npz[k] for k in npz.files}
    np.savez(folder / "missing.npz", **{k: v for k, v in arrays.items() if k != "tau"})
    files["missing field"] = (folder / "missing.npz", "missing ['tau']")
    np.savez(folder / "typed.npz", **{**arrays, "force": np.array(["a", "b"])})
    files["wrong type"] = (folder / "typed.npz", "series 'force' has dtype")
    np.savez(folder / "old.npz", metadata=np.array(json.dumps({"control_dt": 1e-3})),
             t=arrays["t"], x_d=np.zeros((len(arrays["t"]), 3)))
    files["first format"] = (folder / "old.npz", "written by an earlier hybrid-impedance")
    np.savez(folder / "foreign.npz", weights=np.zeros(3))
    files["foreign"] = (folder / "foreign.npz", "no result metadata")
    return files


def test_every_bad_result_file_is_a_result_file_error(saved, tmp_path):
    for name, (path, fragment) in _bad_results(tmp_path, saved).items():
        with pytest.raises(hi.ResultFileError, match=re.escape(fragment)):
            hi.SimulationResult.load(path)
        assert zipfile.is_zipfile(saved), name


@pytest.mark.corpus
def test_replay_of_bad_files_is_one_line_each(saved, tmp_path):
    for name, (path, fragment) in _bad_results(tmp_path, saved).items():
        run = _cli("replay", str(path), "--html", str(tmp_path / f"{name}.html"))
        _one_line_error(run, fragment)
        assert not (tmp_path / f"{name}.html").exists()


# ---------------------------------------------------------------------- the command line
@pytest.mark.corpus
def test_command_line_input_classes_end_in_one_line(tmp_path, saved):
    file = tmp_path / "a_file"
    file.write_text("x")
    cases = [
        (["run", "thesis", "--out", str(file), "--duration", "0.05"], "is a file, not a folder"),
        (["run", "thesis", "--out", "/proc/hi", "--duration", "0.05"], "cannot write into"),
        (["run", "thesis", "--out", str(tmp_path / "o"), "--duration", "0"],
         "argument --duration: must be a finite number > 0, got 0"),
        (["run", "thesis", "--out", str(tmp_path / "o"), "--duration", "0.0005"],
         "shorter than one control period"),
        (["run", "thesis", "--out", str(tmp_path / "o"), "--seed", "-1"],
         "argument --seed: must be >= 0, got -1"),
        (["run", "thesis", "--out", str(tmp_path / "o"), "--duration", "1e5"],
         "needs about"),
        (["run", "thesis", "--out", str(tmp_path / "o"), "--memory-limit", "lots"],
         "is not a size"),
        (["run", "wall", "--robot", "nosuchbot", "--out", str(tmp_path / "o")],
         "--robot nosuchbot: no such URDF file, bundled arm or fixed-base example-robot-data "
         "arm;"),
        (["run", "thesis", "--engine", "warp", "--out", str(tmp_path / "o")],
         "there is no engine 'warp'"),
        (["replay", str(saved), "--html", str(tmp_path)], "is a folder; give a file name"),
        (["replay", str(saved), "--fps", "0", "--html", str(tmp_path / "r.html")],
         "argument --fps: must be a finite number > 0, got 0"),
        (["replay", str(tmp_path / "nothing.npz"), "--html", str(tmp_path / "r.html")],
         "no simulation result at"),
    ]
    for argv, fragment in cases:
        _one_line_error(_cli(*argv), fragment)
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_runs_too_short_to_touch_finish_with_a_table(tmp_path):
    """(A blend longer than the run is refused: tests/test_hostile_values.py.)"""
    run = _cli("run", "thesis", "--out", str(tmp_path / "short"), "--duration", "0.05")
    assert run.returncode == 0, run.stderr
    assert "no contact" in run.stdout
    figures = json.loads((tmp_path / "short" / "metrics.json").read_text())
    assert figures["impact_ratio_z"] is None
    assert not list((tmp_path / "short").glob("*.part"))


def test_a_replay_at_a_rate_above_the_samples_is_clamped(saved, tmp_path):
    run = _cli("replay", str(saved), "--fps", "1e5", "--html", str(tmp_path / "r.html"))
    assert run.returncode == 0 and "replaying at 1000 frames per second" in run.stderr
    replay = Replay(hi.SimulationResult.load(saved), fps=1e5)
    assert replay.fps == 1000.0 and replay.frames == 50


# ---------------------------------------------------------------------- references
@pytest.fixture(scope="module")
def given():
    """A reference class whose sample(t) returns what its ``kind`` says, unregistered again
    after this module's tests (a test listing the registered references would see it)."""

    @dataclass(frozen=True)
    class _Given(hi.TrajectorySpec, tag="test-given-reference"):
        """A reference whose sample(t) returns what ``kind`` says."""

        kind: str = "fine"

        def sample(self, t):
            t = np.asarray(t, dtype=float)
            rows = np.zeros((len(t), 3)) + [0.2, 0.2, 0.3]
            made = {"short": (rows[:-1], rows[:-1], rows[:-1]),
                    "flat": (rows[0], rows[0], rows[0]),
                    "one array": rows,
                    "NaN velocity": (rows, np.where(t[:, None] > 0.004, np.nan, 0 * rows), rows),
                    "text": (rows.astype(str), rows, rows),
                    "fine": (rows, 0 * rows, 0 * rows)}
            return made[self.kind]

    yield _Given
    serialization._REGISTRY["trajectory"].pop(_Given.tag)


REFERENCES = {
    "amplitude of 2 for 3": (lambda given: hi.CosineTrajectory(offset=(0.2, 0.2, 0.3),
                                                         amplitude=(0.1, 0.1)),
                             "amplitude has 2 entries but offset has 3; give 3 entries (one per "
                             "coordinate) or one for all"),
    "2 coordinates for 3": (lambda given: hi.CosineTrajectory(offset=(0.2, 0.2), amplitude=0.1),
                            "the reference has 2 coordinates but the task 'ee-position' of "
                            "cool_arm_3dof has 3 (x, y, z); give a reference of 3 coordinates"),
    "a blend from 2 coordinates": (
        lambda given: hi.BlendedTrajectory(
            hi.CosineTrajectory(offset=(0.2, 0.2, 0.3), amplitude=0.1), start=(0.1, 0.2),
            duration=0.5),
        "the reference BlendedTrajectory cannot be sampled (operands could not be broadcast "
        "together with shapes (1,3) (2,)): its fields do not fit the task 'ee-position' of "
        "cool_arm_3dof, of 3 coordinates (x, y, z); give a reference of 3 coordinates"),
    "short": (lambda given: given("short"), "the reference _Given gave 0 rows of positions for 1 "
                                       "time(s); sample(t) gives one row per time"),
    "flat": (lambda given: given("flat"), "the reference _Given gave its positions as a ndarray of "
                                     "shape (3,), not an array of real numbers with one row per "
                                     "time"),
    "one array": (lambda given: given("one array"), "the reference _Given's sample(t) returned a "
                                               "ndarray, not (positions, velocities, "
                                               "accelerations)"),
    "NaN velocity": (lambda given: given("NaN velocity"),
                     "the reference _Given's velocities are not finite at t = 0.005 s; give a "
                     "finite reference"),
    "text": (lambda given: given("text"), "the reference _Given gave its positions as a ndarray of "
                                     "shape (1, 3), not an array of real numbers with one row "
                                     "per time"),
}


@pytest.mark.parametrize("case", REFERENCES)
def test_a_reference_of_the_wrong_size_is_one_line_naming_it_and_the_task(case, given):
    make, message = REFERENCES[case]
    with pytest.raises(hi.ParameterError) as caught:
        scenarios.thesis(duration=0.01).replace(reference=make(given)).run()
    assert str(caught.value) == message


def test_a_fine_reference_of_ones_own_runs(given):
    result = scenarios.thesis(duration=0.01).replace(reference=given()).run()
    np.testing.assert_array_equal(result.task_reference, np.tile([0.2, 0.2, 0.3], (10, 1)))


@pytest.mark.parametrize("table, field, value", [
    ({"simulation": {"duration": "1"}}, "scenario.simulation.duration", "1"),
    ({"simulation": {"duration": float("nan")}}, "scenario.simulation.duration", None),
    ({"simulation": {"duration": -1.0}}, "scenario.simulation.duration", -1.0),
    ({"controller": {"c1": [1.0, -2.0, 3.0]}}, "scenario.controller.c1", [1.0, -2.0, 3.0]),
    ({"controller": {"c1": "x"}}, "scenario.controller.c1", "x"),
])
def test_the_strict_reader_names_the_field_and_value_as_attributes(table, field, value):
    """The error says the field in its text and carries it (``field``, ``value``), so a front
    end need not parse the text."""
    data = scenarios.thesis(duration=0.05).to_dict()
    for section, entries in table.items():
        data[section] = {**data[section], **entries}
    with pytest.raises(hi.ParameterError) as caught:
        hi.Scenario.from_dict(data)
    assert caught.value.field == field and str(caught.value).startswith(field)
    if value is not None:
        assert caught.value.value == value
    assert "\n" not in str(caught.value)


def test_a_catalogue_argument_error_carries_the_argument():
    with pytest.raises(hi.ParameterError) as caught:
        serialization.checked_call(scenarios.thesis, {"durationn": 1.0}, "[scenario]")
    assert (caught.value.field, caught.value.value) == ("[scenario].durationn", 1.0)
    with pytest.raises(hi.ParameterError) as caught:
        scenarios.thesis(duration="1")
    assert (caught.value.field, caught.value.value) == ("thesis().duration", "1")
    with pytest.raises(hi.ParameterError, match=r"^the contact-aware options act on the "
                       r"variable c_2: give variable_c2=True with contact_aware=True$") as caught:
        scenarios.thesis(False, contact_aware=True)
    assert (caught.value.field, caught.value.value) == ("variable_c2", False)


def test_an_error_crosses_a_process_with_its_parts_and_field():
    import pickle

    from hybrid_impedance.model.errors import Argument

    sent = hi.UnsupportedError("use ", Argument("engine", "python"), field="engine",
                               value="compiled")
    back = pickle.loads(pickle.dumps(sent))
    assert type(back) is hi.UnsupportedError and str(back) == "use engine='python'"
    assert (back.field, back.value) == ("engine", "compiled")
    assert back.worded(lambda a: f"--{a.name} {a.value}") == "use --engine python"


def _wrong_kind(hint) -> object:
    """A value of the wrong kind for the annotation ``hint``: text for a number or a flag,
    a number for a text."""
    return 1.5 if hint is str or "Literal" in str(hint) else "1"


@pytest.mark.parametrize("section", ["simulation", "sensors"])
def test_every_field_of_a_section_is_named_with_its_value_when_wrong(section):
    """Derived from the section's declared fields: a value of the wrong kind in any of them is
    one line naming its dotted path, and the error carries the path and the value."""
    import typing

    cls = type(getattr(scenarios.thesis(duration=0.05), section))
    hints = typing.get_type_hints(cls)
    base = scenarios.thesis(duration=0.05).to_dict()
    checked = 0
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        wrong = _wrong_kind(typing.get_args(hints[f.name])[0] if typing.get_origin(
            hints[f.name]) is typing.Annotated else hints[f.name])
        data = {**base, section: {**base[section], f.name: wrong}}
        with pytest.raises(hi.ParameterError) as caught:
            hi.Scenario.from_dict(data)
        path = f"scenario.{section}.{f.name}"
        assert str(caught.value).startswith(path) and "\n" not in str(caught.value)
        assert (caught.value.field, caught.value.value) == (path, wrong)
        checked += 1
    assert checked >= 3
