"""Redundant arms (n > p): one generalised inverse, the dynamically consistent J̄, defines the
task force, M_T, C_T, G_T, the null-space coupling μ_N and the projector Nᵀ = I − Jᵀ J̄ᵀ
(docs/method.md §1, "Redundant arms"), so gravity is applied exactly once and a null-space
torque never moves the end effector."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from hybrid_impedance import (
    EndEffectorPose,
    EndEffectorPosition,
    Impedance,
    Measurement,
    Reference,
    Robot,
    RobotTerms,
)
from hybrid_impedance.control.baselines.cartesian_impedance import CartesianImpedanceParams
from hybrid_impedance.control.baselines.operational_space import OperationalSpaceParams
from hybrid_impedance.control.taskspace import SingularityRobustDamping, TaskSpace
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.trajectory import CosineTrajectory
from hybrid_impedance.plant.sensors import SensorParams

REDUNDANT_ARMS = ("panda", "ur3", "ur3_gripper", "ur3_limited", "ur5", "ur5_gripper",
                  "ur5_limited", "ur10", "ur10_limited", "kinova", "z1", "xarm7",
                  "bravo7_gripper", "bravo7_no_ee", "talos_arm", "baxter")
"""Every example-robot-data arm that loads and has more joints than the 3-D task (16)."""

IMPEDANCE = Impedance(inertia=0.2, damping=(10.0, 16.0, 8.0), stiffness=(120.0, 320.0, 80.0))


@pytest.fixture(scope="module")
def robots() -> dict[str, Robot]:
    return {name: Robot.load(name) for name in REDUNDANT_ARMS}


@pytest.fixture(scope="module")
def controllers() -> dict[int, dict]:
    """Every shipped end-effector controller, with its default posture behaviour, for p = 3
    and p = 6 (the wall scenario's ABSMC-PID gains)."""
    impedance = Impedance(0.2, 10.0, 100.0)
    baselines = {"cartesian-impedance": CartesianImpedanceParams(impedance=impedance),
                 "operational-space": OperationalSpaceParams(impedance=impedance)}
    return {3: {"absmc-pid": scenarios.wall("panda").controller, **baselines},
            6: {"absmc-pid": scenarios.wall("panda", pose=True).controller, **baselines}}


@pytest.mark.parametrize("name", REDUNDANT_ARMS)
def test_at_rest_on_the_reference_every_controller_applies_exactly_gravity(robots, controllers,
                                                                         name):
    """Zero error, velocity, force and integral states: τ = G(q) to 1e-9 N·m, at 20 random
    configurations, damped pseudo-inverse or not, for the 3-D task and (n > 6) the pose."""
    robot = robots[name]
    rng = np.random.default_rng(7)
    specs = [EndEffectorPosition()] + ([EndEffectorPose()] if robot.nv > 6 else [])
    for spec in specs:
        for label, params in controllers[len(spec.axis_names(robot))].items():
            for _ in range(20):
                q = robot.integrate(robot.neutral(), rng.uniform(-np.pi, np.pi, robot.nv))
                task = spec.build(robot)
                controller = params.build(robot, 1e-3, task)
                task.update(q, np.zeros(robot.nv))
                zero = np.zeros(task.dim)
                out = controller.step(Measurement(0.0, q, np.zeros(robot.nv), np.zeros(3)),
                                      Reference(task.x.copy(), zero, zero))
                np.testing.assert_allclose(out.tau, robot.gravity(q), rtol=0, atol=1e-9,
                                           err_msg=f"{name} {label} {type(spec).__name__}")


def _split(robot: Robot, q: np.ndarray, v: np.ndarray, damping: SingularityRobustDamping):
    terms = robot.evaluate(q, v, RobotTerms.zeros(robot.nv, 3))
    return terms, TaskSpace(robot.nv, 3, damping).update(terms, v)


@pytest.mark.parametrize("max_damping", [0.0, 1e-3])
def test_gravity_enters_once_and_the_projector_leaks_lambda_lambda(robots, max_damping):
    """Jᵀ G_T + Nᵀ G = G for any λ; J M⁻¹ Nᵀ = λ Λ J M⁻¹ (zero without damping); the task
    force is J̄ᵀ τ and M_T = (J M⁻¹ Jᵀ + λ I)⁻¹."""
    robot = robots["panda"]
    law = SingularityRobustDamping(threshold=10.0 if max_damping else 1e-9,
                                   max_damping=max_damping or 1e-3)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = robot.integrate(robot.neutral(), rng.uniform(-2, 2, 7))
        terms, space = _split(robot, q, np.zeros(7), law)
        lam = space.damping
        assert (lam > 0) == bool(max_damping)
        G, J, M = terms.G, terms.J, terms.M
        np.testing.assert_allclose(J.T @ space.G_T + space.null_space_torque(G), G,
                                   rtol=0, atol=1e-12)
        Minv = np.linalg.inv(M)
        Lambda = np.linalg.inv(J @ Minv @ J.T + lam * np.eye(3))
        np.testing.assert_allclose(space.M_T, Lambda, rtol=1e-10, atol=1e-12)
        for tau0 in np.eye(7):
            leak = J @ Minv @ space.null_space_torque(tau0)
            np.testing.assert_allclose(leak, lam * Lambda @ J @ Minv @ tau0, rtol=0,
                                       atol=1e-9)
        np.testing.assert_allclose(space.task_force(np.arange(7.0)),
                                   Lambda @ J @ Minv @ np.arange(7.0), rtol=1e-10, atol=1e-10)


def test_the_task_model_is_exact_on_a_redundant_arm(robots):
    """With τ = Jᵀ F + Nᵀ τ_0 and no damping, Pinocchio's forward dynamics give
    M_T ẍ + C_T ẋ + μ_N + G_T = F, whatever τ_0 and the null-space velocity."""
    robot = robots["panda"]
    rng = np.random.default_rng(11)
    for _ in range(10):
        q = robot.integrate(robot.neutral(), rng.uniform(-2, 2, 7))
        v = rng.uniform(-1, 1, 7)
        terms, space = _split(robot, q, v, SingularityRobustDamping(threshold=1e-6))
        assert space.damping == 0.0
        F, tau0 = rng.normal(size=3), rng.normal(size=7)
        tau = terms.J.T @ F + space.null_space_torque(tau0)
        a = pin.aba(robot.model, robot.data, q, v, tau)           # no friction: the model
        xddot = terms.J @ a + terms.dJ @ v
        lhs = space.M_T @ xddot + space.C_T @ terms.xdot + space.coupling + space.G_T
        np.testing.assert_allclose(lhs, F, rtol=0, atol=1e-9)


def test_a_square_task_keeps_the_pseudo_inverse_formulas():
    """n = p: M_T = J⁻ᵀ M J⁺, G_T = J⁻ᵀ G, no coupling and no null space, as before."""
    robot = Robot.load("cool_arm_3dof")
    q, v = np.array([0.3, 0.6, -0.9]), np.array([0.2, -0.1, 0.3])
    terms, space = _split(robot, q, v, SingularityRobustDamping())
    Jp = np.linalg.pinv(terms.J)
    np.testing.assert_allclose(space.M_T, Jp.T @ terms.M @ Jp, rtol=1e-12)
    np.testing.assert_allclose(space.G_T, Jp.T @ terms.G, rtol=1e-12)
    assert not space.coupling.any() and not space.null_space_torque(np.ones(3)).any()


def _still(robot: str, **controller) -> tuple:
    """The wall scenario's controller holding x(q_0): no obstacles, noise or payload, 3 s."""
    base = scenarios.wall(robot)
    arm = Robot.load(robot, base.ee_frame, base.locked_joints)
    x0 = tuple(arm.ee_position(np.array(base.q0)))
    params = dataclasses.replace(base.controller, **controller)
    scenario = base.replace(
        reference=CosineTrajectory(x0, (0.0, 0.0, 0.0), 1.0, (0.0, 0.0, 0.0)), obstacles=(),
        payload_mass=0.0, controller=params,
        sensors=SensorParams(position_noise=0.0, velocity_time_constant=0.005),
        simulation=dataclasses.replace(base.simulation, duration=3.0))
    return arm, scenario


@pytest.mark.parametrize("robot", ["panda", "ur5", "kinova"])
def test_a_static_hold_stays_put(robot):
    """Before the fix the injected task force moved the Panda's tool 32 mm and the UR5's 47 mm."""
    _, scenario = _still(robot)
    result = scenario.run(engine="python")
    assert np.abs(result.task_error).max() <= 1e-5                    # m
    assert np.abs(result.q - result.q[0]).max() <= 1e-4               # rad


def test_a_null_space_motion_leaves_the_end_effector_in_place():
    """The posture target moved by 0.05 rad on the first joint with the task reference fixed:
    the posture moves, the tool stays within 0.01 mm (what is left comes from the 5 ms
    velocity filter and the 1 ms zero-order hold; it grows with the posture's speed)."""
    base = scenarios.wall("panda")
    target = np.array(base.q0)
    target[0] += 0.05
    arm, scenario = _still("panda", posture=tuple(target))
    result = scenario.run(engine="python")
    moved = np.abs(result.q[-1] - result.q[0]).max()
    assert moved > 0.03                                                # rad: it moved
    assert np.linalg.norm(result.task_error, axis=1).max() <= 1e-5    # m


@pytest.mark.parametrize("robot", ["ur5", "kinova"])
def test_the_pose_wall_runs_finish_their_default_duration(robot):
    """Both diverged before: the UR5 from a start pose on its wrist singularity, the Kinova
    from a reaching gain 10× above the explicit-step bound of its wrist's rotational inertia
    (scenarios.REACHING_STEP_RATIO)."""
    scenario = scenarios.wall(robot, pose=True)
    result = scenario.run(engine="python")
    assert len(result) == round(scenario.simulation.duration / scenario.simulation.control_dt)
