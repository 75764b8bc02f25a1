"""Impact figures per obstacle and face: only the intended face of an obstacle is its impact."""

import dataclasses

import numpy as np
import pytest

from hybrid_impedance import ContactModel, ParameterError, SimulationResult
from hybrid_impedance.analysis import metrics
from hybrid_impedance.experiments.scenarios import thesis_obstacles
from hybrid_impedance.experiments.sweep.records import flatten

DT = 0.001


def _result(path: np.ndarray, obstacles) -> SimulationResult:
    """A result whose end effector follows ``path`` (T, 3) through ``obstacles``, with the
    forces and faces of the contact model along it."""
    contact = ContactModel(obstacles)
    velocity = np.gradient(path, DT, axis=0)
    force = np.zeros_like(path)
    faces = np.zeros((len(path), len(obstacles)), dtype=np.int8)
    for k, (x, v) in enumerate(zip(path, velocity, strict=True)):
        contact.force(x, v, force[k])
        faces[k] = contact.faces
    n, zeros = len(path), np.zeros((len(path), 3))
    scenario = {"obstacles": [dataclasses.asdict(ob) for ob in obstacles]}
    return SimulationResult(
        t=np.arange(n) * DT, q=zeros, v=zeros, q_measured=zeros, v_measured=zeros, x=path,
        force=force, tau=zeros, tau_applied=zeros, task_position=path, task_reference=path,
        task_error=zeros, force_command=zeros, contact_face=faces,
        diagnostics={"stiffness_d": np.tile([120.0, 320.0, 80.0], (n, 1))},
        metadata={"scenario": scenario, "control_dt": DT, "task_axes": ["x", "y", "z"],
                  "obstacles": [ob.name for ob in obstacles]})


def _landing_on_the_wall_top_first() -> np.ndarray:
    """Down onto the thesis wall's top (z = 0.36 m) at 0.2 m/s, 3 mm into it, off it, then down
    onto the surface (z = 0.33 m) at 0.1 m/s, 2 mm into it."""
    t = np.arange(0, 1.2, DT)
    x = np.where(t < 0.4, 0.12, 0.25)
    z = np.where(t < 0.4, 0.38 - 0.2 * t, 0.35 - 0.1 * (t - 0.4))
    z = np.maximum(z, np.where(t < 0.4, 0.357, 0.328))
    return np.column_stack([x, np.full_like(t, 0.2), z])


def test_a_landing_on_the_wall_top_is_not_the_surface_impact():
    result = _result(_landing_on_the_wall_top_first(), thesis_obstacles())
    wall_top = result.contact_face[:, 1] == 5
    assert wall_top.any()                                   # the path does land on it (+z)
    m = metrics.summary(result)
    assert m.first_contact_time_z == pytest.approx(0.6, abs=2 * DT)   # the surface's
    assert m.peak_impact_force_z == pytest.approx(10_000 * 0.002, rel=1e-6)
    assert m.impact_speed_z == pytest.approx(0.1, rel=0.01)
    assert m.impact_stiffness_d_z == 80.0
    assert m.contacts_on_intended_faces is False
    wall, surface = m.impacts["wall"], m.impacts["surface"]
    assert wall.faces == "+z" and not wall.on_intended_face
    assert wall.first_contact_time is None                  # no contact on its +x face
    assert surface.on_intended_face and surface.impact_speed == pytest.approx(0.1, 0.01)
    # without intended faces every contact counts: the wall's top comes first
    anywhere = tuple(dataclasses.replace(ob, intended_face=None) for ob in thesis_obstacles())
    old = metrics.summary(_result(_landing_on_the_wall_top_first(), anywhere))
    assert old.first_contact_time_z == pytest.approx(0.1, abs=2 * DT)
    assert old.peak_impact_force_z == pytest.approx(2_000 * 0.003, rel=1e-6)   # K_wall
    assert old.contacts_on_intended_faces is True
    assert old.peak_impact_force_z == metrics.peak_impact_force(result.t, result.force)


def test_impacts_flatten_to_one_column_per_obstacle_and_figure():
    row = flatten(metrics.summary(_result(_landing_on_the_wall_top_first(),
                                          thesis_obstacles())).to_dict())
    assert row["impacts_wall_faces"] == "+z" and row["impacts_wall_on_intended_face"] is False
    assert np.isnan(row["impacts_wall_peak_impact_force"])
    assert row["impacts_surface_peak_impact_force"] == pytest.approx(20.0)


def test_intended_face_is_validated():
    with pytest.raises(ParameterError, match="intended_face must be one of"):
        dataclasses.replace(thesis_obstacles()[0], intended_face="top")
