"""The experiments layer: references, the Scenario (any controller, any task), the catalogue of
named scenarios, comparisons (sets of scenarios) and sweeps. Uses the model, control and plant
layers."""
