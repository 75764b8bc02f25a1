"""Sensors (docs/method.md §7): noisy joint positions, pseudo-differentiated velocities, a force
sensor.

All randomness comes from the ``numpy.random.Generator`` passed in, so seeded runs repeat bit for
bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated

import numpy as np

from ..model.engine_support import COMPILED
from ..model.filters import PseudoDifferentiator
from ..model.interfaces import FloatArray, Measurement
from ..model.validation import positive_scalar

if TYPE_CHECKING:
    from ..model.robot import Robot

__all__ = ["SensorParams", "PseudoDifferentiator", "Sensors"]


@dataclass(frozen=True)
class SensorParams:
    """Sensor models.

    Parameters
    ----------
    position_noise : half-width a of the uniform joint-position noise U(−a, a), rad
        (1e-4 rad in the thesis).
    velocity_time_constant : time constant T_f of the pseudo-differentiator s/(T_f s + 1), s.
    force_noise : standard deviation of Gaussian noise on each measured force axis, N.
    """

    position_noise: Annotated[float, COMPILED] = 1e-4
    velocity_time_constant: Annotated[float, COMPILED] = 0.005
    force_noise: Annotated[float, COMPILED] = 0.0

    def __post_init__(self) -> None:
        for name in ("position_noise", "velocity_time_constant", "force_noise"):
            object.__setattr__(self, name, positive_scalar(
                name, getattr(self, name), allow_zero=name != "velocity_time_constant"))


def _vector_integrate(q: FloatArray, dq: FloatArray) -> FloatArray:
    return q + dq


def _vector_difference(q0: FloatArray, q1: FloatArray) -> FloatArray:
    return q1 - q0


class Sensors:
    """The sensor suite that produces a :class:`Measurement` from the true plant state.

    Parameters
    ----------
    params : sensor models.
    n : number of joints (velocity dimension).
    period : control (sample) period, s.
    rng : the random generator all noise is drawn from.
    robot : gives ⊕ and ⊖ on the configuration manifold when the robot has continuous joints
        (noise is drawn per joint, in the tangent space); plain vectors when omitted.
    """

    def __init__(self, params: SensorParams, n: int, period: float,
                 rng: np.random.Generator, robot: Robot | None = None) -> None:
        self.params = params
        self.rng = rng
        self.n = n
        self._integrate = robot.integrate if robot is not None else _vector_integrate
        difference = robot.difference if robot is not None else _vector_difference
        self.differentiator = PseudoDifferentiator(params.velocity_time_constant, period,
                                                   difference)
        self.measurement = Measurement(0.0, np.zeros(0), np.zeros(n), np.zeros(3))

    def _noisy_position(self, q: FloatArray) -> None:
        a = self.params.position_noise
        self.measurement.q = self._integrate(q, self.rng.uniform(-a, a, self.n)) if a else q.copy()

    def reset(self, q0: FloatArray) -> None:
        """Start the velocity filter from a first noisy sample of q0 (estimate 0)."""
        self._noisy_position(q0)
        self.differentiator.reset(self.measurement.q, self.n)

    def measure(self, t: float, q: FloatArray, force: FloatArray) -> Measurement:
        """Sample the sensors at time t (s) for true positions q (rad) and true force F_e (N)."""
        m = self.measurement
        m.t = t
        self._noisy_position(q)
        m.v = self.differentiator.update(m.q).copy()
        sigma = self.params.force_noise
        m.force[:] = force + self.rng.normal(0.0, sigma, force.shape) if sigma else force
        return m
