"""Decentralized adaptive robust joint control with disturbance observers, after Z.-J. Yang,
Y. Fukushima and P. Qin, "Decentralized adaptive robust control of robot manipulators using
disturbance observers", IEEE Trans. Control Syst. Technol. 20(5):1357–1365, 2012 (the seed's
reference [2], its Figure 3.2 and Table 3.2; docs/method.md §8).

The published method, as its abstract states it: each joint has its own local controller built on
a nominal model of that joint alone; a disturbance observer (DOB) compensates the low-passed
lumped uncertainty (the coupling with the other joints, gravity, friction, model errors); an
adaptive sliding-mode term handles the fast components beyond the DOB's pass-band; special
nonlinear damping terms keep all signals of the interconnected system bounded. The paper's body
was not available while writing this module, so the following is a reconstruction, and every
choice below is an assumption:

* Local model of joint i: ``m̄_i q̈_i = u_i + d_i``, with a constant nominal inertia m̄_i and
  the lumped disturbance d_i (everything else in ``M q̈ + C q̇ + G + f = u``).
* Sliding variable ``s_i = ė_i + λ_i e_i`` with e = q − q_d; reference acceleration
  ``q̈_r = q̈_d − λ ė``, so ``m̄ ṡ = u + d − m̄ q̈_r``.
* DOB with a first-order low-pass ``Q(p) = 1/(T_Q p + 1)``:
  ``d̂ = Q(p)[m̄ q̈ − u] = (p / (T_Q p + 1)) [m̄ q̇ − ∫u dt]``, so no acceleration is needed.
  It is discretised with the project's pseudo-differentiator (backward Euler) and uses the torque
  applied over the previous control period (a one-sample delay, which makes the loop causal);
  q̇ is the measured (pseudo-differentiated) velocity, as in the paper's simulations.
* Control: ``u = m̄ q̈_r − k s − κ |s| s − d̂ − k̂ sign(s)``. The nonlinear damping is taken as
  ``κ |s| s``, a local term that dominates the quadratic-in-velocity coupling (Coriolis and
  centrifugal torques grow like s_j²).
* Adaptive switching gain ``dk̂/dt = γ (|s| − ε k̂)``, k̂ ≥ 0: ε = 0 is the plain adaptive
  sliding-mode law; ε > 0 adds the leakage that keeps k̂ bounded under measurement noise.
* Integration: d̂ and k̂ advance by backward / forward Euler over the control period, like the
  ABSMC-PID's integral states.

The controller is decentralized: joint i uses only q_i, q̇_i and its own reference; it uses no
robot model at all (gravity is part of d and left to the DOB).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np

from ...model.engine_support import COMPILED
from ...model.filters import PseudoDifferentiator
from ...model.interfaces import ControlOutput, Gain, Measurement, Reference
from ...model.robot import Robot
from ...model.validation import as_vector, positive_scalar
from ..adaptive_gain import AdaptiveGain
from ..base import ControllerParams, NonNegativeGain, PositiveFloat, require_joint_task
from ..tasks import JointTask, Task

__all__ = ["YangParams", "YangDOB"]


@dataclass(frozen=True)
class YangParams(ControllerParams, tag="yang"):
    """Gains of the decentralized DOB-based adaptive robust controller (per joint, diagonal).

    Parameters
    ----------
    nominal_inertia : m̄, kg·m² (> 0).
    surface_gain : λ of s = ė + λ e, 1/s.
    feedback_gain : k, N·m·s/rad.
    nonlinear_damping : κ of the κ |s| s term, N·m·s²/rad² (≥ 0).
    observer_time_constant : T_Q of the DOB's low-pass filter, s.
    adaptation_gain : γ of dk̂/dt = γ (|s| − ε k̂), N·m/rad (N·m per s per rad/s).
    leakage : ε, (rad/s)/(N·m) (≥ 0; 0 is the plain adaptive law).
    k_hat0 : k̂(0), N·m (≥ 0).
    """

    nominal_inertia: Annotated[Gain, COMPILED]
    surface_gain: Annotated[Gain, COMPILED] = 10.0
    feedback_gain: Annotated[Gain, COMPILED] = 100.0
    nonlinear_damping: Annotated[NonNegativeGain, COMPILED] = 0.0
    observer_time_constant: Annotated[PositiveFloat, COMPILED] = 0.02
    adaptation_gain: Annotated[Gain, COMPILED] = 100.0
    leakage: Annotated[NonNegativeGain, COMPILED] = 0.0
    k_hat0: Annotated[NonNegativeGain, COMPILED] = 0.0

    def build(self, model: Robot, control_dt: float, task: Task) -> YangDOB:
        """The controller on the joints (``task`` must be the joint task)."""
        return YangDOB(model, self, control_dt, task)


class YangDOB:
    """Yang et al.'s decentralized adaptive robust controller with disturbance observers.

    Parameters
    ----------
    model
        The controller's robot model; only its joints are used (each gets its own local
        controller, which knows no model).
    params
        Gains, see :class:`YangParams`.
    control_period
        Δt between calls to :meth:`step`, s.
    task
        The joint task on ``model`` (default: built here); it gives the joints' number.

    Attributes
    ----------
    disturbance_estimate : (n,) the DOB's output d̂ at the last step, N·m.
    diagnostics : ``s`` (rad/s), ``k_hat`` (N·m) and ``disturbance_estimate`` d̂ (N·m), per
        joint.
    """

    def __init__(self, model: Robot, params: YangParams, control_period: float,
                 task: Task | None = None) -> None:
        self.params = params
        self.dt = positive_scalar("control_period", control_period)
        task = JointTask(model) if task is None else task
        require_joint_task(task, "Yang et al.'s controller")
        self.task = task
        n = self.dim = task.dim
        self.diagnostics = dict.fromkeys(("s", "k_hat", "disturbance_estimate"), n)
        vec = {name: as_vector(name, getattr(params, name), n) for name in (
            "nominal_inertia", "surface_gain", "feedback_gain", "nonlinear_damping",
            "adaptation_gain", "leakage", "k_hat0")}
        self._m, self._lam = vec["nominal_inertia"], vec["surface_gain"]
        self._k, self._kappa = vec["feedback_gain"], vec["nonlinear_damping"]
        self.adaptive = AdaptiveGain(vec["adaptation_gain"], vec["leakage"], vec["k_hat0"],
                                     self.dt)
        self._observer = PseudoDifferentiator(params.observer_time_constant, self.dt)
        self.torque_integral = np.zeros(n)
        self.disturbance_estimate = np.zeros(n)
        self.reset()

    def reset(self) -> None:
        """Zero the observer and the torque integral, set k̂ = k̂(0)."""
        self.adaptive.reset()
        self.torque_integral[:] = 0.0
        self.disturbance_estimate[:] = 0.0
        self._observer.reset()

    def step(self, measurement: Measurement, reference: Reference) -> ControlOutput:
        """One control step of every local controller, then advance d̂'s input and k̂."""
        q_d, qd_dot, qd_ddot = reference
        m, lam, k_hat = self._m, self._lam, self.adaptive.value
        e = measurement.q - q_d
        e_dot = measurement.v - qd_dot
        s = e_dot + lam * e
        qr_ddot = qd_ddot - lam * e_dot
        observed = m * measurement.v - self.torque_integral       # d̂ = Q p [m̄ q̇ − ∫u]
        d_hat = self.disturbance_estimate
        d_hat[:] = self._observer.update(observed)
        tau = (m * qr_ddot - self._k * s - self._kappa * np.abs(s) * s - d_hat
               - k_hat * np.sign(s))
        out = ControlOutput(tau, tau, {"s": s, "k_hat": k_hat.copy(),
                                       "disturbance_estimate": d_hat.copy()})
        self.torque_integral += self.dt * tau
        self.adaptive.advance(s)
        return out
