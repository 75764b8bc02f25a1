"""The one exception root of the toolkit and the error types every layer raises.

Every error the toolkit raises on purpose is a :class:`HybridImpedanceError`; its message names
the problem and the fix in one line. Types that were ``ValueError`` before the root existed stay
``ValueError`` too, so ``except ValueError`` keeps working. An error about one field or keyword
argument carries it (``field``, ``value``), and the keyword arguments its message names are
:class:`Argument` parts, which the command line words as its flags.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["Argument", "HybridImpedanceError", "ParameterError", "RobotModelError",
           "UnknownFrameError", "URDFError", "ReferenceSpaceError", "ResultFileError",
           "ResourceLimitError", "UnsupportedError", "FolderInUseError", "UnsafeFileError",
           "ControllerError", "TuningError", "JointLimitWarning", "one_line"]


def one_line(text: object) -> str:
    """``text`` with its line breaks and runs of blanks as single spaces: for quoting another
    library's message (Pinocchio's, lxml's) in an error that must stay on one line."""
    return " ".join(str(text).split())


_NOTHING = object()


class Argument:
    """A keyword argument a message names: the one at fault or the one its fix sets, with the
    value it was given or should take (if the message shows one), and the library's words for
    it (``text``, default ``engine='python'`` or ``memory_limit``). A front end words it its
    own way (:meth:`HybridImpedanceError.worded`: the command line as ``--engine python``)."""

    __slots__ = ("name", "value", "text")

    def __init__(self, name: str, value: object = _NOTHING, text: str | None = None) -> None:
        self.name = name
        self.value = value
        self.text = text

    @property
    def shown(self) -> bool:
        """Whether the message shows a value."""
        return self.value is not _NOTHING

    def __str__(self) -> str:
        if self.text is not None:
            return self.text
        return f"{self.name}={self.value!r}" if self.shown else self.name

    def __repr__(self) -> str:
        return f"Argument({self.name!r}, {self.value!r}, {self.text!r})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (Argument, (self.name, self.value, self.text))


class HybridImpedanceError(Exception):
    """Root of every error the toolkit raises on purpose.

    Parameters
    ----------
    *parts : the one-line message: texts and :class:`Argument` (keyword arguments it names),
        joined; ``str(error)`` writes each argument in the library's words.
    field : the offending field or keyword argument (its dotted path, ``duration`` or
        ``scenario.controller.c1[2]``), when the error is about one; else None.
    value : the value given there (None when ``field`` is None).
    """

    def __init__(self, *parts: object, field: str | None = None, value: object = None) -> None:
        super().__init__("".join(map(str, parts)))
        self.parts = parts
        self.field = field
        self.value = value

    def worded(self, word: Callable[[Argument], str]) -> str:
        """The message with each :class:`Argument` it names written by ``word``."""
        return "".join(word(p) if isinstance(p, Argument) else str(p) for p in self.parts)

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickled with its parts and field (an error a sweep's worker process raised); a
        subclass with an ``__init__`` of its own pickles as it defines."""
        if type(self).__init__ is not HybridImpedanceError.__init__:
            return super().__reduce__()  # type: ignore[return-value]  # a tuple for exceptions
        return (_rebuilt, (type(self), self.parts, self.field, self.value))


def _rebuilt(cls: type[HybridImpedanceError], parts: tuple[object, ...], field: str | None,
             value: object) -> HybridImpedanceError:
    return cls(*parts, field=field, value=value)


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
