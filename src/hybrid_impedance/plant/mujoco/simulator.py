"""The closed loop of :class:`~hybrid_impedance.plant.simulation.Simulator` with MuJoCo as the
plant.

Everything but the physics is the toolkit's own: the sensors, the controller, the reference,
the task's log, torque clipping, divergence detection and the result. Per control period Δt_c,
the loop

1. reads the true state from MuJoCo and evaluates the end-effector point x (MuJoCo's site) and
   the contact force F_e there,
2. samples the sensors, asks the controller for τ (clipped at the effort limits), logs the step,
3. applies τ as a generalised force held over Δt_c and advances MuJoCo in steps of
   ``params.physics_dt`` with ``params.integrator`` (the scenario's, as for the Python plant).

Contact, by ``settings.contact``:

* ``"penalty"``: F_e is the toolkit's :class:`~hybrid_impedance.plant.contact.ContactModel` at
  MuJoCo's x and ẋ, evaluated before every MuJoCo step and applied to the massless ``ee`` body
  (−F_e, at the end-effector point) for that step. MuJoCo holds an applied force over its step
  while the Python plant's RK4 re-evaluates contact at every stage, so the two converge as the
  MuJoCo step shrinks.
* ``"native"``: MuJoCo's constraint solver makes the contact of the ``ee`` sphere with the box
  geoms. F_e is the sum of its contact forces in the world frame, on the environment (pressing
  down on a surface is F_z < 0), at the control instant under the torque held until then (what
  a force sensor reads just before the new command); ``contact_face`` is the face of each box
  the contact normal leaves through.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from ...model.errors import ParameterError, RobotModelError
from ...model.interfaces import Controller, FloatArray, TaskCoordinates, Trajectory
from ...model.robot import Robot
from ..contact import ContactModel
from ..integrators import stable_physics_dt
from ..sensors import Sensors
from ..simulation import SimulationParams, Simulator
from .mjcf import EE, mjcf, obstacle_geom
from .settings import MujocoSettings, solref_problem

__all__ = ["MujocoPlant", "MujocoSimulator", "problem"]

_BAD_STATE = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
              mujoco.mjtWarning.mjWARN_BADQACC)


def problem(plant: Robot, contact: ContactModel, params: SimulationParams,
            settings: MujocoSettings, q0: FloatArray) -> str | None:
    """Why MuJoCo cannot run this plant, its obstacles and these time steps (one line), or
    None.

    Parameters
    ----------
    plant : the simulated robot (payload included).
    contact : the obstacles.
    params : the scenario's time stepping (MuJoCo steps with its physics_dt and integrator).
    settings : the MuJoCo settings.
    q0 : initial joint positions, rad (for the friction stability bound of explicit RK4).
    """
    if settings.contact == "native":
        thin = [ob.name for ob in contact.obstacles if min(ob.half_extents) <= settings.ee_radius]
        if thin:
            return (f"obstacle(s) {thin} are not thicker than the end-effector sphere "
                    f"(mujoco.ee_radius = {settings.ee_radius:g} m on every side); lower "
                    "mujoco.ee_radius or thicken them")
    h = params.physics_dt
    reason = solref_problem(settings.solref, h)
    if reason is not None:
        return reason
    if params.integrator == "rk4":
        limit = stable_physics_dt(plant, q0)
        if h > limit:
            return (f"simulation.physics_dt = {h:g} s is too large for {plant.name}'s joint "
                    f"friction with explicit RK4 (unstable above {limit:.3g} s at q0); lower "
                    "it or use simulation.integrator = 'semi-implicit-euler' or 'implicit' "
                    "(MuJoCo's, implicit in the friction)")
    return None


class MujocoPlant:
    """A plant's MuJoCo model and data, and the map between MuJoCo's state and Pinocchio's.

    Parameters
    ----------
    robot : the simulated robot (payload included).
    contact : the box obstacles (MuJoCo geoms in native contact mode).
    settings : the MuJoCo settings.
    params : the scenario's time stepping (MuJoCo's time step and integrator).

    Raises
    ------
    RobotModelError
        If MuJoCo refuses the model (e.g. a moving link without mass or inertia).
    """

    def __init__(self, robot: Robot, contact: ContactModel, settings: MujocoSettings,
                 params: SimulationParams) -> None:
        try:
            self.model = mujoco.MjModel.from_xml_string(mjcf(
                robot, contact.obstacles, settings, params.physics_dt, params.integrator))
        except ValueError as err:
            reason = " ".join(str(err).split())
            raise RobotModelError(f"MuJoCo refuses the model of {robot.name}: {reason}") \
                from None
        self.data = mujoco.MjData(self.model)
        self.robot, self.settings = robot, settings
        self.nq = robot.nq
        joints = list(robot.model.joints)[1:]
        self._dofs = np.array([self.model.joint(robot.model.names[j.id]).dofadr[0]
                               for j in joints], int)
        """MuJoCo's dof of each Pinocchio velocity index (every joint has one)."""
        plain = [j for j in joints if j.nq == 1]
        circle = [j for j in joints if j.nq == 2]          # continuous: (cos θ, sin θ)
        self._plain_q = np.array([j.idx_q for j in plain], int)
        self._plain_v = self._dofs[[j.idx_v for j in plain]]
        self._circle_q = np.array([j.idx_q for j in circle], int)
        self._circle_v = self._dofs[[j.idx_v for j in circle]]
        self.ee_body = self.model.body(EE).id
        self.ee_site = self.model.site(EE).id
        self._jacobian = np.zeros((3, self.model.nv))
        native = settings.contact == "native"
        self._ee_geom = self.model.geom(EE).id if native else -1
        self._obstacle_of = {self.model.geom(obstacle_geom(i)).id: i
                             for i in range(len(contact.obstacles))} if native else {}
        self._wrench = np.zeros(6)

    # ------------------------------------------------------------------ state
    def set_state(self, q: FloatArray, v: FloatArray) -> None:
        """Set MuJoCo's qpos, qvel from Pinocchio's q (rad, m) and v (rad/s, m/s)."""
        d = self.data
        d.qpos[self._plain_v] = q[self._plain_q]
        d.qpos[self._circle_v] = np.arctan2(q[self._circle_q + 1], q[self._circle_q])
        d.qvel[self._dofs] = v

    def state(self) -> tuple[FloatArray, FloatArray]:
        """Pinocchio's (q, v) of MuJoCo's state (new arrays)."""
        d = self.data
        q = np.empty(self.nq)
        q[self._plain_q] = d.qpos[self._plain_v]
        angle = d.qpos[self._circle_v]
        q[self._circle_q], q[self._circle_q + 1] = np.cos(angle), np.sin(angle)
        return q, d.qvel[self._dofs]

    def set_torque(self, tau: FloatArray) -> None:
        """Apply joint torques τ (N·m, N), held until the next call."""
        self.data.qfrc_applied[self._dofs] = tau

    # ------------------------------------------------------------------ end effector, contact
    def ee_point(self) -> tuple[FloatArray, FloatArray]:
        """End-effector point x (m) and its velocity ẋ (m/s) at the current state, world
        frame (MuJoCo's kinematics; new arrays)."""
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, self._jacobian, None, self.ee_site)
        return d.site_xpos[self.ee_site].copy(), self._jacobian @ d.qvel

    def apply_ee_force(self, force: FloatArray) -> None:
        """Apply ``force`` (N, world frame) at the end-effector point, held until the next
        call."""
        self.data.xfrc_applied[self.ee_body, :3] = force

    def native_contact(self, out: FloatArray, faces: np.ndarray) -> FloatArray:
        """Run MuJoCo's forward dynamics at the current state and write the contact force on
        the environment (N, world frame) into ``out`` and each obstacle's face in contact (−1
        for none) into ``faces``; returns ``out``."""
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        out[:] = 0.0
        faces[:] = -1
        strongest = np.zeros(len(faces))
        wrench = self._wrench
        for i in range(d.ncon):
            c = d.contact[i]
            if c.efc_address < 0:
                continue
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            box = self._obstacle_of[g2 if g1 == self._ee_geom else g1]
            sign = 1.0 if g1 == self._ee_geom else -1.0
            mujoco.mj_contactForce(m, d, i, wrench)
            frame = c.frame.reshape(3, 3)        # rows: normal (geom1 → geom2), tangents
            force = sign * (frame.T @ wrench[:3])    # on geom2: on the box when geom1 is ee
            out += force
            outward = -sign * frame[0]
            axis = int(np.argmax(np.abs(outward)))
            if wrench[0] > strongest[box]:
                strongest[box] = wrench[0]
                faces[box] = 2 * axis + (outward[axis] > 0.0)
        return out


class MujocoSimulator(Simulator):
    """The closed loop of :class:`Simulator` (same sensors, controller, reference, task log,
    torque clipping and result) with MuJoCo as the plant.

    Parameters
    ----------
    plant, controller, sensors, contact, trajectory, params, task, metadata, torque_limit
        As for :class:`Simulator` (MuJoCo steps with ``params.physics_dt`` and
        ``params.integrator``).
    settings : the MuJoCo plant's contact.
    """

    def __init__(self, plant: Robot, controller: Controller, sensors: Sensors,
                 contact: ContactModel, trajectory: Trajectory, params: SimulationParams,
                 task: TaskCoordinates, settings: MujocoSettings,
                 metadata: dict[str, Any] | None = None,
                 torque_limit: FloatArray | None = None) -> None:
        super().__init__(plant, controller, sensors, contact, trajectory, params, task,
                         {**(metadata or {}), "mujoco_version": mujoco.__version__},
                         torque_limit)
        self.settings = settings

    @classmethod
    def like(cls, simulator: Simulator, settings: MujocoSettings) -> MujocoSimulator:
        """The MuJoCo loop with every part of ``simulator`` but its physics."""
        s = simulator
        return cls(s.plant, s.controller, s.sensors, s.contact, s.trajectory, s.params, s.task,
                   settings, s.metadata, s.torque_limit)

    python_plant = False                 # MuJoCo integrates; problem() checks its step

    def physics(self, q0: FloatArray) -> MujocoPhysics:
        """MuJoCo as the plant of a run from q0 (rad).

        Raises
        ------
        ParameterError
            If MuJoCo cannot run this plant, its obstacles and steps (:func:`problem`).
        """
        reason = problem(self.plant, self.contact, self.params, self.settings, q0)
        if reason is not None:
            raise ParameterError(reason)
        return MujocoPhysics(MujocoPlant(self.plant, self.contact, self.settings, self.params),
                             self.contact, self.settings, self.params.substeps)


class MujocoPhysics:
    """MuJoCo as the :class:`~hybrid_impedance.plant.simulation.Physics` of the closed loop
    (contact as the module docstring says).

    Parameters
    ----------
    mj : the plant's MuJoCo model and data.
    contact : the obstacles (their penalty force in penalty mode).
    settings : the MuJoCo settings (the contact mode).
    substeps : MuJoCo steps per control period.
    """

    nonfinite = "the joint state became non-finite (NaN, inf or too large for MuJoCo)"

    def __init__(self, mj: MujocoPlant, contact: ContactModel, settings: MujocoSettings,
                 substeps: int) -> None:
        self.mj, self.contact, self.substeps = mj, contact, substeps
        self.native = settings.contact == "native"
        self._F = np.zeros(3)
        self._faces = (np.full(len(contact.obstacles), -1, dtype=np.int8) if self.native
                       else contact.faces)

    def reset(self, q: FloatArray, v: FloatArray) -> None:
        self.mj.set_state(q, v)

    def _penalty_force(self) -> FloatArray:
        """F_e at the current state, and −F_e applied at the end effector; returns x."""
        x, xdot = self.mj.ee_point()
        self.contact.force(x, xdot, self._F)
        self.mj.apply_ee_force(-self._F)
        return x

    def sense(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, np.ndarray]:
        mj = self.mj
        q, v = mj.state()
        if self.native:
            mj.native_contact(self._F, self._faces)
            x = mj.data.site_xpos[mj.ee_site].copy()
        else:
            x = self._penalty_force()
        return q, v, x, self._F, self._faces

    def advance(self, tau: FloatArray) -> float:
        mj, native = self.mj, self.native
        m, d = mj.model, mj.data
        mj.set_torque(tau)
        for j in range(self.substeps):
            if j and not native:
                self._penalty_force()
            mujoco.mj_step(m, d)
        if any(d.warning[w].number for w in _BAD_STATE):
            return float("nan")
        return float(np.max(np.abs(d.qvel)))
