"""Drawing the parts of a scene into a meshcat visualizer: robot, obstacles, paths, force arrow.

Every function and class here takes a ``meshcat.Visualizer`` node (live or offline) and draws
under it, in the world frame of the simulation (z up, metres). Colours are ``0xRRGGBB`` integers.

A robot's visual meshes are counted from their files (:func:`visual_triangles`) before
Pinocchio loads them, and a robot of more triangles than the budget
(:data:`~hybrid_impedance.model.resources.TRIANGLES`, ``HI_MAX_TRIANGLES``) is refused in one line
(:func:`check_triangles`): the meshes are not decimated, the user decimates them or raises the
limit.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path

import meshcat.geometry as mg
import meshcat.transformations as tf
import numpy as np
import pinocchio as pin
import umsgpack
from pinocchio.visualize import MeshcatVisualizer

from ...model.files import MESH, URDF, open_input, read_input
from ...model.resources import TRIANGLES, check_work
from ...model.robot import Robot, example_robot_data_files
from ...model.urdf_check import resolve_mesh
from ...plant.contact import BoxObstacle

__all__ = ["PALETTE", "visual_model", "mesh_arrays", "RobotDrawing", "draw_obstacles", "draw_path",
           "ForceArrow", "set_camera", "rgba", "visual_triangles", "check_triangles"]

PALETTE = (0x1F77B4, 0xFF7F0E, 0x2CA02C, 0xD62728, 0x9467BD, 0x8C564B)
"""Run colours, in the order of matplotlib's default cycle (as in
:mod:`hybrid_impedance.present.plots`)."""

OBSTACLE_COLOR = 0x8C8C8C
PATH_COLOR = 0x202020


def rgba(color: int, alpha: float = 1.0) -> list[float]:
    """``0xRRGGBB`` as the [r, g, b, a] list (each in [0, 1]) that Pinocchio takes."""
    return [((color >> 16) & 255) / 255, ((color >> 8) & 255) / 255, (color & 255) / 255, alpha]


def visual_model(robot: Robot) -> pin.GeometryModel:
    """The visual geometry of a robot, its URDF ``<visual>`` meshes and primitives, attached to
    the joints of ``robot.model`` (also when joints of the URDF are locked in it). A joint whose
    links have no ``<visual>`` at all is drawn as a sphere with a rod to its child joint (or to
    the frames it carries), so that every robot is visible; a child joint or frame at the
    joint's own origin gets no rod (it would have zero length).

    A robot from example-robot-data takes that package's URDF and mesh folder; one from a URDF
    file resolves ``package://`` URIs in ``robot.package_dirs`` and then in the folders above the
    URDF file, as :func:`~hybrid_impedance.model.urdf_check.check_urdf` did (Pinocchio falls back on
    ``ROS_PACKAGE_PATH``).
    """
    urdf, package_dirs = _urdf_files(robot)
    geometry = pin.buildGeomFromUrdf(robot.model, urdf, pin.GeometryType.VISUAL,
                                     package_dirs=package_dirs or None)
    _add_sticks(robot.model, geometry)
    return geometry


def _urdf_files(robot: Robot) -> tuple[str, list[str]]:
    """The URDF file of ``robot`` and the folders its ``package://`` URIs resolve against."""
    urdf, package_dirs = robot.source, list(robot.package_dirs)
    if urdf.startswith("example-robot-data:"):
        path, root = example_robot_data_files(urdf.split(":", 1)[1])
        return str(path), [str(root)]
    return urdf, package_dirs + [str(folder) for folder in Path(urdf).resolve().parents]


_CHUNK = 1 << 20


def _stl_triangles(path: Path) -> int:
    """A binary STL's count from its header (when the size matches it), else an ASCII STL's
    ``endfacet`` lines."""
    with open_input(path, MESH) as stream:
        head = stream.read(84)
    if len(head) == 84:
        count = int.from_bytes(head[80:84], "little")
        if path.stat().st_size == 84 + 50 * count:
            return count
    return _count(path, rb"endfacet")


def _count(path: Path, word: bytes) -> int:
    """How often ``word`` occurs in the file (streamed)."""
    total, tail = 0, b""
    with open_input(path, MESH) as stream:
        while chunk := stream.read(_CHUNK):
            data = tail + chunk
            total += data.count(word)
            tail = data[-(len(word) - 1):]          # shorter than the word: never counted twice
    return total


def _obj_triangles(path: Path) -> int:
    """An OBJ's triangles: its ``f`` lines (a polygon of k corners counted as k − 2)."""
    total, rest = 0, b""
    with open_input(path, MESH) as stream:
        while chunk := stream.read(_CHUNK):
            lines = (rest + chunk).split(b"\n")
            rest = lines.pop()
            total += sum(max(len(line.split()) - 3, 0) for line in lines
                         if line.startswith(b"f "))
    return total + (max(len(rest.split()) - 3, 0) if rest.startswith(b"f ") else 0)


def _ply_triangles(path: Path) -> int:
    """A PLY's faces, from its header (``element face N``)."""
    with open_input(path, MESH) as stream:
        head = stream.read(65536)
    match = re.search(rb"(?m)^element\s+face\s+(\d+)", head)
    return int(match[1]) if match else 0


_DAE_COUNT = re.compile(rb"<(?:triangles|polylist|polygons|tristrips|trifans)\b[^>]*?"
                        rb"\bcount\s*=\s*[\"'](\d+)")


def _dae_triangles(path: Path) -> int:
    """A COLLADA file's primitives: the ``count`` of its ``<triangles>``, ``<polylist>`` and
    the like (a polygon counted once)."""
    total, tail = 0, b""
    with open_input(path, MESH) as stream:
        while chunk := stream.read(_CHUNK):
            data = tail + chunk
            cut = data.rfind(b"<")                  # the last tag may be cut: scanned next
            if cut < 0 or len(data) - cut > 4096:   # none, or in a long text: no tag is cut
                cut = len(data)
            total += sum(int(m[1]) for m in _DAE_COUNT.finditer(data, 0, cut))
            tail = data[cut:]
    return total + sum(int(m[1]) for m in _DAE_COUNT.finditer(tail))


_TRIANGLES = {".stl": _stl_triangles, ".obj": _obj_triangles, ".ply": _ply_triangles,
              ".dae": _dae_triangles}
"""Triangles of a mesh file by its extension, counted without loading it."""


def visual_triangles(robot: Robot) -> int:
    """The triangles of ``robot``'s URDF ``<visual>`` meshes, counted from their files (a mesh
    used twice counts twice; a URDF or a mesh that cannot be read counts 0: Pinocchio, which
    loads them next, reports it)."""
    urdf, package_dirs = _urdf_files(robot)
    try:
        root = ET.fromstring(read_input(urdf, URDF))
    except (OSError, ET.ParseError):
        return 0
    total = 0
    for mesh in root.iterfind("link/visual/geometry/mesh"):
        path = resolve_mesh(mesh.get("filename", ""), Path(urdf), tuple(package_dirs))
        count = _TRIANGLES.get(path.suffix.lower()) if path is not None else None
        if count is not None and path is not None:
            try:
                total += count(path)
            except OSError:
                pass
    return total


def check_triangles(robot: Robot) -> None:
    """Refuse to draw ``robot`` if its visual meshes have more triangles than the budget
    (:data:`~hybrid_impedance.model.resources.TRIANGLES`), before any mesh is loaded.

    Raises
    ------
    ResourceLimitError
        With the count, the limit and how to lower it or raise the limit.
    """
    check_work(f"drawing the visual meshes of {robot.name}", visual_triangles(robot),
               "decimate the meshes (e.g. Blender's Decimate modifier) or draw without them "
               "(--no-replay)", TRIANGLES)


def _add_sticks(model: pin.Model, geometry: pin.GeometryModel, radius: float = 0.02) -> None:
    """Primitive stand-ins for the joints that carry no visual geometry."""
    import coal

    drawn = {g.parentJoint for g in geometry.geometryObjects}
    for j in range(1, model.njoints):
        if j in drawn:
            continue
        ends = [model.jointPlacements[c].translation for c in range(j + 1, model.njoints)
                if model.parents[c] == j]
        ends += [f.placement.translation for f in model.frames if f.parentJoint == j]
        ends = [end for end in ends if np.linalg.norm(end) > 1e-9]   # no zero-length rod
        geometry.addGeometryObject(pin.GeometryObject(
            f"{model.names[j]}_joint", j, pin.SE3.Identity(), coal.Sphere(1.5 * radius)))
        for k, end in enumerate(ends[:1]):
            length = float(np.linalg.norm(end))
            axis = end / length
            rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis).matrix()
            geometry.addGeometryObject(pin.GeometryObject(
                f"{model.names[j]}_rod{k}", j, pin.SE3(rotation, 0.5 * end),
                coal.Cylinder(radius, length)))


def mesh_arrays(geometry: object) -> tuple[np.ndarray, np.ndarray] | None:
    """``(vertices, faces)`` (N×3 float32 in m, M×3 uint32) of a mesh as Pinocchio loaded it
    (coal, through assimp: the URDF scale applied and the Collada file read as for the
    dynamics and collision models), or None for a primitive shape."""
    import coal

    if not isinstance(geometry, coal.BVHModelBase) or geometry.num_tris == 0:
        return None
    vertices = np.asarray(geometry.vertices(), dtype=np.float32)
    triangles = map(geometry.tri_indices, range(geometry.num_tris))
    faces = np.array([(t[0], t[1], t[2]) for t in triangles],
                     dtype=np.uint32)
    return vertices, faces


class _ShadedMesh(mg.Geometry):
    """A triangle mesh with per-vertex normals (meshcat's ``TriangularMeshGeometry`` has
    none, so three.js would draw it unlit)."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        super().__init__()
        self.vertices, self.faces = vertices, faces
        corners = vertices[faces]                                   # M×3×3
        face_normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        normals = np.zeros_like(vertices)
        for k in range(3):
            np.add.at(normals, faces[:, k], face_normals)
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        self.normals = (normals / np.where(length > 0, length, 1.0)).astype(np.float32)

    def lower(self, object_data: object) -> dict:
        return {"uuid": self.uuid, "type": "BufferGeometry", "data": {
            "attributes": {"position": mg.pack_numpy_array(self.vertices.T),
                           "normal": mg.pack_numpy_array(self.normals.T)},
            "index": {"itemSize": 3, "type": "Uint32Array",
                      "array": umsgpack.Ext(0x16, self.faces.T.tobytes("F")),
                      "normalized": False}}}


class RobotDrawing:
    """A robot drawn from its visual model under ``vis``.

    Each mesh is the one Pinocchio loaded for the visual model (so it sits where
    ``pin.updateGeometryPlacements`` puts it), sent as a binary triangle mesh in one colour;
    primitives are drawn by Pinocchio's ``MeshcatVisualizer``.

    Parameters
    ----------
    robot
        The robot; only its kinematics and its visual geometry are used.
    vis
        The meshcat node to draw under (the geometry goes to ``vis/robot/visuals/<name>``).
    color
        One colour for the whole robot, meshes included (``None`` keeps the URDF's material
        colours).

    Raises
    ------
    ResourceLimitError
        If the robot's visual meshes have more triangles than ``HI_MAX_TRIANGLES`` allows
        (:func:`check_triangles`), before any is loaded.
    """

    def __init__(self, robot: Robot, vis, color: int | None = None) -> None:
        check_triangles(robot)
        self.vis = vis
        self._viz = MeshcatVisualizer(robot.model, None, visual_model(robot))
        self._viz.initViewer(viewer=vis)
        self._viz.viewerRootNodeName = "robot"
        self._viz.viewerVisualGroupName = "robot/visuals"
        gm = self._viz.visual_model
        self._scales = []
        for g in gm.geometryObjects:
            arrays = mesh_arrays(g.geometry)
            if arrays is None:
                self._viz.loadViewerGeometryObject(g, pin.GeometryType.VISUAL,
                                                   None if color is None else rgba(color))
                self._scales.append(np.diag([*g.meshScale, 1.0]))
                continue
            tint = _hex(g.meshColor) if color is None else color
            vis[self._viz.getViewerNodeName(g, pin.GeometryType.VISUAL)].set_object(
                _ShadedMesh(*arrays), mg.MeshPhongMaterial(color=tint, shininess=30.0))
            self._scales.append(np.eye(4))                 # the vertices are scaled already
        moving = [i for i, g in enumerate(gm.geometryObjects) if g.parentJoint != 0]
        self._ids = moving
        self.nodes = [self._viz.getViewerNodeName(gm.geometryObjects[i],
                                                  pin.GeometryType.VISUAL) for i in moving]
        """Paths (relative to ``vis``) of the geometries that move with the joints."""

    def poses(self, q: np.ndarray) -> list[np.ndarray]:
        """Rigid world poses (4×4) of the moving geometries at joint positions q (rad), in the
        order of :attr:`nodes` (an animation sets these; the scale is set once by
        :meth:`draw`)."""
        viz = self._viz
        pin.forwardKinematics(viz.model, viz.data, np.asarray(q, dtype=float))
        pin.updateGeometryPlacements(viz.model, viz.data, viz.visual_model, viz.visual_data)
        return [viz.visual_data.oMg[i].homogeneous for i in self._ids]

    def draw(self, q: np.ndarray) -> None:
        """Place the whole robot at joint positions q (rad), the fixed geometry included, with
        the primitives' scales."""
        viz = self._viz
        pin.forwardKinematics(viz.model, viz.data, np.asarray(q, dtype=float))
        pin.updateGeometryPlacements(viz.model, viz.data, viz.visual_model, viz.visual_data)
        for g, placement, scale in zip(viz.visual_model.geometryObjects, viz.visual_data.oMg,
                                       self._scales, strict=True):
            node = self._viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
            self.vis[node].set_transform(placement.homogeneous @ scale)


def _hex(color: np.ndarray) -> int:
    """An [r, g, b, a] colour (each in [0, 1]) as ``0xRRGGBB``."""
    r, g, b = (int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in color[:3])
    return (r << 16) | (g << 8) | b


def draw_obstacles(vis, obstacles: Iterable[BoxObstacle], color: int = OBSTACLE_COLOR,
                   opacity: float = 0.3) -> None:
    """Translucent boxes under ``vis/obstacles/<name>``."""
    for ob in obstacles:
        node = vis["obstacles"][ob.name]
        node.set_object(mg.Box([2.0 * h for h in ob.half_extents]),
                        mg.MeshLambertMaterial(color=color, opacity=opacity, transparent=True))
        node.set_transform(tf.translation_matrix(ob.center))


def draw_path(node, points: np.ndarray, color: int = PATH_COLOR, linewidth: float = 2.0) -> None:
    """A polyline through ``points`` (N×3, m) as the object of ``node``."""
    positions = np.ascontiguousarray(np.asarray(points, dtype=np.float32).T)
    node.set_object(mg.Line(mg.PointsGeometry(positions),
                            mg.LineBasicMaterial(color=color, linewidth=linewidth)))


def _rotation_y_to(direction: np.ndarray) -> np.ndarray:
    """4×4 rotation taking +y onto the unit vector ``direction``."""
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(y, direction)
    s, c = float(np.linalg.norm(axis)), float(y @ direction)
    if s < 1e-12:
        return np.eye(4) if c > 0 else tf.rotation_matrix(np.pi, [1.0, 0.0, 0.0])
    return tf.rotation_matrix(np.arctan2(s, c), axis / s)


class ForceArrow:
    """An arrow at a point along a force, its length proportional to the force's magnitude.

    The arrow node is ``vis/force``: its +y axis points along the force, with a shaft
    (``force/shaft``, a unit cylinder scaled in y) and a cone head (``force/head``).

    Parameters
    ----------
    vis
        The meshcat node to draw under.
    scale
        Arrow length per newton, m/N.
    color
        Arrow colour.
    radius
        Shaft radius, m (the head is 2.5 times as wide and 5 times as long).
    """

    def __init__(self, vis, scale: float = 0.01, color: int = 0xD62728,
                 radius: float = 0.006) -> None:
        self.node, self.scale, self.radius = vis["force"], float(scale), float(radius)
        self._shown = False
        material = mg.MeshLambertMaterial(color=color)
        self.node["shaft"].set_object(mg.Cylinder(1.0, radius), material)
        self.node["head"].set_object(
            mg.Cylinder(5.0 * radius, radiusTop=0.0, radiusBottom=2.5 * radius), material)
        self.node.set_property("visible", False)

    def geometry(self, point: np.ndarray, force: np.ndarray) -> tuple[np.ndarray, float, bool]:
        """Pose of the arrow node (4×4, rigid), shaft length (m) and visibility for a force
        (N) applied at ``point`` (m); a zero force gives an invisible arrow."""
        force = np.asarray(force, dtype=float)
        magnitude = float(np.linalg.norm(force))
        pose = tf.translation_matrix(np.asarray(point, dtype=float))
        if magnitude == 0.0:
            return pose, 0.0, False
        return pose @ _rotation_y_to(force / magnitude), self.scale * magnitude, True

    def head_offset(self, length: float) -> list[float]:
        """Position of the head's centre in the arrow frame for a shaft of ``length`` m."""
        return [0.0, length + 2.5 * self.radius, 0.0]

    def draw(self, point: np.ndarray, force: np.ndarray) -> None:
        """Show the arrow for ``force`` (N) at ``point`` (m), or hide it if the force is zero."""
        pose, length, visible = self.geometry(point, force)
        if visible != self._shown:
            self.node.set_property("visible", visible)
            self._shown = visible
        if not visible:
            return
        self.node.set_transform(pose)
        self.node["shaft"].set_transform(tf.translation_matrix([0.0, 0.5 * length, 0.0])
                                         @ np.diag([1.0, max(length, 1e-6), 1.0, 1.0]))
        self.node["head"].set_transform(tf.translation_matrix(self.head_offset(length)))


def set_camera(vis, position) -> None:
    """Put the default camera at ``position`` (world frame, m)."""
    x, y, z = (float(a) for a in position)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])
