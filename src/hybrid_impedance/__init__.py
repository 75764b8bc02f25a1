"""hybrid-impedance: robust variable hybrid impedance control (ABSMC-PID) of robot arms.

The package is layered (ARCHITECTURE.md): ``model`` < ``control``, ``plant`` < ``analysis`` <
``experiments`` < ``present``, imports pointing down only. The names below, and the modules
``scenarios``, ``metrics``, ``plots``, ``viz``, ``sweep`` and ``controllers``, are the public
entry points.
"""

from .control import baselines as _baselines  # noqa: F401 (their type tags: files load them)
from .control.absmc_pid import ABSMCPID, ABSMCPIDParams
from .control.base import ControllerParams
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
from .experiments.trajectory import BlendedTrajectory, CosineTrajectory, thesis_reference
from .model.errors import (
    ControllerError,
    FolderInUseError,
    HybridImpedanceError,
    JointLimitWarning,
    ParameterError,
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
    "BlendedTrajectory", "BoxObstacle", "ContactModel", "ContactSelection", "ControlOutput",
    "ControllerError", "ControllerParams", "CosineTrajectory", "EndEffectorPose",
    "EndEffectorPosition", "EndEffectorTask", "FolderInUseError", "HybridImpedanceError",
    "Impedance", "IntegralManagement", "JointLimitWarning", "JointPositions", "JointTask",
    "Measurement", "ParameterError", "PseudoDifferentiator", "Reference", "ResourceLimitError",
    "ResultFileError", "Robot", "RobotModelError", "RobotTerms", "Scenario", "SensorParams",
    "Sensors", "SimulationDiverged", "SimulationParams", "SimulationResult", "Simulator",
    "SingularityRobustDamping", "TaskSpace", "TaskSpec", "theorem6_margins", "thesis_reference",
    "UnknownFrameError", "UnsafeFileError", "UnsupportedError", "URDFError", "VariableC2",
]
__version__ = "0.2.0"
