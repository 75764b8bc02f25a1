"""References (a public alias of :mod:`hybrid_impedance.experiments.trajectory`, importable as
before the layers existed)."""

from .experiments.trajectory import (
    BlendedTrajectory,
    CosineTrajectory,
    Trajectory,
    TrajectorySpec,
    thesis_reference,
)

__all__ = ["BlendedTrajectory", "CosineTrajectory", "Trajectory", "TrajectorySpec",
           "thesis_reference"]
