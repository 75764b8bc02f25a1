"""Named scenarios (a public alias of :mod:`hybrid_impedance.experiments.scenarios`)."""

from .experiments.placement import working_configuration
from .experiments.scenarios import (
    ROTATIONAL_GAINS,
    THESIS_IMPEDANCE,
    THESIS_INERTIA_ESTIMATE,
    approach_surfaces,
    contact_aware_options,
    elbow_branch,
    thesis,
    thesis_controller,
    thesis_obstacles,
    wall,
)
from .experiments.seed_figures import SEED_FIGURES

__all__ = ["ROTATIONAL_GAINS", "SEED_FIGURES", "THESIS_IMPEDANCE", "THESIS_INERTIA_ESTIMATE",
           "approach_surfaces", "contact_aware_options", "elbow_branch", "thesis",
           "thesis_controller", "thesis_obstacles", "wall", "working_configuration"]
