"""The experiments layer: references, the Scenario (any controller, any task), the catalogue of
named scenarios, comparisons (sets of scenarios) and sweeps. Uses the model, control and plant
layers.

Importing the layer imports :mod:`.engines`, which installs the runner ``Scenario.run`` calls
(the scenario module itself imports no engine)."""

from . import engines as engines
