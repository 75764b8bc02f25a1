"""Operational-space impedance control (Khatib's OSC, robosuite style) with the desired
impedance of (3.48) as its target.

``τ = Jᵀ (Λ ẍ_t + μ + p) [+ Nᵀ τ_0]`` with Λ = M_T, μ = C_T ẋ [+ μ_N] and p = G_T from the
controller's nominal model at the measured state (docs/method.md §1), and the Cartesian target
acceleration (3.49)

``ẍ_t = ẍ_d − M_d⁻¹ (B_d (ẋ − ẋ_d) + K_d (x − x_d) + F_e)``

using the measured interaction force F_e. Unlike the ABSMC-PID's (3.76), the law has no +F_e
feed-through, as in robosuite's OSC: on the model, ``Λ ẍ + μ + p + F_e = Λ ẍ_t + μ + p`` gives
``M_d ë + B_d ė + K_d e = −(1 + M_d Λ⁻¹) F_e``, a contact a little softer than (3.48).
J, M_T, C_T and G_T come from the scenario's task (the end-effector position by default), so M_T
is exact away from singularities and the singularity-robust damping of docs/method.md §9 bounds J⁺
near them. On a redundant arm (n > p) they come from the dynamically consistent inverse, μ includes
the null-space coupling μ_N, and the posture torque ``Nᵀ τ_0``
(:mod:`~hybrid_impedance.control.posture`, with G: the task force carries only J̄ᵀ G) holds the
self-motion, as robosuite's OSC does with its null-space torques.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...model.interfaces import ControlOutput, Measurement, Reference
from ...model.robot import Robot
from ..tasks import Task
from ._impedance_law import ImpedanceLaw, ImpedanceLawParams

__all__ = ["OperationalSpaceImpedance", "OperationalSpaceParams"]


@dataclass(frozen=True)
class OperationalSpaceParams(ImpedanceLawParams, tag="operational-space"):
    """The desired impedance of :class:`OperationalSpaceImpedance`."""

    def build(self, model: Robot, control_dt: float, task: Task) -> OperationalSpaceImpedance:
        return OperationalSpaceImpedance(model, self, control_dt, task)


class OperationalSpaceImpedance(ImpedanceLaw):
    """Operational-space impedance controller of a task (the end-effector position by default).

    Parameters as for :class:`~._impedance_law.ImpedanceLaw`.
    """

    def step(self, measurement: Measurement, reference: Reference) -> ControlOutput:
        """τ = Jᵀ (M_T ẍ_t + C_T ẋ + G_T [+ μ_N]) [+ Nᵀ τ_0] with ẍ_t from (3.49)."""
        task = self.task
        task.update(measurement.q, measurement.v)
        x_d, xd_dot, xd_ddot = reference
        force = task.measured_force(measurement.force)
        e, e_dot = task.errors(x_d, xd_dot)
        xt_ddot = xd_ddot - (1.0 / self._M) * (self._B * e_dot + self._K * e + force)  # (3.49)
        M_T, C_T, G_T = task.dynamics()
        F_c = M_T @ xt_ddot + C_T @ task.xdot + G_T
        null_space = self.posture.torque(measurement.q, measurement.v)
        if null_space is None:
            return self._output(task.joint_torque(F_c), F_c)
        F_c += task.coupling
        return self._output(task.joint_torque(F_c) + null_space, F_c)
