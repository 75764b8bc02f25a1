"""The baselines ABSMC-PID is compared with: Yang et al.'s DOB controller, IADSC and computed
torque in joint space; Cartesian and operational-space impedance in task space."""

from hybrid_impedance.control.baselines.cartesian_impedance import (
    CartesianImpedance,
    CartesianImpedanceParams,
)
from hybrid_impedance.control.baselines.computed_torque import ComputedTorque, ComputedTorqueParams
from hybrid_impedance.control.baselines.iadsc import IADSC, IADSCParams
from hybrid_impedance.control.baselines.operational_space import (
    OperationalSpaceImpedance,
    OperationalSpaceParams,
)
from hybrid_impedance.control.baselines.yang import YangDOB, YangParams

__all__ = ["CartesianImpedance", "CartesianImpedanceParams", "ComputedTorque",
           "ComputedTorqueParams", "IADSC", "IADSCParams", "OperationalSpaceImpedance",
           "OperationalSpaceParams", "YangDOB", "YangParams"]
