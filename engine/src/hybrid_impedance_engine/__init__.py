"""The compiled closed-loop engine of hybrid-impedance (C++, Pinocchio, nanobind).

Not used directly: ``Scenario.run(engine="compiled")`` (or ``"auto"``) runs a scenario on it
through :mod:`hybrid_impedance.experiments.compiled`, which holds every check and sends the
controller's parameters as one tree (``LoopConfig.parameters``). The pieces of its loop are
bound on their own too (:class:`TaskSpace`, :class:`ContactModel`, :class:`Sensors`,
:class:`Controller`), for the tests that hold each against its Python counterpart. This
package only loads the extension, after Pinocchio (whose ``libpinocchio_default.so`` the
extension links), and refuses to load against another Pinocchio than the one it was built
with.
"""

from __future__ import annotations

import pinocchio

from ._engine import (
    API_VERSION,
    PARAMETER_LIMITS,
    PINOCCHIO_VERSION,
    ClosedLoop,
    ContactModel,
    Controller,
    LoopConfig,
    Sensors,
    TaskSpace,
    pinocchio_floor,
)

__all__ = ["API_VERSION", "PARAMETER_LIMITS", "PINOCCHIO_VERSION", "ClosedLoop", "ContactModel",
           "Controller", "LoopConfig", "Sensors", "TaskSpace", "pinocchio_floor"]

if pinocchio.__version__ != PINOCCHIO_VERSION:
    raise ImportError(f"the compiled engine was built against Pinocchio {PINOCCHIO_VERSION} but "
                      f"this environment has {pinocchio.__version__}; rebuild it: "
                      "pip install ./engine")
