"""hybrid-impedance: robust variable hybrid impedance control (ABSMC-PID) of robot arms.

The package is layered (ARCHITECTURE.md): ``model`` < ``control``, ``plant`` < ``analysis`` <
``experiments`` < ``present``, imports pointing down only. The names below, and the modules
``scenarios``, ``metrics``, ``plots``, ``viz``, ``sweep`` and ``controllers``, are the public
entry points.
"""

from hybrid_impedance.control.absmc_pid import ABSMCPID, ABSMCPIDParams
from hybrid_impedance.control.base import ControllerParams
from hybrid_impedance.control.impedance import (
    BacksteppingGains,
    Impedance,
    VariableC2,
    theorem6_margins,
)
from hybrid_impedance.control.tasks import (
    EndEffectorPose,
    EndEffectorPosition,
    EndEffectorTask,
    JointPositions,
    JointTask,
    TaskSpec,
)
from hybrid_impedance.control.taskspace import SingularityRobustDamping, TaskSpace
from hybrid_impedance.experiments.scenario import Scenario
from hybrid_impedance.experiments.trajectory import (
    BlendedTrajectory,
    CosineTrajectory,
    thesis_reference,
)
from hybrid_impedance.model.errors import (
    HybridImpedanceError,
    ParameterError,
    ResultFileError,
    RobotModelError,
    UnknownFrameError,
    UnsupportedError,
    URDFError,
)
from hybrid_impedance.model.filters import PseudoDifferentiator
from hybrid_impedance.model.interfaces import ControlOutput, Measurement, Reference
from hybrid_impedance.model.robot import Robot, RobotTerms
from hybrid_impedance.plant.contact import BoxObstacle, ContactModel
from hybrid_impedance.plant.result import SimulationResult
from hybrid_impedance.plant.sensors import SensorParams, Sensors
from hybrid_impedance.plant.simulation import SimulationDiverged, SimulationParams, Simulator

__all__ = [
    "ABSMCPID", "ABSMCPIDParams", "BacksteppingGains", "BlendedTrajectory", "BoxObstacle",
    "ContactModel", "ControlOutput", "ControllerParams", "CosineTrajectory", "EndEffectorPose",
    "EndEffectorPosition", "EndEffectorTask", "HybridImpedanceError", "Impedance",
    "JointPositions", "JointTask", "Measurement", "ParameterError", "PseudoDifferentiator",
    "Reference", "ResultFileError", "Robot", "RobotModelError", "RobotTerms", "Scenario",
    "SensorParams", "Sensors", "SimulationDiverged", "SimulationParams", "SimulationResult",
    "Simulator", "SingularityRobustDamping", "TaskSpace", "TaskSpec", "URDFError",
    "UnknownFrameError", "UnsupportedError", "VariableC2", "theorem6_margins",
    "thesis_reference",
]
__version__ = "0.2.0"
