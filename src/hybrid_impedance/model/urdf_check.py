"""Validation of a URDF file before Pinocchio sees it, with yourdfpy.

Each failure becomes a :class:`~hybrid_impedance.robot.RobotModelError` that names the file, the
element and the fix: malformed XML, a mesh file that cannot be found, a link with zero or
negative mass (zero mass *and* zero inertia marks a frame-only link and is accepted, as in the
UR descriptions), an inertia matrix that is not positive definite or violates the triangle
inequality.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import URDFError

__all__ = ["URDFError", "check_urdf", "resolve_mesh"]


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


def check_urdf(path: Path, package_dirs: tuple[str, ...] = ()) -> None:
    """Raise :class:`URDFError` if the URDF at ``path`` is malformed or physically invalid."""
    import xml.etree.ElementTree as ET

    import yourdfpy

    try:
        ET.parse(path)           # strict: yourdfpy and urdfdom both recover from some bad XML
    except ET.ParseError as err:
        raise URDFError(f"{path}: not a valid URDF (malformed XML: {err}); fix the XML at "
                        "that line") from err
    try:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False,
                                  build_collision_scene_graph=False, load_meshes=False,
                                  load_collision_meshes=False)
    except Exception as err:   # lxml and yourdfpy raise many types for bad XML
        raise URDFError(f"{path}: not a valid URDF ({type(err).__name__}: {err}); "
                        "fix the XML (an editor with XML checking shows the line)") from err
    if not urdf.robot.links:
        raise URDFError(f"{path}: the URDF has no <link> elements")
    for link in urdf.robot.links:
        for kind, items in (("visual", link.visuals), ("collision", link.collisions)):
            for item in items:
                mesh = item.geometry.mesh if item.geometry is not None else None
                if mesh is not None and resolve_mesh(mesh.filename, path, package_dirs) is None:
                    raise URDFError(
                        f"{path}: link {link.name!r} {kind} mesh {mesh.filename!r} not found; "
                        "pass the folder that holds its package as package_dirs, or fix the "
                        "filename")
        inertial = link.inertial
        if inertial is None:
            continue
        inertia = np.asarray(inertial.inertia, dtype=float)
        massless = inertial.mass == 0 and not np.any(inertia)   # a frame-only "dummy" link
        if massless:
            continue
        if inertial.mass is None or not inertial.mass > 0:
            raise URDFError(f"{path}: link {link.name!r} has mass {inertial.mass}; a link's "
                            "<inertial><mass value> must be > 0 (a massless link has no "
                            "<inertial>, or zero mass and zero inertia)")
        eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
        if eig[0] <= 0 or eig[2] > eig[0] + eig[1] + 1e-12 * max(eig[2], 1.0):
            raise URDFError(
                f"{path}: link {link.name!r} has an inertia with principal moments "
                f"{np.round(eig, 9).tolist()} kg·m²; they must be > 0 and each at most the sum "
                "of the other two (triangle inequality): fix <inertia>")
