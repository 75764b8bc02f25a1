"""Placing a scenario on an arm: a well-conditioned start configuration."""

from __future__ import annotations

import numpy as np

from ..model.interfaces import FloatArray
from ..model.robot import Robot, RobotTerms

__all__ = ["working_configuration", "within_turns"]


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
