"""Cost of one closed-loop step on the Python and the compiled engine, against the floor of the
Pinocchio calls that step makes, for every controller the toolkit ships: the thesis scenario
and the Panda wall scenario (ABSMC-PID, with and without its contact-aware options, and the two
impedance baselines with the ABSMC-PID's impedance) and the joint-space study on the 2-DoF arm
(ABSMC-PID on the joint task, computed torque, IADSC and Yang et al.'s controller).

Run: python benchmarks/bench_step.py [--repeats N]
Prints, per scenario, µs per control step and the real-time factor of the Python engine (the
scenario's first controller) and of each controller's compiled step, that step's own C++ floor
and the ratio: the floor is the Pinocchio calls of one step timed alone in C++
(``hybrid_impedance_engine.pinocchio_floor``), the best of many short blocks: the controller's
model pass (every law but Yang et al.'s, which uses no model: its floor is the plant's calls
only), the sensing pass and the RK4 stages. The same calls are timed from Python too, for the
first controller. A loop's figure is the whole run's after its first 1 %, each 1 % of the run
(the interval between two progress reports) taken at its best over --repeats runs on Python
and, on the compiled engine, at the best of --repeats rounds of 3 runs (the controllers' runs
alternate, and each round is followed by the floors, so that loop and floor are timed under
the same load, each at its best): wall-clock time that other work on the machine raises,
for minutes at a time as well as in short bursts, so short intervals, of which one run among
several usually misses that work, and the load average printed too. Without the compiled engine
(``pip install ./engine``) only the Python figures are printed.

A user's law (the how-to's TaskPD, docs/how-to/your-controller.md, as written there) is timed
beside them on the thesis and the Panda wall: on the Python engine, and on the compiled loop,
which calls it in Python at every step (``engine_path`` "python law"), with its ratio to the
compiled ABSMC-PID step and the Python engine's speed-up. Where its time goes on the compiled
loop: two laws replay TaskPD's outputs of the same run step by step (the same trajectory), one
alone (the loop, the task's terms computed in C++, the call into Python, the step's Measurement
and Reference, the output taken into the log) and one after calling ``task.update`` (the terms
handed to the task); TaskPD's own row adds its arithmetic in NumPy.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import timeit
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

import hybrid_impedance as hi
from hybrid_impedance import Impedance, Scenario
from hybrid_impedance.control.baselines import (
    CartesianImpedanceParams,
    OperationalSpaceParams,
    YangParams,
)
from hybrid_impedance.control.tasks import JointTask
from hybrid_impedance.experiments import compare, scenarios

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from user_laws import TaskPD, TaskPDLaw  # noqa: E402  (the how-to's law, as the tests run it)

try:
    import hybrid_impedance_engine
except ImportError:
    hybrid_impedance_engine = None


def python_floor(scenario: Scenario, q, v, tau, repeats: int = 50, blocks: int = 200) -> float:
    """µs of the Pinocchio calls one control step makes, called from Python without any of the
    Python around them: the controller's model pass, the sensing pass and first RK4 stage, the
    other RK4 stages and the q ⊕ δ of RK4."""
    simulator, _ = scenario.build()
    plant, model = simulator.plant, simulator.controller.task.robot
    pm, pd, pf = plant.model, plant.data, plant.ee_id
    mm, md, mf = model.model, model.data, model.ee_id
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    substeps = scenario.simulation.substeps

    def plant_kinematics():
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacement(pm, pd, pf)
        pin.getFrameJacobian(pm, pd, pf, lwa)

    def step():
        pin.computeCoriolisMatrix(mm, md, q, v)                  # controller's model pass
        pin.updateFramePlacement(mm, md, mf)
        pin.getFrameJacobian(mm, md, mf, lwa)
        pin.getFrameJacobianTimeVariation(mm, md, mf, lwa)
        pin.crba(mm, md, q)
        pin.computeGeneralizedGravity(mm, md, q)
        plant_kinematics()                                       # sensing = RK4 stage 1
        pin.aba(pm, pd, q, v, tau)
        for _ in range(4 * substeps - 1):                        # the other RK4 stages
            pin.integrate(pm, q, v)
            plant_kinematics()
            pin.aba(pm, pd, q, v, tau)
        for _ in range(substeps):
            pin.integrate(pm, q, v)

    return min(timeit.repeat(step, number=repeats, repeat=blocks)) / repeats * 1e6


_REPLAYED: list[hi.ControlOutput] = []
"""The outputs :class:`_Replay` returns, one per step: TaskPD's own on the same run."""


@dataclass(frozen=True)
class _Replay(hi.ControllerParams, tag="bench-step-taskpd-replayed"):
    """TaskPD's outputs of the same run replayed, step by step: on the compiled loop, what a
    law in Python costs beyond its own arithmetic (the same run, so the same trajectory)."""

    def build(self, model, control_dt, task):
        return _ReplayLaw(TaskPD(), task)


@dataclass(frozen=True)
class _UpdateThenReplay(hi.ControllerParams, tag="bench-step-taskpd-update-replayed"):
    """:class:`_Replay` after ``task.update`` at the measurement (the terms handed in)."""

    def build(self, model, control_dt, task):
        law = _ReplayLaw(TaskPD(), task)
        law.update = True
        return law


class _ReplayLaw(TaskPDLaw):
    update = False

    def reset(self):
        self.k = 0

    def step(self, measurement, reference):
        if self.update:
            self.task.update(measurement.q, measurement.v)
        out, self.k = _REPLAYED[self.k], self.k + 1
        return out


def replayed(user: Scenario) -> dict[str, Scenario]:
    """``user``'s scenario with TaskPD's outputs of its run replayed (:class:`_Replay`), alone
    and after ``task.update``."""
    result = user.run(engine="compiled")
    _REPLAYED[:] = [hi.ControlOutput(tau, force, {"error_norm": norm})
                    for tau, force, norm in zip(result.tau.copy(), result.force_command.copy(),
                                                result.diagnostics["error_norm"].copy(),
                                                strict=True)]
    return {"compiled loop, TaskPD's outputs replayed": user.replace(controller=_Replay()),
            "  the same after task.update (terms handed)": user.replace(
                controller=_UpdateThenReplay())}


def model_pass(scenario: Scenario) -> bool:
    """Whether ``scenario``'s controller evaluates its model each step (all but Yang et al.'s)."""
    return not isinstance(scenario.controller, YangParams)


def compiled_floor(scenario: Scenario, q, v, tau, with_model: bool, repeats: int = 200,
                   blocks: int = 500) -> float:
    """The Pinocchio calls of one step of ``scenario`` timed in C++ by the extension, with the
    controller's model pass if ``with_model``."""
    simulator, _ = scenario.build()
    plant, task = simulator.plant, simulator.controller.task
    model = task.robot
    rows = 3 if isinstance(task, JointTask) else simulator.controller.dim  # the frame's rows
    return hybrid_impedance_engine.pinocchio_floor(
        plant.model.saveToString(), model.model.saveToString(), model.ee_id, rows, q, v, tau,
        scenario.simulation.substeps, repeats, blocks, model_pass=with_model)


def intervals(scenario: Scenario, engine: str) -> tuple[np.ndarray, object]:
    """The wall-clock s between the successive progress reports (every 1 %) of one run, and
    its result."""
    marks: list[float] = []
    result = scenario.run(engine=engine, progress=lambda t, d: marks.append(time.perf_counter()))
    return np.diff(marks), result


def per_step(cases: list[Scenario], engine: str, repeats: int) -> tuple[list[float], object]:
    """µs per control step of the loop of each scenario of ``cases`` after its first 1 %,
    each 1 % at its best over ``repeats`` runs (after a warm-up; the scenarios alternate), and
    the first scenario's last result."""
    best = [intervals(scenario, engine)[0] for scenario in cases]
    result = None
    for _ in range(repeats):
        for i, scenario in enumerate(cases):
            times, last = intervals(scenario, engine)
            best[i] = np.minimum(best[i], times)
            result = last if i == 0 else result
    steps = cases[0].simulation.steps * 0.99
    return [float(b.sum()) / steps * 1e6 for b in best], result


def baselines(scenario: Scenario) -> dict[str, Scenario]:
    """``scenario`` under the Cartesian and the operational-space impedance, with its
    ABSMC-PID's impedance (3.65): B_d = M_d (c_1 + c̄_2), K_d = M_d c_1 c̄_2."""
    law = scenario.controller
    m, c1, c2 = (np.asarray(a, dtype=float) for a in (law.impedance_inertia, law.c1,
                                                         law.c2_bar))
    impedance = Impedance(m, m * (c1 + c2), m * c1 * c2)
    return {label: scenario.replace(controller=kind(impedance))
            for label, kind in (("Cartesian impedance", CartesianImpedanceParams),
                                ("operational-space impedance", OperationalSpaceParams))}


def task_space(scenario: Scenario, aware: Scenario) -> dict[str, Scenario]:
    """The task-space controllers on ``scenario`` (``aware``: with the contact-aware options)."""
    return {"ABSMC-PID": scenario, "ABSMC-PID, contact-aware options on": aware,
            **baselines(scenario)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per engine")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores; load average before: {os.getloadavg()[0]:.2f}")
    joints = compare.joint_space_study(duration=10.0)
    cases = {
        "thesis (COOL arm, n = 3, 10 s)": task_space(
            scenarios.thesis(), scenarios.thesis(contact_aware=True)),
        "Panda wall (n = 7, 5 s)": task_space(
            scenarios.wall("panda"), scenarios.wall("panda", contact_aware=True)),
        "joint-space study (2-DoF arm, 10 s)": {
            "ABSMC-PID, joint task": joints["absmc-pid"],
            "computed torque": joints["computed-torque"], "IADSC": joints["iadsc"],
            "Yang et al. (no model pass)": joints["yang"]},
    }
    with_user_law = set(list(cases)[:2])                 # the thesis and the Panda wall
    for label, laws in cases.items():
        first = next(iter(laws.values()))
        sim = first.simulation
        print(f"\n{label}: {sim.steps} control steps of {sim.control_dt * 1e3:g} ms, RK4 "
              f"physics at {sim.physics_dt * 1e3:g} ms")
        user = first.replace(controller=TaskPD()) if label in with_user_law else None
        (python,), result = per_step([first], "python", args.repeats)
        python_user = per_step([user], "python", args.repeats)[0][0] if user else None
        k = len(result) // 2                             # a state mid-run
        state = (result.q[k], result.v[k], result.tau_applied[k])
        floor_py = python_floor(first, *state)
        print(f"  {'step':<46} {'µs':>8} {'x real time':>12} {'C++ floor µs':>13} "
              f"{'/ floor':>8}")
        rows: list[tuple[str, float, float | None]] = [
            (f"Python engine, {next(iter(laws))}", python, None),
            ("Pinocchio calls alone, from Python", floor_py, None)]
        if python_user is not None:
            rows.append(("Python engine, TaskPD (a user's law)", python_user, None))
        if hybrid_impedance_engine is not None:
            cpp = np.array(state[0]), np.array(state[1]), np.array(state[2])
            kinds = {model_pass(scenario) for scenario in laws.values()}  # one floor per kind
            parts = replayed(user) if user else {}
            timed = list(laws.values()) + list(parts.values()) + ([user] if user else [])
            fast = [np.inf] * len(timed)
            floors = dict.fromkeys(kinds, np.inf)
            for _ in range(args.repeats):          # the loops and the floors alternate, so
                times, _ = per_step(timed, "compiled", 3)           # that both see the
                fast = [min(a, b) for a, b in zip(fast, times, strict=True)]  # same machine
                floors = {kind: min(floors[kind], compiled_floor(first, *cpp, kind))
                          for kind in kinds}
            rows += [(f"compiled, {name}", us, floors[model_pass(scenario)])
                     for (name, scenario), us in zip(laws.items(), fast[:len(laws)],
                                                     strict=True)]
            if user is not None:
                rows += [(name, us, floors[True]) for name, us in zip(
                    parts, fast[len(laws):len(laws) + len(parts)], strict=True)]
                rows.append(("compiled loop, TaskPD in Python", fast[-1], floors[True]))
        for name, us, floor in rows:
            line = f"  {name:<46} {us:8.2f} {sim.control_dt * 1e6 / us:12.1f}"
            if floor is not None:
                line += f" {floor:13.2f} {us / floor:8.2f}"
            print(line)
        if hybrid_impedance_engine is not None:
            print(f"  Python / compiled {python / fast[0]:6.1f}")
            if user is not None and python_user is not None:
                print(f"  TaskPD on the compiled loop: {fast[-1] / fast[0]:.2f} x the compiled "
                      f"ABSMC-PID step, {python_user / fast[-1]:.1f} x faster than on the "
                      "Python engine")
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
