"""The compiled engine held piece by piece (``engine/cpp/pieces.cpp``), as crocoddyl holds its
C++ models against Python ones: the task space, the contact model, the sensors and one step of
each law (ABSMC-PID on an end-effector task and on the joint task, computed torque, Yang et
al.'s and IADSC), each the very C++ class the closed loop runs, against its Python counterpart
on random states (a property test: several hundred seeded draws on the thesis arm, the Panda,
n = 7 > p = 3, the redundant and dynamically consistent branch, and the UR5 pose task, p = 6;
the joint-space laws on the thesis arm and the Panda).

Every quantity agrees to ``RTOL = 1e-12`` relative; the absolute floor is ``RTOL`` times the
quantity's scale (the largest magnitude of the Python value over its entries, or a stated
magnitude of the terms it is computed from), so that an entry that cancels to near zero is held
to the rounding of the terms it cancels from, not to its own tiny size.

And the closed loop reports the series it writes (``ClosedLoop.writes``): the set equals the
series the Python engine logs for the same scenario, and an array it does not know is refused,
so that a series the C++ loop does not fill can no longer stay silently zero.
"""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from engine_helpers import on_joints, require_engine

from hybrid_impedance.control.taskspace import TaskSpace
from hybrid_impedance.experiments import compare, compiled, scenarios
from hybrid_impedance.model.interfaces import Measurement, Reference
from hybrid_impedance.model.robot import RobotTerms
from hybrid_impedance.plant.contact import BoxObstacle, ContactModel
from hybrid_impedance.plant.result import SimulationResult
from hybrid_impedance.plant.sensors import SensorParams, Sensors

engine = require_engine()

RTOL = 1e-12
DRAWS = 300

SCENARIOS = {
    "thesis": lambda: scenarios.thesis(True, duration=0.05),
    "panda (n = 7, p = 3)": lambda: scenarios.wall("panda", duration=0.05),
    "ur5-pose (p = 6)": lambda: scenarios.wall("ur5", pose=True, duration=0.05),
}


@pytest.fixture(scope="module", params=list(SCENARIOS))
def built(request) -> tuple[str, Any, np.ndarray]:
    """(name, simulator, q0) of one scenario, built as every engine builds it."""
    simulator, q0 = SCENARIOS[request.param]().build()
    return request.param, simulator, np.asarray(q0, dtype=float)


def _close(got, want, scale: float, what: str) -> None:
    """``got`` equals ``want`` to RTOL relative, with the absolute floor RTOL × ``scale``."""
    np.testing.assert_allclose(got, want, rtol=RTOL, atol=RTOL * scale, err_msg=what)


def _scale(value) -> float:
    return float(np.max(np.abs(value))) if np.size(value) else 0.0


def _random_state(rng: np.random.Generator, model, q0: np.ndarray, spread: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """A configuration q0 ⊕ U(±spread) (rad) and a velocity N(0, 1) (rad/s)."""
    return (model.integrate(q0, rng.uniform(-spread, spread, model.nv)),
            rng.normal(0.0, 1.0, model.nv))


# ---------------------------------------------------------------------- the task space
def _near_singular(J: np.ndarray, sigma_min: float) -> np.ndarray:
    """J with its smallest singular value set to ``sigma_min`` (m/rad)."""
    U, S, Vt = np.linalg.svd(J, full_matrices=False)
    S[-1] = sigma_min
    return (U * S) @ Vt


def test_the_task_space_is_control_taskspace_on_random_states(built):
    """J⁻ᵀ (J̄ᵀ), M_T, C_T, G_T, μ_N, λ, σ_min and Nᵀ τ_0 on random states of the controller's
    model; every other draw has J's smallest singular value put in (0.2, 0.95) × threshold, so
    that both the undamped (certified) and the damped branches run."""
    name, simulator, q0 = built
    model, task = simulator.controller.model, simulator.controller.task
    n, p, law = model.nv, task.dim, task.space.damping_law
    python = TaskSpace(n, p, law)
    fast = engine.TaskSpace(n, p, law.threshold, law.max_damping)
    assert fast.redundant == python.redundant == (n > p)
    rng = np.random.default_rng(1701)
    terms = RobotTerms.zeros(n, p)
    damped = 0
    for draw in range(DRAWS):
        q, v = _random_state(rng, model, q0, 0.6)
        model.evaluate(q, v, terms)
        if draw % 2:
            terms.J = _near_singular(terms.J, rng.uniform(0.2, 0.95) * law.threshold)
        python.update(terms, v if python.redundant else None)
        fast.update(terms.M, terms.C, terms.G, terms.J, terms.dJ, v)
        damped += python.damping > 0.0
        what = f"{name}, draw {draw}"
        assert fast.damping == pytest.approx(python.damping, rel=RTOL,
                                             abs=RTOL * law.max_damping), what
        assert fast.sigma_min == pytest.approx(python.sigma_min, rel=RTOL,
                                               abs=RTOL * law.threshold), what
        for attribute in ("J", "Jinv_T", "M_T", "C_T", "G_T"):
            want = getattr(python, attribute)
            _close(getattr(fast, attribute), want, _scale(want), f"{attribute}, {what}")
        # μ_N = (J̄ᵀ C − Λ J̇)(q̇ − J̄ ẋ) cancels in q̇ − J̄ ẋ: its floor is the product's terms
        bias = python.Jinv_T @ terms.C - python.M_T @ terms.dJ
        _close(fast.coupling, python.coupling, _scale(bias) * _scale(v) * n,
               f"coupling, {what}")
        if python.redundant:
            tau0 = rng.normal(0.0, 10.0, n)
            _close(fast.null_space_torque(tau0), python.null_space_torque(tau0),
                   _scale(tau0) * max(1.0, _scale(terms.J) * _scale(python.Jinv_T) * n),
                   f"null-space torque, {what}")
    assert DRAWS // 2 - 10 <= damped < DRAWS         # both regimes, about half damped each


def test_the_null_space_projection_is_the_redundant_tasks_only():
    fast = engine.TaskSpace(3, 3, 0.04, 1e-3)
    with pytest.raises(ValueError, match="the redundant task's"):
        fast.null_space_torque(np.zeros(3))
    with pytest.raises(ValueError, match="M must be \\(3, 3\\), got \\(2, 2\\)"):
        fast.update(np.eye(2), np.eye(3), np.zeros(3), np.eye(3), np.eye(3), np.zeros(3))


# ---------------------------------------------------------------------- the contact model
def test_the_contact_model_is_plant_contact_on_random_points():
    """F_e and the contact face per box for random points in and around 1 to 3 random boxes,
    with a penalty damping that sometimes exceeds the stiffness term (no pull: f_n = 0)."""
    rng = np.random.default_rng(3095)
    inside = pulled = damped = 0
    for draw in range(DRAWS):
        boxes = [BoxObstacle(f"box{i}", tuple(rng.uniform(-1.0, 1.0, 3)),
                             tuple(rng.uniform(0.05, 0.5, 3)), float(rng.uniform(1e3, 1e5)),
                             float(rng.choice([0.0, rng.uniform(0.0, 2e3)])))
                 for i in range(int(rng.integers(1, 4)))]
        python = ContactModel(boxes)
        fast = engine.ContactModel([(*b.center, *b.half_extents, b.stiffness, b.damping)
                                    for b in boxes])
        target = boxes[int(rng.integers(len(boxes)))]
        x = np.asarray(target.center) + rng.uniform(-1.3, 1.3, 3) * target.half_extents
        xdot = rng.normal(0.0, 1.0, 3)
        want = python.force(x, xdot, np.zeros(3))
        got, faces = fast.force(x, xdot)
        assert faces == python.faces.tolist(), f"draw {draw}"
        _close(got, want, max(b.stiffness * max(b.half_extents) for b in boxes), f"draw {draw}")
        touching = python.faces >= 0
        inside += bool(touching.any())
        pulled += bool(touching.any() and not want.any())
        damped += bool(any(b.damping > 0 for b, t in zip(boxes, touching, strict=True) if t))
    assert inside > DRAWS // 4 and pulled > 0 and damped > DRAWS // 10


# ---------------------------------------------------------------------- the sensors
SENSORS = {
    "noise-free": SensorParams(position_noise=0.0, velocity_time_constant=0.005),
    "position noise": SensorParams(position_noise=2e-4, velocity_time_constant=0.004),
    "both noises": SensorParams(position_noise=1e-4, velocity_time_constant=0.005,
                                force_noise=0.3),
    "force noise": SensorParams(position_noise=0.0, velocity_time_constant=0.003,
                                force_noise=0.5),
}


@pytest.mark.parametrize("kind", SENSORS)
def test_the_sensors_are_plant_sensors_with_the_noise_drawn_in_their_order(built, kind):
    """The pseudo-differentiator (model/filters.py) and the noise on q (⊕ on the model's
    manifold) and on F_e, along a random walk of q and a random force: the noise is drawn by
    experiments/compiled.py's ``_noise`` from a generator that the Python sensors are given a
    twin of, so this also holds the order of the draws."""
    name, simulator, q0 = built
    model, params, dt = simulator.controller.model, SENSORS[kind], simulator.params.control_dt
    python = Sensors(params, model.nv, dt, np.random.default_rng(42), model)
    noise = compiled._noise(SimpleNamespace(sensors=Sensors(  # type: ignore[arg-type]
        params, model.nv, dt, np.random.default_rng(42), model)), DRAWS)
    fast = engine.Sensors(model.model.saveToString(), model.ee_id, 3,
                          params.velocity_time_constant, dt, noise.get("position_noise"),
                          noise.get("force_noise"))
    rng = np.random.default_rng(7)
    q = q0.copy()
    python.reset(q)
    fast.reset(q)
    _close(fast.q, python.measurement.q, _scale(q), f"{name}, reset")
    for k in range(DRAWS):
        q = model.integrate(q, rng.normal(0.0, 2e-3, model.nv))
        force = rng.normal(0.0, 20.0, 3)
        want = python.measure(k * dt, q, force)
        fast.measure(k, q, force)
        what = f"{name}, {kind}, step {k}"
        _close(fast.q, want.q, _scale(q), f"q, {what}")
        # v is a difference of noisy samples over T_f + Δt: its floor is the samples' rounding
        _close(fast.v, want.v, _scale(q) / (params.velocity_time_constant + dt), f"v, {what}")
        _close(fast.force, want.force, _scale(force), f"force, {what}")
    if noise:                                         # the samples end with the run
        with pytest.raises(ValueError, match="no row for step"):
            fast.measure(DRAWS, q, np.zeros(3))


# ---------------------------------------------------------------------- one ABSMC-PID step
def _options(name: str, simulator) -> dict[str, Any]:
    """The law's options this scenario exercises beyond the catalogue's: the exact ċ_2 term and
    k̂(0) on the thesis, a given posture on the Panda; the UR5 keeps the catalogue's."""
    if name == "thesis":
        return dict(exact_c2_rate=True, k_hat0=0.5)
    if name.startswith("panda"):
        return dict(posture=tuple(simulator.controller.model.neutral()), posture_stiffness=16.0)
    return {}


def test_one_step_of_the_law_is_control_absmc_pid_on_random_states(built):
    """τ, F_c and every diagnostic along several hundred steps of one controller (so the
    integral states and k̂ evolve) on random measured states, forces and references; the
    controller's model and gains are marshalled by experiments/compiled.py as for the loop.
    Near the thesis arm's stretched start pose the task space is damped."""
    name, simulator, q0 = built
    controller = simulator.controller
    params = dataclasses.replace(controller.params, **_options(name, simulator))
    dt = simulator.params.control_dt
    python = params.build(controller.model, dt, controller.task)
    fast = engine.Controller(compiled.loop_config(
        engine, **compiled._controller(simulator, params, python, python.task),
        control_dt=dt))
    model, task, p = python.model, python.task, python.dim
    rng = np.random.default_rng(2718)
    damped = 0
    for k in range(DRAWS):
        q, v = _random_state(rng, model, q0, 0.05 if k % 2 else 0.5)
        force = rng.normal(0.0, 20.0, 3)
        x_d = simulator.task.position(model, q) + rng.normal(0.0, 0.02, p)
        reference = Reference(x_d, rng.normal(0.0, 0.1, p), rng.normal(0.0, 1.0, p))
        want = python.step(Measurement(k * dt, q, v, force), reference)
        got = fast.step(q, v, force, *reference)
        damped += task.space.damping > 0.0
        what = f"{name}, step {k}"
        _close(got["force_command"], want.force_command, _scale(want.force_command),
               f"force_command, {what}")
        _close(got["tau"], want.tau, _scale(want.tau), f"tau, {what}")
        assert set(got) == {"tau", "force_command", *want.diagnostics}
        for key, series in want.diagnostics.items():
            _close(got[key], series, _scale(series), f"{key}, {what}")
    if name == "thesis":
        assert 0 < damped < DRAWS                     # both regimes of the task space
    fast.reset()
    python.reset()
    q, v = _random_state(rng, model, q0, 0.3)
    reference = Reference(simulator.task.position(model, q), np.zeros(p), np.zeros(p))
    _close(fast.step(q, v, np.zeros(3), *reference)["k_hat"],
           python.step(Measurement(0.0, q, v, np.zeros(3)), reference).diagnostics["k_hat"],
           1.0, f"k_hat after reset, {name}")


JOINT_ARMS = {
    "thesis arm": lambda: scenarios.thesis(duration=0.05),
    "panda (n = 7)": lambda: scenarios.wall("panda", duration=0.05),
}
JOINT_LAWS = ("absmc-pid", "computed-torque", "yang", "iadsc")


@pytest.mark.parametrize("law", JOINT_LAWS)
@pytest.mark.parametrize("arm", JOINT_ARMS)
def test_one_step_of_a_joint_space_law_is_its_python_counterpart_on_random_states(arm, law):
    """τ, F_c (τ itself) and every diagnostic along several hundred steps of one controller on
    the joint task (so k̂, Yang's observer and torque integral, IADSC's ν, its surface
    differentiator and q⃛_d evolve) on random measured states and references, then one step
    after a reset; marshalled by experiments/compiled.py as for the loop."""
    simulator, q0 = on_joints(JOINT_ARMS[arm](), law).build()
    python, dt = simulator.controller, simulator.params.control_dt
    fast = engine.Controller(compiled.loop_config(
        engine, **compiled._controller(simulator, python.params, python, python.task),
        control_dt=dt))
    model, n = python.task.robot, python.dim
    q0 = np.asarray(q0, dtype=float)
    rng = np.random.default_rng(1618)

    def both(k: int, spread: float) -> None:
        q, v = _random_state(rng, model, q0, spread)
        force = rng.normal(0.0, 20.0, 3)                  # no part of a joint-space law
        reference = Reference(q + rng.normal(0.0, 0.05, n), rng.normal(0.0, 0.1, n),
                              rng.normal(0.0, 1.0, n))
        want = python.step(Measurement(k * dt, q, v, force), reference)
        got = fast.step(q, v, force, *reference)
        what = f"{law} on the {arm}, step {k}"
        _close(got["tau"], want.tau, _scale(want.tau), f"tau, {what}")
        _close(got["force_command"], want.force_command, _scale(want.force_command),
               f"force_command, {what}")
        assert set(got) == {"tau", "force_command", *want.diagnostics}
        for key, series in want.diagnostics.items():
            _close(got[key], series, _scale(series), f"{key}, {what}")

    for k in range(DRAWS):
        both(k, 0.05 if k % 2 else 0.5)
    fast.reset()
    python.reset()
    both(0, 0.3)


# ---------------------------------------------------------------------- what the loop writes
RESULT_OF_THE_RUN = {"t", "task_position", "task_reference", "task_error", "diagnostics",
                     "metadata"}
"""SimulationResult fields made after the loop by Simulator.result, by every engine alike."""


def _engine_with(closed_loop: Any) -> Any:
    """The extension with its ``ClosedLoop`` replaced by ``closed_loop``."""
    return SimpleNamespace(**{**{name: getattr(engine, name) for name in engine.__all__},
                              "ClosedLoop": closed_loop})


@pytest.mark.parametrize("scenario", [
    lambda: scenarios.thesis(True, duration=0.05),
    lambda: scenarios.wall("panda", duration=0.05),
    lambda: scenarios.thesis(contact_aware=True, duration=0.05),
    lambda: compare.contact_study(duration=0.05)["cartesian-impedance"],
    *(lambda law=law: compare.joint_space_study(duration=0.05)[law] for law in JOINT_LAWS),
], ids=["thesis", "panda-wall", "thesis-contact-aware", "cartesian-impedance",
        *(f"joint-space {law}" for law in JOINT_LAWS)])
def test_the_loop_writes_the_series_the_python_engine_logs(scenario):
    """The names the C++ loop reports writing (``ClosedLoop.writes``, for the loop
    experiments/compiled.py builds) equal the series and diagnostics a Python run logs: the
    rows of s, k̂, c_2 and ċ_2 with ABSMC-PID only, those of Σ, z_1 and the approach bound with
    a contact-aware option only."""
    made: list[Any] = []

    def closed_loop(config: Any) -> Any:
        made.append(engine.ClosedLoop(config))
        return made[-1]

    compiled.CompiledEngine(_engine_with(closed_loop)).run(scenario(), None, None, None)
    reference = scenario().run(engine="python")
    logged = ({f.name for f in dataclasses.fields(SimulationResult)} - RESULT_OF_THE_RUN
              | set(reference.diagnostics))
    assert len(made) == 1 and set(made[0].writes) == logged
    assert all(np.any(getattr(reference, name) != 0) for name in ("q", "tau", "x"))


def test_an_array_the_loop_does_not_know_is_refused_naming_it():
    made: list[Any] = []

    def closed_loop(config: Any) -> Any:
        made.append(config)
        return engine.ClosedLoop(config)

    compiled.CompiledEngine(_engine_with(closed_loop)).run(
        scenarios.thesis(duration=0.02), None, None, None)
    config = made[0]
    arrays = dict(config.arrays)
    arrays["sigma"] = np.zeros((arrays["s"].shape[0], 3))        # a contact-aware diagnostic
    config.arrays = arrays
    with pytest.raises(ValueError, match="array 'sigma' is not one the engine reads or writes"):
        engine.ClosedLoop(config)


def test_the_configuration_is_by_name_and_an_unset_field_is_refused():
    """LoopConfig takes its fields by name (a name it does not have is an AttributeError) and
    a field left unset keeps a value the loop refuses."""
    with pytest.raises(AttributeError):
        compiled.loop_config(engine, time_constnat=0.005)
    unset = compiled.loop_config(engine)
    assert unset.steps == -1 and unset.frame == -1 and np.isnan(unset.physics_dt)
    with pytest.raises(ValueError, match="plant and model must be set"):
        engine.ClosedLoop(compiled.loop_config(engine))
