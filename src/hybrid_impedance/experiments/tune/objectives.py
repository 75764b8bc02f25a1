"""Objectives and constraints of a tuning study, from the figures of each run.

Objectives are figures of :func:`~hybrid_impedance.analysis.metrics.summary`, minimised or
maximised::

    [[objective]]
    figure = "peak_impact_force_z"      # N, the first impact on the intended face
    [[objective]]
    figure = "tracking_rms_free"        # m per task axis ...
    reduce = "max"                      # ... reduced to one number: max | mean | norm | sum
    [[objective]]
    figure = "torque_rms[0]"            # an entry of a vector figure
    direction = "maximize"              # default "minimize"

Constraints (every one optional; a trial is feasible when all hold in every run)::

    [constraints]
    effort_limits = true            # commanded |τ_i| ≤ the URDF effort limit of every joint
    theorem6_negative_time = 0.5    # s: each Theorem 6 margin negative for at most this long
    intended_faces = true           # each intended face touched, and no other face
    contact_force = 0.2             # after the impact, mean force within ±20 % of the base law's
                                    # target, peak at most 1.2 x its own

Each constraint is a number, feasible when ≤ 0, as Optuna's constrained samplers take them
(``constraints_func``): ``max_i max_t |τ_i| / τ_max,i − 1`` over the joints with a limit (the
commanded torque, before any clipping: a figure the metrics do not give, computed here from the
result's ``tau``); ``max_axis max(T_i, T_ii) − bound`` with ``T`` the times the two margins of
Theorem 6 were negative (``theorem6_time_negative_i`` / ``_ii``); for the faces, the number of
obstacles with an intended face that the run never touches there or touches on another face
(a run that touches nothing is infeasible, so a trial cannot win the impact by missing the
surface); for the contact force, ``max(F̄ − (1 + tol) F̄_t, F̂ − (1 + tol) F̂_t,
(1 − tol) F̄_t − F̄)`` in N over the obstacles, the mean F̄ and peak F̂ of the force after the
impact against the target F̄_t, F̂_t of the *base* scenario's law (the mean within ±tol of its
target, the peak at most 1 + tol times its own) (:func:`~hybrid_impedance.analysis.metrics.
contact_force` with the base law's K_F: a trial's gains move its own target, so its own
would let it press harder). No divergence is not a number: a run that diverges prunes its
trial (:mod:`~hybrid_impedance.experiments.tune.trial`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ...analysis import metrics
from ...analysis.metrics import Figures
from ...model.errors import TuningError
from ...plant.result import SimulationResult
from .checks import MAX_TEXT

__all__ = ["Constraints", "Objective", "REDUCTIONS"]

_FIGURE = re.compile(r"([a-z_][a-z0-9_]*)(?:\[(\d+)\])?")


def _numeric(value: Any) -> bool:
    """Whether a figure is a number or a vector of numbers (not a flag or a table)."""
    return isinstance(value, np.ndarray) or (isinstance(value, (int, float))
                                             and not isinstance(value, bool))


def _non_negative(value: Any) -> bool:
    """Whether ``value`` is a finite number ≥ 0 (not a bool)."""
    return (not isinstance(value, bool) and isinstance(value, (int, float))
            and math.isfinite(value) and value >= 0)

def _norm(values: np.ndarray) -> float:
    finite = values[~np.isnan(values)]
    return float(np.linalg.norm(finite)) if finite.size else math.nan


REDUCTIONS: dict[str, Callable[[np.ndarray], Any]] = {
    "max": np.nanmax, "mean": np.nanmean, "norm": _norm, "sum": np.nansum}
"""How a vector figure (one value per axis or joint) becomes one objective value. Entries that
are NaN (e.g. the free tracking of an axis that is never free of contact) are left out; a
vector of NaN only gives NaN, which fails the trial."""


@dataclass(frozen=True)
class Objective:
    """One objective: a figure of ``metrics.summary`` and its direction.

    Parameters
    ----------
    figure : the figure's name, or ``name[i]`` for entry i of a vector figure.
    direction : ``"minimize"`` or ``"maximize"``.
    reduce : for a vector figure, how its entries become one number (:data:`REDUCTIONS`).
    """

    figure: str
    direction: Literal["minimize", "maximize"] = "minimize"
    reduce: str = "max"

    def __post_init__(self) -> None:
        if not isinstance(self.figure, str) or len(self.figure) > MAX_TEXT \
                or _FIGURE.fullmatch(self.figure) is None:
            raise TuningError(f"[[objective]] figure must be the name of a metrics.summary "
                              f"figure (e.g. 'peak_impact_force_z', 'tracking_rms_free[1]'; at "
                              f"most {MAX_TEXT} characters), got {self.figure!r:.80}")
        if self.direction not in ("minimize", "maximize"):
            raise TuningError(f"[[objective]] {self.figure!r}: direction must be 'minimize' or "
                              f"'maximize', got {self.direction!r}")
        if self.reduce not in REDUCTIONS:
            raise TuningError(f"[[objective]] {self.figure!r}: reduce must be one of "
                              f"{sorted(REDUCTIONS)}, got {self.reduce!r}")

    @classmethod
    def from_table(cls, table: Any) -> Objective:
        if not isinstance(table, Mapping) or "figure" not in table \
                or set(table) - {"figure", "direction", "reduce"}:
            raise TuningError(f"[[objective]] must be {{ figure = ...[, direction = "
                              f"'minimize'][, reduce = 'max'] }}, got {table!r}")
        objective = cls(**table)
        match = _FIGURE.fullmatch(objective.figure)
        if "reduce" in table and match is not None and match[2] is not None:
            raise TuningError(f"[[objective]] {objective.figure!r}: reduce applies to a whole "
                              "vector figure, not to one of its entries; drop reduce, or the "
                              f"index ([{match[2]}])")
        return objective

    def value(self, figures: Figures) -> float:
        """This objective's value in one run's figures; a figure that is None (e.g. no
        contact) counts as the worst value (inf).

        Raises
        ------
        TuningError
            If the figures have no such figure or entry.
        """
        match = _FIGURE.fullmatch(self.figure)
        assert match is not None
        name, index = match[1], match[2]
        if name not in figures.names():
            known = [k for k in figures.names() if _numeric(getattr(figures, k))]
            raise TuningError(f"objective {self.figure!r} is not a figure of metrics.summary "
                              f"for this scenario; figures: {', '.join(sorted(known))}")
        value = getattr(figures, name)
        if value is None:
            return math.inf if self.direction == "minimize" else -math.inf
        if not _numeric(value):
            raise TuningError(f"objective {self.figure!r} is not a number or a vector of numbers")
        if index is not None:
            if not isinstance(value, np.ndarray) or int(index) >= len(value):
                raise TuningError(f"objective {self.figure!r}: {name} has no entry {index}")
            return float(value[int(index)])
        if isinstance(value, np.ndarray):
            entries = value.astype(float)
            if np.all(np.isnan(entries)):
                return math.nan
            return float(REDUCTIONS[self.reduce](entries))
        return float(value)

    def aggregate(self, values: Sequence[float], quantile: float) -> float:
        """The trial's value from its runs' ``values``: their ``quantile`` towards the bad side,
        the value of a run (NumPy's ``inverted_cdf``): 1 is the worst run, 0.8 of 5 runs the
        second worst."""
        sign = 1.0 if self.direction == "minimize" else -1.0
        badness = sign * np.asarray(values, dtype=float)
        return float(sign * np.quantile(badness, quantile, method="inverted_cdf"))


@dataclass(frozen=True)
class Constraints:
    """The constraints of a study (see the module docstring).

    Parameters
    ----------
    effort_limits : commanded torques within the effort limits.
    theorem6_negative_time : longest time, s, either Theorem 6 margin may be negative on any
        axis (None: not constrained).
    intended_faces : each obstacle with an intended face touched on it, and on no other face.
    contact_force : the tolerance tol ≥ 0 of the force after the impact: on each obstacle its
        mean within (1 ± tol) times the base law's target mean, its peak at most (1 + tol)
        times the target peak (None: not constrained).
    """

    effort_limits: bool = False
    theorem6_negative_time: float | None = None
    intended_faces: bool = False
    contact_force: float | None = None

    def __post_init__(self) -> None:
        for flag in ("effort_limits", "intended_faces"):
            if not isinstance(getattr(self, flag), bool):
                raise TuningError(f"[constraints] {flag} must be true or false, got "
                                  f"{getattr(self, flag)!r}")
        bound = self.theorem6_negative_time
        if bound is not None and not _non_negative(bound):
            raise TuningError(f"[constraints] theorem6_negative_time = {bound!r} can never hold: "
                              "give a time >= 0 s (0: margins never negative)")
        if self.contact_force is not None and not _non_negative(self.contact_force):
            raise TuningError(f"[constraints] contact_force = {self.contact_force!r:.80}: give "
                              "the tolerance as a number >= 0 (0.2: at most 1.2 x the target "
                              "force)")

    @classmethod
    def from_table(cls, table: Any) -> Constraints:
        known = {"effort_limits", "theorem6_negative_time", "intended_faces", "contact_force"}
        if not isinstance(table, Mapping) or set(table) - known:
            unknown = sorted(set(table) - known) if isinstance(table, Mapping) else table
            raise TuningError(f"[constraints]: unknown constraint(s) {unknown}; known: "
                              f"{sorted(known)}")
        return cls(**table)

    @property
    def names(self) -> tuple[str, ...]:
        """The constraints in force, in the order of their values."""
        return tuple(name for name, on in (
            ("effort_limits", self.effort_limits),
            ("theorem6_negative_time", self.theorem6_negative_time is not None),
            ("intended_faces", self.intended_faces),
            ("contact_force", self.contact_force is not None)) if on)

    def values(self, result: SimulationResult, figures: Figures,
               effort_limit: np.ndarray, target_stiffness: np.ndarray | None = None
               ) -> list[float]:
        """The constraint values of one run (feasible when ≤ 0), in the order of :attr:`names`;
        ``target_stiffness`` is the base law's K_F per task axis, N/m (for ``contact_force``).

        Raises
        ------
        TuningError
            If the run has no Theorem 6 margins (a controller without c_1, M_d and a logged
            c_2) and they are constrained.
        """
        out = []
        if self.effort_limits:
            limited = effort_limit > 0
            peak = np.max(np.abs(result.tau), axis=0) if len(result) else np.zeros_like(
                effort_limit)
            out.append(float(np.max(peak[limited] / effort_limit[limited])) - 1.0)
        if self.theorem6_negative_time is not None:
            if figures.theorem6_time_negative_i is None \
                    or figures.theorem6_time_negative_ii is None:
                raise TuningError("constraint theorem6_negative_time is impossible here: this "
                                  "controller has no Theorem 6 margins (it needs ABSMC-PID's "
                                  "c_1, M_d and c_2); remove it from [constraints]")
            negative = np.maximum(figures.theorem6_time_negative_i,
                                  figures.theorem6_time_negative_ii)
            out.append(float(np.max(negative)) - float(self.theorem6_negative_time))
        if self.intended_faces:
            out.append(float(sum(e.intended_face is not None and (
                e.first_contact_time is None or not e.on_intended_face)
                for e in figures.impacts.values())))
        if self.contact_force is not None:
            out.append(self._force_excess(result, figures, target_stiffness))
        return out

    def _force_excess(self, result: SimulationResult, figures: Figures,
                      target_stiffness: np.ndarray | None) -> float:
        """The contact-force constraint's value, N (see the module docstring); 0 where no
        obstacle is touched after its impact window (the faces constraint judges that)."""
        if target_stiffness is None:
            raise TuningError("constraint contact_force needs the base law's target stiffness")
        tol = float(self.contact_force or 0.0)
        excess = [value for e in metrics.contact_force(result, figures.impact_window,
                                                       target_stiffness).values()
                  if e.mean is not None and e.peak is not None for value in (
                      e.mean - (1 + tol) * (e.target_mean or 0.0),
                      e.peak - (1 + tol) * (e.target_peak or 0.0),
                      (1 - tol) * (e.target_mean or 0.0) - e.mean)]
        return max(excess, default=0.0)
