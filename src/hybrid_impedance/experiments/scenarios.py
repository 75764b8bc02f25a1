"""Named scenarios. ``thesis()`` is Section 3.3.3 of the seed (docs/method.md §7).

Defaults chosen where docs/method.md §7 leaves the choice open (each is a parameter):

* integrator RK4 with a 1 ms step, control period 1 ms (ZOH): the peak z impact force is the
  same to 0.01 N at 0.5 ms and 0.25 ms (semi-implicit Euler needs 0.1 ms to come within 2 %);
* pseudo-differentiator time constant 5 ms; k̂(0) = 0;
* pseudo-inverse damping λ = 0 while σ_min(J) ≥ 0.04 m, rising to 1e-3 m² at a singularity;
* the surface is the box x ∈ [0.08, 0.55] m, y ∈ [0, 0.55] m, z ∈ [0.23, 0.33] m (top face at
  z_e = 0.33 m; it spans, with 5 cm or more to spare, every (x, y) the end effector visits below
  z = 0.36 m in the four thesis runs, and leaves the robot's base outside; 10 cm deep, so that even
  a soft surface pressed down to z_d = 0.30 m is left through its top face), K = 10⁴ N/m; the
  vertical wall is the box x ∈ [0.08, 0.15] m, y ∈ [0, 0.55] m, z ∈ [0.30, 0.36] m (face at
  x_e = 0.15 m, touched from +x, 3 cm above the surface, sunk into it so that x and z contact can
  coexist as in the seed), K = 2000 N/m; no contact damping;
* the link data of the COOL-arm reconstruction ``urdf/cool_arm_3dof.urdf``;
* the intended faces: the surface's top ("+z") and the wall's face towards the arm ("+x");
  the impact metrics count only contacts there.

Their arguments are read strictly by their annotations (:func:`~hybrid_impedance.model.
serialization.strict_arguments`): ``thesis(contact_aware="false")`` is a one-line
:class:`~hybrid_impedance.ParameterError`, not a truthy flag.

``contact_aware=True`` gives the best contact-aware configuration of ABSMC-PID found by
``studies/contact_aware.toml`` (:func:`contact_aware_options`), on the same scenario.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from ..control.absmc_pid import ABSMCPIDParams
from ..control.contact_aware import ApproachShaping, ApproachSurface, ContactSelection
from ..control.impedance import Impedance, VariableC2
from ..control.tasks import EndEffectorPose, EndEffectorPosition, TaskSpec
from ..model.errors import Argument, ParameterError, RobotModelError
from ..model.interfaces import FloatArray
from ..model.robot import Robot
from ..model.serialization import strict_arguments
from ..plant.contact import BoxObstacle
from ..plant.integrators import stable_physics_dt
from ..plant.sensors import SensorParams
from ..plant.simulation import SimulationParams
from .placement import check_payload, check_reach, working_configuration
from .scenario import Scenario
from .seed_figures import SEED_FIGURES
from .trajectory import CosineTrajectory, thesis_reference
from .wall_survey import check_wall_survey

__all__ = ["THESIS_IMPEDANCE", "SEED_FIGURES", "approach_surfaces", "contact_aware_options",
           "default", "defaults", "elbow_branch", "thesis", "thesis_controller",
           "thesis_obstacles", "wall", "working_configuration"]


THESIS_IMPEDANCE = Impedance(inertia=0.2, damping=(10.0, 16.0, 8.0), stiffness=(120.0, 320.0, 80.0))
"""docs/method.md §7: M_d = 0.2 I kg, B_d = diag(10, 16, 8) N·s/m, K_d = diag(120, 320, 80) N/m."""

THESIS_INERTIA_ESTIMATE = np.diag([2.5, 2.5, 10.0])
"""The seed's constant M̂_T = M̄_b = diag(2.5, 2.5, 10) kg."""


def thesis_obstacles() -> tuple[BoxObstacle, ...]:
    """The surface at z_e = 0.33 m (K_z = 10⁴ N/m) and the wall at x_e = 0.15 m (K_x = 2000 N/m)."""
    return (
        BoxObstacle.from_bounds("surface", (0.08, 0.0, 0.23), (0.55, 0.55, 0.33), 10_000.0,
                                intended_face="+z"),
        BoxObstacle.from_bounds("wall", (0.08, 0.0, 0.30), (0.15, 0.55, 0.36), 2_000.0,
                                intended_face="+x"),
    )


def approach_surfaces(obstacles: tuple[BoxObstacle, ...]) -> tuple[ApproachSurface, ...]:
    """The intended faces of ``obstacles`` as surfaces the controller knows (for
    :class:`~hybrid_impedance.control.contact_aware.ApproachShaping`)."""
    return tuple(ApproachSurface(ob.intended_face, ob.face_position(ob.intended_face))
                 for ob in obstacles if ob.intended_face is not None)


def contact_aware_options(obstacles: tuple[BoxObstacle, ...]) -> dict[str, Any]:
    """The best contact-aware configuration of ABSMC-PID (README, "Why the impact halves"),
    as :class:`~hybrid_impedance.control.absmc_pid.ABSMCPIDParams` fields: the force-sensed
    selection Σ(t) with its defaults (touch at 1 N, release below 0.1 N for 0.2 s,
    re-stiffening at half of c_1) and approach shaping towards the intended faces of
    ``obstacles`` (v_c = 0.05 m/s, T = 0.2 s); the integral is left as the seed has it (its
    conditional integration lowers the impact further but costs 13–23 % of free tracking on
    the thesis's y axis)."""
    return {"contact_selection": ContactSelection(),
            "approach": ApproachShaping(approach_surfaces(obstacles))}


def thesis_controller(variable_c2: bool = True, **overrides: Any) -> ABSMCPIDParams:
    """docs/method.md §7 gains: c_1 = diag(30, 40, 20), c̄_2 = diag(20, 40, 20) from
    THESIS_IMPEDANCE via
    (3.65); k_f = 1, Γ = 100, ε = 0.1, W = 10, M̂_T = diag(2.5, 2.5, 10); with ``variable_c2``
    the schedule (3.96) Σ = diag(0, 1, 0), η = diag(100, 1, 1)."""
    params: dict[str, Any] = dict(
        force_gain=1.0, adaptation_gain=100.0, leakage=0.1, reaching_gain=10.0,
        inertia_estimate=THESIS_INERTIA_ESTIMATE,
        variable_c2=VariableC2(selection=(0.0, 1.0, 0.0), eta=(100.0, 1.0, 1.0))
        if variable_c2 else None)
    params.update(overrides)
    return ABSMCPIDParams.from_impedance(THESIS_IMPEDANCE, "larger", **params)


def _check_contact_aware(variable_c2: bool, contact_aware: bool) -> None:
    """Refuse the contact-aware options without the variable c_2 they act on."""
    if contact_aware and not variable_c2:
        raise ParameterError("the contact-aware options act on the variable c_2: give ",
                             Argument("variable_c2", True), " with ",
                             Argument("contact_aware", True), field="variable_c2", value=False)

@strict_arguments
def thesis(variable_c2: bool = True, blend: float = 0.0, duration: float = 10.0,
           seed: int = 0, contact_aware: bool = False) -> Scenario:
    """The thesis experiment (docs/method.md §7).

    Parameters
    ----------
    variable_c2 : variable (3.96) or constant c_2.
    blend : 0 for the literal scenario (reference applied from t = 0 at q = 0); otherwise the
        reference is blended in from the start pose over this many seconds (docs/method.md §9).
    duration : simulated time, s.
    seed : sensor-noise seed.
    contact_aware : the variable c_2 with the options of :func:`contact_aware_options`
        (needs ``variable_c2``).
    """
    _check_contact_aware(variable_c2, contact_aware)
    kind = ("contact-aware" if contact_aware else "variable") if variable_c2 else "constant"
    obstacles = thesis_obstacles()
    options = contact_aware_options(obstacles) if contact_aware else {}
    return Scenario(
        name=f"thesis-{kind}" + (f"-blend{blend:g}s" if blend else ""),
        controller=thesis_controller(variable_c2, **options),
        reference=thesis_reference(),
        task=EndEffectorPosition(),
        robot="cool_arm_3dof",
        ee_frame="ee",
        torque_limits=False,
        payload_mass=0.5,
        q0=(0.0, 0.0, 0.0),
        blend_duration=blend,
        obstacles=obstacles,
        sensors=SensorParams(position_noise=1e-4, velocity_time_constant=0.005),
        simulation=SimulationParams(duration=duration, physics_dt=0.001, control_dt=0.001,
                                    integrator="rk4", seed=seed),
    )


def default(scenario: Callable[..., Any], option: str) -> Any:
    """The default of ``option`` of the catalogue function ``scenario`` (:func:`thesis`,
    :func:`wall`): its signature is the one place each default is written, and the command
    line and the run service read it here."""
    return inspect.signature(scenario).parameters[option].default


def defaults(scenario: Callable[..., Any], given: Mapping[str, Any]) -> dict[str, Any]:
    """``given`` (option → value) with the :func:`default` of ``scenario`` for every option
    that is None."""
    return {option: default(scenario, option) if value is None else value
            for option, value in given.items()}


def elbow_branch(q: FloatArray) -> str:
    """Elbow branch of the COOL-arm reconstruction at joint positions q: "up" when the elbow
    joint q_3 > 0 (the elbow above the shoulder–wrist line), "down" when q_3 < 0."""
    return "up" if q[2] > 0 else "down"


CONTACT_AWARE_ETA = 1e4
"""η of (3.77) on the contact axes of the contact-aware :func:`wall`, 1/m²: c_2 is soft while
|z_2| ≪ 1/√η = 1 cm (the scale of the wall's 2–2.5 cm reference depths) and back at c̄_2 beyond.
With the variable schedule's η (1 on z, 100 on the forward axis: soft for |z_2| up to 0.1–1 m,
so for the whole run once the table is touched) the contact-aware free tracking on x was up to
5.8x the constant law's on the 15 arms the wall fits (Panda 0.32 against 0.13 mm); with 1e4 it
is 0.96–1.09x, the first impact still lower on 14 of them, not on the Kinova
(docs/results/wall-arms.md)."""

ROTATIONAL_GAINS = {"c1": 20.0, "c2_bar": 20.0, "impedance_inertia": 0.2}
"""c_1, c̄_2 (1/s) and M_d of the orientation axes of the pose variant of :func:`wall`: error
poles at 20 rad/s, as the thesis's z axis."""

REACHING_STEP_RATIO = 0.1
"""W Δt / Λ_rot of the orientation axes of the pose variant of :func:`wall`: their reaching
gain W (and Γ with it) is lowered from the position axes' values until one control period of
``Λ ṡ = −W s`` moves s by at most this fraction, Λ_rot the smallest eigenvalue of the
rotational block of M_T at the start pose. A wrist's rotational inertia is 1e-3 kg·m² or less
(Kinova, Z1), so the position axes' W = 10 N·s/m would give W Δt / Λ = 10 at 1 kHz, an
unstable explicit step of the reaching law (the Kinova pose run diverged in 23 ms)."""


@strict_arguments
def wall(robot: str = "panda", *, ee_frame: str | None = None,
         locked_joints: tuple[str, ...] | str = "auto", variable_c2: bool = True,
         impedance: Impedance = THESIS_IMPEDANCE, payload: float = 0.5, radius: float = 0.05,
         duration: float = 5.0, seed: int = 0, pose: bool = False,
         contact_aware: bool = False) -> Scenario:
    """"Push against a wall" for any fixed-base arm, placed from the arm's own configuration.

    From a well-conditioned start pose x_0 (:func:`working_configuration`, the first of
    :data:`START_POSES` at which the arm holds its payload and its tool reaches the table), the
    reference is a circle of ``radius`` (m) at 1 rad/s around the point below x_0, in the
    horizontal plane, 2 cm below a table whose surface is 3 cm below x_0 (so the arm presses on
    it), starting on the side nearest the base. A wall 3 cm tall stands on the table across the
    arm's forward axis (the horizontal world axis x_0 points along most), half a radius beyond
    the circle's centre, touched from the robot's side; the table starts 5 cm behind the
    circle, so that it does not cover the robot's base. The reference is blended in over 1 s.

    The gains come from ``impedance`` by (3.65) (larger root as c_1), the adaptive and reaching
    gains are the thesis's, M̂_T is the model's M_T, and the variable c_2 treats the forward and
    vertical axes as contact axes (Σ = 0) and the lateral one as free (Σ = 1). ``ee_frame`` and
    ``locked_joints`` are as for :meth:`Robot.load`. Torques are
    clipped at the URDF effort limits; noise and payload as in the thesis. Control runs at 1 kHz
    and the RK4 physics step is 1 ms or the largest divisor of it that the robot's joint
    friction allows (:func:`~hybrid_impedance.plant.integrators.stable_physics_dt`).

    With ``pose`` the task is the end-effector pose (p = 6): the tool also holds its start
    orientation (a constant rotation vector in the reference), with :data:`ROTATIONAL_GAINS`
    on the orientation axes, which are free-motion axes of the variable c_2 (Σ = 1), and their
    reaching and adaptation gains lowered by :data:`REACHING_STEP_RATIO`; the start pose is
    then well conditioned for the whole 6-D Jacobian (σ_min ≥ 0.2), not only its position rows
    (the UR arms' wrist is singular at the 3-D start pose).

    The intended faces are the table's top ("+z") and the wall's face towards the robot; with
    ``contact_aware`` the variable c_2 has the options of :func:`contact_aware_options`
    (needs ``variable_c2``) and :data:`CONTACT_AWARE_ETA` on its contact axes.

    Raises :class:`~hybrid_impedance.model.errors.RobotModelError`, one line with the reason,
    for an arm the scenario cannot serve: at no start pose tried does it hold the payload within
    its effort limits (:func:`~hybrid_impedance.experiments.placement.check_payload`) or reach
    the table (:func:`~hybrid_impedance.experiments.placement.check_reach`); or it is an
    example-robot-data arm whose default runs diverge, miss a face or saturate
    (:func:`~hybrid_impedance.experiments.wall_survey.check_wall_survey`).
    """
    _check_contact_aware(variable_c2, contact_aware)
    check_wall_survey(robot, pose)
    model = Robot.load(robot, ee_frame, locked_joints)
    plant, q0 = _wall_start(model, payload, pose, radius)
    control_dt = 0.001
    physics_dt = control_dt / max(1.0, np.ceil(control_dt / (0.8 * stable_physics_dt(plant, q0))))
    x0 = model.ee_position(q0)
    forward, sign, table, face = _layout(x0, radius)
    lateral = 1 - forward
    center = x0.copy()
    offset, amplitude, phase = np.zeros(3), np.zeros(3), np.zeros(3)
    offset[:2], offset[2] = center[:2], table - 0.02
    amplitude[forward], phase[forward] = sign * radius, np.pi        # start nearest the base
    amplitude[lateral], phase[lateral] = radius, np.pi / 2           # sin(t + π): a circle
    lower, upper = center - 0.4, center + 0.4            # the table: 0.4 m to either side,
    lower[forward], upper[forward] = sorted((center[forward] - sign * (radius + 0.05),
                                             center[forward] + sign * 0.4))   # not under the base
    lower[2], upper[2] = table - 0.05, table
    wall_lower, wall_upper = lower.copy(), upper.copy()
    wall_upper[2] = table + 0.03
    wall_lower[forward], wall_upper[forward] = sorted((face, face + sign * 0.1))
    selection = np.zeros(3)
    selection[lateral] = 1.0
    gains = impedance.gains("larger")
    c1, c2_bar = np.broadcast_to(gains.c1, 3), np.broadcast_to(gains.c2, 3)
    inertia, eta = np.broadcast_to(impedance.inertia, 3), np.array([100.0, 100.0, 1.0])
    if contact_aware:
        eta[selection == 0] = CONTACT_AWARE_ETA
    task: TaskSpec = EndEffectorPosition()
    reaching, adaptation = np.full(3, 10.0), np.full(3, 100.0)
    if pose:
        task = EndEffectorPose()
        scale = min(1.0, REACHING_STEP_RATIO * _rotational_inertia(model, task, q0)
                    / (10.0 * control_dt))
        reaching = np.concatenate([reaching, np.full(3, 10.0 * scale)])
        adaptation = np.concatenate([adaptation, np.full(3, 100.0 * scale)])
        rotation = pin.log3(pin.SE3(model.data.oMf[model.ee_id]).rotation)
        offset, amplitude, phase = (np.concatenate([a, b]) for a, b in (
            (offset, rotation), (amplitude, np.zeros(3)), (phase, np.zeros(3))))
        rot = ROTATIONAL_GAINS
        c1, c2_bar, inertia = (np.concatenate([a, np.full(3, rot[k])]) for a, k in (
            (c1, "c1"), (c2_bar, "c2_bar"), (inertia, "impedance_inertia")))
        selection, eta = np.concatenate([selection, np.ones(3)]), np.concatenate([eta,
                                                                                  np.ones(3)])
    toward_robot = ("-" if sign > 0 else "+") + "xy"[forward]
    obstacles = (BoxObstacle.from_bounds("table", lower, upper, 10_000.0, intended_face="+z"),
                 BoxObstacle.from_bounds("wall", wall_lower, wall_upper, 2_000.0,
                                         intended_face=toward_robot))
    params = ABSMCPIDParams(
        c1=c1, c2_bar=c2_bar, impedance_inertia=inertia, force_gain=1.0,
        adaptation_gain=_gain(adaptation), leakage=0.1, reaching_gain=_gain(reaching),
        inertia_estimate=None,
        variable_c2=VariableC2(selection=tuple(selection), eta=tuple(eta))
        if variable_c2 else None, **(contact_aware_options(obstacles) if contact_aware else {}))
    kind = ("contact-aware" if contact_aware else "variable") if variable_c2 else "constant"
    return Scenario(
        name=f"wall-{robot}-{kind}" + ("-pose" if pose else ""), controller=params,
        reference=CosineTrajectory(tuple(offset), tuple(amplitude), 1.0, tuple(phase),
                                   space=task.tag),
        task=task, robot=robot, ee_frame=model.ee_frame, locked_joints=locked_joints,
        torque_limits=True,
        payload_mass=payload,
        q0=tuple(q0), blend_duration=1.0,
        obstacles=obstacles,
        sensors=SensorParams(position_noise=1e-4, velocity_time_constant=0.005),
        simulation=SimulationParams(duration=duration, physics_dt=float(physics_dt),
                                    control_dt=control_dt, integrator="rk4", seed=seed))


START_POSES = {3: ((3, 0.1), (3, 0.15), (3, 0.2), (3, 0.25), (6, 0.2), (6, 0.25), (6, 0.3)),
               6: ((6, 0.2), (6, 0.25), (6, 0.3))}
"""The start poses :func:`wall` tries for the 3-D and the 6-D task, in order, as (rows of J,
σ_min) of a :func:`working_configuration` (m/rad): the first at which the payload is held and
the table is in reach. A start near the reference configuration comes first; an arm whose
reference pose is stretched, upright or hanging climbs on to a more manipulable one, for the
position task up to the pose task's (whose wrist is well conditioned too)."""


def _wall_start(model: Robot, payload: float, pose: bool,
                radius: float) -> tuple[Robot, FloatArray]:
    """The plant (``model`` with its ``payload``, kg) and the start configuration of
    :func:`wall`: the first of :data:`START_POSES` whose working configuration passes
    :func:`check_payload` and :func:`check_reach` (the circle on the table, up to the wall);
    else the refusal at the first, the start nearest the reference configuration."""
    plant = model.with_payload(payload) if payload > 0 else model
    task_dim = 6 if pose else 3
    refusal: RobotModelError | None = None
    for dim, min_sigma in START_POSES[task_dim]:
        q0 = working_configuration(model, min_sigma=min_sigma, dim=dim)
        try:
            check_payload(plant, q0, payload)
            if model.nv >= task_dim:          # else the task says it has too few joints
                x0 = model.ee_position(q0)
                forward, _, table, face = _layout(x0, radius)
                check_reach(model, q0, _circle_points(x0, radius, table - 0.002, forward, face),
                            "the table (the reference circle on it, up to the wall)")
            return plant, q0
        except RobotModelError as err:
            refusal = refusal or err
    assert refusal is not None
    raise refusal


def _layout(x0: FloatArray, radius: float) -> tuple[int, float, float, float]:
    """Where :func:`wall` puts its table and wall for a tool starting at ``x0`` (m): the
    forward world axis (0 for x, 1 for y: the one x0 points along most), its sign, the table's
    height (3 cm below x0, m) and the wall's face along the forward axis (half a ``radius``
    beyond x0, m)."""
    forward = int(np.argmax(np.abs(x0[:2])))
    sign = 1.0 if x0[forward] >= 0 else -1.0
    return forward, sign, float(x0[2] - 0.03), float(x0[forward] + sign * 0.5 * radius)


def _circle_points(center: FloatArray, radius: float, height: float, forward: int,
                   face: float) -> FloatArray:
    """(8, 3) points of the horizontal circle of ``radius`` (m) around ``center`` at ``height``
    (m, world z), those beyond the wall's face (at ``face`` m along world axis ``forward``,
    which stops the tool there) moved back onto it."""
    angles = np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)
    points = np.column_stack([center[0] + radius * np.cos(angles),
                              center[1] + radius * np.sin(angles), np.full(8, height)])
    sign = np.sign(face - center[forward])
    points[:, forward] = sign * np.minimum(sign * points[:, forward], sign * face)
    return points


def _gain(values: FloatArray) -> float | tuple[float, ...]:
    """A diagonal gain as a scalar where all its entries are equal (as saved before)."""
    return float(values[0]) if np.all(values == values[0]) else tuple(values.tolist())


def _rotational_inertia(model: Robot, task: TaskSpec, q: FloatArray) -> float:
    """The smallest eigenvalue of the rotational block of the pose task's M_T at q, kg·m²."""
    runtime = task.build(model)
    runtime.update(q, np.zeros(model.nv))
    M_T = runtime.dynamics()[0]
    return float(np.linalg.eigvalsh(M_T[3:, 3:])[0])
