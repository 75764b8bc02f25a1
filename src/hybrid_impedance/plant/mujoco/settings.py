"""`MujocoSettings`: how the MuJoCo plant makes contact.

Needs no ``mujoco``: every scenario carries these settings (``Scenario.mujoco``), and only the
``"mujoco"`` engine reads them. The time step and the integrator are not among them: every plant
steps with the scenario's :class:`~hybrid_impedance.plant.simulation.SimulationParams`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ...model.errors import ParameterError
from ...model.validation import positive_scalar, real_numbers

__all__ = ["MujocoSettings", "CONTACT_MODES"]

ContactMode = Literal["penalty", "native"]
CONTACT_MODES = ("penalty", "native")


@dataclass(frozen=True)
class MujocoSettings:
    """The MuJoCo plant's settings (used by ``engine="mujoco"`` only; the Python engine ignores
    them).

    Parameters
    ----------
    contact : ``"penalty"``: the scenario's box obstacles push on the end-effector point with
        the toolkit's own penalty force (:class:`~hybrid_impedance.plant.contact.ContactModel`),
        evaluated at the true state before every MuJoCo step and held over it (the
        cross-check mode). ``"native"``: the obstacles are MuJoCo box geoms, the end effector a
        sphere geom of radius ``ee_radius``, and MuJoCo's soft-constraint solver makes the
        contact, with friction; the obstacles' ``stiffness`` and ``damping`` are then unused.
        MuJoCo holds the penalty force over its step (the Python plant's RK4 evaluates it at
        every stage), so the cross-check needs a fine ``simulation.physics_dt``: at 5e-5 s the
        thesis pair's figures agree with the Python plant's within 1 % (at 1 ms the torque
        norms differ by up to about 30 %).
    solref : native contact: MuJoCo's ``solref`` (time constant s, damping ratio), MuJoCo's
        default (0.02 s, 1: a critically damped constraint); two non-positive numbers give
        MuJoCo's direct form (−stiffness, −damping).
    solimp : native contact: MuJoCo's ``solimp`` (d_0, d_width, width m, midpoint, power),
        MuJoCo's default (0.9, 0.95, 0.001 m, 0.5, 2).
    friction : native contact: sliding friction coefficient μ (0: frictionless; condim 3, and
        condim 1 for μ = 0).
    cone : native contact: MuJoCo's friction cone, ``"elliptic"`` (the Coulomb cone) or
        ``"pyramidal"`` (MuJoCo's default, a four-sided approximation).
    ee_radius : native contact: radius of the end-effector sphere, m. The boxes are shrunk by
        it on every side, so that contact begins when the end-effector point reaches a face, as
        in penalty mode (every half extent must exceed it).
    """

    contact: ContactMode = "penalty"
    solref: tuple[float, float] = (0.02, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0)
    friction: float = 1.0
    cone: Literal["pyramidal", "elliptic"] = "pyramidal"
    ee_radius: float = 0.005

    def __post_init__(self) -> None:
        for name, options in (("contact", CONTACT_MODES), ("cone", ("elliptic", "pyramidal"))):
            if getattr(self, name) not in options:
                raise ParameterError(f"mujoco.{name} must be one of {', '.join(options)}, got "
                                     f"{getattr(self, name)!r}")
        object.__setattr__(self, "ee_radius", positive_scalar("mujoco.ee_radius",
                                                              self.ee_radius))
        object.__setattr__(self, "friction",
                           positive_scalar("mujoco.friction", self.friction, allow_zero=True))
        solref = _numbers("mujoco.solref", self.solref, 2)
        if not (np.all(solref > 0) or np.all(solref <= 0)):
            raise ParameterError(f"mujoco.solref must be (time constant, damping ratio) > 0 or "
                                 f"(-stiffness, -damping) <= 0, got {list(self.solref)}")
        solimp = _numbers("mujoco.solimp", self.solimp, 5)
        d0, dwidth, width, midpoint, power = solimp
        if not (0 < d0 < 1 and 0 < dwidth < 1 and width > 0 and 0 < midpoint < 1
                and power >= 1):
            raise ParameterError(f"mujoco.solimp must be (d_0, d_width in (0, 1), width > 0 m, "
                                 f"midpoint in (0, 1), power >= 1), got {list(self.solimp)}")
        object.__setattr__(self, "solref", tuple(solref.tolist()))
        object.__setattr__(self, "solimp", tuple(solimp.tolist()))


def solref_problem(solref: tuple[float, float], dt: float) -> str | None:
    """Why MuJoCo cannot integrate the contact ``solref`` at the step ``dt`` (s), or None: a
    time constant of at least two steps (MuJoCo would silently raise a shorter one to that),
    and in the direct form a stiffness and a damping no stiffer than that time constant
    (k ≤ 1/(2 dt)², b ≤ 1/dt), so that an absurd magnitude is refused rather than run as a
    contact of 1e299 N."""
    if solref[0] > 0:
        if solref[0] < 2 * dt * (1 - 1e-9):
            return (f"mujoco.solref time constant {solref[0]:g} s is shorter than two MuJoCo "
                    f"steps (2 x simulation.physics_dt = {2 * dt:g} s), which MuJoCo would "
                    "silently use instead; give at least that, or lower simulation.physics_dt")
        return None
    stiffness, damping = -solref[0], -solref[1]
    if stiffness > 1 / (2 * dt) ** 2 or damping > 1 / dt:
        return (f"mujoco.solref (-stiffness, -damping) = {list(solref)} is stiffer than MuJoCo "
                f"can integrate at simulation.physics_dt = {dt:g} s (at most stiffness "
                f"{1 / (2 * dt) ** 2:.3g}, damping {1 / dt:.3g}); give a softer contact or "
                "lower simulation.physics_dt")
    return None


def _numbers(name: str, value: object, size: int) -> np.ndarray:
    arr = real_numbers(name, value)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be {size} finite numbers, got {value!r}")
    return arr
