"""A scenario is data: its reference is any registered trajectory (a user's own too), saved with
its type tag and rebuilt in a fresh interpreter; a reference in other coordinates than the
task's is refused; and the scenario module imports no engine."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import hybrid_impedance as hi
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.sweep import Study, Sweep, run_study

USER_MODULE = textwrap.dedent('''
    """A user's own reference: a straight line at a constant rate from a start point."""
    from dataclasses import dataclass

    import numpy as np

    import hybrid_impedance as hi


    @dataclass(frozen=True)
    class Ramp(hi.TrajectorySpec, tag="test-ramp"):
        start: tuple[float, ...]
        rate: tuple[float, ...]                                   # m/s

        def sample(self, t):
            t = np.asarray(t, dtype=float)[:, None]
            rate = np.array(self.rate)
            return np.array(self.start) + rate * t, rate + 0.0 * t, 0.0 * t * rate
''')

WRITE = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[1])
    from user_ramp import Ramp
    from hybrid_impedance.experiments import scenarios

    scenario = scenarios.thesis(blend=0.2, duration=0.3).replace(
        reference=Ramp((0.2, 0.2, 0.3), (0.05, 0.0, -0.02)))
    print(scenario.run().save(sys.argv[2]))
""")

REBUILD = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[1])
    import numpy as np
    import hybrid_impedance as hi
    import user_ramp                                 # a user's class registers on import

    saved = hi.SimulationResult.load(sys.argv[2])
    scenario = hi.Scenario.from_dict(saved.metadata["scenario"])
    again = scenario.run()
    print(type(scenario.reference).__name__, saved.metadata["scenario"]["reference"]["type"],
          np.array_equal(saved.tau, again.tau), np.array_equal(saved.task_reference,
                                                               again.task_reference))
""")


def _python(script: str, *args: str) -> str:
    done = subprocess.run([sys.executable, "-c", script, *args], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr.strip().splitlines()[-1:]
    return done.stdout.strip()


def test_a_user_trajectory_saves_and_rebuilds_bit_for_bit_in_a_fresh_interpreter(
        tmp_path: Path) -> None:
    (tmp_path / "user_ramp.py").write_text(USER_MODULE)
    path = _python(WRITE, str(tmp_path), str(tmp_path / "ramp.npz"))
    assert _python(REBUILD, str(tmp_path), path).split() == ["Ramp", "test-ramp", "True",
                                                             "True"]


def test_a_user_trajectory_runs_in_a_two_point_sweep(tmp_path: Path) -> None:
    sys.path.insert(0, str(tmp_path))
    (tmp_path / "user_ramp_sweep.py").write_text(USER_MODULE.replace("test-ramp",
                                                                     "test-ramp-sweep"))
    try:
        from user_ramp_sweep import Ramp
    finally:
        sys.path.remove(str(tmp_path))
    base = scenarios.thesis(blend=0.2, duration=0.2).replace(
        obstacles=(), reference=Ramp((0.2, 0.2, 0.4), (0.0, 0.0, 0.0)))
    study = Study(base=base, sweeps=(Sweep("rate", grid={"reference.rate[0]": [0.0, 0.1]}),))
    with ThreadPoolExecutor(1) as pool:
        outcome = run_study(study, tmp_path / "sweep", executor=pool)
    table = outcome.table.set_index("reference.rate[0]")
    assert list(table["status"]) == ["ok", "ok"]
    assert table.loc[0.1, "torque_rms_j1"] != table.loc[0.0, "torque_rms_j1"]


@pytest.mark.parametrize(("change", "message"), [
    ({"task": hi.JointPositions()},                     # metres read as radians, 3 == n here
     "the reference is in 'ee-position' coordinates but the task is 'joints'; give a "
     "reference of the task's coordinates (space='joints'), or the task 'ee-position'"),
    ({"task": hi.EndEffectorPose()},
     "the reference is in 'ee-position' coordinates but the task is 'ee-pose'"),
])
def test_a_reference_in_other_coordinates_than_the_task_is_refused(change, message):
    with pytest.raises(hi.ReferenceSpaceError) as err:
        scenarios.thesis(duration=0.05).replace(**change)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_a_reference_with_another_joint_count_than_the_arm_is_refused():
    joints = scenarios.thesis(duration=0.05).replace(
        task=hi.JointPositions(), obstacles=(),
        reference=hi.CosineTrajectory((0.1, 0.2), (0.0, 0.0), space="joints"))
    with pytest.raises(hi.ReferenceSpaceError, match=r"^the reference has 2 coordinates but "
                                                     r"the task 'joints' of cool_arm_3dof has "
                                                     r"3 \(q1, q2, q3\); give a reference of 3 "
                                                     r"coordinates$"):
        joints.build()


def test_a_reference_that_is_not_a_registered_trajectory_is_refused():
    class Unregistered:
        space = "ee-position"

        def sample(self, t):
            return np.zeros((len(t), 3)), np.zeros((len(t), 3)), np.zeros((len(t), 3))

    with pytest.raises(hi.ParameterError, match="reference must be a registered trajectory"):
        scenarios.thesis(duration=0.05).replace(reference=Unregistered())



def test_one_step_and_integrator_for_every_plant_and_ours_refuses_mujocos_own():
    scenario = scenarios.thesis(duration=0.05)
    assert {"physics_dt", "integrator"} <= set(scenario.to_dict()["simulation"])
    assert not {"physics_dt", "integrator"} & set(scenario.to_dict()["mujoco"])
    implicit = scenario.replace(simulation=dataclasses.replace(scenario.simulation,
                                                               integrator="implicit"))
    with pytest.raises(hi.ParameterError, match=r"^integrator 'implicit' is MuJoCo's; our plant "
                                                r"integrates with 'semi-implicit-euler' or "
                                                r"'rk4': run with engine='mujoco' or choose one "
                                                r"of those$"):
        implicit.run()


@pytest.mark.parametrize("name, where", [
    ("duration", r"it is simulation\.duration: scenario\.replace\(simulation=dataclasses\."
                 r"replace\(scenario\.simulation, duration=\.\.\.\)\); or scenario\.with_"),
    ("c1", r"it is controller\.c1: "),
    ("stiff", r"the fields are blend_duration, controller, "),
])
def test_replace_with_a_field_of_a_section_names_the_section(name, where):
    """``replace(duration=3.0)`` was a TypeError; a field that lives in a section is named
    with its section, one that is nowhere lists the scenario's fields."""
    with pytest.raises(hi.ParameterError, match=rf"^Scenario has no field '{name}'; {where}"):
        scenarios.thesis().replace(**{name: 3.0})
    again = scenarios.thesis().with_duration(3.0).replace(payload_mass=1.0)
    assert (again.simulation.duration, again.payload_mass) == (3.0, 1.0)
