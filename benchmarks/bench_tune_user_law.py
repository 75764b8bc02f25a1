"""Time a tuning study of a user's own controller on each engine: the how-to's TaskPD
(docs/how-to/your-controller.md, as tests/user_laws.py holds it) on the Panda wall scenario,
200 trials × 5 runs of 5 s by default, on the Python engine and on the compiled loop (the law
in Python, called from C++), each as ``hybrid-impedance tune`` runs it, wall-clock from the
command to its last output file, printed side by side in one run.

    python benchmarks/bench_tune_user_law.py                 # 200 trials, a worker per core, both
    python benchmarks/bench_tune_user_law.py --trials 20 --engines compiled
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1] / "tests"

TUNING = """\
name = "task-pd-panda"
seed = 0
[base]
catalogue = "wall"
modules = ["user_laws"]                 # tests/user_laws.py: the how-to's TaskPD
robot = "panda"
duration = 5.0
[base.set]
"controller" = { type = "test-user-task-pd", stiffness = 400.0, damping = 40.0 }
[space]
"controller.stiffness" = { low = 50.0, high = 2000.0, log = true }      # N/m
"controller.damping" = { low = 5.0, high = 200.0, log = true }          # N·s/m
[robust]
seeds = [0, 1, 2, 3, 4]
payloads = { uniform = [0.0, 0.5], draws = 5, seed = 0 }
[[objective]]
figure = "peak_impact_force_z"
[[objective]]
figure = "tracking_rms_free"
reduce = "max"
[constraints]
effort_limits = true
"""


def study(engine: str, trials: int, workers: int, folder: Path) -> float:
    """Seconds of one ``tune`` command on ``engine``, from its start to its exit."""
    file = folder / "task_pd.toml"
    file.write_text(TUNING)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(TESTS), *filter(None, [os.environ.get("PYTHONPATH")])])}
    command = [sys.executable, "-m", "hybrid_impedance", "tune", str(file), "--out",
               str(folder / f"out-{engine}"), "--trials", str(trials), "--workers",
               str(workers), "--engine", engine]
    started = time.perf_counter()
    subprocess.run(command, check=True, env=env, stdout=subprocess.DEVNULL)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=200, help="trials per study")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="tuner processes (default: one per core)")
    parser.add_argument("--engines", nargs="+", default=["python", "compiled"],
                        choices=["python", "compiled"], help="the engines to time")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores; load average before: {os.getloadavg()[0]:.2f}")
    print(f"TaskPD on the Panda wall: {args.trials} trials x 5 runs of 5 s, "
          f"{args.workers} worker(s)")
    times: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for engine in args.engines:
            times[engine] = study(engine, args.trials, args.workers, Path(tmp))
            print(f"  {engine:<9} {times[engine]:8.1f} s  (load average now "
                  f"{os.getloadavg()[0]:.2f})", flush=True)
    if len(times) == 2:
        print(f"  python / compiled {times['python'] / times['compiled']:.1f}")


if __name__ == "__main__":
    main()
