"""`Robot`: a fixed-base arm loaded into Pinocchio, with its end-effector frame.

All rigid-body quantities (M, C, G, J, J̇, forward kinematics, forward dynamics) come from
Pinocchio; nothing here is hand-written for a particular robot. The task is the position of the
end-effector frame in the world frame (docs/method.md §1, p = 3), with Jacobians in Pinocchio's
``LOCAL_WORLD_ALIGNED`` convention for both J and J̇ (docs/method.md §9).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Collection, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .errors import ParameterError, RobotModelError, UnknownFrameError, one_line
from .urdf_check import check_model, check_urdf
from .validation import positive_scalar

__all__ = ["Robot", "RobotTerms", "RobotModelError", "UnknownFrameError", "bundled_urdf",
           "cached_loads", "example_robot_data_files"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"


def example_robot_data_files(name: str) -> tuple[Path, Path]:
    """The URDF file of example-robot-data's robot ``name`` and the folder its ``package://``
    URIs resolve against, found without loading the robot (its loader would build the mesh
    geometry too)."""
    loader = _loader(name)
    model_path = _model_path(loader)
    return ((model_path / loader.path / loader.urdf_subpath / loader.urdf_filename).resolve(),
            (model_path / ".." / "..").resolve())


def _model_path(loader: Any) -> Path:
    """The folder example-robot-data's ``loader`` finds its robot's files under."""
    from example_robot_data.utils import getModelPath

    relative = Path(loader.path) / loader.urdf_subpath / loader.urdf_filename
    return Path(loader.model_path or getModelPath(str(relative)))


def _loader(name: str) -> Any:
    """The example-robot-data loader class of ``name`` (a fixed-base robot), or a
    :class:`RobotModelError` naming the nearest fixed-base names."""
    import difflib

    from example_robot_data.robots_loader import ROBOTS

    loader = ROBOTS.get(name)
    arms = sorted(n for n, c in ROBOTS.items() if not c.free_flyer)
    if loader is None:
        near = difflib.get_close_matches(name, arms, n=3, cutoff=0.5)
        hint = f"did you mean {' or '.join(near)}? " if near else ""
        raise RobotModelError(f"{name!r} is not an example-robot-data robot; {hint}its "
                              f"fixed-base arms are {', '.join(arms)}")
    return loader


def _example_robot_data_model(name: str) -> tuple[pin.Model, np.ndarray]:
    """Pinocchio's model of example-robot-data's robot ``name`` and its reference posture, as
    the package's loader builds them (same URDF, same SRDF posture and rotor parameters) but
    without the visual and collision geometry, which a run never uses (a viewer builds it from
    the URDF: :func:`~hybrid_impedance.present.viz.scene.visual_model`). A loader with its own
    construction, or one of an SDF file, is run as it is."""
    from example_robot_data.utils import RobotLoader, readParamsFromSrdf

    loader = _loader(name)
    own = any("__init__" in vars(k) for k in loader.__mro__ if k not in (RobotLoader, object))
    if own or not loader.urdf_filename:
        wrapper = loader().robot
        return wrapper.model, np.asarray(wrapper.q0, dtype=float)
    urdf, _ = example_robot_data_files(name)
    model = pin.buildModelFromUrdf(str(urdf))
    if not loader.srdf_filename:
        return model, pin.neutral(model)
    srdf = _model_path(loader) / loader.path / loader.srdf_subpath / loader.srdf_filename
    q0 = readParamsFromSrdf(model, str(srdf), False, loader.has_rotor_parameters,
                            loader.ref_posture)
    return model, np.asarray(q0, dtype=float)


def bundled_urdf(name: str) -> Path:
    """Path of a URDF shipped with the package, e.g. ``bundled_urdf("cool_arm_3dof")``."""
    path = _URDF_DIR / f"{name}.urdf"
    if not path.exists():
        available = sorted(p.stem for p in _URDF_DIR.glob("*.urdf"))
        raise RobotModelError(f"no bundled URDF named {name!r}; bundled: {available}")
    return path


_LOADED: dict[tuple[object, ...], Robot] = {}
_CACHING = [0]
_CACHE_LOCK = threading.Lock()


@contextlib.contextmanager
def cached_loads() -> Iterator[None]:
    """Within the block, :meth:`Robot.load` builds each robot once per process.

    Parsing and checking an example-robot-data arm takes 0.5–0.8 s, more than a short run: a
    tuner or a sweep running many scenarios of one arm in one process pays it once. The first
    load of a (source, ee_frame, locked_joints) keeps the built robot; later loads return a new
    :class:`Robot` around a copy of its Pinocchio model (under 1 ms), with its own data, so no
    two callers share mutable state. A URDF file is keyed by its path, modification time and
    size too, so an edited file is loaded again. Outside every such block (the default) each
    load reads the description afresh. Thread-safe; blocks may nest.
    """
    with _CACHE_LOCK:
        _CACHING[0] += 1
    try:
        yield
    finally:
        with _CACHE_LOCK:
            _CACHING[0] -= 1


def _cache_key(source: str, ee_frame: str | None,
               locked_joints: Collection[str] | str) -> tuple[object, ...]:
    """What identifies a loaded robot: the arguments, and a file's path, mtime and size."""
    locked = locked_joints if isinstance(locked_joints, str) else tuple(locked_joints)
    path = Path(source) if source.endswith(".urdf") or Path(source).is_file() else \
        _URDF_DIR / f"{source}.urdf"
    stamp = None
    if path.is_file():
        stat = path.stat()
        stamp = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    return (source, ee_frame, locked, stamp)


@dataclass(slots=True)
class RobotTerms:
    """Dynamics and task kinematics of a robot at one state (q, v), SI units.

    Attributes
    ----------
    M : (n, n) joint-space inertia matrix, kg·m².
    C : (n, n) Coriolis matrix (Pinocchio's ``computeCoriolisMatrix``), so that C v is the
        Coriolis and centrifugal torque and Ṁ − 2C is skew-symmetric, N·m·s.
    G : (n,) generalised gravity torque, N·m.
    J : (p, n) frame Jacobian in ``LOCAL_WORLD_ALIGNED``: the linear rows (p = 3, m/rad), then
        the angular ones (p = 6, rad/rad).
    dJ : (p, n) its time derivative J̇.
    x : (3,) end-effector origin in the world frame, m.
    rotation : (3, 3) end-effector orientation in the world frame.
    xdot : (p,) frame velocity J v: linear (m/s), then angular (rad/s) for p = 6.
    """

    M: np.ndarray
    C: np.ndarray
    G: np.ndarray
    J: np.ndarray
    dJ: np.ndarray
    x: np.ndarray
    rotation: np.ndarray
    xdot: np.ndarray

    @classmethod
    def zeros(cls, n: int, p: int = 3) -> RobotTerms:
        """Zero terms for an n-joint robot and a p-dimensional (3 or 6) task."""
        return cls(np.zeros((n, n)), np.zeros((n, n)), np.zeros(n), np.zeros((p, n)),
                   np.zeros((p, n)), np.zeros(3), np.eye(3), np.zeros(p))


_EE_EXACT = ("ee", "tool0", "ee_link", "end_effector", "tcp")
_EE_CONTAINS = ("tcp", "end_effector", "_ee", "hand", "tool")


def _default_ee_frame(model: pin.Model) -> str:
    """The frame a user most likely means by "the end effector": an exact conventional name
    ("ee", "tool0", ...), else the last frame whose name contains "tcp", "end_effector", "_ee",
    "hand" or "tool", else the model's last frame."""
    names = [f.name for f in model.frames]
    for name in _EE_EXACT:
        if name in names:
            return name
    for pattern in _EE_CONTAINS:
        matches = [n for n in names if pattern in n.lower()]
        if matches:
            return matches[-1]
    return names[-1]


def _locked_names(model: pin.Model, locked: Collection[str] | str, label: str) -> list[str]:
    """The joints to lock: ``locked`` checked against the model's joints, or for ``"auto"`` the
    joints whose names contain "finger" or "gripper", unless that would leave fewer than three
    joints (the robot is then a finger or a gripper itself)."""
    names = list(model.names)[1:]
    if locked == "auto":
        chosen = [n for n in names if "finger" in n.lower() or "gripper" in n.lower()]
        return chosen if len(names) - len(chosen) >= 3 else []
    chosen = list(locked)
    unknown = [n for n in chosen if n not in names]
    if unknown:
        raise RobotModelError(f"cannot lock {unknown} in {label}: no such joint; joints: "
                              f"{', '.join(names)}")
    if set(names) <= set(chosen):
        raise RobotModelError(f"locked_joints={chosen} locks every joint of {label}, which "
                              "leaves nothing to control; lock fewer joints (at least one must "
                              "move)")
    return chosen


def _lock_joints(model: pin.Model, q_ref: np.ndarray,
                 locked: list[str]) -> tuple[pin.Model, np.ndarray]:
    """Reduced model with the named joints fixed at their reference positions, and the
    reference configuration of the joints that remain."""
    if not locked:
        return model, q_ref
    try:
        reduced = pin.buildReducedModel(model, [model.getJointId(n) for n in locked], q_ref)
    except (RuntimeError, ValueError) as err:
        raise RobotModelError(f"Pinocchio could not lock the joints {locked}: "
                              f"{one_line(err)}; pass locked_joints=() (or other names) to "
                              "keep them") from err
    kept = [model.joints[model.getJointId(n)] for n in list(reduced.names)[1:]]
    return reduced, np.concatenate([q_ref[j.idx_q:j.idx_q + j.nq] for j in kept])


def _check_fixed_base_arm(model: pin.Model, label: str) -> None:
    """Refuse a model without moving joints or with a joint of more than one degree of
    freedom."""
    if model.nv == 0:
        raise RobotModelError(f"{label} has no moving joints")
    for j in list(model.joints)[1:]:
        if j.nv != 1:
            raise RobotModelError(
                f"{label} has a {j.shortname()} joint ({model.names[j.id]!r}) with "
                f"{j.nv} degrees of freedom: a free-floating or mobile base? This toolkit is "
                "for fixed-base arms; load the arm without its floating base (or lock that "
                "joint)")


@dataclass(init=False)
class Robot:
    """A fixed-base arm: Pinocchio model and data, and the end-effector frame of its task.

    Build one with :meth:`from_urdf`, :meth:`from_example_robot_data` or :meth:`load`.
    The controller's model and the simulated plant are two separate ``Robot`` objects (the plant
    usually made with :meth:`with_payload`), each with its own Pinocchio data.

    Parameters
    ----------
    model
        Pinocchio model of a fixed-base arm whose joints each have one degree of freedom
        (revolute, prismatic or continuous).
    ee_frame
        Name of the end-effector frame whose origin is the task point x; ``None`` picks one by
        name ("ee", "tool0", "*tcp*", ...), else the model's last frame.
    name
        Human-readable name (the URDF robot name by default).
    source
        Where the model came from (a URDF path or an example-robot-data name), for metadata.
    package_dirs
        Folders that ``package://`` URIs resolve against.
    reference_q
        A reference configuration (example-robot-data's reference posture; neutral by default),
        stored as a new float array.
    """

    model: pin.Model
    ee_frame: str
    name: str
    source: str
    package_dirs: tuple[str, ...]
    reference_q: np.ndarray
    data: pin.Data = field(repr=False)
    ee_id: int

    def __init__(self, model: pin.Model, ee_frame: str | None = "ee", name: str = "",
                 source: str = "", package_dirs: tuple[str, ...] = (),
                 reference_q: np.ndarray | None = None) -> None:
        label = name or model.name or "the model"
        _check_fixed_base_arm(model, label)
        ee_frame = _default_ee_frame(model) if ee_frame is None else ee_frame
        if not model.existFrame(ee_frame):
            frames = [f.name for f in model.frames if f.name != "universe"]
            raise UnknownFrameError(
                f"frame {ee_frame!r} is not in {label}; pass one of: {', '.join(frames)}")
        self.model, self.ee_frame = model, ee_frame
        self.name, self.source, self.package_dirs = name or model.name, source, package_dirs
        self.data = model.createData()
        self.ee_id = model.getFrameId(ee_frame)
        q_ref = pin.neutral(model) if reference_q is None else reference_q
        self.reference_q = np.array(q_ref, dtype=float)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_urdf(cls, path: str | Path, ee_frame: str | None = None,
                  package_dirs: tuple[str, ...] | list[str] = (),
                  locked_joints: Collection[str] | str = ()) -> Robot:
        """Load a robot from a URDF file, validated before and after Pinocchio reads it
        (:func:`~.urdf_check.check_urdf`, :func:`~.urdf_check.check_model`).

        Parameters
        ----------
        path
            URDF file path.
        ee_frame
            End-effector frame name (a link or joint name of the URDF).
        package_dirs
            Folders that ``package://`` URIs resolve against.
        locked_joints
            Joint names to fix at their neutral position (e.g. gripper fingers, or a
            ``<mimic>`` joint), or ``"auto"``.
        """
        path = Path(path).expanduser()
        if not path.exists():             # a folder or a FIFO: the opener says which
            raise RobotModelError(f"URDF file not found: {path}; check the path "
                                  "(relative paths are taken from the current folder)")
        package_dirs = tuple(str(Path(p).expanduser()) for p in package_dirs)
        description = check_urdf(path, package_dirs)
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as err:
            raise RobotModelError(f"Pinocchio could not build a model from {path}: "
                                  f"{one_line(err)}; fix the element it names") from err
        locked = _locked_names(model, locked_joints, str(path))
        check_model(model, description, locked)
        model, q_ref = _lock_joints(model, pin.neutral(model), locked)
        inertia = np.diag(pin.crba(model, model.createData(), q_ref))
        if np.any(inertia <= 0):
            idle = [model.names[j.id] for j in list(model.joints)[1:] if inertia[j.idx_v] <= 0]
            raise RobotModelError(f"{path}: joint(s) {idle} move no mass or inertia, so the "
                                  "inertia matrix is singular; give the links they carry an "
                                  "<inertial>")
        return cls(model, ee_frame, name=model.name, source=str(path.resolve()),
                   package_dirs=package_dirs, reference_q=q_ref)

    @classmethod
    def from_example_robot_data(cls, name: str, ee_frame: str | None = None,
                                locked_joints: Collection[str] | str = "auto") -> Robot:
        """Load a robot of ``example-robot-data`` by name (e.g. ``"ur5"``), at its reference
        posture, with its gripper fingers locked by default. Its URDF file and the model
        example-robot-data builds from it are validated as for :meth:`from_urdf`. Only the
        kinematic and inertial model is built: the meshes load when a viewer draws the
        robot."""
        if _loader(name).free_flyer:
            urdf, _ = example_robot_data_files(name)
            raise RobotModelError(
                f"example-robot-data loads {name!r} with a free-floating base; this toolkit is "
                "for fixed-base arms. If it is an arm on a fixed base, load its URDF by path "
                f"(Robot.from_urdf({str(urdf)!r})); otherwise try "
                "panda, ur5, kinova, z1, xarm7, ...")
        full, q0 = _example_robot_data_model(name)
        urdf, _ = example_robot_data_files(name)   # validated as example-robot-data read it
        locked = _locked_names(full, locked_joints, name)
        check_model(full, check_urdf(urdf), locked)
        model, q_ref = _lock_joints(full, q0, locked)
        return cls(model, ee_frame, name=name, source=f"example-robot-data:{name}",
                   reference_q=q_ref)

    @classmethod
    def load(cls, source: str | Path, ee_frame: str | None = None,
             locked_joints: Collection[str] | str = "auto") -> Robot:
        """Load from a URDF path, a bundled URDF name or an example-robot-data name.

        ``"cool_arm_3dof"`` names the bundled COOL-arm reconstruction; ``"example-robot-data:ur5"``
        or ``"ur5"`` an example-robot-data robot; anything ending in ``.urdf`` is a file path.
        ``ee_frame=None`` picks the end-effector frame by name (see :class:`Robot`). Within
        :func:`cached_loads` a robot is built once per process.
        """
        text = str(source)
        if not _CACHING[0]:
            return cls._load(text, ee_frame, locked_joints)
        key = _cache_key(text, ee_frame, locked_joints)
        with _CACHE_LOCK:
            cached = _LOADED.get(key)
        if cached is None:
            cached = cls._load(text, ee_frame, locked_joints)
            with _CACHE_LOCK:
                _LOADED[key] = cached
        return cls(pin.Model(cached.model), cached.ee_frame, name=cached.name,
                   source=cached.source, package_dirs=cached.package_dirs,
                   reference_q=cached.reference_q)

    @classmethod
    def _load(cls, text: str, ee_frame: str | None,
              locked_joints: Collection[str] | str) -> Robot:
        """:meth:`load` without the cache."""
        if text.endswith(".urdf") or Path(text).is_file():
            return cls.from_urdf(text, ee_frame, locked_joints=locked_joints)
        if (_URDF_DIR / f"{text}.urdf").exists():
            return cls.from_urdf(bundled_urdf(text), ee_frame, locked_joints=locked_joints)
        name = text.split(":", 1)[1] if text.startswith("example-robot-data:") else text
        return cls.from_example_robot_data(name, ee_frame, locked_joints)

    def with_payload(self, mass: float, offset=(0.0, 0.0, 0.0)) -> Robot:
        """A copy of this robot carrying a point mass rigidly attached to the end effector.

        Parameters
        ----------
        mass
            Payload mass, kg (> 0).
        offset
            Position of the payload in the end-effector frame, m.
        """
        mass = positive_scalar("payload mass", mass)
        offset = np.asarray(offset, dtype=float)
        if offset.shape != (3,) or not np.all(np.isfinite(offset)):
            raise ParameterError(f"payload offset must be 3 finite numbers, got {offset}")
        model = pin.Model(self.model)
        frame = model.frames[self.ee_id]
        com_in_joint = frame.placement.act(offset)
        model.inertias[frame.parentJoint] += pin.Inertia(mass, com_in_joint, np.zeros((3, 3)))
        return Robot(model, self.ee_frame, name=f"{self.name}+{mass:g}kg", source=self.source,
                     package_dirs=self.package_dirs, reference_q=self.reference_q)

    # ------------------------------------------------------------------ queries
    @property
    def nv(self) -> int:
        """Number of joints n (velocity dimension)."""
        return self.model.nv

    @property
    def nq(self) -> int:
        """Configuration dimension (2 per continuous joint, 1 per other joint)."""
        return self.model.nq

    def integrate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """q ⊕ dq on the configuration manifold (q + dq for revolute and prismatic joints)."""
        return pin.integrate(self.model, q, dq)

    def difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """q1 ⊖ q0, the velocity that moves q0 to q1 in unit time."""
        return pin.difference(self.model, q0, q1)

    @property
    def frame_names(self) -> list[str]:
        return [f.name for f in self.model.frames]

    @property
    def effort_limit(self) -> np.ndarray:
        """Joint effort limits from the model, N·m."""
        return np.array(self.model.effortLimit)

    @property
    def joint_damping(self) -> np.ndarray:
        """Viscous joint friction coefficients (URDF ``<dynamics damping>``), N·m·s/rad."""
        return np.array(self.model.damping)

    def friction_torque(self, v: np.ndarray) -> np.ndarray:
        """Joint friction f(q̇) of (3.44): viscous, ``D q̇``, N·m (what the plant loses)."""
        return self.model.damping * v

    def neutral(self) -> np.ndarray:
        return pin.neutral(self.model)

    def ee_position(self, q) -> np.ndarray:
        """End-effector position x(q) in the world frame, m."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.data.oMf[self.ee_id].translation.copy()

    def gravity(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def energy(self, q, v) -> float:
        """Total mechanical energy (kinetic + potential), J."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        return float(pin.computeKineticEnergy(self.model, self.data, q, v)
                     + pin.computePotentialEnergy(self.model, self.data, q))

    # ------------------------------------------------------------------ per-step evaluation
    def evaluate(self, q: np.ndarray, v: np.ndarray, out: RobotTerms) -> RobotTerms:
        """Set ``out``'s M, C, G, J, J̇, x, R and ẋ at (q, v) (J rows as ``out.J`` has).

        One Coriolis pass (which also computes the joint placements, J and J̇), one CRBA and one
        gravity pass: three Pinocchio sweeps per call. The arrays are Pinocchio's fresh copies.
        """
        m, d, f, p = self.model, self.data, self.ee_id, out.J.shape[0]
        out.C = pin.computeCoriolisMatrix(m, d, q, v)
        placement = pin.updateFramePlacement(m, d, f)
        out.x, out.rotation = placement.translation, placement.rotation
        # reshape: Pinocchio returns the 6×1 Jacobians of a one-joint model as 1-D arrays
        out.J = pin.getFrameJacobian(m, d, f, _LWA).reshape(6, -1)[:p]
        out.dJ = pin.getFrameJacobianTimeVariation(m, d, f, _LWA).reshape(6, -1)[:p]
        out.xdot = out.J @ v
        out.M = pin.crba(m, d, q)
        out.G = pin.computeGeneralizedGravity(m, d, q)
        return out

    def point_kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End-effector position x(q) (m) and position Jacobian J(q) (m/rad), new arrays."""
        m, d, f = self.model, self.data, self.ee_id
        pin.computeJointJacobians(m, d, q)
        x = pin.updateFramePlacement(m, d, f).translation
        return x, pin.getFrameJacobian(m, d, f, _LWA).reshape(6, -1)[:3]

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations of ``M q̈ + C q̇ + G + f(q̇) = τ`` (ABA), rad/s², with the joint
        friction f of :meth:`friction_torque`."""
        return pin.aba(self.model, self.data, q, v, tau - self.friction_torque(v))
