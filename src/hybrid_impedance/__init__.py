"""hybrid-impedance: robust variable hybrid impedance control (ABSMC-PID) of robot arms.

The package is layered (ARCHITECTURE.md): ``model`` < ``control``, ``plant`` < ``analysis`` <
``experiments`` < ``present``, imports pointing down only. The names below, and the modules
``scenarios``, ``metrics``, ``plots``, ``viz``, ``sweep`` and ``controllers``, are the public
entry points.

They are imported on first use (PEP 562), so that ``import hybrid_impedance.<module>`` (the
command line above all) loads only what that module needs. A family's first look-up of a type
tag imports the modules its base names (``shipped=``,
:mod:`~hybrid_impedance.model.serialization`), so any saved scenario rebuilds in a fresh
interpreter, whatever was imported before.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .control.absmc_pid import ABSMCPID, ABSMCPIDParams
    from .control.base import ControllerParams
    from .control.baselines import (
        IADSC,
        CartesianImpedance,
        CartesianImpedanceParams,
        ComputedTorque,
        ComputedTorqueParams,
        IADSCParams,
        OperationalSpaceImpedance,
        OperationalSpaceParams,
        YangDOB,
        YangParams,
    )
    from .control.contact_aware import (
        ApproachShaping,
        ApproachSurface,
        ContactSelection,
        IntegralManagement,
    )
    from .control.impedance import BacksteppingGains, Impedance, VariableC2, theorem6_margins
    from .control.tasks import (
        EndEffectorPose,
        EndEffectorPosition,
        EndEffectorTask,
        JointPositions,
        JointTask,
        TaskSpec,
    )
    from .control.taskspace import SingularityRobustDamping, TaskSpace
    from .experiments.scenario import Scenario
    from .experiments.trajectory import (
        BlendedTrajectory,
        CosineTrajectory,
        TrajectorySpec,
        thesis_reference,
    )
    from .model.errors import (
        ControllerError,
        FolderInUseError,
        HybridImpedanceError,
        JointLimitWarning,
        ParameterError,
        ReferenceSpaceError,
        ResourceLimitError,
        ResultFileError,
        RobotModelError,
        UnknownFrameError,
        UnsafeFileError,
        UnsupportedError,
        URDFError,
    )
    from .model.filters import PseudoDifferentiator
    from .model.interfaces import ControlOutput, Measurement, Reference
    from .model.robot import Robot, RobotTerms
    from .plant.contact import BoxObstacle, ContactModel
    from .plant.result import SimulationResult
    from .plant.sensors import SensorParams, Sensors
    from .plant.simulation import SimulationDiverged, SimulationParams, Simulator

__all__ = [
    "ABSMCPID", "ABSMCPIDParams", "ApproachShaping", "ApproachSurface", "BacksteppingGains",
    "BlendedTrajectory", "BoxObstacle", "CartesianImpedance", "CartesianImpedanceParams",
    "ComputedTorque", "ComputedTorqueParams", "ContactModel", "ContactSelection",
    "ControllerError", "ControllerParams", "ControlOutput", "CosineTrajectory", "EndEffectorPose",
    "EndEffectorPosition", "EndEffectorTask", "FolderInUseError", "HybridImpedanceError", "IADSC",
    "IADSCParams", "Impedance", "IntegralManagement", "JointLimitWarning", "JointPositions",
    "JointTask", "Measurement", "OperationalSpaceImpedance", "OperationalSpaceParams",
    "ParameterError", "PseudoDifferentiator", "Reference", "ReferenceSpaceError",
    "ResourceLimitError", "ResultFileError", "Robot", "RobotModelError", "RobotTerms", "Scenario",
    "SensorParams", "Sensors", "SimulationDiverged", "SimulationParams", "SimulationResult",
    "Simulator", "SingularityRobustDamping", "TaskSpace", "TaskSpec", "theorem6_margins",
    "thesis_reference", "TrajectorySpec", "UnknownFrameError", "UnsafeFileError",
    "UnsupportedError", "URDFError", "VariableC2", "YangDOB", "YangParams",
]
__version__ = "0.2.0"
"""The package version, the same as ``pyproject.toml``'s (a test holds them equal)."""

# Where each public name lives: module (relative to the package) -> names.
_EXPORTS: dict[str, tuple[str, ...]] = {
    "control.absmc_pid": ("ABSMCPID", "ABSMCPIDParams"),
    "control.base": ("ControllerParams",),
    "control.baselines": ("IADSC", "CartesianImpedance", "CartesianImpedanceParams",
                          "ComputedTorque", "ComputedTorqueParams", "IADSCParams",
                          "OperationalSpaceImpedance", "OperationalSpaceParams", "YangDOB",
                          "YangParams"),
    "control.contact_aware": ("ApproachShaping", "ApproachSurface", "ContactSelection",
                              "IntegralManagement"),
    "control.impedance": ("BacksteppingGains", "Impedance", "VariableC2", "theorem6_margins"),
    "control.tasks": ("EndEffectorPose", "EndEffectorPosition", "EndEffectorTask", "JointPositions",
                      "JointTask", "TaskSpec"),
    "control.taskspace": ("SingularityRobustDamping", "TaskSpace"),
    "experiments.scenario": ("Scenario",),
    "experiments.trajectory": ("BlendedTrajectory", "CosineTrajectory", "TrajectorySpec",
                               "thesis_reference"),
    "model.errors": ("ControllerError", "FolderInUseError", "HybridImpedanceError",
                     "JointLimitWarning", "ParameterError", "ReferenceSpaceError",
                     "ResourceLimitError", "ResultFileError", "RobotModelError",
                     "UnknownFrameError", "UnsafeFileError", "UnsupportedError", "URDFError"),
    "model.filters": ("PseudoDifferentiator",),
    "model.interfaces": ("ControlOutput", "Measurement", "Reference"),
    "model.robot": ("Robot", "RobotTerms"),
    "plant.contact": ("BoxObstacle", "ContactModel"),
    "plant.result": ("SimulationResult",),
    "plant.sensors": ("SensorParams", "Sensors"),
    "plant.simulation": ("SimulationDiverged", "SimulationParams", "Simulator"),
}
_HOME = {name: module for module, names in _EXPORTS.items() for name in names}


def __getattr__(name: str) -> Any:
    """Import a public name from its layer on first use and keep it in the package."""
    module = _HOME.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
