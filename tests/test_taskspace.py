"""Task-space dynamics of docs/method.md §1."""

import numpy as np
import pytest

from hybrid_impedance import (
    Robot,
    RobotTerms,
    SingularityRobustDamping,
    TaskSpace,
    thesis_reference,
)


@pytest.fixture(scope="module")
def arm() -> Robot:
    return Robot.load("cool_arm_3dof")


def _space(arm, q, v, damping=None):
    terms = arm.evaluate(q, v, RobotTerms.zeros(3))
    return terms, TaskSpace(3, 3, damping).update(terms)


Q = np.array([0.7, 0.9, -1.3])      # well-conditioned, elbow down
V = np.array([0.4, -0.6, 0.9])


def test_mt_is_spd_and_exact_away_from_singularities(arm):
    terms, space = _space(arm, Q, V)
    assert space.damping == 0.0
    np.testing.assert_allclose(space.M_T, space.M_T.T, atol=1e-12)
    assert np.linalg.eigvalsh(space.M_T)[0] > 0
    exact = np.linalg.inv(terms.J @ np.linalg.solve(terms.M, terms.J.T))
    np.testing.assert_allclose(space.M_T, exact, rtol=1e-10)


def test_mt_dot_minus_2ct_is_skew_symmetric(arm):
    _, space = _space(arm, Q, V)
    eps = 1e-6
    M_plus = _space(arm, Q + eps * V, V)[1].M_T.copy()
    M_minus = _space(arm, Q - eps * V, V)[1].M_T.copy()
    N = (M_plus - M_minus) / (2 * eps) - 2 * space.C_T
    np.testing.assert_allclose(N + N.T, 0, atol=1e-6 * np.abs(N).max())
    assert np.abs(N).max() > 1e-3      # not trivially zero


def test_gravity_force_holds_the_arm(arm):
    terms, space = _space(arm, Q, np.zeros(3))
    # the task force G_T mapped back with Jᵀ is the joint gravity torque that holds the arm
    np.testing.assert_allclose(space.joint_torque(space.G_T), terms.G, atol=1e-10)
    np.testing.assert_allclose(arm.forward_dynamics(Q, np.zeros(3),
                                                    space.joint_torque(space.G_T)), 0, atol=1e-8)


def test_force_torque_round_trip(arm):
    _, space = _space(arm, Q, V)
    F = np.array([3.0, -2.0, 5.0])
    np.testing.assert_allclose(space.task_force(space.joint_torque(F)), F, atol=1e-10)


def test_damping_is_zero_along_the_thesis_reference_on_both_branches(arm):
    """The error accepted in M_T along the thesis reference is zero: the damping threshold lies
    below the smallest σ_min(J) met there (0.07 m at the far end of the path, in contact)."""
    law = SingularityRobustDamping()
    t = np.linspace(0, 2 * np.pi, 50)
    x_d = thesis_reference().sample(t)[0]
    for z in (0.30, 0.33):
        for branch in (1.0, -1.0):
            for x in x_d:
                q = _inverse_kinematics(np.array([x[0], x[1], z]), branch)
                J = arm.evaluate(q, np.zeros(3), RobotTerms.zeros(3)).J
                sigma = np.linalg.svd(J, compute_uv=False).min()
                assert sigma > law.threshold and law(sigma) == 0.0


def test_damping_bounds_the_pseudo_inverse_at_the_start_pose(arm):
    law = SingularityRobustDamping()
    _, space = _space(arm, np.array([0.0, 1e-4, -1e-4]), np.zeros(3), law)
    assert space.damping == pytest.approx(law.max_damping, rel=1e-3)
    assert np.linalg.norm(space.Jinv_T, 2) <= 1 / (2 * np.sqrt(space.damping)) + 1e-9


def test_a_little_damping_already_biases_mt(arm):
    """Why the damping is zero where J is well conditioned: a constant λ = 1e-4 m² moves M_T by
    percents at the pose used above."""
    terms, exact = _space(arm, Q, V)
    _, damped = _space(arm, Q, V, SingularityRobustDamping(threshold=10.0, max_damping=1e-4))
    rel = np.linalg.norm(damped.M_T - exact.M_T) / np.linalg.norm(exact.M_T)
    assert 1e-3 < rel < 0.2


def _inverse_kinematics(x, branch):
    L = 0.28
    r, z = np.hypot(x[0], x[1]), x[2]
    q3 = branch * np.arccos((r * r + z * z - 2 * L * L) / (2 * L * L))
    q2 = np.arctan2(r, z) - np.arctan2(L * np.sin(q3), L + L * np.cos(q3))
    return np.array([np.arctan2(x[1], x[0]), q2, q3])


def test_inverse_kinematics_helper(arm):
    x = np.array([0.25, 0.2, 0.33])
    for branch in (1.0, -1.0):
        np.testing.assert_allclose(arm.ee_position(_inverse_kinematics(x, branch)), x, atol=1e-12)
