"""Robot loading, kinematics and dynamics of the COOL-arm reconstruction."""

import numpy as np
import pytest

from hybrid_impedance import ParameterError, Robot, RobotModelError, RobotTerms, UnknownFrameError

G0 = 9.81


@pytest.fixture(scope="module")
def arm() -> Robot:
    return Robot.load("cool_arm_3dof")


def test_ee_at_zero_is_thesis_start(arm):
    np.testing.assert_allclose(arm.ee_position(np.zeros(3)), [0.0, 0.0, 0.56], atol=1e-6)


def test_jacobian_and_its_derivative_match_finite_differences(arm):
    rng = np.random.default_rng(3)
    q, v = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    terms = arm.evaluate(q, v, RobotTerms.zeros(3))
    eps = 1e-7
    J_fd = np.column_stack([(arm.ee_position(q + eps * e) - arm.ee_position(q - eps * e))
                            / (2 * eps) for e in np.eye(3)])
    np.testing.assert_allclose(terms.J, J_fd, atol=1e-7)
    J_of = lambda qq: arm.evaluate(qq, v, RobotTerms.zeros(3)).J.copy()  # noqa: E731
    dJ_fd = (J_of(q + eps * v) - J_of(q - eps * v)) / (2 * eps)
    np.testing.assert_allclose(terms.dJ, dJ_fd, atol=1e-6)
    np.testing.assert_allclose(terms.xdot, terms.J @ v)


def test_payload_adds_its_gravity_share(arm):
    q = np.array([0.4, 0.7, -0.9])
    plant = arm.with_payload(0.5)
    terms = arm.evaluate(q, np.zeros(3), RobotTerms.zeros(3))
    # a point mass m at the end effector needs τ = Jᵀ (0, 0, m g) more to be held
    np.testing.assert_allclose(plant.gravity(q) - arm.gravity(q),
                               terms.J.T @ [0.0, 0.0, 0.5 * G0], atol=1e-9)
    assert plant.model.inertias[3].mass == pytest.approx(arm.model.inertias[3].mass + 0.5)


def test_masses_follow_the_cool5000_grouping(arm):
    masses = [arm.model.inertias[j].mass for j in range(1, 4)]
    np.testing.assert_allclose(masses, [0.72, 1.62 + 0.34 + 0.81, 0.26 + 0.81 + 0.07])


def test_holding_torque_is_gravity(arm):
    q = np.array([0.2, 0.9, -1.2])
    np.testing.assert_allclose(arm.forward_dynamics(q, np.zeros(3), arm.gravity(q)), 0,
                               atol=1e-9)


def test_missing_urdf_names_the_path(tmp_path):
    with pytest.raises(RobotModelError, match="URDF file not found: .*nope.urdf"):
        Robot.from_urdf(tmp_path / "nope.urdf")


def test_unknown_frame_lists_the_frames():
    with pytest.raises(UnknownFrameError, match="'tool' is not in .*pass one of: .*forearm.*ee"):
        Robot.load("cool_arm_3dof", ee_frame="tool")


def test_unknown_robot_name_is_refused():
    with pytest.raises(RobotModelError, match="not an example-robot-data robot"):
        Robot.load("no_such_robot")


def test_payload_must_be_positive(arm):
    with pytest.raises(ParameterError, match="payload mass must be a finite number > 0"):
        arm.with_payload(-0.5)


@pytest.mark.parametrize("name", ["panda", "ur5", "talos_arm", "z1"])
def test_example_robot_data_model_is_the_loaders_without_the_meshes(name):
    """Robot.load builds the model example-robot-data's loader builds (same URDF, reference
    posture and rotor parameters: talos_arm has them) without its geometry models, so a run
    is the same."""
    from example_robot_data.robots_loader import ROBOTS

    from hybrid_impedance.model.robot import _example_robot_data_model

    model, q0 = _example_robot_data_model(name)
    wrapper = ROBOTS[name]().robot
    reference = wrapper.model
    np.testing.assert_array_equal(q0, wrapper.q0)
    assert [f.name for f in model.frames] == [f.name for f in reference.frames]
    for ours, theirs in zip(model.inertias, reference.inertias, strict=True):
        np.testing.assert_array_equal(ours.toDynamicParameters(), theirs.toDynamicParameters())
    for ours, theirs in zip(model.jointPlacements, reference.jointPlacements, strict=True):
        np.testing.assert_array_equal(ours.homogeneous, theirs.homogeneous)
    for field in ("rotorInertia", "rotorGearRatio", "effortLimit", "velocityLimit", "damping",
                  "friction", "lowerPositionLimit", "upperPositionLimit"):
        np.testing.assert_array_equal(getattr(model, field), getattr(reference, field), field)
