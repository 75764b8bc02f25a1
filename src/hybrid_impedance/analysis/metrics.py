"""Figures of merit of a run (SPEC §8). Each takes arrays sampled at one period, stated with it.

The seed does not define its torque norms; following SPEC §8:

* ``‖u‖ = sqrt(Σ_k u_k²)`` over the control samples (grows like √(number of samples)),
* ``TV = Σ_k |u_{k+1} − u_k|`` (grows with the sample rate and the noise),
* ``RMS = sqrt(mean_k u_k²)`` (independent of the sample count),

so every figure is reported with its sample period.

Every figure works for any task (p = 3, p = 6, joints) and any controller: the tracking figures
use the result's task error, and the Theorem 6 margins are given for a run whose controller logs
``c2`` and ``c2_rate`` and whose parameters carry ``c1`` and ``impedance_inertia`` (ABSMC-PID).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..control.impedance import theorem6_margins
from ..model.interfaces import FloatArray
from ..plant.result import SimulationResult

__all__ = ["torque_norm", "total_variation", "rms", "peak_force", "first_contact_index",
           "peak_impact_force", "free_samples", "tracking_rms_free", "theorem6_along_run",
           "summary"]


def torque_norm(u: FloatArray) -> FloatArray:
    """‖u‖ = sqrt(Σ_k u_k²) per column (joint), N·m."""
    return np.sqrt(np.sum(np.square(u), axis=0))


def total_variation(u: FloatArray) -> FloatArray:
    """TV = Σ_k |u_{k+1} − u_k| per column, N·m."""
    return np.sum(np.abs(np.diff(u, axis=0)), axis=0)


def rms(u: FloatArray) -> FloatArray:
    """sqrt(mean_k u_k²) per column."""
    return np.sqrt(np.mean(np.square(u), axis=0))


def peak_force(force: FloatArray) -> FloatArray:
    """max_k |F_e,i| per axis i, N."""
    return np.max(np.abs(force), axis=0)


def first_contact_index(force: FloatArray, axis: int) -> int | None:
    """Index of the first sample with a non-zero force along ``axis``, or None."""
    hits = np.flatnonzero(force[:, axis] != 0.0)
    return int(hits[0]) if hits.size else None


def peak_impact_force(t: FloatArray, force: FloatArray, axis: int = 2,
                      window: float = 0.5) -> float:
    """Peak |F_e| along ``axis`` within ``window`` seconds of the first contact on that axis, N
    (0 if there is no contact). The seed's 26 N / 52 N are this figure for the z axis."""
    k0 = first_contact_index(force, axis)
    if k0 is None:
        return 0.0
    inside = (t >= t[k0]) & (t <= t[k0] + window)
    return float(np.max(np.abs(force[inside, axis])))


def free_samples(result: SimulationResult) -> np.ndarray:
    """(T, p) mask of the samples in free motion along each task axis: for a Cartesian axis
    (x, y, z) no contact force along it; for any other axis (orientation, joints) no contact
    force at all."""
    axes = result.task_axes
    any_contact = np.any(result.force != 0.0, axis=1)
    return np.column_stack([result.force[:, "xyz".index(a)] == 0.0 if a in ("x", "y", "z")
                            else ~any_contact for a in axes])


def tracking_rms_free(result: SimulationResult, settle: float = 1.0) -> list[float | None]:
    """RMS of the task error per axis over the samples after ``settle`` seconds in free motion
    along that axis (:func:`free_samples`), in the task's units (m, rad); None where there is
    no such sample."""
    error = result.task_error
    free = free_samples(result) & (result.t >= settle)[:, None]
    return [float(np.sqrt(np.mean(error[free[:, i], i] ** 2))) if free[:, i].any() else None
            for i in range(error.shape[1])]


def theorem6_along_run(result: SimulationResult, c1: Any,
                       impedance_inertia: Any) -> tuple[FloatArray, FloatArray]:
    """Theorem 6 margins (i) and (ii) at every sample, each of shape (T, p) (see
    :func:`~hybrid_impedance.control.impedance.theorem6_margins`), from the run's ``c2`` and
    ``c2_rate`` diagnostics."""
    d = result.diagnostics
    return theorem6_margins(c1, d["c2"], d["c2_rate"], impedance_inertia)


def summary(result: SimulationResult, impact_window: float = 0.5,
            settle: float = 1.0) -> dict[str, Any]:
    """The SPEC §8 figures of one run as a JSON-ready dict (SI units)."""
    ctrl = result.metadata.get("scenario", {}).get("controller", {})
    out = {
        "sample_period": result.sample_period,
        "samples": len(result),
        "duration": float(result.t[-1] + result.sample_period) if len(result) else 0.0,
        "peak_force": peak_force(result.force).tolist(),
        "peak_impact_force_z": peak_impact_force(result.t, result.force, 2, impact_window),
        "impact_window": impact_window,
        "first_contact_time_z": (None if (k := first_contact_index(result.force, 2)) is None
                                 else float(result.t[k])),
        "torque_norm": torque_norm(result.tau).tolist(),
        "torque_tv": total_variation(result.tau).tolist(),
        "torque_rms": rms(result.tau).tolist(),
        "torque_peak": np.max(np.abs(result.tau), axis=0).tolist(),
        "tracking_rms_free": tracking_rms_free(result, settle),
        "tracking_settle_time": settle,
    }
    if {"c2", "c2_rate"} <= set(result.diagnostics) and {"c1", "impedance_inertia"} <= set(ctrl):
        margin_i, margin_ii = theorem6_along_run(result, ctrl["c1"], ctrl["impedance_inertia"])
        out["theorem6_min_margin_i"] = margin_i.min(axis=0).tolist()
        out["theorem6_min_margin_ii"] = margin_ii.min(axis=0).tolist()
        out["theorem6_fraction_ii_positive"] = (margin_ii > 0).mean(axis=0).tolist()
    return out
