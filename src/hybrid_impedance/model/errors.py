"""The one exception root of the toolkit and the error types every layer raises.

Every error the toolkit raises on purpose is a :class:`HybridImpedanceError`; its message names
the problem and the fix in one line. Types that were ``ValueError`` before the root existed stay
``ValueError`` too, so ``except ValueError`` keeps working.
"""

from __future__ import annotations

__all__ = ["HybridImpedanceError", "ParameterError", "RobotModelError", "UnknownFrameError",
           "URDFError", "ReferenceSpaceError", "ResultFileError", "ResourceLimitError",
           "UnsupportedError", "FolderInUseError", "UnsafeFileError", "ControllerError",
           "TuningError", "JointLimitWarning", "one_line"]


def one_line(text: object) -> str:
    """``text`` with its line breaks and runs of blanks as single spaces: for quoting another
    library's message (Pinocchio's, lxml's) in an error that must stay on one line."""
    return " ".join(str(text).split())


class HybridImpedanceError(Exception):
    """Root of every error the toolkit raises on purpose."""


class ParameterError(HybridImpedanceError, ValueError):
    """A parameter has the wrong type or shape, is not finite, or violates its constraint."""


class ReferenceSpaceError(ParameterError):
    """A scenario's reference is not in its task's coordinates (a Cartesian reference in m on a
    joint task in rad, 3 coordinates on a 6-D pose task, a joint count that is not the arm's)."""


class RobotModelError(HybridImpedanceError, ValueError):
    """The robot description cannot be used (missing file, bad model, unsupported joints)."""


class UnknownFrameError(RobotModelError):
    """The requested frame is not in the model; the message lists the frames that are."""


class URDFError(RobotModelError):
    """A URDF file is unusable; the message names the file, the element and the fix."""


class ResultFileError(HybridImpedanceError, ValueError):
    """A file is not a result this version of the toolkit can read; the message says why."""


class ResourceLimitError(HybridImpedanceError):
    """A run, replay or study would need more memory or points than the limit allows."""


class JointLimitWarning(UserWarning):
    """A start configuration lies outside the URDF joint limits (which the plant does not
    enforce)."""


class UnsupportedError(HybridImpedanceError):
    """A combination the toolkit does not support (e.g. a joint-space law on a Cartesian task)."""


class FolderInUseError(HybridImpedanceError):
    """An output folder is held by another running sweep; the message names its process."""


class UnsafeFileError(HybridImpedanceError):
    """A file the toolkit writes or keeps open is a symbolic link or not a regular file."""


class ControllerError(ParameterError):
    """A controller broke its contract at a control step (the shape, dtype or finiteness of
    what it returned, its declared diagnostics, or its time budget); the message names the
    step and the array."""


class TuningError(ParameterError):
    """A tuning file, its search space, objectives or constraints cannot be used, or a tuning
    study cannot continue; the message names the file or the key and the fix."""
