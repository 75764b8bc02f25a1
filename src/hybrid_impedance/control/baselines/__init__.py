"""The baselines ABSMC-PID is compared with: Yang et al.'s DOB controller, IADSC and computed
torque in joint space; Cartesian and operational-space impedance in task space."""

from .cartesian_impedance import CartesianImpedance, CartesianImpedanceParams
from .computed_torque import ComputedTorque, ComputedTorqueParams
from .iadsc import IADSC, IADSCParams
from .operational_space import OperationalSpaceImpedance, OperationalSpaceParams
from .yang import YangDOB, YangParams

__all__ = ["CartesianImpedance", "CartesianImpedanceParams", "ComputedTorque",
           "ComputedTorqueParams", "IADSC", "IADSCParams", "OperationalSpaceImpedance",
           "OperationalSpaceParams", "YangDOB", "YangParams"]
