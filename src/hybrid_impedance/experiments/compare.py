"""Controller comparisons: sets of scenarios that differ in one field (the controller).

* They run with the run service (:func:`~hybrid_impedance.experiments.run_service.
  run_scenarios`): each scenario on its own (same plant, payload, reference, contact and noise
  seed, since only the controller differs), a divergence recorded instead of raised, every
  run holding its own scenario (and its result's metadata too).
* The joint-space study (docs/method.md §8, last item; the seed's Section 3.2, its Figure 3.2 and
  Table 3.2): :func:`joint_space_study` on the 2-DoF arm.
* The contact study (the thesis scenario, docs/method.md §7; the seed's Table 3.3):
  :func:`contact_study`.
* The engine study (one controller, three plants): the thesis pair on the Python plant and on
  MuJoCo with penalty and with native contact, :func:`engine_study`.

The tables of both are in :mod:`hybrid_impedance.experiments.tables`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..control.absmc_pid import ABSMCPIDParams
from ..control.base import ControllerParams
from ..control.baselines import (
    CartesianImpedanceParams,
    ComputedTorqueParams,
    IADSCParams,
    OperationalSpaceParams,
    YangParams,
)
from ..control.tasks import JointPositions
from ..model.interfaces import FloatArray
from ..model.robot import Robot, RobotTerms
from ..model.validation import positive_scalar
from ..plant.mujoco import MujocoSettings
from ..plant.sensors import SensorParams
from ..plant.simulation import SimulationParams
from .scenario import Scenario
from .scenarios import THESIS_IMPEDANCE, default, thesis, thesis_controller
from .trajectory import CosineTrajectory

__all__ = ["vary_controller", "joint_space_controllers",
           "joint_space_study", "contact_controllers", "contact_study", "JOINT_SPACE_SETTLE",
           "ENGINE_PLANTS", "MUJOCO_PHYSICS_DT", "engine_study"]

JOINT_SPACE_SETTLE = 2.0
"""The joint-space study measures tracking errors after this time, s."""


def vary_controller(base: Scenario,
                    controllers: Mapping[str, ControllerParams]) -> dict[str, Scenario]:
    """``base`` once per controller, named ``<base name>-<key>``: everything else equal."""
    return {key: base.replace(name=f"{base.name}-{key}", controller=params)
            for key, params in controllers.items()}


# ---------------------------------------------------------------------- joint space, 2-DoF arm
def joint_space_controllers(robot: str = "two_link_arm", bandwidth: float = 10.0,
                            posture: FloatArray | None = None) -> dict[str, ControllerParams]:
    """The four joint-space controllers with gains from one design rate ω = ``bandwidth``.

    * every surface or PD has its error poles at ω: computed torque K_P = ω², K_D = 2ω; Yang
      λ = ω; IADSC Λ = β = ω; ABSMC-PID c_1 = c̄_2 = ω;
    * every sliding-mode reaching law has the rate 2ω: Yang k = 2ω m̄, IADSC W = 2ω, ABSMC-PID
      W = 2ω m̄ (N·m·s/rad);
    * adaptive gains Γ = 100, leakage ε = 0.1 as the thesis's (3.74) (in each law's own units),
      k̂(0) = 0; Yang's DOB T_Q = 20 ms and nonlinear damping κ = m̄ per rad;
    * m̄ is the diagonal of the nominal M at ``posture`` (default: the neutral posture), kg·m²;
      the ABSMC-PID and IADSC use the full nominal M(q), C, G (the ABSMC-PID through the joint
      task, so it is the task-space code with J = I).
    """
    w = positive_scalar("bandwidth", bandwidth)
    model = Robot.load(robot)
    terms = RobotTerms.zeros(model.nv, 3)
    posture = model.neutral() if posture is None else np.asarray(posture, dtype=float)
    model.evaluate(posture, np.zeros(model.nv), terms)
    m_bar = np.diag(terms.M).copy()
    adaptive: dict[str, Any] = {"adaptation_gain": 100.0, "leakage": 0.1}
    return {
        "yang": YangParams(nominal_inertia=m_bar, surface_gain=w, feedback_gain=2 * w * m_bar,
                           nonlinear_damping=m_bar, observer_time_constant=0.02, **adaptive),
        "iadsc": IADSCParams(surface_gain=w, dynamic_surface_gain=w, reaching_gain=2 * w,
                             **adaptive),
        "absmc-pid": ABSMCPIDParams(c1=w, c2_bar=w, impedance_inertia=1.0,
                                    reaching_gain=2 * w * m_bar, **adaptive),
        "computed-torque": ComputedTorqueParams(w * w, 2 * w),
    }


def joint_space_study(duration: float = 20.0, seed: int = 0,
                      bandwidth: float = 10.0) -> dict[str, Scenario]:
    """The joint-space comparison on a 2-DoF arm in a vertical plane (docs/method.md §8, last item).

    The seed gives neither the arm nor the reference of its Section 3.2; each default below is a
    choice: the bundled ``urdf/two_link_arm.urdf`` (l = 1 m, m = 5 kg per link, 2 N·m·s/rad
    joint friction that only the plant knows); a 2 kg payload on the plant (40 % of link 2);
    start at rest 0.1 rad below q_d(0) on both joints; ``q_d = [0.6 cos t, 0.5 + 0.5 cos 2t]``
    rad (smooth, q̇_d(0) = 0); U(±1e-4 rad) position noise and a 5 ms pseudo-differentiator (as
    docs/method.md §7); 20 s (the seed's Figure 3.2 spans 20 s) of RK4 at 1 ms, 1 ms control period;
    the gains of :func:`joint_space_controllers` at the reference's offset posture.
    """
    reference = CosineTrajectory(offset=(0.0, 0.5), amplitude=(0.6, 0.5),
                                 angular_frequency=(1.0, 2.0), space="joints")
    base = Scenario(
        name="joint-space", controller=ComputedTorqueParams(), reference=reference,
        task=JointPositions(), robot="two_link_arm", torque_limits=False, payload_mass=2.0,
        q0=(0.5, 0.9), sensors=SensorParams(1e-4, 0.005),
        simulation=SimulationParams(duration=duration, physics_dt=0.001, control_dt=0.001,
                                    integrator="rk4", seed=seed))
    return vary_controller(base, joint_space_controllers(
        base.robot, bandwidth, np.array(reference.offset)))


# ---------------------------------------------------------------------- contact, the thesis
def contact_controllers() -> dict[str, ControllerParams]:
    """ABSMC-PID with variable and constant c_2 (the thesis gains) and the two impedance
    baselines with the same M_d, B_d, K_d (THESIS_IMPEDANCE)."""
    return {
        "absmc-pid-variable": thesis_controller(True),
        "absmc-pid-constant": thesis_controller(False),
        "cartesian-impedance": CartesianImpedanceParams(THESIS_IMPEDANCE),
        "operational-space": OperationalSpaceParams(THESIS_IMPEDANCE),
    }


def contact_study(blend: float = default(thesis, "blend"),
                  duration: float = default(thesis, "duration"),
                  seed: int = default(thesis, "seed")) -> dict[str, Scenario]:
    """The thesis scenario (its task, with the singularity-robust damping of docs/method.md §9, and
    its plant) under each of :func:`contact_controllers`; the defaults are
    :func:`~hybrid_impedance.experiments.scenarios.thesis`'s."""
    base = thesis(True, blend=blend, duration=duration, seed=seed).replace(
        name="contact" + (f"-blend{blend:g}s" if blend else ""))
    return vary_controller(base, contact_controllers())


# ---------------------------------------------------------------------- engines, the thesis
ENGINE_PLANTS: dict[str, tuple[str, MujocoSettings]] = {
    "python": ("python", MujocoSettings()),
    "mujoco-penalty": ("mujoco", MujocoSettings(contact="penalty")),
    "mujoco-native": ("mujoco", MujocoSettings(contact="native")),
}
"""The plants of :func:`engine_study`: label → (engine, MuJoCo settings). The Python plant
(RK4 at 1 ms, penalty contact re-evaluated at every stage); MuJoCo with the same penalty force,
held over each step of :data:`MUJOCO_PHYSICS_DT` (the cross-check); MuJoCo's own soft contact
with friction, at its default ``solref``, ``solimp`` and μ = 1 (:class:`~hybrid_impedance.
plant.mujoco.MujocoSettings`)."""

MUJOCO_PHYSICS_DT = 5e-5
"""The RK4 step of the MuJoCo plants of :func:`engine_study`, s: MuJoCo holds the penalty
force over its step, and at 5e-5 s the thesis pair's figures agree with the Python plant's
within 1 % (at the Python plant's 1 ms the torque norms differ by up to about 30 %)."""


def engine_study(blend: float = default(thesis, "blend"),
                 duration: float = default(thesis, "duration"),
                 seed: int = default(thesis, "seed")) -> tuple[dict[str, Scenario], dict[str, str]]:
    """The thesis pair (variable and constant c_2) on each plant of :data:`ENGINE_PLANTS`: the
    scenarios ``<plant>-<variable|constant>`` and the engine each runs on, for
    :func:`~hybrid_impedance.experiments.run_service.run_scenarios`; the defaults are
    :func:`~hybrid_impedance.experiments.scenarios.thesis`'s."""
    scenarios, engines = {}, {}
    for label, (engine, settings) in ENGINE_PLANTS.items():
        for kind in ("variable", "constant"):
            base = thesis(kind == "variable", blend=blend, duration=duration, seed=seed)
            name = f"{label}-{kind}"
            simulation = base.simulation if engine != "mujoco" else dataclasses.replace(
                base.simulation, physics_dt=MUJOCO_PHYSICS_DT)
            scenarios[name] = base.replace(name=f"{base.name}-{label}", mujoco=settings,
                                           simulation=simulation)
            engines[name] = engine
    return scenarios, engines
