"""Tasks: what a controller controls (one ABSMC-PID serves joint and task space).

Two halves:

* a *task specification* (:class:`EndEffectorPosition`, :class:`EndEffectorPose`,
  :class:`JointPositions`) is a frozen, serialisable scenario field. It builds the runtime task
  on the controller's model and gives the simulator the task's coordinates and error along a
  run at the true state (:class:`~hybrid_impedance.model.interfaces.TaskCoordinates`);
* a *runtime task* (:class:`EndEffectorTask`, :class:`JointTask`) maps the measured state
  (q, v) to the task position x, its velocity ẋ and the task-space dynamics M_T, C_T, G_T
  (docs/method.md §1), maps a task force to joint torques and back, and says which part of the
  measured interaction force acts along its axes.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from math import factorial
from typing import Annotated, Protocol

import numpy as np
import pinocchio as pin
from numpy.polynomial.polynomial import polyval

from ..model.engine_support import COMPILED
from ..model.errors import UnsupportedError
from ..model.interfaces import FloatArray
from ..model.robot import Robot, RobotTerms
from ..model.serialization import Tagged
from .taskspace import SingularityRobustDamping, TaskSpace

__all__ = ["Task", "TaskSpec", "EndEffectorPosition", "EndEffectorPose", "JointPositions",
           "EndEffectorTask", "JointTask"]


class Task(Protocol):
    """The runtime task a controller works on (evaluated on the controller's model)."""

    @property
    def dim(self) -> int: ...

    @property
    def robot(self) -> Robot: ...

    @property
    def terms(self) -> RobotTerms:
        """The robot's M, C, G, J, J̇ at the last update (the controller's model)."""
        ...

    @property
    def x(self) -> FloatArray:
        """Task position at the last update."""
        ...

    @property
    def xdot(self) -> FloatArray:
        """Task velocity at the last update."""
        ...

    def update(self, q: FloatArray, v: FloatArray) -> None:
        """Evaluate x, ẋ and the dynamics at the (measured) state."""
        ...

    def errors(self, x_d: FloatArray, xd_dot: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Task error e_x and its rate ė_x against the reference at the last update."""
        ...

    def dynamics(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(M_T, C_T, G_T) at the last update."""
        ...

    @property
    def coupling(self) -> FloatArray:
        """μ_N: the task-space force of the null-space motion (zero for a square task)."""
        ...

    @property
    def redundant(self) -> bool:
        """True when the robot has more joints than the task has coordinates (n > p)."""
        ...

    def joint_torque(self, force: FloatArray) -> FloatArray:
        """τ = Jᵀ F for a task force F."""
        ...

    def task_force(self, tau: FloatArray) -> FloatArray:
        """F = J⁻ᵀ τ for a joint torque τ."""
        ...

    def null_space_torque(self, tau0: FloatArray) -> FloatArray:
        """The part of a joint torque τ_0 that does not act on the task."""
        ...

    def measured_force(self, force: FloatArray) -> FloatArray:
        """The measured F_e (world frame, N) along the task axes."""
        ...


# ---------------------------------------------------------------------- specifications
@dataclass(frozen=True)
class TaskSpec(Tagged, ABC, family="task"):
    """Base of the task specifications (a scenario field); a subclass defines the three
    abstract methods."""

    @abstractmethod
    def build(self, robot: Robot) -> Task:
        """The runtime task on ``robot`` (the controller's model)."""

    @abstractmethod
    def axis_names(self, robot: Robot) -> tuple[str, ...]:
        """One label per task axis, e.g. ("x", "y", "z")."""

    @abstractmethod
    def position(self, robot: Robot, q: FloatArray) -> FloatArray:
        """Task coordinates at one configuration q."""

    def positions(self, robot: Robot, q: FloatArray, x: FloatArray) -> FloatArray:
        """(T, p) task coordinates along a run (see
        :class:`~hybrid_impedance.model.interfaces.TaskCoordinates`)."""
        return np.array([self.position(robot, qk) for qk in q])

    def errors(self, positions: FloatArray, references: FloatArray) -> FloatArray:
        """(T, p) task error along a run."""
        return positions - references

    def reference_rates(self, positions: FloatArray, velocities: FloatArray,
                        accelerations: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The (T, p) velocity and acceleration of a reference sampled in the task's
        coordinates, as the runtime task measures its own velocity ẋ: the coordinates' own
        derivatives here; a task whose velocity is not the rate of its coordinates (the pose's
        angular velocity) converts them."""
        return velocities, accelerations


@dataclass(frozen=True)
class EndEffectorPosition(TaskSpec, tag="ee-position"):
    """The end-effector frame's origin in the world frame (p = 3, the thesis), m.

    Parameters
    ----------
    damping : singularity-robust damping of the pseudo-inverse (docs/method.md §9).
    """

    damping: Annotated[SingularityRobustDamping, COMPILED] = field(
        default_factory=SingularityRobustDamping)

    def build(self, robot: Robot) -> EndEffectorTask:
        return EndEffectorTask(robot, self.damping)

    def axis_names(self, robot: Robot) -> tuple[str, ...]:
        return ("x", "y", "z")

    def position(self, robot: Robot, q: FloatArray) -> FloatArray:
        return robot.ee_position(q)

    def positions(self, robot: Robot, q: FloatArray, x: FloatArray) -> FloatArray:
        return x


@dataclass(frozen=True)
class EndEffectorPose(TaskSpec, tag="ee-pose"):
    """The end-effector frame's pose (p = 6): its origin (m), then its orientation as a
    rotation vector log3(R) (rad); the error of the orientation is log3(R R_dᵀ), world frame.
    Its velocity is the frame's linear and angular velocity, world frame, so a reference's
    rotation-vector rates become the angular velocity and acceleration of R_d = exp3(r_d)
    (:meth:`reference_rates`, docs/method.md §1).

    Parameters
    ----------
    damping : singularity-robust damping of the pseudo-inverse (docs/method.md §9).
    """

    damping: Annotated[SingularityRobustDamping, COMPILED] = field(
        default_factory=SingularityRobustDamping)

    def build(self, robot: Robot) -> EndEffectorTask:
        return EndEffectorTask(robot, self.damping, orientation=True)

    def axis_names(self, robot: Robot) -> tuple[str, ...]:
        return ("x", "y", "z", "rx", "ry", "rz")

    def position(self, robot: Robot, q: FloatArray) -> FloatArray:
        pin.framesForwardKinematics(robot.model, robot.data, np.asarray(q, dtype=float))
        placement = robot.data.oMf[robot.ee_id]
        return np.concatenate([placement.translation, pin.log3(placement.rotation)])

    def errors(self, positions: FloatArray, references: FloatArray) -> FloatArray:
        out = positions - references
        for k, (r, r_d) in enumerate(zip(positions[:, 3:], references[:, 3:], strict=True)):
            out[k, 3:] = pin.log3(pin.exp3(r) @ pin.exp3(r_d).T)
        return out

    def reference_rates(self, positions: FloatArray, velocities: FloatArray,
                        accelerations: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The linear velocity and acceleration as sampled (m/s, m/s²), then the angular
        velocity ω_d = J_l(r_d) ṙ_d (rad/s) and acceleration ω̇_d = J_l(r_d) r̈_d + J̇_l ṙ_d
        (rad/s²) of R_d = exp3(r_d), world frame (Ṙ_d R_dᵀ = [ω_d]×); ω_d = ṙ_d only while
        the rotation axis stays fixed."""
        velocities, accelerations = velocities.copy(), accelerations.copy()
        velocities[:, 3:], accelerations[:, 3:] = angular_rates(
            positions[:, 3:], velocities[:, 3:], accelerations[:, 3:])
        return velocities, accelerations


def angular_rates(r: FloatArray, r_dot: FloatArray,
                  r_ddot: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The (T, 3) angular velocity ω (rad/s) and acceleration ω̇ (rad/s²), world frame, of
    R(t) = exp3(r(t)) for the (T, 3) rotation vectors r (rad) and their rates ṙ, r̈.

    ω = J_l(r) ṙ with the left Jacobian of SO(3), J_l(r) = J_r(−r) (Pinocchio's ``Jexp3`` is
    the right one, J_r), and ω̇ = J_l(r) r̈ + J̇_l ṙ. With θ = |r|, J_l = I + α(θ)[r]× +
    β(θ)[r]×², α = (1 − cos θ)/θ², β = (θ − sin θ)/θ³ (the closed form of SO(3)'s left
    Jacobian: Solà, Deray and Atchuthan, *A micro Lie theory for state estimation in
    robotics*, 2018; Barfoot, *State Estimation for Robotics*, 2017, ch. 7), differentiated
    term by term, with θ̇ = rᵀṙ/θ and ṙ × ṙ = 0:
    ``J̇_l ṙ = (α′/θ)(rᵀṙ) r × ṙ + (β′/θ)(rᵀṙ) r × (r × ṙ) + β ṙ × (r × ṙ)``
    (held against finite differences of R(t) in tests/test_pose_reference.py).
    """
    J_l = np.array([pin.Jexp3(-row) for row in r]).reshape(-1, 3, 3)
    beta, alpha_rate, beta_rate = _left_jacobian_coefficients(np.linalg.norm(r, axis=1))
    r_cross = np.cross(r, r_dot)
    along = np.einsum("ti,ti->t", r, r_dot)
    rate = ((alpha_rate * along)[:, None] * r_cross
            + (beta_rate * along)[:, None] * np.cross(r, r_cross)
            + beta[:, None] * np.cross(r_dot, r_cross))
    return (np.einsum("tij,tj->ti", J_l, r_dot),
            np.einsum("tij,tj->ti", J_l, r_ddot) + rate)


_SERIES_BELOW = 1.0
"""θ (rad) below which :func:`_left_jacobian_coefficients` sums their Taylor series (the
closed forms lose up to ε/θ⁴ to cancellation; there the series' first omitted term is below
1e-17)."""

_SERIES = np.array([[(-1.0) ** k / factorial(2 * k + 3) for k in range(8)],
                    [(-1.0) ** (k + 1) * 2 * (k + 1) / factorial(2 * k + 4) for k in range(8)],
                    [(-1.0) ** (k + 1) * 2 * (k + 1) / factorial(2 * k + 5) for k in range(8)]])
"""The Taylor coefficients in θ² of β, α′/θ and β′/θ (one row each): from
α = Σ (−1)ᵏ θ²ᵏ/(2k + 2)! and β = Σ (−1)ᵏ θ²ᵏ/(2k + 3)!, k ≥ 0."""


def _left_jacobian_coefficients(theta: FloatArray) -> FloatArray:
    """(3, T): β(θ) = (θ − sin θ)/θ³ and the rates α′(θ)/θ, β′(θ)/θ of the left Jacobian's
    coefficients (see :func:`angular_rates`) at the angles θ (T,), rad."""
    out = polyval(theta * theta, _SERIES.T)
    big = theta >= _SERIES_BELOW
    t = theta[big]
    s, c = np.sin(t), np.cos(t)
    out[:, big] = ((t - s) / t**3, (t * s - 2.0 * (1.0 - c)) / t**4,
                   (t * (1.0 - c) - 3.0 * (t - s)) / t**5)
    return out


@dataclass(frozen=True)
class JointPositions(TaskSpec, tag="joints"):
    """The joint positions themselves (p = n), rad; for revolute and prismatic joints."""

    def build(self, robot: Robot) -> JointTask:
        return JointTask(robot)

    def axis_names(self, robot: Robot) -> tuple[str, ...]:
        return tuple(f"q{i + 1}" for i in range(robot.nv))

    def position(self, robot: Robot, q: FloatArray) -> FloatArray:
        return np.array(q, dtype=float)

    def positions(self, robot: Robot, q: FloatArray, x: FloatArray) -> FloatArray:
        return q


# ---------------------------------------------------------------------- runtime tasks
class EndEffectorTask:
    """The end-effector frame: its position (p = 3, the thesis) or its pose (p = 6).

    For p = 6 the task velocity is the frame's spatial velocity in ``LOCAL_WORLD_ALIGNED``
    (linear, then angular) and the orientation error is ``log3(R R_dᵀ)`` (world frame), with the
    desired orientation R_d given in the reference as a rotation vector; ė uses ω − ω_d, the
    usual first-order model of the orientation error's rate (exact at zero error), with ω_d
    the reference's angular velocity (:meth:`EndEffectorPose.reference_rates`).
    Evaluates the *controller's* model of the robot (nominal masses), never the plant.

    Parameters
    ----------
    robot
        The controller's robot model.
    damping
        Singularity-robust damping of the pseudo-inverse.
    orientation
        Also control the orientation (p = 6).
    """

    def __init__(self, robot: Robot, damping: SingularityRobustDamping | None = None,
                 orientation: bool = False) -> None:
        self.robot = robot
        self.dim = 6 if orientation else 3
        if robot.nv < self.dim:
            raise UnsupportedError(
                f"{robot.name} has {robot.nv} joint{'s' if robot.nv > 1 else ''} but the "
                f"end-effector task has {self.dim} coordinates, which it cannot all move: use "
                f"task=JointPositions() or an arm with at least {self.dim} joints")
        self.terms = RobotTerms.zeros(robot.nv, self.dim)
        self.space = TaskSpace(robot.nv, self.dim, damping)
        self._force = np.zeros(self.dim)

    def update(self, q: FloatArray, v: FloatArray) -> None:
        """Evaluate x, ẋ, M_T, C_T, G_T (and μ_N on a redundant task) at the (measured)
        state."""
        self.robot.evaluate(q, v, self.terms)
        self.space.update(self.terms, v if self.space.redundant else None)

    @property
    def x(self) -> FloatArray:
        """Position (m), and for p = 6 the orientation as a rotation vector (rad)."""
        if self.dim == 3:
            return self.terms.x
        return np.concatenate([self.terms.x, pin.log3(self.terms.rotation)])

    @property
    def xdot(self) -> FloatArray:
        return self.terms.xdot

    def errors(self, x_d: FloatArray, xd_dot: FloatArray) -> tuple[FloatArray, FloatArray]:
        terms = self.terms
        if self.dim == 3:
            return terms.x - x_d, terms.xdot - xd_dot
        rotation_error = pin.log3(terms.rotation @ pin.exp3(x_d[3:]).T)
        return np.concatenate([terms.x - x_d[:3], rotation_error]), terms.xdot - xd_dot

    def dynamics(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        space = self.space
        return space.M_T, space.C_T, space.G_T

    @property
    def redundant(self) -> bool:
        """More joints than task coordinates (n > p): the task space's own flag."""
        return self.space.redundant

    @property
    def coupling(self) -> FloatArray:
        """μ_N, N: the task-space Coriolis force of the null-space motion on a redundant task
        (zero on a square one), so that ``M_T ẍ + C_T ẋ + μ_N + G_T = F_c − F_e`` holds."""
        return self.space.coupling

    def joint_torque(self, force: FloatArray) -> FloatArray:
        """τ = Jᵀ F_c."""
        return self.space.joint_torque(force)

    def task_force(self, tau: FloatArray) -> FloatArray:
        """F_c = J⁻ᵀ τ."""
        return self.space.task_force(tau)

    def null_space_torque(self, tau0: FloatArray) -> FloatArray:
        """``Nᵀ τ_0 = (I − Jᵀ J̄ᵀ) τ_0`` with the dynamically consistent inverse J̄ = M⁻¹ Jᵀ Λ,
        Λ = (J M⁻¹ Jᵀ + λ I)⁻¹ (Khatib; λ the task's singularity-robust damping), the same
        inverse that defines M_T, C_T, G_T and F_c on a redundant task
        (:class:`~.taskspace.TaskSpace`): it produces no task-space acceleration where λ = 0.
        Zero when n = p."""
        return self.space.null_space_torque(tau0)

    def measured_force(self, force: FloatArray) -> FloatArray:
        """The measured F_e (world frame) along the task axes; a point contact at the
        end-effector origin exerts no moment about it."""
        if self.dim == 3:
            return force
        self._force[:3] = force
        return self._force


class JointTask:
    """The joint positions themselves: x = q, J = I, so M_T = M, C_T = C, G_T = G, τ = F_c.

    Interaction forces are not part of this task (F_e = 0 in the joint-space law). For robots
    with revolute and prismatic joints only.
    """

    def __init__(self, robot: Robot) -> None:
        if robot.nq != robot.nv:
            raise UnsupportedError(f"{robot.name} has continuous joints (nq = {robot.nq}, "
                                   f"n = {robot.nv}); a joint task needs revolute or prismatic "
                                   "joints only: use an end-effector task")
        self.robot = robot
        self.dim = robot.nv
        self.terms = RobotTerms.zeros(robot.nv, 3)
        self.x: FloatArray = np.zeros(self.dim)
        self.xdot: FloatArray = np.zeros(self.dim)
        self._zero = np.zeros(self.dim)
        self.coupling: FloatArray = self._zero
        self.redundant = False

    def update(self, q: FloatArray, v: FloatArray) -> None:
        self.robot.evaluate(q, v, self.terms)
        self.x, self.xdot = q, v

    def errors(self, x_d: FloatArray, xd_dot: FloatArray) -> tuple[FloatArray, FloatArray]:
        return self.x - x_d, self.xdot - xd_dot

    def dynamics(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        return self.terms.M, self.terms.C, self.terms.G

    def joint_torque(self, force: FloatArray) -> FloatArray:
        return force

    def task_force(self, tau: FloatArray) -> FloatArray:
        return tau

    def null_space_torque(self, tau0: FloatArray) -> FloatArray:
        return self._zero

    def measured_force(self, force: FloatArray) -> FloatArray:
        return self._zero
