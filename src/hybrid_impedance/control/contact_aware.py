"""Contact-aware options of ABSMC-PID: extensions of the seed's law, each off by default.

The seed fixes the selection Σ of (3.77) for the whole run and leaves the integral state and
the approach to the environment to the law itself. On the thesis scenario this costs most of
the halving of the impact force it reports (README, "Why the impact halves"): the weak
reaching law (3.73) lets the arm lag its target on the way down, z_1 winds up, the term
−c_1 c_2 z_1 of (3.69) drives the arm into the surface at 0.5–0.9 m/s far from the sliding
surface, and the fixed Σ = diag(0, 1, 0) makes x and z soft in free motion too. Three options
address one cause each; every one is a frozen dataclass of simple fields, a field of
:class:`~hybrid_impedance.control.absmc_pid.ABSMCPIDParams` (``None`` = off):

* :class:`ContactSelection` — Σ(t) from the sensed force (docs/method.md §5: "selecting Σ_i from the
  sensed force is an extension"), the time-varying selection matrix of hybrid position/force
  control (M. H. Raibert, J. J. Craig, "Hybrid position/force control of manipulators",
  ASME J. Dyn. Syst. Meas. Control 103(2), 1981), switched by a force threshold with
  hysteresis and a dwell time, re-stiffened at a rate that keeps Theorem 6's margin (ii);
* :class:`IntegralManagement` — conditional integration of z_1 far from the sliding surface
  (K. J. Åström, L. Rundqwist, "Integrator windup and how to avoid it", ACC 1989) and a reset
  of the integral states at the touch (Y. Peng, D. Vrančić, R. Hanus, "Anti-windup, bumpless,
  and conditioned transfer techniques for PID controllers", IEEE Control Systems 16(4), 1996),
  optionally to s = 0, the initial condition of integral sliding mode (V. Utkin, J. Shi,
  "Integral sliding mode in systems operating under uncertainty conditions", IEEE CDC 1996);
* :class:`ApproachShaping` — a reference governor (E. G. Gilbert, I. Kolmanovsky, "Nonlinear
  tracking control in the presence of state and control constraints: a generalized reference
  governor", Automatica 38(12), 2002) that holds the commanded approach to known surfaces to
  the velocity damper of B. Faverjon, P. Tournassoud ("A local based approach for path
  planning of manipulators with a high number of degrees of freedom", IEEE ICRA 1987) with a
  non-zero contact speed, chosen as in power-and-force limiting (ISO/TS 15066:2016:
  v_max = F_max / √(m k) for a mass m meeting a stiffness k).

Each option's runtime object is built by the controller for its p task axes and works per
axis on vectors.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np

from ..model.engine_support import COMPILED
from ..model.errors import ParameterError
from ..model.interfaces import FloatArray, Reference
from ..model.validation import positive_scalar, validated_text

__all__ = ["ContactSelection", "IntegralManagement", "ApproachSurface", "ApproachShaping",
           "ForceSelection", "ApproachGovernor"]

_AXES = "xyz"


@dataclass(frozen=True)
class ContactSelection:
    """Force-sensed selection Σ(t) of the variable c_2 (3.77) (docs/method.md §5's extension).

    An axis i that the schedule's fixed selection marks as a contact axis (Σ_i = 0 in
    :class:`~hybrid_impedance.control.impedance.VariableC2`; an axis with Σ_i = 1 stays free)
    is a *free* axis, Σ_i(t) = 1 and c_2,i = c̄_2,i (stiff tracking), until the measured force
    along it reaches ``force_on``; from that control step on it is a *contact* axis,
    Σ_i(t) = 0 and the soft c_2,i(z_2) of (3.77), until the force has stayed below
    ``force_off`` for ``dwell`` seconds (a bounce shorter than that keeps the axis soft; so
    does resting on the surface with almost no force for a while, as (3.77) does right after a
    touch, where K_d ≈ M_d c_1 c̄_2 η z_2² ≈ 0). Then Σ_i jumps to ``stiffen_from`` and grows
    as Σ̇_i = ρ c_1,i Σ_i (ρ = ``stiffen_rate``) until it is 1 again.

    The rate Σ̇ enters ċ_2 (logged as ``c2_rate``, used by ``exact_c2_rate`` and by the
    Theorem 6 margins): ċ_2 = (1 − Σ) c̄_2 2 η z_2 ż_2 E + Σ̇ c̄_2 E with E = e^{−η z_2²}.
    Softening (Σ̇ < 0, one control period) only raises Theorem 6's margin (ii). Stiffening at
    Σ̇ = ρ c_1 Σ leaves of (ii)'s c_1 c_2 − ċ_2 the part c_1 c̄_2 ((1 − E) + (1 − ρ) Σ E) minus
    the (3.90) term of the seed's own law, which is positive for ρ < 1: stiffening never
    makes the margin negative, except in the control period of the jump to ``stiffen_from``.
    A linear ramp would instead hold (ii) negative for about 1/c_1 at every release. Full
    stiffness returns ln(1/``stiffen_from``) / (ρ c_1) after the jump (0.3 s on the thesis's
    z axis with the defaults).

    Parameters
    ----------
    force_on : |F_e,i| at which axis i becomes a contact axis, N (> 0).
    force_off : |F_e,i| below which a contact axis may be released, N (≥ 0, ≤ force_on:
        the hysteresis band).
    dwell : time the force must stay below ``force_off`` before the axis is free again, s
        (≥ 0).
    stiffen_from : Σ_i right after a release, in (0, 1].
    stiffen_rate : ρ, the rate of Σ's growth as a fraction of c_1, in (0, 1).
    """

    force_on: Annotated[float, COMPILED] = 1.0
    force_off: Annotated[float, COMPILED] = 0.1
    dwell: Annotated[float, COMPILED] = 0.2
    stiffen_from: Annotated[float, COMPILED] = 0.05
    stiffen_rate: Annotated[float, COMPILED] = 0.5

    def __post_init__(self) -> None:
        for name, zero in (("force_on", False), ("force_off", True), ("dwell", True),
                           ("stiffen_from", False), ("stiffen_rate", False)):
            object.__setattr__(self, name, positive_scalar(name, getattr(self, name),
                                                           allow_zero=zero))
        if self.force_off > self.force_on:
            raise ParameterError(f"force_off = {self.force_off:g} N is above force_on = "
                                 f"{self.force_on:g} N; the release threshold must not exceed "
                                 "the touch threshold")
        if self.stiffen_from > 1:
            raise ParameterError(f"stiffen_from must be in (0, 1], got {self.stiffen_from:g}")
        if self.stiffen_rate >= 1:
            raise ParameterError(f"stiffen_rate must be in (0, 1) to keep Theorem 6's margin "
                                 f"(ii) positive while stiffening, got {self.stiffen_rate:g}")


@dataclass(frozen=True)
class IntegralManagement:
    """Management of the integral state z_1 = ∫e_x dt (3.52), so that the arm meets the
    environment near the sliding surface.

    Far from the sliding surface (the reaching phase, where the weak reaching law (3.73) lets
    the arm lag its target), integrating e_x winds z_1 up, and the term −c_1 c_2 z_1 of the
    target velocity (3.69) then drives the arm into the surface faster than the impedance
    asks. Two remedies, each documented in the PID anti-windup literature, on the contact
    axes (those the schedule's fixed Σ marks 0; every axis with constant c_2):

    * conditional integration (Åström and Rundqwist 1989; Visioli, "Practical PID control",
      2006): z_1,i is integrated only while |s_i| ≤ ``windup_limit``;
    * a reset at the touch (Peng, Vrančić and Hanus 1996; needs :class:`ContactSelection`,
      which detects it): ``at_touch = "reset"`` sets z_1,i = 0 and ∫F_e,i = 0 when the contact
      of axis i begins (both start afresh: z_2,i = e_x,i, so c_2,i of (3.77) starts soft, and
      s_i = ė_x,i + (c_1 + c_2) e_x,i; resetting z_1 alone would leave the ∫F_e of an earlier
      contact, which z_1 balanced, to throw s off by c_1 c_2 z_1); ``"sliding"`` sets
      z_1,i = 0 and ∫F_e,i so that s_i = 0 at the touch, integral sliding mode's initial
      condition (Utkin and Shi 1996: the arm starts on the sliding surface, ẋ_t,i = ẋ_i,
      and the impedance (3.48) holds from the impact on).

    Parameters
    ----------
    windup_limit : |s| (m/s) above which z_1 is not integrated, or ``None`` to integrate
        always (> 0).
    at_touch : ``"keep"``, ``"reset"`` or ``"sliding"``, as above.
    """

    windup_limit: Annotated[float | None, COMPILED] = 0.5
    at_touch: Annotated[Literal["keep", "reset", "sliding"], COMPILED] = "keep"

    def __post_init__(self) -> None:
        if self.windup_limit is not None:
            object.__setattr__(self, "windup_limit",
                               positive_scalar("windup_limit", self.windup_limit))
        value = validated_text("at_touch", self.at_touch)
        if value not in ("keep", "reset", "sliding"):
            raise ParameterError(f"at_touch must be 'keep', 'reset' or 'sliding', got "
                                 f"{value!r}")


@dataclass(frozen=True)
class ApproachSurface:
    """A planar face of the environment whose position the controller knows.

    Parameters
    ----------
    face : the face's outward normal, as :data:`~hybrid_impedance.plant.contact.FACE_NAMES`
        (``"+z"``: the top of a table, approached moving down; ``"+x"``: a face looking
        along +x, approached moving along −x).
    position : the face's coordinate along its axis, world frame, m.
    """

    face: Annotated[str, COMPILED]
    position: Annotated[float, COMPILED]

    def __post_init__(self) -> None:
        face = self.face
        if not isinstance(face, str) or len(face) != 2 or face[0] not in "+-" \
                or face[1] not in _AXES:
            raise ParameterError(f"face must be one of +x, -x, +y, -y, +z, -z, got {face!r}")
        position = self.position
        if (isinstance(position, (bool, np.bool_))
                or not isinstance(position, (int, float, np.integer, np.floating))
                or not np.isfinite(position)):
            raise ParameterError(f"surface position must be a finite number (m), got "
                                 f"{position!r}")
        object.__setattr__(self, "position", float(position))

    @property
    def axis(self) -> int:
        return _AXES.index(self.face[1])

    @property
    def normal(self) -> float:
        """The outward normal's sign along :attr:`axis`."""
        return 1.0 if self.face[0] == "+" else -1.0


@dataclass(frozen=True)
class ApproachShaping:
    """Approach shaping: the commanded motion may approach known surfaces no faster than a
    velocity damper allows.

    The controller runs its law (3.56)–(3.76) on a governed reference x_g instead of x_d
    along the normal axis of each surface (a reference governor: the law is unchanged, only
    what it is asked to track). Along that axis x_g follows x_d, ẋ_g = ẋ_d + (x_d − x_g)/T,
    except that it may approach the face no faster than v_b(d) = v_c + max(d, 0)/T, where
    d is x_g's distance outside the face along its outward normal n (v_c =
    ``contact_speed``, T = ``time_constant``): Faverjon and Tournassoud's velocity damper, with
    a non-zero speed at the face and inside it, so that the reference closes in on the face
    exponentially, meets it at v_c and presses into it at v_c. Moving away from the face, and
    wherever x_d itself is slower, x_g = x_d. x_g starts at the measured position (the
    governor starts where the arm is). A mass m meeting a stiffness k at speed v peaks near
    v √(m k): choose v_c for the force you accept (ISO/TS 15066's v_max = F_max / √(m k)).
    The target velocity ẋ_t (3.69) adds −c_1 e_x − c_2 z_2 to ẋ_g, so the arm meets the face
    near v_c only if it tracks x_g closely; how closely is measured (``metrics.summary``'s
    ``impact_speed_z``). The run's logged task error stays the error to x_d, the reference the
    user asked for.

    Parameters
    ----------
    surfaces : the faces, each an :class:`ApproachSurface` (at most one per axis).
    contact_speed : approach speed v_c allowed at and inside the surface, m/s (> 0).
    time_constant : T of the damper and of x_g's return to x_d, s (> 0).
    """

    surfaces: Annotated[tuple[ApproachSurface, ...], COMPILED]
    contact_speed: Annotated[float, COMPILED] = 0.05
    time_constant: Annotated[float, COMPILED] = 0.2

    def __post_init__(self) -> None:
        surfaces = tuple(self.surfaces)
        if not surfaces or not all(isinstance(s, ApproachSurface) for s in surfaces):
            raise ParameterError(f"approach shaping needs one or more ApproachSurface, got "
                                 f"{self.surfaces!r}")
        axes = [s.axis for s in surfaces]
        if len(set(axes)) != len(axes):
            raise ParameterError(f"approach shaping takes at most one surface per axis, got "
                                 f"faces {[s.face for s in surfaces]}")
        object.__setattr__(self, "surfaces", surfaces)
        for name in ("contact_speed", "time_constant"):
            object.__setattr__(self, name, positive_scalar(name, getattr(self, name)))


class ForceSelection:
    """Runtime Σ(t) of :class:`ContactSelection` on p task axes.

    Parameters
    ----------
    params : the thresholds and the stiffening.
    candidates : (p,) True on the axes that may become contact axes (Σ_i = 0 in the fixed
        schedule).
    c1 : (p,) c_1, 1/s (sets the stiffening rate).
    period : control period Δt, s.

    Attributes
    ----------
    sigma : (p,) Σ(t) now, 1 free, 0 contact (in between while it stiffens).
    rate : (p,) Σ̇ over the last control period, 1/s.
    in_contact : (p,) the contact state of each axis.
    """

    def __init__(self, params: ContactSelection, candidates: np.ndarray, c1: FloatArray,
                 period: float) -> None:
        self.params, self.period = params, period
        self.candidates = np.asarray(candidates, dtype=bool)
        p = self.candidates.size
        self._growth = np.exp(params.stiffen_rate * np.asarray(c1, dtype=float) * period)
        self.sigma, self.rate = np.ones(p), np.zeros(p)
        self.in_contact = np.zeros(p, dtype=bool)
        self._quiet = np.zeros(p)

    def reset(self) -> None:
        """Every axis free."""
        self.sigma = np.ones_like(self.sigma)
        self.rate = np.zeros_like(self.rate)
        self.in_contact = np.zeros_like(self.in_contact)
        self._quiet = np.zeros_like(self._quiet)

    def update(self, force: FloatArray) -> np.ndarray:
        """Advance Σ(t) with the measured force F_e (N, along the task axes); returns the mask
        of the axes whose contact began at this step."""
        prm, magnitude = self.params, np.abs(force)
        touched = self.candidates & ~self.in_contact & (magnitude >= prm.force_on)
        self._quiet = np.where(magnitude < prm.force_off, self._quiet + self.period, 0.0)
        released = self.in_contact & (self._quiet >= prm.dwell - 1e-12)
        self.in_contact = (self.in_contact | touched) & ~released
        previous = self.sigma
        stiffening = np.maximum(previous, prm.stiffen_from) * self._growth
        self.sigma = np.where(self.in_contact, 0.0, np.minimum(stiffening, 1.0))
        self.rate = (self.sigma - previous) / self.period
        return touched


class ApproachGovernor:
    """Runtime reference governor of :class:`ApproachShaping` on an end-effector task.

    Attributes
    ----------
    bounded : (p,) True on the axes where the damper held x_g back at the last step.
    """

    def __init__(self, params: ApproachShaping, dim: int, period: float) -> None:
        self.surfaces = [(s.axis, s.normal, s.position) for s in params.surfaces]
        self.period = period
        self._speed, self._inverse_t = params.contact_speed, 1.0 / params.time_constant
        self.position: FloatArray | None = None
        self.bounded = np.zeros(dim, dtype=bool)

    def reset(self) -> None:
        """Start again from the next measured position."""
        self.position = None

    def govern(self, x: FloatArray, reference: Reference) -> Reference:
        """The governed reference (x_g, ẋ_g, ẍ_g) for the measured task position x (m) and the
        reference (x_d, ẋ_d, ẍ_d); advances x_g over the control period."""
        x_d, xd_dot, xd_ddot = reference
        if self.position is None:
            self.position = np.array([x[axis] for axis, _, _ in self.surfaces], dtype=float)
        x_g, xg_dot, xg_ddot = x_d.copy(), xd_dot.copy(), xd_ddot.copy()
        inverse_t = self._inverse_t
        for i, (axis, n, face) in enumerate(self.surfaces):
            r = self.position[i]
            rate = xd_dot[axis] + inverse_t * (x_d[axis] - r)
            distance = n * (r - face)
            bound = self._speed + inverse_t * max(distance, 0.0)
            self.bounded[axis] = -n * rate > bound
            if self.bounded[axis]:
                rate = -n * bound
                acceleration = -inverse_t * rate if distance > 0.0 else 0.0
            else:
                acceleration = xd_ddot[axis] + inverse_t * (xd_dot[axis] - rate)
            x_g[axis], xg_dot[axis], xg_ddot[axis] = r, rate, acceleration
            self.position[i] = r + self.period * rate
        return Reference(x_g, xg_dot, xg_ddot)
