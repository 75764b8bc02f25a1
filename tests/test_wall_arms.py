"""The wall scenario fits an arm or refuses it with the reason (experiments/arms.py): the
static refusals of wall() itself, the shipped survey that `robots` and wall() read, and (slow)
a default run of every arm the survey marks "yes"."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

from hybrid_impedance.analysis.metrics import summary
from hybrid_impedance.experiments.arms import check_wall_survey, wall_arms, wall_fit
from hybrid_impedance.experiments.scenarios import wall
from hybrid_impedance.model.errors import RobotModelError
from hybrid_impedance.present.cli import main

ENGINE = "auto"
"""The compiled engine where it is installed and can run the scenario, else Python."""


def _one_line(err: pytest.ExceptionInfo) -> str:
    text = str(err.value)
    assert "\n" not in text
    return text


def test_a_payload_beyond_an_effort_limit_is_refused_before_any_run():
    with pytest.raises(RobotModelError, match=r"with the 0.5 kg payload the gravity torque at "
                       r"the start pose is 1.23x the effort limit of joint joint2 \(11.1 of 9 "
                       r"N·m\), so every step saturates: lower the payload") as err:
        wall("bravo7_gripper")
    _one_line(err)


def test_a_table_out_of_reach_is_refused_naming_the_point():
    """alex_nub_hands' default tool frame is on its torso (TorsoRightIMULink): no start pose
    brings it down to a table."""
    with pytest.raises(RobotModelError, match=r"alex_nub_hands: its tool cannot reach the table "
                       r"\(the reference circle on it, up to the wall\): the point \(0.165, "
                       r"-0.149, 0.230\) m stays 28 mm away within the joint limits") as err:
        wall("alex_nub_hands")
    _one_line(err)


def test_an_arm_whose_reference_pose_cannot_reach_climbs_to_one_that_can():
    """panda_collision's reference pose stands upright and tiago_pro's reaches far out: the
    table 3 cm below the tool is out of reach there, so wall() takes a later start pose of
    START_POSES, from which it reaches and the arm fits."""
    from hybrid_impedance.experiments.placement import check_reach, working_configuration
    from hybrid_impedance.experiments.scenarios import _circle_points, _layout
    from hybrid_impedance.model.robot import Robot

    for name in ("panda_collision", "tiago_pro"):
        robot = Robot.load(name)
        first = working_configuration(robot, min_sigma=0.1, dim=3)
        x0 = robot.ee_position(first)
        forward, _, table, face = _layout(x0, 0.05)
        with pytest.raises(RobotModelError, match=f"{name}: its tool cannot reach the table"):
            check_reach(robot, first, _circle_points(x0, 0.05, table - 0.002, forward, face),
                        "the table")
        assert not np.allclose(wall(name).q0, first) and wall_arms()[name]["position"] is None


def test_a_run_the_survey_found_unfit_is_refused_from_the_shipped_verdict():
    assert wall_arms()["panda_collision"]["pose"]["run"] is True
    with pytest.raises(RobotModelError, match=r"the wall scenario does not fit panda_collision "
                       r"with the pose task: with the default gains and the variable c_2 the "
                       r"run diverges: simulation diverged at t = 2.3220 s") as err:
        wall("example-robot-data:panda_collision", pose=True)
    _one_line(err)
    check_wall_survey("panda_collision", pose=False)      # a build reason: wall() checks it live


def test_run_wall_on_an_unfit_arm_is_one_line_and_leaves_no_folder(tmp_path, capsys):
    out = tmp_path / "new"
    assert main(["run", "wall", "--robot", "baxter", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("hybrid-impedance run: error: baxter+0.5kg: with the 0.5 kg payload "
                          "the gravity torque")
    assert "\n" not in err and not out.exists()


def test_robot_suggestions_come_only_from_arms_the_scenario_fits(capsys):
    assert main(["run", "wall", "--robot", "bravo7_gripperr"]) == 1
    err = capsys.readouterr().err
    assert "no such URDF file" in err and "bravo7" not in err.split(";")[1]
    assert main(["run", "wall", "--robot", "ur55"]) == 1
    assert "did you mean ur5?" in capsys.readouterr().err


def test_the_shipped_survey_covers_every_fixed_base_arm_of_the_installed_version():
    from importlib.metadata import version

    from hybrid_impedance.experiments.arms import WALL_ARMS_FILE, fixed_base_names

    shipped = json.loads(WALL_ARMS_FILE.read_text())
    assert shipped["example_robot_data"] == version("example-robot-data")
    assert sorted(wall_arms()) == fixed_base_names()


@pytest.mark.slow
def test_the_shipped_verdicts_equal_the_check_in_a_fresh_interpreter():
    """The cache (data/wall_arms.json) against wall_fit run afresh: an arm that fits, one
    refused for its payload, one for its joints, one by a run."""
    cases = [("ur5", True), ("bravo7_no_ee", False), ("double_pendulum", False),
             ("talos_arm", True)]
    code = ("import json, sys; from hybrid_impedance.experiments.arms import wall_fit; "
            f"print(json.dumps([wall_fit(n, p) for n, p in {cases!r}]))")
    fresh = json.loads(subprocess.run([sys.executable, "-c", code], check=True,
                                      capture_output=True, text=True).stdout)
    assert fresh == [wall_arms()[name]["pose" if pose else "position"] for name, pose in cases]
    assert fresh[0] is None and all(verdict is not None for verdict in fresh[1:])


FITS = sorted((name, task) for name, verdict in wall_arms().items()
              for task in ("position", "pose") if verdict[task] is None)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "task"), FITS)
def test_every_arm_marked_yes_runs_the_default_wall_on_its_faces(name, task):
    """Both c_2 laws: no divergence (it would raise), the table touched first and on +z, the
    wall touched on its intended face, every contact on an intended face, no saturated step."""
    for variable in (True, False):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            figures = summary(wall(name, pose=task == "pose", variable_c2=variable)
                              .run(engine=ENGINE))
        table, wall_ = figures.impacts["table"], figures.impacts["wall"]
        assert table.faces == "+z" and wall_.faces == wall_.intended_face
        assert table.first_contact_time < wall_.first_contact_time
        assert figures.contacts_on_intended_faces and figures.torque_saturated_any == 0.0
    assert wall_fit(name, task == "pose", ENGINE) is None
