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

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from types import MappingProxyType, UnionType
from typing import Any, Union, get_args, get_origin, get_type_hints

import numpy as np
from numpy.typing import NDArray

from ..control.base import ControllerParams
from ..control.impedance import theorem6_margins
from ..model.errors import ParameterError
from ..model.interfaces import FloatArray
from ..model.serialization import check_bounds, from_dict, from_tagged, read_value
from ..plant.contact import FACE_NAMES
from ..plant.result import SimulationResult

__all__ = ["torque_norm", "total_variation", "rms", "peak_force", "first_contact_index",
           "peak_impact_force", "intended_contact", "impacts", "contact_phases", "contact_force",
           "free_samples", "tracking_rms_free", "theorem6_along_run", "controller_params",
           "saturated_fraction", "impact_ratio", "summary", "Figures", "Impact", "ContactForce",
           "AXES", "UNITS", "label"]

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


def impacts(result: SimulationResult, window: float = 0.5) -> dict[str, Impact]:
    """The first impact on each obstacle, by obstacle name (:class:`Impact`): the faces
    touched, whether every contact was on the intended face, and, along the normal of the
    intended face (of the face touched first where none is intended), the first contact's
    time, peak force (:func:`peak_impact_force` over this obstacle's counted contacts),
    approach speed and ``stiffness_d``; None without a counted contact."""
    out: dict[str, Impact] = {}
    t, force = result.t, result.force
    for i, ob in enumerate(result.info.obstacles):
        column = result.contact_face[:, i]
        touched = sorted(set(column.tolist()) - {-1})
        wanted = ob.intended_face
        first = np.flatnonzero(column >= 0)
        face = (FACE_NAMES.index(wanted) if wanted is not None
                else int(column[first[0]]) if first.size else None)
        faces = ",".join(FACE_NAMES[f] for f in touched)
        on_face = wanted is None or all(f == face for f in touched)
        hit = None if face is None else _impact(t, force, face // 2, window, column == face)
        if face is None or hit is None:
            out[ob.name] = Impact(wanted, faces, on_face)
            continue
        axis, (k0, k_peak) = face // 2, hit
        out[ob.name] = Impact(wanted, faces, on_face, float(t[k0]),
                              float(abs(force[k_peak, axis])), _speed_at(result, k0, axis),
                              _stiffness_at(result, k0, axis),
                              _stiffness_at(result, k_peak, axis))
    return out


def contact_force(result: SimulationResult, window: float = 0.5,
                  stiffness: FloatArray | None = None,
                  params: ControllerParams | None = None,
                  phases: dict[str, dict[str, np.ndarray]] | None = None
                  ) -> dict[str, ContactForce]:
    """The contact force after the first impact against the law's target (docs/method.md §8),
    per obstacle with an intended face (by name, :class:`ContactForce`), N.

    Counted are the samples from ``window`` seconds after the first touch of the intended face
    on at which the reference presses into the obstacle, the end effector touching the face
    or lifted off it (:func:`contact_phases`: ``contact`` or ``lift_off``; a lift-off counts
    with the force it has there, none on that face): their number, the mean and peak of
    |F_e,n| along the face's normal axis n, and the mean and peak of
    ``F_t = K_F,n max(0, ±(x_n − x_d,n))`` (+ for a "+" face), the force the target stiffness
    K_F asks for at the tool's position x (m) against the reference x_d (m). ``stiffness`` is
    K_F per task axis, N/m (default: the ``target_stiffness`` of ``params``, the run's
    controller parameters, rebuilt from the saved scenario when not given); the figures are
    None without such samples, the targets also without a K_F along n (a joint task, a law
    without one). ``phases``: :func:`contact_phases` of ``result``, computed unless given."""
    axes = result.task_axes
    if stiffness is None:
        params = controller_params(result) if params is None else params
        stiffness = None if params is None else params.target_stiffness(len(axes))
    out: dict[str, ContactForce] = {}
    for name, masks in (contact_phases(result) if phases is None else phases).items():
        face = next(ob.intended_face for ob in result.info.obstacles if ob.name == name)
        axis, sign = "xyz".index(str(face)[1]), 1.0 if str(face)[0] == "+" else -1.0
        touching = np.flatnonzero(masks["contact"])
        after = (masks["contact"] | masks["lift_off"]) & (
            result.t >= (result.t[touching[0]] + window if touching.size else np.inf))
        force = np.abs(result.force[after, axis])
        if not force.size:
            out[name] = ContactForce(int(after.sum()))
            continue
        target_mean = target_peak = None
        if stiffness is not None and "xyz"[axis] in axes:
            depth = sign * (result.x[after, axis] - result.task_reference[
                after, axes.index("xyz"[axis])])
            target = float(stiffness[axes.index("xyz"[axis])]) * np.maximum(depth, 0.0)
            target_mean, target_peak = float(target.mean()), float(target.max())
        out[name] = ContactForce(int(after.sum()), float(force.mean()), float(force.max()),
                                 target_mean, target_peak)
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


# ---------------------------------------------------------------------- the records
def _figure(unit: str | None = None, *, per: str | None = None, omitted: bool = False,
            undefined_entries: bool = False) -> Any:
    """A field of :class:`Figures`: its SI ``unit`` (None: a count, fraction, flag or margin);
    for a vector, what its entries are ``per`` (:data:`AXES`: ``"joint"``, ``"task axis"`` or
    ``"force axis"``); with ``omitted``, left out of :meth:`Figures.to_dict` when None (a figure
    the run's controller does not define, rather than one that is undefined for this run);
    with ``undefined_entries``, a vector whose entries may be undefined (NaN, None in JSON).
    Whether a figure is a scalar, a vector (an array annotation, its dtype the entries') or a
    table by obstacle (a ``Mapping`` annotation, its values the entries) is read from its
    annotation."""
    meta: dict[str, Any] = {"omitted": omitted, "undefined_entries": undefined_entries,
                            "per": per}
    if unit is not None:
        meta["unit"] = unit
    return field(default=None, metadata=meta) if omitted else field(metadata=meta)


@dataclass(frozen=True, slots=True)
class Impact:
    """The first impact on one obstacle (:func:`impacts`).

    Attributes
    ----------
    intended_face : the face the arm must touch (a :data:`FACE_NAMES` entry), None: any.
    faces : the faces touched, comma-separated ("" for none).
    on_intended_face : every contact was on the intended face.
    first_contact_time : s; the figures below are along the normal of the intended face (of
        the face touched first where none is intended), None without a counted contact.
    peak_impact_force : N, within the impact window of the first contact.
    impact_speed : m/s, the approach speed over the control period before the touch.
    stiffness_d_at_contact, stiffness_d_at_peak : the ``stiffness_d`` diagnostic (N/m),
        where logged.
    """

    intended_face: str | None
    faces: str
    on_intended_face: bool
    first_contact_time: float | None = None
    peak_impact_force: float | None = None
    impact_speed: float | None = None
    stiffness_d_at_contact: float | None = None
    stiffness_d_at_peak: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready fields."""
        return asdict(self)


@dataclass(frozen=True, slots=True)
class ContactForce:
    """The contact force after the first impact on one obstacle against the law's target
    (:func:`contact_force`).

    Attributes
    ----------
    samples : the samples counted (``window`` s or more after the first touch of the
        intended face, the reference pressing into the obstacle: in contact with that face or
        lifted off it).
    mean, peak : N, of |F_e,n| along the face's normal over those samples; None without one.
    target_mean, target_peak : N, of the target force K_F,n max(0, ±(x_n − x_d,n)) there;
        None without a sample or without a target stiffness along n.
    """

    samples: int
    mean: float | None = None
    peak: float | None = None
    target_mean: float | None = None
    target_peak: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready fields."""
        return asdict(self)


@dataclass(frozen=True, slots=True, eq=False)
class Figures:
    """The docs/method.md §8 figures of one run (:func:`summary`), SI units; one field per
    figure (its unit in the field's metadata, :data:`UNITS`).

    Per-axis and per-joint figures are read-only 1-D NumPy arrays (``tracking_rms_free`` is
    NaN on an axis with no free sample; :meth:`to_dict` writes it as None); a figure that is
    undefined for the run is None (``first_contact_time_z`` without contact, the
    ``theorem6_*`` figures for a controller whose parameters give no margins). Per-obstacle
    figures are mappings by obstacle name.

    ``peak_impact_force_z`` and ``first_contact_time_z`` count the contacts of
    :func:`intended_contact` along z; ``impact_speed_z`` (m/s) and ``impact_stiffness_d_z`` /
    ``impact_stiffness_d_peak_z`` (K_d,z(t) at the first contact and at the peak, N/m) go with
    them; ``impacts`` has the same per obstacle (:func:`impacts`) and
    ``contacts_on_intended_faces`` says whether every contact was on its obstacle's intended
    face. ``tracking_free_samples`` counts the samples :func:`tracking_rms_free` averages per
    axis (free motion after ``tracking_settle_time``); ``contact_time`` and ``lift_off_time``
    (s) and ``lift_offs`` (count) are per obstacle with an intended face
    (:func:`contact_phases`), and so is ``contact_force`` (N, :class:`ContactForce`), the force
    after the impact against the law's target (:func:`contact_force`; None in a
    ``metrics.json`` written before it existed). ``torque_*`` describe the command,
    ``torque_applied_*`` what the plant received, and ``torque_saturated_fraction``
    (:func:`saturated_fraction`) / ``torque_saturated_any`` the fraction of samples clipped per
    joint / on any joint. The
    ``theorem6_*`` figures are the smallest margins, the fraction of samples with (ii) > 0, and
    the time (s) each margin was negative, per task axis.
    """

    sample_period: float = _figure("s")
    samples: int = _figure()
    duration: float = _figure("s")
    peak_force: FloatArray = _figure("N", per="force axis")
    peak_impact_force_z: float = _figure("N")
    impact_window: float = _figure("s")
    first_contact_time_z: float | None = _figure("s")
    impact_speed_z: float | None = _figure("m/s")
    impact_stiffness_d_z: float | None = _figure("N/m")
    impact_stiffness_d_peak_z: float | None = _figure("N/m")
    impacts: Mapping[str, Impact] = _figure()
    contacts_on_intended_faces: bool = _figure()
    torque_norm: FloatArray = _figure("N·m", per="joint")
    torque_tv: FloatArray = _figure("N·m", per="joint")
    torque_rms: FloatArray = _figure("N·m", per="joint")
    torque_peak: FloatArray = _figure("N·m", per="joint")
    torque_applied_rms: FloatArray = _figure("N·m", per="joint")
    torque_applied_peak: FloatArray = _figure("N·m", per="joint")
    torque_saturated_fraction: FloatArray = _figure(per="joint")
    torque_saturated_any: float = _figure()
    contact_time: Mapping[str, float] = _figure("s")
    lift_off_time: Mapping[str, float] = _figure("s")
    lift_offs: Mapping[str, int] = _figure()
    tracking_rms_free: FloatArray = _figure("m", per="task axis", undefined_entries=True)
    tracking_free_samples: NDArray[np.int64] = _figure(per="task axis")
    tracking_settle_time: float = _figure("s")
    theorem6_min_margin_i: FloatArray | None = _figure(per="task axis", omitted=True)
    theorem6_min_margin_ii: FloatArray | None = _figure(per="task axis", omitted=True)
    theorem6_fraction_ii_positive: FloatArray | None = _figure(per="task axis",
                                                                 omitted=True)
    theorem6_time_negative_i: FloatArray | None = _figure("s", per="task axis", omitted=True)
    theorem6_time_negative_ii: FloatArray | None = _figure("s", per="task axis", omitted=True)
    contact_force: Mapping[str, ContactForce] | None = _figure("N", omitted=True)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _VECTORS and value is not None:
                object.__setattr__(self, f.name, _vector(f.name, value))
            elif f.name in _TABLES and value is not None:
                object.__setattr__(self, f.name, MappingProxyType(dict(value)))

    def names(self) -> tuple[str, ...]:
        """The figures this run has (those :meth:`to_dict` writes), in field order."""
        return tuple(f.name for f in fields(self)
                     if not (f.metadata["omitted"] and getattr(self, f.name) is None))

    def to_dict(self) -> dict[str, Any]:
        """The figures as JSON data (``metrics.json``): arrays as lists (NaN as None),
        mappings as tables; the omitted figures left out when None."""
        return {name: _jsonable(getattr(self, name)) for name in self.names()}

    @classmethod
    def from_dict(cls, data: Any, where: str = "figures") -> Figures:
        """The figures :meth:`to_dict` wrote (``metrics.json`` of this and earlier versions),
        read strictly (:func:`~hybrid_impedance.model.serialization.from_dict`: every field,
        no coercion, numbers finite).

        Raises
        ------
        ParameterError
            In one line naming the figure by its dotted path from ``where``.
        """
        check_bounds(data, where)
        if not isinstance(data, dict):
            raise ParameterError(f"{where} must be a table of figures, got {data!r:.80}")
        values = dict(data)
        for name, entry in _TABLES.items():
            if isinstance(values.get(name), dict):
                values[name] = {key: read_value(entry, value, f"{where}.{name}.{key}")
                                for key, value in values[name].items()}
        figures: Figures = from_dict(cls, values, where)
        return figures


def _kinds() -> tuple[dict[str, type], dict[str, type]]:
    """From the annotations of :class:`Figures`: the vector figures with the type of their
    entries (float or int), and the figures by obstacle with the type of theirs."""
    vectors: dict[str, type] = {}
    tables: dict[str, type] = {}
    for name, hint in get_type_hints(Figures).items():
        hint = next(a for a in (get_args(hint) if get_origin(hint) in (Union, UnionType)
                                else (hint,)) if a is not type(None))
        if get_origin(hint) is np.ndarray:
            dtype = get_args(get_args(hint)[1])[0]
            dtype = get_origin(dtype) or dtype
            vectors[name] = int if issubclass(dtype, np.integer) else float
        elif get_origin(hint) is Mapping:
            tables[name] = get_args(hint)[1]
    return vectors, tables


_VECTORS, _TABLES = _kinds()
"""The :class:`Figures` given per axis or joint (arrays), and per obstacle (mappings), each
with the type of its entries."""

_FIELDS = {f.name: f for f in fields(Figures)}

AXES: dict[str, str] = {name: _FIELDS[name].metadata["per"] for name in _VECTORS}
"""What the entries of each vector of :class:`Figures` are per: ``"joint"`` (j1, j2, ...),
``"task axis"`` (the run's task axes) or ``"force axis"`` (x, y, z of the contact force)."""

UNITS: dict[str, str] = {f.name: f.metadata["unit"] for f in _FIELDS.values()
                         if "unit" in f.metadata}
"""The SI unit of each :class:`Figures` field that has one (counts, fractions, flags and the
Theorem 6 margins have none). ``tracking_rms_free`` is in m on the position axes of an
end-effector task; on an orientation or joint axis its entry is in rad."""


def _vector(name: str, value: Any) -> np.ndarray:
    """A figure's entries as a read-only 1-D array of its entry type: finite numbers (None,
    read as NaN, where its entries may be undefined)."""
    entry = _VECTORS[name]
    undefined = _FIELDS[name].metadata["undefined_entries"]
    if isinstance(value, np.ndarray) and value.dtype.kind in "fi":
        array = value.astype(np.int64 if entry is int else float)
    else:
        if not isinstance(value, (list, tuple)):
            raise ParameterError(f"{name} must be a list of numbers, got {value!r:.80}")
        array = np.array([math.nan if v is None and undefined
                          else read_value(entry, v, f"{name}[{i}]")
                          for i, v in enumerate(value)],
                         dtype=np.int64 if entry is int else float)
    if array.ndim != 1:
        raise ParameterError(f"{name} must be a list of numbers, got shape {array.shape}")
    if not np.all(np.isfinite(array[~np.isnan(array)] if undefined else array)):
        raise ParameterError(f"{name} must be finite numbers, got {array.tolist()!r:.80}")
    array.flags.writeable = False
    return array


def _jsonable(value: Any) -> Any:
    """A figure as JSON data: arrays as lists (NaN as None), records and mappings as tables."""
    if isinstance(value, np.ndarray):
        return [None if isinstance(v, float) and math.isnan(v) else v for v in value.tolist()]
    if isinstance(value, (Impact, ContactForce)):
        return value.to_dict()
    if isinstance(value, Mapping):
        return {key: _jsonable(v) for key, v in value.items()}
    return value


def impact_ratio(variable: Figures, constant: Figures) -> float | None:
    """The ratio of two runs' peak impact forces along z, variable / constant; None when the
    constant run has no impact (0 N)."""
    if not constant.peak_impact_force_z:
        return None
    return variable.peak_impact_force_z / constant.peak_impact_force_z


def summary(result: SimulationResult, impact_window: float = 0.5, settle: float = 1.0,
            params: ControllerParams | None = None) -> Figures:
    """The docs/method.md §8 figures of one run (:class:`Figures`, SI units).

    ``params`` are the run's controller parameters (the in-process scenario's
    ``controller``), which give the Theorem 6 margins; without them they are rebuilt from the
    result's saved scenario (:func:`controller_params`, for a result read from a file).
    ``impact_window`` (s) bounds the search for the peak after a first contact; ``settle`` (s)
    starts the free tracking figures.
    """
    hit = _impact(result.t, result.force, 2, impact_window, intended_contact(result, 2))
    k0, k_peak = (None, None) if hit is None else hit
    per_obstacle = impacts(result, impact_window)
    phases = contact_phases(result)
    free = free_samples(result, phases) & (result.t >= settle)[:, None]
    period = result.sample_period
    params = controller_params(result) if params is None else params
    margins = params.theorem6_margins(result.diagnostics) if params is not None else None
    theorem6: dict[str, Any] = {}
    if margins is not None:
        margin_i, margin_ii = margins
        theorem6 = {"theorem6_min_margin_i": margin_i.min(axis=0),
                    "theorem6_min_margin_ii": margin_ii.min(axis=0),
                    "theorem6_fraction_ii_positive": (margin_ii > 0).mean(axis=0),
                    "theorem6_time_negative_i": (margin_i < 0).sum(axis=0) * period,
                    "theorem6_time_negative_ii": (margin_ii < 0).sum(axis=0) * period}
    rms_free = _rms_where(result.task_error, free)
    return Figures(
        sample_period=period,
        samples=len(result),
        duration=float(result.t[-1] + period) if len(result) else 0.0,
        peak_force=peak_force(result.force),
        peak_impact_force_z=0.0 if k_peak is None else float(abs(result.force[k_peak, 2])),
        impact_window=impact_window,
        first_contact_time_z=None if k0 is None else float(result.t[k0]),
        impact_speed_z=None if k0 is None else _speed_at(result, k0, 2),
        impact_stiffness_d_z=_stiffness_at(result, k0, 2),
        impact_stiffness_d_peak_z=_stiffness_at(result, k_peak, 2),
        impacts=per_obstacle,
        contacts_on_intended_faces=all(e.on_intended_face for e in per_obstacle.values()),
        torque_norm=torque_norm(result.tau),
        torque_tv=total_variation(result.tau),
        torque_rms=rms(result.tau),
        torque_peak=np.max(np.abs(result.tau), axis=0),
        torque_applied_rms=rms(result.tau_applied),
        torque_applied_peak=np.max(np.abs(result.tau_applied), axis=0),
        torque_saturated_fraction=np.asarray(saturated_fraction(result)),
        torque_saturated_any=float(np.mean(np.any(result.tau != result.tau_applied, axis=1)))
        if len(result) else 0.0,
        contact_time={name: float(ph["contact"].sum() * period) for name, ph in phases.items()},
        lift_off_time={name: float(ph["lift_off"].sum() * period)
                       for name, ph in phases.items()},
        lift_offs={name: _lift_offs(ph["lift_off"]) for name, ph in phases.items()},
        tracking_rms_free=np.array([math.nan if v is None else v for v in rms_free]),
        tracking_free_samples=free.sum(axis=0),
        tracking_settle_time=settle,
        contact_force=contact_force(result, impact_window, params=params, phases=phases),
        **theorem6)
