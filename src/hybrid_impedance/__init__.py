"""hybrid-impedance: robust variable hybrid impedance control (ABSMC-PID) of robot arms.

The package is layered (ARCHITECTURE.md): ``model`` < ``control``, ``plant`` < ``analysis`` <
``experiments`` < ``present``, imports pointing down only. Its public names are the classes and
functions imported below (``hybrid_impedance.Robot``, ``hybrid_impedance.Scenario``, ...); every
other public function is in the module of its layer that holds it
(``hybrid_impedance.experiments.scenarios.thesis``, ``hybrid_impedance.analysis.metrics``,
``hybrid_impedance.present.plots``, ...).

Each name is written once, in the imports below, which run for a type checker only: at run time
a name is imported from its module on first use (PEP 562, :func:`__getattr__` reads the module
from those imports), so that ``import hybrid_impedance.<module>`` (the command line above all)
loads only what that module needs.
"""

from __future__ import annotations

import importlib
from functools import cache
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
    from .present.explore import explore

__version__ = "0.2.0"
"""The package version, the same as ``pyproject.toml``'s (a test holds them equal)."""


@cache
def _homes() -> dict[str, str]:
    """Public name → the module (relative to the package) the imports above take it from
    (``ast`` imported here, so that ``import hybrid_impedance`` stays light)."""
    import ast

    with open(__file__, encoding="utf-8") as source:
        tree = ast.parse(source.read())
    block = next(node for node in tree.body if isinstance(node, ast.If)
                 and ast.unparse(node.test) == "TYPE_CHECKING")
    return {alias.name: "." * (node.level - 1) + (node.module or "")
            for node in block.body if isinstance(node, ast.ImportFrom) for alias in node.names}


def __getattr__(name: str) -> Any:
    """Import a public name from its layer on first use and keep it in the package."""
    if name == "__all__":
        return sorted(_homes())
    module = _homes().get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_homes()})
