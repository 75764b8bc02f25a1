"""`RunInfo`: what a result says about its run (engine, time steps, task axes, obstacles, the
scenario as saved), read once from the result's JSON metadata into a typed, frozen record.

The metadata stays the file format (plain JSON, :class:`~hybrid_impedance.plant.result.
SimulationResult` ``.metadata``); every reader asks ``result.info`` instead of looking keys up.
A result written without a scenario (built by hand, or by a plant of a user's own) has
``None`` or empty entries where it says nothing.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

__all__ = ["ObstacleInfo", "RunInfo"]


@dataclass(frozen=True)
class ObstacleInfo:
    """An obstacle of the run, in the order of the result's ``contact_face`` columns.

    Attributes
    ----------
    name : the obstacle's name.
    intended_face : the face that counts for the impact metrics (``"+z"``, ...), or None for
        every face.
    center, half_extents : the box (m, world frame), or None where the result does not say.
    """

    name: str
    intended_face: str | None = None
    center: tuple[float, float, float] | None = None
    half_extents: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class RunInfo:
    """The run information of one result.

    Attributes
    ----------
    engine : the engine that ran it ("python", "compiled", "mujoco", ...), None if unknown.
    engine_note : why ``engine="auto"`` chose that engine, or None.
    control_dt : control period Δt_c (the sample period of every series), s; None if unknown.
    physics_dt : the plant's integration step, s; None if unknown.
    wall_time_s : wall-clock time of the loop, s; None if unknown.
    task_axes : one label per task axis, or None if unknown.
    obstacles : the obstacles, one per ``contact_face`` column.
    scenario : the scenario as saved (``Scenario.to_dict()``; read-only, empty if none).
    """

    engine: str | None
    engine_note: str | None
    control_dt: float | None
    physics_dt: float | None
    wall_time_s: float | None
    task_axes: tuple[str, ...] | None
    obstacles: tuple[ObstacleInfo, ...]
    scenario: Mapping[str, Any]

    @classmethod
    def from_metadata(cls, metadata: Mapping[str, Any]) -> RunInfo:
        """The record of a result's ``metadata`` (as :class:`~hybrid_impedance.plant.simulation.
        Simulator` writes it)."""
        scenario = metadata.get("scenario") or {}
        described = scenario.get("obstacles") or []
        names = metadata.get("obstacles", [d.get("name") for d in described])
        boxes = described or [{} for _ in names]
        axes = metadata.get("task_axes")
        return cls(
            engine=metadata.get("engine"), engine_note=metadata.get("engine_note"),
            control_dt=_number(metadata.get("control_dt")),
            physics_dt=_number(metadata.get("physics_dt")),
            wall_time_s=_number(metadata.get("wall_time_s")),
            task_axes=None if axes is None else tuple(str(a) for a in axes),
            obstacles=tuple(ObstacleInfo(str(n), d.get("intended_face"), _box(d.get("center")),
                                         _box(d.get("half_extents")))
                            for n, d in zip(names, boxes, strict=True)),
            scenario=MappingProxyType(dict(scenario)))


def _box(value: Any) -> tuple[float, float, float] | None:
    if value is None:
        return None
    x, y, z = (float(v) for v in value)
    return (x, y, z)


def _number(value: Any) -> float | None:
    return None if value is None else float(value)
