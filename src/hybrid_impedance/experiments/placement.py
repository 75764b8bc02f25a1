"""Placing a scenario on an arm: a well-conditioned start configuration."""

from __future__ import annotations

import numpy as np

from ..model.interfaces import FloatArray
from ..model.robot import Robot, RobotTerms

__all__ = ["working_configuration"]


def working_configuration(robot: Robot, min_sigma: float = 0.1, steps: int = 300,
                          dim: int = 3) -> FloatArray:
    """A configuration near the robot's reference one where the end-effector Jacobian is well
    conditioned (σ_min(J) ≥ ``min_sigma``, m/rad for the position rows).

    Starts at ``robot.reference_q`` and, if that is near a singularity (UR arms' all-zero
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
    q = robot.reference_q.copy()
    for _ in range(steps):
        sigma, f = sigma_and_logdet(q)
        if sigma >= min_sigma:
            break
        grad = np.array([(sigma_and_logdet(robot.integrate(q, 1e-5 * e))[1] - f) / 1e-5
                         for e in np.eye(robot.nv)])
        q = robot.integrate(q, 0.02 * grad / (np.linalg.norm(grad) + 1e-12))
        q = np.clip(q, lower, upper)
    return q
