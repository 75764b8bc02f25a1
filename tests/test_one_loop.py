"""One closed loop: Simulator.run drives any plant through the small Physics interface
(ours and MuJoCo's), and writes the progress, the divergence, the log and the result once."""

from __future__ import annotations

import numpy as np
import pytest

import hybrid_impedance as hi
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.plant.mujoco.simulator import MujocoPhysics, MujocoSimulator
from hybrid_impedance.plant.simulation import Physics, PinocchioPhysics


def test_the_mujoco_plant_runs_in_the_one_loop():
    assert MujocoSimulator.run is hi.Simulator.run
    assert {"physics", "python_plant"} <= set(vars(MujocoSimulator))
    assert isinstance(MujocoPhysics.nonfinite, str) and isinstance(PinocchioPhysics.nonfinite,
                                                                   str)


class _Blows(PinocchioPhysics):
    """Our plant until the control step ``at``, then a non-finite state."""

    nonfinite = "the test plant blew up"

    def __init__(self, *args, at: int) -> None:
        super().__init__(*args)
        self.at, self.steps = at, 0

    def advance(self, tau):
        self.steps += 1
        return float("nan") if self.steps == self.at else super().advance(tau)


class _Simulator(hi.Simulator):
    def physics(self, q0) -> Physics:
        return _Blows(self.plant, self.contact, self.params, at=40)


def test_a_plant_of_ones_own_gets_the_loops_progress_divergence_log_and_result():
    scenario = scenarios.thesis(duration=0.1)
    reference = scenario.run()
    simulator, q0 = scenario.build()                    # its own sensors' generator
    mine = _Simulator(simulator.plant, simulator.controller, simulator.sensors,
                      simulator.contact, simulator.trajectory, simulator.params,
                      simulator.task, simulator.metadata)
    seen: list[float] = []
    with pytest.raises(hi.SimulationDiverged) as err:
        mine.run(q0, progress=lambda t, duration: seen.append(t))
    assert err.value.reason == "the test plant blew up"
    assert err.value.time == pytest.approx(0.040)
    partial = err.value.result
    assert len(partial) == 40 and partial.info.engine == "python"
    np.testing.assert_array_equal(partial.q, reference.q[:40])        # the same loop until then
    np.testing.assert_allclose(seen, np.arange(1, 40) * 1e-3)         # every step of 100
