"""Latency of the explore panel: from a value change to the redrawn plot and table.

Run: python benchmarks/bench_explore.py [--changes N] [--python-changes N] [--horizon S]
Drives :func:`hybrid_impedance.explore` from code (``panel.set``, which moves a slider as a hand
would and waits for the redraw) on the thesis arm (``controller.c2_bar[2]`` stepped through
values from 15 to 30 1/s) and the Panda wall (``obstacles[1].stiffness``, the wall, from 1000 to
4000 N/m), each with the constant law overlaid, on the compiled engine and on Python, and prints
for each the p50 and p95 of the latency over the changes and the median time of each stage:
``build`` (the parameters set on both scenarios), ``run`` (both runs, in parallel threads),
``metrics``, ``plot`` (the SVG and the table). Debounce is 0 here (the panel's default 50 ms
quiet time is added to a drag's last value, not measured). The viewer's stage (the replay of
both runs drawn into the local Meshcat viewer, after the plot is on show) is measured on the
compiled thesis panel. Target: thesis, compiled, 3 s horizon, p95 ≤ 200 ms on 2 cores.

The figures are wall-clock on a shared machine: the load average is printed before and after.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from hybrid_impedance import explore

CASES = {"thesis": ("thesis", "controller.c2_bar[2]", (15.0, 30.0)),
         "panda wall": ("wall", "obstacles[1].stiffness", (1000.0, 4000.0))}


def measure(catalogue: str, name: str, span: tuple[float, float], engine: str, changes: int,
            horizon: float, viewer: bool = False) -> dict[str, float]:
    """p50 and p95 latency (ms) over ``changes`` value changes, and each stage's median."""
    panel = explore(catalogue, [name], horizon=horizon, engine=engine, debounce=0.0,
                    viewer=viewer)
    try:
        first = panel.wait(600.0)
        assert first.error is None, first.error
        latencies, stages = [], {}
        for value in np.linspace(*span, changes):
            started = time.perf_counter()
            redraw = panel.set(name, float(value), timeout=600.0)
            assert redraw.error is None and redraw.shown is not None, redraw.error
            assert set(redraw.engines.values()) == {engine}, redraw.engines
            latencies.append(1e3 * (redraw.shown - started))
            for stage, seconds in redraw.timings.items():
                stages.setdefault(stage, []).append(1e3 * seconds)
    finally:
        panel.close()
    out = {"p50": float(np.percentile(latencies, 50)), "p95": float(np.percentile(latencies, 95))}
    out.update({stage: statistics.median(v) for stage, v in stages.items()})
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--changes", type=int, default=50, help="changes on the compiled engine")
    parser.add_argument("--python-changes", type=int, default=10,
                        help="changes on the Python engine (each takes seconds)")
    parser.add_argument("--horizon", type=float, default=3.0, help="simulated time, s")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores; load average before: {os.getloadavg()[0]:.2f}; horizon "
          f"{args.horizon:g} s; constant law overlaid")
    print(f"{'case':<12} {'engine':<9} {'changes':>7} {'p50 ms':>8} {'p95 ms':>8} "
          f"{'build':>6} {'run':>6} {'metrics':>8} {'plot':>6} {'viewer':>7}")
    for label, (catalogue, name, span) in CASES.items():
        for engine, changes in (("compiled", args.changes), ("python", args.python_changes)):
            row = measure(catalogue, name, span, engine, changes, args.horizon)
            print(f"{label:<12} {engine:<9} {changes:>7} {row['p50']:>8.0f} {row['p95']:>8.0f} "
                  f"{row['build']:>6.0f} {row['run']:>6.0f} {row['metrics']:>8.0f} "
                  f"{row['plot']:>6.0f} {'–':>7}", flush=True)
    row = measure("thesis", CASES["thesis"][1], CASES["thesis"][2], "compiled", 10, args.horizon,
                  viewer=True)
    print(f"{'thesis':<12} {'compiled':<9} {10:>7} {row['p50']:>8.0f} {row['p95']:>8.0f} "
          f"{row['build']:>6.0f} {row['run']:>6.0f} {row['metrics']:>8.0f} {row['plot']:>6.0f} "
          f"{row['viewer']:>7.0f}  (with the Meshcat viewer; it draws after the plot is shown)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
