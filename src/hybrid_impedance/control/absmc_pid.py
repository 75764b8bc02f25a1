"""ABSMC-PID: adaptive backstepping sliding-mode control with a PID sliding surface, for hybrid
impedance control (docs/method.md §2–§5, seed equations (3.52)–(3.77)).

Per control step, with e_x = x − x_d and the integral states z_1 = ∫e_x dt, ∫F_e dt:

* z_2 = e_x + c_1 z_1                                              (3.56)
* ẋ_t = ẋ_d − c_1 e_x − c_2 z_2 − k_f ∫F_e dt                     (3.69)
* s = ẋ − ẋ_t = ė_x + (c_1 + c_2) e_x + c_1 c_2 z_1 + k_f ∫F_e    (3.64), (3.66)
* ẍ_t = ẍ_d − c_2 ż_2 − c_1 ė_x − k_f F_e  [− ċ_2 z_2 if exact]    (3.68)
* F_c = C_T ẋ_t + G_T + F_e + M̂_T ẍ_t − k̂ ⊙ sign(s) − W s [+ μ_N]  (3.76)
* τ = Jᵀ F_c, and on a redundant arm (n > p) τ = Jᵀ F_c + Nᵀ τ_0 with the posture torque
  τ_0 = M (−K_0 (q ⊖ q_0) − D_0 q̇) + G (:mod:`.posture`). There M_T, C_T, G_T, the
  null-space coupling μ_N and the projector Nᵀ = I − Jᵀ J̄ᵀ all come from one inverse, the
  dynamically consistent J̄ = M⁻¹ Jᵀ Λ, Λ = (J M⁻¹ Jᵀ + λ I)⁻¹, so gravity is applied exactly
  once (Jᵀ J̄ᵀ G + Nᵀ G = G) and (3.76)'s task model holds exactly (docs/method.md §1,
  "Redundant arms"); μ_N = 0 on a square task
* dk̂/dt = Γ (|s| − ε k̂), k̂ ≥ 0                                    (3.74)

Three contact-aware extensions, each off by default (:mod:`.contact_aware`): a selection Σ(t)
of (3.77) switched by the sensed force (``contact_selection``), the integral states set at the
touch and conditional integration (``integral``) and a governed approach to known surfaces
(``approach``). With all three off the law is the seed's, operation for operation.

The integral states and k̂ advance by forward Euler over the control period after the command is
computed, so the command at t_k uses z_1(t_k) = Σ_{j<k} e_x(t_j) Δt.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import numpy as np

from ..model.engine_support import COMPILED
from ..model.errors import ParameterError, UnsupportedError
from ..model.interfaces import ControlOutput, FloatArray, Gain, Measurement, Reference
from ..model.robot import Robot
from ..model.validation import as_vector, diagonal, finite_vector, positive_scalar, real_numbers
from .adaptive_gain import AdaptiveGain
from .base import ControllerParams, NonNegativeGain
from .contact_aware import (
    ApproachGovernor,
    ApproachShaping,
    ContactSelection,
    ForceSelection,
    IntegralManagement,
)
from .impedance import Impedance, VariableC2, theorem6_margins
from .posture import NullSpacePosture
from .tasks import EndEffectorTask, Task

__all__ = ["ABSMCPIDParams", "ABSMCPID"]


@dataclass(frozen=True)
class ABSMCPIDParams(ControllerParams, tag="absmc-pid"):
    """Gains of the ABSMC-PID controller (docs/method.md §3–§5). Diagonal gains accept a scalar or
    vector (one entry per task axis).

    Parameters
    ----------
    c1 : c_1, 1/s.
    c2_bar : c̄_2 (the constant c_2), 1/s.
    impedance_inertia : M_d, kg; with c_1, c_2 it fixes the reported B_d(t), K_d(t) (3.65).
    force_gain : k_f, dimensionless (1 in the seed; M_d⁻¹ makes (3.48) exact at ṡ = 0).
    adaptation_gain : Γ of (3.74), 1/s... (N per m/s per s).
    leakage : ε of (3.74), 1/N·(m/s) (≥ 0).
    reaching_gain : W of (3.73), N·s/m.
    inertia_estimate : M̂_T, a constant p×p (or diagonal) matrix in kg; ``None`` uses the
        model's M_T at the measured state.
    variable_c2 : the schedule (3.77), or ``None`` for constant c_2 = c̄_2.
    exact_c2_rate : add the −ċ_2 z_2 term to ẍ_t that the seed's law (3.76) leaves out (with
        ``contact_selection``, ċ_2 includes the Σ̇ term of the switching; a touch moves Σ from
        1 to 0 in one control period, so the term is then a one-period pulse).
    k_hat0 : k̂(0), N (≥ 0).
    posture_stiffness : K_0 of the null-space posture torque (:mod:`.posture`), 1/s² (≥ 0;
        used when n > p); the torque is scaled by the model's M, so K_0 = ω_0² for every
        joint, whatever its inertia.
    posture_damping : D_0 of the null-space posture torque, 1/s (≥ 0; 2 ω_0 is critical).
    posture : q_0, rad (one entry per joint coordinate); ``None`` holds the first measured
        configuration.
    contact_selection : Σ(t) of (3.77) from the sensed force (:class:`~.contact_aware.
        ContactSelection`; needs ``variable_c2``, whose fixed Σ then marks the axes that may
        become contact axes), or ``None`` for the seed's fixed Σ.
    integral : management of z_1 (:class:`~.contact_aware.IntegralManagement`: conditional
        integration, and a reset at the touch, which needs ``contact_selection``), or ``None``
        for the seed's plain integral.
    approach : the governed approach to known surfaces (:class:`~.contact_aware.
        ApproachShaping`; end-effector tasks), or ``None``.
    """

    c1: Annotated[Gain, COMPILED]
    c2_bar: Annotated[Gain, COMPILED]
    impedance_inertia: Annotated[Gain, COMPILED]
    force_gain: Annotated[Gain, COMPILED] = 1.0
    adaptation_gain: Annotated[Gain, COMPILED] = 100.0
    leakage: Annotated[NonNegativeGain, COMPILED] = 0.1
    reaching_gain: Annotated[Gain, COMPILED] = 10.0
    inertia_estimate: Annotated[FloatArray | Sequence[Sequence[float]] | None, COMPILED] = None
    variable_c2: Annotated[VariableC2 | None, COMPILED] = None
    exact_c2_rate: Annotated[bool, COMPILED] = False
    k_hat0: Annotated[NonNegativeGain, COMPILED] = 0.0
    posture_stiffness: Annotated[NonNegativeGain, COMPILED] = 25.0
    posture_damping: Annotated[NonNegativeGain, COMPILED] = 10.0
    posture: Annotated[tuple[float, ...] | None, COMPILED] = None
    contact_selection: Annotated[ContactSelection | None, COMPILED] = None
    integral: Annotated[IntegralManagement | None, COMPILED] = None
    approach: Annotated[ApproachShaping | None, COMPILED] = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.inertia_estimate is not None:
            m = real_numbers("inertia_estimate", self.inertia_estimate)
            if m.ndim < 2:
                m = np.diag(np.atleast_1d(diagonal("inertia_estimate", m)))
            if m.shape[0] != m.shape[1] or not np.all(np.isfinite(m)):
                raise ParameterError(f"inertia_estimate must be a finite square matrix, "
                                     f"got shape {m.shape}")
            if not np.allclose(m, m.T) or np.linalg.eigvalsh(m)[0] <= 0:
                raise ParameterError("inertia_estimate must be symmetric positive definite")
            m.setflags(write=False)
            object.__setattr__(self, "inertia_estimate", m)
        if self.posture is not None:
            object.__setattr__(self, "posture",
                               tuple(finite_vector("posture", self.posture).tolist()))
        for name, kind in (("contact_selection", ContactSelection),
                           ("integral", IntegralManagement),
                           ("approach", ApproachShaping)):
            value = getattr(self, name)
            if value is not None and not isinstance(value, kind):
                raise ParameterError(f"{name} must be a {kind.__name__} or None, got {value!r}")
        if self.contact_selection is not None and self.variable_c2 is None:
            raise ParameterError("contact_selection switches the selection Σ of the variable "
                                 "c_2: give variable_c2 too (its Σ marks the possible contact "
                                 "axes)")
        if (self.integral is not None and self.integral.at_touch != "keep"
                and self.contact_selection is None):
            raise ParameterError(f"integral.at_touch = {self.integral.at_touch!r} acts when a "
                                 "contact begins, which contact_selection detects: give "
                                 "contact_selection too")

    def build(self, model: Robot, control_dt: float, task: Task) -> ABSMCPID:
        """The controller on ``task`` of the controller's ``model``."""
        return ABSMCPID(model, self, control_dt, task)

    def theorem6_margins(self, diagnostics: Mapping[str, FloatArray]
                         ) -> tuple[FloatArray, FloatArray] | None:
        """The Theorem 6 margins (i) and (ii) along a run, each (T, p), from its ``c2`` and
        ``c2_rate`` diagnostics (whose ċ_2 includes the switching of a sensed selection Σ(t))
        and these c_1 and M_d."""
        if not {"c2", "c2_rate"} <= set(diagnostics):
            return None
        return theorem6_margins(self.c1, diagnostics["c2"], diagnostics["c2_rate"],
                                self.impedance_inertia)

    def target_stiffness(self, p: int) -> FloatArray:
        """K_F = c_1 c̄_2 / k_f per axis (p,), N/m (for k_f in 1/kg; K_d / (M_d k_f) by (3.65)):
        at rest on the sliding surface of the constant c̄_2, c_1 c̄_2 e_x + k_f F_e = 0 (§3)."""
        gains = self.vectors(p)
        return gains["c1"] * gains["c2_bar"] / gains["force_gain"]

    @classmethod
    def from_impedance(cls, impedance: Impedance,
                       c1_root: Literal["larger", "smaller"] = "larger",
                       **kwargs: Any) -> ABSMCPIDParams:
        """Gains that realise ``impedance`` through (3.65); other parameters as keywords."""
        gains = impedance.gains(c1_root)
        return cls(c1=gains.c1, c2_bar=gains.c2, impedance_inertia=impedance.inertia, **kwargs)

    def vectors(self, p: int) -> dict[str, FloatArray]:
        """The diagonal gains broadcast to p-vectors (raises if a size does not match p)."""
        names = ("c1", "c2_bar", "impedance_inertia", "force_gain", "adaptation_gain",
                 "leakage", "reaching_gain", "k_hat0")
        out = {n: as_vector(n, getattr(self, n), p) for n in names}
        if self.variable_c2 is not None:
            out["selection"] = as_vector("selection", self.variable_c2.selection, p)
            out["eta"] = as_vector("eta", self.variable_c2.eta, p)
        shape = None if self.inertia_estimate is None else np.shape(self.inertia_estimate)
        if shape is not None and shape != (p, p):
            raise ParameterError(f"inertia_estimate is {shape}; the task space needs {p}x{p}")
        return out


class ABSMCPID:
    """The ABSMC-PID hybrid impedance controller on a task of the controller's robot model.

    Parameters
    ----------
    model
        The controller's robot model (nominal: no payload). Its state is the measurement.
    params
        Gains, see :class:`ABSMCPIDParams`.
    control_period
        Δt between calls to :meth:`step`, s; integrates z_1, ∫F_e and k̂.
    task
        What is controlled: by default the end-effector position
        (:class:`~hybrid_impedance.control.tasks.EndEffectorTask`); a
        :class:`~hybrid_impedance.control.tasks.JointTask` gives the joint-space controller.

    Attributes
    ----------
    diagnostics : logged per step, each a p-vector: ``s`` (3.64, m/s), ``k_hat`` (3.74, N),
        ``c2`` (3.77, 1/s), ``c2_rate`` (ċ_2, 1/s²), ``damping_d`` (B_d(t) of (3.85), N·s/m),
        ``stiffness_d`` (K_d(t) of (3.86), N/m); with a contact-aware option on, also
        :attr:`CONTACT_DIAGNOSTICS`.
    """

    DIAGNOSTICS = ("s", "k_hat", "c2", "c2_rate", "damping_d", "stiffness_d")
    CONTACT_DIAGNOSTICS = ("sigma", "z1", "approach_bound")
    """Logged too when a contact-aware option is on: Σ(t) (1 free, 0 contact), z_1 (m·s) and
    1 where the approach governor held the reference back on an axis, else 0."""

    def __init__(self, model: Robot, params: ABSMCPIDParams, control_period: float,
                 task: Task | None = None) -> None:
        self.params = params
        self.dt = positive_scalar("control_period", control_period)
        self.task: Task = task if task is not None else EndEffectorTask(model)
        self.model = model
        p = self.dim = self.task.dim
        g = params.vectors(p)
        self._c1, self._c2_bar, self._kf = g["c1"], g["c2_bar"], g["force_gain"]
        self._W = g["reaching_gain"]
        self.impedance_inertia = g["impedance_inertia"]
        self._schedule = params.variable_c2
        self._M_hat = params.inertia_estimate
        self.adaptive = AdaptiveGain(g["adaptation_gain"], g["leakage"], g["k_hat0"], self.dt)
        self._md_c1 = self.impedance_inertia * self._c1                # for (3.86)
        self._zero, self._ones = np.zeros(p), np.ones(p)
        self.posture = NullSpacePosture(model, self.task, params.posture_stiffness,
                                        params.posture_damping, params.posture)
        integral = params.integral or IntegralManagement(None)
        self._windup_limit, self._at_touch = integral.windup_limit, integral.at_touch
        self._contact_axes = (np.ones(p, dtype=bool) if params.variable_c2 is None
                              else g["selection"] == 0)
        self._selection = None if params.contact_selection is None else ForceSelection(
            params.contact_selection, self._contact_axes, self._c1, self.dt)
        self._approach = None
        if params.approach is not None:
            if not isinstance(self.task, EndEffectorTask):
                raise UnsupportedError("approach shaping bounds the end effector's approach "
                                       "to surfaces: use an end-effector task")
            self._approach = ApproachGovernor(params.approach, p, self.dt)
        self._aware = (self._selection is not None or self._approach is not None
                       or params.integral is not None)
        self.diagnostics = dict.fromkeys(self.DIAGNOSTICS + (self.CONTACT_DIAGNOSTICS
                                                             if self._aware else ()), p)
        self.z1 = np.zeros(p)
        self.force_integral = np.zeros(p)
        self.reset()

    @property
    def c1(self) -> FloatArray:
        return self._c1

    @property
    def k_hat(self) -> FloatArray:
        """The adaptive switching gain k̂ now, N."""
        return self.adaptive.value

    def reset(self) -> None:
        """Zero the integral states, set k̂ = k̂(0) and forget the held posture."""
        self.posture.reset()
        self.z1[:] = 0.0
        self.force_integral[:] = 0.0
        self.adaptive.reset()
        if self._selection is not None:
            self._selection.reset()
        if self._approach is not None:
            self._approach.reset()

    def step(self, measurement: Measurement, reference: Reference) -> ControlOutput:
        """One control step: τ = Jᵀ F_c with F_c from (3.76), then advance the integral states."""
        task, c1, kf, k_hat = self.task, self._c1, self._kf, self.adaptive.value
        task.update(measurement.q, measurement.v)
        if self._approach is not None:                    # the governed reference x_g
            reference = self._approach.govern(task.x, reference)
        x_d, xd_dot, xd_ddot = reference
        force = task.measured_force(measurement.force)
        e, e_dot = task.errors(x_d, xd_dot)               # e_x, ė_x
        selection, touched = self._selection, None
        if selection is not None:
            touched = selection.update(force)
            if not touched.any():
                touched = None
            elif self._at_touch != "keep":                # both integrals start afresh
                self.z1[touched] = 0.0
                self.force_integral[touched] = 0.0
        z2 = e + c1 * self.z1                             # (3.56)
        z2_dot = e_dot + c1 * e                           # (3.57), ż_1 = e_x
        c2: FloatArray
        c2_rate: FloatArray
        if self._schedule is None:
            c2, c2_rate = self._c2_bar, self._zero
        elif selection is None:
            c2, c2_rate = self._schedule.c2(self._c2_bar, z2, z2_dot)          # (3.77)
        else:                                             # (3.77) with the sensed Σ(t)
            c2, c2_rate = self._schedule.c2_switched(self._c2_bar, z2, z2_dot, selection.sigma,
                                                     selection.rate)
        if touched is not None and self._at_touch == "sliding":    # s = 0 at the touch
            self.force_integral[touched] = ((xd_dot - c1 * e - c2 * z2 - task.xdot)
                                            / kf)[touched]
        xt_dot = xd_dot - c1 * e - c2 * z2 - kf * self.force_integral      # (3.69)
        xt_ddot = xd_ddot - c2 * z2_dot - c1 * e_dot - kf * force           # (3.68)
        if self.params.exact_c2_rate:
            xt_ddot -= c2_rate * z2
        s = task.xdot - xt_dot                                              # (3.66)
        M_T, C_T, G_T = task.dynamics()
        M_hat = M_T if self._M_hat is None else self._M_hat
        F_c = (C_T @ xt_dot + G_T + force + M_hat @ xt_ddot
               - k_hat * np.sign(s) - self._W * s)                         # (3.76)
        null_space = self.posture.torque(measurement.q, measurement.v)
        if null_space is not None:                        # n > p: + μ_N, then + Nᵀ τ_0
            F_c += task.coupling
        tau = task.joint_torque(F_c)
        if null_space is not None:
            tau += null_space
        diagnostics = {
            "s": s, "k_hat": k_hat.copy(), "c2": c2, "c2_rate": c2_rate,
            "damping_d": self.impedance_inertia * (c1 + c2),               # (3.85)
            "stiffness_d": self._md_c1 * c2}                               # (3.86)
        if self._aware:
            diagnostics.update(
                sigma=self._ones if selection is None else selection.sigma.copy(),
                z1=self.z1.copy(),
                approach_bound=self._zero if self._approach is None
                else self._approach.bounded.astype(float))
        out = ControlOutput(tau, F_c, diagnostics)
        # advance the integral states and the adaptive gain (3.74) over the control period
        if self._windup_limit is None:
            self.z1 += self.dt * e
        else:                                             # conditional integration
            held = self._contact_axes & (np.abs(s) > self._windup_limit)
            self.z1 += self.dt * np.where(held, 0.0, e)
        self.force_integral += self.dt * force
        self.adaptive.advance(s)                                            # (3.74)
        return out
