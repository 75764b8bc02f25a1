"""Cost of one closed-loop step on the Python and the compiled engine, against the floor of the
Pinocchio calls that step makes, for the thesis scenario and the Panda wall scenario.

Run: python benchmarks/bench_step.py [--repeats N]
Prints, per scenario, µs per control step (the loop alone, best of --repeats runs on Python and
of 3 × --repeats on the compiled engine, from each result's ``wall_time_s``) and the real-time
factor on each engine, and the floor: the Pinocchio calls of one step (the controller's model
pass, the sensing pass and the RK4 stages) timed alone, from Python and from C++
(``hybrid_impedance_engine.pinocchio_floor``), the best of 20 short blocks, with the ratios.
Without the compiled engine (``pip install ./engine``) only the Python figures are printed.
The figures are wall-clock: other work on the machine raises them, so the load average is
printed too.
"""

from __future__ import annotations

import argparse
import os
import timeit

import numpy as np
import pinocchio as pin

from hybrid_impedance import Scenario, scenarios

try:
    import hybrid_impedance_engine
except ImportError:
    hybrid_impedance_engine = None


def python_floor(scenario: Scenario, q, v, tau, repeats: int = 500, blocks: int = 20) -> float:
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


def compiled_floor(scenario: Scenario, q, v, tau, repeats: int = 2_000,
                   blocks: int = 20) -> float:
    """The same calls timed in C++ by the extension."""
    simulator, _ = scenario.build()
    plant, model = simulator.plant, simulator.controller.task.robot
    return hybrid_impedance_engine.pinocchio_floor(
        plant.model.saveToString(), model.model.saveToString(), model.ee_id,
        simulator.controller.dim, q, v, tau, scenario.simulation.substeps, repeats, blocks)


def per_step(scenario: Scenario, engine: str, repeats: int) -> tuple[float, object]:
    """Best µs per control step of the loop over ``repeats`` runs (after a warm-up), and the
    last result."""
    result = scenario.run(engine=engine)
    best = float("inf")
    for _ in range(repeats):
        result = scenario.run(engine=engine)
        best = min(best, result.metadata["wall_time_s"])
    return best / len(result) * 1e6, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per engine")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores; load average before: {os.getloadavg()[0]:.2f}")
    cases = {"thesis (COOL arm, n = 3, 10 s)": scenarios.thesis(),
             "Panda wall (n = 7, 5 s)": scenarios.wall("panda")}
    for label, scenario in cases.items():
        sim = scenario.simulation
        print(f"\n{label}: {sim.steps} control steps of {sim.control_dt * 1e3:g} ms, RK4 "
              f"physics at {sim.physics_dt * 1e3:g} ms")
        python, result = per_step(scenario, "python", args.repeats)
        k = len(result) // 2                             # a state in contact, mid-run
        state = (result.q[k], result.v[k], result.tau_applied[k])
        floor_py = python_floor(scenario, *state)
        rows = [("Python engine, closed-loop step", python),
                ("Pinocchio calls alone, from Python", floor_py)]
        if hybrid_impedance_engine is not None:
            fast, _ = per_step(scenario, "compiled", args.repeats * 3)
            floor_cpp = compiled_floor(scenario, *(np.array(a) for a in state))
            rows[1:1] = [("compiled engine, closed-loop step", fast)]
            rows.append(("Pinocchio calls alone, from C++", floor_cpp))
        for name, us in rows:
            print(f"  {name:<36} {us:8.2f} µs   {sim.control_dt * 1e6 / us:7.1f} x real time")
        if hybrid_impedance_engine is not None:
            print(f"  compiled / C++ floor {fast / floor_cpp:6.2f}    Python / compiled "
                  f"{python / fast:6.1f}    Python floor / C++ floor {floor_py / floor_cpp:5.2f}")
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
