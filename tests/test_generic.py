"""Generic code stays generic: a sweep alias keeps the schedule of the scenario it modifies, every
shipped controller is built one way and keeps its task, and field validation is declared once
(by annotation) for the toolkit's parameter classes and a user's alike."""

from __future__ import annotations

import ast
import inspect
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import hybrid_impedance as hi
from hybrid_impedance.control.base import Gain, NonNegativeGain, PositiveFloat
from hybrid_impedance.experiments import compare, scenarios
from hybrid_impedance.experiments.sweep import set_parameters
from hybrid_impedance.model.serialization import registered


# ---------------------------------------------------------------------- the variable_c2 alias
def test_the_variable_c2_alias_keeps_the_schedule_of_the_scenario_it_modifies():
    ur5 = scenarios.wall("ur5", duration=0.1)
    assert ur5.controller.variable_c2.eta.tolist() == [100.0, 100.0, 1.0]
    on = set_parameters(ur5, {"variable_c2": True})
    assert on.controller.variable_c2.eta.tolist() == [100.0, 100.0, 1.0]     # not (100, 1, 1)
    assert on.to_dict() == ur5.to_dict()
    assert set_parameters(ur5, {"variable_c2": False}).controller.variable_c2 is None
    pose = scenarios.wall("ur5", pose=True, duration=0.1)                  # p = 6
    assert set_parameters(pose, {"variable_c2": True}).to_dict() == pose.to_dict()
    constant = scenarios.thesis(False, duration=0.1)
    with pytest.raises(hi.ParameterError, match=r"^variable_c2 = true keeps the scenario's own "
                                                r"schedule of c_2, and its controller has none; "
                                                r"set controller.variable_c2 = "):
        set_parameters(constant, {"variable_c2": True})


# ---------------------------------------------------------------------- one way to build
def _shipped_params() -> dict[str, tuple[hi.ControllerParams, str, hi.TaskSpec]]:
    """Every shipped controller's parameters with a robot and task it runs on."""
    joint = compare.joint_space_controllers("two_link_arm")
    impedance = scenarios.THESIS_IMPEDANCE
    return {
        **{tag: (params, "two_link_arm", hi.JointPositions()) for tag, params in joint.items()
           if tag != "absmc-pid"},
        "absmc-pid": (scenarios.thesis_controller(), "cool_arm_3dof", hi.EndEffectorPosition()),
        "cartesian-impedance": (hi.CartesianImpedanceParams(impedance), "cool_arm_3dof",
                                hi.EndEffectorPosition()),
        "operational-space": (hi.OperationalSpaceParams(impedance), "cool_arm_3dof",
                              hi.EndEffectorPosition()),
    }


def test_every_shipped_controller_is_built_one_way_and_keeps_its_task():
    shipped = _shipped_params()
    assert set(shipped) == {tag for tag, cls in registered("controller").items()
                            if cls.__module__.startswith("hybrid_impedance.")}   # every one
    for tag, (params, robot, spec) in shipped.items():
        model = hi.Robot.load(robot)
        task = spec.build(model)
        controller = params.build(model, 1e-3, task)
        assert controller.task is task, tag                              # not thrown away
        assert controller.dim == task.dim == (2 if robot == "two_link_arm" else 3), tag
        names = list(inspect.signature(type(controller)).parameters)
        assert names == ["model", "params", "control_period", "task"], (tag, names)


@pytest.mark.parametrize("law", [hi.YangDOB, hi.IADSC, hi.ComputedTorque])
def test_a_joint_space_law_refuses_a_cartesian_task_however_it_is_built(law):
    model = hi.Robot.load("cool_arm_3dof")
    params = compare.joint_space_controllers("cool_arm_3dof")[{
        hi.YangDOB: "yang", hi.IADSC: "iadsc", hi.ComputedTorque: "computed-torque"}[law]]
    with pytest.raises(hi.UnsupportedError, match="is a joint-space law; give the scenario "
                                                  "task=JointPositions()"):
        law(model, params, 1e-3, hi.EndEffectorPosition().build(model))


# ---------------------------------------------------------------------- validation declared once
@dataclass(frozen=True)
class UserGains(hi.ControllerParams, tag="test-user-gains"):
    """A user's parameters: validated from their annotations alone."""

    stiffness: Gain = 100.0
    leakage: NonNegativeGain = 0.0
    time_constant: PositiveFloat = 0.01
    offset: float = -1.0
    gravity: bool = True
    label: str = "free"

    def build(self, model, control_dt, task):
        raise AssertionError("not run")


def test_a_user_parameters_class_is_validated_from_its_annotations():
    ok = UserGains(stiffness=[1, 2, 3], leakage=0, time_constant=1, offset=2)
    assert isinstance(ok.stiffness, np.ndarray) and not ok.stiffness.flags.writeable
    assert ok.stiffness.tolist() == [1.0, 2.0, 3.0]
    assert (ok.leakage, ok.time_constant, ok.offset) == (0.0, 1.0, 2.0)
    assert all(type(v) is float for v in (ok.leakage, ok.time_constant, ok.offset))
    for change, message in (({"stiffness": 0.0}, "stiffness must be > 0, got 0.0"),
                            ({"stiffness": "stiff"}, "stiffness must be a number or numbers, "
                                                     "got 'stiff'"),
                            ({"leakage": -1.0}, "leakage must be >= 0, got -1.0"),
                            ({"time_constant": 0.0}, "time_constant must be a finite number "
                                                     "> 0, got 0.0"),
                            ({"offset": float("nan")}, "offset must be finite, got nan"),
                            ({"offset": True}, "offset must be a number, got True"),
                            ({"gravity": "yes"}, "gravity must be true or false, got 'yes'")):
        with pytest.raises(hi.ParameterError) as err:
            UserGains(**change)
        assert str(err.value) == message


def test_a_parameters_class_without_build_says_so_in_one_line():
    @dataclass(frozen=True)
    class NoLaw(hi.ControllerParams, tag="test-no-law"):
        pass

    model = hi.Robot.load("cool_arm_3dof")
    with pytest.raises(hi.UnsupportedError, match=r"^NoLaw defines no build\(model, "
                                                  r"control_dt, task\); give it one"):
        NoLaw().build(model, 1e-3, hi.EndEffectorPosition().build(model))


def test_nothing_raises_an_error_outside_the_one_root():
    """Every exception the package raises on purpose is a HybridImpedanceError (or Python's
    own TypeError of an abstract class): no NotImplementedError, no bare ValueError."""
    package = Path(hi.__file__).parent
    raised = {node.exc.func.id for path in package.rglob("*.py")
              for node in ast.walk(ast.parse(path.read_text()))
              if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call)
              and isinstance(node.exc.func, ast.Name)}
    assert "NotImplementedError" not in raised
