"""The experiments layer: references, the Scenario (any controller, any task), the catalogue of
named scenarios, comparisons (sets of scenarios) and sweeps. Uses the model, control and plant
layers.

Importing it registers the toolkit's own controllers (the ABSMC-PID and the baselines), so that
``Scenario.from_dict`` rebuilds any saved run's controller whatever was imported before
(:mod:`hybrid_impedance.model.serialization`: only registered classes are built from a file).
"""

from ..control import absmc_pid, baselines  # noqa: F401  (registers their type tags)
