"""The compiled engine for the tests that need it: skipped where it is not built, a failure
under CI (which builds it), and refused when older than this toolkit; and the joint-space
scenarios its tests run on any arm, and a pose reference whose orientation turns about a moving
axis."""

from __future__ import annotations

import os
from types import ModuleType

import numpy as np
import pytest

from hybrid_impedance import CosineTrajectory, JointPositions, Scenario
from hybrid_impedance.experiments import compare, compiled


def require_engine() -> ModuleType:
    """The ``hybrid_impedance_engine`` extension, or skip the calling test module (fail it
    when ``CI`` is set)."""
    try:
        import hybrid_impedance_engine

        compiled.load()                # an extension older than this toolkit is refused
    except ImportError as err:
        if os.environ.get("CI"):
            pytest.fail(f"CI must build the compiled engine (pip install ./engine): {err}",
                        pytrace=False)
        pytest.skip(f"the compiled engine is not installed ({err}); pip install ./engine",
                    allow_module_level=True)
    return hybrid_impedance_engine


def on_joints(scenario: Scenario, law: str, bandwidth: float = 10.0) -> Scenario:
    """``scenario``'s arm, plant, obstacles, start and simulation under the joint-space
    controller ``law`` (a key of :func:`~hybrid_impedance.experiments.compare.
    joint_space_controllers`, its gains from ``bandwidth`` (rad/s) at q0) on the joint task,
    tracking ``q_d = q0 + 0.2 cos 2t`` rad from rest at q0."""
    q0 = tuple(float(a) for a in scenario.q0)
    controller = compare.joint_space_controllers(scenario.robot, bandwidth, np.array(q0))[law]
    reference = CosineTrajectory(offset=q0, amplitude=(0.2,) * len(q0), angular_frequency=2.0,
                                 space="joints")
    return scenario.replace(controller=controller, task=JointPositions(), reference=reference)


def turning_orientation(scenario: Scenario, amplitude: float = 0.25,
                        frequency: float = 2.0) -> Scenario:
    """``scenario`` (a pose task) with its reference's orientation turning about a moving
    axis: ``r_d = r_0 + a (cos ωt − 1, sin ωt, 0)`` rad (a = ``amplitude``, ω = ``frequency``
    in rad/s), a circle of diameter 2a in rotation-vector space starting at the reference's
    own r_0; its position as before."""
    ref = scenario.reference
    assert isinstance(ref, CosineTrajectory) and ref.space == "ee-pose"
    r0 = ref.offset[3:]
    return scenario.replace(reference=CosineTrajectory(
        offset=ref.offset[:3] + (r0[0] - amplitude, r0[1], r0[2]),
        amplitude=ref.amplitude[:3] + (amplitude, amplitude, 0.0),
        angular_frequency=tuple(np.broadcast_to(ref.angular_frequency, 6)[:3]) + (frequency,) * 3,
        phase=ref.phase[:3] + (0.0, -np.pi / 2, 0.0), space="ee-pose"))
