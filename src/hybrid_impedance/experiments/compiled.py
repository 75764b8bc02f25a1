"""The compiled engine: the closed loop of :class:`~hybrid_impedance.plant.simulation.Simulator`
with the ABSMC-PID law, in C++ (the optional ``hybrid_impedance_engine`` extension, built from
this repository's ``engine/`` with ``pip install ./engine``).

It runs a scenario the Python engine would run, with the same result: the scenario is built as
for the Python engine (:meth:`Scenario.build`: the plant with its payload, the controller's
model, the validated gains), the Pinocchio models cross to C++ through their serialisation, the
log is the :class:`~hybrid_impedance.plant.simulation.RunLog` the Python engine fills (the C++
loop writes into its arrays), and the result and a divergence are made by the same
:class:`Simulator` methods. The sensor noise is drawn here, from the scenario's seeded generator
and in the order the Python sensors draw it (per control step: the joint-position noise, then
the force noise; one position sample before the first step), and handed over as arrays.

What it runs, and what :meth:`CompiledEngine.unsupported` refuses (``"auto"`` then falls back
to Python): every controller the toolkit ships, each class itself (not a subclass), with its
diagnostics: the :class:`~hybrid_impedance.control.absmc_pid.ABSMCPIDParams` controller with
every option it has, the contact-aware ones (:mod:`~hybrid_impedance.control.contact_aware`)
included, on an end-effector task (:class:`EndEffectorPosition`, p = 3, or
:class:`EndEffectorPose`, p = 6) or the joint task (:class:`JointPositions`, p = n); the two
impedance baselines (:class:`~hybrid_impedance.control.baselines.CartesianImpedanceParams`,
:class:`~hybrid_impedance.control.baselines.OperationalSpaceParams`) on an end-effector task;
and the three joint-space baselines
(:class:`~hybrid_impedance.control.baselines.ComputedTorqueParams`,
:class:`~hybrid_impedance.control.baselines.YangParams`,
:class:`~hybrid_impedance.control.baselines.IADSCParams`) on the joint task. Any robot (the
joint task: revolute and prismatic joints only, as in Python), payload, reference, box
obstacles, sensors, torque limits and either integrator. Which fields of those classes it
runs is declared next to each field (``Annotated[..., COMPILED]``,
:mod:`~hybrid_impedance.model.engine_support`) and checked on the scenario's values: a field
without the declaration (an option added to one of those classes after the engine was
written) runs at its default and is refused by name at any other value.
"""

from __future__ import annotations

import time
from types import ModuleType
from typing import Any

import numpy as np

from ..control.absmc_pid import ABSMCPID, ABSMCPIDParams
from ..control.base import ControllerParams
from ..control.baselines import (
    IADSC,
    CartesianImpedanceParams,
    ComputedTorque,
    ComputedTorqueParams,
    IADSCParams,
    OperationalSpaceParams,
    YangDOB,
    YangParams,
)
from ..control.baselines._impedance_law import ImpedanceLaw, ImpedanceLawParams
from ..control.contact_aware import (
    ApproachShaping,
    ApproachSurface,
    ContactSelection,
    IntegralManagement,
)
from ..control.impedance import Impedance, VariableC2
from ..control.tasks import (
    EndEffectorPose,
    EndEffectorPosition,
    EndEffectorTask,
    JointPositions,
    JointTask,
)
from ..control.taskspace import SingularityRobustDamping
from ..model.engine_support import unsupported_value
from ..model.interfaces import FloatArray
from ..model.validation import as_vector
from ..plant.contact import BoxObstacle
from ..plant.result import SimulationResult
from ..plant.sensors import SensorParams
from ..plant.simulation import ProgressCallback, SimulationParams, Simulator, Viewer
from .scenario import Scenario

__all__ = ["CLASSES", "CONTROLLERS", "CompiledEngine", "load", "loop_config"]

CONTROLLERS: dict[type, str] = {ABSMCPIDParams: "absmc-pid",
                                CartesianImpedanceParams: "cartesian-impedance",
                                OperationalSpaceParams: "operational-space",
                                ComputedTorqueParams: "computed-torque",
                                YangParams: "yang",
                                IADSCParams: "iadsc"}
"""The controllers the compiled engine runs (the classes themselves, not subclasses), each with
the name the extension knows it by."""

CLASSES: frozenset[type] = frozenset({
    Scenario, *CONTROLLERS, Impedance, VariableC2, ContactSelection, IntegralManagement,
    ApproachShaping, ApproachSurface, EndEffectorPosition, EndEffectorPose, JointPositions,
    SingularityRobustDamping, BoxObstacle, SensorParams, SimulationParams})
"""The parameter classes the compiled engine runs, exactly (a user's subclass may change what
a method does). Which of their fields it runs is declared next to each field
(:mod:`~hybrid_impedance.model.engine_support`): a field not declared ``COMPILED`` must hold
its default."""


class CompiledEngine:
    """The engine ``"compiled"`` (see :mod:`~hybrid_impedance.experiments.engines`).

    Parameters
    ----------
    module : the loaded ``hybrid_impedance_engine`` extension.
    """

    name = "compiled"
    ignored = ("mujoco",)
    """The MuJoCo plant's settings: read by the ``"mujoco"`` engine only."""

    def __init__(self, module: ModuleType) -> None:
        self.module = module

    def unsupported(self, scenario: Scenario) -> str | None:
        """None if the compiled engine runs ``scenario`` as the Python engine would, else one
        line saying what it does not run (a class, or a field's value; see :data:`CLASSES`)."""
        return unsupported_value(scenario, self.name, CLASSES)

    def run(self, scenario: Scenario, progress: ProgressCallback | None,
            viewer: Viewer | None, memory_limit: int | str | None,
            note: str | None = None) -> SimulationResult:
        """Run ``scenario`` (which :meth:`unsupported` accepts) from rest at its q0 (``note``:
        see :class:`~hybrid_impedance.experiments.engines.Engine`).

        Raises
        ------
        ResourceLimitError
            If the log and the pre-drawn noise would need more memory than the limit.
        SimulationDiverged
            As the Python engine does, with the samples until then in ``.result``.
        """
        simulator, q0 = scenario.build(self.name, note)
        controller, task = simulator.controller, getattr(simulator.controller, "task", None)
        assert isinstance(controller, (ABSMCPID, ImpedanceLaw, ComputedTorque, YangDOB, IADSC))
        assert isinstance(task, (EndEffectorTask, JointTask))
        prm, sensors = simulator.params, simulator.sensors.params
        n, steps = simulator.plant.nv, prm.steps
        noise_bytes = 8 * ((n if sensors.position_noise else 0)
                           + (3 if sensors.force_noise else 0))
        q, v, run = simulator.prepare(q0, None, memory_limit, extra_bytes_per_step=noise_bytes)
        arrays: dict[str, np.ndarray] = {**run.series, **run.diagnostics,
                                         "contact_face": run.faces}
        for name, series in (("ref_x", run.ref_x), ("ref_v", run.ref_v), ("ref_a", run.ref_a)):
            arrays[name] = np.ascontiguousarray(series, dtype=float)
        arrays.update(_noise(simulator, steps))
        loop = self.module.ClosedLoop(loop_config(
            self.module, **_controller(self.module, simulator, scenario.controller, controller,
                                       task),
            arrays=arrays,
            boxes=[(*ob.center, *ob.half_extents, ob.stiffness, ob.damping)
                   for ob in simulator.contact.obstacles],
            time_constant=sensors.velocity_time_constant, torque_limit=simulator.torque_limit,
            steps=steps, substeps=prm.substeps, physics_dt=prm.physics_dt,
            control_dt=prm.control_dt, rk4=prm.integrator == "rk4",
            max_joint_speed=prm.max_joint_speed, q0=q, v0=v))
        report_every = max(steps // 100, 1)
        chunk = 1 if viewer is not None else report_every
        started = time.perf_counter()
        while loop.done < steps:
            finite = loop.advance(min(loop.done + chunk, steps))
            k = loop.done - 1
            if viewer is not None:
                viewer.update(float(run.t[k]), run.series["q"][k], run.series["x"][k],
                              run.series["force"][k])
            if not finite:
                raise simulator.diverged(run, loop.done, started, loop.speed)
            if progress is not None and loop.done % report_every == 0:
                progress(float(run.t[k] + prm.control_dt), prm.duration)
        return simulator.result(run, steps, started)


def _controller(module: ModuleType, simulator: Simulator, params: ControllerParams,
                controller: ABSMCPID | ImpedanceLaw | ComputedTorque | YangDOB | IADSC,
                task: EndEffectorTask | JointTask) -> dict[str, Any]:
    """The models, task, gains and options of the controller ``params`` built as the extension
    takes them."""
    model, plant = task.robot, simulator.plant
    p = controller.dim
    gains: dict[str, Any]
    estimate, exact_c2_rate = None, False
    if isinstance(params, ABSMCPIDParams):
        gains = params.vectors(p)
        estimate, exact_c2_rate = params.inertia_estimate, params.exact_c2_rate
    elif isinstance(params, ImpedanceLawParams):          # M_d, B_d, K_d of (3.48)
        gains = {f"impedance_{name}": as_vector(f"impedance {name}",
                                                getattr(params.impedance, name), p)
                 for name in ("inertia", "damping", "stiffness")}
    else:                                                 # a joint-space baseline
        gains = {name: as_vector(name, getattr(params, name), p) if check.kind == "diagonal"
                 else [getattr(params, name)]                # a time constant, s: a 1-vector
                 for name, check in params.checks().items()}
    posture = getattr(params, "posture", None)
    if model.nv > p:                                      # μ_N and Nᵀ τ_0 (control/posture.py)
        assert isinstance(params, (ABSMCPIDParams, ImpedanceLawParams))
        gains["posture_stiffness"] = as_vector("posture_stiffness", params.posture_stiffness,
                                               model.nv)
        gains["posture_damping"] = as_vector("posture_damping", params.posture_damping, model.nv)
    fields: dict[str, Any] = {}
    if isinstance(task, EndEffectorTask):                 # the joint task has no task space
        damping = task.space.damping_law
        fields["damping"] = (damping.threshold, damping.max_damping)
    return dict(plant=plant.model.saveToString(), model=model.model.saveToString(),
                frame=model.ee_id, p=p, nq=model.nq, n=model.nv,
                joint_task=isinstance(task, JointTask),
                gains={k: np.asarray(g, dtype=float) for k, g in gains.items()},
                exact_c2_rate=exact_c2_rate,
                inertia_estimate=None if estimate is None else np.asarray(estimate, dtype=float),
                posture=None if posture is None else np.asarray(posture),
                contact_aware=_contact_aware(module, params),
                controller=CONTROLLERS[type(params)], **fields)


def _contact_aware(module: ModuleType, params: ControllerParams) -> Any:
    """ABSMC-PID's contact-aware options (validated by their classes) as the extension's
    ``ContactAware``, each None where it is off (all of them for another controller)."""
    selection, integral, approach = (getattr(params, name, None) for name in
                                     ("contact_selection", "integral", "approach"))
    return module.ContactAware(
        selection=None if selection is None else module.ContactSelection(
            selection.force_on, selection.force_off, selection.dwell, selection.stiffen_from,
            selection.stiffen_rate),
        integral=None if integral is None else module.IntegralManagement(
            integral.windup_limit, getattr(module.AtTouch, integral.at_touch)),
        approach=None if approach is None else module.ApproachShaping(
            [module.ApproachSurface(face.axis, face.normal, face.position)
             for face in approach.surfaces], approach.contact_speed, approach.time_constant))


def loop_config(module: ModuleType, **fields: Any) -> Any:
    """The extension's ``LoopConfig`` with ``fields`` set by name: a name it does not have is an
    AttributeError, a field left out keeps a value the extension refuses (but for the law's
    own defaults). The fields, in SI units: the serialised ``plant`` and ``model``, ``frame``,
    ``p``, ``nq``, ``n``, ``joint_task`` (the joint task, p = n; else an end-effector task),
    ``gains``, ``exact_c2_rate``, ``inertia_estimate`` (kg), ``posture`` (rad), ``damping``
    (threshold m/rad, max_damping m²; an end-effector task's only), ``boxes``,
    ``time_constant`` (s), ``arrays``, ``torque_limit`` (N·m), ``steps``, ``substeps``,
    ``physics_dt`` and ``control_dt`` (s), ``rk4``, ``max_joint_speed`` (rad/s), ``q0`` (rad),
    ``v0`` (rad/s), ``contact_aware`` (the extension's ``ContactAware``; all off if left out)
    and ``controller`` (a name in :data:`CONTROLLERS`)."""
    config = module.LoopConfig()
    for name, value in fields.items():
        setattr(config, name, value)
    return config


def _noise(simulator: Simulator, steps: int) -> dict[str, FloatArray]:
    """The sensor noise of a whole run, drawn from the scenario's generator in the order the
    Python sensors draw it: a position sample at reset, then per control step a position
    sample (U(±a) per joint, rad) and a force sample (N(0, σ²) per axis, N)."""
    sensors = simulator.sensors
    a, sigma, n, rng = sensors.params.position_noise, sensors.params.force_noise, sensors.n, \
        sensors.rng
    if not sigma:
        return {"position_noise": rng.uniform(-a, a, (steps + 1, n))} if a else {}
    position = np.zeros((steps + 1, n))
    force = np.zeros((steps, 3))
    if a:
        position[0] = rng.uniform(-a, a, n)
    for k in range(steps):
        if a:
            position[k + 1] = rng.uniform(-a, a, n)
        force[k] = rng.normal(0.0, sigma, 3)
    return {"position_noise": position, "force_noise": force} if a else {"force_noise": force}


# 5: the joint task and the joint-space baselines, the diagnostics by name
API_VERSION = 5
"""The extension's interface this module speaks: 2 checks every argument against the models it
loads and lets two threads advance one loop (an extension of 1 trusted them); 3 runs the
contact-aware options and the two impedance baselines; 4 takes one :func:`loop_config`
instead of 25 arguments, binds the loop's pieces on their own, reports the series a loop
writes (``ClosedLoop.writes``) and refuses an array it does not know; 5 runs the joint task
(``joint_task``) and the three joint-space baselines, logs each diagnostic a law declares by
its name, binds any controller's step (``Controller``) and times the floor with or without
the controller's model pass."""


def load() -> CompiledEngine:
    """The compiled engine; ImportError if the extension is not installed, or is older than
    :data:`API_VERSION`."""
    import hybrid_impedance_engine

    found = getattr(hybrid_impedance_engine, "API_VERSION", 1)
    if found < API_VERSION:
        raise ImportError(f"the installed extension has interface {found}, this toolkit needs "
                          f"{API_VERSION}; rebuild it (pip install ./engine)")
    return CompiledEngine(hybrid_impedance_engine)
