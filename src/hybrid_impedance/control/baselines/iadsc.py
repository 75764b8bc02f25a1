"""Adaptive dynamic sliding-mode control (ADSMC) in joint space: the seed's "IADSC" baseline.

The seed compares against "IADSC" (its Figure 3.2 and Table 3.2; docs/method.md §8) without
expanding the acronym. This module implements the standard adaptive *dynamic* sliding-mode scheme:
the
switching acts on the derivative of the control, and the control is its integral, so the applied
torque is continuous (no chattering in τ); the switching gain is adapted online. Choices made
here (each an assumption, since the seed gives no formula):

* First-level surface ``s = ė + Λ e`` (e = q − q_d); second-level (dynamic) surface
  ``σ = ṡ + β s``. ṡ is not measured: it is the pseudo-derivative ``p / (T_σ p + 1)`` of the
  measured s (the project's pseudo-differentiator), the same filter the sensors use on q.
* Torque ``τ = M̂(q) ν + C(q, q̇) q̇ + G(q)``, M̂, C, G those of the controller's nominal model
  at the measured state (the terms the joint-space ABSMC-PID uses), where the
  commanded acceleration ν is a controller state (so τ is a continuous function of continuous
  signals) and is driven by
  ``ν̇ = q⃛_r − β ṡ − W σ − k̂ ⊙ sign(σ)``, with ``q⃛_r = q⃛_d − Λ ë`` and ``ë = ṡ − Λ ė``.
  On the model (q̈ = ν) this gives ``σ̇ = −W σ − k̂ sign(σ)``; a lumped disturbance δ
  (q̈ = ν + δ) adds δ̇, which the switching term dominates once k̂ > |δ̇|. On σ = 0,
  ``ṡ = −β s``: s, and then e, decay exponentially.
* q⃛_d is the backward difference of the reference acceleration over one control period (zero at
  the first step). ν(0) = 0 (start at rest); k̂(0) is a parameter.
* Adaptive gain ``dk̂/dt = Γ (|σ| − ε k̂)``, k̂ ≥ 0, the same leakage form as the ABSMC-PID's
  (3.74), on σ.
* ν and k̂ advance by forward Euler over the control period, after the command is computed: the
  torque changes between two control instants by ``Δt M̂ ν̇`` plus the change of the model terms
  along the measured state, never by a jump of the switching term.

The dynamic sliding variable σ (rad/s²) is logged as the diagnostic ``sigma``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np

from ...model.engine_support import COMPILED
from ...model.filters import PseudoDifferentiator
from ...model.interfaces import ControlOutput, FloatArray, Gain, Measurement, Reference
from ...model.robot import Robot
from ...model.validation import as_vector, positive_scalar
from ..adaptive_gain import AdaptiveGain
from ..base import ControllerParams, NonNegativeGain, PositiveFloat, require_joint_task
from ..tasks import JointTask, Task

__all__ = ["IADSCParams", "IADSC"]


@dataclass(frozen=True)
class IADSCParams(ControllerParams, tag="iadsc"):
    """Gains of the adaptive dynamic sliding-mode controller (per joint, diagonal).

    Parameters
    ----------
    surface_gain : Λ of s = ė + Λ e, 1/s.
    dynamic_surface_gain : β of σ = ṡ + β s, 1/s.
    reaching_gain : W of σ̇ = −W σ − k̂ sign(σ), 1/s.
    adaptation_gain : Γ of dk̂/dt = Γ (|σ| − ε k̂), 1/s.
    leakage : ε, 1/s (≥ 0).
    k_hat0 : k̂(0), rad/s³ (≥ 0).
    surface_filter_time_constant : T_σ of the pseudo-derivative of s, s.
    """

    surface_gain: Annotated[Gain, COMPILED] = 10.0
    dynamic_surface_gain: Annotated[Gain, COMPILED] = 10.0
    reaching_gain: Annotated[Gain, COMPILED] = 20.0
    adaptation_gain: Annotated[Gain, COMPILED] = 100.0
    leakage: Annotated[NonNegativeGain, COMPILED] = 0.1
    k_hat0: Annotated[NonNegativeGain, COMPILED] = 0.0
    surface_filter_time_constant: Annotated[PositiveFloat, COMPILED] = 0.005

    def build(self, model: Robot, control_dt: float, task: Task) -> IADSC:
        """The controller on the joints (``task`` must be the joint task)."""
        return IADSC(model, self, control_dt, task)


class IADSC:
    """Adaptive dynamic sliding-mode controller on the joints of the controller's robot model.

    Parameters
    ----------
    model
        The controller's robot model (nominal: no payload, no friction).
    params
        Gains, see :class:`IADSCParams`.
    control_period
        Δt between calls to :meth:`step`, s; integrates ν and k̂.
    task
        The joint task on ``model`` (default: built here).

    Attributes
    ----------
    nu : (n,) commanded joint acceleration ν (the integrated control state), rad/s².
    nu_rate : (n,) ν̇ computed at the last step (it holds until the next one), rad/s³.
    diagnostics : ``sigma`` (σ, rad/s²), ``k_hat`` (rad/s³) and ``nu`` (ν, rad/s²), per joint.
    """

    def __init__(self, model: Robot, params: IADSCParams, control_period: float,
                 task: Task | None = None) -> None:
        self.params = params
        self.dt = positive_scalar("control_period", control_period)
        task = JointTask(model) if task is None else task
        require_joint_task(task, "IADSC")
        self.task = task
        n = self.dim = task.dim
        self.diagnostics = dict.fromkeys(("sigma", "k_hat", "nu"), n)
        vec = {name: as_vector(name, getattr(params, name), n) for name in (
            "surface_gain", "dynamic_surface_gain", "reaching_gain", "adaptation_gain",
            "leakage", "k_hat0")}
        self._lam, self._beta = vec["surface_gain"], vec["dynamic_surface_gain"]
        self._W = vec["reaching_gain"]
        self.adaptive = AdaptiveGain(vec["adaptation_gain"], vec["leakage"], vec["k_hat0"],
                                     self.dt)
        self._surface_rate = PseudoDifferentiator(params.surface_filter_time_constant, self.dt)
        self._zero = np.zeros(n)
        self.nu = np.zeros(n)
        self.nu_rate = np.zeros(n)
        self._last_acceleration: FloatArray | None = None
        self.reset()

    def reset(self) -> None:
        """ν = 0 (rest), k̂ = k̂(0), and restart the surface differentiator and q⃛_d."""
        self.nu[:] = 0.0
        self.nu_rate[:] = 0.0
        self.adaptive.reset()
        self._surface_rate.reset()
        self._last_acceleration = None

    def step(self, measurement: Measurement, reference: Reference) -> ControlOutput:
        """τ = M̂ ν + C q̇ + G with the current ν, then advance ν and k̂ by one period."""
        task, lam, beta, k_hat = self.task, self._lam, self._beta, self.adaptive.value
        task.update(measurement.q, measurement.v)
        q_d, qd_dot, qd_ddot = reference
        e = task.x - q_d
        e_dot = task.xdot - qd_dot
        s = e_dot + lam * e
        s_dot = self._surface_rate.update(s)
        last = self._last_acceleration
        qd_jerk = self._zero if last is None else (qd_ddot - last) / self.dt
        self._last_acceleration = qd_ddot.copy()
        sigma = s_dot + beta * s
        M, C, G = task.dynamics()
        tau = M @ self.nu + C @ task.xdot + G
        qr_jerk = qd_jerk - lam * (s_dot - lam * e_dot)                # q⃛_r = q⃛_d − Λ ë
        self.nu_rate[:] = qr_jerk - beta * s_dot - self._W * sigma - k_hat * np.sign(sigma)
        out = ControlOutput(tau, tau, {"sigma": sigma, "k_hat": k_hat.copy(),
                                       "nu": self.nu.copy()})
        self.nu += self.dt * self.nu_rate
        self.adaptive.advance(sigma)
        return out
