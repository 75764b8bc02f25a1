"""Validation of a URDF file before Pinocchio sees it, and of the model Pinocchio builds from it.

:func:`check_urdf` parses the file strictly (the standard library's XML parser), lets yourdfpy
check its structure, and then reads every number of every ``<link>``, ``<joint>`` and
``<material>`` itself, because yourdfpy coerces some values and urdfdom, Pinocchio's C++ parser,
silently drops an ``<inertial>`` it cannot read (the link then weighs nothing). It refuses:

* text that is not a plain decimal number (``inf``, ``nan``, ``1_0``) or a number that
  overflows to infinity;
* a link with zero or negative mass (zero mass *and* zero inertia marks a frame-only link and
  is accepted, as in the UR descriptions), an inertia with a negative principal moment or one
  that violates the triangle inequality;
* negative joint damping, friction, effort or velocity limits (a limit of 0 means "no limit",
  as in some example-robot-data descriptions), a lower position limit above the upper one, a
  zero joint axis, non-positive primitive sizes, a zero mesh scale, colours outside [0, 1];
* a mesh that cannot be found, has no mesh extension, is empty or is not in the format its
  extension says (an STL file must parse).

:func:`check_model` then compares the Pinocchio model with the file (same joints, same mass on
every body) and refuses ``<mimic>`` joints that are not locked. Each failure is a
:class:`~hybrid_impedance.model.errors.URDFError` whose one-line message names the file, the
element and the fix.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Callable, Collection
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import URDFError, one_line
from .files import MESH, URDF, open_input, read_input

__all__ = ["URDFError", "URDFDescription", "check_urdf", "check_model", "resolve_mesh"]

_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
"""A decimal number as urdfdom reads it (no ``inf``, ``nan``, hexadecimal or underscores)."""
_NON_FINITE = re.compile(r"[+-]?(inf|infinity|nan)", re.IGNORECASE)

_AXIS_JOINTS = ("revolute", "continuous", "prismatic", "planar")
_LIMITED_JOINTS = ("revolute", "prismatic")


@dataclass(frozen=True)
class _Rule:
    """How many numbers an attribute holds and the range they must be in."""

    count: int = 1
    test: Callable[[np.ndarray], np.bool_] = lambda v: np.True_
    must: str = ""


_ANY = _Rule()
_TRIPLE = _Rule(3)
_POSITIVE = _Rule(1, lambda v: np.all(v > 0), "be > 0 (a size, m)")
_LIMIT = _Rule(1, lambda v: np.all(v >= 0), "be >= 0 (0 means no limit)")
_FRICTION = _Rule(1, lambda v: np.all(v >= 0), "be >= 0 (a friction coefficient)")
_RULES = {
    "xyz": _TRIPLE, "rpy": _TRIPLE, "value": _ANY,
    **dict.fromkeys(("ixx", "ixy", "ixz", "iyy", "iyz", "izz"), _ANY),
    "size": _Rule(3, lambda v: np.all(v > 0), "be > 0 (box edge lengths, m)"),
    "radius": _POSITIVE, "length": _POSITIVE,
    "scale": _Rule(3, lambda v: np.all(v != 0), "be non-zero (a negative scale mirrors)"),
    "rgba": _Rule(4, lambda v: np.all((v >= 0) & (v <= 1)), "be in [0, 1]"),
    "lower": _ANY, "upper": _ANY, "effort": _LIMIT, "velocity": _LIMIT,
    "damping": _FRICTION, "friction": _FRICTION,
    **dict.fromkeys(("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity",
                     "rising", "falling", "reference_position", "multiplier", "offset"), _ANY),
}
"""Every numeric attribute of the URDF elements below, by name."""

_GEOMETRY = {"box": ("size",), "cylinder": ("radius", "length"), "capsule": ("radius", "length"),
             "sphere": ("radius",), "mesh": ("scale",)}
_NUMERIC: dict[str, dict[str, tuple[str, ...]]] = {
    "link": {
        "inertial/origin": ("xyz", "rpy"), "inertial/mass": ("value",),
        "inertial/inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
        **{f"{kind}/origin": ("xyz", "rpy") for kind in ("visual", "collision")},
        **{f"{kind}/geometry/{shape}": attributes for kind in ("visual", "collision")
           for shape, attributes in _GEOMETRY.items()},
        "visual/material/color": ("rgba",),
    },
    "joint": {
        "origin": ("xyz", "rpy"), "axis": ("xyz",),
        "limit": ("lower", "upper", "effort", "velocity"), "dynamics": ("damping", "friction"),
        "safety_controller": ("soft_lower_limit", "soft_upper_limit", "k_position",
                              "k_velocity"),
        "calibration": ("rising", "falling", "reference_position"),
        "mimic": ("multiplier", "offset"),
    },
    "material": {"color": ("rgba",)},
}
"""The numeric attributes of each top-level element, by the path of the child holding them."""


@dataclass(frozen=True)
class URDFDescription:
    """What :func:`check_urdf` read from a valid URDF file, to check Pinocchio's model against.

    Attributes
    ----------
    path
        The URDF file.
    joints
        Names of its moving (non-fixed) joints, in file order.
    masses
        Mass of every link that has an ``<inertial>``, kg.
    bodies
        The Pinocchio body each link belongs to: the name of its nearest moving joint towards
        the root, or ``"universe"`` for links fixed to the root.
    mimic
        Each moving joint with a ``<mimic>``, mapped to the joint it mimics.
    """

    path: Path
    joints: tuple[str, ...]
    masses: dict[str, float]
    bodies: dict[str, str]
    mimic: dict[str, str]

    def body_masses(self) -> dict[str, float]:
        """Mass of each Pinocchio body, kg: the sum of the masses of its links."""
        totals: dict[str, float] = {}
        for link, mass in self.masses.items():
            body = self.bodies[link]
            totals[body] = totals.get(body, 0.0) + mass
        return totals


def _owner(element: ET.Element) -> str:
    """``link 'l1'``: the kind and name of a top-level URDF element, for messages."""
    return f"{element.tag} {element.get('name')!r}"


def _check_attribute(path: Path, owner: str, where: str, attribute: str, text: str) -> None:
    """Refuse an attribute with too few or too many numbers, text that is not a plain decimal
    number, a number that is not finite or one out of its range (:data:`_RULES`)."""
    rule, tokens = _RULES[attribute], text.split()
    element = f"{owner} <{where} {attribute}={text!r}>"
    if len(tokens) != rule.count:
        raise URDFError(f"{path}: {element} has {len(tokens)} number(s), not {rule.count}; "
                        f"write {rule.count} number(s) separated by spaces")
    for token in tokens:
        if _NON_FINITE.fullmatch(token) or (_NUMBER.fullmatch(token)
                                            and not np.isfinite(float(token))):
            raise URDFError(f"{path}: {element} is not finite; every number in a URDF must be "
                            "finite: fix the value")
        if not _NUMBER.fullmatch(token):
            raise URDFError(f"{path}: {element}: {token!r} is not a plain decimal number, "
                            "which Pinocchio's URDF parser would drop; write it as, e.g., 0.25")
    if not rule.test(np.array([float(t) for t in tokens])):
        raise URDFError(f"{path}: {element} must {rule.must}; fix the value")


def _check_numbers(path: Path, root: ET.Element) -> None:
    """Check every numeric attribute of every top-level link, joint and material."""
    for kind, children in _NUMERIC.items():
        for element in root.findall(kind):
            for where, attributes in children.items():
                for child in element.findall(where):
                    for attribute in attributes:
                        text = child.get(attribute)
                        if text is not None:
                            _check_attribute(path, _owner(element), where, attribute, text)


def _value(element: ET.Element, where: str, attribute: str) -> float | None:
    """A number already checked by :func:`_check_numbers`, or None if absent."""
    child = element.find(where)
    text = None if child is None else child.get(attribute)
    return None if text is None else float(text)


def _inertia_matrix(path: Path, link: ET.Element) -> np.ndarray:
    """The 3×3 inertia of a link's ``<inertial>``, kg·m²."""
    entries = {a: _value(link, "inertial/inertia", a)
               for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    missing = [a for a, v in entries.items() if v is None]
    if missing:
        raise URDFError(f"{path}: {_owner(link)} <inertial> has no <inertia> {missing}; give "
                        "all six of ixx, ixy, ixz, iyy, iyz, izz (kg·m²)")
    e = {a: float(v) for a, v in entries.items() if v is not None}
    return np.array([[e["ixx"], e["ixy"], e["ixz"]], [e["ixy"], e["iyy"], e["iyz"]],
                     [e["ixz"], e["iyz"], e["izz"]]])


def _link_mass(path: Path, link: ET.Element) -> float:
    """The mass of a link with an ``<inertial>``, kg, checked with its inertia: zero mass and
    zero inertia (a frame-only link), or mass > 0 and principal moments that are >= 0 and obey
    the triangle inequality, as those of every real mass distribution do. The limits of that
    set are accepted: a point mass (zero inertia, as in baxter's and talos_arm's descriptions)
    and a thin rod (moments 0, I, I, as in finger_edu's)."""
    mass = _value(link, "inertial/mass", "value")
    inertia = _inertia_matrix(path, link)
    if mass == 0 and not np.any(inertia):
        return 0.0
    if mass is None:
        raise URDFError(f"{path}: {_owner(link)} <inertial> has no <mass value>; give the "
                        "link's mass, kg (or remove the <inertial> of a massless link)")
    if not mass > 0:
        raise URDFError(f"{path}: link {link.get('name')!r} has mass {mass}; a link's "
                        "<inertial><mass value> must be > 0 (a massless link has no "
                        "<inertial>, or zero mass and zero inertia)")
    eig = np.linalg.eigvalsh(inertia)
    tolerance = 1e-12 * max(eig[2], 1.0)
    if eig[0] < -tolerance or eig[2] > eig[0] + eig[1] + tolerance:
        raise URDFError(
            f"{path}: link {link.get('name')!r} has an inertia with principal moments "
            f"{np.round(eig, 9).tolist()} kg·m²; they must be >= 0 and each at most the sum "
            "of the other two (triangle inequality): fix <inertia>")
    return mass


def _check_joint(path: Path, joint: ET.Element) -> None:
    """A moving joint's axis is non-zero and its lower position limit is not above the upper."""
    kind = joint.get("type")
    axis = joint.find("axis")
    if kind in _AXIS_JOINTS and axis is not None and axis.get("xyz") is not None:
        if not any(float(t) for t in axis.get("xyz", "").split()):
            raise URDFError(f"{path}: {_owner(joint)} <axis xyz={axis.get('xyz')!r}> is zero; "
                            "give the joint's axis as a non-zero vector, e.g. xyz=\"0 0 1\"")
    lower, upper = _value(joint, "limit", "lower"), _value(joint, "limit", "upper")
    if kind in _LIMITED_JOINTS and lower is not None and upper is not None and lower > upper:
        raise URDFError(f"{path}: {_owner(joint)} <limit lower={lower} upper={upper}> has its "
                        "lower position limit above the upper one; swap or fix them")


def _bodies(path: Path, root: ET.Element) -> dict[str, str]:
    """Each link's Pinocchio body: its nearest moving joint towards the root (``"universe"``
    for links fixed to the root), as Pinocchio's URDF parser merges fixed-joint children into
    their parent's body."""
    joint_of: dict[str, tuple[ET.Element, str]] = {}
    for joint in root.findall("joint"):
        child, parent = joint.find("child"), joint.find("parent")
        if child is not None and parent is not None:
            joint_of[child.get("link", "")] = (joint, parent.get("link", ""))
    bodies = {}
    for link in root.findall("link"):
        name = current = link.get("name", "")
        for _ in range(len(joint_of) + 1):
            if current not in joint_of:
                bodies[name] = "universe"
                break
            joint, current = joint_of[current]
            if joint.get("type") != "fixed":
                bodies[name] = joint.get("name", "")
                break
        else:
            raise URDFError(f"{path}: the joints above link {name!r} form a loop; a URDF "
                            "describes a tree: remove the joint that closes it")
    return bodies


def _mimic(root: ET.Element) -> dict[str, str]:
    """Each moving joint with a ``<mimic>``, mapped to the joint it mimics."""
    return {j.get("name", ""): mimic.get("joint", "")
            for j in root.findall("joint")
            if j.get("type") != "fixed" and (mimic := j.find("mimic")) is not None}


def resolve_mesh(filename: str, urdf_path: Path, package_dirs: tuple[str, ...]) -> Path | None:
    """The file a URDF mesh URI points to, or None if it cannot be found.

    ``package://pkg/rest`` is looked up as ``D/pkg/rest`` for every D in ``package_dirs`` and in
    the folders above the URDF file (as ROS and Pinocchio do); ``file://`` and plain paths are
    taken relative to the URDF's folder.
    """
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        roots = [Path(d) for d in package_dirs] + list(urdf_path.resolve().parents)
        candidates = [root / rest for root in roots]
        package, _, inner = rest.partition("/")
        candidates += [root / inner for root in urdf_path.resolve().parents
                       if root.name == package]
    else:
        plain = filename[len("file://"):] if filename.startswith("file://") else filename
        candidates = [urdf_path.parent / plain]
    return next((c for c in candidates if c.is_file()), None)


def _stl_parses(mesh: Path) -> bool:
    from trimesh.exchange.stl import load_stl

    with open_input(mesh, MESH) as stream:
        try:
            faces = load_stl(stream).get("faces")
        except Exception:         # trimesh raises many types for data that is not an STL
            return False
    return faces is not None and len(faces) > 0


def _head(mesh: Path, size: int = 65536) -> bytes:
    with open_input(mesh, MESH) as stream:
        return stream.read(size)


def _is_collada(mesh: Path) -> bool:
    return b"<COLLADA" in _head(mesh, 4096)


def _is_obj(mesh: Path) -> bool:
    head = _head(mesh)
    return b"\0" not in head and re.search(rb"(?m)^v\s", head) is not None


def _is_ply(mesh: Path) -> bool:
    return _head(mesh, 3) == b"ply"


_MESH_FORMATS: dict[str, Callable[[Path], bool]] = {
    ".stl": _stl_parses, ".dae": _is_collada, ".obj": _is_obj, ".ply": _is_ply}
"""For each mesh extension, whether a file holds that format: an STL parses into at least one
triangle, a COLLADA file says so in its first 4 KiB, an OBJ is text with a vertex line in its
first 64 KiB, a PLY starts with its magic word."""


def _check_mesh(path: Path, owner: str, uri: str, package_dirs: tuple[str, ...]) -> None:
    """A mesh URI resolves to a non-empty file of a mesh format that matches its extension."""
    mesh = resolve_mesh(uri, path, package_dirs)
    if mesh is None:
        raise URDFError(f"{path}: {owner} mesh {uri!r} not found; pass the folder that holds "
                        "its package as package_dirs, or fix the filename")
    extension = mesh.suffix.lower()
    if extension not in _MESH_FORMATS:
        raise URDFError(f"{path}: {owner} mesh {uri!r} ({mesh}) is not a mesh file; give a "
                        f"{', '.join(_MESH_FORMATS)} file")
    if mesh.stat().st_size == 0:
        raise URDFError(f"{path}: {owner} mesh {uri!r} ({mesh}) is empty; export the mesh "
                        "again or fix the filename")
    if not _MESH_FORMATS[extension](mesh):
        raise URDFError(f"{path}: {owner} mesh {uri!r} ({mesh}) is not a valid "
                        f"{extension[1:].upper()} file; export the mesh again or point the "
                        "filename at the mesh")


def _check_meshes(path: Path, root: ET.Element, package_dirs: tuple[str, ...]) -> None:
    for link in root.findall("link"):
        for kind in ("visual", "collision"):
            for mesh in link.findall(f"{kind}/geometry/mesh"):
                _check_mesh(path, f"link {link.get('name')!r} {kind}", mesh.get("filename", ""),
                            package_dirs)


def _parse(path: Path) -> ET.Element:
    """The root element of the URDF file, parsed strictly (yourdfpy and urdfdom recover from
    some malformed XML)."""
    try:
        root = ET.fromstring(read_input(path, URDF))
    except ET.ParseError as err:
        raise URDFError(f"{path}: not a valid URDF (malformed XML: {err}); fix the XML at "
                        "that line") from err
    if not root.findall("link"):
        raise URDFError(f"{path}: the URDF has no <link> elements")
    return root


def _check_structure(path: Path) -> None:
    """Let yourdfpy read the file (after the numbers are known to be finite, so that it
    computes with none that are not)."""
    import yourdfpy

    try:
        yourdfpy.URDF.load(str(path), build_scene_graph=False,
                           build_collision_scene_graph=False, load_meshes=False,
                           load_collision_meshes=False)
    except Exception as err:   # lxml and yourdfpy raise many types for bad XML
        raise URDFError(f"{path}: not a valid URDF ({type(err).__name__}: {one_line(err)}); "
                        "fix the XML (an editor with XML checking shows the line)") from err


def check_urdf(path: Path, package_dirs: tuple[str, ...] = ()) -> URDFDescription:
    """Validate the URDF at ``path`` (see the module docstring) and describe it.

    Parameters
    ----------
    path
        The URDF file.
    package_dirs
        Folders that ``package://`` mesh URIs resolve against (see :func:`resolve_mesh`).

    Returns
    -------
    URDFDescription
        Its moving joints, link masses and bodies, and mimic joints, for :func:`check_model`.

    Raises
    ------
    URDFError
        If the file is malformed or physically invalid, or a mesh is missing or not a mesh.
    """
    root = _parse(path)
    _check_numbers(path, root)
    _check_structure(path)
    masses = {link.get("name", ""): _link_mass(path, link)
              for link in root.findall("link") if link.find("inertial") is not None}
    for joint in root.findall("joint"):
        _check_joint(path, joint)
    _check_meshes(path, root, package_dirs)
    joints = tuple(j.get("name", "") for j in root.findall("joint") if j.get("type") != "fixed")
    return URDFDescription(path, joints, masses, _bodies(path, root), _mimic(root))


def check_model(model: pin.Model, description: URDFDescription,
                locked_joints: Collection[str] = ()) -> None:
    """Raise :class:`URDFError` if the Pinocchio model built from a URDF is not what the file
    describes, or has a mimic joint that would move on its own.

    The joints must be the file's moving joints, and each body must carry the mass of its
    links. The invariant: Pinocchio gives each moving joint one body and appends to it the
    inertia of every link fixed to it through fixed joints (and to the ``universe`` body those
    fixed to the root), so the mass of the body of joint j equals the sum of the ``<mass>`` of
    the links whose nearest moving joint towards the root is j (within 1e-12, relative: only the
    order of the additions differs). A body lighter than that holds an ``<inertial>`` that the
    C++ parser dropped.

    Parameters
    ----------
    model
        The model Pinocchio built from ``description.path``, before any joint is locked.
    description
        What :func:`check_urdf` read from the file.
    locked_joints
        The joints that will be locked; a mimic joint among them is accepted (it stays at its
        reference position instead of following the joint it mimics).
    """
    _check_joint_names(model, description)
    _check_body_masses(model, description)
    _check_mimic(description, locked_joints)


def _check_joint_names(model: pin.Model, description: URDFDescription) -> None:
    built, described = set(list(model.names)[1:]), set(description.joints)
    if built != described:
        raise URDFError(
            f"{description.path}: Pinocchio's model has the joints {sorted(built - described)} "
            f"that the file does not move and lacks its moving joints "
            f"{sorted(described - built)}; check those joints' type, parent and child")


def _check_body_masses(model: pin.Model, description: URDFDescription) -> None:
    expected = description.body_masses()
    for j, name in enumerate(model.names):
        mass, should = model.inertias[j].mass, expected.get(name, 0.0)
        if abs(mass - should) > 1e-12 * should:
            links = [k for k, body in description.bodies.items()
                     if body == name and k in description.masses]
            raise URDFError(
                f"{description.path}: Pinocchio's body of joint {name!r} has mass {mass:.12g} kg "
                f"but the links {links} on it have {should:.12g} kg: the C++ URDF parser "
                "dropped or changed an <inertial>; write their <inertial> with plain decimal "
                "numbers")


def _check_mimic(description: URDFDescription, locked_joints: Collection[str]) -> None:
    free = [(j, leader) for j, leader in description.mimic.items() if j not in locked_joints]
    if free:
        joint, leader = free[0]
        raise URDFError(
            f"{description.path}: joint {joint!r} has <mimic joint={leader!r}>, which Pinocchio "
            f"would drop (the joint would move on its own); lock it with "
            f"locked_joints=[{joint!r}] (--lock on the command line) or remove the <mimic>")
