"""Bring your own robot: example-robot-data arms, the wall scenario, redundancy, orientation,
torque limits and clear errors for bad models."""

import dataclasses
import textwrap

import numpy as np
import pytest

from hybrid_impedance import (
    ABSMCPID,
    EndEffectorPose,
    Measurement,
    Reference,
    Robot,
    RobotModelError,
    RobotTerms,
    Scenario,
    UnknownFrameError,
    URDFError,
)
from hybrid_impedance.analysis import metrics
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.trajectory import CosineTrajectory


@pytest.fixture(scope="module")
def wall_runs():
    return {name: scenarios.wall(name, duration=3.0).run() for name in ("panda", "ur5")}


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_wall_scenario_bounded_contact_and_tracking(wall_runs, name):
    r = wall_runs[name]
    peak = metrics.peak_force(r.force)
    assert 2 < peak[2] < 100 and 2 < max(peak[:2]) < 60          # N: it touches both
    scenario = Scenario.from_dict(r.metadata["scenario"])
    lateral = int(np.flatnonzero(np.asarray(scenario.controller.variable_c2.selection))[0])
    late = r.t > 2.0
    assert np.sqrt(np.mean(r.task_error[late, lateral] ** 2)) < 2e-3   # m, free axis
    assert set(np.unique(r.contact_face[:, 0])) == {-1, 5}       # table: from above
    assert np.unique(r.contact_face[:, 1]).size == 2             # wall: one face only


def test_panda_posture_is_held_in_the_null_space(wall_runs):
    r = wall_runs["panda"]
    robot, terms = Robot.load("panda"), RobotTerms.zeros(7)
    J = robot.evaluate(r.q[-1], r.v[-1], terms).J
    null = np.eye(7) - np.linalg.pinv(J) @ J
    assert np.linalg.norm(null @ (r.q[-1] - r.q[0])) < 0.4       # rad
    assert np.abs(r.v).max() < 5.0                               # no self-motion runaway


def test_null_space_torque_does_not_accelerate_the_task():
    robot = Robot.load("panda")
    ctrl = ABSMCPID(robot, scenarios.wall("panda").controller, 1e-3)
    q = robot.reference_q + 0.1
    ctrl.task.update(q, np.zeros(7))
    tau = ctrl.task.null_space_torque(np.arange(7.0))
    acceleration = robot.forward_dynamics(q, np.zeros(7), robot.gravity(q) + tau)
    J = ctrl.task.space.J
    np.testing.assert_allclose(J @ acceleration, 0, atol=1e-8)    # J q̈ = 0 at rest
    assert np.linalg.norm(tau) > 1.0


@pytest.mark.parametrize("name", ["kinova", "z1", "xarm7", "ur3_gripper"])
def test_other_arms_run_the_wall_scenario(name):
    r = scenarios.wall(name, duration=1.5).run()
    assert np.all(np.isfinite(r.q)) and np.abs(r.v).max() < 10


def test_continuous_joints_stay_on_their_manifold():
    r = scenarios.wall("kinova", duration=0.5).run()         # 6 joints, nq = 9
    assert r.q.shape[1] == 9 and r.v.shape[1] == 6
    robot = Robot.load("kinova")
    for j in robot.model.joints[1:]:
        if j.nq == 2:
            cos_sin = r.q[:, j.idx_q:j.idx_q + 2]
            np.testing.assert_allclose(np.hypot(*cos_sin.T), 1.0, atol=1e-9)


def test_pose_task_orientation_error_converges_in_free_motion():
    base = scenarios.wall("ur5", duration=3.0)
    robot = Robot.load("ur5")
    q0 = np.array(base.q0)
    import pinocchio as pin

    R0 = robot.evaluate(q0, np.zeros(6), RobotTerms.zeros(6, 6)).rotation
    target = pin.log3(R0 @ pin.exp3(np.array([0.0, 0.0, 0.2])))   # turn 0.2 rad
    x0 = robot.ee_position(q0)
    reference = CosineTrajectory(offset=(*x0, *target), amplitude=(0.0,) * 6, space="ee-pose")
    params = dataclasses.replace(base.controller, c1=20.0, c2_bar=20.0,
                                 impedance_inertia=1.0, variable_c2=None)
    r = base.replace(obstacles=(), reference=reference, controller=params,
                     task=EndEffectorPose(), blend_duration=0.0).run()
    ctrl = ABSMCPID(robot, params, 1e-3, EndEffectorPose().build(robot))
    errors = []
    for k in range(len(r) - 500, len(r), 10):                # the last 0.5 s
        ctrl.task.update(r.q[k], r.v[k])
        errors.append(ctrl.task.errors(np.array(reference.offset), np.zeros(6))[0])
        np.testing.assert_allclose(r.task_error[k], errors[-1], atol=1e-12)   # the logged one
    errors = np.abs(errors).mean(axis=0)
    assert np.linalg.norm(errors[3:]) < 5e-3                 # rad, from 0.2 rad at t = 0
    assert np.linalg.norm(errors[:3]) < 8e-3                 # m


def test_torque_saturation_is_applied_and_visible():
    sc = scenarios.wall("ur5", duration=0.3)
    sim, q0 = sc.build()
    sim.torque_limit = np.full(6, 0.5)
    r = sim.run(q0)
    assert np.abs(r.tau_applied).max() <= 0.5 + 1e-12
    assert np.abs(r.tau).max() > 0.5                         # the command asked for more


# ---------------------------------------------------------------- bad models
GOOD_LINK = """<link name="{name}"><inertial><mass value="{mass}"/>
  <inertia ixx="{i}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{izz}"/></inertial>{visual}</link>"""


def _urdf(tmp_path, *, mass=1.0, i=0.01, izz=0.01, visual="", joint_type="revolute"):
    body = textwrap.dedent(f"""<?xml version="1.0"?>
    <robot name="bad">
      <link name="base"/>
      {GOOD_LINK.format(name="l1", mass=mass, i=i, izz=izz, visual=visual)}
      <joint name="j1" type="{joint_type}"><parent link="base"/><child link="l1"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
    </robot>""")
    path = tmp_path / "bad.urdf"
    path.write_text(body)
    return path


def test_malformed_xml_names_the_file(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(RobotModelError, match="broken.urdf: not a valid URDF"):
        Robot.from_urdf(path)


def test_missing_mesh_names_the_link_and_the_fix(tmp_path):
    visual = '<visual><geometry><mesh filename="package://nowhere/arm.stl"/></geometry></visual>'
    with pytest.raises(RobotModelError, match="link 'l1' visual mesh .*nowhere/arm.stl.* not "
                                              "found; pass the folder"):
        Robot.from_urdf(_urdf(tmp_path, visual=visual))


@pytest.mark.parametrize("mass", [0.0, -1.0])
def test_non_positive_mass_names_the_link(tmp_path, mass):
    with pytest.raises(RobotModelError, match=f"link 'l1' has mass {mass}"):
        Robot.from_urdf(_urdf(tmp_path, mass=mass))


def test_frame_only_links_are_accepted_and_massless_joints_refused(tmp_path):
    by_path = Robot.from_urdf(_ur5_urdf(), ee_frame="tool0")
    # its base, ee_link and tool0 links have mass 0 and inertia 0: frames only
    assert by_path.nv == Robot.load("ur5").nv == 6
    with pytest.raises(RobotModelError, match=r"joint\(s\) \['j1'\] move no mass"):
        Robot.from_urdf(_urdf(tmp_path, mass=0.0, i=0.0, izz=0.0))


def _ur5_urdf():
    from example_robot_data.robots_loader import ROBOTS

    return ROBOTS["ur5"]().df_path


@pytest.mark.parametrize("i, izz", [(-0.01, 0.01), (0.01, 0.05)])
def test_bad_inertia_names_the_link(tmp_path, i, izz):
    with pytest.raises(RobotModelError, match="link 'l1' has an inertia with principal moments"):
        Robot.from_urdf(_urdf(tmp_path, i=i, izz=izz))


def test_floating_base_is_refused(tmp_path):
    with pytest.raises(RobotModelError, match="free-floating or mobile base"):
        Robot.from_urdf(_urdf(tmp_path, joint_type="floating"), ee_frame="l1")
    with pytest.raises(RobotModelError, match="loads 'solo12' with a free-floating base"):
        Robot.load("solo12")


def test_unknown_ee_frame_lists_the_frames():
    with pytest.raises(UnknownFrameError, match="'gripper' is not in panda; pass one of: .*"
                                                "panda_hand_tcp"):
        Robot.load("panda", ee_frame="gripper")


def test_unknown_locked_joint_lists_the_joints():
    with pytest.raises(RobotModelError, match="cannot lock \\['thumb'\\].*panda_joint1"):
        Robot.load("panda", locked_joints=["thumb"])


def test_fingers_are_locked_by_default():
    panda = Robot.load("panda")
    assert panda.nv == 7 and panda.ee_frame == "panda_hand_tcp"
    assert Robot.load("panda", locked_joints=["panda_finger_joint2"]).nv == 8
    with pytest.raises(URDFError, match="joint 'panda_finger_joint2' has <mimic"):
        Robot.load("panda", locked_joints=())            # it would move on its own


def test_measurement_with_wrong_posture_size_is_not_silently_used():
    robot = Robot.load("ur5")
    params = dataclasses.replace(scenarios.wall("ur5").controller, posture=(0.0,) * 6)
    ctrl = ABSMCPID(robot, params, 1e-3)
    out = ctrl.step(Measurement(0.0, robot.reference_q + 0.3, np.zeros(6), np.zeros(3)),
                    Reference(np.zeros(3), np.zeros(3), np.zeros(3)))
    assert np.all(np.isfinite(out.tau))


def test_a_reference_posture_outside_the_limits_is_turned_into_them_not_moved():
    """example-robot-data's Kinova reference has joint 4 at −π/2 against limits of [0.33, 5.95]
    rad: the start turns it by 2π (the same pose), so its wall scenario no longer warns."""
    import warnings

    from hybrid_impedance import Robot
    from hybrid_impedance.experiments import scenarios
    from hybrid_impedance.experiments.placement import within_turns

    arm = Robot.load("kinova")
    q = within_turns(arm, arm.reference_q)
    model = arm.model
    assert ((model.lowerPositionLimit <= q) & (q <= model.upperPositionLimit)).all()
    np.testing.assert_allclose(q - arm.reference_q, [0, 0, 0, 2 * np.pi, 0, 0, 0, 0, 0],
                               atol=1e-12)
    np.testing.assert_allclose(arm.ee_position(q), arm.ee_position(arm.reference_q), atol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scenarios.wall("kinova", duration=0.01).run()
