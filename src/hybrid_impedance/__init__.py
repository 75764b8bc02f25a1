"""hybrid-impedance: robust variable hybrid impedance control (ABSMC-PID) of robot arms.

Importing the package registers every shipped controller, task and trajectory class by its type
tag (the imports below name each module that defines one), so any saved scenario rebuilds with
``Scenario.from_dict`` in a fresh interpreter, whatever was imported before.

The package is layered (ARCHITECTURE.md): ``model`` < ``control``, ``plant`` < ``analysis`` <
``experiments`` < ``present``, imports pointing down only. The names below, and the modules
``scenarios``, ``metrics``, ``plots``, ``viz``, ``sweep`` and ``controllers``, are the public
entry points.
"""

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
