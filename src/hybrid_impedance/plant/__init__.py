"""The plant layer: penalty contact, sensors, integrators, the closed-loop Simulator and its
result. Uses the model layer only: it runs any controller through the model layer's protocol."""
