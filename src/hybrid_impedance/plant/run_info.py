"""`RunInfo`: what a result says about its run (engine, time steps, task axes, obstacles, the
scenario as saved), read once from the result's JSON metadata into a typed, frozen record.

The metadata stays the file format (plain JSON, :class:`~hybrid_impedance.plant.result.
SimulationResult` ``.metadata``); every reader asks ``result.info`` instead of looking keys up.
A result written without a scenario (built by hand, or by a plant of a user's own) has
``None`` or empty entries where it says nothing.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from ..model.errors import ParameterError
from ..model.serialization import from_dict

__all__ = ["ObstacleInfo", "RunInfo", "ran_on"]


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
    engine_path : how the compiled engine ran the controller: ``"compiled law"`` (in C++) or
        ``"python law"`` (a law written in Python, called by the C++ loop at every step);
        None for the other engines (Python runs the whole loop, MuJoCo calls the Python law).
    control_dt : control period Δt_c (the sample period of every series), s; None if unknown.
    physics_dt : the plant's integration step, s; None if unknown.
    wall_time_s : wall-clock time of the loop, s; None if unknown.
    task_axes : one label per task axis, or None if unknown.
    obstacles : the obstacles, one per ``contact_face`` column.
    scenario : the scenario as saved (``Scenario.to_dict()``; read-only, empty if none).
    """

    engine: str | None
    engine_note: str | None
    engine_path: str | None
    control_dt: float | None
    physics_dt: float | None
    wall_time_s: float | None
    task_axes: tuple[str, ...] | None
    obstacles: tuple[ObstacleInfo, ...]
    scenario: Mapping[str, Any]

    @classmethod
    def from_metadata(cls, metadata: Mapping[str, Any]) -> RunInfo:
        """The record of a result's ``metadata`` (as :class:`~hybrid_impedance.plant.simulation.
        Simulator` writes it), read by the fields' declared types
        (:func:`~hybrid_impedance.model.serialization.from_dict`: no coercion).

        Raises
        ------
        ParameterError
            In one line naming the entry (``metadata.control_dt``), for an entry of the wrong
            type, or obstacle names that do not match the scenario's obstacles.
        """
        scenario = metadata.get("scenario") or {}
        described = scenario.get("obstacles") or [] if isinstance(scenario, Mapping) else []
        names = metadata.get("obstacles", [_get(d, "name") for d in described])
        boxes = described or [{} for _ in names]
        if not isinstance(names, list) or len(names) != len(boxes):
            raise ParameterError(f"metadata.obstacles must be the names of the "
                                 f"{len(boxes)} obstacles of its scenario, got {names!r:.80}")
        info: RunInfo = from_dict(cls, {
            **{name: metadata.get(name) for name in _ENTRIES},
            "obstacles": [{"name": n, **{k: _get(d, k) for k in _BOX}}
                          for n, d in zip(names, boxes, strict=True)],
            "scenario": scenario}, "metadata")
        return dataclasses.replace(info, scenario=MappingProxyType(dict(info.scenario)))


_ENTRIES = ("engine", "engine_note", "engine_path", "control_dt", "physics_dt", "wall_time_s",
            "task_axes")
"""The entries of the metadata that are fields of :class:`RunInfo` as they are."""

_BOX = ("intended_face", "center", "half_extents")
"""The entries of a scenario's obstacle that are fields of :class:`ObstacleInfo`."""


def ran_on(engine: str, path: str | None) -> str:
    """What ran a run, in one phrase: its ``engine`` and, where the compiled engine recorded
    it, how it ran the controller (``RunInfo.engine_path``): ``"compiled (python law)"``."""
    return f"{engine} ({path})" if path else engine


def _get(table: Any, key: str) -> Any:
    """``table[key]``, or None where ``table`` is no table or has no such key."""
    return table.get(key) if isinstance(table, Mapping) else None
