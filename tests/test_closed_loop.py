"""ABSMC-PID in closed loop on the COOL arm, and the errors of bad controller input."""

import dataclasses

import numpy as np
import pytest

from hybrid_impedance import (
    ABSMCPID,
    Measurement,
    ParameterError,
    Reference,
    Robot,
    SimulationDiverged,
    SimulationParams,
)
from hybrid_impedance.analysis import metrics
from hybrid_impedance.experiments import scenarios


def _free_motion(variable_c2: bool, duration: float = 6.0):
    """Thesis gains, noise and payload, no obstacles, the reference blended in over 2 s."""
    sc = scenarios.thesis(variable_c2, blend=2.0, duration=duration).replace(obstacles=())
    return sc.run()


@pytest.fixture(scope="module")
def free_runs():
    return {kind: _free_motion(kind == "variable") for kind in ("variable", "constant")}


def test_free_motion_tracks_after_the_transient(free_runs):
    bounds = {"constant": 1.5e-3, "variable": 1.2e-2}      # m, max error for t > 4 s
    for kind, result in free_runs.items():
        late = result.t > 4.0
        error = np.abs(result.task_error)[late]
        assert error.max() < bounds[kind]
        assert np.all(result.force == 0)


def test_constant_and_variable_c2_track_alike_on_the_free_axis(free_runs):
    rms = {k: np.array(metrics.tracking_rms_free(r, settle=3.0)) for k, r in free_runs.items()}
    # y is the free-motion axis of the seed's Σ = diag(0, 1, 0): c_2,y = c̄_2,y in both runs
    assert rms["variable"][1] == pytest.approx(rms["constant"][1], rel=0.2)
    assert rms["variable"][1] < 3e-4
    # on the contact axes x and z, c_2 ≈ c̄_2 η z_2² ≈ 0 near z_2 = 0: the variable law is
    # softer, so it tracks worse in free motion (a property of (3.77), reported in the README)
    assert np.all(rms["variable"][[0, 2]] > rms["constant"][[0, 2]])


def test_adaptive_gain_stays_bounded_by_its_leakage(free_runs):
    r = free_runs["variable"]
    late = r.t > 3.0
    # dk̂/dt = Γ(|s| − ε k̂): k̂ settles near |s|/ε
    k_hat, s = r.diagnostics["k_hat"], r.diagnostics["s"]
    assert np.all(k_hat[late] <= np.abs(s[late]).max(axis=0) / 0.1 + 1e-9)
    assert np.all(k_hat >= 0)


def test_controller_sees_only_the_measurement():
    model = Robot.load("cool_arm_3dof")
    ctrl = ABSMCPID(model, scenarios.thesis_controller(), 1e-3)
    meas = Measurement(0.0, np.array([0.5, 0.9, -1.2]), np.zeros(3), np.zeros(3))
    ref = Reference(np.array([0.2, 0.2, 0.3]), np.zeros(3), np.zeros(3))
    first = ctrl.step(meas, ref).tau.copy()
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.step(meas, ref).tau, first)
    # at zero error, rest, no force and k̂ = 0 the command is exactly gravity compensation
    x = model.ee_position(meas.q)
    ctrl.reset()
    tau = ctrl.step(meas, Reference(x, np.zeros(3), np.zeros(3))).tau
    np.testing.assert_allclose(tau, model.gravity(meas.q), atol=1e-9)


@pytest.mark.parametrize("name, value, message", [
    ("c1", 0.0, "c1 must be > 0"),
    ("reaching_gain", [-1.0, 1.0, 1.0], "reaching_gain must be > 0"),
    ("adaptation_gain", np.ones((2, 3)), "adaptation_gain must be a scalar, a vector or a square"),
    ("leakage", -0.1, "leakage must be >= 0"),
])
def test_bad_gains_are_named(name, value, message):
    with pytest.raises(ParameterError, match=message):
        dataclasses.replace(scenarios.thesis_controller(), **{name: value})


def test_gain_of_the_wrong_size_is_named():
    params = dataclasses.replace(scenarios.thesis_controller(), c1=[30.0, 40.0])
    with pytest.raises(ParameterError, match="c1 has 2 entries; the task space has 3 axes"):
        ABSMCPID(Robot.load("cool_arm_3dof"), params, 1e-3)


def test_adaptive_law_too_stiff_for_the_control_period_is_refused():
    params = dataclasses.replace(scenarios.thesis_controller(), adaptation_gain=1e4, leakage=1.0)
    with pytest.raises(ParameterError, match="adaptation_gain × leakage × control_period must"):
        ABSMCPID(Robot.load("cool_arm_3dof"), params, 1e-3)


def test_inertia_estimate_must_be_spd():
    with pytest.raises(ParameterError, match="symmetric positive definite"):
        dataclasses.replace(scenarios.thesis_controller(),
                            inertia_estimate=[[1.0, 2.0], [2.0, 1.0]])


def test_physics_step_larger_than_control_period_is_refused():
    with pytest.raises(ParameterError, match="physics_dt = 0.002 s is larger than control_dt"):
        SimulationParams(physics_dt=0.002, control_dt=0.001)


def test_divergence_says_when_and_keeps_the_run():
    sc = scenarios.thesis(duration=1.0)
    sc = sc.replace(simulation=dataclasses.replace(sc.simulation, max_joint_speed=2.0))
    with pytest.raises(SimulationDiverged, match=r"diverged at t = 0\.\d+ s: joint speed") as err:
        sc.run()
    partial = err.value.result
    assert 0 < len(partial) < 1000
    assert np.all(np.isfinite(partial.q))
    assert partial.t[-1] < err.value.time
