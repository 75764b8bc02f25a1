"""`SimulationResult`: the time series of a closed-loop run, for any controller and any task,
and its NPZ file format."""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..model.errors import ParameterError, ResultFileError
from ..model.interfaces import FloatArray

__all__ = ["SimulationResult", "FORMAT", "FORMAT_VERSION", "atomic_write", "writable_folder"]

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

    @property
    def sample_period(self) -> float:
        """Sample period of the series, s."""
        return float(self.metadata.get("control_dt", self.t[1] - self.t[0]))

    @property
    def task_axes(self) -> tuple[str, ...]:
        """Labels of the task axes (``x, y, z``; ``x, y, z, rx, ry, rz``; ``q1, q2, ...``)."""
        axes = self.metadata.get("task_axes")
        if axes is None:
            return tuple(str(i) for i in range(self.task_position.shape[1]))
        return tuple(axes)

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
        ResultFileError
            If the file is not an NPZ result of this format version, or a series is missing,
            of the wrong type or of the wrong length; the message says which.
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no simulation result at {path}")
        with path.open("rb") as handle:
            magic = handle.read(4)
        if magic != b"PK\x03\x04":
            kind = "an empty file" if not magic else "not an NPZ (zip) file"
            raise ResultFileError(f"{path} is not a hybrid-impedance result ({kind}); give a "
                                  ".npz written by 'run'")
        try:
            npz = np.load(path, allow_pickle=False)
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as err:
            raise ResultFileError(f"{path} is not a hybrid-impedance result (not a readable "
                                  f"NPZ file: {err}); give a .npz written by 'run'") from None
        if not isinstance(npz, np.lib.npyio.NpzFile):
            raise ResultFileError(f"{path} is a single NumPy array, not a hybrid-impedance "
                                  "result; give a .npz written by 'run'")
        with npz:
            try:
                metadata = json.loads(str(npz["metadata"])) if "metadata" in npz else None
                arrays = {name: npz[name] for name in npz.files if name != "metadata"}
            except (ValueError, OSError, zipfile.BadZipFile, EOFError) as err:
                raise ResultFileError(f"{path} is damaged ({err}); write it again with "
                                      "'run'") from None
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
        length = len(arrays["t"]) if np.ndim(arrays["t"]) == 1 else -1
        for name, a in arrays.items():
            kind = "i" if name == "contact_face" else "f"
            if a.dtype.kind not in (kind, "i" if kind == "f" else kind) or (
                    a.ndim != (1 if name == "t" else 2)) or len(a) != length:
                raise ResultFileError(f"{path}: series {name!r} has dtype {a.dtype} and shape "
                                      f"{a.shape}; expected {length} numeric samples")
        diagnostics = {n[len(_DIAGNOSTIC):]: a for n, a in arrays.items()
                       if n.startswith(_DIAGNOSTIC)}
        metadata = {k: v for k, v in metadata.items() if k not in ("format", "format_version")}
        return cls(**{n: arrays[n] for n in _SERIES}, diagnostics=diagnostics,
                   metadata=metadata)


_SERIES = tuple(f.name for f in fields(SimulationResult)
                if f.name not in ("metadata", "diagnostics"))


def writable_folder(folder: str | Path, flag: str = "--out") -> Path:
    """Create ``folder`` if needed and check that files can be written into it, before any
    work starts: a folder that is a file, or one that cannot be written, is a
    :class:`~hybrid_impedance.model.errors.ParameterError` naming it and the fix."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ParameterError(f"{flag} {folder} is a file, not a folder; give a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as err:
        raise ParameterError(f"cannot write into {flag} {folder} ({err.strerror or err}); "
                             "choose a folder you can write to") from None
    return folder


def _umask() -> int:
    """The process's file-mode creation mask (read by setting it and setting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class atomic_write:  # noqa: N801 (used like open())
    """``with atomic_write(path) as handle:`` writes a binary file under a temporary name in
    the same folder and moves it onto ``path`` only when the block succeeds. The file gets the
    mode ``open()`` would give it (0666 less the umask: 0644 under the usual 022), not the
    0600 of a temporary file."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)

    def __enter__(self):
        fd, name = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".part",
                                    dir=self.path.parent)
        self._name = name
        self._handle = os.fdopen(fd, "wb")
        return self._handle

    def __exit__(self, kind, value, traceback) -> None:
        self._handle.close()
        if kind is None:
            os.chmod(self._name, 0o666 & ~_umask())
            os.replace(self._name, self.path)
        else:
            os.unlink(self._name)


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"cannot serialise {type(obj).__name__}")
