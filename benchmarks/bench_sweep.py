"""Throughput of parameter sweeps: runs per second with one worker and with every core, on a
local process pool and on a Dask LocalCluster, and the speed-up.

Run: python benchmarks/bench_sweep.py [--runs N] [--duration SECONDS]
Each configuration first runs one warm-up scenario per worker (process start-up, imports), then
times ``--runs`` thesis runs of ``--duration`` simulated seconds (distinct seeds, so none is
deduplicated). The figures are wall-clock: other work on the machine lowers them, so the load
average is printed too.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from hybrid_impedance import scenarios
from hybrid_impedance.experiments.sweep.runner import available_cores
from hybrid_impedance.sweep import Study, Sweep, process_pool, run_study


def _study(duration: float, seeds: range) -> Study:
    return Study(scenarios.thesis(duration=duration), (Sweep("bench", grid={"seed": seeds}),))


@contextmanager
def _dask(workers: int) -> Iterator[Any]:
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        yield client


def runs_per_second(backend: Callable[[int], Any], workers: int, runs: int,
                    duration: float) -> float:
    """Runs per second of ``runs`` thesis runs on ``backend(workers)``, after a warm-up."""
    with backend(workers) as executor:
        run_study(_study(duration, range(runs, runs + workers)), executor=executor)
        start = time.perf_counter()
        outcome = run_study(_study(duration, range(runs)), executor=executor)
        elapsed = time.perf_counter() - start
    assert (outcome.table["status"] == "ok").all()
    return runs / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=16, help="timed runs per configuration")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time, s")
    args = parser.parse_args()
    cores = available_cores()
    print(f"{args.runs} thesis runs of {args.duration:g} s each; {cores} cores; "
          f"load average before: {os.getloadavg()[0]:.2f}")
    print(f"{'executor':<20} {'workers':>7} {'runs/s':>8} {'speed-up':>9}")
    for label, backend in (("process pool", process_pool), ("dask LocalCluster", _dask)):
        single = None
        for workers in sorted({1, cores}):
            rate = runs_per_second(backend, workers, args.runs, args.duration)
            single = single or rate
            print(f"{label:<20} {workers:>7} {rate:>8.2f} {rate / single:>8.2f}x")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
