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


def _pressing(reference_depth: float) -> tuple[np.ndarray, np.ndarray]:
    """Down onto the thesis surface (top z = 0.33 m) at 0.1 m/s, then resting 2 mm into it for
    1 s (the contact force 10⁴ N/m × 2 mm = 20 N); the reference ``reference_depth`` m below
    the tool throughout, both (T, 3) at (0.25, 0.2) m."""
    t = np.arange(0, 1.4, DT)
    z = np.maximum(0.35 - 0.1 * t, 0.328)
    path = np.column_stack([np.full_like(t, 0.25), np.full_like(t, 0.2), z])
    reference = path - [0.0, 0.0, reference_depth]
    return path, reference


def test_the_contact_force_after_the_impact_is_set_against_the_target():
    path, reference = _pressing(0.01)
    result = dataclasses.replace(_result(path, thesis_obstacles()), task_reference=reference)
    touch = np.flatnonzero(result.contact_face[:, 0] == 5)[0]
    after = np.count_nonzero(result.t[touch:] >= result.t[touch] + 0.5)
    # K_F = [600, 1600, 400] N/m: F_t = 400 N/m × 10 mm = 4 N on the surface's normal (z)
    figures = metrics.contact_force(result, 0.5, np.array([600.0, 1600.0, 400.0]))
    assert figures["surface"].to_dict() == pytest.approx({
        "samples": after, "mean": 20.0, "peak": 20.0, "target_mean": 4.0, "target_peak": 4.0})
    assert figures["wall"] == metrics.ContactForce(0)                    # never touched
    # a reference above the tool asks for no force: the target is 0, not negative
    path, above = _pressing(-0.01)
    lifted = dataclasses.replace(_result(path, thesis_obstacles()), task_reference=above)
    assert metrics.contact_force(lifted, 0.5, np.full(3, 400.0))["surface"].target_peak == 0


def test_touching_the_face_and_leaving_it_meets_no_force_target():
    # down onto the surface (top z = 0.33 m) at 0.1 m/s, 2 mm into it, then lifted 10 mm above
    # it from 0.5 s on, while the reference stays 12 mm into the surface: after the impact
    # window every sample is a lift-off, which counts as no force against the target
    # K_F (x − x_d) = 400 N/m × 22 mm = 8.8 N; a law cannot meet the target by leaving the face
    t = np.arange(0, 1.4, DT)
    z = np.where(t < 0.5, np.maximum(0.35 - 0.1 * t, 0.328), 0.34)
    path = np.column_stack([np.full_like(t, 0.25), np.full_like(t, 0.2), z])
    reference = path.copy()
    reference[:, 2] = np.maximum(0.35 - 0.1 * t, 0.318)
    result = dataclasses.replace(_result(path, thesis_obstacles()), task_reference=reference)
    touch = np.flatnonzero(result.contact_face[:, 0] == 5)[0]
    counted = np.count_nonzero(result.t >= result.t[touch] + 0.5)
    surface = metrics.contact_force(result, 0.5, np.full(3, 400.0))["surface"]
    assert surface.to_dict() == pytest.approx({"samples": counted, "mean": 0.0, "peak": 0.0,
                                               "target_mean": 8.8, "target_peak": 8.8})
    from hybrid_impedance.experiments.tune import Constraints

    (force,) = Constraints(contact_force=0.2).values(result, metrics.summary(result),
                                                     np.ones(3), np.full(3, 400.0))
    assert force == pytest.approx(0.8 * 8.8)               # N below 0.8 x the target: infeasible


def test_the_default_target_is_the_run_controllers_and_summary_carries_it():
    from hybrid_impedance.experiments.scenarios import thesis

    path, reference = _pressing(0.01)
    result = _result(path, thesis_obstacles())
    scenario = {**result.info.scenario, "controller": thesis().to_dict()["controller"]}
    result = dataclasses.replace(result, task_reference=reference, metadata={
        **result.metadata, "scenario": scenario})
    # the thesis's c_1 c̄_2 / k_f = K_d / M_d = 80 / 0.2 = 400 N/m on z: 4 N at 10 mm
    figures = metrics.summary(result)
    assert figures.contact_force is not None
    surface = figures.contact_force["surface"]
    assert (surface.mean, surface.target_mean) == pytest.approx((20.0, 4.0))
    # the same from the in-process controller parameters, without the saved scenario
    bare = dataclasses.replace(_result(path, thesis_obstacles()), task_reference=reference)
    aware = metrics.summary(bare, params=thesis().controller).contact_force
    assert aware is not None and aware["surface"] == surface
    without = metrics.summary(_result(path, thesis_obstacles())).contact_force
    assert without is not None
    assert without["surface"].mean == pytest.approx(20.0)
    assert without["surface"].target_mean is None
    # the record reads its own JSON back
    assert metrics.Figures.from_dict(figures.to_dict()).contact_force["surface"] == surface
    assert metrics.UNITS["contact_force"] == "N"


def test_the_target_stiffness_of_each_law():
    from hybrid_impedance import ABSMCPIDParams, CartesianImpedanceParams, OperationalSpaceParams
    from hybrid_impedance.experiments.scenarios import THESIS_IMPEDANCE, thesis_controller

    # K_F = c_1 c̄_2 / k_f = K_d / (M_d k_f) by (3.65)
    assert thesis_controller().target_stiffness(3) == pytest.approx([600.0, 1600.0, 400.0])
    halved = ABSMCPIDParams.from_impedance(THESIS_IMPEDANCE, force_gain=2.0)
    assert halved.target_stiffness(3) == pytest.approx([300.0, 800.0, 200.0])
    cartesian = CartesianImpedanceParams(THESIS_IMPEDANCE)
    assert list(cartesian.target_stiffness(3)) == [120.0, 320.0, 80.0]
    assert OperationalSpaceParams(THESIS_IMPEDANCE).target_stiffness(3) is None


def test_the_tuning_constraints_judge_missed_faces_and_the_force_against_the_base_target():
    from hybrid_impedance.experiments.tune import Constraints

    path, reference = _pressing(0.01)
    result = dataclasses.replace(_result(path, thesis_obstacles()), task_reference=reference)
    figures = metrics.summary(result)
    limit = np.ones(3)
    # the surface touched on its top, the wall never: one intended face missed
    assert Constraints(intended_faces=True).values(result, figures, limit) == [1.0]
    untouched = _result(np.tile([0.25, 0.2, 0.4], (500, 1)), thesis_obstacles())
    assert Constraints(intended_faces=True).values(
        untouched, metrics.summary(untouched), limit) == [2.0]
    # 20 N pressed against a 4 N target: 20 − 1.2 × 4 = 15.2 N over, mean and peak alike
    force = Constraints(contact_force=0.2)
    assert force.values(result, figures, limit, np.full(3, 400.0)) == pytest.approx([15.2])
    # against 22 N: within 20 % (17.6 to 26.4 N) by 2.4 N; against 50 N: 0.8 × 50 − 20 = 20 N
    # short of it, pressing too little is as infeasible as pressing too hard
    assert force.values(result, figures, limit, np.full(3, 2200.0)) == pytest.approx([-2.4])
    assert force.values(result, figures, limit, np.full(3, 5000.0)) == pytest.approx([20.0])
    assert force.values(untouched, metrics.summary(untouched), limit,
                        np.full(3, 400.0)) == [0.0]     # nothing after an impact to judge


# The contact-aware law tuned on the UR5's wall (= the UR3's: example-robot-data's ur3 loaders
# read ur5_robot.urdf) before the contact force was constrained: its first impact 2.2 N against
# the constant law's 10 N, but c_1 c̄_2 up to 8x the wall's own on the table's axis (with the
# variable schedule's η of then)
OLD_TUNED_UR5 = {
    "controller.variable_c2.eta": [100.0, 100.0, 1.0],
    "controller.c1[0]": 76.82005037800943, "controller.c1[1]": 115.49194739950796,
    "controller.c1[2]": 63.97655557644835, "controller.c2_bar[0]": 66.45823630232593,
    "controller.c2_bar[1]": 9.437865921259837, "controller.c2_bar[2]": 52.60514639607336,
    "controller.adaptation_gain": 133.95821022427398,
    "controller.reaching_gain": 93.56845797649791,
    "controller.contact_selection.force_on": 1.9377976177472083,
    "controller.contact_selection.dwell": 0.23855053385927222,
    "controller.approach.contact_speed": 0.012738120724538454,
    "controller.approach.time_constant": 0.05501922500515562}


@pytest.mark.slow
def test_a_tuned_law_that_wins_the_impact_by_pressing_harder_is_infeasible():
    from hybrid_impedance.experiments import scenarios
    from hybrid_impedance.experiments.sweep.parameters import set_parameters
    from hybrid_impedance.experiments.tune import Constraints

    base = scenarios.wall("ur3", contact_aware=True)
    target = base.controller.target_stiffness(3)
    constant = scenarios.wall("ur3", variable_c2=False).run(engine="auto")
    tuned = set_parameters(base, OLD_TUNED_UR5).run(engine="auto")
    constraint = Constraints(intended_faces=True, contact_force=0.2)
    old, new = metrics.summary(constant), metrics.summary(tuned)
    assert new.peak_impact_force_z < 0.5 * old.peak_impact_force_z     # it wins that
    table, wall = (metrics.contact_force(tuned, 0.5, target)[k] for k in ("table", "wall"))
    assert table.mean > 4 * table.target_mean and wall.peak > 2 * wall.target_peak
    faces, over = constraint.values(tuned, new, np.ones(6), target)
    assert faces == 0.0 and over > 30.0                  # N above 1.2 x the target: infeasible
    assert constraint.values(constant, old, np.ones(6), target)[1] <= 0.0   # the constant law


def test_every_vector_figure_says_what_its_entries_are_per():
    from hybrid_impedance.experiments.sweep.records import AXES

    vectors = {f.name for f in dataclasses.fields(metrics.Figures)
               if f.name in metrics.AXES}
    assert set(metrics.AXES.values()) <= {"joint", "task axis", "force axis"}
    assert vectors == set(metrics.AXES) and AXES["final_q"] == "joint"
    assert metrics.AXES["torque_applied_rms"] == metrics.AXES["torque_saturated_fraction"] == \
        "joint"


def test_a_records_columns_name_joints_task_axes_and_force_axes():
    # 7 joints and a task of x, y, z: the applied torque and the saturation per joint (they
    # were once labelled x, y, z and 0..6 like forces), the tracking per task axis
    n = 7
    figures = {"torque_applied_rms": [1.0] * n, "torque_saturated_fraction": [0.0] * n,
               "tracking_rms_free": [1e-3, None, 2e-3], "peak_force": [0.0, 0.0, 5.0]}
    row = flatten(figures, ("x", "y", "z"))
    assert [k for k in row if k.startswith("torque_applied_rms")] == [
        f"torque_applied_rms_j{i}" for i in range(1, n + 1)]
    assert "torque_saturated_fraction_j7" in row and np.isnan(row["tracking_rms_free_y"])
    assert row["peak_force_z"] == 5.0
    with pytest.raises(ValueError, match="'gains' is a list whose entries no axis names"):
        flatten({"gains": [1.0, 2.0]})
