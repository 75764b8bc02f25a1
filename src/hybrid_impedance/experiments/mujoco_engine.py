"""The ``"mujoco"`` engine: a scenario with MuJoCo as its plant.

The scenario is built as for the Python engine (:meth:`Scenario.build`: the same controller,
sensors, reference, task, obstacles and torque limits), and only the physics is replaced by
:class:`~hybrid_impedance.plant.mujoco.simulator.MujocoSimulator`, set up by the scenario's
``mujoco`` field. It is a different plant, not a faster one: it is registered with a
``speed_rank`` below the Python engine's, and ``"auto"`` never picks it.

Importing this module imports ``mujoco`` (``pip install -e ".[mujoco]"``).
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

from ..model.errors import RobotModelError
from ..plant.mujoco.simulator import MujocoPlant, MujocoSimulator, problem
from ..plant.result import SimulationResult
from ..plant.simulation import ProgressCallback, Viewer

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = ["MujocoEngine"]


class MujocoEngine:
    """Runs a scenario on MuJoCo (see the module docstring)."""

    name = "mujoco"

    def unsupported(self, scenario: Scenario) -> str | None:
        with warnings.catch_warnings():        # the run builds the scenario again, and warns
            warnings.simplefilter("ignore")
            simulator, q0 = scenario.build()
        reason = problem(simulator.plant, simulator.contact, scenario.simulation,
                         scenario.mujoco, q0)
        if reason is not None:
            return reason
        try:
            MujocoPlant(simulator.plant, simulator.contact, scenario.mujoco,
                        scenario.simulation)
        except RobotModelError as err:
            return str(err)
        return None

    def run(self, scenario: Scenario, progress: ProgressCallback | None,
            viewer: Viewer | None, memory_limit: int | str | None,
            note: str | None = None) -> SimulationResult:
        simulator, q0 = scenario.build(self.name, note)
        return MujocoSimulator.like(simulator, scenario.mujoco).run(
            q0, progress=progress, viewer=viewer, memory_limit=memory_limit)
