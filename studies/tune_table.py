"""The tuned laws against the constant law on every tuned arm, on the tuning's seeds and payloads.

    studies/tune_all.sh OUT --workers 2 --engine compiled     # the studies and their best.toml
    python studies/tune_table.py OUT [--robots panda,ur5,...] # this table

For each arm, three laws on the wall scenario, each run over the five (seed, payload) pairs of
``studies/tune_wall.toml``'s ``[robust]`` section (the pairs every trial of both studies ran):

* **constant**: the constant c_2 with the wall scenario's gains (the thesis's gains, scaled to
  the arm by the catalogue), no contact-aware option;
* **tuned contact-aware**: the contact-aware ABSMC-PID with ``OUT/ARM/aware/best.toml``'s
  parameters;
* **tuned Cartesian**: the Cartesian impedance baseline with ``OUT/ARM/cartesian/best.toml``'s.

Every figure is the worst of the five runs (the tuner's quantile 1): the first impact on the
table (N), the free-motion tracking RMS (mm, worst axis), the effort (torque RMS, N·m, norm over
the joints), the peak command over the effort limit, and the steps with a saturated joint (%).
The ratio is the first impact over the constant law's, and ``tracking`` says whether the free
tracking is within 10 % of the constant law's (the issue's target). Prints the Markdown tables
(figures, then the tuned parameters) and writes ``OUT/table.csv``. Runs on the compiled engine
when it is installed (``engine="auto"``).
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

ROBOTS = ("cool_arm_3dof", "panda", "ur5", "kinova", "z1", "xarm7", "ur10")
HERE = Path(__file__).resolve().parent
LAWS = ("constant", "tuned contact-aware", "tuned Cartesian")


def _worst(scenario: Any, file: Any, limit: np.ndarray) -> dict[str, float]:
    """The table's figures of ``scenario``, each the worst over the tuning file's runs, scored
    as the tuner scores a trial: its three objectives (first impact N, free tracking m at the
    worst axis, torque RMS N·m as a norm), its effort constraint (peak command over the limit,
    minus 1) and the steps with a saturated joint."""
    from hybrid_impedance import SimulationDiverged
    from hybrid_impedance.analysis import metrics
    from hybrid_impedance.experiments.sweep.parameters import set_parameters
    from hybrid_impedance.experiments.tune import Constraints

    effort = Constraints(effort_limits=True)
    rows = []
    for run in file.robust.runs:
        one = set_parameters(scenario, {"simulation.seed": run.seed, "payload_mass": run.payload})
        try:
            result = one.run(engine="auto")
        except SimulationDiverged:
            return {"diverged": 1.0}
        s = metrics.summary(result, params=one.controller)
        impact, tracking, torque = (o.value(s) for o in file.objectives)
        rows.append({"impact": impact, "tracking": 1e3 * tracking, "effort": torque,
                     "peak_over_limit": 1.0 + effort.values(result, s, limit)[0],
                     "saturated": 100.0 * s.torque_saturated_any})
    return {key: max(r[key] for r in rows) for key in rows[0]} | {"diverged": 0.0}


def _tuned(path: Path) -> tuple[Any, dict[str, Any]]:
    """The scenario of a best.toml and its tuned settings (its seed and payload left out)."""
    from hybrid_impedance.experiments.tune import load_scenario_file

    spec, scenario = load_scenario_file(path)
    settings = {k: v for k, v in spec.settings.items()
                if k not in ("simulation.seed", "payload_mass")}
    return scenario, settings


def target(study_dir: Path, constant: dict[str, float]) -> str:
    """The issue's target on a study (either law's): a feasible trial whose worst-case first
    impact is at most 0.5x the constant law's with free tracking within 10 % of it (each trial's
    figures are the worst over the same runs); the one of least impact if any, else the
    closest: the least impact among those that track within 10 %, or else the best tracking
    among those at 0.5x."""
    import optuna

    storage = f"sqlite:///{study_dir / 'tune.db'}"
    study = optuna.load_study(study_name=optuna.get_all_study_names(storage)[0],
                              storage=storage)
    feasible = [t for t in study.get_trials(deepcopy=False)
                if t.state == optuna.trial.TrialState.COMPLETE
                and all(c <= 0 for c in t.constraints.values())]
    impact, tracking = constant["impact"], constant["tracking"]

    def text(t: Any, verdict: str) -> str:
        return (f"{verdict}: trial {t.number}, {t.values[0]:.1f} N ({t.values[0] / impact:.2f}x), "
                f"{1e3 * t.values[1]:.2f} mm ({1e3 * t.values[1] / tracking:.2f}x), "
                f"{t.values[2]:.1f} N·m")

    impact_ok = [t for t in feasible if t.values[0] <= 0.5 * impact]
    tracking_ok = [t for t in feasible if 1e3 * t.values[1] <= 1.1 * tracking]
    both = [t for t in impact_ok if t in tracking_ok]
    if both:
        return text(min(both, key=lambda t: t.values[0]), "met")
    if tracking_ok:
        return text(min(tracking_ok, key=lambda t: t.values[0]), "not met (least impact "
                    "tracking within 10 %)")
    if impact_ok:
        return text(min(impact_ok, key=lambda t: t.values[1]), "not met (best tracking at "
                    "0.5x impact)")
    return "not met: no feasible trial at 0.5x impact or within 10 % tracking"


def table(out: Path, robots: list[str]) -> str:
    """Run the three laws on each arm that has both studies' best.toml; the Markdown tables
    (figures, the target, the tuned parameters)."""
    from hybrid_impedance import Robot
    from hybrid_impedance.experiments import scenarios
    from hybrid_impedance.experiments.tune import load_tuning_file

    rows: list[dict[str, Any]] = []
    tuned: list[tuple[str, str, dict[str, Any]]] = []
    targets: list[tuple[str, str, str]] = []
    for robot in robots:
        aware, cartesian = (out / robot / kind / "best.toml" for kind in ("aware", "cartesian"))
        if not (aware.exists() and cartesian.exists()):
            print(f"{robot}: no best.toml of both studies under {out / robot}; skipped")
            continue
        file = load_tuning_file(HERE / "tune_wall.toml", [f"base.robot={robot}"])
        constant = scenarios.wall(robot, duration=5.0)
        limit = Robot.load(constant.robot, constant.ee_frame, constant.locked_joints).effort_limit
        aware_scenario, aware_settings = _tuned(aware)
        cartesian_scenario, cartesian_settings = _tuned(cartesian)
        tuned += [(robot, "contact-aware", aware_settings),
                  (robot, "Cartesian", cartesian_settings)]
        figures = {law: _worst(s, file, limit) for law, s in zip(
            LAWS, (constant, aware_scenario, cartesian_scenario), strict=True)}
        for law in LAWS:
            f = figures[law]
            base = figures["constant"]
            rows.append({"arm": robot, "law": law, **f,
                         "ratio": f.get("impact", math.nan) / base.get("impact", math.nan),
                         "tracking_ok": f.get("tracking", math.inf)
                         <= 1.1 * base.get("tracking", math.nan)})
        targets.append((robot, target(out / robot / "aware", figures["constant"]),
                        target(out / robot / "cartesian", figures["constant"])))
        print(f"{robot}: done", flush=True)
    with open(out / "table.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    lines = ["| arm | law | first impact (N) | / constant | free RMS (mm) | within 10 % | "
             "effort (N·m) | peak / limit | saturated (%) |", "|" + "---|" * 9]
    for r in rows:
        if r["diverged"]:
            lines.append(f"| {r['arm']} | {r['law']} | diverged | | | | | | |")
            continue
        lines.append(f"| {r['arm']} | {r['law']} | {r['impact']:.1f} | {r['ratio']:.2f} | "
                     f"{r['tracking']:.2f} | {'yes' if r['tracking_ok'] else 'no'} | "
                     f"{r['effort']:.1f} | {r['peak_over_limit']:.2f} | {r['saturated']:.2f} |")
    lines += ["", "Target: first impact <= 0.5x the constant law's, free tracking within 10 % "
              "of it (worst of the same five runs, over each study's feasible trials)", "",
              "| arm | contact-aware study | Cartesian study |", "|---|---|---|"]
    lines += [f"| {robot} | {aware} | {cartesian} |" for robot, aware, cartesian in targets]
    lines += ["", "| arm | tuned law | parameters |", "|---|---|---|"]
    for robot, law, settings in tuned:
        text = ", ".join(f"{k.removeprefix('controller.')} = {v:.3g}" for k, v in settings.items()
                         if isinstance(v, (int, float)))
        lines.append(f"| {robot} | {law} | {text} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--robots", default=",".join(ROBOTS))
    args = parser.parse_args()
    print(table(args.out, args.robots.split(",")))


if __name__ == "__main__":
    main()
