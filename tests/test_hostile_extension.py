"""The compiled engine's extension called directly with every wrong argument: each is a Python
error naming it, never a write past an array or a crash of the interpreter; two threads
advancing one loop take turns and write the log a single thread writes."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest

from hybrid_impedance import scenarios
from hybrid_impedance.experiments import compare, compiled

engine = pytest.importorskip("hybrid_impedance_engine")
if getattr(engine, "API_VERSION", 1) < compiled.API_VERSION:      # it would trust the arguments
    pytest.skip("the installed extension predates its argument checks: pip install ./engine",
                allow_module_level=True)


def _arguments(scenario) -> dict[str, Any]:
    """The fields experiments/compiled.py gives ClosedLoop's LoopConfig for ``scenario``, with
    the log's arrays."""
    simulator, q0 = scenario.build()
    controller = simulator.controller
    prm, sensors = simulator.params, simulator.sensors.params
    q, v, run = simulator.prepare(q0, None)
    arrays = {**run.series, **run.diagnostics, "contact_face": run.faces}
    for name, series in (("ref_x", run.ref_x), ("ref_v", run.ref_v), ("ref_a", run.ref_a)):
        arrays[name] = np.ascontiguousarray(series, dtype=float)
    arrays.update(compiled._noise(simulator, prm.steps))
    return dict(**compiled._controller(simulator, scenario.controller, controller,
                                       controller.task), arrays=arrays,
                boxes=[(*ob.center, *ob.half_extents, ob.stiffness, ob.damping)
                       for ob in simulator.contact.obstacles],
                time_constant=sensors.velocity_time_constant,
                torque_limit=simulator.torque_limit, steps=prm.steps, substeps=prm.substeps,
                physics_dt=prm.physics_dt, control_dt=prm.control_dt,
                rk4=prm.integrator == "rk4", max_joint_speed=prm.max_joint_speed, q0=q, v0=v)


@pytest.fixture(scope="module")
def thesis() -> dict[str, Any]:
    return _arguments(scenarios.thesis(duration=0.05))


@pytest.fixture(scope="module")
def panda() -> dict[str, Any]:
    return _arguments(scenarios.wall("panda", duration=0.02))


def _with(arguments: dict[str, Any], **changes: Any) -> dict[str, Any]:
    out = {**arguments, "arrays": {k: a.copy() for k, a in arguments["arrays"].items()}}
    out.update(changes)
    return out


def _array(arguments: dict[str, Any], name: str, value: np.ndarray) -> dict[str, Any]:
    out = _with(arguments)
    out["arrays"][name] = value
    return out


def _params(arguments: dict[str, Any], **changes: Any) -> dict[str, Any]:
    """``arguments`` with the controller's parameters changed (a value of ``MISSING``: the
    parameter left out)."""
    parameters = {**arguments["parameters"], **changes}
    return _with(arguments, parameters={k: v for k, v in parameters.items() if v is not MISSING})


MISSING = object()


def _approach(**surface: Any) -> dict[str, Any]:
    """The parameters of the thesis's approach shaping, its first surface's changed."""
    approach = compiled.parameters(
        scenarios.contact_aware_options(scenarios.thesis_obstacles())["approach"])
    approach["surfaces"][0].update(surface)
    return approach


WRONG = {
    "n one too many": (lambda a, b: _with(a, n=4),
                       "the plant model has nq = 3 and nv = 3, but nq = 3 and n = 4 were given"),
    "n of zero": (lambda a, b: _with(a, n=0),
                  "the plant model has nq = 3 and nv = 3, but nq = 3 and n = 0 were given"),
    "nq of another arm": (lambda a, b: _with(a, nq=7, n=7),
                          "the plant model has nq = 3 and nv = 3, but nq = 7 and n = 7 were "
                          "given"),
    "a plant of another robot": (lambda a, b: _with(a, plant=b["plant"]),
                                 "the plant model has nq = 7 and nv = 7, but nq = 3 and n = 3 "
                                 "were given"),
    "a controller model of another robot": (lambda a, b: _with(a, model=b["model"]),
                                            "the controller's model has nq = 7 and nv = 7, but "
                                            "nq = 3 and n = 3 were given"),
    "both models of another robot": (lambda a, b: _with(a, plant=b["plant"], model=b["model"]),
                                     "the plant model has nq = 7 and nv = 7, but nq = 3 and n "
                                     "= 3 were given"),
    "a frame past the end": (lambda a, b: _with(a, frame=10_000),
                             "end-effector frame index out of range"),
    "a negative frame": (lambda a, b: _with(a, frame=-1), "end-effector frame index out of "
                                                          "range"),
    "p of 4": (lambda a, b: _with(a, p=4), "the task dimension p must be 3 or 6, got 4"),
    "a short q0": (lambda a, b: _with(a, q0=np.zeros(2)),
                   "q0 must have nq = 3 entries and v0 n = 3, got 2 and 3"),
    "a long v0": (lambda a, b: _with(a, v0=np.zeros(9)),
                  "q0 must have nq = 3 entries and v0 n = 3, got 3 and 9"),
    "a short gain": (lambda a, b: _params(a, c1=np.ones(2)),
                     "parameter 'c1' must have 1 or 3 entries, got 2"),
    "a gain of the joints' size on an end-effector task": (
        lambda a, b: _params(a, leakage=np.ones(7)),
        "parameter 'leakage' must have 1 or 3 entries, got 7"),
    "a missing gain": (lambda a, b: _params(a, leakage=MISSING), "no parameter 'leakage'"),
    "a gain that is a text": (lambda a, b: _params(a, c2_bar="fast"),
                              "parameter 'c2_bar' must be a number or a vector, got a text"),
    "a parameter the law does not read": (
        lambda a, b: _params(a, new_option=1.0),
        "parameter 'new_option' is not one controller 'absmc-pid' reads"),
    "a parameter of a section the law does not read": (
        lambda a, b: _params(a, approach=_approach(normal=1.0)),
        "parameter 'approach.surfaces[0].normal' is not one controller 'absmc-pid' reads"),
    "a face that is none": (
        lambda a, b: _params(a, approach=_approach(face="+w")),
        "parameter 'approach.surfaces[0].face' must be one of +x, -x, +y, -y, +z, -z, got "
        "'+w'"),
    "a flag that is a number": (lambda a, b: _params(a, exact_c2_rate=1.0),
                                "parameter 'exact_c2_rate' must be a flag, got a number"),
    "a value the tree does not hold": (
        lambda a, b: _params(a, c1=object()),
        "parameter 'c1' is of type object: a parameter must be None, a bool, a number, a str, "
        "a float64 array of 1 or 2 dimensions, a dict or a list of dicts"),
    "a short torque limit": (lambda a, b: _with(a, torque_limit=np.ones(2)),
                             "torque_limit must have n entries"),
    "a 2x2 inertia estimate": (lambda a, b: _params(a, inertia_estimate=np.eye(2)),
                               "parameter 'inertia_estimate' must be 3×3, got 2×2"),
    "a posture of another arm": (lambda a, b: _params(a, posture=np.zeros(7)),
                                 "parameter 'posture' must have 3 entries, got 7"),
    "a controller it does not run": (lambda a, b: _with(a, controller="pid"),
                                     "no compiled controller 'pid'"),
    "no controller": (lambda a, b: _with(a, controller=""),
                      "controller must be set (absmc-pid, cartesian-impedance, "
                      "operational-space, computed-torque, yang or iadsc)"),
    "a joint-space law on an end-effector task": (
        lambda a, b: _with(a, controller="computed-torque",
                           parameters={"proportional_gain": 1.0, "derivative_gain": 1.0}),
        "controller 'computed-torque' is a joint-space law: it needs joint_task (p = n)"),
    "an impedance law on the joint task": (
        lambda a, b: _with(a, controller="cartesian-impedance", joint_task=True),
        "controller 'cartesian-impedance' works on an end-effector task, not the joint task"),
    "the approach option on the joint task": (
        lambda a, b: _params(_with(a, joint_task=True), approach=_approach()),
        "approach bounds the end effector's approach: it needs an end-effector task, not the "
        "joint task"),
    "the joint task of an arm with continuous joints": (
        lambda a, b: _with(a, joint_task=True, nq=9, n=6, p=6),
        "the joint task needs p = n = nq (revolute and prismatic joints only), got p = 6, nq = "
        "9 and n = 6"),
    "more steps than the log": (lambda a, b: _with(a, steps=a["steps"] + 1),
                                "array 'q' must be C-contiguous, of shape (51, 3) and of the "
                                "log's dtype"),
    "negative steps": (lambda a, b: _with(a, steps=-1), "steps must be >= 0, got -1"),
    "no substeps": (lambda a, b: _with(a, substeps=0), "substeps must be >= 1, got 0"),
    "a NaN physics step": (lambda a, b: _with(a, physics_dt=float("nan")),
                           "physics_dt, control_dt, max_joint_speed and time_constant must be "
                           "finite and > 0"),
    "a zero time constant": (lambda a, b: _with(a, time_constant=0.0),
                             "physics_dt, control_dt, max_joint_speed and time_constant must be "
                             "finite and > 0"),
    "a box of negative size": (lambda a, b: _with(a, boxes=[(0, 0, 0, -1, 1, 1, 1e4, 0)]),
                               "a box must be (center, half extents > 0, stiffness > 0, damping "
                               ">= 0), finite"),
    "a box more than the faces log": (lambda a, b: _with(a, boxes=[*a["boxes"], a["boxes"][0]]),
                                      "array 'contact_face' must be C-contiguous, of shape (50, "
                                      "3) and of the log's dtype"),
    "a missing log array": (lambda a, b: _with(a, arrays={k: x for k, x in a["arrays"].items()
                                                          if k != "tau"}), "no array 'tau'"),
    "a log of floats32": (lambda a, b: _array(a, "v", a["arrays"]["v"].astype(np.float32)),
                          "array 'v' must be C-contiguous, of shape (50, 3) and of the log's "
                          "dtype"),
    "a log array too short": (lambda a, b: _array(a, "force", np.zeros((10, 3))),
                              "array 'force' must be C-contiguous, of shape (50, 3) and of the "
                              "log's dtype"),
    "a Fortran-ordered log array": (lambda a, b: _array(a, "q", np.asfortranarray(
                                        a["arrays"]["q"])),
                                    "array 'q' must be C-contiguous, of shape (50, 3) and of the "
                                    "log's dtype"),
    "a strided reference": (lambda a, b: _array(a, "ref_x", np.zeros((50, 6))[:, ::2]),
                            "array 'ref_x' must be C-contiguous, of shape (50, 3) and of the "
                            "log's dtype"),
    "short position noise": (lambda a, b: _array(a, "position_noise", np.zeros((50, 3))),
                             "array 'position_noise' must be C-contiguous, of shape (51, 3) and "
                             "of the log's dtype"),
}


@pytest.mark.parametrize("case", WRONG)
def test_every_wrong_argument_is_a_python_error_naming_it(thesis, panda, case):
    make, message = WRONG[case]
    with pytest.raises(ValueError) as caught:
        engine.ClosedLoop(compiled.loop_config(engine, **make(thesis, panda)))
    assert str(caught.value) == message


@pytest.fixture(scope="module")
def joints() -> dict[str, dict[str, Any]]:
    """The loop's fields for each law of the 0.05 s joint-space study (the 2-DoF arm)."""
    study = compare.joint_space_study(duration=0.05)
    return {law: _arguments(study[law]) for law in ("yang", "iadsc")}


JOINT_WRONG = {
    "the joint task with p of the end effector": (
        lambda j: _with(j["yang"], p=3),
        "the joint task needs p = n = nq (revolute and prismatic joints only), got p = 3, nq = "
        "2 and n = 2"),
    "a zero observer time constant": (
        lambda j: _params(j["yang"], observer_time_constant=0.0),
        "parameter 'observer_time_constant' must be finite and > 0, got 0"),
    "a time constant of two entries": (
        lambda j: _params(j["iadsc"], surface_filter_time_constant=np.ones(2)),
        "parameter 'surface_filter_time_constant' must be a number, got a vector"),
    "a contact-aware option on a joint-space baseline": (
        lambda j: _params(j["yang"], approach=_approach()),
        "parameter 'approach' is not one controller 'yang' reads"),
    "a gain of another arm's joints": (
        lambda j: _params(j["iadsc"], surface_gain=np.ones(3)),
        "parameter 'surface_gain' must have 1 or 2 entries, got 3"),
    "a diagnostic array of the end effector's width": (
        lambda j: _array(j["yang"], "disturbance_estimate", np.zeros((50, 3))),
        "array 'disturbance_estimate' must be C-contiguous, of shape (50, 2) and of the log's "
        "dtype"),
    "a missing diagnostic array": (
        lambda j: _with(j["iadsc"], arrays={k: x for k, x in j["iadsc"]["arrays"].items()
                                            if k != "nu"}), "no array 'nu'"),
    "another law's diagnostic": (
        lambda j: _array(j["iadsc"], "disturbance_estimate", np.zeros((50, 2))),
        "array 'disturbance_estimate' is not one the engine reads or writes (it writes "
        "[contact_face, force, force_command, k_hat, nu, q, q_measured, sigma, tau, "
        "tau_applied, v, v_measured, x])"),
}


@pytest.mark.parametrize("case", JOINT_WRONG)
def test_every_wrong_argument_of_the_joint_task_is_a_python_error_naming_it(joints, case):
    make, message = JOINT_WRONG[case]
    with pytest.raises(ValueError) as caught:
        engine.ClosedLoop(compiled.loop_config(engine, **make(joints)))
    assert str(caught.value) == message


def _renamed(text: str) -> tuple[str, list[str]]:
    """The model ``text`` with its first joint renamed (same sizes), and its joint names."""
    import pinocchio as pin

    model = pin.Model()
    model.loadFromString(text)
    names = list(model.names)[1:]
    model.names[1] = "another_joint"
    return model.saveToString(), names


def test_models_of_the_same_size_with_other_joints_are_refused(thesis):
    plant, names = _renamed(thesis["plant"])
    with pytest.raises(ValueError) as caught:
        engine.ClosedLoop(compiled.loop_config(engine, **_with(thesis, plant=plant)))
    assert str(caught.value) == (
        "the plant model and the controller's model are different arms: joints "
        f"[another_joint, {', '.join(names[1:])}] and [{', '.join(names)}]")


def test_a_plant_that_is_not_a_model_is_a_python_error(thesis):
    with pytest.raises(RuntimeError):
        engine.ClosedLoop(compiled.loop_config(
            engine, **_with(thesis, plant="not a pinocchio model")))


def _advance_in(loop, threads: int, steps: int) -> None:
    def work():
        while loop.done < steps:
            loop.advance(min(loop.done + 3, steps))

    pool = [threading.Thread(target=work) for _ in range(threads)]
    for thread in pool:
        thread.start()
    for thread in pool:
        thread.join()


def test_two_threads_advancing_one_loop_write_the_log_of_one(thesis):
    alone, shared = _with(thesis), _with(thesis)
    single = engine.ClosedLoop(compiled.loop_config(engine, **alone))
    _advance_in(single, 1, thesis["steps"])
    loop = engine.ClosedLoop(compiled.loop_config(engine, **shared))
    _advance_in(loop, 2, thesis["steps"])
    assert loop.done == single.done == thesis["steps"]
    for name in ("q", "v", "tau", "force", "s", "k_hat"):
        np.testing.assert_array_equal(shared["arrays"][name], alone["arrays"][name])
    assert np.isfinite(shared["arrays"]["q"]).all()
