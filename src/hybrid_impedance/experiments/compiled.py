"""The compiled engine: the closed loop of :class:`~hybrid_impedance.plant.simulation.Simulator`
with every shipped control law, in C++ (the optional ``hybrid_impedance_engine`` extension,
built from this repository's ``engine/`` with ``pip install ./engine``).

It runs a scenario the Python engine would run, with the same result: the scenario is built as
for the Python engine (:meth:`Scenario.build`: the plant with its payload, the controller's
model, the validated gains), the Pinocchio models cross to C++ through their serialisation, the
log is the :class:`~hybrid_impedance.plant.simulation.RunLog` the Python engine fills (the C++
loop writes into its arrays), and the result and a divergence are made by the same
:class:`Simulator` methods. The sensor noise is drawn here, from the scenario's seeded generator
and in the order the Python sensors draw it (per control step: the joint-position noise, then
the force noise; one position sample before the first step), and handed over as arrays.

Any other controller (a user's class, or a subclass of a shipped one) runs in Python on the C++
loop (:data:`PYTHON_LAW`, :class:`~.python_law.PythonLaw`): the same run as the Python
engine's, with any task. What it runs in C++ (:data:`COMPILED_LAW`), and what
:meth:`CompiledEngine.unsupported` refuses (``"auto"`` then falls back to Python): every
controller the toolkit ships, each class itself (not a subclass), with its diagnostics: the
:class:`~hybrid_impedance.control.absmc_pid.ABSMCPIDParams` controller with every option it has,
the contact-aware ones (:mod:`~hybrid_impedance.control.contact_aware`) included, on an
end-effector task (:class:`EndEffectorPosition`, p = 3, or :class:`EndEffectorPose`, p = 6) or
the joint task (:class:`JointPositions`, p = n); the two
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

import dataclasses
import reprlib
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
from ..control.baselines._impedance_law import ImpedanceLaw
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
from ..model.engine_support import fields_run_by, unsupported_value
from ..model.errors import ParameterError
from ..model.interfaces import FloatArray
from ..model.serialization import MAX_DEPTH
from ..plant.contact import BoxObstacle
from ..plant.contract import dimension
from ..plant.result import SimulationResult
from ..plant.sensors import SensorParams
from ..plant.simulation import ProgressCallback, SimulationParams, Simulator, Viewer
from .python_law import PythonLaw
from .scenario import Scenario

__all__ = ["CLASSES", "COMPILED_LAW", "CONTROLLERS", "PYTHON_LAW", "CompiledEngine",
           "load", "loop_config", "parameters"]

CONTROLLERS: tuple[type[ControllerParams], ...] = (
    ABSMCPIDParams, CartesianImpedanceParams, OperationalSpaceParams, ComputedTorqueParams,
    YangParams, IADSCParams)
"""The controllers the compiled engine runs (the classes themselves, not subclasses); the
extension knows each by its tag (``ABSMCPIDParams.tag``, ``"absmc-pid"``)."""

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
        line saying what it does not run (a class, or a field's value; see :data:`CLASSES`).
        A controller of a class not in :data:`CONTROLLERS` (a user's, a subclass of a shipped
        one) runs in Python on the compiled loop, with any task (:data:`PYTHON_LAW`)."""
        if self.path(scenario) == PYTHON_LAW:
            return unsupported_value(scenario, self.name, CLASSES, whole=_LAW_FIELDS)
        return unsupported_value(scenario, self.name, CLASSES)

    @staticmethod
    def path(scenario: Scenario) -> str:
        """How the compiled loop runs ``scenario``'s controller: :data:`COMPILED_LAW` (a class
        of :data:`CONTROLLERS`, in C++) or :data:`PYTHON_LAW` (any other, called from C++)."""
        return COMPILED_LAW if type(scenario.controller) in CONTROLLERS else PYTHON_LAW

    def run(self, scenario: Scenario, progress: ProgressCallback | None,
            viewer: Viewer | None, memory_limit: int | str | None,
            note: str | None = None) -> SimulationResult:
        """Run ``scenario`` (which :meth:`unsupported` accepts) from rest at its q0 (``note``:
        see :class:`~hybrid_impedance.experiments.engines.Engine`).

        Raises
        ------
        ParameterError
            If the extension refuses a value (its one-line message: a parameter by its path
            in the controller's tree, ``parameter 'variable_c2.eta[1]' must be finite and >
            0, got nan``).
        ResourceLimitError
            If the log and the pre-drawn noise would need more memory than the limit.
        SimulationDiverged
            As the Python engine does, with the samples until then in ``.result``.
        Exception
            Whatever a law written in Python raises in its step (a broken contract's
            :class:`~hybrid_impedance.model.errors.ControllerError` included, as the Python
            engine raises it), with the samples of the steps before in ``.partial_result``;
            a ``KeyboardInterrupt`` stops the run at the step it was in.
        """
        simulator, q0 = scenario.build(self.name, note)
        path = self.path(scenario)
        simulator.metadata["engine_path"] = path
        prm, sensors = simulator.params, simulator.sensors.params
        n, steps = simulator.plant.nv, prm.steps
        extra = 8 * ((n if sensors.position_noise else 0) + (3 if sensors.force_noise else 0)
                     + (3 if path == PYTHON_LAW else 0))       # the noise, the measured force
        q, v, run = simulator.prepare(q0, None, memory_limit, extra_bytes_per_step=extra)
        arrays: dict[str, np.ndarray] = {**run.series, **run.diagnostics,
                                         "contact_face": run.faces}
        for name, series in (("ref_x", run.ref_x), ("ref_v", run.ref_v), ("ref_a", run.ref_a)):
            arrays[name] = np.ascontiguousarray(series, dtype=float)
        arrays.update(_noise(simulator, steps))
        if path == PYTHON_LAW:
            arrays["measured_force"] = np.zeros((steps, 3))
            law = PythonLaw(simulator, run, arrays)
            controller_fields = _python_law(simulator, law)
        else:
            controller, task = simulator.controller, getattr(simulator.controller, "task", None)
            assert isinstance(controller, (ABSMCPID, ImpedanceLaw, ComputedTorque, YangDOB,
                                           IADSC))
            assert isinstance(task, (EndEffectorTask, JointTask))
            controller_fields = _controller(simulator, scenario.controller, controller, task)
        try:            # the extension's refusal of a value (a ValueError naming it), as ours
            loop = self.module.ClosedLoop(loop_config(
                self.module, **controller_fields, arrays=arrays,
                boxes=[(*ob.center, *ob.half_extents, ob.stiffness, ob.damping)
                       for ob in simulator.contact.obstacles],
                time_constant=sensors.velocity_time_constant,
                torque_limit=simulator.torque_limit, steps=steps, substeps=prm.substeps,
                physics_dt=prm.physics_dt, control_dt=prm.control_dt,
                rk4=prm.integrator == "rk4", max_joint_speed=prm.max_joint_speed, q0=q, v0=v))
        except ParameterError:
            raise
        except ValueError as err:
            raise ParameterError(str(err)) from None
        report_every = max(steps // 100, 1)
        chunk = 1 if viewer is not None else report_every
        started = time.perf_counter()
        while loop.done < steps:
            try:
                finite = loop.advance(min(loop.done + chunk, steps))
            except Exception as err:          # raised by a law written in Python, as it is
                err.partial_result = simulator.result(run, loop.done, started)  # type: ignore[attr-defined]
                raise
            k = loop.done - 1
            if viewer is not None:
                viewer.update(float(run.t[k]), run.series["q"][k], run.series["x"][k],
                              run.series["force"][k])
            if not finite:
                raise simulator.diverged(run, loop.done, started, loop.speed)
            if progress is not None and loop.done % report_every == 0:
                progress(float(run.t[k] + prm.control_dt), prm.duration)
        return simulator.result(run, steps, started)


COMPILED_LAW = "compiled law"
"""``result.info.engine_path`` of a compiled run whose controller ran in C++."""

PYTHON_LAW = "python law"
"""``result.info.engine_path`` of a compiled run whose controller ran in Python, called by the
C++ loop once per control step (:class:`~.python_law.PythonLaw`)."""

_LAW_FIELDS = ("scenario.controller", "scenario.task")
"""What the compiled loop hands to Python as it is when the controller is a law written in
Python: the controller and its task (the task's coordinates are logged in Python too)."""


def _python_law(simulator: Simulator, law: PythonLaw) -> dict[str, Any]:
    """The ``LoopConfig`` fields of a law written in Python: the plant, the controller's model
    (its task's, whose terms the loop computes; without such a task the plant's, which then
    serves only the sensors' ⊕ and ⊖: the same joints) and the law."""
    plant, task = simulator.plant, law.task
    fields: dict[str, Any] = {}
    if isinstance(task, EndEffectorTask):
        damping = task.space.damping_law
        fields["damping"] = (damping.threshold, damping.max_damping)
    model = plant if task is None else task.robot
    return dict(plant=plant.model.saveToString(), model=model.model.saveToString(),
                frame=model.ee_id, p=dimension(simulator.controller), nq=plant.nq, n=plant.nv,
                joint_task=isinstance(task, JointTask), law=law, **fields)


def _controller(simulator: Simulator, params: ControllerParams,
                controller: ABSMCPID | ImpedanceLaw | ComputedTorque | YangDOB | IADSC,
                task: EndEffectorTask | JointTask) -> dict[str, Any]:
    """The models and the task of the shipped controller ``params``, with its tag and its
    :func:`parameters`, as the extension's ``LoopConfig`` takes them."""
    model, plant = task.robot, simulator.plant
    fields: dict[str, Any] = {}
    if isinstance(task, EndEffectorTask):                 # the joint task has no task space
        damping = task.space.damping_law
        fields["damping"] = (damping.threshold, damping.max_damping)
    return dict(plant=plant.model.saveToString(), model=model.model.saveToString(),
                frame=model.ee_id, p=controller.dim, nq=model.nq, n=model.nv,
                joint_task=isinstance(task, JointTask), controller=params.tag,
                parameters=parameters(params), **fields)


def parameters(params: Any, path: str = "controller") -> dict[str, Any]:
    """The fields of the parameter object ``params`` that the compiled engine runs (each
    declared ``COMPILED``, :mod:`~hybrid_impedance.model.engine_support`), as the tree the
    extension reads by name (``LoopConfig.parameters``): a nested parameter object is a dict
    of its own such fields, a tuple of them a list of dicts; a number is a float, a flag a
    bool, a text a str, None stays None, and an array or a tuple of numbers is a float64
    array of 1 or 2 dimensions. Values are taken as the (validated) object holds them, in its
    units: a scalar gain stays a scalar, which the extension broadcasts. So a new ``COMPILED``
    field is sent with no code here, and the extension refuses by name a parameter its law
    does not read. The tree is a new one (it shares no dict or list with ``params``) and
    nests at most :data:`~hybrid_impedance.model.serialization.MAX_DEPTH` levels, the
    extension's bound too (``PARAMETER_LIMITS["depth"]``).

    Raises
    ------
    ParameterError
        If a field holds a value of none of those kinds, a number too large for a float64, or
        parameter objects nested deeper than ``MAX_DEPTH`` (an object that holds itself);
        ``path`` names it.
    """
    return _tree(params, path, 1)


def _tree(params: Any, path: str, depth: int) -> dict[str, Any]:
    """:func:`parameters` of ``params``, a dict at level ``depth`` of the tree (1 at the top)."""
    if depth > MAX_DEPTH:
        raise ParameterError(f"{path} nests parameter objects deeper than {MAX_DEPTH} levels "
                             "(or holds itself): the compiled engine takes at most "
                             f"{MAX_DEPTH}")
    return {name: _parameter(getattr(params, name), f"{path}.{name}", depth)
            for name in fields_run_by(type(params), CompiledEngine.name)}


def _parameter(value: Any, path: str, depth: int = 1) -> Any:
    """One value of :func:`parameters`' tree, in a dict at level ``depth``."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, float, np.integer, np.floating)) or (
            isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf"):
        try:
            return float(value)
        except OverflowError:
            raise ParameterError(f"{path} = an int of {int(value).bit_length()} bits is too "
                                 "large for the compiled engine's float64 (1024 bits at most); "
                                 "give a finite number") from None
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _tree(value, path, depth + 1)
    if (isinstance(value, (tuple, list)) and value
            and all(dataclasses.is_dataclass(v) and not isinstance(v, type) for v in value)):
        return [_tree(v, f"{path}[{i}]", depth + 2) for i, v in enumerate(value)]
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError, RecursionError):
        array = np.empty(())
    if array.ndim not in (1, 2):
        raise ParameterError(f"{path} = {_short(value)} is none of what the compiled engine "
                             "takes (a number, a flag, a text, None, an array of 1 or 2 "
                             "dimensions or parameter objects)")
    return array


def _short(value: Any) -> str:
    """``value`` in at most 80 characters of one line (its repr, or its type's name if that
    fails)."""
    try:
        text = reprlib.repr(value)
    except Exception:                       # a user's __repr__ may raise anything
        text = f"a {type(value).__name__}"
    return text.replace("\n", " ")[:80]


def loop_config(module: ModuleType, **fields: Any) -> Any:
    """The extension's ``LoopConfig`` with ``fields`` set by name: a name it does not have is an
    AttributeError, a field left out keeps a value the extension refuses (but for the loop's
    own defaults). The fields, in SI units: the serialised ``plant`` and ``model``, ``frame``,
    ``p``, ``nq``, ``n``, ``joint_task`` (the joint task, p = n; else an end-effector task),
    ``controller`` (the tag of a class in :data:`CONTROLLERS`) and ``parameters`` (its
    :func:`parameters`), ``damping`` (threshold m/rad, max_damping m²; an end-effector task's
    only), ``boxes``, ``time_constant`` (s), ``arrays``, ``torque_limit`` (N·m), ``steps``,
    ``substeps``, ``physics_dt`` and ``control_dt`` (s), ``rk4``, ``max_joint_speed`` (rad/s),
    ``q0`` (rad) and ``v0`` (rad/s)."""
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


# 8: a law written in Python stepped by the compiled loop (LoopConfig.law)
# 9: its output taken into the log in C++ (the Python check for any other), its task's terms
#    written into rows the law allocates in chunks (PythonLaw.rows)
API_VERSION = 9
"""The extension's interface this module speaks (an older extension is refused by
:func:`load`): it takes one :func:`loop_config` whose ``parameters`` are the controller's gains
and options as one tree (:func:`parameters`), converted within its ``PARAMETER_LIMITS`` and
read by name by the law, which refuses a name it does not read and, by its path, a number that
is not finite or outside its field's range; it runs the end-effector and joint tasks and every
shipped law, binds the loop's pieces on their own, logs each diagnostic a law declares by its
name and reports the series a loop writes (``ClosedLoop.writes``); since 8 it steps a law
written in Python (``LoopConfig.law``, :class:`~.python_law.PythonLaw`), logging the measured
force of its steps (``measured_force``) and the measured positions and velocities before the
step; since 9 it takes that law's output into the log itself (the law's ``verdict`` judging any
output it does not take as it is) and writes its task's terms into the rows of
``PythonLaw.rows``."""


def load() -> CompiledEngine:
    """The compiled engine; ImportError if the extension is not installed, or is older than
    :data:`API_VERSION`."""
    import hybrid_impedance_engine

    found = getattr(hybrid_impedance_engine, "API_VERSION", 1)
    if found < API_VERSION:
        raise ImportError(f"the installed extension has interface {found}, this toolkit needs "
                          f"{API_VERSION}; rebuild it (pip install ./engine)")
    return CompiledEngine(hybrid_impedance_engine)
