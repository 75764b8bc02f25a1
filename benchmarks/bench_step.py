"""Cost of one closed-loop step on the Python and the compiled engine, against the floor of the
Pinocchio calls that step makes, for the thesis scenario and the Panda wall scenario.

Run: python benchmarks/bench_step.py [--repeats N]
Prints, per scenario, µs per control step and the real-time factor on each engine, the
compiled step again with the contact-aware options on (the scenario's ``contact_aware=True``)
and under the two impedance baselines (with the ABSMC-PID's impedance; all make the same
Pinocchio calls, so they share the floor), and the floor: the Pinocchio calls of one step
(the controller's model pass, the sensing pass and the RK4 stages) timed alone, from Python and
from C++ (``hybrid_impedance_engine.pinocchio_floor``), the best of many short blocks, with the
ratios (``aware / plain``: what the options add). A loop's figure is the whole run's after its
first 1 %, each 1 % of the run (the interval between two progress reports) taken at its best
over --repeats runs on Python and 3 × --repeats on the compiled engine (whose runs with and
without the options alternate): wall-clock time that other work on the machine raises, so
short intervals, of which one run among several usually misses that work, and the load
average printed too. Without the compiled engine (``pip install ./engine``) only the Python
figures are printed.
"""

from __future__ import annotations

import argparse
import os
import time
import timeit

import numpy as np
import pinocchio as pin

from hybrid_impedance import Impedance, Scenario, scenarios
from hybrid_impedance.control.baselines import CartesianImpedanceParams, OperationalSpaceParams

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


def compiled_floor(scenario: Scenario, q, v, tau, repeats: int = 200,
                   blocks: int = 500) -> float:
    """The same calls timed in C++ by the extension."""
    simulator, _ = scenario.build()
    plant, model = simulator.plant, simulator.controller.task.robot
    return hybrid_impedance_engine.pinocchio_floor(
        plant.model.saveToString(), model.model.saveToString(), model.ee_id,
        simulator.controller.dim, q, v, tau, scenario.simulation.substeps, repeats, blocks)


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


def baselines(scenario: Scenario) -> list[Scenario]:
    """``scenario`` under the Cartesian and the operational-space impedance, with its
    ABSMC-PID's impedance (3.65): B_d = M_d (c_1 + c̄_2), K_d = M_d c_1 c̄_2."""
    law = scenario.controller
    m, c1, c2 = (np.asarray(a, dtype=float) for a in (law.impedance_inertia, law.c1,
                                                         law.c2_bar))
    impedance = Impedance(m, m * (c1 + c2), m * c1 * c2)
    return [scenario.replace(controller=kind(impedance))
            for kind in (CartesianImpedanceParams, OperationalSpaceParams)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per engine")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores; load average before: {os.getloadavg()[0]:.2f}")
    cases = {"thesis (COOL arm, n = 3, 10 s)": (scenarios.thesis(),
                                                 scenarios.thesis(contact_aware=True)),
             "Panda wall (n = 7, 5 s)": (scenarios.wall("panda"),
                                         scenarios.wall("panda", contact_aware=True))}
    for label, (scenario, aware) in cases.items():
        sim = scenario.simulation
        print(f"\n{label}: {sim.steps} control steps of {sim.control_dt * 1e3:g} ms, RK4 "
              f"physics at {sim.physics_dt * 1e3:g} ms")
        (python,), result = per_step([scenario], "python", args.repeats)
        k = len(result) // 2                             # a state in contact, mid-run
        state = (result.q[k], result.v[k], result.tau_applied[k])
        floor_py = python_floor(scenario, *state)
        rows = [("Python engine, closed-loop step", python),
                ("Pinocchio calls alone, from Python", floor_py)]
        if hybrid_impedance_engine is not None:
            (fast, fast_aware, cartesian, operational), _ = per_step(
                [scenario, aware, *baselines(scenario)], "compiled", args.repeats * 3)
            floor_cpp = compiled_floor(scenario, *(np.array(a) for a in state))
            rows[1:1] = [("compiled engine, closed-loop step", fast),
                         ("compiled, contact-aware options on", fast_aware),
                         ("compiled, Cartesian impedance", cartesian),
                         ("compiled, operational-space impedance", operational)]
            rows.append(("Pinocchio calls alone, from C++", floor_cpp))
        for name, us in rows:
            print(f"  {name:<40} {us:8.2f} µs   {sim.control_dt * 1e6 / us:7.1f} x real time")
        if hybrid_impedance_engine is not None:
            print(f"  compiled / C++ floor {fast / floor_cpp:6.2f}    contact-aware / C++ floor "
                  f"{fast_aware / floor_cpp:6.2f}    aware / plain {fast_aware / fast:6.3f}")
            print(f"  Cartesian / C++ floor {cartesian / floor_cpp:6.2f}    operational-space / "
                  f"C++ floor {operational / floor_cpp:6.2f}")
            print(f"  Python / compiled {python / fast:6.1f}    Python floor / C++ floor "
                  f"{floor_py / floor_cpp:5.2f}")
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
