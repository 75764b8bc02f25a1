"""A controller written in Python on the compiled loop (``engine_path`` "python law"): the
Python engine's run to 1e-12 for the how-to's TaskPD and a law on the task's dynamics, on the
thesis arm (with sensor noise), the Panda wall and a joint task; ``"auto"`` picks it for a
user's class and a subclass of a shipped law; a broken contract, an exception, a
KeyboardInterrupt and the step budget end the run as on the Python engine; loops in two threads
each step their own controller."""

from __future__ import annotations

import dataclasses
import threading
import time
import types

import numpy as np
import pandas as pd
import pytest
from engine_helpers import require_engine
from hypothesis import given, settings
from hypothesis import strategies as st
from user_laws import TaskInverseDynamics, TaskPD, TaskPDLaw

import hybrid_impedance as hi
from hybrid_impedance import CosineTrajectory, JointPositions
from hybrid_impedance.experiments import compiled, scenarios
from hybrid_impedance.experiments.python_law import PythonLaw, handed_task
from hybrid_impedance.model.errors import ControllerError, TuningError
from hybrid_impedance.plant.sensors import SensorParams

require_engine()

SERIES = ("q", "v", "q_measured", "v_measured", "tau", "tau_applied", "x", "force",
          "force_command", "task_position", "task_error")


def _joint_task(duration: float) -> hi.Scenario:
    """The thesis arm on the joint task, tracking q_d = q0 + 0.2 cos 2t rad, with noise."""
    base = scenarios.thesis(duration=duration)
    q0 = tuple(float(a) for a in base.q0)
    return base.replace(task=JointPositions(), obstacles=(), reference=CosineTrajectory(
        offset=q0, amplitude=(0.2,) * len(q0), angular_frequency=2.0, space="joints"))


CASES = {
    "thesis (noise on both sensors)": lambda: scenarios.thesis(duration=0.3).replace(
        sensors=SensorParams(force_noise=0.5)),
    "panda wall (n = 7)": lambda: scenarios.wall("panda", duration=0.3),
    "joint task (thesis arm, noise)": lambda: _joint_task(0.3),
}
LAWS = {"TaskPD": TaskPD(), "task inverse dynamics": TaskInverseDynamics()}


def _assert_equal_runs(fast: hi.SimulationResult, reference: hi.SimulationResult) -> None:
    """Every series and diagnostic within 1e-12 of the reference (relative to the series'
    scale, with a floor of 1e-12 of it), the same contact faces and times."""
    assert len(fast) == len(reference)
    assert np.array_equal(fast.t, reference.t)
    assert np.array_equal(fast.contact_face, reference.contact_face)
    assert fast.diagnostics.keys() == reference.diagnostics.keys()
    pairs = [(name, getattr(fast, name), getattr(reference, name)) for name in SERIES]
    pairs += [(name, fast.diagnostics[name], series)
              for name, series in reference.diagnostics.items()]
    for name, got, want in pairs:
        scale = max(float(np.max(np.abs(want))), 1.0)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale, err_msg=name)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("law", LAWS)
def test_a_law_written_in_python_runs_the_python_engines_loop_to_1e_12(case, law):
    scenario = CASES[case]().replace(controller=LAWS[law])
    fast, reference = scenario.run(engine="auto"), scenario.run(engine="python")
    assert fast.info.engine == "compiled" and fast.metadata["engine_path"] == "python law"
    assert reference.info.engine == "python" and "engine_path" not in reference.metadata
    _assert_equal_runs(fast, reference)
    assert np.any(fast.tau != 0.0)


@dataclasses.dataclass(frozen=True)
class _MyABSMCPID(hi.ABSMCPIDParams, tag="test-python-law-my-absmc-pid"):
    """A user's subclass of the shipped law: its law is the shipped Python one."""


def test_a_subclass_of_a_shipped_law_runs_in_python_on_the_compiled_loop():
    base = scenarios.thesis(duration=0.3)
    mine = base.replace(controller=_MyABSMCPID(**{
        f.name: getattr(base.controller, f.name) for f in dataclasses.fields(base.controller)}))
    engine = compiled.load()
    assert engine.path(mine) == "python law" and engine.path(base) == "compiled law"
    fast = mine.run(engine="auto")
    assert fast.info.engine == "compiled" and fast.info.engine_path == "python law"
    _assert_equal_runs(fast, mine.run(engine="python"))
    shipped = base.run(engine="auto")
    assert shipped.info.engine_path == "compiled law"


@dataclasses.dataclass(frozen=True)
class _MySensors(SensorParams):
    """A user's sensors: their class may measure otherwise, so the C++ loop does not run it."""


def test_the_rest_of_the_scenario_is_held_to_what_the_loop_runs():
    scenario = scenarios.thesis(duration=0.05).replace(controller=TaskPD())
    engine = compiled.load()
    assert engine.unsupported(scenario) is None
    reason = engine.unsupported(scenario.replace(sensors=_MySensors())) or ""
    assert reason.startswith("scenario.sensors is a _MySensors, which the compiled engine "
                             "does not run")
    assert scenario.replace(sensors=_MySensors()).run(engine="auto").info.engine == "python"


# ------------------------------------------------------------------------ failure modes
@dataclasses.dataclass(frozen=True)
class _Failing(hi.ControllerParams, tag="test-python-law-failing"):
    """TaskPD that, at step ``at``, does ``how``: raise, break its contract, interrupt, or
    spin for ``spin`` s holding the GIL."""

    at: int = 5
    how: str = "raise"
    spin: float = 0.0

    def build(self, model, control_dt, task):
        return _FailingLaw(self, task)


class _FailingLaw(TaskPDLaw):
    def __init__(self, params, task):
        super().__init__(TaskPD(), task)
        self.failing, self.k = params, 0

    def step(self, measurement, reference):
        out = super().step(measurement, reference)
        k, self.k = self.k, self.k + 1
        if k != self.failing.at:
            return out
        if self.failing.how == "raise":
            raise RuntimeError(f"boom at {measurement.t:g}")
        if self.failing.how == "interrupt":
            raise KeyboardInterrupt
        if self.failing.how == "write":
            measurement.q[0] = 0.0
        if self.failing.how == "spin":
            end = time.perf_counter() + self.failing.spin
            while time.perf_counter() < end:
                pass
        if self.failing.how == "shape":
            return hi.ControlOutput(out.tau[:-1], out.force_command, out.diagnostics)
        return out


def _failing(**fields) -> hi.Scenario:
    return scenarios.thesis(duration=0.05).replace(controller=_Failing(**fields))


def _errors(scenario: hi.Scenario, kind: type[BaseException]) -> list[BaseException]:
    """The error of ``scenario`` on the compiled loop and on the Python engine."""
    out = []
    for engine in ("compiled", "python"):
        with pytest.raises(kind) as caught:
            scenario.run(engine=engine)
        out.append(caught.value)
    return out


def test_an_exception_in_the_step_is_the_python_engines_with_the_partial_run_kept():
    fast, reference = _errors(_failing(at=7), RuntimeError)
    assert str(fast) == str(reference) == "boom at 0.007"
    partial = fast.partial_result
    assert len(partial) == 7 and partial.info.engine_path == "python law"
    full = _failing(at=10**6).run(engine="python")
    np.testing.assert_allclose(partial.tau, full.tau[:7], rtol=0, atol=1e-9)


@pytest.mark.parametrize("how, words", [
    ("shape", r"_FailingLaw at step 3 \(t = 0.003 s\): tau has shape \(2,\), not \(3,\)"),
    ("write", r"_FailingLaw at step 3 \(t = 0.003 s\) wrote into its Measurement or Reference"),
])
def test_a_broken_contract_is_the_python_engines_one_line_error(how, words):
    fast, reference = _errors(_failing(at=3, how=how), ControllerError)
    assert str(fast) == str(reference)
    assert "\n" not in str(fast)
    with pytest.raises(ControllerError, match=words):
        raise fast


def test_a_keyboard_interrupt_stops_the_run_and_the_next_run_is_whole():
    with pytest.raises(KeyboardInterrupt):
        _failing(at=4, how="interrupt").run(engine="compiled")
    after = _failing(at=10**6).run(engine="compiled")
    assert len(after) == 50 and np.all(np.isfinite(after.tau))


def test_a_step_holding_the_gil_past_its_budget_stops_the_run(monkeypatch):
    monkeypatch.setenv("HI_STEP_BUDGET", "0.05")
    fast, reference = _errors(_failing(at=2, how="spin", spin=0.5), ControllerError)
    for err in (fast, reference):
        assert str(err).startswith("_FailingLaw at step 2 (t = 0.002 s) took ")
        assert "over its budget of 0.05 s per step" in str(err)


def _loop(scenario: hi.Scenario):
    """The extension's loop of ``scenario`` (a law written in Python) as CompiledEngine.run
    builds it, with its log."""
    engine = compiled.load()
    simulator, q0 = scenario.build("compiled")
    q, v, run = simulator.prepare(q0)
    arrays = {**run.series, **run.diagnostics, "contact_face": run.faces,
              "ref_x": run.ref_x, "ref_v": run.ref_v, "ref_a": run.ref_a,
              "measured_force": np.zeros((len(run.t), 3)),
              **compiled._noise(simulator, len(run.t))}
    law = PythonLaw(simulator, run, arrays)
    loop = engine.module.ClosedLoop(compiled.loop_config(
        engine.module, **compiled._python_law(simulator, law), arrays=arrays,
        boxes=[(*ob.center, *ob.half_extents, ob.stiffness, ob.damping)
               for ob in simulator.contact.obstacles],
        time_constant=simulator.sensors.params.velocity_time_constant,
        torque_limit=simulator.torque_limit, steps=len(run.t),
        substeps=scenario.simulation.substeps, physics_dt=scenario.simulation.physics_dt,
        control_dt=scenario.simulation.control_dt,
        rk4=scenario.simulation.integrator == "rk4",
        max_joint_speed=scenario.simulation.max_joint_speed, q0=q, v0=v))
    return loop, run


def test_a_loop_that_raised_is_refused_another_advance():
    loop, _ = _loop(_failing(at=3))
    with pytest.raises(RuntimeError, match="boom"):
        loop.advance(10)
    assert loop.done == 3
    with pytest.raises(ValueError, match="this loop stopped at step 3 with the exception of "
                                         "its controller; build a new one"):
        loop.advance(10)


def test_two_threads_advancing_one_loop_take_turns_and_write_the_log_of_one():
    scenario = scenarios.wall("panda", duration=0.2).replace(controller=TaskPD())
    alone = scenario.run(engine="compiled")
    loop, run = _loop(scenario)
    steps = len(run.t)

    def work() -> None:
        while loop.done < steps:
            loop.advance(min(loop.done + 7, steps))

    pool = [threading.Thread(target=work) for _ in range(2)]
    for thread in pool:
        thread.start()
    for thread in pool:
        thread.join()
    assert loop.done == steps
    np.testing.assert_array_equal(run.series["q"], alone.q)
    np.testing.assert_array_equal(run.series["tau"], alone.tau)


def test_two_loops_in_two_threads_each_step_their_own_controller():
    scenarios_ = [scenarios.thesis(duration=0.2).replace(controller=TaskPD(stiffness=s))
                  for s in (300.0, 500.0)]
    alone = [s.run(engine="compiled") for s in scenarios_]
    together: list[hi.SimulationResult | None] = [None, None]

    def work(i: int) -> None:
        together[i] = scenarios_[i].run(engine="compiled")

    pool = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for thread in pool:
        thread.start()
    for thread in pool:
        thread.join()
    for one, two in zip(alone, together, strict=True):
        assert two is not None
        assert np.array_equal(one.tau, two.tau) and np.array_equal(one.q, two.q)
    assert not np.array_equal(together[0].tau, together[1].tau)


# ------------------------------------------------------- files that name a user's module
USER_TUNING = """\
name = "user-law"
seed = 1
engine = "auto"
[base]
catalogue = "thesis"
modules = ["user_laws"]
duration = 0.2
[base.set]
"controller" = { type = "test-user-task-pd", stiffness = 400.0, damping = 40.0 }
[space]
"controller.stiffness" = { low = 100.0, high = 1000.0, log = true }
[robust]
seeds = [0, 1]
[[objective]]
figure = "torque_rms"
reduce = "norm"
"""


def test_tune_and_run_reach_a_users_law_through_the_module_its_file_names(tmp_path, capsys):
    from hybrid_impedance.experiments import tune
    from hybrid_impedance.present.cli import main

    file = tmp_path / "user.toml"
    file.write_text(USER_TUNING)
    out = tmp_path / "out"
    assert main(["tune", str(file), "--out", str(out), "--trials", "2", "--workers", "1"]) == 0
    best = (out / "best.toml").read_text()
    assert 'modules = ["user_laws"]' in best
    trials = pd.read_csv(out / "trials.csv")
    assert list(trials["engines"]) == ["compiled (python law)"] * 2
    rows = (out / "index.html").read_text(encoding="utf-8").splitlines()
    assert [row.split(None, 1)[1] for row in rows if row.startswith("engine ")] == [
        "compiled (python law)  compiled (python law)"]               # the base and the best
    spec, scenario = tune.load_scenario_file(out / "best.toml")
    assert spec.modules == ("user_laws",) and isinstance(scenario.controller, TaskPD)
    assert main(["run", str(out / "best.toml"), "--engine", "auto", "--out",
                 str(tmp_path / "run")]) == 0
    paths = {p.stem: hi.SimulationResult.load(p).info for p in (tmp_path / "run").glob("*.npz")}
    assert paths["variable"].engine == "compiled"                     # the file's own law
    assert paths["variable"].engine_path == "python law"
    assert paths["constant"].engine_path == "compiled law"            # its constant-c2 pair
    page = (tmp_path / "run" / "index.html").read_text(encoding="utf-8")
    assert "best.toml: the compiled engine (python law)" in page
    assert "constant c_2: the compiled engine (compiled law)" in page


def test_a_scenario_file_read_with_other_arguments_keeps_its_modules(tmp_path):
    from hybrid_impedance.experiments import tune

    file = tmp_path / "scenario.toml"
    file.write_text('[scenario]\ncatalogue = "thesis"\nmodules = ["user_laws"]\n'
                    '[scenario.set]\n"controller" = { type = "test-user-task-pd" }\n')
    spec, scenario = tune.load_scenario_file(file, arguments={"duration": 0.1})
    assert spec.modules == ("user_laws",) and spec.arguments == {"duration": 0.1}
    assert scenario.simulation.duration == 0.1 and isinstance(scenario.controller, TaskPD)


@pytest.mark.parametrize("modules, words", [
    ('"user_laws"', r"\[scenario\]\.modules must be a list of at most 16 module names"),
    ('["no_such_module_for_a_test"]',
     r"\[scenario\]\.modules\[0\]: cannot import 'no_such_module_for_a_test' \(No module "
     r"named 'no_such_module_for_a_test'\); put the folder that holds it on PYTHONPATH"),
    ('["user laws"]', r"\[scenario\]\.modules\[0\] = 'user laws' is not a module name"),
    ("[1]", r"\[scenario\]\.modules\[0\] = 1 is not a module name"),
])
def test_a_module_a_scenario_file_cannot_import_is_a_one_line_error(tmp_path, modules, words):
    from hybrid_impedance.experiments import tune

    file = tmp_path / "scenario.toml"
    file.write_text(f'[scenario]\ncatalogue = "thesis"\nmodules = {modules}\n')
    with pytest.raises(TuningError, match=words) as caught:
        tune.load_scenario_file(file)
    assert "\n" not in str(caught.value)


@dataclasses.dataclass(frozen=True)
class _PythonUpdate(hi.ControllerParams, tag="test-python-law-python-update"):
    """TaskPD whose law keeps every task.update in Python."""

    def build(self, model, control_dt, task):
        law = TaskPDLaw(TaskPD(), task)
        law.python_task_update = True
        return law


def test_a_law_may_keep_its_task_update_in_python_with_the_same_run():
    scenario = scenarios.wall("panda", duration=0.1)
    kept = scenario.replace(controller=_PythonUpdate())
    simulator, _ = kept.build("compiled")
    assert handed_task(simulator.controller) is None
    handed, _ = scenario.replace(controller=TaskPD()).build("compiled")
    assert handed_task(handed.controller) is handed.controller.task
    _assert_equal_runs(kept.run(engine="compiled"), kept.run(engine="python"))


# ------------------------------------------------------------ the contract's quick test
_ENTRIES = st.sampled_from([0.0, 1.5, -2.0, 1e200, -1e200, np.nan, np.inf, -np.inf])


@st.composite
def _outputs(draw):
    """A ControlOutput of n = 3, p = 3 and one diagnostic 'e' of length 1, each array of a
    drawn dtype, shape and entries (finite, huge, NaN, ±inf), the names sometimes wrong."""
    def array(size: int) -> np.ndarray:
        dtype = draw(st.sampled_from([np.float64, np.float32, np.int64]))
        shape = draw(st.sampled_from([(size,), (size + 1,), (size, 1)]))
        if dtype is np.int64:
            return np.arange(int(np.prod(shape))).reshape(shape)
        entries = draw(st.lists(_ENTRIES, min_size=int(np.prod(shape)),
                                max_size=int(np.prod(shape))))
        with np.errstate(over="ignore"):                  # 1e200 as float32 is inf
            return np.array(entries).reshape(shape).astype(dtype)

    names = draw(st.sampled_from([("e",), ("e", "f"), ()]))
    return hi.ControlOutput(array(3), array(3), {name: array(1) for name in names})


class _Task:
    dim = 3


@settings(max_examples=300, derandomize=True, deadline=None)
@given(_outputs())
def test_the_quick_contract_test_changes_no_verdict_of_the_full_one(out):
    from hybrid_impedance.plant.contract import check

    law = TaskPDLaw(TaskPD(), _Task())
    outcomes = []
    for diagnostics in ({"e": 1}, None):      # None: the full test alone
        law.diagnostics = {"e": 1}
        try:
            checked = check(law, out, 3, 3, 2, 0.002, diagnostics)
            outcomes.append(("ok", checked.tau.tolist(), checked.force_command.tolist(),
                             {k: v.tolist() for k, v in checked.diagnostics.items()}))
        except ControllerError as err:
            outcomes.append(("error", str(err)))
    assert outcomes[0] == outcomes[1]


class _Sub(np.ndarray):
    """An ndarray subclass: the full test reads its data as a plain array."""


_LAYOUTS = st.sampled_from(["plain", "strided", "big-endian", "subclass", "read-only",
                            "unaligned"])
_MOSTLY_FINITE = st.sampled_from([0.0, 1.5, -2.0, 0.5, -0.25, 3.0, -1.0, 2.0, 0.125, np.nan,
                                  -np.inf])


@st.composite
def _loop_outputs(draw):
    """What a law may return at one step for the loop to take: the drawn outputs of
    :func:`_outputs` and, for n = 3, p = 3 and the diagnostic 'e', float64 arrays laid out as
    the C++ half cannot read straight (strided, big-endian, a subclass) or as it can (plain,
    read-only, unaligned), in a ControlOutput or a subclass of it, with a dict or another
    mapping."""
    if draw(st.booleans()):
        return draw(_outputs())

    def array(size: int) -> np.ndarray:
        entries = np.array(draw(st.lists(_MOSTLY_FINITE, min_size=size, max_size=size)))
        layout = draw(_LAYOUTS)
        if layout == "strided":
            wide = np.zeros(2 * size)
            wide[::2] = entries
            return wide[::2]
        if layout == "big-endian":
            return entries.astype(">f8")
        if layout == "subclass":
            return entries.view(_Sub)
        if layout == "read-only":
            entries.flags.writeable = False
        if layout == "unaligned":                 # native float64 at an odd address ("=d")
            raw = np.zeros(8 * size + 1, dtype=np.uint8)
            unaligned = np.frombuffer(raw[1:].data, dtype=np.float64)
            unaligned[:] = entries
            return unaligned
        return entries

    diagnostics = {"e": array(1)}
    if draw(st.booleans()):
        diagnostics = types.MappingProxyType(diagnostics)
    kind = draw(st.sampled_from([hi.ControlOutput, _MyOutput]))
    return kind(array(3), array(3), diagnostics)


class _MyOutput(hi.ControlOutput):
    """A subclass of ControlOutput: the full test accepts it, the C++ half leaves it to it."""


_DRAWN: list[object] = []
"""The output :class:`_DrawnLaw` returns at step 2 (the test's drawn example)."""


@dataclasses.dataclass(frozen=True)
class _Drawn(hi.ControllerParams, tag="test-python-law-drawn"):
    """TaskPD with the diagnostic 'e', returning the drawn output at step 2."""

    def build(self, model, control_dt, task):
        return _DrawnLaw(TaskPD(), task)


class _DrawnLaw(TaskPDLaw):
    diagnostics = {"e": 1}

    def reset(self):
        self.k = 0

    def step(self, measurement, reference):
        out = super().step(measurement, reference)
        self.k += 1
        if self.k == 3:
            return _DRAWN[0]
        return hi.ControlOutput(out.tau, out.force_command, {"e": out.diagnostics["error_norm"]})


@settings(max_examples=150, derandomize=True, deadline=None)
@given(_loop_outputs())
def test_what_the_loop_takes_in_cpp_is_what_the_python_engines_check_lets_through(out):
    # the C++ half takes a plain output itself and hands any other to the Python check: the
    # same error, or the same logged tau, F_c and diagnostics, as on the Python engine
    _DRAWN[:] = [out]
    scenario = scenarios.thesis(duration=0.005).replace(controller=_Drawn())
    outcomes = []
    for engine in ("compiled", "python"):
        try:
            result = scenario.run(engine=engine)
            outcomes.append(("ok", result.tau.tolist(), result.force_command.tolist(),
                             result.diagnostics["e"].tolist()))
        except ControllerError as err:
            outcomes.append(("error", str(err)))
        except hi.SimulationDiverged as err:
            outcomes.append(("diverged", str(err)))
    assert outcomes[0] == outcomes[1]


_INTERRUPTED = """\
import os, signal, sys, threading, time
signal.signal(signal.SIGINT, signal.default_int_handler)  # as a terminal leaves it, not as `cmd &`
sys.path.insert(0, {tests!r})
from user_laws import TaskPD
from hybrid_impedance.experiments import scenarios
scenario = scenarios.thesis(duration=60.0).replace(controller=TaskPD())
threading.Timer(2.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
started = time.perf_counter()
try:
    scenario.run(engine="compiled")
except KeyboardInterrupt:
    print(f"interrupted after {{time.perf_counter() - started:.1f}} s")
after = scenarios.thesis(duration=0.05).replace(controller=TaskPD()).run(engine="compiled")
print("then ran", len(after), after.info.engine_path)
"""


@pytest.mark.slow
def test_ctrl_c_stops_a_python_law_on_the_compiled_loop_and_the_next_run_works(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    script = tmp_path / "interrupted.py"
    script.write_text(_INTERRUPTED.format(tests=str(Path(__file__).parent)))
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith("interrupted after ") and float(lines[0].split()[2]) < 30
    assert lines[1] == "then ran 50 python law"


def test_a_sweep_of_a_users_law_runs_it_on_the_compiled_loop_as_python_does():
    from sweep_helpers import CountingExecutor

    from hybrid_impedance.experiments.sweep import Study, Sweep, run_study
    from hybrid_impedance.present.sweep_report import engines_line

    study = Study(scenarios.thesis(duration=0.3).replace(controller=TaskPD()),
                  (Sweep("k", grid={"controller.stiffness": [300.0, 500.0]}),),
                  metrics=("peak_impact_force_z", "torque_rms"))
    tables = {}
    for engine in ("auto", "python"):
        with CountingExecutor() as pool:
            tables[engine] = run_study(study, executor=pool, engine=engine).table
    fast, slow = tables["auto"], tables["python"]
    assert list(fast["engine"]) == ["compiled"] * 2 and list(slow["engine"]) == ["python"] * 2
    assert list(fast["engine_path"]) == ["python law"] * 2
    assert list(slow["engine_path"]) == [None] * 2
    assert engines_line(fast) == "ran on: compiled (python law) 2 points"
    assert engines_line(slow) == "ran on: python 2 points"
    assert list(fast["status"]) == ["ok"] * 2
    columns = [c for c in fast.columns if c.startswith(("peak_impact_force_z", "torque_rms"))]
    assert columns
    np.testing.assert_allclose(fast[columns].to_numpy(float), slow[columns].to_numpy(float),
                               rtol=1e-12, atol=1e-12)


def test_compares_status_lines_say_how_the_compiled_engine_ran_each_law(tmp_path, capsys):
    from hybrid_impedance.present.cli import main

    assert main(["compare", "contact", "--engine", "compiled", "--duration", "0.05", "--out",
                 str(tmp_path)]) == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if "s wall, " in line]
    assert len(lines) == 4 and all(line.endswith("compiled (compiled law))") for line in lines)
