"""The controller-agnostic core: tasks of any shape (finite-difference checks), every shipped
controller and a user's own as a scenario part that rebuilds bit for bit from its saved
metadata, a 6-D task through the whole toolkit, one exception root, and layers whose imports
point down."""

from __future__ import annotations

import ast
import json
import re
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import hybrid_impedance as hi
import hybrid_impedance.experiments.engines
from hybrid_impedance.analysis import metrics
from hybrid_impedance.experiments import compare, scenarios
from hybrid_impedance.experiments.sweep import Study, Sweep, run_study
from hybrid_impedance.present import plots
from hybrid_impedance.present.cli import main
from hybrid_impedance.present.viz import write_replay_html

# ---------------------------------------------------------------------- tasks
TASKS = {"position": ("cool_arm_3dof", hi.EndEffectorPosition(), [0.8, 0.9, -1.2]),
         "pose": ("ur5", hi.EndEffectorPose(), [0.3, -1.0, 1.8, -1.2, 1.3, 0.4]),
         "joints": ("two_link_arm", hi.JointPositions(), [0.3, 0.6])}


def _motion(robot: hi.Robot, q0: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """q(t) = q0 + 0.2 sin(ω t) per joint and its rate."""
    w = 1.0 + np.arange(robot.nv)
    return q0 + 0.2 * np.sin(w * t), 0.2 * w * np.cos(w * t)


@pytest.mark.parametrize("name", TASKS)
def test_task_error_rate_dynamics_and_force_map(name):
    source, spec, q0 = TASKS[name]
    robot = hi.Robot.load(source)
    q0 = np.array(q0)
    task = spec.build(robot)
    h = 1e-6
    for t in (0.0, 0.4, 1.1):
        q, v = _motion(robot, q0, t)
        x = spec.position(robot, q)
        x_d = x + np.r_[0.01, -0.02, 0.015, np.zeros(max(task.dim - 3, 0))][:task.dim]
        errors = []
        for s in (t - h, t + h):
            task.update(_motion(robot, q0, s)[0], np.zeros(robot.nv))
            errors.append(task.errors(x_d, np.zeros(task.dim))[0])
        task.update(q, v)
        e, e_dot = task.errors(x_d, np.zeros(task.dim))
        np.testing.assert_allclose(e_dot, (errors[1] - errors[0]) / (2 * h), rtol=1e-5,
                                   atol=1e-7)
        # the logged error of the simulator's path is the runtime task's error
        np.testing.assert_allclose(spec.errors(spec.positions(robot, q[None], robot.ee_position(
            q)[None]), x_d[None])[0], e, atol=1e-12)
        M_T = task.dynamics()[0]
        np.testing.assert_allclose(M_T, M_T.T, atol=1e-9 * np.abs(M_T).max())
        assert np.linalg.eigvalsh(M_T)[0] > 0
        F = np.linspace(1.0, 2.0, task.dim)
        np.testing.assert_allclose(task.task_force(task.joint_torque(F)), F, atol=1e-9)


# ---------------------------------------------------------------------- every controller
def _shipped() -> dict[str, hi.Scenario]:
    joint = compare.joint_space_study(duration=0.5, seed=4)
    contact = compare.contact_study(blend=1.0, duration=0.5, seed=4)
    return {"absmc-pid": contact["absmc-pid-variable"], "yang": joint["yang"],
            "iadsc": joint["iadsc"], "computed-torque": joint["computed-torque"],
            "cartesian-impedance": contact["cartesian-impedance"],
            "operational-space": contact["operational-space"]}


SERIES = ("t", "q", "v", "q_measured", "v_measured", "x", "force", "tau", "tau_applied",
          "task_position", "task_reference", "task_error", "force_command", "contact_face")


def _assert_same(a: hi.SimulationResult, b: hi.SimulationResult) -> None:
    for name in SERIES:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.diagnostics.keys() == b.diagnostics.keys()
    for name, series in a.diagnostics.items():
        assert np.array_equal(series, b.diagnostics[name]), name


@pytest.mark.parametrize("name", list(_shipped()))
def test_every_shipped_controller_saves_reloads_and_rebuilds_bit_for_bit(tmp_path, name):
    scenario = _shipped()[name]
    assert scenario.controller.tag == name
    result = scenario.run()
    assert len(result) == 500
    loaded = hi.SimulationResult.load(result.save(tmp_path / "run.npz"))
    _assert_same(result, loaded)
    rebuilt = hi.Scenario.from_dict(json.loads(json.dumps(loaded.metadata["scenario"])))
    assert type(rebuilt.controller) is type(scenario.controller)
    _assert_same(result, rebuilt.run())
    summary = metrics.summary(result)
    assert len(summary.tracking_rms_free) == result.task_error.shape[1]
    assert (summary.theorem6_min_margin_ii is not None) == (name == "absmc-pid")


def test_a_joint_space_law_on_a_cartesian_task_is_refused():
    scenario = _shipped()["yang"].replace(task=hi.EndEffectorPosition(), robot="cool_arm_3dof",
                                          q0=(0.0, 0.5, -0.5), reference=hi.thesis_reference())
    with pytest.raises(hi.UnsupportedError, match="joint-space law; give the scenario "
                                                  "task=JointPositions"):
        scenario.build()


def test_a_result_of_the_first_format_is_refused_clearly(tmp_path):
    path = tmp_path / "old.npz"
    np.savez(path, metadata=np.array("{}"), t=np.zeros(2), x_d=np.zeros((2, 3)))
    with pytest.raises(hi.ResultFileError, match="earlier hybrid-impedance .* re-run"):
        hi.SimulationResult.load(path)


# ---------------------------------------------------------------------- a user's controller
@dataclass(frozen=True)
class TaskPD(hi.ControllerParams, tag="test-task-pd"):
    """PD on the task error with gravity compensation."""

    stiffness: float = 400.0
    damping: float = 40.0

    def build(self, model, control_dt, task):
        return _TaskPDLaw(self, task)


class _TaskPDLaw:
    diagnostics = {"error_norm": 1}

    def __init__(self, params: TaskPD, task) -> None:
        self.params, self.task, self.dim = params, task, task.dim

    def reset(self) -> None:
        pass

    def step(self, measurement, reference):
        task = self.task
        task.update(measurement.q, measurement.v)
        e, e_dot = task.errors(reference.position, reference.velocity)
        force = -self.params.stiffness * e - self.params.damping * e_dot
        tau = task.joint_torque(force) + task.terms.G
        return hi.ControlOutput(tau, force, {"error_norm": np.array([np.linalg.norm(e)])})


def test_a_user_controller_runs_in_a_scenario_and_a_sweep(tmp_path):
    base = scenarios.thesis(blend=1.0, duration=0.5).replace(controller=TaskPD())
    result = base.run()
    assert result.diagnostics["error_norm"].shape == (500, 1)
    rebuilt = hi.Scenario.from_dict(result.metadata["scenario"])
    assert rebuilt.controller == TaskPD()
    _assert_same(result, rebuilt.run())
    saved = plots.save_all({"pd": result}, tmp_path)
    assert saved.skipped == {                       # no s, k̂, c_2, and no contact in 0.5 s
        "sliding": "no run has the diagnostics ['s', 'k_hat']",
        "impedance": "no run has the diagnostics ['c2', 'damping_d', 'stiffness_d']",
        "forces": "no run touched anything (F_e = 0 throughout)"}
    assert len(saved.written) == 3
    study = Study(base=base.with_duration(0.3),
                  sweeps=(Sweep("gain", grid={"controller.stiffness": [200.0, 400.0]}),))
    with ThreadPoolExecutor(1) as pool:
        outcome = run_study(study, tmp_path / "sweep", executor=pool)
    assert list(outcome.table["status"]) == ["ok", "ok"]
    stiff = outcome.table.set_index("controller.stiffness")
    assert stiff.loc[400.0, "torque_rms_j2"] != stiff.loc[200.0, "torque_rms_j2"]


def test_a_controller_whose_diagnostics_differ_from_its_declaration_is_refused():
    class Liar(_TaskPDLaw):
        diagnostics = {"error_norm": 2}

    @dataclass(frozen=True)
    class LiarParams(hi.ControllerParams, tag="test-liar"):
        def build(self, model, control_dt, task):
            return Liar(TaskPD(), task)

    with pytest.raises(hi.ParameterError,
                       match=r"diagnostic 'error_norm' has shape \(1,\), not \(2,\)"):
        scenarios.thesis(duration=0.01).replace(controller=LiarParams()).run()


# ---------------------------------------------------------------------- a 6-D task throughout
@pytest.fixture(scope="module")
def pose_run():
    return scenarios.wall("ur5", pose=True, duration=0.5).run()


def test_a_pose_task_goes_through_metrics_plots_and_replay(pose_run, tmp_path):
    r = pose_run
    assert r.task_axes == ("x", "y", "z", "rx", "ry", "rz") and r.x.shape == (500, 3)
    summary = metrics.summary(r)
    margins = summary.theorem6_min_margin_ii
    assert len(summary.tracking_rms_free) == 6 and margins is not None and len(margins) == 6
    assert np.abs(r.task_error[:, 3:]).max() < 0.05                 # rad: it holds its attitude
    saved = plots.save_all({"pose": r}, tmp_path)
    assert not saved.skipped and len(saved.written) == 6
    assert write_replay_html({"pose": r}, tmp_path / "replay.html").stat().st_size > 1e5


def test_a_pose_task_goes_through_the_command_line_and_a_sweep(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "wall", "--robot", "ur5", "--pose", "--duration", "0.3",
                 "--out", str(out)]) == 0
    assert "x/y/z/rx/ry/rz" in capsys.readouterr().out
    assert main(["replay", str(out / "variable.npz"), "--html", str(tmp_path / "r.html")]) == 0
    study = Study(base=scenarios.wall("ur5", pose=True, duration=0.2),
                  sweeps=(Sweep("payload", grid={"payload_mass": [0.0, 0.5]}),))
    with ThreadPoolExecutor(1) as pool:
        outcome = run_study(study, tmp_path / "sweep", executor=pool)
    assert list(outcome.table["status"]) == ["ok", "ok"]
    assert "tracking_rms_free_rz" in outcome.table


# ---------------------------------------------------------------------- errors and layers
def test_every_error_type_shares_one_root_and_stays_a_value_error():
    for kind in (hi.ParameterError, hi.RobotModelError, hi.UnknownFrameError, hi.URDFError,
                 hi.ResultFileError):
        assert issubclass(kind, hi.HybridImpedanceError) and issubclass(kind, ValueError)
    assert issubclass(hi.SimulationDiverged, hi.HybridImpedanceError)
    assert issubclass(hi.SimulationDiverged, RuntimeError)


def test_the_command_line_turns_errors_into_one_line(tmp_path, capsys):
    text = tmp_path / "notes.npz"
    text.write_text("not a result")
    assert main(["replay", str(text), "--html", str(tmp_path / "x.html")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "is not a hybrid-impedance result" in err
    assert main(["run", "wall", "--robot", "nosuchbot", "--out", str(tmp_path)]) == 1
    assert "--robot nosuchbot: no such URDF file" in capsys.readouterr().err


LAYERS = {"model": 0, "control": 1, "plant": 1, "analysis": 2, "experiments": 3, "present": 4}
PACKAGE = Path(hi.__file__).parent


def _module_of(path: Path) -> tuple[str, ...]:
    """The dotted module of a file of the package, without "hybrid_impedance"."""
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    return parts[:-1] if parts[-1] == "__init__" else parts


MODULES = {_module_of(path): path for path in PACKAGE.rglob("*.py")}


def _runtime_nodes(tree: ast.AST):
    """Every node of ``tree`` except those under ``if TYPE_CHECKING:`` (annotations only)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                stack.extend(child.orelse)
            else:
                stack.append(child)


def _imports(path: Path, source: str | None = None) -> list[tuple[str, ...]]:
    """The package modules the file ``path`` of the package (with ``source``, default its
    text) imports at run time, at module level or inside a function (``from a import b`` of a
    submodule b counts as importing a.b), as dotted parts without "hybrid_impedance"."""
    relative = path.relative_to(PACKAGE).parts
    found: list[tuple[str, ...]] = []
    text = path.read_text() if source is None else source
    for node in _runtime_nodes(ast.parse(text)):
        if isinstance(node, ast.Import):
            found += [tuple(a.name.split(".")[1:]) for a in node.names
                      if a.name.split(".")[0] == "hybrid_impedance"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:                               # relative: resolve against the package
                package = list(relative[:-1])
                base = package[:len(package) - (node.level - 1)]
            elif (node.module or "").split(".")[0] == "hybrid_impedance":
                base = []
            else:
                continue
            module = [m for m in (node.module or "").split(".") if m]
            target = tuple(base + (module[1:] if not node.level else module))
            for alias in node.names:
                child = (*target, alias.name)
                found.append(child if child in MODULES else target)
    return [t for t in found if t]


def test_imports_point_down_the_layers():
    """Each module of a layer imports only its own layer and those below (control and plant,
    siblings, never each other): ``from a import b`` and ``import a.b`` alike."""
    checked = 0
    for module, path in MODULES.items():
        if not module or module[0] not in LAYERS:
            continue                                 # the public aliases at the top level
        for target in _imports(path):
            assert target[0] in LAYERS, (path, target)
            assert LAYERS[target[0]] < LAYERS[module[0]] or target[0] == module[0], \
                f"{'.'.join(module)} imports {'.'.join(target)}"
            checked += 1
    assert checked > 150                             # the walk did see the package's imports


def test_the_walk_sees_import_a_b_function_level_and_skips_type_checking_imports():
    source = ("from typing import TYPE_CHECKING\nimport hybrid_impedance.present.cli\n"
              "if TYPE_CHECKING:\n    from ..plant import result\n"
              "def f():\n    from . import robot\n    from .errors import ParameterError\n")
    assert sorted(_imports(PACKAGE / "model" / "probe.py", source)) == [
        ("model", "errors"), ("model", "robot"), ("present", "cli")]


def _cycles(graph: dict[tuple[str, ...], set[tuple[str, ...]]]) -> list[list[str]]:
    """The strongly connected components of more than one module (or a module importing
    itself), by Tarjan's algorithm."""
    index: dict[tuple[str, ...], int] = {}
    low: dict[tuple[str, ...], int] = {}
    stack: list[tuple[str, ...]] = []
    found: list[list[str]] = []

    def visit(v: tuple[str, ...]) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(".".join(w))
                if w == v:
                    break
            if len(component) > 1 or v in graph.get(v, ()):
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def _without_functions(path: Path) -> str:
    """The source of ``path`` without its function bodies: what runs when it is imported."""
    class Drop(ast.NodeTransformer):
        def visit_FunctionDef(self, node: ast.FunctionDef) -> None:
            return None

    return ast.unparse(Drop().visit(ast.parse(path.read_text())))


CLOSES_A_CYCLE = {(("experiments", "scenario"), ("experiments", "engines"))}
"""The imports inside a layer that close a cycle, each inside a function: ``Scenario.run`` is
``engines.run``, and the engines import the scenario's type."""


def test_no_import_cycle_inside_a_layer():
    """No module of a layer imports, directly or through others of its layer, a module that
    imports it back (function-level imports count), but for the named function-level imports
    of CLOSES_A_CYCLE, which the walk sees."""
    graph = {module: {t for t in _imports(path) if t[0] == module[0] and t != module}
             for module, path in MODULES.items() if module and module[0] in LAYERS}
    assert sum(len(edges) for edges in graph.values()) > 50
    assert {(a, b) for a, b in CLOSES_A_CYCLE if b in graph[a]} == CLOSES_A_CYCLE
    assert len(_cycles(graph)) == len(CLOSES_A_CYCLE)
    for a, b in CLOSES_A_CYCLE:
        graph[a] = graph[a] - {b}
        assert b not in _imports(MODULES[a], _without_functions(MODULES[a]))
    assert _cycles(graph) == []
    assert _cycles({("a",): {("b",)}, ("b",): {("c",)}, ("c",): {("a",)}}) == [["a", "b", "c"]]


def test_engines_are_chosen_by_name_and_auto_records_its_choice():
    scenario = scenarios.thesis(duration=0.05)
    reference = scenario.run()
    assert reference.metadata["engine"] == "python"
    auto = scenario.run(engine="auto")
    assert auto.metadata["engine"] in hi.experiments.engines.engine_names()
    with pytest.raises(hi.ParameterError, match="there is no engine 'warp'"):
        scenario.run(engine="warp")


def test_a_sweep_varies_the_controller_itself(tmp_path):
    laws = compare.contact_controllers()
    base = scenarios.thesis(blend=1.0, duration=0.2)
    study = Study(base=base, sweeps=(Sweep("law", grid={
        "controller": [laws["absmc-pid-constant"], laws["cartesian-impedance"],
                       laws["operational-space"]]}),))
    with ThreadPoolExecutor(1) as pool:
        outcome = run_study(study, tmp_path, executor=pool)
    table = outcome.table
    assert list(table["controller"]) == ["absmc-pid", "cartesian-impedance", "operational-space"]
    assert list(table["status"]) == ["ok"] * 3
    assert table["torque_rms_j2"].nunique() == 3                 # three different laws ran
    assert (tmp_path / "results.parquet").exists()


def _architecture_blocks(text: str) -> list[str]:
    """ARCHITECTURE.md's paragraphs, each table row a block of its own."""
    return [block for paragraph in re.split(r"\n\s*\n", text)
            for block in (paragraph.splitlines() if paragraph.lstrip().startswith("|")
                          else [paragraph])]


def _described(module: tuple[str, ...], blocks: list[str]) -> bool:
    """Whether a block names the module: by its path (`experiments/tune/tuner`), or by its
    name (`tuner`) beside its folder (`tune/`); a package by its folder (`tune/`)."""
    def named(block: str, word: str) -> bool:
        return re.search(f"`{re.escape(word)}(\\.py)?[`/ (]", block) is not None

    if module[-1] == "__init__":
        return any(f"`{'/'.join(module[:-1])}/`" in b or f"`{module[-2]}/`" in b for b in blocks)
    folder = f"{module[-2]}/" if len(module) > 1 else ""
    return any(named(b, "/".join(module)) or (named(b, module[-1]) and folder in b)
               for b in blocks)


def test_every_module_of_the_tree_is_described_in_the_architecture():
    """Each module of the package and each file of engine/cpp is named in ARCHITECTURE.md."""
    text = (PACKAGE.parents[1] / "ARCHITECTURE.md").read_text()
    blocks = _architecture_blocks(text)
    modules = [path.relative_to(PACKAGE).with_suffix("").parts
               for path in sorted(PACKAGE.rglob("*.py")) if path != PACKAGE / "__init__.py"]
    assert len(modules) > 90
    assert [m for m in modules if not _described(m, blocks)] == []
    sources = sorted((PACKAGE.parents[1] / "engine" / "cpp").glob("*.[ch]pp"))
    assert len(sources) > 15
    assert [p.name for p in sources if not re.search(rf"\b{re.escape(p.name)}\b", text)] == []
    assert not _described(("present", "viz", "live"), ["`live` alone, no folder"])
    assert _described(("present", "viz", "live"), ["`viz/` (`live`: the live view)"])
