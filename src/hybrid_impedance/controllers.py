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
from .control.contact_aware import (
    ApproachShaping,
    ApproachSurface,
    ContactSelection,
    IntegralManagement,
)
from .model.interfaces import Controller, ControlOutput, Measurement, Reference

__all__ = ["ABSMCPID", "ABSMCPIDParams", "ApproachShaping", "ApproachSurface",
           "CartesianImpedance", "CartesianImpedanceParams", "ComputedTorque",
           "ComputedTorqueParams", "ContactSelection", "ControlOutput", "Controller",
           "ControllerParams", "IADSC", "IADSCParams", "IntegralManagement", "Measurement",
           "OperationalSpaceImpedance", "OperationalSpaceParams", "Reference", "YangDOB",
           "YangParams"]
