"""Task-space references returning (x_d, ẋ_d, ẍ_d), evaluated on whole time grids at once.

Every reference a :class:`~hybrid_impedance.experiments.scenario.Scenario` holds is a frozen
dataclass of the ``"trajectory"`` family (:class:`TrajectorySpec`), written with its type tag,
so a user's own trajectory class saves and rebuilds like a controller::

    @dataclass(frozen=True)
    class Ramp(TrajectorySpec, tag="ramp"):
        start: tuple[float, ...]
        rate: tuple[float, ...]                     # m/s

        def sample(self, t):
            t = np.asarray(t, dtype=float)[:, None]
            rate = np.array(self.rate)
            return np.array(self.start) + rate * t, rate + 0 * t, 0 * t * rate

Each reference says whose coordinates it gives (``space``, the tag of the task: ``"ee-position"``
by default, ``"ee-pose"``, ``"joints"``), so a scenario refuses a reference in metres on a task
in radians.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model.errors import ParameterError
from ..model.interfaces import FloatArray, Trajectory
from ..model.serialization import Tagged
from ..model.validation import positive_scalar, real_numbers, validated_text

__all__ = ["Trajectory", "TrajectorySpec", "CosineTrajectory", "BlendedTrajectory",
           "thesis_reference"]


def _vector(name: str, value: Any) -> FloatArray:
    arr = np.atleast_1d(real_numbers(name, value))
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be a finite vector, got {value!r}")
    return arr


@dataclass(frozen=True)
class TrajectorySpec(Tagged, ABC, family="trajectory", stands_for=Trajectory):
    """Base of every reference a scenario can hold (the ``Trajectory`` protocol, registered by
    a type tag).

    Parameters
    ----------
    space : the tag of the task whose coordinates the reference gives (keyword only):
        ``"ee-position"`` (m, the default), ``"ee-pose"`` (m, then a rotation vector in rad) or
        ``"joints"`` (rad, or m for a prismatic joint), or a task of your own.
    """

    space: str = field(default="ee-position", kw_only=True)

    def __post_init__(self) -> None:
        validated_text("space", self.space)

    @abstractmethod
    def sample(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions, velocities and accelerations at the times ``t`` (s), each (T, p)."""


@dataclass(frozen=True)
class CosineTrajectory(TrajectorySpec, tag="cosine"):
    """Per axis ``x_d,i(t) = offset_i + amplitude_i cos(ω_i t + φ_i)``.

    Parameters
    ----------
    offset : in the task's units (m, rad). amplitude : same units. angular_frequency : ω,
        rad/s. phase : φ, rad. space : see :class:`TrajectorySpec`.
    """

    offset: tuple[float, ...]
    amplitude: tuple[float, ...]
    angular_frequency: tuple[float, ...] | float = 1.0
    phase: tuple[float, ...] | float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        p = _vector("offset", self.offset).size
        for name in ("offset", "amplitude", "angular_frequency", "phase"):
            arr = _vector(name, getattr(self, name))
            if arr.size not in (1, p):
                raise ParameterError(f"{name} has {arr.size} entries but offset has {p}; give "
                                     f"{p} entries (one per coordinate) or one for all")
            object.__setattr__(self, name, tuple(float(a) for a in np.broadcast_to(arr, (p,))))

    def sample(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        t = np.asarray(t, dtype=float)[:, None]
        w, a = np.array(self.angular_frequency), np.array(self.amplitude)
        arg = w * t + np.array(self.phase)
        c, s = np.cos(arg), np.sin(arg)
        return np.array(self.offset) + a * c, -a * w * s, -a * w * w * c


def thesis_reference() -> CosineTrajectory:
    """(3.94): ``x_d = [0.1 cos t + 0.2, 0.1 cos t + 0.2, 0.3]`` m."""
    return CosineTrajectory(offset=(0.2, 0.2, 0.3), amplitude=(0.1, 0.1, 0.0))


@dataclass(frozen=True)
class BlendedTrajectory(TrajectorySpec, tag="blended"):
    """Blend from a fixed start position into a target trajectory over ``duration`` seconds.

    ``x = x_0 + β(t/T)(x_target − x_0)`` with the quintic smoothstep β(u) = 10u³ − 15u⁴ + 6u⁵
    (β, β̇ and β̈ continuous; β = 1 after T), so ẋ and ẍ start at zero from rest. Its ``space``
    is the target's.
    """

    target: Trajectory
    start: tuple[float, ...]
    duration: float
    space: str = field(default="", init=False)

    def __post_init__(self) -> None:
        if not isinstance(self.target, TrajectorySpec):
            raise ParameterError(f"the blend's target must be a registered trajectory (a "
                                 f"TrajectorySpec), got {type(self.target).__name__}")
        object.__setattr__(self, "space", self.target.space)
        object.__setattr__(self, "start", tuple(float(a) for a in _vector("start", self.start)))
        object.__setattr__(self, "duration", positive_scalar("blend duration", self.duration))

    def sample(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        t = np.asarray(t, dtype=float)
        xt, vt, at = self.target.sample(t)
        T = self.duration
        u = np.clip(t / T, 0.0, 1.0)[:, None]
        inside = (t < T)[:, None]
        beta = u**3 * (10 - 15 * u + 6 * u**2)
        dbeta = np.where(inside, 30 * u**2 * (1 - u) ** 2 / T, 0.0)
        ddbeta = np.where(inside, 60 * u * (1 - u) * (1 - 2 * u) / T / T, 0.0)
        delta = xt - np.array(self.start)
        return (np.array(self.start) + beta * delta,
                dbeta * delta + beta * vt,
                ddbeta * delta + 2 * dbeta * vt + beta * at)
