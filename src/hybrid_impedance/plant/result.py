"""`SimulationResult`: the time series of a closed-loop run, for any controller and any task,
and its NPZ file format."""

from __future__ import annotations

import json
import math
import zipfile
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from numpy.typing import NDArray

from ..model.errors import ParameterError, ResourceLimitError, ResultFileError, one_line
from ..model.files import RESULT, MiB, atomic_write, open_input
from ..model.interfaces import FloatArray
from ..model.serialization import from_dict
from .contact import FACE_NAMES, BoxObstacle
from .run_info import RunInfo

__all__ = ["SimulationResult", "FORMAT", "FORMAT_VERSION", "atomic_write"]

FORMAT = "hybrid-impedance result"
FORMAT_VERSION = 2
"""Version of the NPZ layout: 2 is the controller-agnostic one (task series and named
diagnostics); files of version 1 (``x_d``, ``s``, ``k_hat``, ... as fixed fields) are refused
with a message."""

_DIAGNOSTIC = "diagnostics."


@dataclass(frozen=True)
class SimulationResult:
    """Time series of a run, sampled at the control instants (arrays of shape (T, ·)).

    Attributes
    ----------
    t : (T,) time, s.
    q, v : (T, nq) true joint positions (rad) and (T, n) velocities (rad/s).
    q_measured, v_measured : what the controller saw.
    x : (T, 3) the plant's end-effector point, world frame, m.
    force : (T, 3) true interaction force F_e on the environment, N.
    tau : (T, n) joint torque command, N·m.
    tau_applied : (T, n) torque the actuators applied (the command clipped at the effort
        limits when the simulator enforces them), N·m.
    task_position : (T, p) the task's coordinates at the true state (m for positions, rad for a
        rotation vector or a joint).
    task_reference : (T, p) the task reference x_d, same units.
    task_error : (T, p) the task error in the task's coordinates (log3(R R_dᵀ) for orientation
        axes), same units.
    force_command : (T, p) task force F_c the controller computed (N, N·m).
    contact_face : (T, n_obstacles) face index in contact per obstacle, −1 for none.
    diagnostics : the controller's named diagnostics, each (T, ·) (ABSMC-PID: s, k_hat, c2,
        c2_rate, damping_d, stiffness_d).
    metadata : the scenario and run information (JSON-serialisable); ``task_axes`` names the
        p task axes.
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray
    q_measured: FloatArray
    v_measured: FloatArray
    x: FloatArray
    force: FloatArray
    tau: FloatArray
    tau_applied: FloatArray
    task_position: FloatArray
    task_reference: FloatArray
    task_error: FloatArray
    force_command: FloatArray
    contact_face: NDArray[np.int8]
    diagnostics: dict[str, FloatArray] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)

    @cached_property
    def info(self) -> RunInfo:
        """The run information of :attr:`metadata` as a typed record (read once)."""
        return RunInfo.from_metadata(self.metadata)

    @property
    def sample_period(self) -> float:
        """Sample period of the series, s."""
        period = self.info.control_dt
        return float(self.t[1] - self.t[0]) if period is None else period

    @property
    def task_axes(self) -> tuple[str, ...]:
        """Labels of the task axes (``x, y, z``; ``x, y, z, rx, ry, rz``; ``q1, q2, ...``)."""
        axes = self.info.task_axes
        if axes is None:
            return tuple(str(i) for i in range(self.task_position.shape[1]))
        return axes

    @property
    def ee_reference(self) -> FloatArray | None:
        """(T, 3) the desired end-effector point where the task has one (its first three axes
        are x, y, z), else None (a joint task)."""
        return self.task_reference[:, :3] if self.task_axes[:3] == ("x", "y", "z") else None

    def __len__(self) -> int:
        return len(self.t)

    def save(self, path: str | Path) -> Path:
        """Write the arrays to ``path`` (NPZ, compressed, metadata embedded as JSON) and the
        metadata alone to the same name with a ``.json`` suffix; each file is written under a
        temporary name and moved into place, so none is ever left half-written. Returns the
        NPZ path."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        metadata = {**self.metadata, "format": FORMAT, "format_version": FORMAT_VERSION}
        text = json.dumps(metadata, indent=2, default=_json_default)
        arrays = {name: getattr(self, name) for name in _SERIES}
        arrays.update({_DIAGNOSTIC + name: a for name, a in self.diagnostics.items()})
        with atomic_write(path) as handle:
            np.savez_compressed(handle, metadata=np.array(text), **arrays)
        with atomic_write(path.with_suffix(".json")) as handle:
            handle.write((text + "\n").encode())
        return path

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """Read a result written by :meth:`save`.

        Raises
        ------
        FileNotFoundError
            If there is no file at ``path``.
        UnsafeFileError, ResourceLimitError
            If ``path`` is not a regular file, or it is (or unpacks to) more than
            :data:`~hybrid_impedance.model.files.RESULT`'s limit (4 GiB), before reading it.
        ResultFileError
            If the file is not an NPZ result of this format version, or a series is missing,
            of the wrong type or of the wrong length; the message says which.
        """
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"no simulation result at {path}")
        with open_input(path, RESULT) as handle:
            magic = handle.read(4)
            if magic != b"PK\x03\x04":
                kind = "an empty file" if not magic else "not an NPZ (zip) file"
                raise ResultFileError(f"{path} is not a hybrid-impedance result ({kind}); "
                                      "give a .npz written by 'run'")
            handle.seek(0)
            metadata, arrays = _read_npz(path, handle)
        return cls._from_arrays(path, metadata, arrays)

    @classmethod
    def _from_arrays(cls, path: Path, metadata: Any, arrays: dict) -> SimulationResult:
        if not isinstance(metadata, dict) or metadata.get("format") != FORMAT:
            old = isinstance(metadata, dict) and "x_d" in arrays
            raise ResultFileError(
                f"{path} was written by an earlier hybrid-impedance (result format 1, with "
                "fixed ABSMC-PID fields); re-run its scenario to write it again" if old else
                f"{path} is not a hybrid-impedance result (no result metadata)")
        version = metadata.get("format_version")
        if version != FORMAT_VERSION:
            raise ResultFileError(f"{path} has result format {version!r}; this version reads "
                                  f"format {FORMAT_VERSION}: re-run its scenario")
        missing = [n for n in _SERIES if n not in arrays]
        if missing:
            raise ResultFileError(f"{path} is not a complete result: missing {missing}")
        _check_series(path, arrays)
        metadata = {k: v for k, v in metadata.items() if k not in ("format", "format_version")}
        _check_metadata(path, metadata, arrays)
        diagnostics = {n[len(_DIAGNOSTIC):]: a for n, a in arrays.items()
                       if n.startswith(_DIAGNOSTIC)}
        return cls(**{n: arrays[n] for n in _SERIES}, diagnostics=diagnostics,
                   metadata=metadata)


def _read_npz(path: Path, handle: BinaryIO) -> tuple[Any, dict[str, np.ndarray]]:
    """The metadata (JSON data) and the arrays of the NPZ file open as ``handle``, refusing one
    whose arrays would unpack to more than :data:`~hybrid_impedance.model.files.RESULT`'s
    limit before unpacking them."""
    try:
        npz = np.load(handle, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as err:
        raise ResultFileError(f"{path} is not a hybrid-impedance result (not a readable "
                              f"NPZ file: {one_line(err)}); give a .npz written by 'run'"
                              ) from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise ResultFileError(f"{path} is a single NumPy array, not a hybrid-impedance "
                              "result; give a .npz written by 'run'")
    with npz:
        members = npz.zip.infolist() if npz.zip is not None else []
        unpacked = sum(int(info.file_size) for info in members)
        if unpacked > RESULT.limit:
            raise ResourceLimitError(f"{path} unpacks to {unpacked / MiB:.1f} MiB; "
                                     f"{RESULT.what} is read up to {RESULT.limit / MiB:g} "
                                     f"MiB: {RESULT.fix}")
        try:
            metadata = json.loads(str(npz["metadata"])) if "metadata" in npz else None
            arrays = {name: npz[name] for name in npz.files if name != "metadata"}
        except (ValueError, OSError, zipfile.BadZipFile, EOFError, RecursionError) as err:
            raise ResultFileError(f"{path} is damaged ({one_line(err)}); write it again with "
                                  "'run'") from None
    return metadata, arrays


_SERIES = tuple(f.name for f in fields(SimulationResult)
                if f.name not in ("metadata", "diagnostics"))

_WIDTHS = {"q": "nq", "q_measured": "nq", "v": "n", "v_measured": "n", "tau": "n",
           "tau_applied": "n", "x": 3, "force": 3, "task_position": "p", "task_reference": "p",
           "task_error": "p", "force_command": "p", "contact_face": "obstacles"}
"""Columns of each series: a number, or the name of a size all series so named share."""

_AGAIN = "write it again with 'run' (or re-run its scenario)"


def _check_series(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Every series real numbers, finite, of one length ≥ 1, with consistent widths, every
    contact face one of :data:`~hybrid_impedance.plant.contact.FACE_NAMES` or -1, and t
    strictly increasing; a :class:`ResultFileError` naming the series otherwise."""
    t = arrays["t"]
    if t.dtype.kind not in "fiu" or t.ndim != 1:
        raise ResultFileError(f"{path}: series 't' has dtype {t.dtype} and shape {t.shape}; "
                              f"expected one real time per sample; {_AGAIN}")
    if len(t) == 0:
        raise ResultFileError(f"{path} has zero samples: nothing to show or measure; {_AGAIN}")
    sizes: dict[str, int] = {}
    for name, a in arrays.items():
        kind = "iu" if name == "contact_face" else "fiu"
        if name == "t":
            continue
        if a.dtype.kind not in kind or a.ndim != 2 or len(a) != len(t):
            raise ResultFileError(f"{path}: series {name!r} has dtype {a.dtype} and shape "
                                  f"{a.shape}; expected {len(t)} rows of real numbers; "
                                  f"{_AGAIN}")
        width = _WIDTHS.get(name)
        if isinstance(width, int) and a.shape[1] != width:
            raise ResultFileError(f"{path}: series {name!r} has {a.shape[1]} columns, not "
                                  f"{width}; {_AGAIN}")
        if isinstance(width, str) and sizes.setdefault(width, a.shape[1]) != a.shape[1]:
            others = [n for n, w in _WIDTHS.items() if w == width and n in arrays]
            raise ResultFileError(f"{path}: series {name!r} has {a.shape[1]} columns but "
                                  f"{others[0]!r} has {sizes[width]}; {_AGAIN}")
    faces = arrays.get("contact_face")
    if faces is not None and faces.size and not np.all((faces >= -1) & (faces < len(FACE_NAMES))):
        row, column = (int(i[0]) for i in np.nonzero((faces < -1) | (faces >= len(FACE_NAMES))))
        raise ResultFileError(f"{path}: series 'contact_face' is {faces[row, column]} at sample "
                              f"{row} (obstacle {column}); a face is -1 (none) or 0 to "
                              f"{len(FACE_NAMES) - 1} ({', '.join(FACE_NAMES)}); {_AGAIN}")
    for name, a in arrays.items():
        if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            row = int(np.flatnonzero(~np.isfinite(a).reshape(len(a), -1).all(axis=1))[0])
            raise ResultFileError(f"{path}: series {name!r} is not finite at sample {row} "
                                  f"(t = {t[row]:g} s); {_AGAIN}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise ResultFileError(f"{path}: time t does not increase at sample {k + 1} ({t[k]:g} "
                              f"s, then {t[k + 1]:g} s); {_AGAIN}")


def _number(value: Any) -> bool:
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def _numbers(value: Any) -> bool:
    """A finite number, or a list (of lists) of them."""
    if isinstance(value, list):
        return all(_numbers(v) for v in value)
    return _number(value)


def _diagonal_of(value: Any, p: int) -> bool:
    """``value`` (finite numbers) is a diagonal gain of a p-axis task: a number, p numbers or
    a p × p matrix, as the metrics broadcast it against the (T, p) diagnostics."""
    if not isinstance(value, list):
        return True
    rows = [isinstance(row, list) and len(row) == p for row in value]
    return len(value) == p and (all(rows) or not any(isinstance(row, list) for row in value))


def _check_metadata(path: Path, metadata: dict[str, Any], arrays: dict[str, np.ndarray]
                    ) -> None:
    """What replay and metrics read of the metadata: the scenario's robot, frame, locked joints
    and obstacles, the controller's gains that the metrics use, the control period (matching
    the time series), the physics step, the obstacle names and the task axes."""
    def bad(what: str) -> ResultFileError:
        return ResultFileError(f"{path}: {what}; {_AGAIN}")

    scenario = metadata.get("scenario")
    if scenario is None:
        raise bad("no scenario in its metadata (the robot and the obstacles)")
    if not isinstance(scenario, dict):
        raise bad(f"its scenario is a {type(scenario).__name__}, not a table")
    robot = scenario.get("robot")
    if not isinstance(robot, str) or not robot:
        raise bad(f"its scenario has no robot (got {robot!r:.60})")
    if not (scenario.get("ee_frame") is None or isinstance(scenario["ee_frame"], str)):
        raise bad(f"its scenario's ee_frame is {scenario['ee_frame']!r:.60}, not a name")
    locked = scenario.get("locked_joints", "auto")
    if locked != "auto" and not (isinstance(locked, list)
                                 and all(isinstance(j, str) for j in locked)):
        raise bad(f"its scenario's locked_joints is {locked!r:.60}, not 'auto' or joint names")
    described = scenario.get("obstacles", [])
    if not isinstance(described, list):
        raise bad(f"its scenario's obstacles is a {type(described).__name__}, not a list")
    for i, data in enumerate(described):
        try:
            from_dict(BoxObstacle, data, f"scenario.obstacles[{i}]")
        except ParameterError as err:
            raise bad(str(err)) from None
    controller = scenario.get("controller", {})
    if not isinstance(controller, dict):
        raise bad(f"its scenario's controller is a {type(controller).__name__}, not a table")
    p = arrays["task_position"].shape[1]
    for name in ("c1", "impedance_inertia"):
        if name in controller and not _numbers(controller[name]):
            raise bad(f"its controller's {name} is {controller[name]!r:.60}, not finite "
                      "numbers")
        if name in controller and not _diagonal_of(controller[name], p):
            raise bad(f"its controller's {name} is {controller[name]!r:.60}, not a number, "
                      f"{p} numbers or a {p}x{p} diagonal matrix (the task has {p} axes)")
    t = arrays["t"]
    for name in ("control_dt", "physics_dt"):
        value = metadata.get(name)
        if name == "control_dt" and value is None:
            raise bad("no control_dt (the sample period) in its metadata")
        if value is not None and not (_number(value) and value > 0):
            raise bad(f"{name} = {value!r:.60} in its metadata; it must be a number of "
                      "seconds > 0")
    period = metadata["control_dt"]
    if len(t) > 1 and not math.isclose(t[1] - t[0], period, rel_tol=1e-6):
        raise bad(f"control_dt = {period!r} s in its metadata but its samples are "
                  f"{t[1] - t[0]:g} s apart")
    faces = arrays["contact_face"].shape[1]
    names = metadata.get("obstacles", [d.get("name") for d in described])
    if not (isinstance(names, list) and all(isinstance(n, str) for n in names)):
        raise bad(f"its obstacles are {names!r:.60}, not names")
    for count, what in ((len(names), "obstacle names"), (len(described), "obstacles")):
        if count != faces:
            raise bad(f"{count} {what} in its metadata but contact_face has {faces} columns")
    axes = metadata.get("task_axes")
    if axes is not None and not (isinstance(axes, list) and len(axes) == p
                                 and all(isinstance(a, str) for a in axes)):
        raise bad(f"task_axes = {axes!r:.60} in its metadata; expected {p} axis names")
    try:
        RunInfo.from_metadata(metadata)          # every entry it reads, by its declared type
    except ParameterError as err:
        raise bad(str(err)) from None


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"cannot serialise {type(obj).__name__}")
