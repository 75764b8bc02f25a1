"""The closed loop (a public alias of :mod:`hybrid_impedance.plant.simulation`, importable as
before the layers existed)."""

from .plant.simulation import (
    SimulationDiverged,
    SimulationParams,
    SimulationResult,
    Simulator,
    stable_physics_dt,
)

__all__ = ["SimulationDiverged", "SimulationParams", "SimulationResult", "Simulator",
           "stable_physics_dt"]
