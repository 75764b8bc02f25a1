"""Penalty contact of the end-effector point with box obstacles (docs/method.md §7, (3.95)).

Inside a box, the point is pushed out through the face it is nearest to, with a force along that
face's outward normal n of magnitude ``f_n = max(0, K d − D ẋ·n)`` (d the depth below that
face, K the stiffness, D an optional damping that never pulls). Following docs/method.md §1, the
force on the *environment* is ``F_e = −f_n n``; the plant receives ``−Jᵀ F_e``. For the thesis
surface
(top face, n = +z) this is ``F_e,z = K (z − z_e)`` for z < z_e, exactly (3.95).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np

from ..model.engine_support import COMPILED
from ..model.validation import ParameterError, positive_scalar, real_numbers, validated_text

__all__ = ["BoxObstacle", "ContactModel", "FACE_NAMES"]

FACE_NAMES = ("-x", "+x", "-y", "+y", "-z", "+z")
"""Face index → name: face 2a is the −a face, face 2a+1 the +a face of axis a."""


@dataclass(frozen=True)
class BoxObstacle:
    """An axis-aligned box the end effector can press into.

    Parameters
    ----------
    name : label used in plots and logs.
    center : box centre in the world frame, m.
    half_extents : half side lengths, m (> 0).
    stiffness : penalty stiffness K along the face normal, N/m (> 0).
    damping : penalty damping D along the face normal, N·s/m (≥ 0).
    intended_face : the face the end effector is meant to touch, one of :data:`FACE_NAMES`
        (e.g. ``"+z"``, the top of a table), or ``None`` for any; the impact metrics count
        only contacts on it (a landing on a wall's top is not the wall's impact), and report
        whether every contact was made there (docs/method.md §9).
    """

    name: Annotated[str, COMPILED]
    center: Annotated[tuple[float, float, float], COMPILED]
    half_extents: Annotated[tuple[float, float, float], COMPILED]
    stiffness: Annotated[float, COMPILED]
    damping: Annotated[float, COMPILED] = 0.0
    intended_face: Annotated[str | None, COMPILED] = None

    def __post_init__(self) -> None:
        validated_text("obstacle name", self.name)
        for field_name in ("center", "half_extents"):
            arr = real_numbers(f"obstacle {self.name!r}: {field_name}",
                               getattr(self, field_name))
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise ParameterError(f"obstacle {self.name!r}: {field_name} must be 3 finite "
                                     f"numbers, got {getattr(self, field_name)!r}")
            object.__setattr__(self, field_name, tuple(float(a) for a in arr))
        if min(self.half_extents) <= 0:
            raise ParameterError(f"obstacle {self.name!r}: half_extents must be > 0")
        object.__setattr__(self, "stiffness",
                           positive_scalar(f"obstacle {self.name!r} stiffness", self.stiffness))
        object.__setattr__(self, "damping", positive_scalar(
            f"obstacle {self.name!r} damping", self.damping, allow_zero=True))
        face = validated_text(f"obstacle {self.name!r} intended_face", self.intended_face,
                              optional=True)
        if face is not None and face not in FACE_NAMES:
            raise ParameterError(f"obstacle {self.name!r}: intended_face must be one of "
                                 f"{list(FACE_NAMES)} or none, got {face!r}")

    @classmethod
    def from_bounds(cls, name: str, lower, upper, stiffness: float, damping: float = 0.0,
                    intended_face: str | None = None) -> BoxObstacle:
        """A box given by its lower and upper corners, m."""
        lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        return cls(name, tuple(0.5 * (lower + upper)), tuple(0.5 * (upper - lower)),
                   stiffness, damping, intended_face)

    def face_position(self, face: str) -> float:
        """The coordinate of a face (one of :data:`FACE_NAMES`) along its axis, m."""
        axis = "xyz".index(face[1])
        return float(self.upper[axis] if face[0] == "+" else self.lower[axis])

    @property
    def lower(self) -> np.ndarray:
        return np.subtract(self.center, self.half_extents)

    @property
    def upper(self) -> np.ndarray:
        return np.add(self.center, self.half_extents)


class ContactModel:
    """Sum of the penalty forces of several box obstacles on one point.

    After each :meth:`force` call, ``faces[i]`` is the face index (see :data:`FACE_NAMES`) of
    obstacle i the point is in contact with, or −1.
    """

    def __init__(self, obstacles: tuple[BoxObstacle, ...] | list[BoxObstacle]) -> None:
        self.obstacles = tuple(obstacles)
        self._boxes = [(*ob.center, *ob.half_extents, ob.stiffness, ob.damping)
                       for ob in self.obstacles]
        self.faces = np.full(len(self.obstacles), -1, dtype=np.int8)

    def force(self, x: np.ndarray, xdot: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write F_e (force on the environment, N, world frame) at point x (m) moving at ẋ (m/s)
        into ``out`` and return it."""
        out[:] = 0.0
        px, py, pz = x.tolist()
        for i, (cx, cy, cz, hx, hy, hz, k, d) in enumerate(self._boxes):
            rx, ry, rz = px - cx, py - cy, pz - cz
            # depth below the nearest face along each axis (> 0 inside the box)
            dx, dy, dz = hx - abs(rx), hy - abs(ry), hz - abs(rz)
            if dx <= 0.0 or dy <= 0.0 or dz <= 0.0:
                self.faces[i] = -1
                continue
            if dx <= dy and dx <= dz:
                axis, depth, r = 0, dx, rx
            elif dy <= dz:
                axis, depth, r = 1, dy, ry
            else:
                axis, depth, r = 2, dz, rz
            sign = 1.0 if r > 0.0 else -1.0
            self.faces[i] = 2 * axis + (r > 0.0)
            normal_force = k * depth - d * sign * float(xdot[axis])
            if normal_force > 0.0:
                out[axis] -= sign * normal_force
        return out
