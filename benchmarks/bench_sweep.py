"""Sweeps: the shipped studies on each engine, and runs per second against the number of workers.

Run: python benchmarks/bench_sweep.py [--python-seeds N] [--scaling]
Times ``studies/impact_force.toml`` (90 distinct runs of 10 s) and ``studies/contact_aware.toml``
(120 distinct runs of 10 s, the contact-aware options) as ``hybrid-impedance sweep`` runs them,
on a fresh local process pool with one worker per core: in full on the compiled engine
(``pip install ./engine``), and on the Python engine with the seeds cut to the first
``--python-seeds`` (default 1 of 5: 18 and 24 runs), extrapolated to the whole study and
labelled so (pass ``--python-seeds 5`` for the whole studies); then the shipped comparisons
(``compare contact``, ``compare joint-space``) in one process on each engine. Process start-up
is timed apart (a warm-up run per worker) and counted once. ``--scaling`` also prints runs per
second of 2 s thesis runs with one worker and with every core, on a process pool and on a Dask
LocalCluster.
The figures are wall-clock: other work on the machine lowers them, so the load average is
printed too.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from hybrid_impedance import ParameterError
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.sweep import Study, Sweep, load_study, process_pool, run_study
from hybrid_impedance.experiments.sweep.runner import available_cores

STUDIES = tuple(Path(__file__).resolve().parent.parent / "studies" / name
                for name in ("impact_force.toml", "contact_aware.toml"))


def _distinct(study: Study) -> int:
    return len({p.key for p in study.points()})


def time_study(study: Study, engine: str, workers: int) -> tuple[float, float]:
    """(start-up, study) wall-clock seconds: the pool's warm-up (one short run per worker),
    then every distinct run of ``study`` on ``engine``."""
    warm = Study(scenarios.thesis(duration=0.01), (Sweep("warm", grid={"seed": range(workers)}),))
    with process_pool(workers) as pool:
        start = time.perf_counter()
        run_study(warm, executor=pool, engine=engine)
        ready = time.perf_counter()
        outcome = run_study(study, executor=pool, engine=engine)
        done = time.perf_counter()
    assert outcome.table["status"].isin(["ok", "diverged"]).all()
    return ready - start, done - ready


def study_on_both(path: Path, seeds: int) -> None:
    study, cores = load_study(path), available_cores()
    total = _distinct(study)
    subset = dataclasses.replace(study, sweeps=tuple(
        dataclasses.replace(s, grid={**s.grid, "seed": tuple(range(seeds))})
        for s in study.sweeps))
    runs = _distinct(subset)
    print(f"{path.name}: {total} distinct runs of {study.base.simulation.duration:g} s on "
          f"{cores} worker processes")
    print(f"{'engine':<10} {'runs':>5} {'start-up':>9} {'study':>8} {'runs/s':>7}  {total} runs")
    try:
        start, took = time_study(study, "compiled", cores)
        print(f"{'compiled':<10} {total:>5} {start:>8.1f}s {took:>7.1f}s {total / took:>7.1f}  "
              f"{start + took:.1f} s")
    except ParameterError as err:        # not installed: say so, time Python anyway
        print(f"compiled   not run: {err}")
    start, took = time_study(subset, "python", cores)
    label = "measured" if runs == total else f"extrapolated from {runs} runs (seeds < {seeds})"
    print(f"{'python':<10} {runs:>5} {start:>8.1f}s {took:>7.1f}s {runs / took:>7.1f}  "
          f"{start + took * total / runs:.1f} s, {label}")


def comparisons_on_both() -> None:
    """The shipped comparisons as ``hybrid-impedance compare contact`` and ``compare
    joint-space`` run them (one process, one scenario after another), on each engine."""
    from hybrid_impedance.experiments import compare
    from hybrid_impedance.experiments.run_service import run_scenarios

    print(f"\n{'comparison':<20} {'runs':>5} {'compiled':>9} {'python':>8} {'speed-up':>9}")
    for name, study in (("contact", compare.contact_study()),
                        ("joint-space", compare.joint_space_study())):
        took = {}
        for engine in ("compiled", "python"):
            start = time.perf_counter()
            outcomes = run_scenarios(study, engine=engine)
            took[engine] = time.perf_counter() - start
            ran = {o.result.metadata["engine"] for o in outcomes.values()}
            assert ran == {engine}, f"{name} on {engine} ran on {ran}"
        print(f"{name:<20} {len(study):>5} {took['compiled']:>8.1f}s {took['python']:>7.1f}s "
              f"{took['python'] / took['compiled']:>8.1f}x")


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
    """Runs per second of ``runs`` thesis runs (Python engine) on ``backend(workers)``, after
    a warm-up."""
    with backend(workers) as executor:
        run_study(_study(duration, range(runs, runs + workers)), executor=executor)
        start = time.perf_counter()
        outcome = run_study(_study(duration, range(runs)), executor=executor)
        elapsed = time.perf_counter() - start
    assert (outcome.table["status"] == "ok").all()
    return runs / elapsed


def scaling(runs: int, duration: float) -> None:
    cores = available_cores()
    print(f"\n{runs} thesis runs of {duration:g} s each (Python engine); {cores} cores")
    print(f"{'executor':<20} {'workers':>7} {'runs/s':>8} {'speed-up':>9}")
    for label, backend in (("process pool", process_pool), ("dask LocalCluster", _dask)):
        single = None
        for workers in sorted({1, cores}):
            rate = runs_per_second(backend, workers, runs, duration)
            single = single or rate
            print(f"{label:<20} {workers:>7} {rate:>8.2f} {rate / single:>8.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--python-seeds", type=int, default=1,
                        help="noise seeds per point of the Python engine's subset (5: all)")
    parser.add_argument("--scaling", action="store_true",
                        help="also time runs/s with one worker and with every core")
    parser.add_argument("--runs", type=int, default=16, help="--scaling: timed runs")
    parser.add_argument("--duration", type=float, default=2.0, help="--scaling: simulated s")
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    for path in STUDIES:
        study_on_both(path, args.python_seeds)
    comparisons_on_both()
    if args.scaling:
        scaling(args.runs, args.duration)
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
