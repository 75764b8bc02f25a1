"""Placing a scenario on an arm: a well-conditioned start configuration, and the static
reasons a scenario cannot serve an arm (a payload its joints cannot hold, a point its tool
cannot reach)."""

from __future__ import annotations

import numpy as np

from ..model.errors import RobotModelError
from ..model.interfaces import FloatArray
from ..model.robot import Robot, RobotTerms

__all__ = ["check_payload", "check_reach", "working_configuration", "within_turns"]


def within_turns(robot: Robot, q: FloatArray) -> FloatArray:
    """``q`` with each revolute joint that is outside its URDF limits turned by whole turns
    (2π rad) into them where a turn fits: the same pose, the same dynamics, a start the limits
    accept (example-robot-data's Kinova reference puts a joint at −π/2 against limits of
    [0.33, 5.95] rad)."""
    q = np.array(q, dtype=float)
    model = robot.model
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()
        if joint.nq != 1 or not kind.startswith("JointModelR") or kind.startswith("JointModelRUB"):
            continue
        i = joint.idx_q
        lower, upper = model.lowerPositionLimit[i], model.upperPositionLimit[i]
        if lower <= q[i] <= upper or not (np.isfinite(lower) and np.isfinite(upper)):
            continue
        turned = q[i] + 2.0 * np.pi * np.ceil((lower - q[i]) / (2.0 * np.pi))
        if turned <= upper:
            q[i] = turned
    return q


def working_configuration(robot: Robot, min_sigma: float = 0.1, steps: int = 300,
                          dim: int = 3) -> FloatArray:
    """A configuration near the robot's reference one where the end-effector Jacobian is well
    conditioned (σ_min(J) ≥ ``min_sigma``, m/rad for the position rows).

    Starts at ``robot.reference_q`` (its revolute joints turned into their limits by whole
    turns, :func:`within_turns`) and, if that is near a singularity (UR arms' all-zero
    reference is stretched; their wrist is singular for the pose), climbs ``log det(J Jᵀ)`` by
    normalised finite-difference gradient steps of 0.02 rad, within the joint limits.

    Parameters
    ----------
    dim
        Rows of the frame Jacobian that count: 3 for the end-effector position, 6 for its pose
        (linear rows, then angular).
    """
    terms = RobotTerms.zeros(robot.nv, dim)
    zero_v = np.zeros(robot.nv)

    def sigma_and_logdet(q: FloatArray) -> tuple[float, float]:
        J = robot.evaluate(q, zero_v, terms).J
        JJt = J @ J.T
        return (float(np.sqrt(max(np.linalg.eigvalsh(JJt)[0], 0.0))),
                float(np.linalg.slogdet(JJt + 1e-9 * np.eye(dim))[1]))

    lower, upper = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    q = within_turns(robot, robot.reference_q)
    for _ in range(steps):
        sigma, f = sigma_and_logdet(q)
        if sigma >= min_sigma:
            break
        grad = np.array([(sigma_and_logdet(robot.integrate(q, 1e-5 * e))[1] - f) / 1e-5
                         for e in np.eye(robot.nv)])
        q = robot.integrate(q, 0.02 * grad / (np.linalg.norm(grad) + 1e-12))
        q = np.clip(q, lower, upper)
    return q


def check_payload(plant: Robot, q: FloatArray, payload: float) -> None:
    """Refuse (:class:`RobotModelError`) a ``plant`` (the arm with its payload of ``payload``
    kg) whose gravity torque G(q) at the start pose ``q`` exceeds a URDF effort limit (limits
    of 0 or less mean none): every step would saturate before the arm moved."""
    limit = plant.effort_limit
    ratio = np.where(limit > 0, np.abs(plant.gravity(q)) / np.where(limit > 0, limit, 1.0), 0.0)
    i = int(np.argmax(ratio))
    if ratio[i] > 1.0:
        raise RobotModelError(
            f"{plant.name}: with the {payload:g} kg payload the gravity torque at the start pose "
            f"is {ratio[i]:.2f}x the effort limit of joint {_joint_of_dof(plant, i)} "
            f"({abs(plant.gravity(q)[i]):.3g} of {limit[i]:.3g} N·m), so every step saturates: "
            "lower the payload or use another arm")


def check_reach(robot: Robot, q: FloatArray, points: FloatArray, what: str,
                tolerance: float = 0.025, steps: int = 400) -> None:
    """Refuse (:class:`RobotModelError`) an arm whose tool cannot reach each of ``points``
    ((k, 3) world positions, m) from the start pose ``q`` within the joint limits: damped
    least-squares steps (λ = 0.01 m, the joints at a limit held there, :func:`_bounded_step`)
    from q, each point within ``tolerance`` m (coarse: the steps can stop some 2 cm short of a
    point beside a joint limit that a run reaches; a run, :func:`~hybrid_impedance.experiments.
    arms.wall_fit`, has the final word) or refused, naming ``what`` the points are."""
    lower, upper = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    terms = RobotTerms.zeros(robot.nv, 3)
    zero_v = np.zeros(robot.nv)
    for point in np.asarray(points, dtype=float):
        qk = np.array(q, dtype=float)
        for _ in range(steps):
            error = point - robot.ee_position(qk)
            if np.linalg.norm(error) <= tolerance:
                break
            step = _bounded_step(robot.evaluate(qk, zero_v, terms).J, error, qk, lower, upper)
            step *= min(1.0, 0.05 / (np.max(np.abs(step)) + 1e-12))       # ≤ 0.05 rad a step
            qk = np.clip(robot.integrate(qk, step), lower, upper)
        miss = float(np.linalg.norm(point - robot.ee_position(qk)))
        if miss > tolerance:
            raise RobotModelError(
                f"{robot.name}: its tool cannot reach {what}: the point "
                f"({', '.join(f'{c:.3f}' for c in point)}) m stays {1000 * miss:.0f} mm away "
                "within the joint limits; use another arm or a URDF with more reach")


def _bounded_step(J: FloatArray, error: FloatArray, q: FloatArray, lower: FloatArray,
                  upper: FloatArray) -> FloatArray:
    """The damped least-squares joint step towards ``error`` (m) with the joints that sit at a
    limit (1e-9 rad) and would be pushed past it taken out of ``J``, until none is."""
    free = np.ones(J.shape[1], dtype=bool)
    at_lower, at_upper = (q <= lower + 1e-9)[:J.shape[1]], (q >= upper - 1e-9)[:J.shape[1]]
    while True:
        Jf = J * free[None, :]
        step = Jf.T @ np.linalg.solve(Jf @ Jf.T + 1e-4 * np.eye(J.shape[0]), error)
        blocked = free & ((at_lower & (step < 0)) | (at_upper & (step > 0)))
        if not blocked.any():
            return step
        free &= ~blocked


def _joint_of_dof(robot: Robot, i: int) -> str:
    """The name of the joint whose velocity coordinate is ``i``."""
    model = robot.model
    return next(str(model.names[j]) for j in range(1, model.njoints)
                if model.joints[j].idx_v <= i < model.joints[j].idx_v + model.joints[j].nv)
