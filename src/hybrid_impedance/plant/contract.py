"""The controller contract, checked at every control step.

A controller's :meth:`~hybrid_impedance.model.interfaces.Controller.step` must return a
:class:`~hybrid_impedance.model.interfaces.ControlOutput` whose ``tau`` is n real floats (a
NumPy float array of shape (n,)), whose ``force_command`` is p of them, and whose
``diagnostics`` maps exactly the names the controller declared (``controller.diagnostics``) to
float arrays of the declared lengths, every entry finite. :func:`checker` makes the check the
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
by default; ``HI_STEP_BUDGET`` seconds, or ``Simulator.step_budget``): a step that takes longer
stops the run with a :class:`ControllerError`. In the main thread a SIGALRM interrupts a step
stuck past its budget; elsewhere the step's time is checked once it returns.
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
from ..model.interfaces import Controller, ControlOutput, Measurement, Reference

__all__ = ["BUDGET_VARIABLE", "Step", "check", "checker", "is_shipped", "read_only", "step_budget"]

BUDGET_VARIABLE = "HI_STEP_BUDGET"
"""Environment variable of the per-step wall-clock budget of a user's controller, s."""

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
        If the budget is not a finite number > 0.
    """
    source = "step_budget"
    if budget is None:
        text = os.environ.get(BUDGET_VARIABLE, "").strip()
        if not text:
            return None
        source = BUDGET_VARIABLE
        try:
            budget = float(text)
        except ValueError:
            raise ParameterError(f"{BUDGET_VARIABLE}={text!r} is not a number of seconds; "
                                 f"write e.g. {BUDGET_VARIABLE}=0.5") from None
    if isinstance(budget, bool) or not isinstance(budget, (int, float)) or not (
            math.isfinite(budget) and budget > 0):
        raise ParameterError(f"{source} must be a finite number of seconds > 0, got "
                             f"{budget!r}")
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


def _array_problem(value: Any, size: int) -> str | None:
    """Why ``value`` is not ``size`` finite real floats, or None."""
    if not isinstance(value, np.ndarray):
        return f"is a {type(value).__name__}, not a NumPy array of {size} real floats"
    if value.dtype.kind != "f":
        return f"has dtype {value.dtype}, not real floats"
    if value.shape != (size,):
        return f"has shape {value.shape}, not ({size},)"
    if not np.all(np.isfinite(value)):
        return f"is not finite: {np.array2string(value, precision=4, threshold=8)}"
    return None


def check(controller: Controller, out: Any, n: int, p: int, k: int, t: float) -> None:
    """The full contract of one step's output (see the module docstring).

    Raises
    ------
    ControllerError
        Naming the step, its time and the array.
    """
    where = _where(controller, k, t)
    if not isinstance(out, ControlOutput):
        raise ControllerError(f"{where} returned a {type(out).__name__}, not a ControlOutput("
                              "tau, force_command, diagnostics)")
    for name, value, size, what in (("tau", out.tau, n, f"the plant has {n} joints"),
                                    ("force_command", out.force_command, p,
                                     f"the task has {p} axes")):
        problem = _array_problem(value, size)
        if problem is not None:
            raise ControllerError(f"{where}: {name} {problem} ({what})")
    declared = dict(controller.diagnostics)
    given = out.diagnostics
    if not isinstance(given, Mapping):
        raise ControllerError(f"{where}: diagnostics is a {type(given).__name__}, not a "
                              "mapping of name to array")
    undeclared = sorted(map(str, set(given) - set(declared)))
    if undeclared:
        raise ControllerError(f"{where} returned the diagnostic(s) {undeclared} it does not "
                              f"declare (it declares {declared}); add them to "
                              "controller.diagnostics with their lengths")
    missing = sorted(set(declared) - set(given))
    if missing:
        raise ControllerError(f"{where} did not return the declared diagnostic(s) {missing}; "
                              "return every name of controller.diagnostics at every step")
    for name, size in declared.items():
        problem = _array_problem(given[name], size)
        if problem is not None:
            raise ControllerError(f"{where}: diagnostic {name!r} {problem} (declared length "
                                  f"{size})")


_READ_ONLY = "assignment destination is read-only"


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


class _OverBudget(Exception):
    pass


_ALARM = hasattr(signal, "setitimer") and hasattr(signal, "SIGALRM")


def _alarm(signum: int, frame: Any) -> None:
    raise _OverBudget


def checker(controller: Controller, n: int, p: int, budget: float | None = None) -> Step:
    """The checked step of ``controller`` for a plant of ``n`` joints and a task of ``p`` axes.

    Parameters
    ----------
    controller : any controller.
    n, p : the sizes of tau and force_command.
    budget : wall-clock seconds a step of a user's controller may take (None: no budget; the
        toolkit's own controllers are never timed).
    """
    step = controller.step
    if is_shipped(controller):
        def shipped(k: int, meas: Measurement, ref: Reference) -> ControlOutput:
            out = step(meas, ref)
            if k == 0:
                check(controller, out, n, p, k, meas.t)
            else:
                _finite(controller, out, k, meas.t)
            return out

        return shipped

    def call(k: int, meas: Measurement, ref: Reference) -> ControlOutput:
        try:
            return step(meas, ref)
        except ValueError as err:
            if str(err) != _READ_ONLY:
                raise
            raise _wrote(controller, k, meas.t, err) from None

    if budget is None:
        def checked(k: int, meas: Measurement, ref: Reference) -> ControlOutput:
            out = call(k, meas, ref)
            check(controller, out, n, p, k, meas.t)
            return out

        return checked
    limit = budget

    def over(k: int, t: float, took: float) -> ControllerError:
        return ControllerError(f"{_where(controller, k, t)} took {took:.3g} s, over its "
                               f"budget of {limit:g} s per step; make the step faster, or "
                               f"raise the budget ({BUDGET_VARIABLE}=SECONDS or "
                               "Simulator.step_budget)")

    def timed(k: int, meas: Measurement, ref: Reference) -> ControlOutput:
        started = time.perf_counter()
        if _ALARM and threading.current_thread() is threading.main_thread():
            previous = signal.signal(signal.SIGALRM, _alarm)
            signal.setitimer(signal.ITIMER_REAL, limit)
            try:
                out = call(k, meas, ref)
            except _OverBudget:
                raise over(k, meas.t, time.perf_counter() - started) from None
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, previous)
        else:
            out = call(k, meas, ref)
        took = time.perf_counter() - started
        if took > limit:
            raise over(k, meas.t, took)
        check(controller, out, n, p, k, meas.t)
        return out

    return timed
