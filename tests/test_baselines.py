"""The comparison controllers: each tracks on its nominal plant without noise, with the error
dynamics its law implies (so a sign error or a wrong gain fails), and IADSC's torque is
continuous."""

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import expm

from hybrid_impedance import (
    IADSC,
    CartesianImpedance,
    CartesianImpedanceParams,
    ComputedTorque,
    ComputedTorqueParams,
    ContactModel,
    CosineTrajectory,
    EndEffectorPosition,
    IADSCParams,
    JointPositions,
    Measurement,
    OperationalSpaceImpedance,
    OperationalSpaceParams,
    Reference,
    Robot,
    SensorParams,
    Sensors,
    SimulationParams,
    Simulator,
    YangDOB,
    YangParams,
)
from hybrid_impedance.control.tasks import EndEffectorTask
from hybrid_impedance.experiments import compare, scenarios
from hybrid_impedance.model.robot import RobotTerms

HOLD = CosineTrajectory(offset=(0.3, 0.6), amplitude=(0.0, 0.0))     # rad, two-link arm
Q0 = np.array([0.2, 0.5])                                             # 0.1 rad below HOLD
E0 = Q0 - np.array(HOLD.offset)


def _exact_plant(name: str) -> Robot:
    """The nominal model as the plant, joint friction removed: the controller's model is exact."""
    model = pin.Model(Robot.load(name).model)
    model.damping[:] = 0.0
    return Robot(model, "ee")


def _run(controller, plant, reference, q0, duration, dt=1e-3, noise=0.0, seed=0, task=None):
    task = JointPositions() if task is None else task
    sensors = Sensors(SensorParams(noise, 0.005), plant.nv, dt, np.random.default_rng(seed))
    params = SimulationParams(duration, dt, dt, "rk4", seed=seed)
    return Simulator(plant, controller, sensors, ContactModel(()), reference, params,
                     task).run(q0)


def _study_controllers(dt: float) -> dict:
    """The joint-space study's controllers, built on a fresh nominal model."""
    model = Robot.load("two_link_arm")
    params = compare.joint_space_controllers(posture=np.array(STUDY.reference.offset))
    return {name: p.build(model, dt, JointPositions().build(model)) for name, p in params.items()}


STUDY = compare.joint_space_study()["yang"]


def _linear_response(A: np.ndarray, x0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """First state of ẋ = A x from x0 at the uniformly spaced times t (from t = 0)."""
    step = expm(A * (t[1] - t[0]))
    states = [np.asarray(x0, dtype=float)]
    for _ in t[1:]:
        states.append(step @ states[-1])
    return np.array(states)[:, 0]


def _nominal_inertia(model: Robot, q) -> np.ndarray:
    terms = RobotTerms.zeros(model.nv, 3)
    model.evaluate(np.asarray(q, dtype=float), np.zeros(model.nv), terms)
    return np.diag(terms.M).copy()


def test_computed_torque_gives_the_critically_damped_pd_response():
    model = Robot.load("two_link_arm")
    r = _run(ComputedTorque(model, ComputedTorqueParams(100.0, 20.0), 1e-3),
             _exact_plant("two_link_arm"), HOLD, Q0, 1.0)
    # ë + 20 ė + 100 e = 0 from (e0, 0): e = e0 (1 + 10 t) exp(−10 t)
    expected = E0 * ((1 + 10 * r.t) * np.exp(-10 * r.t))[:, None]
    assert np.abs(r.task_error - expected).max() < 0.03 * np.abs(E0).max()   # filter lag only


def test_yang_dob_gives_the_designed_response_and_estimates_the_disturbance():
    model = Robot.load("two_link_arm")
    m_bar = _nominal_inertia(model, HOLD.offset)
    ctrl = YangDOB(model, YangParams(nominal_inertia=m_bar, surface_gain=10.0,
                                 feedback_gain=20.0 * m_bar, observer_time_constant=0.005,
                                 adaptation_gain=1e-9), 1e-3)
    r = _run(ctrl, _exact_plant("two_link_arm"), HOLD, Q0, 1.5)
    # with the DOB the joints behave like m̄ q̈ = u: m̄ ṡ = −k s, ė + λ e = s, from rest:
    # e = e0 (2 exp(−10 t) − exp(−20 t))
    t = r.t[:, None]
    expected = E0 * (2 * np.exp(-10 * t) - np.exp(-20 * t))
    assert np.all(np.abs(r.task_error - expected).max(axis=0) < 0.06 * np.abs(E0))
    # at rest the lumped disturbance of m̄ q̈ = u + d is d = −G(q): the DOB has found it
    np.testing.assert_allclose(ctrl.disturbance_estimate, -model.gravity(HOLD.offset), rtol=2e-3)


def test_iadsc_gives_the_dynamic_sliding_mode_response():
    model = Robot.load("two_link_arm")
    params = IADSCParams(surface_gain=10.0, dynamic_surface_gain=10.0, reaching_gain=20.0,
                         adaptation_gain=1e-9)
    r = _run(IADSC(model, params, 1e-3), _exact_plant("two_link_arm"), HOLD, Q0, 1.0)
    # ė = −Λ e + s, ṡ = −β s + σ, σ̇ = −W σ, from rest: s(0) = Λ e0, σ(0) = β Λ e0
    A = np.array([[-10.0, 1.0, 0.0], [0.0, -10.0, 1.0], [0.0, 0.0, -20.0]])
    for j in range(2):
        expected = _linear_response(A, E0[j] * np.array([1.0, 10.0, 100.0]), r.t)
        assert np.abs(r.task_error[:, j] - expected).max() < 0.05 * abs(E0[j])


def test_joint_space_controllers_track_the_study_reference_on_the_nominal_plant():
    """The study's gains on the nominal plant (joint friction, no payload, no noise)."""
    bounds = {"yang": 2e-3, "iadsc": 5e-3, "absmc-pid": 2e-3, "computed-torque": 0.1}  # rad
    for name, ctrl in _study_controllers(1e-3).items():
        r = _run(ctrl, Robot.load("two_link_arm"), STUDY.reference, np.array(STUDY.q0), 3.0)
        late = r.t >= 2.0
        assert np.abs(r.task_error)[late].max() < bounds[name], name


@pytest.mark.parametrize("name, noise", [("iadsc", 0.0), ("iadsc", 1e-4), ("absmc-pid", 1e-4)])
def test_only_iadsc_torque_is_continuous(name, noise):
    """A torque with a bounded derivative R changes by at most R Δt per control step, so halving
    Δt halves the largest step change; a switching jump k̂ sign(s) does not shrink."""
    model = Robot.load("two_link_arm")
    largest, flips = {}, {}
    surface = "sigma" if name == "iadsc" else "s"
    for dt in (1e-3, 5e-4):
        ctrl = _study_controllers(dt)[name]
        r = _run(ctrl, model.with_payload(STUDY.payload_mass), STUDY.reference,
                 np.array(STUDY.q0), 1.0, dt, noise)
        largest[dt] = np.abs(np.diff(r.tau, axis=0)).max(axis=0)
        flips[dt] = (np.diff(np.sign(r.diagnostics[surface]), axis=0) != 0).sum(axis=0)
    ratio = largest[5e-4] / largest[1e-3]
    if name == "iadsc":
        assert np.all(ratio < 0.55)
        assert np.all(largest[1e-3] < 5.0)                        # N·m per 1 ms step
        if noise:
            assert np.all(flips[1e-3] > 300)                      # the switching is active
    else:
        assert ratio.max() > 0.9                                  # the ABSMC-PID's τ jumps


def _cool_arm_hold():
    model = Robot.load("cool_arm_3dof")
    q_target = np.array([0.8, 0.9, -1.2])                 # elbow bent, away from singularities
    x_target = model.ee_position(q_target)
    return model, q_target, CosineTrajectory(offset=tuple(x_target), amplitude=(0.0, 0.0, 0.0))


def test_cartesian_impedance_is_a_spring_damper_on_gravity_compensation():
    model, q, hold = _cool_arm_hold()
    impedance = scenarios.THESIS_IMPEDANCE
    ctrl = CartesianImpedance(model, CartesianImpedanceParams(impedance), 1e-3)
    v = np.array([0.2, -0.1, 0.3])
    x_d = model.ee_position(q) + np.array([0.01, -0.02, 0.005])
    out = ctrl.step(Measurement(0.0, q, v, np.array([0.0, 0.0, 40.0])),
                    Reference(x_d, np.zeros(3), np.array([5.0, 5.0, 5.0])))
    terms = RobotTerms.zeros(3, 3)
    model.evaluate(q, v, terms)
    force = -np.array([120.0, 320.0, 80.0]) * (terms.x - x_d) - np.array([10.0, 16.0, 8.0]) * (
        terms.J @ v)                                      # no ẍ_d, no measured force
    np.testing.assert_allclose(out.force_command, force, rtol=1e-12)
    np.testing.assert_allclose(out.tau, terms.J.T @ force + terms.C @ v + terms.G, rtol=1e-10)
    # closed loop on the exact plant: it settles on the held reference
    r = _run(CartesianImpedance(model, CartesianImpedanceParams(impedance), 1e-3),
             _exact_plant("cool_arm_3dof"), hold, q + 0.05, 3.0, task=EndEffectorPosition())
    error = np.linalg.norm(r.task_error, axis=1)
    assert error[0] > 0.03 and error[-1] < 2e-4


def test_operational_space_impedance_realises_the_desired_impedance():
    model, q, hold = _cool_arm_hold()
    impedance = scenarios.THESIS_IMPEDANCE
    r = _run(OperationalSpaceImpedance(model, OperationalSpaceParams(impedance), 1e-3),
             _exact_plant("cool_arm_3dof"), hold,
             q + 0.05, 0.5, task=EndEffectorPosition())
    error = r.task_error
    m = np.broadcast_to(impedance.inertia, 3)
    for i, (b, k) in enumerate(zip(impedance.damping, impedance.stiffness, strict=True)):
        # M_d ë + B_d ė + K_d e = 0 (3.48 with F_e = 0), per axis, from (e0, 0)
        A = np.array([[0.0, 1.0], [-k / m[i], -b / m[i]]])
        expected = _linear_response(A, np.array([error[0, i], 0.0]), r.t)
        assert np.abs(error[:, i] - expected).max() < 0.1 * abs(error[0, i])


def test_operational_space_impedance_is_the_model_inverse_at_the_target_acceleration():
    model, q, _ = _cool_arm_hold()
    v, force = np.array([0.2, -0.1, 0.3]), np.array([3.0, 0.0, -10.0])
    x_d = model.ee_position(q) + np.array([0.01, -0.02, 0.005])
    ref = Reference(x_d, np.array([0.05, 0.0, -0.02]), np.array([1.0, -2.0, 0.5]))
    out = OperationalSpaceImpedance(
        model, OperationalSpaceParams(scenarios.THESIS_IMPEDANCE), 1e-3).step(
        Measurement(0.0, q, v, force), ref)
    probe = EndEffectorTask(Robot.load("cool_arm_3dof"))
    probe.update(q, v)
    M_T, C_T, G_T = probe.dynamics()
    # (3.49): ẍ_t = ẍ_d − M_d⁻¹ (B_d ė + K_d e + F_e), M_d = 0.2 kg
    xt_ddot = ref.acceleration - 5.0 * (np.array([10.0, 16.0, 8.0]) * (probe.xdot - ref.velocity)
                                        + np.array([120.0, 320.0, 80.0]) * (probe.x - x_d)
                                        + force)
    np.testing.assert_allclose(out.force_command, M_T @ xt_ddot + C_T @ probe.xdot + G_T,
                               rtol=1e-10)
    np.testing.assert_allclose(out.tau, probe.joint_torque(out.force_command), rtol=1e-12)
