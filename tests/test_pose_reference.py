"""The pose reference's angular velocity and acceleration (docs/method.md §1, "The orientation
reference"): ω_d = J_l(r_d) ṙ_d and ω̇_d against finite differences of R_d(t) = exp3(r_d(t)) on
turning references, the old rates kept where the axis is fixed, a UR5 placed exactly on a
turning reference with no velocity error, and both engines following one alike."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from engine_helpers import require_engine, turning_orientation
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import hybrid_impedance as hi
from hybrid_impedance.control.tasks import angular_rates
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.plant.sensors import SensorParams

POSE = hi.EndEffectorPose()


def _turning(theta: float, seed: int) -> hi.CosineTrajectory:
    """A pose reference whose rotation vector moves on three cosines of different frequencies
    (its axis turns), with |r_d(0)| = θ (rad)."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    amplitude, phase = 0.3 * rng.normal(size=3), rng.uniform(0, 2 * np.pi, 3)
    offset = theta * axis / np.linalg.norm(axis) - amplitude * np.cos(phase)
    return hi.CosineTrajectory(offset=(0.1, 0.2, 0.3, *offset), amplitude=(0.05, 0, 0, *amplitude),
                               angular_frequency=(1.0, 1.0, 1.0, 1.0, 1.7, 2.3),
                               phase=(0.0, 0.0, 0.0, *phase), space="ee-pose")


def _rotation(reference: hi.CosineTrajectory, t: float) -> np.ndarray:
    return pin.exp3(reference.sample(np.array([t]))[0][0, 3:])


def _omega_fd(reference: hi.CosineTrajectory, t: float, h: float = 1e-5) -> np.ndarray:
    """ω at t from R_d alone: log3(R_d(t + h) R_d(t − h)ᵀ) / 2h, rad/s."""
    return pin.log3(_rotation(reference, t + h) @ _rotation(reference, t - h).T) / (2 * h)


# |r_d| from the identity through the series' switch (1 rad) to near π
THETAS = (0.0, 1e-7, 0.3, 1.0 - 1e-9, 1.0, 1.0 + 1e-9, np.pi / 2, 2.5, 3.1)


@pytest.mark.parametrize("theta", THETAS)
def test_angular_velocity_and_acceleration_are_those_of_R_d(theta):
    """ω_d and ω̇_d at t = 0 against central differences of R_d(t) (ω̇_d: a 4th-order
    difference of those ω) for three turning references at |r_d(0)| = θ."""
    for seed in range(3):
        reference = _turning(theta, seed)
        sample = reference.sample(np.array([0.0]))
        assert np.linalg.norm(sample[0][0, 3:]) == pytest.approx(theta, abs=1e-12)
        velocity, acceleration = POSE.reference_rates(*sample)
        g = 1e-3
        omega_dot = (-_omega_fd(reference, 2 * g) + 8 * _omega_fd(reference, g)
                     - 8 * _omega_fd(reference, -g) + _omega_fd(reference, -2 * g)) / (12 * g)
        np.testing.assert_allclose(velocity[0, 3:], _omega_fd(reference, 0.0), rtol=0,
                                   atol=1e-9)
        np.testing.assert_allclose(acceleration[0, 3:], omega_dot, rtol=0, atol=1e-7)
        assert np.linalg.norm(velocity[0, 3:] - sample[1][0, 3:]) > 1e-3 or theta < 1e-6
        # the linear part is the sampled one, untouched
        assert np.array_equal(velocity[:, :3], sample[1][:, :3])
        assert np.array_equal(acceleration[:, :3], sample[2][:, :3])


@settings(max_examples=60, derandomize=True, deadline=None)
@given(arrays(np.float64, (3, 3), elements=st.floats(-1.0, 1.0)),
       st.floats(0.0, 3.0))
def test_the_frame_convention_holds_for_any_rotation_vector_and_rates(rates, theta):
    """For r(t) = r + t ṙ + t²/2 r̈ (|r| = θ ≤ 3 rad, any rates of up to 1 rad/s, rad/s²):
    Ṙ Rᵀ = [ω]× with ω the world-frame angular velocity, and ω̇ its rate, both against
    central differences of R(t)."""
    direction, r_dot, r_ddot = rates
    norm = np.linalg.norm(direction)
    r = theta * direction / norm if norm > 1e-3 else np.array([0.0, 0.0, theta])

    def rotation(t: float) -> np.ndarray:
        return pin.exp3(r + t * r_dot + 0.5 * t * t * r_ddot)

    def omega_fd(t: float, h: float = 1e-5) -> np.ndarray:
        return pin.log3(rotation(t + h) @ rotation(t - h).T) / (2 * h)

    h = 1e-5
    R_dot = (rotation(h) - rotation(-h)) / (2 * h)
    omega, omega_dot = (a[0] for a in angular_rates(r[None], r_dot[None], r_ddot[None]))
    np.testing.assert_allclose(R_dot @ rotation(0.0).T, pin.skew(omega), rtol=0, atol=1e-8)
    g = 1e-3
    fd = (-omega_fd(2 * g) + 8 * omega_fd(g) - 8 * omega_fd(-g) + omega_fd(-2 * g)) / (12 * g)
    np.testing.assert_allclose(omega_dot, fd, rtol=0, atol=1e-7)


def test_the_rates_on_a_whole_grid_are_those_of_each_sample():
    """Across |r_d| = 1 rad (the series' switch) within one grid, each row is the row's own."""
    reference = _turning(1.0, 0)
    t = np.linspace(-0.5, 0.5, 21)
    beyond = np.linalg.norm(reference.sample(t)[0][:, 3:], axis=1) >= 1.0
    assert beyond.any() and not beyond.all()
    velocity, acceleration = POSE.reference_rates(*reference.sample(t))
    for k, tk in enumerate(t):
        omega, omega_dot = angular_rates(*(a[:, 3:] for a in reference.sample(np.array([tk]))))
        np.testing.assert_allclose(velocity[k, 3:], omega[0], rtol=1e-15, atol=1e-15)
        np.testing.assert_allclose(acceleration[k, 3:], omega_dot[0], rtol=1e-15, atol=1e-15)


@pytest.mark.parametrize("theta", (0.0, 0.4, 1.0, 2.0, 3.0))
def test_about_a_fixed_axis_the_rates_are_the_rotation_vector_s(theta):
    """r_d = φ(t) u: ω_d = ṙ_d and ω̇_d = r̈_d (to rounding); a constant orientation gives
    exactly zero, as before."""
    axis = np.array([0.48, -0.6, 0.64])
    phi, phi_dot, phi_ddot = theta, 0.7, -1.3
    omega, omega_dot = angular_rates(phi * axis[None], phi_dot * axis[None],
                                     phi_ddot * axis[None])
    np.testing.assert_allclose(omega[0], phi_dot * axis, rtol=0, atol=1e-15)
    np.testing.assert_allclose(omega_dot[0], phi_ddot * axis, rtol=0, atol=1e-15)
    still = angular_rates(phi * axis[None], np.zeros((1, 3)), np.zeros((1, 3)))
    assert not np.any(still[0]) and not np.any(still[1])


@pytest.mark.parametrize("spec", (hi.EndEffectorPosition(), hi.JointPositions()),
                         ids=("position", "joints"))
def test_the_other_tasks_keep_the_sampled_rates(spec):
    x, v, a = hi.thesis_reference().sample(np.linspace(0.0, 1.0, 5))
    velocity, acceleration = spec.reference_rates(x, v, a)
    assert velocity is v and acceleration is a


def test_a_ur5_placed_on_a_turning_reference_has_no_velocity_error():
    """The UR5 at its pose-task start, exactly on the orientation of a reference turning
    about a moving axis (0.5 rad across, at 2 rad/s) and moving with the reference's own
    velocity (R_d's angular velocity): the orientation error and the whole velocity error are
    zero; with the rotation vector's rate ṙ_d as ω_d (before) the task reported 0.37 rad/s,
    81 % of |ω_d|."""
    scenario = turning_orientation(scenarios.wall("ur5", pose=True))
    robot, reference = hi.Robot.load("ur5"), scenario.reference
    q0 = np.array(scenario.q0)
    sample = reference.sample(np.array([0.0]))
    omega = _omega_fd(reference, 0.0)
    task = POSE.build(robot)
    task.update(q0, np.zeros(6))
    v = np.linalg.solve(task.terms.J, np.concatenate([sample[1][0, :3], omega]))
    task.update(q0, v)
    velocity, _ = POSE.reference_rates(*sample)
    e, e_dot = task.errors(sample[0][0], velocity[0])
    assert np.linalg.norm(e[3:]) < 1e-12
    assert np.linalg.norm(e_dot) < 1e-9
    _, rate_error = task.errors(sample[0][0], sample[1][0])
    assert np.linalg.norm(rate_error[3:]) == pytest.approx(0.8142 * np.linalg.norm(omega),
                                                           rel=1e-3)


def _orientation_rms(result: hi.SimulationResult, after: float = 1.0) -> float:
    """RMS of |log3(R R_dᵀ)| once the reference is blended in (t ≥ ``after`` s), rad."""
    error = np.linalg.norm(result.task_error[result.t >= after, 3:], axis=1)
    return float(np.sqrt(np.mean(error**2)))


def test_both_engines_follow_a_turning_orientation_alike_and_closely():
    """A 2 s free-motion run of the UR5 pose task on the turning reference: the compiled loop
    reads the same converted reference rows as the Python one and runs the same loop; the
    orientation error after the blend is 0.11 mrad RMS (6.5 mrad with ṙ_d as ω_d)."""
    require_engine()
    scenario = turning_orientation(scenarios.wall("ur5", pose=True, duration=2.0)).replace(
        obstacles=(), sensors=SensorParams(position_noise=0.0, velocity_time_constant=0.005))
    fast, python = scenario.run(engine="compiled"), scenario.run(engine="python")
    np.testing.assert_allclose(fast.q, python.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.task_error, python.task_error, rtol=0, atol=1e-9)
    assert _orientation_rms(python) < 1e-3
