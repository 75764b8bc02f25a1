"""The experiments layer: references, the Scenario (any controller, any task), the named
scenarios, the engines that run a scenario, comparisons (sets of scenarios) and sweeps. Uses the
model, control and plant layers."""
