"""The MuJoCo plant (engine="mujoco") against the Python plant: the same controller and sensors on
an engine nobody here wrote, with our penalty contact (the cross-check) or MuJoCo's own.

Skipped when ``mujoco`` is not installed (``pip install -e ".[mujoco]"``), except in CI (``CI``
set), where it fails instead.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import os
import subprocess
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

import hybrid_impedance as hi
from hybrid_impedance.analysis import metrics
from hybrid_impedance.experiments.compare import MUJOCO_PHYSICS_DT
from hybrid_impedance.experiments.scenarios import thesis, wall
from hybrid_impedance.experiments.sweep import set_parameters
from hybrid_impedance.experiments.trajectory import CosineTrajectory
from hybrid_impedance.plant.contact import FACE_NAMES, BoxObstacle
from hybrid_impedance.plant.mujoco import MujocoSettings
from hybrid_impedance.present.cli import main

if importlib.util.find_spec("mujoco") is None:
    if os.environ.get("CI"):
        raise ImportError("mujoco is not installed, and CI is set: the MuJoCo cross-checks must "
                          "run in CI (pip install -e '.[test]' installs it)")
    pytest.skip('mujoco is not installed (pip install -e ".[mujoco]")', allow_module_level=True)


# ---------------------------------------------------------------------- controllers of the tests
@dataclass(frozen=True)
class ZeroTorque(hi.ControllerParams, tag="test-mujoco-zero-torque"):
    """τ = 0: the plant's free motion under gravity and joint friction."""

    def build(self, model: hi.Robot, control_dt: float, task: Any) -> _ZeroLaw:
        return _ZeroLaw(model.nv, task.dim)


class _ZeroLaw:
    diagnostics: dict[str, int] = {}

    def __init__(self, n: int, dim: int) -> None:
        self.n, self.dim = n, dim

    def reset(self) -> None:
        pass

    def step(self, measurement: hi.Measurement, reference: Any) -> hi.ControlOutput:
        return hi.ControlOutput(np.zeros(self.n), np.zeros(self.dim), {})


@dataclass(frozen=True)
class TaskPDGravity(hi.ControllerParams, tag="test-mujoco-pd-gravity"):
    """F = −K e − D ė on the task error, τ = Jᵀ F + G (the controller's model)."""

    stiffness: float = 400.0
    damping: float = 40.0

    def build(self, model: hi.Robot, control_dt: float, task: Any) -> _PDLaw:
        return _PDLaw(self, task)


class _PDLaw:
    diagnostics: dict[str, int] = {}

    def __init__(self, params: TaskPDGravity, task: Any) -> None:
        self.params, self.task, self.dim = params, task, task.dim

    def reset(self) -> None:
        pass

    def step(self, measurement: hi.Measurement, reference: Any) -> hi.ControlOutput:
        task = self.task
        task.update(measurement.q, measurement.v)
        e, e_dot = task.errors(reference.position, reference.velocity)
        force = -self.params.stiffness * e - self.params.damping * e_dot
        return hi.ControlOutput(task.joint_torque(force) + task.terms.G, force, {})


def _on_mujoco(scenario: hi.Scenario, physics_dt: float = MUJOCO_PHYSICS_DT,
               **settings: Any) -> hi.SimulationResult:
    """``scenario`` on MuJoCo at ``physics_dt`` (s; the cross-check's 5e-5 s by default)."""
    simulation = dataclasses.replace(scenario.simulation, physics_dt=physics_dt)
    return scenario.replace(mujoco=MujocoSettings(**settings), simulation=simulation).run(
        engine="mujoco")


def _figures(result: hi.SimulationResult) -> dict[str, float]:
    """The numbers of metrics.summary, one per name (lists entry by entry)."""
    flat: dict[str, float] = {}
    for key, value in metrics.summary(result).to_dict().items():
        for i, v in enumerate(value if isinstance(value, list) else [value]):
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                flat[f"{key}[{i}]"] = float(v)
    return flat


def _largest_relative_difference(a: hi.SimulationResult, b: hi.SimulationResult) -> tuple:
    fa, fb = _figures(a), _figures(b)
    assert fa.keys() == fb.keys()
    return max(((abs(fb[k] - fa[k]) / abs(fa[k]), k) for k in fa if fa[k]), default=(0.0, ""))


# ---------------------------------------------------------------------- free motion, PD + gravity
FREE_MOTION = {"cool_arm_3dof": lambda: thesis(duration=1.0).replace(q0=(0.3, 0.5, -0.8)),
               "panda": lambda: wall("panda", duration=1.0),
               "kinova": lambda: wall("kinova", duration=1.0)}     # continuous joints


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::hybrid_impedance.model.errors.JointLimitWarning")  # Kinova
@pytest.mark.parametrize("controller", [ZeroTorque(), TaskPDGravity()], ids=["free", "pd"])
@pytest.mark.parametrize("robot", FREE_MOTION)
def test_free_motion_and_a_pd_gravity_loop_agree_with_the_python_plant(robot, controller):
    """1 s of RK4 at the same 1 ms step, no contact: MuJoCo's dynamics (its own CRBA, bias
    forces, joint damping and RK4) against Pinocchio's ABA under our RK4, from the same MJCF
    model, payload and noise."""
    base = FREE_MOTION[robot]()
    scenario = base.replace(
        controller=controller, obstacles=(),
        reference=CosineTrajectory(tuple(base.reference.offset[:3]), (0.05, 0.05, 0.0), 1.0),
        simulation=dataclasses.replace(base.simulation, max_joint_speed=1e3))  # the Panda's
    # wrist, free, spins at 60 rad/s
    ours = scenario.run()
    theirs = _on_mujoco(scenario, physics_dt=scenario.simulation.physics_dt)
    assert theirs.metadata["engine"] == "mujoco"
    assert np.ptp(ours.q, axis=0).max() > 0.1                  # the arm does move
    assert np.abs(theirs.q - ours.q).max() < 1e-9
    assert np.abs(theirs.v - ours.v).max() < 1e-8
    assert np.abs(theirs.x - ours.x).max() < 1e-9
    np.testing.assert_allclose(theirs.tau, ours.tau, atol=1e-6)


# ---------------------------------------------------------------------- penalty contact
def test_penalty_contact_converges_to_the_python_plant_as_the_mujoco_step_shrinks():
    """MuJoCo holds the penalty force over its step, our RK4 re-evaluates it at every stage:
    the difference is first order in the MuJoCo step (0.4 s of the thesis, the first surface
    contact at 0.15 s)."""
    scenario = thesis(False, duration=0.4)
    ours = scenario.run()
    assert np.any(ours.force[:, 2] != 0)
    errors = [np.abs(_on_mujoco(scenario, physics_dt=h).q - ours.q).max()
              for h in (2.5e-4, 1.25e-4)]
    assert 1.6 < errors[0] / errors[1] < 2.4
    assert errors[1] < 1e-4


@pytest.mark.slow
def test_the_thesis_pair_in_penalty_mode_matches_the_python_plant_within_one_percent():
    """Every figure of metrics.summary of the 10 s thesis pair, at a 5e-5 s MuJoCo step."""
    for variable in (True, False):
        scenario = thesis(variable)
        ours, theirs = scenario.run(), _on_mujoco(scenario)
        worst, name = _largest_relative_difference(ours, theirs)
        assert worst < 0.01, f"{name} differs by {worst:.2%}"
        assert (theirs.contact_face == ours.contact_face).mean() > 0.999


@pytest.mark.slow
def test_the_panda_wall_pair_in_penalty_mode_matches_the_python_plant_within_one_percent():
    """The same for the Panda pushing on the table and the wall (5 s, 7 joints, fingers
    locked, torques clipped at the effort limits)."""
    for variable in (True, False):
        scenario = wall("panda", variable_c2=variable)
        ours, theirs = scenario.run(), _on_mujoco(scenario)
        worst, name = _largest_relative_difference(ours, theirs)
        assert worst < 0.01, f"{name} differs by {worst:.2%}"


# ---------------------------------------------------------------------- native contact
def _reaching(x: tuple[float, float, float]) -> tuple[float, ...]:
    """Joint positions of the COOL arm (elbow down) with its end effector at x (Newton)."""
    robot, q = hi.Robot.load("cool_arm_3dof"), np.array([0.6, 0.8, -1.2])
    for _ in range(30):
        position, J = robot.point_kinematics(q)
        q = q + np.linalg.solve(J, np.subtract(x, position))
    assert np.allclose(robot.ee_position(q), x, atol=1e-12)
    return tuple(q)


def _press(target: tuple[float, float, float], friction: float,
           start: tuple[float, float, float] | None = None) -> hi.SimulationResult:
    """3 s of a task PD + gravity law moving the thesis arm's end effector from q = 0 (or from
    ``start``) to ``target`` (below the surface, or behind the wall's face) over 1 s, then
    holding it there, on MuJoCo's native contact."""
    scenario = thesis(duration=3.0, blend=1.0).replace(
        controller=TaskPDGravity(), reference=CosineTrajectory(target, (0.0, 0.0, 0.0), 1.0),
        q0=None if start is None else _reaching(start))
    return _on_mujoco(scenario, contact="native", friction=friction)


def test_native_contact_force_is_the_force_on_the_environment_on_the_face_touched():
    """Pressing 3 cm into the thesis surface (top face z = 0.33 m): at rest, the force on the
    surface balances the PD force and the payload's weight, which the controller's model lacks
    (0.5 kg); it is downwards (F_z < 0), on the surface's +z face, and, frictionless, normal."""
    r = _press((0.3, 0.2, 0.30), friction=0.0)
    surface = [ob.name for ob in thesis().obstacles].index("surface")
    late = r.t > 2.5                                          # at rest
    z = r.x[late, 2].mean()
    assert 0.3290 < z < 0.3300                                 # a fraction of a mm deep
    expected = -(400.0 * (z - 0.30) + 0.5 * 9.81)
    assert r.force[late, 2].mean() == pytest.approx(expected, rel=0.02)
    assert np.abs(r.force[:, :2]).max() < 1e-9
    assert set(r.contact_face[late, surface]) == {FACE_NAMES.index("+z")}
    assert set(r.contact_face[:, 1 - surface]) == {-1}


def test_native_friction_holds_the_end_effector_inside_the_coulomb_cone():
    """With friction μ = 1 the tangential force opposes the PD's pull towards x = 0.33 m and
    stays within μ |F_z| (MuJoCo's pyramidal cone lies inside the circular one); without
    friction the arm slides to x_d."""
    pull = (0.33, 0.2, 0.30)
    sticking, sliding = _press(pull, friction=1.0), _press(pull, friction=0.0)
    late = sticking.t > 2.5
    tangential = np.linalg.norm(sticking.force[late, :2], axis=1)
    assert tangential.max() > 1.0
    assert np.all(tangential <= 1.0 * np.abs(sticking.force[late, 2]) + 1e-9)
    assert abs(sliding.x[-1, 0] - 0.33) < abs(sticking.x[-1, 0] - 0.33)


def test_native_contact_on_the_wall_is_on_its_plus_x_face():
    r = _press((0.12, 0.2, 0.345), friction=0.0, start=(0.3, 0.2, 0.345))   # from +x
    wall_index = [ob.name for ob in thesis().obstacles].index("wall")
    touching = r.contact_face[:, wall_index] >= 0
    assert touching.any()
    assert set(r.contact_face[touching, wall_index]) == {FACE_NAMES.index("+x")}
    assert np.all(r.force[touching & (r.contact_face[:, 1 - wall_index] < 0), 0] <= 0.0)


# ---------------------------------------------------------------------- settings and engine
def test_settings_serialise_sweep_by_dotted_name_and_refuse_bad_values():
    scenario = thesis(duration=0.1)
    data = scenario.to_dict()
    assert data["mujoco"]["contact"] == "penalty"
    assert hi.Scenario.from_dict(data).to_dict() == data
    del data["mujoco"]                                  # a scenario saved before the field
    assert hi.Scenario.from_dict(data).mujoco == MujocoSettings()
    changed = set_parameters(scenario, {"mujoco.ee_radius": 0.01, "mujoco.contact": "native",
                                        "mujoco.solref[0]": 0.01})
    assert (changed.mujoco.ee_radius, changed.mujoco.contact, changed.mujoco.solref) == (
        0.01, "native", (0.01, 1.0))
    saved = scenario.to_dict()
    old = {**saved, "mujoco": {**saved["mujoco"], "physics_dt": 5e-5}}   # before one step
    with pytest.raises(hi.ParameterError, match=r"scenario.mujoco has no parameter\(s\) "
                                                r"\['physics_dt'\]"):
        hi.Scenario.from_dict(old)
    for bad, message in (({"contact": "soft"}, "mujoco.contact"),
                         ({"ee_radius": 0.0}, "mujoco.ee_radius"),
                         ({"solref": (0.02, -1.0)}, "mujoco.solref"),
                         ({"solimp": (0.9, 0.95, 0.001)}, "mujoco.solimp"),
                         ({"friction": -1.0}, "mujoco.friction")):
        with pytest.raises(hi.ParameterError, match=message):
            MujocoSettings(**bad)


def test_auto_never_picks_mujoco_and_a_scenario_it_cannot_run_says_why():
    scenario = thesis(duration=0.05)
    assert scenario.run(engine="auto").metadata["engine"] != "mujoco"
    assert "mujoco" in hi.experiments.engines.engine_names()
    thin = scenario.replace(obstacles=(BoxObstacle("sheet", (0.3, 0.2, 0.3), (0.1, 0.1, 0.002),
                                                   1e4),))
    with pytest.raises(hi.UnsupportedError, match="not thicker than the end-effector sphere"):
        _on_mujoco(thin, contact="native")


def test_without_mujoco_the_engine_says_how_to_install_it_and_the_rest_works():
    code = ("import sys; sys.modules['mujoco'] = None\n"           # import mujoco now fails
            "import hybrid_impedance as hi\nfrom hybrid_impedance.experiments import scenarios\n"
            "scenario = scenarios.thesis(duration=0.01)\n"
            "assert scenario.run(engine='auto').metadata['engine'] != 'mujoco'\n"
            "try:\n    scenario.run(engine='mujoco')\n"
            "except hi.ParameterError as err:\n    print(err)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert done.returncode == 0, done.stderr
    assert "the mujoco engine is not installed" in done.stdout
    assert 'pip install -e ".[mujoco]"' in done.stdout


def test_compare_engines_writes_the_table_the_force_plots_and_the_replays(tmp_path, capsys):
    out = tmp_path / "engines"
    assert main(["compare", "engines", "--out", str(out), "--duration", "0.3"]) == 0
    table = json.loads((out / "table.json").read_text())
    engines = {row["engine"] for row in table["rows"]}
    assert engines == {"python", "mujoco-penalty", "mujoco-native"}
    assert {row["c2"] for row in table["rows"]} == {"variable", "constant"}
    assert (out / "table.csv").read_text().count("\n") == 7
    for name in ("forces_variable.png", "forces_constant.png", "replay.html"):
        assert (out / name).stat().st_size > 10_000
    assert "mujoco-native" in capsys.readouterr().out
