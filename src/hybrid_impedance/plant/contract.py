"""The controller contract, checked at every control step.

A controller's :meth:`~hybrid_impedance.model.interfaces.Controller.step` must return a
:class:`~hybrid_impedance.model.interfaces.ControlOutput` whose ``tau`` is n real floats (a
NumPy float array of shape (n,)), whose ``force_command`` is p of them, and whose
``diagnostics`` maps exactly the names the controller declared (``controller.diagnostics``) to
float arrays of the declared lengths, every entry finite. Each array is read as a plain float64
array first (a subclass or a masked array is refused, as are integer, complex, ``longdouble``
and object dtypes; float16 and float32 are widened exactly), so what is checked is what is
logged and given to the plant. :func:`checker` makes the check the
simulator runs after each step (:meth:`~hybrid_impedance.plant.simulation.Simulator.
control_step`); a broken contract is a :class:`~hybrid_impedance.model.errors.ControllerError`
in one line naming the step, the time and the array, never a value broadcast into the log.

The toolkit's own controllers (classes defined in ``hybrid_impedance``) are checked in full at
the first step and for finite ``tau`` and ``force_command`` after it (their shapes and
diagnostics do not change from step to step); any other controller is checked in full at
every step. The controller sees read-only views of what it is given (the simulator logs the
measurement before the step), so a controller that writes into its ``Measurement`` or
``Reference`` raises instead of changing the log.

A user's controller may also be given a wall-clock budget per step (:func:`step_budget`: off
by default; ``HI_STEP_BUDGET`` seconds, or ``Simulator.step_budget``, from
:data:`MIN_STEP_BUDGET` to :data:`MAX_STEP_BUDGET`): a step that takes longer stops the run
with a :class:`ControllerError`. In the main thread a SIGALRM interrupts a step stuck past its
budget, again every budget while it runs; the interruption is a :class:`StepOverBudget`, a
``BaseException`` that ``except Exception`` does not catch, and a step that catches it anyway
(``except BaseException``) is failed as soon as it returns, as the alarm is recorded. Elsewhere
the step's time is checked once it returns.
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..model.errors import ControllerError, ParameterError
from ..model.interfaces import Controller, ControlOutput, FloatArray, Measurement, Reference
from ..model.resources import plain_number

__all__ = ["BUDGET_VARIABLE", "MAX_STEP_BUDGET", "MIN_STEP_BUDGET", "Step", "StepOverBudget",
           "Verdict", "check", "checker", "declared", "dimension", "guarded", "is_shipped",
           "read_only", "step_budget", "verdict"]

BUDGET_VARIABLE = "HI_STEP_BUDGET"
"""Environment variable of the per-step wall-clock budget of a user's controller, s."""

MIN_STEP_BUDGET = 1e-3
"""The smallest per-step budget, s (a timer signal cannot time a step much more finely)."""

MAX_STEP_BUDGET = 86400.0
"""The largest per-step budget, s (a day; unset the budget for none)."""

Step = Callable[[int, Measurement, Reference], ControlOutput]
"""``step(k, measurement, reference)``: one checked control step k."""


def is_shipped(controller: Controller) -> bool:
    """Whether ``controller`` is one of the toolkit's own classes."""
    return type(controller).__module__.startswith("hybrid_impedance.")


def step_budget(budget: float | None = None) -> float | None:
    """The per-step budget in force (s), or None for none: ``budget`` if given, else
    ``HI_STEP_BUDGET``.

    Raises
    ------
    ParameterError
        If the budget is not a number from :data:`MIN_STEP_BUDGET` to :data:`MAX_STEP_BUDGET`.
    """
    source = "step_budget"
    if budget is None:
        text = os.environ.get(BUDGET_VARIABLE, "").strip()
        if not text:
            return None
        source = BUDGET_VARIABLE
        budget = plain_number(text)
        if math.isnan(budget):
            raise ParameterError(f"{BUDGET_VARIABLE}={text!r} is not a number of seconds; "
                                 f"write e.g. {BUDGET_VARIABLE}=0.5")
    if isinstance(budget, bool) or not isinstance(budget, (int, float)) or not (
            MIN_STEP_BUDGET <= budget <= MAX_STEP_BUDGET):
        raise ParameterError(f"{source} must be a number of seconds from {MIN_STEP_BUDGET:g} "
                             f"to {MAX_STEP_BUDGET:g}, got {budget!r}; unset it for no budget")
    return float(budget)


def read_only(measurement: Measurement) -> Measurement:
    """A new measurement of the same time and read-only arrays (positions and velocities made
    read-only in place, as the sensors give fresh ones each step; the force copied)."""
    measurement.q.flags.writeable = False
    measurement.v.flags.writeable = False
    force = measurement.force.copy()
    force.flags.writeable = False
    return Measurement(measurement.t, measurement.q, measurement.v, force)


def _where(controller: Controller, k: int, t: float) -> str:
    return f"{type(controller).__name__} at step {k} (t = {t:g} s)"


def declared(controller: Controller) -> dict[str, int]:
    """The diagnostics ``controller`` declares, name → length, checked once per run.

    Raises
    ------
    ControllerError
        If ``controller.diagnostics`` is not a mapping of texts to whole numbers ≥ 0.
    """
    name = type(controller).__name__
    given = controller.diagnostics
    if not isinstance(given, Mapping):
        raise ControllerError(f"{name}.diagnostics is a {type(given).__name__}, not a mapping "
                              "of name to length")
    for key, size in given.items():
        if not isinstance(key, str):
            raise ControllerError(f"{name}.diagnostics names a diagnostic {key!r}; a name is "
                                  "a text")
        if isinstance(size, (bool, np.bool_)) or not isinstance(size, (int, np.integer)) \
                or size < 0:
            raise ControllerError(f"{name}.diagnostics[{key!r}] = {size!r} is not a length; "
                                  "declare a whole number >= 0")
    return {key: int(size) for key, size in given.items()}


def dimension(controller: Controller) -> int:
    """p, the size of the task ``controller`` declares (``controller.dim``).

    Raises
    ------
    ControllerError
        If it is not a whole number >= 1.
    """
    dim = controller.dim
    if isinstance(dim, (bool, np.bool_)) or not isinstance(dim, (int, np.integer)) or dim < 1:
        raise ControllerError(f"{type(controller).__name__}.dim = {dim!r} is not a task size; "
                              "declare a whole number >= 1 (the task's dim)")
    return int(dim)


def _plain(value: Any, size: int) -> FloatArray | str:
    """``value`` as a plain float64 array of shape (size,) with every entry finite, or why it
    is not one. An ndarray subclass is read as the plain array of its data (its own methods
    and ufunc overrides are not asked), so a finite check cannot be faked."""
    if not isinstance(value, np.ndarray):
        return f"is a {type(value).__name__}, not a NumPy array of {size} real floats"
    if isinstance(value, np.ma.MaskedArray):
        return "is a masked array; give a plain float64 array (fill the masked entries)"
    plain = np.asarray(value)                     # the base-class view of the same data
    if plain.dtype.kind != "f" or plain.dtype.itemsize > 8:
        return f"has dtype {plain.dtype}, not real floats; give float64"
    if plain.shape != (size,):
        return f"has shape {plain.shape}, not ({size},)"
    plain = plain.astype(np.float64, copy=False)
    if not np.all(np.isfinite(plain)):
        return f"is not finite: {np.array2string(plain, precision=4, threshold=8)}"
    return plain


def check(controller: Controller, out: Any, n: int, p: int, k: int, t: float,
          diagnostics: Mapping[str, int] | None = None) -> ControlOutput:
    """The full contract of one step's output (see the module docstring); returns the output
    as plain float64 arrays.

    Parameters
    ----------
    diagnostics : the controller's :func:`declared` diagnostics (default: read them now).

    Raises
    ------
    ControllerError
        Naming the step, its time and the array.
    """
    if diagnostics is not None and _holds(out, n, p, diagnostics):
        return out
    where = _where(controller, k, t)
    if not isinstance(out, ControlOutput):
        raise ControllerError(f"{where} returned a {type(out).__name__}, not a ControlOutput("
                              "tau, force_command, diagnostics)")
    arrays = []
    for name, value, size, what in (("tau", out.tau, n, f"the plant has {n} joints"),
                                    ("force_command", out.force_command, p,
                                     f"the task has {p} axes")):
        plain = _plain(value, size)
        if isinstance(plain, str):
            raise ControllerError(f"{where}: {name} {plain} ({what})")
        arrays.append(plain)
    expected = declared(controller) if diagnostics is None else diagnostics
    given = out.diagnostics
    if not isinstance(given, Mapping):
        raise ControllerError(f"{where}: diagnostics is a {type(given).__name__}, not a "
                              "mapping of name to array")
    undeclared = sorted(map(str, set(given) - set(expected)))
    if undeclared:
        raise ControllerError(f"{where} returned the diagnostic(s) {undeclared} it does not "
                              f"declare (it declares {dict(expected)}); add them to "
                              "controller.diagnostics with their lengths")
    missing = sorted(set(expected) - set(given))
    if missing:
        raise ControllerError(f"{where} did not return the declared diagnostic(s) {missing}; "
                              "return every name of controller.diagnostics at every step")
    logged = {}
    for name, size in expected.items():
        plain = _plain(given[name], size)
        if isinstance(plain, str):
            raise ControllerError(f"{where}: diagnostic {name!r} {plain} (declared length "
                                  f"{size})")
        logged[name] = plain
    return ControlOutput(arrays[0], arrays[1], logged)


_FLOAT64 = np.dtype(np.float64)


def _holds(out: Any, n: int, p: int, diagnostics: Mapping[str, int]) -> bool:
    """Whether ``out`` keeps the contract as plainly as a law usually does (a ControlOutput
    of plain float64 arrays of the right shapes, a dict of exactly the declared names, the
    sum of every entry finite), tested in about a µs: then :func:`check` returns ``out`` as
    it is, which is what its full test would return. False sends :func:`check` to its full
    test, which finds what is wrong or accepts what this one does not test for (a float32
    array, a mapping that is no dict, finite entries whose sum overflows)."""
    if type(out) is not ControlOutput:
        return False
    tau, force, given = out
    if (type(tau) is not np.ndarray or type(force) is not np.ndarray or type(given) is not dict
            or tau.dtype is not _FLOAT64 or force.dtype is not _FLOAT64 or tau.shape != (n,)
            or force.shape != (p,) or given.keys() != diagnostics.keys()):
        return False
    total = sum(tau.tolist()) + sum(force.tolist())   # NaN or ±inf in an entry: not finite
    for name, size in diagnostics.items():
        value = given[name]
        if type(value) is not np.ndarray or value.dtype is not _FLOAT64 or value.shape != (
                size,):
            return False
        total += sum(value.tolist())
    return math.isfinite(total)


def _wrote(controller: Controller, k: int, t: float, err: ValueError) -> ControllerError:
    """The error for a step that wrote into its read-only inputs."""
    return ControllerError(f"{_where(controller, k, t)} wrote into its Measurement or Reference "
                           f"({err}); copy an array before changing it")


def _finite(controller: Controller, out: ControlOutput, k: int, t: float) -> None:
    """The cheap check of a shipped controller's later steps: finite tau and force_command."""
    for name in ("tau", "force_command"):
        value = getattr(out, name)
        if not math.isfinite(float(value @ value)) and not np.all(np.isfinite(value)):
            raise ControllerError(f"{_where(controller, k, t)}: {name} is not finite: "
                                  f"{np.array2string(value, precision=4, threshold=8)}")


class StepOverBudget(BaseException):
    """Raised into a user's step by the timer signal once it runs past its budget: a
    ``BaseException``, so that ``except Exception`` in the step does not swallow it."""


class _Alarm:
    """The timer of one step: rings (raises :class:`StepOverBudget`) only while armed, and
    remembers that it rang, so a step that catches the exception is failed when it returns."""

    def __init__(self) -> None:
        self.armed = self.rang = False

    def ring(self, signum: int, frame: Any) -> None:
        self.rang = True
        if self.armed:
            raise StepOverBudget


_ALARM = hasattr(signal, "setitimer") and hasattr(signal, "SIGALRM")


Verdict = Callable[[int, float, Any], ControlOutput]
"""``verdict(k, t, out)``: the output of step k (time t, s) as the contract lets it through
(plain float64 arrays), or the :class:`ControllerError` it raises."""


def verdict(controller: Controller, n: int, p: int) -> Verdict:
    """The check of ``controller``'s output for a plant of ``n`` joints and a task of ``p``
    axes: in full at every step for a user's controller, at the first step and then for
    finite ``tau`` and ``force_command`` for one of the toolkit's own (module docstring).

    Raises
    ------
    ControllerError
        If the controller's declared diagnostics are not names and lengths (:func:`declared`).
    """
    diagnostics = declared(controller)
    if is_shipped(controller):
        def shipped(k: int, t: float, out: Any) -> ControlOutput:
            if k == 0:
                return check(controller, out, n, p, k, t, diagnostics)
            _finite(controller, out, k, t)
            return out

        return shipped

    def full(k: int, t: float, out: Any) -> ControlOutput:
        return check(controller, out, n, p, k, t, diagnostics)

    return full


def guarded(controller: Controller) -> Callable[[int, Measurement, Reference], Any]:
    """``controller``'s step k, its output unchecked: for a user's controller, a write into
    its read-only Measurement or Reference is the one-line :class:`ControllerError` naming the
    step."""
    step = controller.step
    if is_shipped(controller):
        return lambda k, meas, ref: step(meas, ref)

    def call(k: int, meas: Measurement, ref: Reference) -> Any:
        try:
            return step(meas, ref)
        except ValueError as err:
            if not str(err).endswith("is read-only"):
                raise
            raise _wrote(controller, k, meas.t, err) from None

    return call


def checker(controller: Controller, n: int, p: int, budget: float | None = None) -> Step:
    """The checked step of ``controller`` for a plant of ``n`` joints and a task of ``p`` axes:
    its :func:`guarded` step, its output judged by its :func:`verdict`.

    Parameters
    ----------
    controller : any controller.
    n, p : the sizes of tau and force_command.
    budget : wall-clock seconds a step of a user's controller may take (None: no budget; the
        toolkit's own controllers are never timed).

    Raises
    ------
    ControllerError
        If the controller's declared diagnostics are not names and lengths (:func:`declared`).
    """
    judge, step = verdict(controller, n, p), guarded(controller)

    def call(k: int, meas: Measurement, ref: Reference) -> ControlOutput:
        return judge(k, meas.t, step(k, meas, ref))

    if budget is None or is_shipped(controller):
        return call
    limit = budget

    def over(k: int, t: float, took: float) -> ControllerError:
        return ControllerError(f"{_where(controller, k, t)} took {took:.3g} s, over its "
                               f"budget of {limit:g} s per step; make the step faster, or "
                               f"raise the budget ({BUDGET_VARIABLE}=SECONDS or "
                               "Simulator.step_budget)")

    def alarmed(k: int, meas: Measurement, ref: Reference) -> tuple[ControlOutput | None, bool]:
        """The step under a timer that rings every ``limit`` s; its output (None if the
        timer stopped it) and whether the timer rang."""
        alarm = _Alarm()
        previous = signal.signal(signal.SIGALRM, alarm.ring)
        out = None
        try:
            alarm.armed = True
            signal.setitimer(signal.ITIMER_REAL, limit, limit)
            try:
                out = call(k, meas, ref)
            finally:
                alarm.armed = False
        except StepOverBudget:
            pass
        except Exception:
            if not alarm.rang:
                raise
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
        return out, alarm.rang

    def timed(k: int, meas: Measurement, ref: Reference) -> ControlOutput:
        started = time.perf_counter()
        if _ALARM and threading.current_thread() is threading.main_thread():
            out, rang = alarmed(k, meas, ref)
        else:
            out, rang = call(k, meas, ref), False
        took = time.perf_counter() - started
        if rang or out is None or took > limit:
            raise over(k, meas.t, took)
        return out

    return timed
