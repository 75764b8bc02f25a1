"""Fixed-step integrators of the plant under a held torque, and the stability bound of explicit
integration against viscous joint friction."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..model.interfaces import FloatArray
from ..model.robot import Robot

__all__ = ["INTEGRATORS", "Acceleration", "Integrate", "rk4", "semi_implicit_euler",
           "stable_physics_dt"]

Acceleration = Callable[[FloatArray, FloatArray, FloatArray], FloatArray]
"""q̈(q, v, τ) of the plant, contact included."""
Integrate = Callable[[FloatArray, FloatArray], FloatArray]
"""q ⊕ δ on the configuration manifold."""


def semi_implicit_euler(acceleration: Acceleration, integrate: Integrate, q: FloatArray,
                        v: FloatArray, tau: FloatArray, h: float,
                        a: FloatArray) -> tuple[FloatArray, FloatArray]:
    """v ← v + h q̈(q, v), then q ← q ⊕ h v (symplectic Euler); ``a`` is q̈ at (q, v)."""
    v = v + h * a
    return integrate(q, h * v), v


def rk4(acceleration: Acceleration, integrate: Integrate, q: FloatArray, v: FloatArray,
        tau: FloatArray, h: float, a1: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Classical fourth-order Runge–Kutta on (q, v) under the held torque τ, with q ⊕ δ on the
    configuration manifold (plain addition for revolute and prismatic joints); ``a1`` is q̈ at
    (q, v)."""
    half = 0.5 * h
    v2 = v + half * a1
    a2 = acceleration(integrate(q, half * v), v2, tau)
    v3 = v + half * a2
    a3 = acceleration(integrate(q, half * v2), v3, tau)
    v4 = v + h * a3
    a4 = acceleration(integrate(q, h * v3), v4, tau)
    return (integrate(q, (h / 6.0) * (v + 2.0 * (v2 + v3) + v4)),
            v + (h / 6.0) * (a1 + 2.0 * (a2 + a3) + a4))


INTEGRATORS = {"semi-implicit-euler": semi_implicit_euler, "rk4": rk4}


def stable_physics_dt(plant: Robot, q: FloatArray) -> float:
    """Largest physics step (s) at which explicit integration stays stable against the plant's
    viscous joint friction at configuration q: ``2 / λ_max(M⁻¹ D)`` (inf without friction).

    Light distal links with URDF ``<dynamics damping>`` make this bound small: e.g. 0.14 ms for
    the xArm7's last joint (1.4e-4 kg·m² against 2 N·m·s/rad).
    """
    D = plant.joint_damping
    if not np.any(D > 0):
        return float("inf")
    M = pin.crba(plant.model, plant.data, np.asarray(q, dtype=float))
    rate = np.max(np.real(np.linalg.eigvals(np.linalg.solve(M, np.diag(D)))))
    return float(2.0 / rate)
