"""The simulator's integrators and hooks, on the plant alone (no controller action)."""

import numpy as np
import pinocchio as pin
import pytest

from hybrid_impedance import (
    ContactModel,
    ControlOutput,
    CosineTrajectory,
    EndEffectorPosition,
    Robot,
    SensorParams,
    Sensors,
    SimulationParams,
    Simulator,
)


class ZeroTorque:
    """A controller that commands nothing: the plant moves under gravity and friction only."""

    dim = 3
    diagnostics: dict = {}

    def __init__(self, n: int) -> None:
        self.n = n

    def reset(self) -> None:
        pass

    def step(self, measurement, reference) -> ControlOutput:
        return ControlOutput(np.zeros(self.n), np.zeros(3), {})


def _free_run(plant: Robot, integrator: str, duration: float = 2.0, viewer=None):
    sim = Simulator(plant, ZeroTorque(plant.nv),
                    Sensors(SensorParams(position_noise=0.0), plant.nv, 1e-3,
                            np.random.default_rng(0)),
                    ContactModel(()), CosineTrajectory((0.0, 0.0, 0.3), (0.0, 0.0, 0.0)),
                    SimulationParams(duration=duration, physics_dt=1e-3, control_dt=1e-3,
                                     integrator=integrator), EndEffectorPosition())
    return sim.run(np.array([0.3, 0.8, -0.5]), np.array([1.0, 0.0, 0.0]), viewer=viewer)


@pytest.fixture(scope="module")
def arm() -> Robot:
    return Robot.load("cool_arm_3dof")


def _energy(robot, result):
    return np.array([robot.energy(q, v) for q, v in zip(result.q, result.v, strict=True)])


def test_rk4_conserves_energy_without_friction(arm):
    frictionless = Robot(pin.Model(arm.model), "ee")
    frictionless.model.damping[:] = 0.0
    energy = _energy(frictionless, _free_run(frictionless, "rk4"))
    assert np.ptp(energy) < 1e-6 * (abs(energy[0]) + 1.0)   # J, over 2 s at a 1 ms step


def test_semi_implicit_euler_is_first_order_why_rk4_is_the_default(arm):
    frictionless = Robot(pin.Model(arm.model), "ee")
    frictionless.model.damping[:] = 0.0
    euler = np.ptp(_energy(frictionless, _free_run(frictionless, "semi-implicit-euler")))
    rk4 = np.ptp(_energy(frictionless, _free_run(frictionless, "rk4")))
    assert euler > 1e3 * rk4                  # same 1 ms step, orders of magnitude apart
    assert euler < 0.2 * 5.68                 # symplectic: the energy error stays bounded


def test_friction_dissipates_exactly_the_viscous_power(arm):
    result = _free_run(arm, "rk4")
    energy = _energy(arm, result)
    power = np.einsum("ti,i,ti->t", result.v, arm.joint_damping, result.v)
    dissipated = np.trapezoid(power, dx=1e-3)
    assert dissipated > 1.0
    assert energy[0] - energy[-1] == pytest.approx(dissipated, rel=1e-3)


def test_viewer_hook_sees_every_control_step(arm):
    class Recorder:
        def __init__(self):
            self.calls = []

        def update(self, t, q, x, force):
            self.calls.append((t, q.copy(), x.copy(), force.copy()))

    recorder = Recorder()
    result = _free_run(arm, "rk4", duration=0.05, viewer=recorder)
    assert len(recorder.calls) == len(result) == 50
    t, q, x, force = recorder.calls[-1]
    assert t == result.t[-1]
    np.testing.assert_array_equal(q, result.q[-1])
    np.testing.assert_allclose(x, arm.ee_position(q), atol=1e-12)
    np.testing.assert_array_equal(force, 0.0)
