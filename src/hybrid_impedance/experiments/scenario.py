"""`Scenario`: everything that defines a closed-loop run, as one frozen, serialisable dataclass.

The controller is any :class:`~hybrid_impedance.control.base.ControllerParams` (the toolkit's or
a user's own) and the task any :class:`~hybrid_impedance.control.tasks.TaskSpec`; both are
written with their type tag, as is the reference (any
:class:`~hybrid_impedance.experiments.trajectory.TrajectorySpec`), so
``Scenario.from_dict(result.metadata["scenario"])`` rebuilds every saved run.

The scenario is data: this module imports no engine at its top. :meth:`Scenario.run` is
:func:`~hybrid_impedance.experiments.engines.run`, imported inside the method because the
engines import this module.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass, field
from typing import Annotated, Any

import numpy as np

from ..control.base import ControllerParams
from ..control.tasks import EndEffectorPosition, TaskSpec
from ..model.engine_support import COMPILED, COMPILED_WHOLE
from ..model.errors import JointLimitWarning, ParameterError, ReferenceSpaceError
from ..model.interfaces import FloatArray, Trajectory
from ..model.robot import Robot
from ..model.serialization import from_dict, section_of, to_jsonable
from ..model.validation import positive_scalar, real_numbers, validated_flag, validated_text
from ..plant.contact import BoxObstacle, ContactModel
from ..plant.mujoco import MujocoSettings
from ..plant.sensors import SensorParams, Sensors
from ..plant.simulation import (
    ProgressCallback,
    SimulationParams,
    SimulationResult,
    Simulator,
    Viewer,
    sample_reference,
)
from .trajectory import BlendedTrajectory, CosineTrajectory, TrajectorySpec

__all__ = ["Scenario"]


OPTIONAL_SECTIONS = frozenset({"mujoco"})
"""Fields :meth:`Scenario.from_dict` fills with their default when absent."""


@dataclass(frozen=True)
class Scenario:
    """A closed-loop experiment: robot, plant uncertainty, task, reference, controller,
    environment, sensors and time stepping.

    Parameters
    ----------
    name : label.
    controller : the parameters of any controller (ABSMC-PID, a baseline, or one of your own).
    reference : desired motion in the task's coordinates (m for positions, rad for a rotation
        vector or joints): any registered trajectory
        (:class:`~hybrid_impedance.experiments.trajectory.TrajectorySpec`, the toolkit's
        ``CosineTrajectory`` or one of your own) whose ``space`` is the task's tag.
    task : what is controlled: :class:`~hybrid_impedance.control.tasks.EndEffectorPosition`
        (the default, p = 3), ``EndEffectorPose`` (p = 6) or ``JointPositions`` (p = n).
    robot : URDF path, bundled URDF name or example-robot-data name.
    ee_frame : end-effector frame (None: the robot's default, see :class:`Robot`).
    locked_joints : joints fixed in the model (e.g. gripper fingers); "auto" locks those named
        *finger* or *gripper*.
    torque_limits : clip the command at the URDF effort limits (joints whose limit is 0 or
        missing stay unlimited); the applied torque is logged next to the command.
    payload_mass : point mass added at the end effector of the *plant* only, kg (0: none).
    q0 : initial joint positions, rad (default: the robot's reference configuration).
    blend_duration : if > 0, the reference is blended in from the start pose over this many
        seconds (:class:`~hybrid_impedance.experiments.trajectory.BlendedTrajectory`); 0
        applies it as is.
    obstacles : boxes the end effector can touch.
    sensors : sensor models.
    simulation : time stepping and seed: the physics step and integrator of whichever plant
        runs the scenario.
    mujoco : the MuJoCo plant's contact mode and its parameters, read by ``engine="mujoco"``
        only (:class:`~hybrid_impedance.plant.mujoco.MujocoSettings`; the Python plant ignores
        them).
    """

    name: Annotated[str, COMPILED]
    controller: Annotated[ControllerParams, COMPILED]
    reference: Annotated[Trajectory, COMPILED_WHOLE]          # sampled before the loop
    task: Annotated[TaskSpec, COMPILED] = field(default_factory=EndEffectorPosition)
    robot: Annotated[str, COMPILED] = "cool_arm_3dof"
    ee_frame: Annotated[str | None, COMPILED] = None
    locked_joints: Annotated[tuple[str, ...] | str, COMPILED] = "auto"
    torque_limits: Annotated[bool, COMPILED] = True
    payload_mass: Annotated[float, COMPILED] = 0.0
    q0: Annotated[tuple[float, ...] | None, COMPILED] = None
    blend_duration: Annotated[float, COMPILED] = 0.0
    obstacles: Annotated[tuple[BoxObstacle, ...], COMPILED] = ()
    sensors: Annotated[SensorParams, COMPILED] = field(default_factory=SensorParams)
    simulation: Annotated[SimulationParams, COMPILED] = field(default_factory=SimulationParams)
    mujoco: Annotated[MujocoSettings, COMPILED_WHOLE] = field(   # ignored, as by our plant
        default_factory=MujocoSettings)

    def __post_init__(self) -> None:
        if not isinstance(self.controller, ControllerParams):
            raise ParameterError(f"controller must be the parameters of a controller (a "
                                 f"ControllerParams subclass), got {type(self.controller)}")
        if not isinstance(self.task, TaskSpec):
            raise ParameterError(f"task must be a task specification (EndEffectorPosition, "
                                 f"EndEffectorPose, JointPositions), got {type(self.task)}")
        if not isinstance(self.reference, TrajectorySpec):
            raise ParameterError(f"reference must be a registered trajectory (CosineTrajectory, "
                                 f"or a frozen dataclass subclassing TrajectorySpec with a "
                                 f"tag=), got {type(self.reference).__name__}")
        if self.reference.space != self.task.tag:
            raise ReferenceSpaceError(
                f"the reference is in {self.reference.space!r} coordinates but the task is "
                f"{self.task.tag!r}; give a reference of the task's coordinates "
                f"(space={self.task.tag!r}), or the task {self.reference.space!r}")
        for name, optional in (("name", False), ("robot", False), ("ee_frame", True)):
            validated_text(name, getattr(self, name), optional=optional)
        if not isinstance(self.locked_joints, str):
            joints = tuple(self.locked_joints)
            for joint in joints:
                validated_text("each locked joint", joint)
            object.__setattr__(self, "locked_joints", joints)
        elif self.locked_joints != "auto":
            raise ParameterError(f"locked_joints must be 'auto' or a list of joint names, got "
                                 f"{self.locked_joints!r} (write ['{self.locked_joints}'] for "
                                 "one joint)")
        object.__setattr__(self, "payload_mass",
                           positive_scalar("payload_mass", self.payload_mass, allow_zero=True))
        object.__setattr__(self, "blend_duration", positive_scalar(
            "blend_duration", self.blend_duration, allow_zero=True))
        object.__setattr__(self, "torque_limits", validated_flag("torque_limits",
                                                                 self.torque_limits))
        if self.q0 is not None:
            q0 = real_numbers("q0", self.q0)
            if q0.ndim != 1 or not np.all(np.isfinite(q0)):
                raise ParameterError(f"q0 must be a list of finite joint positions, got "
                                     f"{self.q0!r}")
            object.__setattr__(self, "q0", tuple(float(a) for a in q0))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))

    # ------------------------------------------------------------------ variants
    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (``dataclasses.replace``), validated as a new
        scenario is.

        Raises
        ------
        ParameterError
            For a name that is not a field of the scenario, naming the section that holds a
            field of that name (``duration`` is ``simulation.duration``) and how to set it.
        """
        names = {f.name for f in dataclasses.fields(self) if f.init}
        for name in changes:
            if name not in names:
                raise ParameterError(f"Scenario has no field {name!r}; {self._where(name)}")
        return dataclasses.replace(self, **changes)

    def _where(self, name: str) -> str:
        """Where a field ``name`` that the scenario lacks is: the section holding it, with the
        call that sets it, or the scenario's own fields."""
        path = section_of(self, name)
        if path is None:
            return f"the fields are {', '.join(sorted(f.name for f in dataclasses.fields(self)))}"
        part = path.split(".")[0]
        return (f"it is {path}: scenario.replace({part}=dataclasses.replace(scenario.{part}, "
                f"{name}=...))" + ("; or scenario.with_duration(...)" if name == "duration"
                                   else ""))

    def with_duration(self, duration: float) -> Scenario:
        """A copy that runs for ``duration`` seconds (``simulation.duration``)."""
        return self.replace(simulation=dataclasses.replace(self.simulation, duration=duration))

    # ------------------------------------------------------------------ serialisation
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description of the whole scenario (controller and task with their
        type tags)."""
        return to_jsonable(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Scenario:
        """The scenario :meth:`to_dict` described (e.g. ``result.metadata["scenario"]``).

        Every field :meth:`to_dict` writes must be there, except ``mujoco`` (read by the MuJoCo
        engine only, absent from scenarios saved before it existed: then
        ``MujocoSettings()``), and each of the type its field asks for. A reference without a
        ``"type"`` (written before references had tags, when a cosine was the only kind) is read
        as a ``CosineTrajectory``.

        Raises
        ------
        ParameterError
            In one line naming the field: a missing section, an unknown field, a value of the
            wrong type (a string for a table or a list, a list as a type tag), nesting deeper
            than :data:`~hybrid_impedance.model.serialization.MAX_DEPTH`, or a value the
            field's class refuses.
        """
        reference = data.get("reference") if isinstance(data, dict) else None
        if isinstance(reference, dict) and "type" not in reference:
            data = {**data, "reference": {"type": CosineTrajectory.tag, **reference}}
        scenario: Scenario = from_dict(cls, data, "scenario", required=_REQUIRED)
        return scenario

    # ------------------------------------------------------------------ running
    def build(self, engine: str = "python",
              engine_note: str | None = None) -> tuple[Simulator, FloatArray]:
        """The simulator for this scenario and the initial joint positions; ``engine`` (and
        ``engine_note``, why "auto" chose it) name what will run it in the result's
        metadata, written before the run."""
        model = Robot.load(self.robot, self.ee_frame, self.locked_joints)
        plant = (model.with_payload(self.payload_mass) if self.payload_mass > 0
                 else Robot.load(self.robot, self.ee_frame, self.locked_joints))
        q0 = model.reference_q if self.q0 is None else np.array(self.q0)
        if q0.shape != (model.nq,):
            raise ParameterError(f"q0 has {q0.size} entries; {model.name} needs {model.nq}")
        lower, upper = model.model.lowerPositionLimit, model.model.upperPositionLimit
        outside = np.flatnonzero((q0 < lower - 1e-9) | (q0 > upper + 1e-9))
        if outside.size:              # the plant does not enforce position limits: warn
            i = int(outside[0])
            warnings.warn(f"q0[{i}] = {q0[i]:g} rad is outside the joint limits [{lower[i]:g}, "
                          f"{upper[i]:g}] of {model.name} (the plant does not enforce them); "
                          "give a q0 within the URDF <limit>s to start from a reachable pose",
                          JointLimitWarning, stacklevel=3)
        sim = self.simulation
        task = self.task.build(model)
        controller = self.controller.build(model, sim.control_dt, task)
        sample_reference(self.reference, np.zeros(1), f"the task {self.task.tag!r} of "
                         f"{model.name}", tuple(self.task.axis_names(model)), task.dim)
        trajectory: Trajectory = self.reference
        if self.blend_duration > 0:
            trajectory = BlendedTrajectory(self.reference, tuple(self.task.position(model, q0)),
                                           self.blend_duration)
        sensors = Sensors(self.sensors, model.nv, sim.control_dt,
                          np.random.default_rng(sim.seed), robot=model)
        effort = plant.effort_limit
        limit = np.where(effort > 0, effort, np.inf) if self.torque_limits else None
        metadata = {"scenario": self.to_dict(), "engine": engine,
                    **({} if engine_note is None else {"engine_note": engine_note})}
        simulator = Simulator(plant, controller, sensors, ContactModel(self.obstacles),
                              trajectory, sim, self.task, metadata=metadata,
                              torque_limit=limit)
        return simulator, q0

    def run(self, progress: ProgressCallback | None = None, viewer: Viewer | None = None,
            memory_limit: int | str | None = None, engine: str = "python") -> SimulationResult:
        """Run the scenario from rest at q0 on ``engine`` ("python", the reference; another
        registered engine; or "auto", the fastest that can run it; see
        :mod:`~hybrid_impedance.experiments.engines`). ``viewer`` and ``memory_limit``: see
        :meth:`Simulator.run`. This is :func:`.engines.run` (imported here: the engines
        module imports this one)."""
        from .engines import run

        return run(self, engine, progress, viewer, memory_limit)


_REQUIRED = frozenset(f.name for f in dataclasses.fields(Scenario) if f.init) - OPTIONAL_SECTIONS
