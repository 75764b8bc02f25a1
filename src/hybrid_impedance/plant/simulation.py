"""Fixed-step closed-loop simulation of a plant, its sensors, contact and a controller.

Per control period Δt_c (zero-order hold of τ), the simulator

1. evaluates the plant's end-effector point and the contact force F_e at the true state,
2. samples the sensors (noisy q, pseudo-differentiated v, measured F_e),
3. asks the controller for τ and logs the step,
4. integrates the plant ``M q̈ + C q̇ + G + f(q̇) = τ − Jᵀ F_e`` (Pinocchio ABA) over Δt_c in
   physics steps of Δt ≤ Δt_c, by semi-implicit Euler or classical RK4, with the contact force
   re-evaluated at every step (every RK4 stage).

Time series are logged at the control instants, so metrics computed from them have the control
period as sample period.

The loop (:meth:`Simulator.run`) is written once, over a small :class:`Physics` interface:
steps 1 and 4 are the plant's (:class:`PinocchioPhysics` here; MuJoCo's in
:mod:`~hybrid_impedance.plant.mujoco.simulator`), and sensing, control, logging, the
divergence check, progress and the result are the loop's, whichever plant runs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Protocol

import numpy as np

from ..model.engine_support import COMPILED
from ..model.errors import (
    Argument,
    HybridImpedanceError,
    ParameterError,
    ReferenceSpaceError,
    one_line,
)
from ..model.interfaces import Controller, FloatArray, Reference, TaskCoordinates, Trajectory
from ..model.resources import PHYSICS_STEPS, SUBSTEPS, check_memory, check_work
from ..model.robot import Robot
from ..model.validation import positive_scalar
from .contact import ContactModel
from .contract import checker, declared, dimension, is_shipped, read_only, step_budget
from .integrators import INTEGRATORS, stable_physics_dt
from .result import SimulationResult
from .sensors import Sensors

__all__ = ["Physics", "PinocchioPhysics", "RunLog", "SimulationParams", "SimulationResult",
           "SimulationDiverged", "Simulator", "Viewer", "sample_reference", "stable_physics_dt"]

Integrator = Literal["semi-implicit-euler", "rk4", "implicit", "implicitfast"]
INTEGRATOR_NAMES = ("semi-implicit-euler", "rk4", "implicit", "implicitfast")
"""Every ``SimulationParams.integrator``; the last two are MuJoCo's only."""


@dataclass(frozen=True)
class SimulationParams:
    """Time stepping.

    Parameters
    ----------
    duration : simulated time, s.
    physics_dt : plant integration step Δt, s (≤ control_dt, dividing it), of whichever plant
        runs the scenario (the Python plant, or MuJoCo with ``engine="mujoco"``).
    control_dt : control period Δt_c, s.
    integrator : ``"semi-implicit-euler"`` (v += Δt q̈, then q += Δt v; MuJoCo's Euler, which
        also treats the joint damping implicitly) or ``"rk4"`` (classical fourth order);
        ``"implicit"`` and ``"implicitfast"`` are MuJoCo's integrators implicit in the
        velocity-dependent forces, which only ``engine="mujoco"`` runs.
    max_joint_speed : |q̇| above which the run is declared diverged, rad/s.
    seed : seed of the random generator for all sensor noise.
    """

    duration: Annotated[float, COMPILED] = 10.0
    physics_dt: Annotated[float, COMPILED] = 0.0005
    control_dt: Annotated[float, COMPILED] = 0.001
    integrator: Annotated[Integrator, COMPILED] = "semi-implicit-euler"
    max_joint_speed: Annotated[float, COMPILED] = 50.0
    seed: Annotated[int, COMPILED] = 0

    def __post_init__(self) -> None:
        for name in ("duration", "physics_dt", "control_dt", "max_joint_speed"):
            object.__setattr__(self, name, positive_scalar(name, getattr(self, name)))
        if self.physics_dt > self.control_dt * (1 + 1e-9):
            raise ParameterError(
                f"physics_dt = {self.physics_dt} s is larger than control_dt = "
                f"{self.control_dt} s; the plant must be integrated at least as finely as the "
                "controller runs (lower physics_dt or raise control_dt)")
        ratio = self.control_dt / self.physics_dt
        if abs(ratio - round(ratio)) > 1e-6:
            raise ParameterError(f"control_dt / physics_dt = {ratio:.6g} must be an integer")
        if isinstance(self.seed, (bool, np.bool_)) or not isinstance(self.seed, (int, np.integer)) \
                or self.seed < 0:
            raise ParameterError(f"seed must be a non-negative integer, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))
        if self.duration < self.control_dt * (1 - 1e-9):
            raise ParameterError(f"duration = {self.duration:g} s is shorter than one control "
                                 f"period ({self.control_dt:g} s): nothing would be simulated")
        if self.integrator not in INTEGRATOR_NAMES:
            raise ParameterError(f"integrator must be one of {', '.join(INTEGRATOR_NAMES)}, "
                                 f"got {self.integrator!r}")

    @property
    def substeps(self) -> int:
        return round(self.control_dt / self.physics_dt)

    @property
    def steps(self) -> int:
        """Number of control steps."""
        return int(math.floor(self.duration / self.control_dt + 1e-9))


DURATION = Argument("duration", text="the duration")
"""The run's duration, as a budget's message names it (the command line: ``--duration``)."""


class SimulationDiverged(HybridImpedanceError, RuntimeError):
    """The simulation produced a non-finite state or a joint speed above the bound.

    Attributes
    ----------
    time : simulated time at which it was detected, s.
    reason : what diverged.
    result : the run up to (and including) the last finite sample.
    """

    def __init__(self, time: float, reason: str, result: SimulationResult) -> None:
        super().__init__(f"simulation diverged at t = {time:.4f} s: {reason}. The run up to "
                         "then is in this exception's .result; check the gains, the velocity "
                         "filter time constant (docs/method.md §9) and physics_dt")
        self.time, self.reason, self.result = time, reason, result


ProgressCallback = Callable[[float, float], None]


class Viewer(Protocol):
    """Anything the simulator can show the true state to at every control step."""

    def update(self, t: float, q: FloatArray, x: FloatArray, force: FloatArray) -> None: ...


class Physics(Protocol):
    """What the closed loop needs of a plant: its true state at the control instants and its
    motion over one control period under a held torque.

    Attributes
    ----------
    nonfinite : how a non-finite state is reported, e.g. "the joint state became non-finite
        (NaN or inf)".
    """

    nonfinite: str

    def reset(self, q: FloatArray, v: FloatArray) -> None:
        """Start from joint positions q (rad) and velocities v (rad/s)."""
        ...

    def sense(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, np.ndarray]:
        """At the current instant: the true q and v, the end-effector point x (m, world), the
        contact force F_e on the environment (N, world) and each obstacle's contact face (−1 for
        none). The arrays may be the plant's own buffers, valid until :meth:`advance`."""
        ...

    def advance(self, tau: FloatArray) -> float:
        """Move the plant over one control period under the torque τ (N·m, held); returns
        max |q̇| after it (rad/s; NaN for a non-finite state)."""
        ...


class PinocchioPhysics:
    """Our plant: ``M q̈ + C q̇ + G + f(q̇) = τ − Jᵀ F_e`` (Pinocchio's ABA), integrated over each
    control period in ``params.substeps`` steps of ``params.physics_dt`` by the scenario's
    integrator, with the contact force evaluated again at every step (every RK4 stage).

    Parameters
    ----------
    plant : the simulated robot.
    contact : the obstacles.
    params : time stepping (the integrator must be one of ours, see :meth:`Simulator.prepare`).
    """

    nonfinite = "the joint state became non-finite (NaN or inf)"

    def __init__(self, plant: Robot, contact: ContactModel, params: SimulationParams) -> None:
        self.plant, self.contact = plant, contact
        self._step = INTEGRATORS[params.integrator]
        self._substeps, self._h = params.substeps, params.physics_dt
        self._F = np.zeros(3)
        self.q: FloatArray = np.zeros(plant.nq)
        self.v: FloatArray = np.zeros(plant.nv)
        self._J: FloatArray = np.zeros((3, plant.nv))

    def reset(self, q: FloatArray, v: FloatArray) -> None:
        self.q, self.v = q, v

    def _acceleration(self, qs: FloatArray, vs: FloatArray, tau: FloatArray) -> FloatArray:
        """q̈ of the plant under τ and the contact force at (qs, vs)."""
        plant, F = self.plant, self._F
        xs, Js = plant.point_kinematics(qs)
        self.contact.force(xs, Js @ vs, F)
        return plant.forward_dynamics(qs, vs, tau - Js.T @ F)

    def sense(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, np.ndarray]:
        q, v, F = self.q, self.v, self._F
        x, J = self.plant.point_kinematics(q)
        self.contact.force(x, J @ v, F)
        self._J = J
        return q, v, x, F, self.contact.faces

    def advance(self, tau: FloatArray) -> float:
        q, v, plant, step = self.q, self.v, self.plant, self._step
        acceleration, integrate, h = self._acceleration, plant.integrate, self._h
        a = plant.forward_dynamics(q, v, tau - self._J.T @ self._F)   # the sensed state's
        for j in range(self._substeps):
            if j:
                a = acceleration(q, v, tau)
            q, v = step(acceleration, integrate, q, v, tau, h, a)
        self.q, self.v = q, v
        return float(np.max(np.abs(v)))


class Simulator:
    """Closed loop of a plant, sensors, contact model and controller.

    Parameters
    ----------
    plant : the simulated robot (true masses, payload).
    controller : any :class:`~hybrid_impedance.model.interfaces.Controller`.
    sensors : the sensor suite (owns the random generator).
    contact : the obstacles.
    trajectory : the task reference, in the task's coordinates.
    params : time stepping.
    task : the task's coordinates and error at the true state, for the log, and the
        reference's rates in the task's velocity, for the controller
        (a :class:`~hybrid_impedance.control.tasks.TaskSpec`).
    metadata : JSON-serialisable description stored with the result (e.g. the scenario).
    torque_limit : (n,) actuator effort limits (N·m) the command is clipped at, or None for
        ideal actuators.
    """

    def __init__(self, plant: Robot, controller: Controller, sensors: Sensors,
                 contact: ContactModel, trajectory: Trajectory, params: SimulationParams,
                 task: TaskCoordinates, metadata: dict[str, Any] | None = None,
                 torque_limit: FloatArray | None = None) -> None:
        self.plant, self.controller, self.sensors = plant, controller, sensors
        self.contact, self.trajectory, self.params = contact, trajectory, params
        self.task = task
        self.metadata = dict(metadata or {})
        if torque_limit is not None:
            torque_limit = np.asarray(torque_limit, dtype=float)
            if torque_limit.shape != (plant.nv,) or np.any(torque_limit <= 0):
                raise ParameterError(f"torque_limit must be {plant.nv} positive numbers, got "
                                     f"{torque_limit.tolist()}; check the URDF effort limits")
        self.torque_limit = torque_limit
        self.step_budget: float | None = None
        """Wall-clock seconds a step of a user's controller may take (None: ``HI_STEP_BUDGET``
        or none; :mod:`~hybrid_impedance.plant.contract`)."""

    def run(self, q0: FloatArray | tuple[float, ...], v0: FloatArray | None = None,
            progress: ProgressCallback | None = None, viewer: Viewer | None = None,
            memory_limit: int | str | None = None) -> SimulationResult:
        """Simulate from (q0, v0) for ``params.duration`` seconds.

        Parameters
        ----------
        q0, v0 : initial joint positions (rad) and velocities (rad/s, default rest).
        progress : called as ``progress(t, duration)`` about a hundred times during the run.
        viewer : any object with ``update(t, q, x, force)``, called at every control step with
            the true state (e.g. :class:`~hybrid_impedance.present.viz.LiveViewer`, which draws only
            at its own frame rate of simulated time).
        memory_limit : bytes (or a size such as "2G") the run's log may take; default half of
            the available memory or ``HI_MEMORY_LIMIT`` (:mod:`~hybrid_impedance.model.
            resources`). The log is estimated, and refused above it, before it is allocated.

        Raises
        ------
        ResourceLimitError
            If the log would need more memory than the limit.
        SimulationDiverged
            On a non-finite state or |q̇| > ``params.max_joint_speed``; its ``.result`` holds
            the samples computed until then.
        """
        prm = self.params
        q, v, run = self.prepare(q0, v0, memory_limit, python_plant=self.python_plant)
        physics = self.physics(q)
        steps, t, bound = prm.steps, run.t, prm.max_joint_speed
        physics.reset(q, v)
        self.sensors.reset(q)
        self.controller.reset()
        report_every = max(steps // 100, 1)
        control = self.control_step(run, viewer)
        sense, advance = physics.sense, physics.advance
        started = time.perf_counter()
        for k in range(steps):
            q, v, x, F, faces = sense()
            speed = advance(control(k, q, v, x, F, faces))
            if not (speed <= bound):                    # also catches NaN
                raise self.diverged(run, k + 1, started, speed, physics.nonfinite)
            if progress is not None and (k + 1) % report_every == 0:
                progress(float(t[k] + prm.control_dt), prm.duration)
        return self.result(run, steps, started)

    @property
    def physics_step(self) -> float:
        """The plant's integration step, s (``params.physics_dt``)."""
        return self.params.physics_dt

    python_plant = True
    """Whether :meth:`physics` integrates our plant (see :meth:`prepare`)."""

    def physics(self, q0: FloatArray) -> Physics:
        """The plant's physics for a run from q0 (rad): our :class:`PinocchioPhysics`; another
        plant's simulator returns its own (and refuses a start it cannot run, with a
        ParameterError)."""
        return PinocchioPhysics(self.plant, self.contact, self.params)

    def control_step(self, run: RunLog, viewer: Viewer | None
                     ) -> Callable[[int, FloatArray, FloatArray, FloatArray, FloatArray,
                                    np.ndarray], FloatArray]:
        """The part of control step k every engine's loop shares: sense the true state (q, v)
        with the end-effector point x and the contact force F_e (faces: the obstacles' contact
        faces), step the controller, clip τ at the torque limits, log the step into ``run``
        and show it to the viewer; returns the applied τ. Made once per run (its closure
        keeps the hot loop free of attribute look-ups)."""
        controller, sensors, limit = self.controller, self.sensors, self.torque_limit
        n, p = self.plant.nv, dimension(controller)
        t, ref_x, ref_v, ref_a, log, faces = (run.t, run.ref_x, run.ref_v, run.ref_a, run.series,
                                              run.faces)
        step = checker(controller, n, p, step_budget(self.step_budget))    # the contract
        guarded = not is_shipped(controller)
        for reference in (ref_x, ref_v, ref_a):     # the controller sees read-only rows
            reference.setflags(write=False)
        diagnostic_logs = tuple(run.diagnostics.items())
        lq, lv, lqm, lvm, ltau, lapp, lx, lf, lfc = (log[k] for k in (
            "q", "v", "q_measured", "v_measured", "tau", "tau_applied", "x", "force",
            "force_command"))

        def control(k: int, q: FloatArray, v: FloatArray, x: FloatArray, F: FloatArray,
                    faces_now: np.ndarray) -> FloatArray:
            meas = sensors.measure(t[k], q, F)
            lqm[k], lvm[k] = meas.q, meas.v
            if guarded:                            # logged first, then shown read-only
                meas = read_only(meas)
            out = step(k, meas, Reference(ref_x[k], ref_v[k], ref_a[k]))
            tau = out.tau if limit is None else np.clip(out.tau, -limit, limit)
            lq[k], lv[k], ltau[k], lapp[k] = q, v, out.tau, tau
            lx[k], lf[k], lfc[k] = x, F, out.force_command
            for name, series in diagnostic_logs:
                series[k] = out.diagnostics[name]
            faces[k] = faces_now
            if viewer is not None:
                viewer.update(t[k], q, x, F)
            return tau

        return control

    def prepare(self, q0: FloatArray | tuple[float, ...], v0: FloatArray | None = None,
                memory_limit: int | str | None = None, extra_bytes_per_step: int = 0,
                python_plant: bool = True) -> tuple[FloatArray, FloatArray, RunLog]:
        """Check a start and allocate the log of a run: the first part of :meth:`run`, shared
        with the other engines (:mod:`~hybrid_impedance.experiments.engines`).

        Parameters
        ----------
        q0, v0, memory_limit : as for :meth:`run`.
        extra_bytes_per_step : what else the run holds per control step (bytes), counted in
            the memory budget (e.g. an engine's pre-drawn sensor noise).
        python_plant : the run integrates our plant (Python or compiled): its integrator must
            be one of ours, with a step the joint friction allows; False for MuJoCo, whose
            plant checks its own.

        Returns
        -------
        (q0, v0, log) : the start as arrays (rad, rad/s) and the empty log.
        """
        prm, plant = self.params, self.plant
        n, nq, p = plant.nv, plant.nq, dimension(self.controller)
        q = np.array(q0, dtype=float)
        v = np.zeros(n) if v0 is None else np.array(v0, dtype=float)
        if q.shape != (nq,) or v.shape != (n,):
            raise ParameterError(f"q0 must have {nq} entries and v0 {n}")
        steps, h = prm.steps, prm.physics_dt
        if python_plant and prm.integrator not in INTEGRATORS:
            raise ParameterError(f"integrator {prm.integrator!r} is MuJoCo's; our plant "
                                 f"integrates with {' or '.join(map(repr, INTEGRATORS))}: run "
                                 "with engine='mujoco' or choose one of those")
        limit_dt = stable_physics_dt(plant, q) if python_plant else np.inf
        if h > limit_dt:
            raise ParameterError(
                f"physics_dt = {h:g} s is too large for {plant.name}'s joint friction: explicit "
                f"integration is unstable above {limit_dt:.3g} s at q0 (a light link with a "
                "large URDF <dynamics damping>); use a physics_dt that divides control_dt and "
                f"is below {limit_dt:.3g} s")
        substeps = round(prm.control_dt / self.physics_step)
        check_work(f"a control step of {prm.control_dt:g} s at a physics step of "
                   f"{self.physics_step:g} s", substeps,
                   "raise the physics step (dividing control_dt)", SUBSTEPS)
        check_work(f"a {prm.duration:g} s run at a physics step of {self.physics_step:g} s",
                   steps * substeps,
                   ("raise the physics step (dividing control_dt) or shorten ", DURATION),
                   PHYSICS_STEPS)
        diagnostics = declared(self.controller)
        check_memory(f"the log of a {prm.duration:g} s run ({steps} control steps)",
                     steps * (_bytes_per_step(nq, n, p, sum(diagnostics.values()),
                                              len(self.contact.obstacles))
                              + extra_bytes_per_step),
                     ("shorten ", DURATION, " or raise control_dt"), memory_limit)
        t = np.arange(steps) * prm.control_dt
        ref_x, ref_v, ref_a = sample_reference(self.trajectory, t, f"the controller's task of "
                                               f"{plant.name}",
                                               tuple(self.task.axis_names(plant))[:p], p)
        ref_v, ref_a = self.task.reference_rates(ref_x, ref_v, ref_a)
        _check_rates(self.task, ref_v, ref_a, ref_x.shape)
        series: dict[str, FloatArray] = {name: np.zeros((steps, nq))
                                         for name in ("q", "q_measured")}
        series.update({name: np.zeros((steps, n)) for name in ("v", "v_measured", "tau",
                                                               "tau_applied")})
        series.update(x=np.zeros((steps, 3)), force=np.zeros((steps, 3)),
                      force_command=np.zeros((steps, p)))
        logs: dict[str, FloatArray] = {name: np.zeros((steps, size))
                                       for name, size in diagnostics.items()}
        faces = np.full((steps, len(self.contact.obstacles)), -1, dtype=np.int8)
        return q, v, RunLog(t, ref_x, ref_v, ref_a, series, logs, faces)

    def result(self, run: RunLog, length: int, started: float) -> SimulationResult:
        """The result of the first ``length`` control steps of ``run``, with the task's
        coordinates and error at the true state and the run's metadata; ``started`` is the
        ``time.perf_counter()`` of the loop's start (for ``wall_time_s``)."""
        meta = dict(self.metadata)
        meta.update(control_dt=self.params.control_dt, physics_dt=self.params.physics_dt,
                    wall_time_s=round(time.perf_counter() - started, 3),
                    obstacles=[ob.name for ob in self.contact.obstacles],
                    task_axes=list(self.task.axis_names(self.plant)))
        arrays = {name: a[:length] for name, a in run.series.items()}
        reference = run.ref_x[:length]
        position = self.task.positions(self.plant, arrays["q"], arrays["x"])
        return SimulationResult(
            t=run.t[:length], task_position=position, task_reference=reference,
            task_error=self.task.errors(position, reference),
            contact_face=run.faces[:length],
            diagnostics={name: a[:length] for name, a in run.diagnostics.items()},
            metadata=meta, **arrays)

    def diverged(self, run: RunLog, length: int, started: float, speed: float,
                 nonfinite: str = PinocchioPhysics.nonfinite) -> SimulationDiverged:
        """The error for a run whose ``length``-th control step ended with max |q̇| =
        ``speed`` (rad/s; NaN for a non-finite state, reported as ``nonfinite``), with the
        samples until then."""
        prm = self.params
        reason = (f"joint speed {speed:.3g} rad/s exceeds max_joint_speed "
                  f"{prm.max_joint_speed:g} rad/s" if np.isfinite(speed) else nonfinite)
        return SimulationDiverged(float(run.t[length - 1] + prm.control_dt), reason,
                                  self.result(run, length, started))


def _check_rates(task: TaskCoordinates, velocities: Any, accelerations: Any,
                 shape: tuple[int, ...]) -> None:
    """Refuse, naming the task, reference rates from its ``reference_rates`` that are not
    float arrays of the positions' ``shape`` (a task of a user's own)."""
    if not all(isinstance(a, np.ndarray) and a.dtype == float and a.shape == shape
               for a in (velocities, accelerations)):
        found = " and ".join(f"{getattr(a, 'dtype', type(a).__name__)} {np.shape(a)}"
                             for a in (velocities, accelerations))
        raise ParameterError(f"{type(task).__name__}.reference_rates gave {found}; it must "
                             f"give two float arrays of the positions' shape {shape}")


@dataclass(frozen=True)
class RunLog:
    """The arrays of one run, allocated by :meth:`Simulator.prepare` and filled step by step.

    Attributes
    ----------
    t : (T,) control instants, s.
    ref_x, ref_v, ref_a : (T, p) the reference at t, its velocity and acceleration as the
        task measures its own (``TaskCoordinates.reference_rates``).
    series : the logged series of :class:`SimulationResult` by name (``q``, ``v``,
        ``q_measured``, ``v_measured``, ``tau``, ``tau_applied``, ``x``, ``force``,
        ``force_command``), each (T, ·).
    diagnostics : the controller's declared diagnostics, each (T, ·).
    faces : (T, n_obstacles) contact face per obstacle, −1 for none.
    """

    t: FloatArray
    ref_x: FloatArray
    ref_v: FloatArray
    ref_a: FloatArray
    series: dict[str, FloatArray]
    diagnostics: dict[str, FloatArray]
    faces: np.ndarray


_DERIVATIVES = ("positions", "velocities", "accelerations")


def sample_reference(trajectory: Trajectory, t: FloatArray, task: str, axes: tuple[str, ...],
                     p: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The reference's positions, velocities and accelerations at the times ``t`` (s), each
    checked to be (T, p) finite real floats before a run uses them.

    Parameters
    ----------
    trajectory : the reference.
    t : (T,) the times, s.
    task : the task for messages, e.g. "the task 'ee-position' of cool_arm_3dof".
    axes : the task's axis names, for messages.
    p : the task's size.

    Raises
    ------
    ReferenceSpaceError
        Naming the reference, what it gave and the size the task needs.
    """
    name = type(trajectory).__name__
    fix = f"give a reference of {p} coordinates"
    try:
        samples = trajectory.sample(t)
    except (ValueError, IndexError, TypeError) as err:
        raise ReferenceSpaceError(f"the reference {name} cannot be sampled ({one_line(err)}): "
                                  f"its fields do not fit {task}, of {p} coordinates "
                                  f"({', '.join(axes)}); {fix}") from None
    if not (isinstance(samples, (tuple, list)) and len(samples) == 3):
        raise ReferenceSpaceError(f"the reference {name}'s sample(t) returned a "
                                  f"{type(samples).__name__}, not (positions, velocities, "
                                  "accelerations)")
    out = []
    for what, value in zip(_DERIVATIVES, samples, strict=True):
        array = np.asarray(value) if isinstance(value, np.ndarray) else None
        if array is None or array.dtype.kind not in "fiu" or array.ndim != 2:
            shape = getattr(value, "shape", None)
            raise ReferenceSpaceError(f"the reference {name} gave its {what} as a "
                                      f"{type(value).__name__} of shape {shape}, not an array "
                                      "of real numbers with one row per time")
        if array.shape[1] != p:
            raise ReferenceSpaceError(f"the reference has {array.shape[1]} coordinates but "
                                      f"{task} has {p} ({', '.join(axes)}); {fix}")
        if len(array) != len(t):
            raise ReferenceSpaceError(f"the reference {name} gave {len(array)} rows of {what} "
                                      f"for {len(t)} time(s); sample(t) gives one row per "
                                      "time")
        array = array.astype(np.float64, copy=False)
        bad = np.flatnonzero(~np.isfinite(array).all(axis=1))
        if bad.size:
            raise ReferenceSpaceError(f"the reference {name}'s {what} are not finite at t = "
                                      f"{t[bad[0]]:g} s; give a finite reference")
        out.append(array)
    return out[0], out[1], out[2]


def _bytes_per_step(nq: int, n: int, p: int, diagnostics: int, obstacles: int) -> int:
    """Bytes the log and the result hold per control step: t; q and q_measured (nq each); v,
    v_measured, tau, tau_applied (n each); x and force (3 each); the reference's position,
    velocity and acceleration and force_command, task position and error (p each); the
    diagnostics; one contact face per obstacle."""
    return 8 * (1 + 2 * nq + 4 * n + 6 + 6 * p + diagnostics) + obstacles
