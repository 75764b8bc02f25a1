"""The closed-loop step of this checkout against another one's, side by side in one run.

Run: python benchmarks/bench_commits.py OTHER [--other-engine DIR] [--engine DIR] [--rounds N]

``OTHER`` is the root of another checkout of the toolkit (e.g. the commit before a change:
``git worktree add /tmp/before COMMIT``); ``--other-engine`` and ``--engine`` are folders
holding each checkout's compiled extension (``pip install --target DIR ./engine`` in that
checkout; the compiled rows are left out without them). Each round runs, for each checkout in
turn and each in a fresh interpreter that imports only that checkout's package, the thesis
scenario on the Python engine and on the compiled one, and measures the step as
``bench_step.py`` does: the wall-clock time between successive progress reports (each 1 % of
the run, after the first), each interval at its best over a few runs, so that the loop is
timed without building the scenario and short bursts of other work are left out; the figure
printed is the best of the rounds, since other work on the machine only ever adds time. The
rounds alternate the checkouts, so both see the same load; the load average is printed with
the table. Since the machine's speed also drifts over minutes, each round's two probes of
an engine are run back to back and their ratio kept, in the opposite order in every other
round (the probe that comes first, right after the other engine's, runs slower: the same
checkout against itself gave 1.33 that way): the median of those ratios is printed next to
the ratio of the best figures.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

PROBE = """
import json, sys, time
import numpy as np
from hybrid_impedance.experiments import scenarios
engine, duration, runs = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
scenario = scenarios.thesis(duration=duration)
scenario.run(engine=engine)                               # imports, caches, the extension
best = None
for _ in range(runs):
    marks = []
    scenario.run(engine=engine, progress=lambda t, d: marks.append(time.perf_counter()))
    intervals = np.diff(marks)[1:]                        # each 1 % after the first
    best = intervals if best is None else np.minimum(best, intervals)
steps = round(duration / scenario.simulation.control_dt) / 100
print(json.dumps(1e6 * float(best.mean()) / steps))
"""

RUNS = {"python": (4.0, 3), "compiled": (10.0, 5)}
"""Simulated seconds of each run and runs per probe on each engine."""


def probe(root: Path, engine_dir: Path | None, engine: str) -> float:
    """µs per control step of the thesis scenario on ``engine`` with the checkout ``root``."""
    path = [str(root / "src")] + ([str(engine_dir)] if engine_dir else [])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(path)}
    duration, runs = RUNS[engine]
    out = subprocess.run([sys.executable, "-c", PROBE, engine, str(duration), str(runs)],
                         env=env, cwd=root, capture_output=True, text=True, check=True)
    return float(json.loads(out.stdout.strip().splitlines()[-1]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("other", type=Path, help="the other checkout's root")
    parser.add_argument("--other-engine", type=Path, help="the other checkout's extension")
    parser.add_argument("--engine", type=Path, help="this checkout's extension")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    trees = {"this": (HERE, args.engine), "other": (args.other.resolve(), args.other_engine)}
    engines = ["python"] + (["compiled"] if args.engine and args.other_engine else [])
    best: dict[tuple[str, str], float] = {}
    ratios: dict[str, list[float]] = {engine: [] for engine in engines}
    for round_ in range(args.rounds):
        for engine in engines:
            pair = {}
            order = list(trees.items())
            for name, (root, engine_dir) in order if round_ % 2 == 0 else order[::-1]:
                pair[name] = value = probe(root, engine_dir, engine)
                key = (name, engine)
                best[key] = min(best.get(key, value), value)
            ratios[engine].append(pair["this"] / pair["other"])
        print(f"round {round_ + 1}/{args.rounds}: "
              + ", ".join(f"{n} {e} {v:.2f}" for (n, e), v in best.items()), flush=True)
    commits = {name: subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                                    capture_output=True, text=True).stdout.strip()
               for name, (root, _) in trees.items()}
    print(f"\nthesis scenario, µs per control step (best of {args.rounds} rounds), and the "
          f"median of the rounds' ratios, load average {os.getloadavg()[0]:.2f}")
    print(f"{'engine':10s} {'other ' + commits['other']:>16s} {'this ' + commits['this']:>16s}"
          f" {'this / other':>13s} {'median ratio':>13s}")
    for engine in engines:
        other, this = best["other", engine], best["this", engine]
        print(f"{engine:10s} {other:16.2f} {this:16.2f} {this / other:13.3f}"
              f" {statistics.median(ratios[engine]):13.3f}")


if __name__ == "__main__":
    main()
