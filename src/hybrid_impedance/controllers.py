"""Every shipped controller (a public alias of :mod:`hybrid_impedance.control`)."""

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
from .model.interfaces import Controller, ControlOutput, Measurement, Reference

__all__ = ["ABSMCPID", "ABSMCPIDParams", "CartesianImpedance", "CartesianImpedanceParams",
           "ComputedTorque", "ComputedTorqueParams", "Controller", "ControlOutput",
           "ControllerParams", "IADSC", "IADSCParams", "Measurement",
           "OperationalSpaceImpedance", "OperationalSpaceParams", "Reference", "YangDOB",
           "YangParams"]
