"""Figures of merit of a run (docs/method.md §8). Each takes arrays sampled at one period, stated
with it.

The seed does not define its torque norms; following docs/method.md §8:

* ``‖u‖ = sqrt(Σ_k u_k²)`` over the control samples (grows like √(number of samples)),
* ``TV = Σ_k |u_{k+1} − u_k|`` (grows with the sample rate and the noise),
* ``RMS = sqrt(mean_k u_k²)`` (independent of the sample count),

so every figure is reported with its sample period.

Every figure works for any task (p = 3, p = 6, joints) and any controller: the tracking figures
use the result's task error, and the Theorem 6 margins are those the run's controller
parameters give (:meth:`~hybrid_impedance.control.base.ControllerParams.theorem6_margins`:
ABSMC-PID's, from its logged c_2 and ċ_2; None for the other laws). The run's obstacles, time
steps and axes come from its typed run information (``result.info``).

Contact along an obstacle's intended face is told apart three ways (:func:`contact_phases`):
*contact* (touching it), *lift-off* (not touching it although the reference asks to press
into it, after the first touch: a bounce or a release) and *free motion* (neither). The free
tracking figures count free motion only, so a lift-off is not scored as tracking; lift-offs
are their own figures.

Torques: the ``torque_*`` figures are those of the command ``tau``; the ``torque_applied_*``
figures those of ``tau_applied``, what the plant received (the command clipped at the effort
limits), with the fraction of samples where they differ per joint.

Impacts are counted per obstacle and face: an obstacle with an ``intended_face`` (the scenario's
:class:`~hybrid_impedance.plant.contact.BoxObstacle`) contributes only contacts on that face,
so that a landing on a wall's top is not scored as the surface impact; an obstacle without one
contributes every contact (which is all there is for a result without a scenario).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..control.base import ControllerParams
from ..control.impedance import theorem6_margins
from ..model.errors import ParameterError
from ..model.interfaces import FloatArray
from ..model.serialization import from_tagged
from ..plant.contact import FACE_NAMES
from ..plant.result import SimulationResult

__all__ = ["torque_norm", "total_variation", "rms", "peak_force", "first_contact_index",
           "peak_impact_force", "intended_contact", "impacts", "contact_phases", "contact_force",
           "free_samples", "tracking_rms_free", "theorem6_along_run", "controller_params",
           "saturated_fraction", "impact_ratio", "summary", "UNITS", "label"]

UNITS: dict[str, str] = {
    "peak_force": "N", "peak_impact_force_z": "N", "first_contact_time_z": "s",
    "impact_speed_z": "m/s", "impact_stiffness_d_z": "N/m", "impact_stiffness_d_peak_z": "N/m",
    "torque_norm": "N·m", "torque_tv": "N·m", "torque_rms": "N·m", "torque_peak": "N·m",
    "torque_applied_rms": "N·m", "torque_applied_peak": "N·m", "contact_time": "s",
    "lift_off_time": "s", "contact_force": "N", "tracking_rms_free": "m",
    "tracking_settle_time": "s", "theorem6_time_negative_i": "s", "theorem6_time_negative_ii": "s",
    "sample_period": "s", "duration": "s", "impact_window": "s"}
"""The SI unit of each :func:`summary` figure that has one (counts, fractions, flags and the
Theorem 6 margins have none). ``tracking_rms_free`` is in m on the position axes of an
end-effector task; on an orientation or joint axis its entry is in rad."""


def label(figure: str) -> str:
    """``figure`` (a :func:`summary` name, or ``name[i]`` for an entry) with its unit from
    :data:`UNITS`: ``"torque_rms[0] (N·m)"``; the name alone where it has none."""
    unit = UNITS.get(figure.split("[", 1)[0])
    return figure if unit is None else f"{figure} ({unit})"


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


def first_contact_index(force: FloatArray, axis: int,
                        contact: np.ndarray | None = None) -> int | None:
    """Index of the first sample with a non-zero force along ``axis`` (and, if a (T,) mask
    ``contact`` is given, where it is True), or None."""
    touching = force[:, axis] != 0.0
    hits = np.flatnonzero(touching if contact is None else touching & contact)
    return int(hits[0]) if hits.size else None


def _impact(t: FloatArray, force: FloatArray, axis: int, window: float,
            contact: np.ndarray | None) -> tuple[int, int] | None:
    """(first contact, peak) sample indices of the first impact along ``axis``: the first
    sample with a force along it (where ``contact`` is True), and the largest |F_e| within
    ``window`` seconds of it (among those samples); None without contact."""
    counted = force[:, axis] != 0.0
    if contact is not None:
        counted &= contact
    hits = np.flatnonzero(counted)
    if not hits.size:
        return None
    k0 = int(hits[0])
    inside = np.flatnonzero(counted & (t >= t[k0]) & (t <= t[k0] + window))
    return k0, int(inside[np.argmax(np.abs(force[inside, axis]))])


def peak_impact_force(t: FloatArray, force: FloatArray, axis: int = 2, window: float = 0.5,
                      contact: np.ndarray | None = None) -> float:
    """Peak |F_e| along ``axis`` within ``window`` seconds of the first contact on that axis, N
    (0 if there is no contact); with a (T,) mask ``contact`` (:func:`intended_contact`), only
    the samples where it is True count. The seed's 26 N / 52 N are this figure for the z
    axis."""
    hit = _impact(t, force, axis, window, contact)
    return 0.0 if hit is None else float(abs(force[hit[1], axis]))


def contact_phases(result: SimulationResult) -> dict[str, dict[str, np.ndarray]]:
    """Per obstacle with an intended face (by name), three exclusive (T,) masks:

    * ``contact``: the end effector touches the intended face;
    * ``lift_off``: it does not, but the reference point lies inside the obstacle (the
      controller is asked to press into it), after the first touch of that face;
    * ``pressed``: the reference point lies inside the obstacle (contact or lift-off or the
      approach before the first touch).

    Empty for a run without an end-effector reference or obstacle boxes."""
    reference = result.ee_reference
    out: dict[str, dict[str, np.ndarray]] = {}
    if reference is None:
        return out
    for i, ob in enumerate(result.info.obstacles):
        if ob.intended_face is None or ob.center is None or ob.half_extents is None:
            continue
        face = FACE_NAMES.index(ob.intended_face)
        offset = np.abs(reference - np.asarray(ob.center))
        pressed = np.all(offset < np.asarray(ob.half_extents), axis=1)
        contact = result.contact_face[:, i] == face
        touched = np.cumsum(contact) > 0
        out[ob.name] = {"contact": contact, "lift_off": pressed & ~contact & touched,
                           "pressed": pressed}
    return out


def _lift_offs(mask: np.ndarray) -> int:
    """The number of separate runs of True in a (T,) mask."""
    return int(np.count_nonzero(np.diff(mask.astype(np.int8), prepend=0) == 1))


def intended_contact(result: SimulationResult, axis: int) -> np.ndarray:
    """(T,) mask of the samples where some obstacle touches the end effector on a face along
    ``axis`` (0, 1, 2 for x, y, z) that counts: its intended face, or any face of an obstacle
    without one."""
    faces = result.contact_face
    mask = np.zeros(len(result), dtype=bool)
    for i, ob in enumerate(result.info.obstacles):
        wanted = ob.intended_face
        if wanted is None:
            mask |= (faces[:, i] >= 0) & (faces[:, i] // 2 == axis)
        elif FACE_NAMES.index(wanted) // 2 == axis:
            mask |= faces[:, i] == FACE_NAMES.index(wanted)
    return mask


def _speed_at(result: SimulationResult, k: int, axis: int) -> float | None:
    """|ẋ| of the end-effector point along ``axis`` over the control period before sample k,
    m/s (the approach speed at a contact that begins at k); None at k = 0."""
    if k == 0:
        return None
    return float(abs(result.x[k, axis] - result.x[k - 1, axis]) / result.sample_period)


def _stiffness_at(result: SimulationResult, k: int | None, axis: int) -> float | None:
    """The ``stiffness_d`` diagnostic (K_d(t), N/m) along the Cartesian ``axis`` at sample k,
    or None if the run has none there."""
    names = result.task_axes
    if k is None or "stiffness_d" not in result.diagnostics or "xyz"[axis] not in names:
        return None
    return float(result.diagnostics["stiffness_d"][k, names.index("xyz"[axis])])


def impacts(result: SimulationResult, window: float = 0.5) -> dict[str, dict[str, Any]]:
    """The first impact on each obstacle, by obstacle name: ``intended_face`` (None: any),
    ``faces`` touched (comma-separated :data:`FACE_NAMES`, "" for none), ``on_intended_face``
    (every contact on it), and, along the normal of the intended face (of the face touched
    first where none is intended), ``first_contact_time`` (s), ``peak_impact_force`` (N,
    :func:`peak_impact_force` over this obstacle's counted contacts), ``impact_speed`` (m/s,
    the approach speed over the control period before the touch), ``stiffness_d_at_contact``
    and ``stiffness_d_at_peak`` (the ``stiffness_d`` diagnostic, N/m, where logged). The
    figures are None without a counted contact."""
    out: dict[str, dict[str, Any]] = {}
    t, force = result.t, result.force
    for i, ob in enumerate(result.info.obstacles):
        column = result.contact_face[:, i]
        touched = sorted(set(column.tolist()) - {-1})
        wanted = ob.intended_face
        first = np.flatnonzero(column >= 0)
        face = (FACE_NAMES.index(wanted) if wanted is not None
                else int(column[first[0]]) if first.size else None)
        entry: dict[str, Any] = {
            "intended_face": wanted, "faces": ",".join(FACE_NAMES[f] for f in touched),
            "on_intended_face": wanted is None or all(f == face for f in touched),
            "first_contact_time": None, "peak_impact_force": None, "impact_speed": None,
            "stiffness_d_at_contact": None, "stiffness_d_at_peak": None}
        hit = None if face is None else _impact(t, force, face // 2, window, column == face)
        if face is not None and hit is not None:
            axis, (k0, k_peak) = face // 2, hit
            entry.update(first_contact_time=float(t[k0]),
                         peak_impact_force=float(abs(force[k_peak, axis])),
                         impact_speed=_speed_at(result, k0, axis),
                         stiffness_d_at_contact=_stiffness_at(result, k0, axis),
                         stiffness_d_at_peak=_stiffness_at(result, k_peak, axis))
        out[ob.name] = entry
    return out


def contact_force(result: SimulationResult, window: float = 0.5,
                  stiffness: FloatArray | None = None) -> dict[str, dict[str, Any]]:
    """The contact force after the first impact against the law's target (docs/method.md §8),
    per obstacle with an intended face (by name), N.

    Counted are the samples from ``window`` seconds after the first touch of the intended face
    on at which the end effector touches it (:func:`contact_phases`): ``samples``, the ``mean``
    and ``peak`` of |F_e,n| along the face's normal axis n, and the ``target_mean`` and
    ``target_peak`` of ``F_t = K_F,n max(0, ±(x_n − x_d,n))`` (+ for a "+" face), the force the
    target stiffness K_F asks for at the tool's position x (m) against the reference x_d (m).
    ``stiffness`` is K_F per task axis, N/m (default: the run's controller's
    ``target_stiffness``); the figures are None without such samples, the targets also without
    a K_F along n (a joint task, a law without one)."""
    axes = result.task_axes
    if stiffness is None:
        params = controller_params(result)
        stiffness = None if params is None else params.target_stiffness(len(axes))
    out: dict[str, dict[str, Any]] = {}
    for name, masks in contact_phases(result).items():
        face = next(ob.intended_face for ob in result.info.obstacles if ob.name == name)
        axis, sign = "xyz".index(str(face)[1]), 1.0 if str(face)[0] == "+" else -1.0
        touching = np.flatnonzero(masks["contact"])
        after = masks["contact"] & (result.t >= (result.t[touching[0]] + window if
                                                 touching.size else np.inf))
        force = np.abs(result.force[after, axis])
        entry: dict[str, Any] = {"samples": int(after.sum()), "mean": None, "peak": None,
                                 "target_mean": None, "target_peak": None}
        if force.size:
            entry.update(mean=float(force.mean()), peak=float(force.max()))
            if stiffness is not None and "xyz"[axis] in axes:
                depth = sign * (result.x[after, axis] - result.task_reference[
                    after, axes.index("xyz"[axis])])
                target = float(stiffness[axes.index("xyz"[axis])]) * np.maximum(depth, 0.0)
                entry.update(target_mean=float(target.mean()), target_peak=float(target.max()))
        out[name] = entry
    return out


def free_samples(result: SimulationResult,
                 phases: dict[str, dict[str, np.ndarray]] | None = None) -> np.ndarray:
    """(T, p) mask of the samples in free motion along each task axis: for a Cartesian axis
    (x, y, z) no contact force along it and no lift-off from an intended face normal to it
    (:func:`contact_phases`, computed unless given as ``phases``); for any other axis
    (orientation, joints) no contact force at all and no lift-off."""
    axes = result.task_axes
    lifted = np.zeros((len(result), 3), dtype=bool)
    lifted_any = np.zeros(len(result), dtype=bool)
    faces = {ob.name: ob.intended_face for ob in result.info.obstacles}
    for name, masks in (contact_phases(result) if phases is None else phases).items():
        lifted[:, FACE_NAMES.index(str(faces[name])) // 2] |= masks["lift_off"]
        lifted_any |= masks["lift_off"]
    any_contact = np.any(result.force != 0.0, axis=1)
    return np.column_stack([
        (result.force[:, "xyz".index(a)] == 0.0) & ~lifted[:, "xyz".index(a)]
        if a in ("x", "y", "z") else ~any_contact & ~lifted_any for a in axes])


def tracking_rms_free(result: SimulationResult, settle: float = 1.0) -> list[float | None]:
    """RMS of the task error per axis over the samples after ``settle`` seconds in free motion
    along that axis (:func:`free_samples`), in the task's units (m, rad); None where there is
    no such sample."""
    return _rms_where(result.task_error, free_samples(result) & (result.t >= settle)[:, None])


def _rms_where(error: FloatArray, mask: np.ndarray) -> list[float | None]:
    """Per column, the RMS of ``error`` over the samples where ``mask`` is True, or None."""
    return [float(np.sqrt(np.mean(error[mask[:, i], i] ** 2))) if mask[:, i].any() else None
            for i in range(error.shape[1])]


def theorem6_along_run(result: SimulationResult, c1: Any,
                       impedance_inertia: Any) -> tuple[FloatArray, FloatArray]:
    """Theorem 6 margins (i) and (ii) at every sample, each of shape (T, p) (see
    :func:`~hybrid_impedance.control.impedance.theorem6_margins`), from the run's ``c2`` and
    ``c2_rate`` diagnostics (whose ċ_2 includes the switching of a sensed selection Σ(t))."""
    d = result.diagnostics
    return theorem6_margins(c1, d["c2"], d["c2_rate"], impedance_inertia)


def controller_params(result: SimulationResult) -> ControllerParams | None:
    """The run's controller parameters, rebuilt by their type tag from the saved scenario, or
    None for a result without one, or whose controller class is not registered in this
    interpreter (a user's class whose module is not imported)."""
    data = result.info.scenario.get("controller")
    try:
        params = from_tagged(ControllerParams, data) if isinstance(data, dict) else None
    except ParameterError:
        return None
    return params if isinstance(params, ControllerParams) else None


def saturated_fraction(result: SimulationResult) -> list[float]:
    """Per joint, the fraction of the control samples at which the actuator clipped the
    command (applied τ ≠ commanded τ)."""
    return np.mean(result.tau != result.tau_applied, axis=0).tolist()


def impact_ratio(variable: dict[str, Any], constant: dict[str, Any],
                 key: str = "peak_impact_force_z") -> float | None:
    """The ratio of two runs' peak impact forces, ``variable[key] / constant[key]``, from
    their :func:`summary`; None when the constant run has no impact (0 N)."""
    return variable[key] / constant[key] if constant[key] else None


def summary(result: SimulationResult, impact_window: float = 0.5,
            settle: float = 1.0) -> dict[str, Any]:
    """The docs/method.md §8 figures of one run as a JSON-ready dict (SI units).

    ``peak_impact_force_z`` and ``first_contact_time_z`` count the contacts of
    :func:`intended_contact` along z; ``impact_speed_z`` (m/s) and ``impact_stiffness_d_z`` /
    ``impact_stiffness_d_peak_z`` (K_d,z(t) at the first contact and at the peak, N/m) go with
    them; ``impacts`` has the same per obstacle (:func:`impacts`) and
    ``contacts_on_intended_faces`` says whether every contact was on its obstacle's intended
    face. ``tracking_free_samples`` counts the samples :func:`tracking_rms_free` averages per
    axis (free motion after the settling time); ``contact_time`` and ``lift_off_time`` (s) and
    ``lift_offs`` (count) are per obstacle with an intended face (:func:`contact_phases`), and
    so is ``contact_force`` (N), the force after the impact against the law's target
    (:func:`contact_force`).
    ``torque_*`` describe the command, ``torque_applied_*`` what the plant received, and
    ``torque_saturated_fraction`` (:func:`saturated_fraction`) / ``torque_saturated_any`` the
    fraction of samples clipped per joint / on any joint. The ``theorem6_*`` figures (for a
    controller whose parameters give margins, :func:`controller_params`) are the smallest
    margins, the fraction of samples with (ii) > 0, and ``theorem6_time_negative_i`` /
    ``_ii``, the time (s) each margin was negative, per axis.
    """
    hit = _impact(result.t, result.force, 2, impact_window, intended_contact(result, 2))
    k0, k_peak = (None, None) if hit is None else hit
    per_obstacle = impacts(result, impact_window)
    phases = contact_phases(result)
    free = free_samples(result, phases) & (result.t >= settle)[:, None]
    out = {
        "sample_period": result.sample_period,
        "samples": len(result),
        "duration": float(result.t[-1] + result.sample_period) if len(result) else 0.0,
        "peak_force": peak_force(result.force).tolist(),
        "peak_impact_force_z": 0.0 if k_peak is None else float(abs(result.force[k_peak, 2])),
        "impact_window": impact_window,
        "first_contact_time_z": None if k0 is None else float(result.t[k0]),
        "impact_speed_z": None if k0 is None else _speed_at(result, k0, 2),
        "impact_stiffness_d_z": _stiffness_at(result, k0, 2),
        "impact_stiffness_d_peak_z": _stiffness_at(result, k_peak, 2),
        "impacts": per_obstacle,
        "contacts_on_intended_faces": all(e["on_intended_face"]
                                          for e in per_obstacle.values()),
        "torque_norm": torque_norm(result.tau).tolist(),
        "torque_tv": total_variation(result.tau).tolist(),
        "torque_rms": rms(result.tau).tolist(),
        "torque_peak": np.max(np.abs(result.tau), axis=0).tolist(),
        "torque_applied_rms": rms(result.tau_applied).tolist(),
        "torque_applied_peak": np.max(np.abs(result.tau_applied), axis=0).tolist(),
        "torque_saturated_fraction": saturated_fraction(result),
        "torque_saturated_any": float(np.mean(np.any(result.tau != result.tau_applied,
                                                     axis=1))) if len(result) else 0.0,
        "contact_time": {name: float(ph["contact"].sum() * result.sample_period)
                         for name, ph in phases.items()},
        "lift_off_time": {name: float(ph["lift_off"].sum() * result.sample_period)
                          for name, ph in phases.items()},
        "lift_offs": {name: _lift_offs(ph["lift_off"]) for name, ph in phases.items()},
        "contact_force": contact_force(result, impact_window),
        "tracking_rms_free": _rms_where(result.task_error, free),
        "tracking_free_samples": free.sum(axis=0).tolist(),
        "tracking_settle_time": settle,
    }
    params = controller_params(result)
    margins = None if params is None else params.theorem6_margins(result.diagnostics)
    if margins is not None:
        margin_i, margin_ii = margins
        out["theorem6_min_margin_i"] = margin_i.min(axis=0).tolist()
        out["theorem6_min_margin_ii"] = margin_ii.min(axis=0).tolist()
        out["theorem6_fraction_ii_positive"] = (margin_ii > 0).mean(axis=0).tolist()
        period = result.sample_period
        out["theorem6_time_negative_i"] = ((margin_i < 0).sum(axis=0) * period).tolist()
        out["theorem6_time_negative_ii"] = ((margin_ii < 0).sum(axis=0) * period).tolist()
    return out
