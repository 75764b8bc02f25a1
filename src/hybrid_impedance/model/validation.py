"""Validation of user parameters: turns bad input into errors that name the parameter."""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import ParameterError

__all__ = ["ParameterError", "diagonal", "finite_vector", "positive_scalar", "as_vector",
           "real_numbers", "validated_flag", "validated_text"]


def diagonal(name: str, value: Any, *, allow_zero: bool = False) -> np.ndarray | float:
    """Validate a diagonal gain given as a scalar, a vector or a diagonal matrix.

    Parameters
    ----------
    name
        Parameter name, used in the error message.
    value
        Scalar, 1-D array of the diagonal, or square diagonal matrix.
    allow_zero
        Accept zero entries (for example a leakage or a selection entry); negative entries are
        always refused.

    Returns
    -------
    float or numpy.ndarray
        A float for a scalar input, else the 1-D diagonal (float64, read-only).
    """
    arr = _numbers(name, value)
    if arr.ndim == 2:
        if arr.shape[0] != arr.shape[1]:
            raise ParameterError(f"{name} must be a scalar, a vector or a square matrix, "
                                 f"got a matrix of shape {arr.shape}")
        if np.any(arr - np.diag(np.diag(arr))):
            raise ParameterError(f"{name} must be diagonal; give its diagonal as a vector")
        arr = np.diag(arr).copy()
    elif arr.ndim > 2:
        raise ParameterError(f"{name} must be a scalar, a vector or a square matrix, "
                             f"got an array of shape {arr.shape}")
    if arr.size == 0:
        raise ParameterError(f"{name} is empty")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite, got {arr.tolist()}")
    if allow_zero and np.any(arr < 0):
        raise ParameterError(f"{name} must be >= 0, got {arr.tolist()}")
    if not allow_zero and np.any(arr <= 0):
        raise ParameterError(f"{name} must be > 0, got {arr.tolist()}")
    if arr.ndim == 0:
        return float(arr)
    arr.setflags(write=False)
    return arr


def _not_a_number(value: Any) -> Any:
    """The first entry of ``value`` (a number, a NumPy array or nested lists and tuples of
    them) that is not a real number, or None: strings, flags, None, complex numbers and other
    objects are not, whatever NumPy would convert them to."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, (list, tuple)):
            stack.extend(reversed(item))                   # the first bad entry first
        elif isinstance(item, np.ndarray):
            if item.dtype.kind not in "iuf":
                return item
        elif isinstance(item, (bool, np.bool_)) or not isinstance(
                item, (int, float, np.integer, np.floating)):
            return item
    return None


def real_numbers(name: str, value: Any) -> np.ndarray:
    """``value`` (a number, an array, or nested lists of numbers) as a float array, refusing
    what only converts by accident: strings (``"1"``), flags (True is not 1 N/m), None,
    complex numbers, objects and ragged lists.

    Raises
    ------
    ParameterError
        Naming ``name`` and the entry that is not a real number.
    """
    bad = _not_a_number(value)
    if bad is not None:
        raise ParameterError(f"{name} must be a number or numbers, got {bad!r:.60}"
                             + ("" if bad is value else f" in {value!r:.80}"))
    try:
        return np.asarray(value, dtype=float)
    except ValueError:                               # ragged lists
        raise ParameterError(f"{name} must be a number, a vector or a matrix, got "
                             f"{value!r:.80}") from None
    except OverflowError:                            # a whole number beyond float64
        raise ParameterError(f"{name} must be finite numbers, got a whole number beyond "
                             "float64's range (about 1.8e308)") from None


def finite_vector(name: str, value: Any, size: int | None = None) -> np.ndarray:
    """``value`` as a 1-D float array of finite real numbers (of ``size`` entries if given).

    Raises
    ------
    ParameterError
        For anything else, naming ``name``.
    """
    arr = real_numbers(name, value)
    if arr.ndim != 1 or (size is not None and arr.size != size):
        raise ParameterError(f"{name} must be a list of {size or 'some'} numbers, got "
                             f"{value!r:.80}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _numbers(name: str, value: Any) -> np.ndarray:
    """``value`` as a float array (:func:`real_numbers`)."""
    return real_numbers(name, value)


def positive_scalar(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """Validate a finite positive (or non-negative) scalar; a string or a flag is refused."""
    arr = _numbers(name, value)
    if arr.ndim != 0:
        raise ParameterError(f"{name} must be a single number, got {value!r}")
    x = float(arr)
    if not np.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ParameterError(f"{name} must be a finite number {bound}, got {value!r}")
    return x


def as_vector(name: str, value: Any, size: int) -> np.ndarray:
    """Broadcast a validated diagonal (scalar or vector) to a vector of ``size`` entries."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(size, float(arr))
    if arr.shape != (size,):
        raise ParameterError(f"{name} has {arr.size} entries; the task space has {size} axes")
    return arr.copy()


def validated_flag(name: str, value: object) -> bool:
    """A flag given as ``True``/``False`` (a NumPy bool too); anything else, a string such as
    ``"no"`` included, is an error rather than a truthy value."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ParameterError(f"{name} must be true or false, got {value!r}")


def validated_text(name: str, value: object, *, optional: bool = False) -> str | None:
    """A name given as a string (or None where ``optional``)."""
    if value is None and optional:
        return None
    if isinstance(value, str):
        return value
    raise ParameterError(f"{name} must be a string{' or none' if optional else ''}, "
                         f"got {value!r}")
