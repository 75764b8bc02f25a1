"""The thesis scenario (docs/method.md §7), literal and blended."""

import dataclasses

import numpy as np
import pytest

from hybrid_impedance import Scenario, SimulationResult
from hybrid_impedance.analysis import metrics
from hybrid_impedance.experiments import scenarios

VARIANTS = [(kind, blend) for blend in (0.0, 1.0) for kind in ("variable", "constant")]


@pytest.fixture(scope="module")
def runs():
    return {(kind, blend): scenarios.thesis(kind == "variable", blend=blend).run()
            for kind, blend in VARIANTS}


@pytest.mark.slow
@pytest.mark.parametrize("kind, blend", VARIANTS)
def test_runs_ten_seconds_in_bounded_contact(runs, kind, blend):
    r = runs[kind, blend]
    assert len(r) == 10_000 and r.t[-1] == pytest.approx(9.999)
    assert np.all(np.isfinite(r.q)) and np.abs(r.v).max() < 50
    peak = metrics.peak_force(r.force)
    assert 5 < peak[2] < 100 and 5 < peak[0] < 60 and peak[1] == 0


@pytest.mark.slow
@pytest.mark.parametrize("kind, blend", VARIANTS)
def test_every_contact_is_made_from_the_intended_side(runs, kind, blend):
    faces = runs[kind, blend].contact_face
    surface, wall = faces[:, 0], faces[:, 1]
    assert set(np.unique(surface)) == {-1, 5}        # only ever the top (+z) face
    assert set(np.unique(wall)) == {-1, 1}           # only ever the +x face
    # so the intended-face rule of the impact metrics changes none of the thesis figures
    summary = metrics.summary(runs[kind, blend])
    assert summary.contacts_on_intended_faces is True
    assert summary.peak_impact_force_z == metrics.peak_impact_force(runs[kind, blend].t,
                                                                       runs[kind, blend].force)


@pytest.mark.slow
@pytest.mark.parametrize("kind, blend", VARIANTS)
def test_the_physics_step_is_converged(runs, kind, blend):
    base = scenarios.thesis(kind == "variable", blend=blend, duration=2.0)
    sim = base.simulation
    fine = base.replace(simulation=dataclasses.replace(sim, physics_dt=sim.physics_dt / 2))
    coarse_peak = metrics.peak_impact_force(runs[kind, blend].t, runs[kind, blend].force)
    fine_run = fine.run()
    fine_peak = metrics.peak_impact_force(fine_run.t, fine_run.force)
    assert abs(fine_peak - coarse_peak) < 0.03 * coarse_peak


def test_seeded_runs_are_bit_for_bit_reproducible():
    a = scenarios.thesis(duration=1.0, seed=11).run()
    b = scenarios.thesis(duration=1.0, seed=11).run()
    c = scenarios.thesis(duration=1.0, seed=12).run()
    for name in ("q", "tau", "force"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(a.diagnostics["k_hat"], b.diagnostics["k_hat"])
    assert not np.array_equal(a.q, c.q)


@pytest.mark.slow
def test_result_round_trips_through_npz(tmp_path, runs):
    r = runs["variable", 1.0]
    path = r.save(tmp_path / "run.npz")
    back = SimulationResult.load(path)
    for name in ("t", "q", "x", "task_reference", "task_error", "force", "tau",
                 "contact_face"):
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name))
    assert back.diagnostics.keys() == r.diagnostics.keys()
    for name, series in r.diagnostics.items():
        np.testing.assert_array_equal(back.diagnostics[name], series)
    assert back.metadata["scenario"] == r.metadata["scenario"]
    assert (tmp_path / "run.json").exists()
    rebuilt = Scenario.from_dict(back.metadata["scenario"])
    assert rebuilt.to_dict() == scenarios.thesis(True, blend=1.0).to_dict()


@pytest.mark.slow
def test_realised_impedance_follows_3_85_and_3_86(runs):
    d = runs["variable", 0.0].diagnostics
    r = runs["variable", 0.0]
    c1 = np.array([30.0, 40.0, 20.0])
    np.testing.assert_allclose(d["damping_d"], 0.2 * (c1 + d["c2"]))
    np.testing.assert_allclose(d["stiffness_d"], 0.2 * c1 * d["c2"])
    np.testing.assert_allclose(d["c2"][:, 1], 40.0)               # Σ_y = 1: free axis
    k = metrics.first_contact_index(r.force, 2)
    assert d["stiffness_d"][k, 2] < 0.5 * 80.0    # soft at the impact on the surface ...
    assert d["stiffness_d"][-1, 2] > 0.95 * 80.0  # ... and back to K_d,z as z_2 grows in contact
    const = runs["constant", 0.0].diagnostics
    np.testing.assert_allclose(const["stiffness_d"],
                               [120.0, 320.0, 80.0] * np.ones((10_000, 1)))
