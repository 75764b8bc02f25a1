"""The tuned laws against the constant law on every tuned arm, on the tuning's seeds and payloads.

    studies/tune_all.sh OUT --workers 1 --engine compiled     # the studies and their best.toml
    python studies/tune_table.py OUT [--robots panda,ur5,...] [--ship]   # this table

For each arm, the laws on the wall scenario, each run over the five (seed, payload) pairs of
``studies/tune_wall.toml``'s ``[robust]`` section (the pairs every trial of the studies ran):

* **constant**: the constant c_2 with the wall scenario's gains (the thesis's gains, scaled to
  the arm by the catalogue), no contact-aware option;
* **default contact-aware**: ``wall(ARM, contact_aware=True)``, the study's base trial;
* **tuned contact-aware**: the contact-aware ABSMC-PID with the package's
  ``data/tuned/ARM.toml`` (``run wall --robot ARM --tuned``; ``--ship`` writes it from the
  study in ``OUT/ARM/aware``);
* **previous tuned contact-aware** and **previous tuned Cartesian**: ``studies/tuned``'s files
  of the studies before the contact-force constraint (the contact-aware one with the η it was
  tuned with), where they exist; **tuned Cartesian** instead where ``OUT/ARM/cartesian`` has a
  study.

Every figure is the worst of the five runs (the tuner's quantile 1): the first impact on the
table (N), the free-motion tracking RMS (mm, worst axis), the effort (torque RMS, N·m, norm over
the joints), the peak command over the effort limit, the steps with a saturated joint (%), and
the force after the impact over the target of the default law (the largest of mean over target
mean and peak over target peak, on the table and the wall: ``metrics.contact_force``), with
whether the run meets the tuning file's constraints as they are now (effort, intended faces,
contact force). The ratio is the first impact over the constant law's, and ``tracking`` says
whether the free tracking is within 10 % of the constant law's (the issue's target). Prints the
Markdown tables (figures, then the tuned parameters) and writes ``OUT/table.csv``; ``--ship``
first writes each arm's ``data/tuned/ARM.toml`` (:func:`ship`: the trial :func:`target` picks,
the least first impact among the feasible trials that track within 10 % of the constant c_2;
the tuner's own ``best.toml`` was the base trial on every arm, since every trial of lower impact
tracks a little worse than the default). Runs on the compiled engine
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


def _worst(scenario: Any, file: Any, limit: np.ndarray, target: np.ndarray) -> dict[str, float]:
    """The table's figures of ``scenario``, each the worst over the tuning file's runs, scored
    as the tuner scores a trial: its three objectives (first impact N, free tracking m at the
    worst axis, torque RMS N·m as a norm), its effort constraint (peak command over the limit,
    minus 1), the steps with a saturated joint, and the force after the impact over the base
    law's target (``target``, K_F per axis: the largest of mean / target mean and peak /
    target peak over the table and the wall) with the contact-force constraint's value (N)."""
    from hybrid_impedance import SimulationDiverged
    from hybrid_impedance.analysis import metrics
    from hybrid_impedance.experiments.sweep.parameters import set_parameters
    from hybrid_impedance.experiments.tune import Constraints

    checks = Constraints(effort_limits=True, intended_faces=True,
                         contact_force=file.constraints.contact_force)
    rows = []
    for run in file.robust.runs:
        one = set_parameters(scenario, {"simulation.seed": run.seed, "payload_mass": run.payload})
        try:
            result = one.run(engine="auto")
        except SimulationDiverged:
            return {"diverged": 1.0}
        s = metrics.summary(result, params=one.controller)
        impact, tracking, torque = (o.value(s) for o in file.objectives)
        effort, faces, over = checks.values(result, s, limit, target)
        force = metrics.contact_force(result, s.impact_window, target).values()
        ratio = max((value / bound for e in force
                     for value, bound in ((e.mean, e.target_mean), (e.peak, e.target_peak))
                     if value is not None and bound), default=math.nan)
        rows.append({"impact": impact, "tracking": 1e3 * tracking, "effort": torque,
                     "peak_over_limit": 1.0 + effort, "saturated": 100.0 * s.torque_saturated_any,
                     "force_ratio": ratio, "faces_missed": faces, "force_over": over})
    return {key: max(r[key] for r in rows) for key in rows[0]} | {"diverged": 0.0}


def _tuned(path: Path) -> tuple[Any, dict[str, Any]]:
    """The scenario of a best.toml and its tuned settings (its seed and payload left out)."""
    from hybrid_impedance.experiments.tune import load_scenario_file

    spec, scenario = load_scenario_file(path)
    settings = {k: v for k, v in spec.settings.items()
                if k not in ("simulation.seed", "payload_mass")}
    return scenario, settings


def ship(study_dir: Path, robot: str, trial: Any, verdict: str) -> Path:
    """Write the package's ``data/tuned/ROBOT.toml`` (what ``run wall --robot ROBOT --tuned``
    runs): the contact-aware wall of ``robot`` with the parameters of ``trial`` of the study
    in ``study_dir`` (:func:`target`'s pick, described by ``verdict``)."""
    from hybrid_impedance.experiments.tune.scenario_file import ScenarioSpec, write_scenario_file
    from hybrid_impedance.experiments.tuned import TUNED_DIR

    spec = ScenarioSpec("wall", {"robot": robot, "contact_aware": True, "duration": 5.0},
                        dict(trial.params))
    return write_scenario_file(TUNED_DIR / f"{robot}.toml", spec, "\n".join([
        f"The contact-aware ABSMC-PID tuned for {robot}'s wall scenario by "
        f"studies/tune_wall.toml ({len(trial.user_attrs['runs'])} runs a trial, "
        f"{study_dir.parent.name}'s study): hybrid-impedance run wall --robot {robot} --tuned.",
        "Chosen by studies/tune_table.py: among the feasible trials whose free "
        "tracking is within 10 % of the constant c_2's, the least first impact (each the worst "
        "of the study's five runs).", verdict]))


def target(study_dir: Path, constant: dict[str, float]) -> tuple[Any | None, str]:
    """The issue's target on a study (either law's): a feasible trial whose worst-case first
    impact is at most 0.5x the constant law's with free tracking within 10 % of it (each trial's
    figures are the worst over the same runs); the one of least impact if any, else the
    closest: the least impact among those that track within 10 %, or else the best tracking
    among those at 0.5x. Returns the trial that tracks within 10 % (None if none does) and the
    verdict."""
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
        best = min(both, key=lambda t: t.values[0])
        return best, text(best, "met")
    if tracking_ok:
        best = min(tracking_ok, key=lambda t: t.values[0])
        return best, text(best, "not met (least impact tracking within 10 %)")
    if impact_ok:
        return None, text(min(impact_ok, key=lambda t: t.values[1]), "not met (best tracking "
                          "at 0.5x impact)")
    return None, "not met: no feasible trial at 0.5x impact or within 10 % tracking"


def _laws(out: Path, robot: str) -> dict[str, tuple[Any, dict[str, Any] | None]]:
    """The laws of ``robot``'s rows, each its scenario and tuned settings (None for the
    untuned): the constant c_2 and the default contact-aware law of the wall, the tuned
    contact-aware law of the package (``data/tuned/ROBOT.toml``, where it has one), and, where
    ``studies/tuned`` still has them, the previous tuned laws (tuned without the contact-force
    constraint and with the faces constraint blind to a missed face; the contact-aware one
    with the η it was tuned with, which its file sets), the tuned Cartesian law of
    ``OUT/ROBOT/cartesian/best.toml`` instead of the previous one where that study exists."""
    from hybrid_impedance.experiments import scenarios
    from hybrid_impedance.experiments.tuned import TUNED_DIR, tuned_arms

    laws: dict[str, tuple[Any, dict[str, Any] | None]] = {
        "constant": (scenarios.wall(robot, variable_c2=False), None),
        "default contact-aware": (scenarios.wall(robot, contact_aware=True), None)}
    if robot in tuned_arms():
        laws["tuned contact-aware"] = _tuned(TUNED_DIR / f"{robot}.toml")
    previous = HERE / "tuned" / f"{robot}-aware.toml"
    if previous.exists():
        laws["previous tuned contact-aware"] = _tuned(previous)
    for name, path in (("tuned Cartesian", out / robot / "cartesian" / "best.toml"),
                       ("previous tuned Cartesian", HERE / "tuned" / f"{robot}-cartesian.toml")):
        if path.exists():
            laws[name] = _tuned(path)
            break
    return laws


def table(out: Path, robots: list[str], shipping: bool = False) -> str:
    """Run the laws (:func:`_laws`) on each arm that has a contact-aware study's best.toml,
    after writing its ``data/tuned/ROBOT.toml`` from :func:`target`'s pick with ``shipping``;
    the Markdown tables (figures, the target, the tuned parameters)."""
    from hybrid_impedance import Robot
    from hybrid_impedance.experiments import scenarios
    from hybrid_impedance.experiments.tune import load_tuning_file

    rows: list[dict[str, Any]] = []
    tuned: list[tuple[str, str, dict[str, Any]]] = []
    targets: list[tuple[str, str]] = []
    for robot in robots:
        if not (out / robot / "aware" / "best.toml").exists():
            print(f"{robot}: no best.toml of a contact-aware study under {out / robot}; "
                  "skipped")
            continue
        file = load_tuning_file(HERE / "tune_wall.toml", [f"base.robot={robot}"])
        base = scenarios.wall(robot, contact_aware=True)
        limit = Robot.load(base.robot, base.ee_frame, base.locked_joints).effort_limit
        target_stiffness = base.controller.target_stiffness(3)
        constant = _worst(scenarios.wall(robot, variable_c2=False), file, limit,
                          target_stiffness)
        trial, verdict = target(out / robot / "aware", constant)
        targets.append((robot, verdict))
        if shipping and trial is not None:
            print(f"wrote {ship(out / robot / 'aware', robot, trial, verdict)}", flush=True)
        laws = _laws(out, robot)
        figures = {law: constant if law == "constant" else _worst(scenario, file, limit,
                                                                  target_stiffness)
                   for law, (scenario, _) in laws.items()}
        tuned += [(robot, law, settings) for law, (_, settings) in laws.items()
                  if settings is not None]
        for law, f in figures.items():
            rows.append({"arm": robot, "law": law, **f,
                         "ratio": f.get("impact", math.nan) / constant.get("impact", math.nan),
                         "tracking_ok": f.get("tracking", math.inf)
                         <= 1.1 * constant.get("tracking", math.nan)})
        print(f"{robot}: done", flush=True)
    with open(out / "table.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=sorted({k for r in rows for k in r}))
        writer.writeheader()
        writer.writerows(rows)
    lines = ["| arm | law | first impact (N) | / constant | free RMS (mm) | within 10 % | "
             "force after impact / target | feasible now | effort (N·m) | peak / limit | "
             "saturated (%) |", "|" + "---|" * 11]
    for r in rows:
        if r["diverged"]:
            lines.append(f"| {r['arm']} | {r['law']} | diverged |" + " |" * 9)
            continue
        feasible = (r["peak_over_limit"] <= 1 and r["faces_missed"] == 0
                    and r["force_over"] <= 0)
        lines.append(f"| {r['arm']} | {r['law']} | {r['impact']:.1f} | {r['ratio']:.2f} | "
                     f"{r['tracking']:.2f} | {'yes' if r['tracking_ok'] else 'no'} | "
                     f"{r['force_ratio']:.2f} | {'yes' if feasible else 'no'} | "
                     f"{r['effort']:.1f} | {r['peak_over_limit']:.2f} | {r['saturated']:.2f} |")
    lines += ["", "Target: first impact <= 0.5x the constant law's, free tracking within 10 % "
              "of it (worst of the same five runs, over the study's feasible trials)", "",
              "| arm | contact-aware study |", "|---|---|"]
    lines += [f"| {robot} | {aware} |" for robot, aware in targets]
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
    parser.add_argument("--ship", action="store_true",
                        help="also write each arm's data/tuned/ARM.toml from its study")
    args = parser.parse_args()
    from hybrid_impedance.model.robot import cached_loads

    with cached_loads():                 # each arm's URDF parsed once, not twice a run
        print(table(args.out, args.robots.split(","), args.ship))


if __name__ == "__main__":
    main()
