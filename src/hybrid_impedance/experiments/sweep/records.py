"""Run records: scenario hashes, flattened metrics, the checkpoint file and the tidy table.

A *record* is what one run returns (:func:`~hybrid_impedance.experiments.sweep.runner.evaluate`):
``status`` (``"ok"``, ``"diverged"`` or ``"error"``), ``error`` (the message, or None),
``diverged_at`` (s, diverged runs only), ``wall_time`` (s) and, for ``"ok"`` runs, the
docs/method.md §8 figures of :func:`~hybrid_impedance.analysis.metrics.summary` flattened into
scalars (``peak_force_z``,
``torque_rms_j2``, ...), the final joint positions ``final_q_j1...`` (rad) and, per obstacle,
the faces touched (``contact_faces_surface = "+z"``, names of
:data:`~hybrid_impedance.plant.contact.FACE_NAMES`).

Every record names the ``engine`` that ran it (``"python"``, ``"compiled"``, ...; for
``engine="auto"`` the one auto chose): a run is reused only by a sweep on the same engine, so the
resume key is the scenario hash and the engine. Its ``engine_path`` says how the compiled engine
ran the controller (``"compiled law"`` in C++, ``"python law"`` a law written in Python on the
C++ loop), null on the other engines and for a run that raised an error; a record without
it (of an earlier version) is run again, as one without its engine is.

The checkpoint ``runs.jsonl`` has one JSON line per run: its record with the ``scenario_hash``
and the full ``scenario``. Each line is appended whole (:func:`append_run`); on reading
(:func:`load_checkpoint`) only lines that are such records (:func:`record_problem`: the fields,
and an ``"ok"`` record's required figures finite and in range) are trusted. The others are
reported by line number once: they are moved to ``runs.rejected.jsonl`` (kept, never trusted)
and the checkpoint is rewritten without them; a last line torn by a crash is moved there too.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import pandas as pd

from ...analysis import metrics
from ...model.files import atomic_write, open_regular, write_all
from ..compiled import COMPILED_LAW, PYTHON_LAW
from ..scenario import Scenario

__all__ = ["AXES", "FINISHED", "RECORD_FIELDS", "REJECTED", "STATUSES", "Checkpoint", "Rejected",
           "append_run", "flatten", "load_checkpoint", "record_problem", "scenario_hash",
           "write_table"]

REJECTED = "runs.rejected.jsonl"
"""File next to the checkpoint that receives its rejected lines (see the module docstring)."""

FINISHED = frozenset({"ok", "diverged"})
"""Statuses a resumed sweep does not run again (an ``"error"`` run is retried)."""

AXES: Mapping[str, str] = MappingProxyType({**metrics.AXES, "final_q": "joint"})
"""What each list of a record is per: the :class:`~hybrid_impedance.analysis.metrics.Figures`
vectors as ``metrics.AXES`` declares them, and ``final_q`` (rad) per joint. Its columns are
``_j1``, ``_j2``, ... per joint, the run's task axes per task axis, ``_x``, ``_y``, ``_z`` per
force axis."""


def _canonical(value: Any) -> Any:
    """Integral floats as ints, so that 1 and 1.0 give the same hash."""
    if isinstance(value, dict):
        return {key: _canonical(v) for key, v in value.items()}
    if isinstance(value, list):
        return [_canonical(v) for v in value]
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _hash(data: dict[str, Any]) -> str:
    text = json.dumps(_canonical(data), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def scenario_hash(scenario: Scenario) -> str:
    """sha256 (hex) of the canonical JSON of ``scenario.to_dict()`` (sorted keys, no spaces,
    integral floats written as integers)."""
    return _hash(scenario.to_dict())


def flatten(figures: Mapping[str, Any],
            task_axes: Sequence[str] = ("x", "y", "z")) -> dict[str, Any]:
    """Lists of per-axis or per-joint figures as one scalar column each, and tables of
    figures (such as ``impacts``) as one column per entry, ``impacts_surface_impact_speed``;
    None (a figure that is not defined for the run) as NaN. Each list is labelled by what its
    entries are per (:data:`AXES`): the run's ``task_axes`` (``x``, ..., ``rz`` or ``q1``,
    ...), ``j1``, ... per joint, ``x``, ``y``, ``z`` per force axis.

    Raises
    ------
    ValueError
        For a list :data:`AXES` does not declare (its labels would be guessed)."""
    out: dict[str, Any] = {}
    for key, value in figures.items():
        if isinstance(value, Mapping):            # e.g. impacts: obstacle → figures
            out.update({f"{key}_{name}": v for name, v in flatten(value, task_axes).items()})
            continue
        if not isinstance(value, list):
            out[key] = math.nan if value is None else value
            continue
        per = AXES.get(key)
        if per is None:
            raise ValueError(f"{key!r} is a list whose entries no axis names: declare it "
                             "per joint, task axis or force axis (metrics.AXES)")
        labels = ([f"j{i + 1}" for i in range(len(value))] if per == "joint"
                  else list(task_axes) if per == "task axis" else list("xyz"))
        out.update({f"{key}_{label}": math.nan if v is None else v
                    for label, v in zip(labels, value, strict=True)})
    return out


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


STATUSES: dict[str, tuple[str, ...]] = {
    "ok": ("peak_impact_force_z", "peak_force_z", "torque_rms_j1", "final_q_j1", "duration"),
    "diverged": ("diverged_at",),
    "error": (),
}
"""Statuses of a record and the figures (finite numbers) a record of each always has."""

_NON_NEGATIVE = frozenset({"peak_impact_force_z", "peak_force_z", "torque_rms_j1", "diverged_at"})
"""Required figures that cannot be negative (N, N·m, s)."""

_HEX64 = re.compile(r"[0-9a-f]{64}")

_ENGINE_PATHS = frozenset({COMPILED_LAW, PYTHON_LAW})
"""How the compiled engine ran a controller (``RunInfo.engine_path``)."""

RECORD_FIELDS: dict[str, tuple[str, Callable[[Any], bool]]] = {
    "scenario_hash": ("64 hex digits",
                      lambda v: isinstance(v, str) and _HEX64.fullmatch(v) is not None),
    "scenario": ("a table", lambda v: isinstance(v, dict)),
    "status": ("one of ok, diverged, error", lambda v: isinstance(v, str) and v in STATUSES),
    "error": ("a string or null", lambda v: v is None or isinstance(v, str)),
    "wall_time": ("a number", _is_number),
    "engine": ("an engine name", lambda v: isinstance(v, str) and v.isidentifier()),
    "engine_path": ("null, 'compiled law' or 'python law'",
                    lambda v: v is None or (isinstance(v, str) and v in _ENGINE_PATHS)),
}
"""Fields of every checkpoint entry: name → (what it must be, test)."""


def record_problem(entry: Any) -> str | None:
    """Why a decoded checkpoint line is not a run :func:`append_run` wrote, or None if it is:
    the fields of :data:`RECORD_FIELDS`, the figures of its status (:data:`STATUSES`), and a
    ``scenario_hash`` that is the hash of its ``scenario``."""
    if not isinstance(entry, dict):
        return f"not a record but a JSON {type(entry).__name__}"
    missing = [name for name in RECORD_FIELDS if name not in entry]
    if missing:
        return f"not a record: no {', '.join(missing)}"
    for name, (kind, test) in RECORD_FIELDS.items():
        if not test(entry[name]):
            return f"{name} must be {kind}, got {entry[name]!r:.80}"
    figures = STATUSES[entry["status"]]
    absent = [name for name in figures if not _is_number(entry.get(name))]
    if absent:
        return f"status {entry['status']!r} without the figure(s) {', '.join(absent)}"
    if _hash(entry["scenario"]) != entry["scenario_hash"]:
        return "scenario_hash is not the hash of its scenario"
    for name in figures:
        value = entry[name]
        if not math.isfinite(value) or (name in _NON_NEGATIVE and value < 0):
            kind = "finite and >= 0" if name in _NON_NEGATIVE else "finite"
            return f"status {entry['status']!r} with {name} = {value!r}; it must be {kind}"
    if "duration" in figures:
        return _duration_problem(entry["duration"], entry["scenario"])
    return None


def _duration_problem(duration: float, scenario: dict[str, Any]) -> str | None:
    """Why an ok record's simulated ``duration`` (s) cannot be its scenario's, or None."""
    simulation = scenario.get("simulation")
    planned = simulation.get("duration") if isinstance(simulation, dict) else None
    if not isinstance(planned, (int, float)) or isinstance(planned, bool):
        return "its scenario has no simulation.duration to check the record's duration against"
    if not 0 < duration <= planned * (1 + 1e-9):
        return (f"status 'ok' with duration = {duration!r} s, not in (0, {planned!r}] s, its "
                "scenario's simulation.duration")
    return None


@dataclass(frozen=True)
class Rejected:
    """A checkpoint line that is not trusted: its number (from 1) and why."""

    line: int
    reason: str

    def __str__(self) -> str:
        return f"line {self.line}: {self.reason}"


@dataclass(frozen=True)
class Checkpoint:
    """The runs of a checkpoint file.

    Attributes
    ----------
    runs : valid records by (scenario hash, engine) (the last one wins), without the hash.
    rejected : the lines not trusted, in order (their points are run again).
    """

    runs: dict[tuple[str, str], dict]
    rejected: tuple[Rejected, ...]


def _entry(raw: bytes) -> dict[str, Any] | str:
    """The record on a checkpoint line, or why it is not one."""
    if not raw.strip():
        return "an empty line"
    try:
        entry = json.loads(raw)
    except json.JSONDecodeError as err:
        return f"not JSON ({err.msg}, character {err.pos})"
    except (UnicodeDecodeError, RecursionError) as err:     # not UTF-8, nested too deep
        return f"not JSON ({type(err).__name__})"
    return record_problem(entry) or entry


def load_checkpoint(path: Path) -> Checkpoint:
    """Read a checkpoint file, validating every line (:func:`record_problem`). Lines that are
    not records, and a torn last line (a write interrupted by a crash: no final newline), are
    appended to :data:`REJECTED` next to it and the checkpoint is rewritten without them
    (atomically), so each is reported once and the next :func:`append_run` starts a line of its
    own. Empty if the file does not exist. Call it only while holding the folder's lock
    (:func:`~hybrid_impedance.experiments.sweep.lock.hold_folder`).

    Raises
    ------
    UnsafeFileError
        If the checkpoint or :data:`REJECTED` is a symbolic link or not a regular file.
    """
    runs: dict[tuple[str, str], dict] = {}
    rejected: list[Rejected] = []
    if not os.path.lexists(path):
        return Checkpoint(runs, ())
    kept: list[bytes] = []
    dropped: list[bytes] = []
    fd = open_regular(path, os.O_RDONLY, "the sweep's checkpoint")
    with os.fdopen(fd, "rb") as stream:
        for number, raw in enumerate(stream, 1):
            if not raw.endswith(b"\n"):
                rejected.append(Rejected(number, "cut short by an interrupted write; moved to "
                                                 f"{REJECTED}"))
                dropped.append(raw + b"\n")
                break
            entry = _entry(raw)
            if isinstance(entry, str):
                rejected.append(Rejected(number, entry))
                dropped.append(raw)
            else:
                kept.append(raw)
                runs[entry.pop("scenario_hash"), entry["engine"]] = entry
    if dropped:
        _append(path.with_name(REJECTED), b"".join(dropped), "the sweep's rejected lines")
        with atomic_write(path) as handle:
            handle.write(b"".join(kept))
    return Checkpoint(runs, tuple(rejected))


def _append(path: Path, data: bytes, what: str) -> None:
    """Append ``data`` to ``path`` in one ``write`` (``O_APPEND``), then ``fsync``."""
    fd = open_regular(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, what)
    try:
        write_all(fd, data)
        os.fsync(fd)
    finally:
        os.close(fd)


def append_run(path: Path, key: str, scenario: Scenario, record: Mapping[str, Any]) -> None:
    """Append one run (hash, full scenario, record) to the checkpoint file as one JSON line, in
    one ``write`` to a file opened with ``O_APPEND`` (unbuffered: nothing left to flush), then
    ``fsync``: once this returns the run survives a crash, and a crash during it leaves at most
    a torn last line, which :func:`load_checkpoint` removes."""
    entry = {"scenario_hash": key, "scenario": scenario.to_dict(), **record}
    _append(path, (json.dumps(entry) + "\n").encode(), "the sweep's checkpoint")


def write_table(table: pd.DataFrame, folder: Path) -> tuple[Path, Path]:
    """Write ``results.csv`` and ``results.parquet`` into ``folder``; returns their paths."""
    csv, parquet = folder / "results.csv", folder / "results.parquet"
    with atomic_write(csv) as handle:
        table.to_csv(handle, index=False)
    with atomic_write(parquet) as handle:
        table.to_parquet(handle, index=False)
    return csv, parquet
