"""The wall scenario on every arm the documentation lists: the constant c_2, the literal variable
c_2 and the contact-aware ABSMC-PID, 5 s, seed 0, on the Python engine.

    python studies/wall_arms.py run OUT [--robots panda,ur5,...]   # one NPZ per arm and law
    python studies/wall_arms.py table OUT [--before DIR]            # the Markdown table

``table`` scores every saved run with the current ``metrics.summary`` (so a run saved by an
older version is scored by the same definitions) and, with ``--before``, prints each figure as
``before → after``. This is how docs/results.md's redundant-arm table was made.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROBOTS = ("panda", "ur5", "kinova", "z1", "xarm7", "ur10", "bravo7_gripper", "talos_arm")
LAWS = ("constant", "variable", "contact-aware")


def run(out: Path, robots: list[str]) -> None:
    """Run and save every arm × law (a divergence saves its partial result; an arm the wall
    scenario refuses is reported and skipped)."""
    from hybrid_impedance import HybridImpedanceError, SimulationDiverged
    from hybrid_impedance.experiments import scenarios

    out.mkdir(parents=True, exist_ok=True)
    for robot in robots:
        for law in LAWS:
            try:
                scenario = scenarios.wall(robot, variable_c2=law != "constant",
                                          contact_aware=law == "contact-aware")
            except HybridImpedanceError as refusal:      # the scenario does not fit the arm
                print(f"{robot} {law}: refused: {refusal}", file=sys.stderr)
                continue
            try:
                result = scenario.run(engine="python")
            except SimulationDiverged as error:
                result = error.result
                print(f"{robot} {law}: {error}", file=sys.stderr)
            result.save(out / f"{robot}-{law}.npz")
            print(f"{robot} {law}: {len(result)} samples", flush=True)


def figures(path: Path) -> dict[str, float | str]:
    """The table's figures of one saved run."""
    from hybrid_impedance import Robot, SimulationResult
    from hybrid_impedance.analysis import metrics

    result = SimulationResult.load(path)
    s = metrics.summary(result)
    scenario = result.metadata["scenario"]
    arm = Robot.load(scenario["robot"], scenario["ee_frame"], tuple(scenario["locked_joints"])
                     if isinstance(scenario["locked_joints"], list)
                     else scenario["locked_joints"])
    limit = arm.effort_limit
    limited = limit > 0
    effort = (float(np.max(np.abs(result.tau[:, limited]) / limit[limited]))
              if limited.any() else float("nan"))
    rms = s.tracking_rms_free                      # NaN on an axis never free of contact
    done = s.duration >= scenario["simulation"]["duration"] - 1e-9
    return {"impact": s.peak_impact_force_z, "rms_x": 1e3 * rms[0], "rms_y": 1e3 * rms[1],
            "lift_offs": float(s.lift_offs.get("table", 0)),
            "saturated": 100.0 * s.torque_saturated_any,
            "effort": effort,
            "status": "ok" if done else f"diverged at {s.duration:.2f} s"}


def _cell(after: float, before: float | None, digits: int) -> str:
    text = f"{after:.{digits}f}"
    return text if before is None else f"{before:.{digits}f} → {text}"


def table(out: Path, before: Path | None) -> str:
    """The Markdown table of the saved runs (before → after where ``before`` is given)."""
    head = ("| arm | law | first impact F_z (N) | free RMS x / y (mm) | table lift-offs | "
            "saturated (% of steps) | peak command / effort limit | status |")
    lines = [head, "|" + "---|" * 8]
    for robot in ROBOTS:
        for law in LAWS:
            path = out / f"{robot}-{law}.npz"
            if not path.exists():
                continue
            a = figures(path)
            b = figures(before / path.name) if before and (before / path.name).exists() \
                else None

            def cell(key: str, digits: int, a: dict = a, b: dict | None = b) -> str:
                return _cell(float(a[key]), None if b is None else float(b[key]), digits)

            status = a["status"] if b is None else f"{b['status']} → {a['status']}"
            lines.append(f"| {robot} | {law} | {cell('impact', 1)} | {cell('rms_x', 2)} / "
                         f"{cell('rms_y', 2)} | {cell('lift_offs', 0)} | "
                         f"{cell('saturated', 2)} | {cell('effort', 2)} | {status} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=("run", "table"))
    parser.add_argument("out", type=Path)
    parser.add_argument("--robots", default=",".join(ROBOTS))
    parser.add_argument("--before", type=Path)
    args = parser.parse_args()
    if args.what == "run":
        run(args.out, args.robots.split(","))
    else:
        print(table(args.out, args.before))


if __name__ == "__main__":
    main()
