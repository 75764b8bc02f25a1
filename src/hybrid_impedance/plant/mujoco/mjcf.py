"""The MJCF of a plant: a MuJoCo model written from the plant's Pinocchio model.

The model is written from the :class:`~hybrid_impedance.model.robot.Robot`, not imported from
its URDF: one MuJoCo body per Pinocchio joint, at the joint's placement, with the inertia
Pinocchio holds for it. Every choice the toolkit made when it loaded the URDF is then
MuJoCo's too, and none of the pitfalls of MuJoCo's own URDF import apply:

* locked joints are already fixed, at the reference posture Pinocchio's model reduction used,
  and the links they carry are merged into their parent's inertia;
* the payload (:meth:`Robot.with_payload`) is in the inertia of the end effector's joint;
* joint friction: ``damping`` is the URDF ``<dynamics damping>`` the plant applies
  (``Robot.joint_damping``), ``armature`` the model's (which Pinocchio's ABA adds), and there is
  no ``frictionloss`` (the plant models no Coulomb friction);
* no joint has a range (the plant does not enforce position limits), and continuous joints are
  unbounded hinges (Pinocchio's (cos θ, sin θ) is MuJoCo's θ);
* mimic joints are independent joints, as Pinocchio loads them;
* no visual or collision geometry is written (no ``package://`` mesh to resolve), and nothing is
  fused: the end effector is a massless body ``ee`` with a site ``ee`` at the end-effector
  frame, so that a force applied to it acts at the end-effector point.

In native contact mode, the obstacles become static box geoms, shrunk by the end-effector
sphere's radius (so that the sphere touches one when its centre, the end-effector point,
reaches the obstacle), the end effector a sphere geom, and each obstacle–sphere pair an
explicit ``<pair>`` with the settings' friction, ``solref`` and ``solimp``; no other geoms
collide.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ...model.errors import RobotModelError
from ...model.robot import Robot
from ..contact import BoxObstacle
from .settings import MujocoSettings

__all__ = ["mjcf", "EE", "obstacle_geom"]

EE = "ee"
"""Name of the end-effector body, site and (native contact) sphere geom."""

_INTEGRATOR = {"rk4": "RK4", "semi-implicit-euler": "Euler", "implicit": "implicit",
               "implicitfast": "implicitfast"}
"""MuJoCo's name of each ``SimulationParams.integrator`` (MuJoCo's Euler is semi-implicit and
treats the joint damping implicitly)."""


def obstacle_geom(index: int) -> str:
    """Name of the geom of obstacle ``index`` (native contact)."""
    return f"obstacle{index}"


def _numbers(values: Sequence[float] | np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def _quaternion(rotation: np.ndarray) -> str:
    """MuJoCo's (w, x, y, z) of a rotation matrix."""
    q = pin.Quaternion(rotation)
    return _numbers((q.w, q.x, q.y, q.z))


def _axis(robot: Robot, joint: int) -> tuple[str, np.ndarray]:
    """MuJoCo joint type ("hinge" or "slide") and axis of Pinocchio joint ``joint``."""
    model = robot.model
    jmodel = model.joints[joint]
    jdata = jmodel.createData()
    jmodel.calc(jdata, pin.neutral(model))
    subspace = np.asarray(jdata.S).ravel()
    linear, angular = subspace[:3], subspace[3:]
    if np.linalg.norm(linear) < 1e-12 < np.linalg.norm(angular):
        return "hinge", angular / np.linalg.norm(angular)
    if np.linalg.norm(angular) < 1e-12 < np.linalg.norm(linear):
        return "slide", linear / np.linalg.norm(linear)
    raise RobotModelError(f"joint {model.names[joint]!r} of {robot.name} ({jmodel.shortname()}) "
                          "is neither a revolute nor a prismatic joint; MuJoCo has no such joint")


def _body(robot: Robot, parent: ET.Element, joint: int) -> ET.Element:
    model = robot.model
    placement = model.jointPlacements[joint]
    body = ET.SubElement(parent, "body", name=model.names[joint],
                         pos=_numbers(placement.translation),
                         quat=_quaternion(placement.rotation))
    inertia = model.inertias[joint]
    if inertia.mass > 0:
        I = np.asarray(inertia.inertia)       # noqa: E741  (about the centre of mass)
        ET.SubElement(body, "inertial", pos=_numbers(inertia.lever), mass=repr(inertia.mass),
                      fullinertia=_numbers((I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2],
                                            I[1, 2])))
    kind, axis = _axis(robot, joint)
    index = model.joints[joint].idx_v
    ET.SubElement(body, "joint", name=model.names[joint], type=kind, axis=_numbers(axis),
                  limited="false", damping=repr(float(model.damping[index])),
                  armature=repr(float(model.armature[index])), frictionloss="0")
    return body


def mjcf(robot: Robot, obstacles: Sequence[BoxObstacle], settings: MujocoSettings,
         physics_dt: float, integrator: str) -> str:
    """The MJCF text of ``robot`` (the plant, payload included) and, in native contact mode,
    of ``obstacles`` (as ``settings`` say), with the time step ``physics_dt`` (s) and the
    integrator (a ``SimulationParams.integrator``) of the scenario.

    Raises
    ------
    RobotModelError
        If a joint is neither revolute nor prismatic (e.g. helical).
    """
    model = robot.model
    root = ET.Element("mujoco", model=robot.name or "plant")
    ET.SubElement(root, "compiler", angle="radian", autolimits="false",
                  inertiafromgeom="false", fusestatic="false", discardvisual="true")
    ET.SubElement(root, "option", timestep=repr(physics_dt),
                  integrator=_INTEGRATOR[integrator],
                  gravity=_numbers(model.gravity.linear), cone=settings.cone)
    world = ET.SubElement(root, "worldbody")
    bodies = {0: world}
    for joint in range(1, model.njoints):       # parents come before their children
        bodies[joint] = _body(robot, bodies[model.parents[joint]], joint)
    frame = model.frames[robot.ee_id]
    ee = ET.SubElement(bodies[frame.parentJoint], "body", name=EE,
                       pos=_numbers(frame.placement.translation),
                       quat=_quaternion(frame.placement.rotation))
    # massless, with its centre of mass at its origin: a force applied to it (MuJoCo applies
    # body forces at the centre of mass) acts at the end-effector point
    ET.SubElement(ee, "inertial", pos="0 0 0", mass="0", diaginertia="0 0 0")
    ET.SubElement(ee, "site", name=EE)
    if settings.contact == "native":
        _native_contact(root, world, ee, obstacles, settings)
    return ET.tostring(root, encoding="unicode")


def _native_contact(root: ET.Element, world: ET.Element, ee: ET.Element,
                    obstacles: Sequence[BoxObstacle], settings: MujocoSettings) -> None:
    r = settings.ee_radius
    ET.SubElement(ee, "geom", name=EE, type="sphere", size=repr(r), contype="0",
                  conaffinity="0")
    contact = ET.SubElement(root, "contact")
    mu = settings.friction
    for i, ob in enumerate(obstacles):
        ET.SubElement(world, "geom", name=obstacle_geom(i), type="box", pos=_numbers(ob.center),
                      size=_numbers(np.subtract(ob.half_extents, r)), contype="0",
                      conaffinity="0")
        ET.SubElement(contact, "pair", geom1=EE, geom2=obstacle_geom(i),
                      condim="3" if mu > 0 else "1",
                      friction=_numbers((mu, mu, 0.0, 0.0, 0.0)),
                      solref=_numbers(settings.solref), solimp=_numbers(settings.solimp))
