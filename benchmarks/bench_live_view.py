"""What the Meshcat live view at 30 frames per simulated second costs the physics.

Run: python benchmarks/bench_live_view.py [--repeats N]
Prints the wall-clock time of a 1 s thesis run without and with the live viewer (the best of
--repeats interleaved pairs, so that both see the same load) and their ratio; the toolkit aims at
a ratio below 2. The figures are wall-clock: other work on the machine raises them, so the load
average is printed too. (This was a test's assertion; timing belongs here, not in the tests.)
"""

from __future__ import annotations

import argparse
import os
import time

from hybrid_impedance.experiments import scenarios
from hybrid_impedance.present.viz import LiveViewer


def wall_time(viewer: LiveViewer | None) -> float:
    """Seconds of wall-clock time of a 1 s thesis run shown to ``viewer`` (None: not shown)."""
    simulator, q0 = scenarios.thesis(duration=1.0).build()
    started = time.perf_counter()
    simulator.run(q0, viewer=viewer)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3, help="interleaved pairs of runs")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores; load average before: {os.getloadavg()[0]:.2f}")
    viewer = LiveViewer.for_scenario(scenarios.thesis(duration=1.0), fps=30.0)
    try:
        pairs = [(wall_time(None), wall_time(viewer)) for _ in range(args.repeats)]
    finally:
        viewer.close()
    without, with_view = (min(times) for times in zip(*pairs, strict=True))
    print(f"1 s thesis run: {without:.3f} s without the live view, {with_view:.3f} s with it at "
          f"30 fps: {with_view / without:.2f}x (aim: below 2x)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
