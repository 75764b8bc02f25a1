"""A property over the scenario parameters a user may try: whatever the gains (1e-3–1e4),
payload (0–5 kg), surface stiffness (1e2–1e6 N/m) and a short duration, a run is a finished,
finite result, a ParameterError, or a SimulationDiverged with a finite partial result; never
a crash, a NaN that reaches the result or a silent empty run."""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import hybrid_impedance as hi
from hybrid_impedance.experiments import scenarios

GAIN = st.floats(1e-3, 1e4)
BASE = scenarios.thesis(duration=0.1)


@settings(max_examples=200, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(c1=GAIN, c2_bar=GAIN, reaching=GAIN, adaptation=GAIN, leakage=st.floats(0.0, 0.5),
       payload=st.floats(0.0, 5.0), stiffness=st.floats(1e2, 1e6),
       duration=st.floats(1e-4, 0.15), variable=st.booleans(), blend=st.floats(0.0, 2.0))
def test_every_outcome_is_a_finite_run_or_a_named_error(c1, c2_bar, reaching, adaptation,
                                                        leakage, payload, stiffness, duration,
                                                        variable, blend):
    try:
        controller = dataclasses.replace(
            scenarios.thesis_controller(variable), c1=c1, c2_bar=c2_bar, reaching_gain=reaching,
            adaptation_gain=adaptation, leakage=leakage)
        surface, wall = BASE.obstacles
        scenario = BASE.replace(
            controller=controller, payload_mass=payload, blend_duration=blend,
            obstacles=(dataclasses.replace(surface, stiffness=stiffness), wall),
            simulation=dataclasses.replace(BASE.simulation, duration=duration))
        result = scenario.run()
        outcome = "finished"
    except hi.ParameterError:
        event("refused")
        assert duration < 1e-3 or adaptation * leakage * 1e-3 >= 1.0
        return
    except hi.SimulationDiverged as err:
        outcome = "diverged"
        result = err.result
    event(outcome)
    steps = int(np.floor(duration / 1e-3 + 1e-9))
    assert (len(result) == steps) if outcome == "finished" else (0 < len(result) <= steps)
    for name in ("q", "v", "x", "force", "tau", "task_error"):
        assert np.all(np.isfinite(getattr(result, name)[:-1])), name
    assert np.all(np.isfinite(result.q[-1])) or outcome == "diverged"
