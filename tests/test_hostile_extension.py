"""The compiled engine's extension called directly with every wrong argument: each is a Python
error naming it, never a write past an array or a crash of the interpreter; two threads
advancing one loop take turns and write the log a single thread writes."""

from __future__ import annotations

import dataclasses
import functools
import re
import threading
import types
from collections.abc import Sequence
from typing import Annotated, Any, Literal, Union, get_args, get_origin, get_type_hints

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from hybrid_impedance.experiments import compare, compiled, scenarios
from hybrid_impedance.model.engine_support import fields_run_by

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
                     "parameter 'c1' must be a number or have 3 entries, got 2"),
    "a gain of the joints' size on an end-effector task": (
        lambda a, b: _params(a, leakage=np.ones(7)),
        "parameter 'leakage' must be a number or have 3 entries, got 7"),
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
        "parameter 'surface_gain' must be a number or have 2 entries, got 3"),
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


# ------------------------------------------------------------------ the parameter tree, hostile
# The tree the extension converts (LoopConfig.parameters) and the readers of its laws: bounded
# (depth, values, array entries, text length), no recursion without end on a dict or a list
# that holds itself, and every number finite and in its field's range, each error one line
# naming the parameter by its path.

LIMITS = engine.PARAMETER_LIMITS


def _holding_itself() -> dict[str, Any]:
    """A variable_c2 section that holds itself under ``sigma``."""
    section: dict[str, Any] = {"selection": np.array([0.0, 1.0, 0.0]), "eta": 1.0}
    section["sigma"] = section
    return section


def _nested(levels: int) -> dict[str, Any]:
    """``levels`` dicts, each the ``x`` of the one around it."""
    tree: dict[str, Any] = {}
    for _ in range(levels - 1):
        tree = {"x": tree}
    return tree


def _surfaces_holding_themselves() -> dict[str, Any]:
    """An approach section whose list of surfaces holds itself (in its first surface)."""
    surfaces: list[Any] = []
    surfaces.append({"face": "+z", "position": 0.33, "again": surfaces})
    return {"surfaces": surfaces, "contact_speed": 0.05, "time_constant": 0.2}


def _section(options: Any, **changes: Any) -> dict[str, Any]:
    """The tree of the parameter object ``options``, with ``changes``."""
    return {**compiled.parameters(options), **changes}


def _selection(**changes: Any) -> dict[str, Any]:
    from hybrid_impedance.control.contact_aware import ContactSelection

    return _section(ContactSelection(), **changes)


def _integral(**changes: Any) -> dict[str, Any]:
    from hybrid_impedance.control.contact_aware import IntegralManagement

    return _section(IntegralManagement(), **changes)


def _approach_with(**changes: Any) -> dict[str, Any]:
    return {**_approach(), **changes}


NAN, INF = float("nan"), float("inf")
RULE = "must be a str of 1 to 64 characters, none a control character"
TREE_WRONG = {
    # non-finite and out of range, by the field's declaration
    "a NaN c1": (dict(c1=NAN), "parameter 'c1' must be finite and > 0, got nan"),
    "an infinite reaching gain": (dict(reaching_gain=INF),
                                  "parameter 'reaching_gain' must be finite and > 0, got inf"),
    "c1 = 1e400 (a float: inf)": (dict(c1=1e400), "parameter 'c1' must be finite and > 0, got inf"),
    "c1 = 10**400 (an int)": (dict(c1=10**400),
                              "parameter 'c1' is an int too large for a float64 (more than about "
                              "1.8e308): give a finite number"),
    "c1 = -10**400": (dict(c1=-10**400), "parameter 'c1' is an int too large for a float64 (more "
                                         "than about 1.8e308): give a finite number"),
    "a negative entry of c1": (dict(c1=np.array([30.0, -1.0, 20.0])),
                               "parameter 'c1[1]' must be finite and > 0, got -1"),
    "a NaN entry of c2_bar": (dict(c2_bar=np.array([20.0, 40.0, NAN])),
                              "parameter 'c2_bar[2]' must be finite and > 0, got nan"),
    "a zero gain": (dict(force_gain=0), "parameter 'force_gain' must be finite and > 0, got 0"),
    "a negative leakage": (dict(leakage=-0.1),
                           "parameter 'leakage' must be finite and >= 0, got -0.1"),
    "an infinite k_hat0": (dict(k_hat0=-INF), "parameter 'k_hat0' must be finite and >= 0, got "
                                              "-inf"),
    "a NaN posture": (dict(posture=np.array([NAN, 0.0, 0.0])),
                      "parameter 'posture[0]' must be finite, got nan"),
    "a NaN posture gain": (dict(posture_damping=NAN),
                           "parameter 'posture_damping' must be finite and >= 0, got nan"),
    "an infinite inertia estimate": (dict(inertia_estimate=np.diag([1.0, 1.0, INF])),
                                     "parameter 'inertia_estimate[2][2]' must be finite, got inf"),
    "an inertia estimate not positive definite": (
        dict(inertia_estimate=-np.eye(3)),
        "parameter 'inertia_estimate' must be symmetric positive definite"),
    "an inertia estimate not symmetric": (
        dict(inertia_estimate=np.eye(3) + np.triu(np.ones((3, 3)), 1)),
        "parameter 'inertia_estimate' must be symmetric positive definite"),
    "a selection of 0.5": (dict(variable_c2={"selection": np.array([0.0, 0.5, 0.0]), "eta": 1.0}),
                           "parameter 'variable_c2.selection[1]' must be finite and 0 or 1, got "
                           "0.5"),
    "a NaN eta": (dict(variable_c2={"selection": 1.0, "eta": NAN}),
                  "parameter 'variable_c2.eta' must be finite and > 0, got nan"),
    "approach.time_constant = 0": (dict(approach=_approach_with(time_constant=0.0)),
                                   "parameter 'approach.time_constant' must be finite and > 0, "
                                   "got 0"),
    "a negative contact speed": (dict(approach=_approach_with(contact_speed=-0.05)),
                                 "parameter 'approach.contact_speed' must be finite and > 0, got "
                                 "-0.05"),
    "an infinite surface position": (dict(approach=_approach(position=INF)),
                                     "parameter 'approach.surfaces[0].position' must be finite, "
                                     "got inf"),
    "no surface": (dict(approach=_approach_with(surfaces=[])),
                   "parameter 'approach.surfaces' must hold one or more surfaces"),
    "two surfaces on one axis": (
        dict(approach=_approach_with(surfaces=[{"face": "+z", "position": 0.33},
                                               {"face": "-z", "position": 0.1}])),
        "parameter 'approach.surfaces[1].face' is on the axis of parameter "
        "'approach.surfaces[0].face': at most one surface per axis"),
    "dwell = NaN": (dict(contact_selection=_selection(dwell=NAN)),
                    "parameter 'contact_selection.dwell' must be finite and >= 0, got nan"),
    "a zero force_on": (dict(contact_selection=_selection(force_on=0.0)),
                        "parameter 'contact_selection.force_on' must be finite and > 0, got 0"),
    "a release above the touch": (dict(contact_selection=_selection(force_off=2.0)),
                                  "parameter 'contact_selection.force_off' = 2 is above parameter "
                                  "'contact_selection.force_on' = 1: the release threshold must "
                                  "not exceed the touch one"),
    "stiffen_from above 1": (dict(contact_selection=_selection(stiffen_from=1.5)),
                             "parameter 'contact_selection.stiffen_from' must be finite and in "
                             "(0, 1], got 1.5"),
    "stiffen_rate of 1": (dict(contact_selection=_selection(stiffen_rate=1.0)),
                          "parameter 'contact_selection.stiffen_rate' must be finite and in "
                          "(0, 1), got 1"),
    "a zero windup limit": (dict(integral=_integral(windup_limit=0.0)),
                            "parameter 'integral.windup_limit' must be finite and > 0, got 0"),
    # wrong kinds
    "a gain that is a flag": (dict(c1=True),
                              "parameter 'c1' must be a number or a vector, got a flag"),
    "a flag that is a text": (dict(exact_c2_rate="false"),
                              "parameter 'exact_c2_rate' must be a flag, got a text"),
    "a flag that is an int": (dict(exact_c2_rate=1), "parameter 'exact_c2_rate' must be a flag, "
                                                     "got a number"),
    "a number that is a text": (dict(approach=_approach_with(time_constant="0.2")),
                                "parameter 'approach.time_constant' must be a number, got a "
                                "text"),
    "a section that is a number": (dict(variable_c2=1.0),
                                   "parameter 'variable_c2' must be a section, got a number"),
    "a list of sections that is a section": (
        dict(approach=_approach_with(surfaces={"face": "+z", "position": 0.3})),
        "parameter 'approach.surfaces' must be a list of sections, got a section"),
    "a float32 gain": (dict(c1=np.ones(3, dtype=np.float32)),
                       "parameter 'c1' is of type ndarray: a parameter must be None, a bool, a "
                       "number, a str, a float64 array of 1 or 2 dimensions, a dict or a list of "
                       "dicts"),
    "a NumPy int": (dict(c1=np.int64(3)),
                    "parameter 'c1' is of type int64: a parameter must be None, a bool, a "
                    "number, a str, a float64 array of 1 or 2 dimensions, a dict or a list of "
                    "dicts"),
    # self reference and depth
    "a variable_c2 that holds itself": (dict(variable_c2=_holding_itself()),
                                        "parameter 'variable_c2.sigma' refers to itself: a dict "
                                        "or a list of the tree holds itself"),
    "a list of surfaces that holds itself": (
        dict(approach=_surfaces_holding_themselves()),
        "parameter 'approach.surfaces[0].again' refers to itself: a dict or a list of the tree "
        "holds itself"),
    "33 levels": (dict(variable_c2=_nested(32)),
                  "parameter 'variable_c2" + ".x" * 31 + "' nests deeper than 32 levels of dicts "
                  "and lists (or refers to itself): the parameters of a controller are at most 32 "
                  "levels deep"),
    # sizes and texts
    "an array past the entries": (dict(c1=np.zeros(LIMITS["entries"] + 1)),
                                  "parameter 'c1' has 1000001 entries, past the 1000000 numbers "
                                  "the arrays of a tree of parameters hold at most"),
    "two arrays past the entries": (dict(c1=np.zeros(600_000), c2_bar=np.zeros(600_000)),
                                    "parameter 'c2_bar' has 600000 entries, past the 1000000 "
                                    "numbers the arrays of a tree of parameters hold at most"),
    "a section past the values": (dict(extra={f"x{i}": 0.0 for i in range(LIMITS["values"])}),
                                  "parameter 'extra' holds 10000 values, past the 10000 values a "
                                  "tree of parameters holds at most"),
    "a name in a section that is not a str": (
        dict(variable_c2={"selection": 1.0, "eta": 1.0, (1, 2): 0.0}),
        f"a parameter's name in 'variable_c2' {RULE}, got tuple"),
    "a face with a line break": (dict(approach=_approach(face="+z\n")),
                                 f"parameter 'approach.surfaces[0].face' {RULE}, got one of 3 "
                                 "characters"),
    "a text that is not valid text": (dict(approach=_approach(face="+\udc80")),
                                      f"parameter 'approach.surfaces[0].face' {RULE}, got one of "
                                      "2 characters that is not valid text"),
}


@pytest.mark.parametrize("case", TREE_WRONG)
def test_every_wrong_parameter_is_one_line_naming_it(thesis, case):
    changes, message = TREE_WRONG[case]
    with pytest.raises(ValueError) as caught:
        engine.ClosedLoop(compiled.loop_config(engine, **_params(thesis, **changes)))
    assert str(caught.value) == message


NAMES_WRONG = {
    "a name that is not a str": ({1: 2.0}, "got int"),
    "a name of 65 characters": ({"x" * 65: 1.0}, "got one of 65 characters"),
    "an empty name": ({"": 1.0}, "got one of 0 characters"),
}


@pytest.mark.parametrize("case", NAMES_WRONG)
def test_a_name_that_is_not_a_short_text_is_refused(case):
    tree, got = NAMES_WRONG[case]
    with pytest.raises(ValueError) as caught:
        engine.LoopConfig().parameters = tree
    assert str(caught.value) == f"a parameter's name in the parameters {RULE}, {got}"


@pytest.mark.parametrize("tree", [[], None, 1.0, "c1"])
def test_a_tree_that_is_not_a_dict_is_refused(tree):
    with pytest.raises(ValueError, match="^the parameters must be a dict$"):
        engine.LoopConfig().parameters = tree


def test_the_limits_are_the_python_side_s():
    from hybrid_impedance.model.serialization import MAX_DEPTH

    assert LIMITS == {"depth": MAX_DEPTH, "values": 10_000, "entries": 1_000_000, "text": 64}


def test_a_tree_at_the_limits_converts_and_reads_back():
    """The bounds are the largest accepted: 32 levels, 10 000 values, 10⁶ array entries, names
    of 64 characters; the tree reads back as it was given."""
    config = engine.LoopConfig()
    deep = _nested(31)                                 # levels 2 to 32, holding 30 values
    tree = {"deep": deep, "n" * 64: np.arange(LIMITS["entries"], dtype=float),
            "many": {f"x{i}": float(i) for i in range(LIMITS["values"] - 3 - 30)}}
    config.parameters = tree
    back = config.parameters
    assert back["deep"] == deep and back["many"] == tree["many"]
    assert np.array_equal(back["n" * 64], tree["n" * 64])


def test_the_run_maps_a_refused_value_to_a_parameter_error(monkeypatch):
    """Scenario.run on the compiled engine: a value the extension refuses (here a NaN gain put
    into the tree Python sends) is the toolkit's one-line ParameterError naming it."""
    from hybrid_impedance.model.errors import ParameterError

    sent = compiled.parameters

    def with_nan(params, path="controller"):
        return {**sent(params, path), "c1": float("nan")}

    monkeypatch.setattr(compiled, "parameters", with_nan)
    with pytest.raises(ParameterError, match=r"^parameter 'c1' must be finite and > 0, got nan$"):
        scenarios.thesis(duration=0.02).run(engine="compiled")


# ------------------------------------------------ Python's side of the tree (compiled.parameters)
def test_a_parameter_object_that_holds_itself_is_a_parameter_error():
    from hybrid_impedance.control.impedance import VariableC2
    from hybrid_impedance.model.errors import ParameterError

    schedule = VariableC2(selection=(0.0, 1.0, 0.0), eta=1.0)
    object.__setattr__(schedule, "eta", schedule)         # frozen, but not against this
    params = scenarios.thesis_controller()
    object.__setattr__(params, "variable_c2", schedule)
    with pytest.raises(ParameterError) as caught:
        compiled.parameters(params)
    assert str(caught.value) == (
        "controller.variable_c2" + ".eta" * 31 + " nests parameter objects deeper than 32 "
        "levels (or holds itself): the compiled engine takes at most 32")


@pytest.mark.parametrize("value", [10**400, -(10**400), 10**10_000],
                         ids=["10**400", "-10**400", "10**10000"])    # str() refuses the last
def test_an_int_too_large_for_a_float64_is_a_parameter_error(value):
    from hybrid_impedance.model.errors import ParameterError

    with pytest.raises(ParameterError) as caught:
        compiled._parameter(value, "controller.c1")
    assert str(caught.value) == (f"controller.c1 = an int of {value.bit_length()} bits is too "
                                 "large for the compiled engine's float64 (1024 bits at most); "
                                 "give a finite number")


def test_a_list_that_holds_itself_is_a_parameter_error():
    from hybrid_impedance.model.errors import ParameterError

    items: list[Any] = [1.0]
    items.append(items)
    with pytest.raises(ParameterError, match=r"^controller\.posture = \[1\.0, \[1\.0, .*\] is "
                                             "none of what the compiled engine takes"):
        compiled._parameter(items, "controller.posture")


def test_a_value_whose_repr_breaks_lines_is_named_on_one_line():
    from hybrid_impedance.model.errors import ParameterError

    with pytest.raises(ParameterError) as caught:
        compiled._parameter(np.zeros((3, 3, 3)), "controller.c1")
    assert "\n" not in str(caught.value)
    assert str(caught.value).startswith("controller.c1 = array(")


# ------------------------------------- what crashed the interpreter, in a fresh one (a subprocess)
CRASHED = {
    "a dict that holds itself":
        ("d = {'selection': 1.0, 'eta': 1.0}\nd['sigma'] = d\ntree = {'variable_c2': d}",
         "parameter 'variable_c2.sigma' refers to itself: a dict or a list of the tree holds "
         "itself"),
    "a list that holds itself":
        ("s = []\ns.append({'x': s})\ntree = {'approach': {'surfaces': s}}",
         "parameter 'approach.surfaces[0].x' refers to itself: a dict or a list of the tree holds "
         "itself"),
    "100 000 levels of dicts":
        ("tree = {}\nfor _ in range(100_000):\n    tree = {'x': tree}",
         "parameter '" + ".".join(["x"] * 32) + "' nests deeper than 32 levels of dicts and lists "
         "(or refers to itself): the parameters of a controller are at most 32 levels deep"),
    "100 000 levels of lists":
        ("tree = {}\nfor _ in range(100_000):\n    tree = {'s': [tree]}",
         "parameter '" + ".".join(["s[0]"] * 16) + "' nests deeper than 32 levels of dicts and "
         "lists (or refers to itself): the parameters of a controller are at most 32 levels "
         "deep"),
}


@pytest.mark.corpus
@pytest.mark.parametrize("case", CRASHED)
def test_what_crashed_the_interpreter_is_one_line_naming_it(case):
    """Each tree ended the interpreter (SIGSEGV, a cyclic list after 3.9 GB): in a fresh one,
    with 2 GB of address space at most (but under engine/asan.sh, whose shadow memory reserves
    terabytes of it), it is one line naming the parameter."""
    import subprocess
    import sys

    build, message = CRASHED[case]
    script = ("import os, resource\n"
              "if 'libasan' not in os.environ.get('LD_PRELOAD', ''):\n"
              "    resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))\n"
              "import hybrid_impedance_engine as engine\n"
              f"{build}\n"
              "try:\n"
              "    engine.LoopConfig().parameters = tree\n"
              "except ValueError as err:\n"
              "    print(err)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout == message + "\n"


# ------------------------------------------------- a property from the controllers' declarations
# Each leaf of a shipped controller's tree (a field the compiled engine runs, found by
# engine_support.fields_run_by in the class and in each nested parameter class) is given a value
# drawn from its annotation's kind (a gain: numbers and vectors; a flag: bools; a text: texts;
# a matrix; None where the field is optional), any float (NaN, ±inf, negative, 0, huge) and
# size, or a hostile one (a wrong kind, a dict that holds itself, 40 levels, an int past a
# float64, an array of another dtype). The Python reader is the oracle: where it accepts the
# value (the parameter object and Scenario.build), the extension runs the tree a few steps; where
# it refuses, the extension refuses in one line that names the parameter by its path. A section
# (a nested parameter object, a list of them) is given the hostile values only, refused.

def _base_scenarios() -> dict[str, Any]:
    from hybrid_impedance.control.contact_aware import IntegralManagement

    aware = scenarios.thesis(duration=0.01, contact_aware=True)
    contact, joint = compare.contact_study(duration=0.01), compare.joint_space_study(duration=0.01)
    return {
        "absmc-pid": aware.replace(controller=dataclasses.replace(
            aware.controller, integral=IntegralManagement(0.5, "reset"))),
        "absmc-pid on panda": scenarios.wall("panda", duration=0.005),
        "cartesian-impedance": contact["cartesian-impedance"],
        "operational-space": contact["operational-space"],
        **{law: joint[law] for law in ("computed-torque", "yang", "iadsc")}}


BASES = _base_scenarios()


def _fields(params: Any, steps: tuple[Any, ...] = ()):
    """(steps, annotation) of each field of ``params`` the compiled engine runs, nested ones
    included (a section's own entry has the annotation None after its leaves'); steps: the
    names and list indices from the top of the tree."""
    hints = get_type_hints(type(params), include_extras=True)
    for name in fields_run_by(type(params), "compiled"):
        value = getattr(params, name)
        if dataclasses.is_dataclass(value):
            yield from _fields(value, (*steps, name))
            yield (*steps, name), None
        elif isinstance(value, tuple) and value and dataclasses.is_dataclass(value[0]):
            for i, item in enumerate(value):
                yield from _fields(item, (*steps, name, i))
            yield (*steps, name), None
        else:
            yield (*steps, name), hints[name]


def _path(steps: tuple[Any, ...]) -> str:
    return "".join(f"[{s}]" if isinstance(s, int) else f".{s}" for s in steps).lstrip(".")


def _set_tree(tree: Any, steps: tuple[Any, ...], value: Any) -> Any:
    """A copy of ``tree`` (dicts and lists copied along ``steps``) with ``value`` there."""
    head, *rest = steps
    out = dict(tree) if isinstance(tree, dict) else list(tree)
    out[head] = _set_tree(tree[head], tuple(rest), value) if rest else value
    return out


def _set_object(params: Any, steps: tuple[Any, ...], value: Any) -> Any:
    """``params`` with ``value`` at ``steps``, rebuilt (and so validated) by its classes."""
    head, *rest = steps
    if isinstance(head, int):
        items = list(params)
        items[head] = _set_object(items[head], tuple(rest), value)
        return tuple(items)
    inner = _set_object(getattr(params, head), tuple(rest), value) if rest else value
    return dataclasses.replace(params, **{head: inner})


HOSTILE = st.sampled_from([
    "text", True, None, {}, [], [{}], 10**400, -(10**400), np.ones(3, dtype=np.float32),
    np.zeros((2, 2, 2)), np.int64(1), complex(1, 1)]) | st.builds(object) | st.builds(
        _holding_itself) | st.builds(_nested, st.integers(33, 40))
REAL = st.floats(allow_nan=True, allow_infinity=True) | st.integers(-3, 10**6) | st.sampled_from(
    [0.0, -0.0, 1.0, 0.5, 1e-300, 1e300])


def _vectors(sizes: list[int]) -> st.SearchStrategy[np.ndarray]:
    from hypothesis.extra import numpy as hnp

    return st.sampled_from(sizes).flatmap(lambda n: hnp.arrays(
        np.float64, n, elements=st.floats(allow_nan=True, allow_infinity=True)
        | st.sampled_from([0.0, 1.0, 2.0, 30.0]))) | st.sampled_from(sizes).map(
            lambda n: np.linspace(1.0, 2.0, n))


def _kinds(hint: Any) -> set[str]:
    """The kinds of value a field annotated ``hint`` takes: "none", "flag", "text", "matrix"
    (a sequence of sequences), "section" (a parameter class) or "numbers" (a float, a
    sequence of them, an array)."""
    inner = get_args(hint)[0] if get_origin(hint) is Annotated else hint
    options = get_args(inner) if get_origin(inner) in (Union, types.UnionType) else (inner,)
    kinds = set()
    for option in options:
        if option is type(None):
            kinds.add("none")
        elif option is bool:
            kinds.add("flag")
        elif option is str or get_origin(option) is Literal:
            kinds.add("text")
        elif get_origin(option) is Sequence and get_origin(get_args(option)[0]) is Sequence:
            kinds.add("matrix")
        elif dataclasses.is_dataclass(option):
            kinds.add("section")                     # an option left out (None) in the base
        else:
            kinds.add("numbers")
    return kinds - {"numbers"} if "matrix" in kinds else kinds


@functools.cache
def _built(base: str) -> tuple[dict[str, Any], int, list[int]]:
    """The loop's arguments of the scenario ``base``, its task dimension p, and the vector sizes
    to draw (0, 1, p, p + 1, n and nq)."""
    simulator, _ = BASES[base].build()
    p, robot = simulator.controller.dim, simulator.controller.task.robot
    return _arguments(BASES[base]), p, sorted({0, 1, p, p + 1, robot.nv, robot.nq})


def _values(hint: Any, base: str) -> st.SearchStrategy[Any]:
    """Values for a field annotated ``hint`` (of its kinds, any size) and hostile ones."""
    if hint is None:                                 # a section: None would turn it off
        return HOSTILE.filter(lambda value: value is not None)
    _, p, sizes = _built(base)
    inner = get_args(hint)[0] if get_origin(hint) is Annotated else hint
    texts = [a for a in get_args(inner) if isinstance(a, str)] or ["+x", "-x", "+y", "-z"]
    kinds = {
        "none": st.none(),
        "flag": st.booleans() | st.sampled_from(["true", 1]),
        "text": st.sampled_from([*texts, "+w", "", "KEEP", "keep\n", "x" * 65]),
        "numbers": REAL | _vectors(sizes),
        "matrix": st.sampled_from([np.eye(p) * 2.0, -np.eye(p), np.eye(p + 1),
                                   np.eye(p) + np.triu(np.ones((p, p)), 1),
                                   np.full((p, p), np.nan), np.eye(p)[:, :-1]]),
        "section": st.nothing(),
    }
    return st.one_of(HOSTILE, *(kinds[k] for k in sorted(_kinds(hint))))


CASES = [(base, steps, hint) for base, scenario in BASES.items()
         for steps, hint in _fields(scenario.controller)]


@st.composite
def _case(draw):
    base, steps, hint = draw(st.sampled_from(CASES))
    return base, steps, draw(_values(hint, base)), hint is None


def _of_the_tree(value: Any) -> bool:
    """Whether ``value`` is of a kind the tree holds (LoopConfig.parameters): None, a bool, a
    Python number, a str, a float64 array of 1 or 2 dimensions, a dict or a list."""
    if isinstance(value, np.ndarray):
        return value.dtype == np.float64 and value.ndim in (1, 2)
    return value is None or type(value) in (bool, int, float, str, dict, list)


def _python_accepts(base: str, steps: tuple[Any, ...], value: Any) -> dict[str, Any] | None:
    """The loop's arguments of the scenario ``base`` with ``value`` at ``steps``, if the Python
    reader accepts it (the parameter classes, then Scenario.build), else None; None too for a
    value the tree does not hold (a float32 array, a NumPy int: compiled.parameters converts
    those, the extension refuses them)."""
    if not _of_the_tree(value):
        return None
    scenario = BASES[base]
    try:
        return _arguments(scenario.replace(
            controller=_set_object(scenario.controller, steps, value)))
    except Exception:                    # a refusal, whatever its kind
        return None


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(case=_case())
def test_a_tree_from_the_declarations_runs_or_is_one_line_naming_the_parameter(case):
    base, steps, value, section = case
    scenario = BASES[base]
    tree = _set_tree(compiled.parameters(scenario.controller), steps, value)
    accepted = None if section else _python_accepts(base, steps, value)
    arguments = accepted or _built(base)[0]
    try:
        loop = engine.ClosedLoop(compiled.loop_config(engine, **{**_with(arguments),
                                                                 "parameters": tree}))
    except ValueError as err:
        assert accepted is None, f"refused what Python accepts: {err}"
        message = str(err)
        assert "\n" not in message and len(message) < 2000
        assert re.search(rf"'{re.escape(_path(steps))}[\[.']", message), message
        event("refused")
        return
    assert accepted is not None, f"ran {_path(steps)} = {value!r:.80}, which Python refuses"
    loop.advance(3)
    assert loop.done >= 1
    event("ran")

