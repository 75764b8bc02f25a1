"""Comparison tables over the runs of
:func:`~hybrid_impedance.experiments.run_service.run_scenarios`.

Every row states the sample period its torque figures were computed at (docs/method.md §9: ‖u‖ grows
like √(number of samples), TV with the sample rate and the noise).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..analysis import metrics
from .run_service import Run
from .scenarios import elbow_branch
from .sweep.records import flatten

__all__ = ["COMPARISON_PERIOD", "joint_space_table", "contact_table", "engine_table",
           "lift_offs"]

COMPARISON_PERIOD = 0.01
"""A second sample period (s) at which the joint-space table also reports ‖u‖ and TV (every
10th control sample), to set next to the seed's Table 3.2, whose sample period is not stated."""

def joint_space_table(outcomes: Mapping[str, Run], settle: float,
                      comparison_period: float = COMPARISON_PERIOD) -> list[dict[str, Any]]:
    """One row per controller and joint.

    Columns: ``tracking_rms`` and ``max_error`` of the joint error after ``settle`` seconds
    (rad; None if the run ended before), ``torque_norm`` ‖u‖, ``torque_tv`` TV, ``torque_rms``,
    ``torque_peak`` (N·m) at ``sample_period`` (s), and ‖u‖, TV again on every k-th sample
    (``torque_norm_decimated``, ``torque_tv_decimated`` at ``decimated_period``).
    """
    rows = []
    for name, outcome in outcomes.items():
        r = outcome.result
        error = np.abs(r.task_error)[r.t >= settle]
        every = max(round(comparison_period / r.sample_period), 1)
        tau, f = r.tau, outcome.figures
        figures = {"torque_norm": f.torque_norm, "torque_tv": f.torque_tv,
                   "torque_rms": f.torque_rms, "torque_peak": f.torque_peak,
                   "torque_norm_decimated": metrics.torque_norm(tau[::every]),
                   "torque_tv_decimated": metrics.total_variation(tau[::every])}
        for j in range(tau.shape[1]):
            rows.append({
                "controller": name, "joint": j + 1, "status": outcome.status,
                "tracking_rms": float(np.sqrt(np.mean(error[:, j] ** 2))) if len(error) else None,
                "max_error": float(error[:, j].max()) if len(error) else None,
                **{key: float(value[j]) for key, value in figures.items()},
                "sample_period": r.sample_period, "decimated_period": every * r.sample_period,
                "settle": settle})
    return rows


def contact_table(outcomes: Mapping[str, Run], steady_window: float = 2.0,
                  impact_window: float = 0.5) -> list[dict[str, Any]]:
    """One row per controller.

    Columns: ``peak_impact_force_{x,y,z}`` (N, the largest |F_e| within ``impact_window`` s of
    the first contact on that axis, 0 without contact); ``steady_force_{x,z}``, the mean F_e
    over the last ``steady_window`` s (N; F_e is the force on the environment, so pressing down
    on the surface is F_z < 0); ``tracking_rms_free_{x,y,z}`` (m, the run's figure: after its
    settling time, samples in free motion along that axis; None if there are none); per joint
    ``torque_norm_j*``,
    ``torque_tv_j*``, ``torque_rms_j*``, ``torque_peak_j*`` (N·m) at ``sample_period`` (s);
    ``elbow_branch`` at the end; ``contact_faces_ok`` (every contact on the intended face).
    """
    rows = []
    for name, outcome in outcomes.items():
        r = outcome.result
        steady = r.force[r.t >= r.t[-1] - steady_window]
        row: dict[str, Any] = {"controller": name, "status": outcome.status}
        for i, axis in enumerate("xyz"):
            row[f"peak_impact_force_{axis}"] = metrics.peak_impact_force(r.t, r.force, i,
                                                                         impact_window)
        row["steady_force_x"] = float(steady[:, 0].mean())
        row["steady_force_z"] = float(steady[:, 2].mean())
        f = outcome.figures
        for axis, value in zip(r.task_axes, f.tracking_rms_free, strict=True):
            row[f"tracking_rms_free_{axis}"] = None if math.isnan(value) else float(value)
        for key, values in (("torque_norm", f.torque_norm), ("torque_tv", f.torque_tv),
                            ("torque_rms", f.torque_rms), ("torque_peak", f.torque_peak)):
            row.update({f"{key}_j{j + 1}": float(v) for j, v in enumerate(values)})
        row.update(elbow_branch=elbow_branch(r.q[-1]),
                   contact_faces_ok=f.contacts_on_intended_faces,
                   sample_period=r.sample_period, steady_window=steady_window)
        rows.append(row)
    return rows


def lift_offs(force: np.ndarray, axis: int = 2) -> int:
    """How many times a contact along ``axis`` ends (the force returns to 0) and is made again:
    the bounces."""
    touching = (force[:, axis] != 0.0).astype(int)
    starts = int(np.sum(np.diff(touching) == 1)) + int(touching[0])
    return max(starts - 1, 0)


def engine_table(outcomes: Mapping[str, Run],
                 steady_window: float = 2.0) -> list[dict[str, Any]]:
    """One row per run of :func:`~hybrid_impedance.experiments.compare.engine_study` (named
    ``<plant>-<variable|constant>``).

    Columns: ``engine`` (the plant's label), ``c2`` (variable or constant), ``status``; the
    figures of ``metrics.json`` (each run's :class:`~hybrid_impedance.analysis.metrics.
    Figures`, lists flattened: ``peak_force_z``, ``torque_norm_j2``, ``tracking_rms_free_x``,
    ...; None where a figure is undefined), ``impact_ratio_z`` (variable / constant on the
    same plant); ``surface_lift_offs`` (:func:`lift_offs` along z), ``steady_force_{x,y,z}``
    (N, mean over the last ``steady_window`` s), ``elbow_branch``, ``contact_faces_ok`` and
    ``wall_time_s``.
    """
    figures = {name: run.figures for name, run in outcomes.items()}
    rows = []
    for name, outcome in outcomes.items():
        r = outcome.result
        plant, kind = name.rsplit("-", 1)
        flat = flatten(figures[name].to_dict(), r.task_axes)
        steady = r.force[r.t >= r.t[-1] - steady_window].mean(axis=0)
        rows.append({
            "engine": plant, "c2": kind, "status": outcome.status,
            **{k: None if isinstance(v, float) and math.isnan(v) else v for k, v in flat.items()},
            "impact_ratio_z": metrics.impact_ratio(figures[f"{plant}-variable"],
                                                   figures[f"{plant}-constant"])
            if {f"{plant}-variable", f"{plant}-constant"} <= set(figures) else None,
            "surface_lift_offs": lift_offs(r.force, 2),
            **{f"steady_force_{a}": float(steady[i]) for i, a in enumerate("xyz")},
            "elbow_branch": elbow_branch(r.q[-1]),
            "contact_faces_ok": figures[name].contacts_on_intended_faces,
            "wall_time_s": r.info.wall_time_s})
    return rows
