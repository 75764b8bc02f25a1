"""Penalty contact (3.95): sign convention of docs/method.md §1."""

import numpy as np
import pytest

from hybrid_impedance import BoxObstacle, ContactModel, ParameterError
from hybrid_impedance.experiments.scenarios import thesis_obstacles


@pytest.fixture
def contact():
    return ContactModel(thesis_obstacles())


def _force(contact, x, xdot=(0, 0, 0)):
    return contact.force(np.array(x, float), np.array(xdot, float), np.zeros(3)).copy()


def test_zero_force_off_the_obstacles(contact):
    for x in ([0, 0, 0.56], [0.3, 0.3, 0.34], [0.16, 0.1, 0.34], [0.1, 0.1, 0.37]):
        np.testing.assert_array_equal(_force(contact, x), 0.0)
    assert list(contact.faces) == [-1, -1]


def test_surface_force_is_ke_times_depth_downwards_on_the_environment(contact):
    F = _force(contact, [0.25, 0.2, 0.329])
    np.testing.assert_allclose(F, [0, 0, 10_000 * (0.329 - 0.33)])     # (3.95): K_e (z − z_e)
    assert F[2] < 0 and contact.faces[0] == 5                         # pushed on its +z face


def test_wall_force_is_along_minus_x_on_the_environment(contact):
    F = _force(contact, [0.14, 0.1, 0.34])
    np.testing.assert_allclose(F, [2_000 * (0.14 - 0.15), 0, 0])
    assert contact.faces[1] == 1                                       # its +x face


def test_forces_add_in_the_corner(contact):
    F = _force(contact, [0.145, 0.1, 0.3295])
    np.testing.assert_allclose(F, [2_000 * -0.005, 0, 10_000 * -0.0005])


def test_damping_resists_penetration_and_never_pulls():
    box = ContactModel([BoxObstacle("s", (0, 0, -0.5), (1, 1, 0.5), 1000.0, damping=50.0)])
    F_in = box.force(np.array([0, 0, -0.01]), np.array([0, 0, -0.2]), np.zeros(3)).copy()
    np.testing.assert_allclose(F_in, [0, 0, -(1000 * 0.01 + 50 * 0.2)])
    F_out = box.force(np.array([0, 0, -0.01]), np.array([0, 0, 1.0]), np.zeros(3)).copy()
    np.testing.assert_array_equal(F_out, 0.0)       # 10 N spring − 50 N damping: no pull


def test_bad_obstacle_is_named():
    with pytest.raises(ParameterError, match="obstacle 'w': half_extents must be > 0"):
        BoxObstacle("w", (0, 0, 0), (0.1, 0, 0.1), 100.0)
    with pytest.raises(ParameterError, match="obstacle 'w' stiffness"):
        BoxObstacle("w", (0, 0, 0), (0.1, 0.1, 0.1), -100.0)
