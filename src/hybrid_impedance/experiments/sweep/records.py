"""Run records: scenario hashes, flattened metrics, the checkpoint file and the tidy table.

A *record* is what one run returns (:func:`~hybrid_impedance.sweep.runner.evaluate`):
``status`` (``"ok"``, ``"diverged"`` or ``"error"``), ``error`` (the message, or None),
``diverged_at`` (s, diverged runs only), ``wall_time`` (s) and, for ``"ok"`` runs, the SPEC §8
figures of :func:`hybrid_impedance.metrics.summary` flattened into scalars (``peak_force_z``,
``torque_rms_j2``, ...), the final joint positions ``final_q_j1...`` (rad) and, per obstacle,
the faces touched (``contact_faces_surface = "+z"``, names of
:data:`~hybrid_impedance.contact.FACE_NAMES`).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from ..scenario import Scenario

__all__ = ["FINISHED", "JOINT_FIGURES", "TASK_FIGURES", "append_run", "flatten", "read_runs",
           "scenario_hash",
           "write_table"]

FINISHED = frozenset({"ok", "diverged"})
"""Statuses a resumed sweep does not run again (an ``"error"`` run is retried)."""

JOINT_FIGURES = frozenset({"torque_norm", "torque_tv", "torque_rms", "torque_peak", "final_q"})
"""Figures given per joint (columns ``_j1``, ``_j2``, ...)."""

TASK_FIGURES = frozenset({"tracking_rms_free", "tracking_free_samples", "theorem6_min_margin_i",
                          "theorem6_min_margin_ii", "theorem6_fraction_ii_positive",
                          "theorem6_time_negative_i", "theorem6_time_negative_ii"})
"""Figures given per task axis (columns named after the run's task axes); other lists are per
force axis (``_x``, ``_y``, ``_z``)."""


def _canonical(value: Any) -> Any:
    """Integral floats as ints, so that 1 and 1.0 give the same hash."""
    if isinstance(value, dict):
        return {key: _canonical(v) for key, v in value.items()}
    if isinstance(value, list):
        return [_canonical(v) for v in value]
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def scenario_hash(scenario: Scenario) -> str:
    """sha256 (hex) of the canonical JSON of ``scenario.to_dict()`` (sorted keys, no spaces,
    integral floats written as integers)."""
    text = json.dumps(_canonical(scenario.to_dict()), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def flatten(figures: Mapping[str, Any],
            task_axes: Sequence[str] = ("x", "y", "z")) -> dict[str, Any]:
    """Lists of per-axis or per-joint figures as one scalar column each, and tables of
    figures (such as ``impacts``) as one column per entry, ``impacts_surface_impact_speed``;
    None (a figure that is not defined for the run) as NaN. Per-task-axis figures are labelled
    with the run's ``task_axes`` (``x``, ..., ``rz`` or ``q1``, ...), per-joint ones ``j1``,
    ..., and force figures ``x``, ``y``, ``z``."""
    out: dict[str, Any] = {}
    for key, value in figures.items():
        if isinstance(value, Mapping):            # e.g. impacts: obstacle → figures
            out.update({f"{key}_{name}": v for name, v in flatten(value, task_axes).items()})
            continue
        if not isinstance(value, list):
            out[key] = math.nan if value is None else value
            continue
        n = len(value)
        if key in JOINT_FIGURES:
            labels = [f"j{i + 1}" for i in range(n)]
        elif key in TASK_FIGURES:
            labels = list(task_axes)
        else:
            labels = list("xyz"[:n]) if n <= 3 else [str(i) for i in range(n)]
        out.update({f"{key}_{label}": math.nan if v is None else v
                    for label, v in zip(labels, value, strict=True)})
    return out


def read_runs(path: Path) -> dict[str, dict]:
    """Records of a checkpoint file by scenario hash (the last one wins; a line cut short by an
    interrupted write is ignored). Empty if the file does not exist."""
    runs: dict[str, dict] = {}
    if not path.is_file():
        return runs
    for line in path.read_text().splitlines():
        try:
            entry = json.loads(line)
        except json.JSONDecodeError:
            continue
        runs[entry.pop("scenario_hash")] = entry
    return runs


def append_run(path: Path, key: str, scenario: Scenario, record: Mapping[str, Any]) -> None:
    """Append one run (hash, full scenario, record) to the checkpoint file, as a JSON line."""
    entry = {"scenario_hash": key, "scenario": scenario.to_dict(), **record}
    with path.open("a") as stream:
        stream.write(json.dumps(entry) + "\n")


def write_table(table: pd.DataFrame, folder: Path) -> tuple[Path, Path]:
    """Write ``results.csv`` and ``results.parquet`` into ``folder``; returns their paths."""
    csv, parquet = folder / "results.csv", folder / "results.parquet"
    table.to_csv(csv, index=False)
    table.to_parquet(parquet, index=False)
    return csv, parquet
