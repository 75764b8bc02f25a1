"""Every fixed-base example-robot-data arm on the wall scenario: fits or refused (with the
reason the shipped survey gives, ``data/wall_arms.json``), and on each arm it fits the default
figures of the constant c_2, of the literal variable c_2 (the pair ``run wall`` runs) and of the
contact-aware ABSMC-PID (``--contact-aware``), and the figures of the arm's tuned settings where
the package ships them (``run wall --robot ARM --tuned``).

    python studies/arms_table.py [--robots ur5,kinova,...] > docs/results/wall-arms.md

Each law runs once, as ``run wall`` does: 5 s, seed 0, 0.5 kg payload, on the compiled engine
where installed (``engine="auto"``). The figures: the first impact (the peak F_z within 0.5 s
of the first touch of the table's top, N); the force after the impact on the table and on the
wall, mean / peak against the target's mean / peak (``metrics.contact_force`` with the wall's
own target stiffness K_F = c_1 c̄_2 / k_f, the one the tuner's ``contact_force`` constraint
holds the tuned law to), N; the free-motion tracking RMS on x (mm), and the ratios of the
first impact and of that RMS to the constant law's.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any


def _figures(scenario: Any, target: Any) -> dict[str, Any]:
    """The table's figures of one run of ``scenario``, its force judged against ``target``
    (K_F per task axis, N/m)."""
    import math

    from hybrid_impedance.analysis import metrics

    result = scenario.run(engine="auto")
    s = metrics.summary(result, params=scenario.controller)
    force = metrics.contact_force(result, s.impact_window, target)
    x_rms = float(s.tracking_rms_free[0])
    return {"impact": s.peak_impact_force_z, "x_rms": None if math.isnan(x_rms) else x_rms,
            "force": force, "saturated": s.torque_saturated_any}


def _force(entry: Any) -> str:
    """A :class:`~hybrid_impedance.analysis.metrics.ContactForce` as "mean / peak (targets)"."""
    if entry.mean is None or entry.peak is None:
        return "no contact"
    return (f"{entry.mean:.1f} / {entry.peak:.1f} ({entry.target_mean:.1f} / "
            f"{entry.target_peak:.1f})")


def _row(arm: str, law: str, f: dict[str, Any], constant: dict[str, Any]) -> str:
    x = f["x_rms"]
    x_text = "—" if x is None else f"{1e3 * x:.3f}"
    ratio = ("—" if x is None or constant["x_rms"] is None
             else f"{x / constant['x_rms']:.2f}")
    return (f"| {arm} | {law} | {f['impact']:.2f} | {f['impact'] / constant['impact']:.2f} | "
            f"{_force(f['force']['table'])} | {_force(f['force']['wall'])} | {x_text} | "
            f"{ratio} |")


def table(robots: list[str] | None) -> str:
    """The Markdown table (see the module docstring)."""
    from hybrid_impedance.experiments import scenarios
    from hybrid_impedance.experiments.tuned import tuned_arms, tuned_wall
    from hybrid_impedance.experiments.wall_survey import wall_arms

    lines = ["| arm | law | first impact F_z (N) | / constant | table after impact: mean / "
             "peak (target) (N) | wall after impact: mean / peak (target) (N) | free x RMS "
             "(mm) | / constant |", "|" + "---|" * 8]
    refused = []
    for arm, verdicts in wall_arms().items():
        if robots is not None and arm not in robots:
            continue
        if verdicts["position"] is not None:
            refused.append(f"| {arm} | {verdicts['position']['reason']} |")
            continue
        aware = scenarios.wall(arm, contact_aware=True)
        target = aware.controller.target_stiffness(3)
        constant = _figures(scenarios.wall(arm, variable_c2=False), target)
        lines.append(_row(arm, "constant c_2", constant, constant))
        lines.append(_row(arm, "variable c_2 (run wall)", _figures(scenarios.wall(arm), target),
                          constant))
        lines.append(_row(arm, "contact-aware, default", _figures(aware, target), constant))
        if arm in tuned_arms():
            lines.append(_row(arm, "contact-aware, tuned", _figures(tuned_wall(arm), target),
                              constant))
        print(f"{arm}: done", flush=True, file=sys.stderr)
    return "\n".join(lines + ["", "| arm | refused: the reason |", "|---|---|", *refused])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default=None, help="comma-separated (default: every arm)")
    args = parser.parse_args()
    from hybrid_impedance.model.robot import cached_loads

    with cached_loads():                  # each arm parsed once for its four laws
        print(table(None if args.robots is None else args.robots.split(",")))


if __name__ == "__main__":
    main()
