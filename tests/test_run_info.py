"""Typed results: the run information is a frozen record read once from the metadata, the
engine is named before the run (never written into a result afterwards), the Theorem 6
margins are asked of the controller's parameters, and the saturated fraction and the impact
ratio are computed in ``analysis``."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pytest

import hybrid_impedance as hi
from hybrid_impedance.analysis import metrics
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.plant.run_info import ObstacleInfo, RunInfo


@pytest.fixture(scope="module")
def thesis_run() -> hi.SimulationResult:
    return scenarios.thesis(duration=0.1).run()


def test_the_run_information_is_a_frozen_typed_record(thesis_run):
    info = thesis_run.info
    assert isinstance(info, RunInfo)
    assert (info.engine, info.engine_note, info.control_dt, info.physics_dt) == (
        "python", None, 0.001, 0.001)
    assert info.task_axes == ("x", "y", "z")
    boxes = scenarios.thesis_obstacles()
    assert info.obstacles == tuple(ObstacleInfo(b.name, b.intended_face, b.center,
                                                b.half_extents) for b in boxes)
    assert info.scenario["name"] == "thesis-variable"
    with pytest.raises(dataclasses.FrozenInstanceError):
        info.engine = "compiled"                                       # type: ignore[misc]
    with pytest.raises(TypeError):
        info.scenario["name"] = "x"                                    # type: ignore[index]


def test_the_engine_is_named_when_the_run_is_built_and_in_a_partial_result():
    scenario = scenarios.thesis(duration=0.05)
    simulator, _ = scenario.build("python")
    assert simulator.metadata["engine"] == "python"                    # before the run
    wild = scenario.replace(simulation=dataclasses.replace(scenario.simulation,
                                                           max_joint_speed=1e-3))
    with pytest.raises(hi.SimulationDiverged) as err:
        wild.run()
    assert err.value.result.info.engine == "python"


@dataclass(frozen=True)
class LooksLikeABSMC(hi.ControllerParams, tag="test-looks-like-absmc"):
    """A user's law whose fields and diagnostics carry ABSMC-PID's names: the metrics must not
    take it for ABSMC-PID (its parameters give no Theorem 6 margins)."""

    c1: float = 20.0
    impedance_inertia: float = 0.2

    def build(self, model, control_dt, task):
        return _Hold(task)


class _Hold:
    def __init__(self, task) -> None:
        self.task, self.dim = task, task.dim
        self.diagnostics = {"c2": task.dim, "c2_rate": task.dim}

    def reset(self) -> None:
        pass

    def step(self, measurement, reference):
        task = self.task
        task.update(measurement.q, measurement.v)
        e, e_dot = task.errors(reference.position, reference.velocity)
        force = -400.0 * e - 40.0 * e_dot
        return hi.ControlOutput(task.joint_torque(force) + task.terms.G, force,
                                {"c2": np.full(self.dim, 20.0), "c2_rate": np.zeros(self.dim)})


def test_the_theorem6_margins_are_asked_of_the_controller_parameters(thesis_run):
    summary = metrics.summary(thesis_run)
    params = scenarios.thesis_controller(True)
    margin_i, margin_ii = hi.theorem6_margins(params.c1, thesis_run.diagnostics["c2"],
                                              thesis_run.diagnostics["c2_rate"],
                                              params.impedance_inertia)
    assert summary.theorem6_min_margin_i.tolist() == margin_i.min(axis=0).tolist()
    assert summary.theorem6_min_margin_ii.tolist() == margin_ii.min(axis=0).tolist()
    lookalike = scenarios.thesis(duration=0.1).replace(controller=LooksLikeABSMC()).run()
    assert {"c1", "impedance_inertia"} <= set(lookalike.metadata["scenario"]["controller"])
    assert not [k for k in metrics.summary(lookalike).names() if k.startswith("theorem6")]


def test_the_saturated_fraction_and_the_impact_ratio_are_computed_in_analysis(thesis_run):
    tau = np.zeros((4, 3))
    tau[:, 0] = [1.0, 5.0, 5.0, 1.0]
    clipped = np.minimum(tau, 2.0)                    # joint 1 clipped at 2 N·m on 2 samples
    result = dataclasses.replace(thesis_run, **{
        name: getattr(thesis_run, name)[:4] for name in (
            "t", "q", "v", "q_measured", "v_measured", "x", "force", "task_position",
            "task_reference", "task_error", "force_command", "contact_face")},
        tau=tau, tau_applied=clipped, diagnostics={})
    assert metrics.saturated_fraction(result) == [0.5, 0.0, 0.0]
    figures = metrics.summary(result)
    assert figures.torque_saturated_fraction.tolist() == [0.5, 0.0, 0.0]
    assert metrics.impact_ratio(dataclasses.replace(figures, peak_impact_force_z=30.0),
                                dataclasses.replace(figures, peak_impact_force_z=60.0)) == 0.5
    assert metrics.impact_ratio(figures, dataclasses.replace(figures,
                                                             peak_impact_force_z=0.0)) is None
