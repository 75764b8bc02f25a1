"""The closed-loop step of this checkout against another one's, side by side in one run.

Run: python benchmarks/bench_commits.py OTHER [--other-engine DIR] [--engine DIR] [--rounds N]

``OTHER`` is the root of another checkout of the toolkit (e.g. the commit before a change:
``git worktree add /tmp/before COMMIT``); ``--other-engine`` and ``--engine`` are folders
holding each checkout's compiled extension (``pip install --target DIR ./engine`` in that
checkout; the compiled rows are left out without them). Each round runs, for each checkout in
turn and each in a fresh interpreter that imports only that checkout's package, the thesis
scenario on the Python engine and on the compiled one; a run's µs per control step is its time
over its steps after a shorter run of the same scenario is subtracted (which removes building
the scenario and the first step), and the figure printed is the best of the rounds, since
other work on the machine only ever adds time. The rounds alternate the checkouts, so both see
the same load; the load average is printed with the table.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

PROBE = """
import json, sys, time
from hybrid_impedance import scenarios
engine, long, short = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
def seconds(duration):
    scenario = scenarios.thesis(duration=duration)
    started = time.perf_counter()
    scenario.run(engine=engine)
    return time.perf_counter() - started, round(duration / scenario.simulation.control_dt)
seconds(short)                                            # imports, caches, the extension
(t_long, n_long), (t_short, n_short) = seconds(long), seconds(short)
print(json.dumps(1e6 * (t_long - t_short) / (n_long - n_short)))
"""

DURATIONS = {"python": (4.0, 0.5), "compiled": (40.0, 4.0)}
"""Simulated seconds of the long and the short run on each engine."""


def probe(root: Path, engine_dir: Path | None, engine: str) -> float:
    """µs per control step of the thesis scenario on ``engine`` with the checkout ``root``."""
    path = [str(root / "src")] + ([str(engine_dir)] if engine_dir else [])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(path)}
    long, short = DURATIONS[engine]
    out = subprocess.run([sys.executable, "-c", PROBE, engine, str(long), str(short)],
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
    for round_ in range(args.rounds):
        for engine in engines:
            for name, (root, engine_dir) in trees.items():
                value = probe(root, engine_dir, engine)
                key = (name, engine)
                best[key] = min(best.get(key, value), value)
        print(f"round {round_ + 1}/{args.rounds}: "
              + ", ".join(f"{n} {e} {v:.2f}" for (n, e), v in best.items()), flush=True)
    commits = {name: subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                                    capture_output=True, text=True).stdout.strip()
               for name, (root, _) in trees.items()}
    print(f"\nthesis scenario, µs per control step (best of {args.rounds} rounds), "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'engine':10s} {'other ' + commits['other']:>16s} {'this ' + commits['this']:>16s}"
          f" {'this / other':>13s}")
    for engine in engines:
        other, this = best["other", engine], best["this", engine]
        print(f"{engine:10s} {other:16.2f} {this:16.2f} {this / other:13.3f}")


if __name__ == "__main__":
    main()
