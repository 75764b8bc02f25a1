"""The null-space posture behaviour of a redundant arm (n > p), shared by the end-effector
controllers (ABSMC-PID, Cartesian and operational-space impedance).

On a redundant task a controller applies ``τ = Jᵀ F_c + Nᵀ τ_0`` with the projector
``Nᵀ = I − Jᵀ J̄ᵀ`` of the task's dynamically consistent inverse J̄ (docs/method.md §1,
"Redundant arms"), and the posture torque

``τ_0 = M (−K_0 (q ⊖ q_0) − D_0 q̇) + G``

pulls the self-motion towards the posture q_0 with the same natural frequency ω_0 = √K_0 on
every joint (the torque is scaled by the model's M). The G inside τ_0 is the share of gravity
that ``Jᵀ G_T`` does not carry: ``Jᵀ J̄ᵀ G + Nᵀ G = G``, so gravity is applied exactly once.
A law that compensates gravity in joint space already (the Cartesian impedance) leaves it out.
"""

from __future__ import annotations

import numpy as np

from ..model.errors import ParameterError
from ..model.interfaces import FloatArray, Gain
from ..model.robot import Robot
from ..model.validation import as_vector
from .tasks import Task

__all__ = ["NullSpacePosture"]


class NullSpacePosture:
    """The posture torque ``Nᵀ τ_0`` of a redundant task, or nothing on a square one.

    Parameters
    ----------
    model
        The controller's robot model.
    task
        The runtime task (its projector, M and G at the last update).
    stiffness
        K_0, 1/s² (≥ 0; a scalar or one entry per joint).
    damping
        D_0, 1/s (≥ 0; 2 √K_0 is critical).
    target
        q_0 (rad, ``model.nq`` entries), or None to hold the first measured configuration.
    gravity
        Put G into τ_0 (for laws whose task force carries G_T = J̄ᵀ G).
    """

    def __init__(self, model: Robot, task: Task, stiffness: Gain, damping: Gain,
                 target: tuple[float, ...] | None, gravity: bool = True) -> None:
        self.model, self.task, self.gravity = model, task, gravity
        self.active = task.redundant
        self.stiffness = as_vector("posture_stiffness", stiffness, model.nv)
        self.damping = as_vector("posture_damping", damping, model.nv)
        if target is not None and len(target) != model.nq:
            raise ParameterError(f"posture has {len(target)} entries; {model.name} has "
                                 f"{model.nq} joint positions")
        self._target = None if target is None else np.array(target, dtype=float)
        self.target: FloatArray | None = None
        self.reset()

    def reset(self) -> None:
        """Forget the held posture (q_0 = the next measured q unless a target is given)."""
        self.target = None if self._target is None else self._target.copy()

    def torque(self, q: FloatArray, v: FloatArray) -> FloatArray | None:
        """``Nᵀ τ_0`` at the measured state (N·m; the task updated there), or None on a square
        task."""
        if not self.active:
            return None
        if self.target is None:
            self.target = np.array(q, dtype=float)
        terms = self.task.terms
        acceleration = (-self.stiffness * self.model.difference(self.target, q)
                        - self.damping * v)
        tau0 = terms.M @ acceleration
        if self.gravity:
            tau0 = tau0 + terms.G
        return self.task.null_space_torque(tau0)
