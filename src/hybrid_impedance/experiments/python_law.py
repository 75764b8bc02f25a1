"""A controller written in Python on the compiled loop: the Python half of
``engine/cpp/python_law.hpp``.

The C++ loop keeps the plant, the integrator, the sensors, contact, the torque limits and the
log, and calls :class:`PythonLaw` once per control step. ``step(k)`` hands the controller a new
:class:`~hybrid_impedance.model.interfaces.Measurement` and
:class:`~hybrid_impedance.model.interfaces.Reference` of read-only views of the log's rows of
step k (no array is copied) and returns the controller's output as it is; the C++ half takes
an output that keeps the contract plainly (a ``ControlOutput`` of float64 NumPy arrays of the
sizes, the declared diagnostics, every entry finite) straight into the log, and hands any other
to :meth:`PythonLaw.verdict`, the Python engine's own check
(:func:`~hybrid_impedance.plant.contract.verdict`), which raises its one-line error naming the
step or returns what it lets through. With a per-step budget in force the step is the Python
engine's timed :func:`~hybrid_impedance.plant.contract.checker`.

A law that keeps its task as ``.task`` (:func:`handed_task`) is handed the task's terms at the
measurement, which the loop computes in C++ into rows of arrays this module allocates in chunks
(:meth:`PythonLaw.rows`): ``task.update(q, v)`` at the step's very measurement sets the
attributes ``Robot.evaluate`` and ``TaskSpace.update`` set to that step's rows, views distinct
from every other step's, as the new arrays those make are.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..control.tasks import EndEffectorTask, JointTask
from ..model.interfaces import ControlOutput, Measurement, Reference
from ..plant.contract import checker, declared, dimension, guarded, step_budget, verdict
from ..plant.simulation import RunLog, Simulator

__all__ = ["CHUNK_STEPS", "PythonLaw", "handed_task"]

CHUNK_STEPS = 256
"""Control steps of task terms per chunk of rows (:meth:`PythonLaw.rows`): 0.5 MB on the
Panda; a chunk is freed once no step's views of it are held."""


class PythonLaw:
    """The Python half of a controller written in Python on the compiled loop (module
    docstring). The C++ loop calls :meth:`reset` once, then at every control step k, after it
    has written the step's measured positions, velocities and force into the log (and, for a
    handed task, its terms into this step's rows), ``step(k)``.

    Parameters
    ----------
    simulator : the scenario's simulator (its controller, sizes and step budget).
    run : the run's log.
    arrays : the arrays the loop is given, with ``measured_force`` (steps × 3, N).

    Attributes
    ----------
    diagnostics : the controller's declared diagnostics, name → length.
    output_type : the class the C++ half takes an output of as it is (``ControlOutput``).
    task : the task whose terms the loop computes (:func:`handed_task`), or None.
    terms : the shapes of a step's task terms, name → shape (empty without a task).
    rows : ``rows(k)``, the arrays the loop writes the task's terms of steps k to k +
        :attr:`chunk` − 1 into, name → (chunk, *shape) float64; None without a task.
    """

    output_type = ControlOutput
    chunk = CHUNK_STEPS

    def __init__(self, simulator: Simulator, run: RunLog, arrays: dict[str, np.ndarray]
                 ) -> None:
        controller = simulator.controller
        n, p = simulator.plant.nv, dimension(controller)
        budget = step_budget(simulator.step_budget)
        judge = verdict(controller, n, p)
        call = guarded(controller) if budget is None else checker(controller, n, p, budget)
        self.diagnostics = declared(controller)
        self.reset = controller.reset
        self.task = handed_task(controller)
        t = run.t
        qm, vm, fm, rx, rv, ra = (_read_only(a) for a in (
            run.series["q_measured"], run.series["v_measured"], arrays["measured_force"],
            arrays["ref_x"], arrays["ref_v"], arrays["ref_a"]))
        self.terms: dict[str, tuple[int, ...]] = {}
        self.rows: Callable[[int], dict[str, np.ndarray]] | None = None

        if self.task is None:
            def step(k: int) -> Any:
                return call(k, Measurement(t[k], qm[k], vm[k], fm[k]),
                            Reference(rx[k], rv[k], ra[k]))
        else:
            measured: list[Any] = [None, None, 0]   # the step's q and v, as the law sees them; k
            self.terms, self.rows = _hand_terms(self.task, measured, self.chunk)

            def step(k: int) -> Any:
                q = measured[0] = qm[k]
                v = measured[1] = vm[k]
                measured[2] = k
                return call(k, Measurement(t[k], q, v, fm[k]), Reference(rx[k], rv[k], ra[k]))

        def judged(k: int, out: Any) -> ControlOutput:
            return judge(k, t[k], out)

        self.step = step
        self.verdict = judged


def handed_task(controller: Any) -> EndEffectorTask | JointTask | None:
    """The task whose terms the compiled loop computes for a law written in Python: the law's
    ``task`` attribute (as the how-to's TaskPD and the shipped laws keep it) if it is one of
    the toolkit's runtime tasks of the law's size, unless the law sets
    ``python_task_update = True`` (for a law that reads its model's Pinocchio data after
    ``task.update``, which the loop's terms leave as they were). None: every ``update`` runs
    in Python."""
    task = getattr(controller, "task", None)
    if getattr(controller, "python_task_update", False) is not False or type(task) not in (
            EndEffectorTask, JointTask):
        return None
    assert isinstance(task, (EndEffectorTask, JointTask))
    return task if task.dim == dimension(controller) else None


def _hand_terms(task: EndEffectorTask | JointTask, measured: list[Any], chunk: int
                ) -> tuple[dict[str, tuple[int, ...]], Callable[[int], dict[str, np.ndarray]]]:
    """Make ``task.update(q, v)`` at the step's measurement (``measured``: the very arrays the
    law was given, and the step) take the terms the loop computed there in C++ (the same
    operations as ``Robot.evaluate`` and ``TaskSpace.update``, held to 1e-12 by
    tests/test_engine_pieces.py), setting the very attributes those set, to that step's rows;
    at any other (q, v) it runs in Python. Returns the rows' shapes and the function that
    allocates the next chunk of them."""
    n, rows, p = task.robot.nv, task.terms.J.shape[0], task.dim
    shapes: dict[str, tuple[int, ...]] = {
        "terms.M": (n, n), "terms.C": (n, n), "terms.J": (rows, n), "terms.dJ": (rows, n),
        "terms.G": (n,), "terms.xdot": (rows,), "terms.x": (3,), "terms.R": (3, 3)}
    joint_names = tuple(shapes)
    space_names: tuple[str, ...] = ()
    if isinstance(task, EndEffectorTask):
        shapes.update({"space.J": (p, n), "space.Jinv_T": (p, n), "space.M_T": (p, p),
                       "space.C_T": (p, p), "space.G_T": (p,), "space.scalars": (2,)})
        space_names = tuple(shapes)[len(joint_names):]
        if task.space.redundant:                      # μ_N: zero on a square task, not handed
            shapes["space.coupling"] = (p,)
    current: list[Any] = [(), (), None]    # this chunk's rows: joint, space, μ_N (or None)

    def allocate(k: int) -> dict[str, np.ndarray]:
        chunk_rows = {name: np.empty((chunk, *shape)) for name, shape in shapes.items()}
        current[:] = (tuple(chunk_rows[name] for name in joint_names),
                      tuple(chunk_rows[name] for name in space_names),
                      chunk_rows.get("space.coupling"))
        return chunk_rows

    # the class's own update (a task handed to an earlier run keeps that run's wrapper)
    python_update, terms = type(task).update.__get__(task), task.terms

    def joint_terms(i: int) -> None:
        M, C, J, dJ, G, xdot, x, R = current[0]
        terms.M, terms.C, terms.J, terms.dJ = M[i], C[i], J[i], dJ[i]
        terms.G, terms.xdot, terms.x, terms.rotation = G[i], xdot[i], x[i], R[i]

    if isinstance(task, JointTask):
        def joint_update(q: np.ndarray, v: np.ndarray) -> None:
            if q is not measured[0] or v is not measured[1]:
                return python_update(q, v)
            joint_terms(measured[2] % chunk)
            task.x, task.xdot = q, v
            return None

        task.update = joint_update  # type: ignore[method-assign]
        return shapes, allocate
    space = task.space

    def task_update(q: np.ndarray, v: np.ndarray) -> None:
        if q is not measured[0] or v is not measured[1]:
            return python_update(q, v)
        i = measured[2] % chunk
        joint_terms(i)
        J, Jinv_T, M_T, C_T, G_T, scalars = current[1]
        space.J, space.Jinv_T, space.M_T, space.C_T, space.G_T = J[i], Jinv_T[i], M_T[i], \
            C_T[i], G_T[i]
        space.sigma_min, space.damping = scalars[i].tolist()
        coupling = current[2]
        if coupling is not None:
            space.coupling = coupling[i]
        return None

    task.update = task_update  # type: ignore[method-assign]
    return shapes, allocate


def _read_only(array: np.ndarray) -> np.ndarray:
    """A read-only view of ``array`` (which stays writable: the loop writes into it)."""
    view = array.view()
    view.flags.writeable = False
    return view
