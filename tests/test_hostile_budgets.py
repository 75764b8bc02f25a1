"""Budgets for work, not only memory: the physics steps of a run and the time a study spends
building its points are estimated before they start and refused in one line naming the limit;
progress from the first point; absurd memory limits are one line too."""

from __future__ import annotations

import dataclasses
import math
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sweep_helpers import CountingExecutor

from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.sweep import FailedPointsWarning, Study, Sweep, run_study
from hybrid_impedance.model import resources
from hybrid_impedance.model.errors import ParameterError, ResourceLimitError
from hybrid_impedance.model.resources import memory_limit
from hybrid_impedance.plant import contract
from hybrid_impedance.present.cli import main

STEPS = "HI_MAX_PHYSICS_STEPS"
SUBSTEPS = "HI_MAX_SUBSTEPS"
EXPANSION = "HI_MAX_EXPANSION_SECONDS"


@pytest.fixture(autouse=True)
def _defaults(monkeypatch):
    for name in (STEPS, SUBSTEPS, EXPANSION):
        monkeypatch.delenv(name, raising=False)


def _with_physics_dt(duration: float, physics_dt: float):
    base = scenarios.thesis(duration=duration)
    return base.replace(simulation=dataclasses.replace(base.simulation, physics_dt=physics_dt))


SUBSTEP_ERROR = (
    "a control step of 0.001 s at a physics step of 1e-10 s needs about 1e+07 physics steps per "
    "control step, above the limit of 1e+04 (the default); raise the physics step (dividing "
    "control_dt), or raise the limit with HI_MAX_SUBSTEPS (e.g. HI_MAX_SUBSTEPS=1e5)")


@pytest.mark.parametrize("engine", ["python", "compiled", "mujoco"])
@pytest.mark.parametrize("duration", [10.0, 0.001])
def test_a_physics_step_of_1e_10_is_refused_before_the_run(engine, duration):
    if engine != "python":
        pytest.importorskip({"compiled": "hybrid_impedance_engine"}.get(engine, engine))
    with pytest.raises(ResourceLimitError) as caught:
        _with_physics_dt(duration, 1e-10).run(engine=engine)
    assert str(caught.value) == SUBSTEP_ERROR


@pytest.mark.parametrize("engine", ["python", "compiled", "mujoco"])
def test_a_run_of_too_many_physics_steps_is_refused_before_it_starts(engine):
    if engine != "python":
        pytest.importorskip({"compiled": "hybrid_impedance_engine"}.get(engine, engine))
    with pytest.raises(ResourceLimitError) as caught:
        _with_physics_dt(20.0, 1e-6).run(engine=engine)
    assert str(caught.value) == (
        "a 20 s run at a physics step of 1e-06 s needs about 2e+07 physics steps, above the "
        "limit of 1e+07 (the default); raise the physics step (dividing control_dt) or shorten "
        "the duration, or raise the limit with HI_MAX_PHYSICS_STEPS (e.g. "
        "HI_MAX_PHYSICS_STEPS=1e8)")


def test_the_substep_limit_is_set_by_its_variable(monkeypatch):
    scenario = _with_physics_dt(0.01, 5e-4)             # 2 physics steps per control step
    monkeypatch.setenv(SUBSTEPS, "1")
    with pytest.raises(ResourceLimitError, match=r"needs about 2 physics steps per control "
                                                 r"step, above the limit of 1 \(HI_MAX_SUBSTEPS"):
        scenario.run()
    monkeypatch.setenv(SUBSTEPS, "2")
    assert len(scenario.run()) == 10


def test_the_physics_step_limit_is_set_by_its_variable(monkeypatch):
    scenario = scenarios.thesis(duration=0.01)          # 10 control steps of 1 physics step
    monkeypatch.setenv(STEPS, "9")
    with pytest.raises(ResourceLimitError, match=r"needs about 10 physics steps, above the "
                                                 r"limit of 9 \(HI_MAX_PHYSICS_STEPS\)"):
        scenario.run()
    monkeypatch.setenv(STEPS, "10")
    assert len(scenario.run()) == 10


@pytest.mark.parametrize("value", ["abc", "nan", "0", "-5", "inf", "1_0", "0x10", "\u0661"])
def test_a_bad_physics_step_limit_is_one_line(monkeypatch, value):
    monkeypatch.setenv(STEPS, value)
    with pytest.raises(ResourceLimitError) as caught:
        scenarios.thesis(duration=0.01).run()
    assert str(caught.value) == (f"HI_MAX_PHYSICS_STEPS={value!r} is not a finite number > 0; "
                                 "write e.g. HI_MAX_PHYSICS_STEPS=1e8")


def test_a_sweep_point_with_an_absurd_step_is_an_error_record_at_once():
    study = Study(scenarios.thesis(duration=0.05), (Sweep("s", grid={
        "simulation.physics_dt": [5e-4, 1e-10]}),))
    with CountingExecutor() as pool, pytest.warns(FailedPointsWarning) as caught:
        outcome = run_study(study, executor=pool)
    assert list(outcome.table["status"]) == ["ok", "error"] and outcome.failed == 1
    assert outcome.table["error"][1] == "ResourceLimitError: " + SUBSTEP_ERROR
    assert str(caught[0].message) == (
        f"1 of 2 points of study 'study' failed (status error; the first, s[1]: "
        f"ResourceLimitError: {SUBSTEP_ERROR}); their errors are in the outcome's table, and "
        "run_study on the same out runs them again")


# ---------------------------------------------------------------------- building a study
def test_a_study_too_slow_to_build_is_refused_within_its_first_points(monkeypatch):
    monkeypatch.setenv(EXPANSION, "0.001")
    study = Study(scenarios.thesis(duration=0.05), (Sweep("s", grid={"seed": range(5000)}),),
                  name="big")
    built = []
    with pytest.raises(ResourceLimitError) as caught:
        study.points(lambda done, total: built.append((done, total)))
    message = str(caught.value)
    assert message.startswith("building the 5,000 points of study 'big' (")
    assert " ms each) needs about " in message
    assert message.endswith(" s, above the limit of 0.001 (HI_MAX_EXPANSION_SECONDS); use "
                            "fewer values or samples, or raise the limit with "
                            "HI_MAX_EXPANSION_SECONDS (e.g. HI_MAX_EXPANSION_SECONDS=3600)")
    assert built[0] == (1, 5000) and built[-1][0] <= 20        # refused within 20 points


def test_building_reports_progress_from_the_first_point():
    study = Study(scenarios.thesis(duration=0.05), (Sweep("s", grid={"seed": range(30)}),))
    built = []
    assert len(study.points(lambda done, total: built.append((done, total)))) == 30
    assert built[0] == (1, 30) and built[-1] == (30, 30)


def test_the_runs_report_progress_when_they_start(tmp_path):
    study = Study(scenarios.thesis(duration=0.02), (Sweep("s", grid={"seed": [0, 1]}),))
    seen = []
    with CountingExecutor() as pool:
        run_study(study, executor=pool, progress=lambda d, t, r: seen.append(
            (d, t, None if r is None else r["status"])))
    assert seen == [(0, 2, None), (1, 2, "ok"), (2, 2, "ok")]


def test_the_command_line_shows_the_points_being_built(tmp_path, capsys):
    path = tmp_path / "study.toml"
    path.write_text('[base]\nscenario = "thesis"\nduration = 0.02\n[[sweep]]\nname = "s"\n'
                    "[sweep.grid]\nseed = [0]\n")
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "building points       1/1\n" in err and "   0/1 runs  0 not ok  started" in err


# ---------------------------------------------------------------------- memory limits
@pytest.mark.parametrize("limit", [math.nan, math.inf, -1, 0, True])
def test_an_absurd_memory_limit_is_one_line(limit):
    with pytest.raises(ResourceLimitError) as caught:
        memory_limit(limit)
    assert str(caught.value) == (f"memory limit {limit!r} is not a size; give a finite number "
                                 "of bytes > 0 or a size such as 2G or 512M")
    with pytest.raises(ResourceLimitError, match="is not a size"):
        scenarios.thesis(duration=0.01).run(memory_limit=limit)


@pytest.mark.parametrize("text", ["nan", "inf", "-1G", "lots", "0", "0.5", "9" * 400, "2000T"])
def test_an_absurd_memory_limit_on_the_command_line_is_one_line(tmp_path, capsys, text):
    assert main(["run", "thesis", "--duration", "0.01", "--out", str(tmp_path),
                 f"--memory-limit={text}"]) == 1
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"hybrid-impedance run: error: memory limit {text[:40]!r} is not a size from 1 byte to "
        "1024T; write e.g. 2G, 512M or a number of bytes")


# ---------------------------------------------------------------------- mesh triangles
TRIANGLES = "HI_MAX_TRIANGLES"
UR5_ERROR = (
    "drawing the visual meshes of ur5 needs about 9.57e+04 triangles, above the limit of 1e+03 "
    "(HI_MAX_TRIANGLES); decimate the meshes (e.g. Blender's Decimate modifier) or draw without "
    "them (--no-replay), or raise the limit with HI_MAX_TRIANGLES (e.g. HI_MAX_TRIANGLES=5e6)")


@pytest.mark.parametrize("extension", ["stl", "ascii stl", "obj", "ply", "dae"])
def test_the_triangles_are_counted_from_the_files_as_pinocchio_loads_them(tmp_path, extension):
    trimesh = pytest.importorskip("trimesh")
    from test_hostile_urdf import _mesh_visual, _urdf

    from hybrid_impedance import Robot
    from hybrid_impedance.present.viz.scene import visual_model, visual_triangles

    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.05)     # 1280 triangles
    name = f"arm.{extension.split()[-1]}"
    if extension == "ascii stl":
        (tmp_path / name).write_text(trimesh.exchange.stl.export_stl_ascii(sphere))
    else:
        sphere.export(tmp_path / name)
    robot = Robot.from_urdf(_urdf(tmp_path, visual=_mesh_visual(name)), ee_frame="ee")
    loaded = sum(getattr(g.geometry, "num_tris", 0) for g in visual_model(robot).geometryObjects)
    assert visual_triangles(robot) == loaded == 1280


def test_a_robot_of_too_many_triangles_is_refused_before_its_runs(tmp_path, capsys,
                                                                  monkeypatch):
    monkeypatch.setenv(TRIANGLES, "1000")
    out = tmp_path / "out"
    assert main(["run", "wall", "--robot", "ur5", "--duration", "0.01", "--out", str(out)]) == 1
    assert capsys.readouterr().err.splitlines()[-1] == f"hybrid-impedance run: error: {UR5_ERROR}"
    assert not out.exists()
    assert main(["run", "wall", "--robot", "ur5", "--duration", "0.01", "--out", str(out),
                 "--no-replay", "--no-plots"]) == 0


def test_a_replay_or_a_live_view_of_too_many_triangles_is_refused_before_loading_them(
        monkeypatch):
    import meshcat

    from hybrid_impedance import Robot
    from hybrid_impedance.present.viz import Replay
    from hybrid_impedance.present.viz._offline import OfflineWindow
    from hybrid_impedance.present.viz.scene import RobotDrawing

    result = scenarios.wall("ur5", duration=0.01).run()
    monkeypatch.setenv(TRIANGLES, "1000")
    with pytest.raises(ResourceLimitError) as caught:
        Replay({"ur5": result})
    assert str(caught.value) == UR5_ERROR
    with pytest.raises(ResourceLimitError) as caught:
        RobotDrawing(Robot.load("ur5"), meshcat.Visualizer(window=OfflineWindow()))
    assert str(caught.value) == UR5_ERROR
    monkeypatch.setenv(TRIANGLES, "1e5")
    assert Replay({"ur5": result}).frames > 0


# ---------------------------------------------------------------------- every budget variable
LIMITS = {limit.variable: limit for limit in (resources.PHYSICS_STEPS, resources.SUBSTEPS,
                                              resources.EXPANSION, resources.TRIANGLES)}
TEXTS = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                  st.integers(-10**400, 10**400).map(str),
                  st.text(st.characters(exclude_characters="\x00", exclude_categories=("Cs",)),
                          max_size=12),
                  st.sampled_from(["1e308", "1e-300", "0x10", "1_0", " 5 "]))


@settings(max_examples=150, deadline=None, derandomize=True)
@given(variable=st.sampled_from(sorted(LIMITS)), text=TEXTS)
def test_every_work_limit_variable_is_a_number_in_range_or_one_line(variable, text):
    limit = LIMITS[variable]
    try:
        with pytest.MonkeyPatch.context() as patch:
            patch.setenv(variable, text)
            value, source = limit.value()
    except ResourceLimitError as err:
        assert str(err) == (f"{variable}={text.strip()!r} is not a finite number > 0; write "
                            f"e.g. {variable}={limit.example}")
        return
    assert (source, value) == ((variable, resources.plain_number(text)) if text.strip() else
                               ("the default", limit.default))
    assert re.fullmatch(r"\s*[+-]?[0-9.]+([eE][+-]?[0-9]+)?\s*", text) or not text.strip()
    assert math.isfinite(value) and value > 0


@settings(max_examples=150, deadline=None, derandomize=True)
@given(text=TEXTS)
def test_every_step_budget_is_in_its_range_or_one_line(text):
    try:
        with pytest.MonkeyPatch.context() as patch:
            patch.setenv(contract.BUDGET_VARIABLE, text)
            budget = contract.step_budget()
    except ParameterError as err:
        assert "\n" not in str(err) and str(err).startswith("HI_STEP_BUDGET")
        return
    assert budget is None if not text.strip() else (
        contract.MIN_STEP_BUDGET <= budget <= contract.MAX_STEP_BUDGET
        and re.fullmatch(r"\s*[+-]?[0-9.]+([eE][+-]?[0-9]+)?\s*", text))


@settings(max_examples=150, deadline=None, derandomize=True)
@given(text=TEXTS)
def test_every_memory_limit_text_is_a_size_in_range_or_one_line(text):
    try:
        size = resources.parse_size(text)
    except ResourceLimitError as err:
        assert str(err) == (f"memory limit {text[:40]!r} is not a size from 1 byte to 1024T; "
                            "write e.g. 2G, 512M or a number of bytes")
        return
    assert 1 <= size <= resources.MAX_SIZE


@pytest.mark.parametrize("command", [
    ["sweep", "{study}", "--out", "{out}", "--workers", "100000"],
    ["tune", "{tuning}", "--out", "{out}", "--workers", "100000"],
])
def test_workers_beyond_the_memory_limit_are_refused_before_any_starts(tmp_path, capsys,
                                                                       monkeypatch, command):
    """--workers 100000 spawned a process per point or trial in flight (240 MB each)."""
    from hybrid_impedance.present.cli import main

    if command[0] == "tune":
        pytest.importorskip("optuna")
    monkeypatch.setenv("HI_MEMORY_LIMIT", "8G")
    study = tmp_path / "study.toml"
    study.write_text('[base]\nscenario = "thesis"\nduration = 0.05\n[[sweep]]\nname = "a"\n'
                     "[sweep.grid]\nseed = [0]\n")
    tuning = tmp_path / "tuning.toml"
    tuning.write_text('name = "t"\ntrials = 1\n[base]\ncatalogue = "thesis"\nduration = 0.05\n'
                      '[space]\n"controller.c1[0]" = { low = 5.0, high = 120.0 }\n'
                      '[[objective]]\nfigure = "peak_impact_force_z"\n')
    out = tmp_path / "out"
    argv = [a.format(study=study, tuning=tuning, out=out) for a in command]
    assert main(argv) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == (f"hybrid-impedance {command[0]}: error: 100000 worker processes need "
                       "about 23.8 TiB (250 MiB each), above the limit of 8 GiB "
                       "(HI_MEMORY_LIMIT); give fewer workers (--workers), or raise the limit "
                       "with HI_MEMORY_LIMIT (e.g. HI_MEMORY_LIMIT=64G)")
    assert not out.exists()
