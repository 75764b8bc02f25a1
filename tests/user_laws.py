"""Two controllers a user writes, for the tests of a law written in Python on the compiled
loop: the how-to's TaskPD (docs/how-to/your-controller.md, as written there) and a law that
uses the task's dynamics, the measured force and diagnostics of its own."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import hybrid_impedance as hi


@dataclass(frozen=True)
class TaskPD(hi.ControllerParams, tag="test-user-task-pd"):
    """The how-to's PD law on the task error with gravity compensation."""

    stiffness: float = 400.0                     # N/m (N·m/rad on a joint task)
    damping: float = 40.0                        # N·s/m

    def build(self, model, control_dt, task):
        return TaskPDLaw(self, task)


class TaskPDLaw:
    diagnostics = {"error_norm": 1}

    def __init__(self, params, task):
        self.params, self.task, self.dim = params, task, task.dim

    def reset(self):
        pass

    def step(self, measurement, reference):
        task = self.task
        task.update(measurement.q, measurement.v)   # the controller's model at the measurement
        e, e_dot = task.errors(reference.position, reference.velocity)
        force = -self.params.stiffness * e - self.params.damping * e_dot
        tau = task.joint_torque(force) + task.terms.G
        return hi.ControlOutput(tau, force, {"error_norm": np.array([np.linalg.norm(e)])})


@dataclass(frozen=True)
class TaskInverseDynamics(hi.ControllerParams, tag="test-user-task-inverse-dynamics"):
    """F_c = M_T (ẍ_d − K e − D ė) + C_T ẋ + G_T + F_e on the task's dynamics, with the
    diagonal of M_T, the error's norm and a step count as its diagnostics."""

    stiffness: float = 200.0                     # 1/s²
    damping: float = 30.0                        # 1/s

    def build(self, model, control_dt, task):
        return TaskInverseDynamicsLaw(self, task)


class TaskInverseDynamicsLaw:
    def __init__(self, params, task):
        self.params, self.task, self.dim = params, task, task.dim
        self.diagnostics = {"inertia_diagonal": task.dim, "error_norm": 1, "steps": 1}
        self.steps = 0

    def reset(self):
        self.steps = 0

    def step(self, measurement, reference):
        task, params = self.task, self.params
        task.update(measurement.q, measurement.v)
        e, e_dot = task.errors(reference.position, reference.velocity)
        M, C, G = task.dynamics()
        acceleration = reference.acceleration - params.stiffness * e - params.damping * e_dot
        force = M @ acceleration + C @ task.xdot + G + task.measured_force(measurement.force)
        self.steps += 1
        return hi.ControlOutput(task.joint_torque(force), force, {
            "inertia_diagonal": np.diag(M).copy(), "error_norm": np.array([np.linalg.norm(e)]),
            "steps": np.array([float(self.steps)])})
