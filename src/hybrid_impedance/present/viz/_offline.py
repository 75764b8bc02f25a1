"""A Meshcat scene recorded in memory and written out as one self-contained HTML page.

:class:`OfflineWindow` is a drop-in ``window`` for :class:`meshcat.Visualizer` (it also serves as
the ``viewer`` of Pinocchio's ``MeshcatVisualizer``): it starts no server and opens no port, and
keeps every command in a scene tree exactly as meshcat's own server does, so that
:func:`scene_html` can replay the tree in a page with meshcat's ``main.min.js`` inlined. The page
opens from disk, offline.

A binary array of a geometry (a mesh's vertices, normals, faces) of at least
:data:`SHARED_BYTES` is kept once per page however many objects use it (the two arms of a pair
share their meshes): the command holds ``"@buffer:<key>"`` and the page puts the array back
before meshcat reads the command.
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
from collections.abc import Iterator, Mapping
from pathlib import Path

import meshcat
import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

__all__ = ["OfflineWindow", "scene_html", "camera_target_js", "MAIN_JS", "SHARED_BYTES"]

SHARED_BYTES = 1024
"""Geometry arrays at least this large (bytes) are stored once per page."""

MAIN_JS = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
"""meshcat's bundled viewer (three.js included), inlined into every page."""


class OfflineWindow:
    """Records meshcat commands in a scene tree instead of sending them to a server.

    Floats are packed in single precision (display precision, about 40 % smaller pages).
    """

    def __init__(self) -> None:
        self.tree = SceneTree()
        self.buffers: dict[str, umsgpack.Ext] = {}
        """Shared geometry arrays by key (see the module docstring)."""

    def _share(self, data: dict) -> None:
        """Move the large arrays of a ``set_object`` command's geometries into
        :attr:`buffers`, leaving ``"@buffer:<key>"`` in their place."""
        for geometry in data.get("object", {}).get("geometries", []):
            body = geometry.get("data", {})
            arrays = [*body.get("attributes", {}).values(), body.get("index")]
            for array in arrays:
                value = None if not isinstance(array, dict) else array.get("array")
                if isinstance(value, umsgpack.Ext) and len(value.data) >= SHARED_BYTES:
                    key = hashlib.sha256(bytes([value.type]) + value.data).hexdigest()[:24]
                    self.buffers.setdefault(key, value)
                    array["array"] = f"@buffer:{key}"

    def send(self, command) -> None:
        """Store one meshcat command (``SetObject``, ``SetTransform``, ``SetProperty``,
        ``SetAnimation``, ``Delete`` or anything whose ``lower()`` gives such a message)."""
        data = command.lower()
        kind = data["type"]
        if kind == "set_object":
            self._share(data)
        path = [part for part in data.get("path", "").split("/") if part]
        blob = umsgpack.packb(data, force_float_precision="single")
        if kind == "delete":
            if not path:
                self.tree = SceneTree()
                return
            parent = find_node(self.tree, path[:-1])
            parent.pop(path[-1], None)
            return
        node = find_node(self.tree, path)
        if kind == "set_object":
            node.object, node.properties = blob, []
        elif kind == "set_transform":
            node.transform = blob
        elif kind == "set_property":
            node.properties.append(blob)
        elif kind == "set_animation":
            node.animation = blob
        else:
            raise ValueError(f"meshcat command {kind!r} needs a live viewer")

    def get_scene(self) -> str:
        """The recorded scene as a page (what ``Visualizer.static_html()`` returns)."""
        return scene_html(self.tree, buffers=self.buffers)


def _blobs(tree) -> Iterator[bytes]:
    for node in walk(tree):
        if node.object is not None:
            yield node.object
        yield from node.properties
        if node.transform is not None:
            yield node.transform
        if node.animation is not None:
            yield node.animation


_SHARE_JS = """var kinds = {18: Uint8Array, 21: Int32Array, 22: Uint32Array, 23: Float32Array};
var unpacked = {};
function shared(value) {
  if (typeof value !== "string" || value.indexOf("@buffer:") !== 0) return value;
  var key = value.slice(8);
  if (!(key in unpacked)) {
    var raw = atob(buffers[key][1]), bytes = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    unpacked[key] = new kinds[buffers[key][0]](bytes.buffer);
  }
  return unpacked[key];
}
var handle = viewer.handle_command.bind(viewer);
viewer.handle_command = function (command) {
  if (command.type === "set_object" && command.object && command.object.geometries) {
    command.object.geometries.forEach(function (geometry) {
      var body = geometry.data || {}, attributes = body.attributes || {};
      Object.keys(attributes).forEach(function (name) {
        attributes[name].array = shared(attributes[name].array);
      });
      if (body.index) body.index.array = shared(body.index.array);
    });
  }
  handle(command);
};"""


def scene_html(tree, title: str = "MeshCat", head_js: str = "", overlay_html: str = "",
               buffers: Mapping[str, umsgpack.Ext] | None = None) -> str:
    """A self-contained page that draws a recorded scene tree.

    Parameters
    ----------
    tree
        The :class:`OfflineWindow` tree (or a meshcat server's).
    title
        Page title.
    head_js
        JavaScript run after the commands, with ``viewer`` the ``MeshCat.Viewer``.
    overlay_html
        HTML placed over the top-left corner of the 3-D view (a legend, for instance).
    buffers
        The shared geometry arrays the commands refer to (:attr:`OfflineWindow.buffers`).

    Returns
    -------
    str
        The page. The commands are base64 strings decoded in order at load time; the only
        ``http`` string in it is the XHTML namespace inside three.js.
    """
    commands = ",\n".join('"' + base64.b64encode(b).decode("ascii") + '"' for b in _blobs(tree))
    table = json.dumps({key: [ext.type, base64.b64encode(ext.data).decode("ascii")]
                        for key, ext in (buffers or {}).items()})
    return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{margin: 0;}}
#meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}
#overlay {{position: absolute; top: 8px; left: 8px; padding: 6px 10px; font: 13px sans-serif;
  background: rgba(255, 255, 255, 0.8); border-radius: 4px; pointer-events: none;}}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{f'<div id="overlay">{overlay_html}</div>' if overlay_html else ""}
<script>
{MAIN_JS.read_text(encoding="utf-8")}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var buffers = {table};
{_SHARE_JS}
var commands = [
{commands}];
commands.forEach(function (text) {{
  var raw = atob(text), bytes = new Uint8Array(raw.length);
  for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}});
{head_js}
</script>
</body>
</html>
"""


def camera_target_js(target) -> str:
    """JavaScript that points the orbit camera at ``target`` (world frame, m).

    meshcat 0.3.2 has no command for the orbit target (it is the origin); three.js is y-up, so
    world (x, y, z) is (x, z, −y) there.
    """
    x, y, z = (float(a) for a in target)
    return (f"viewer.controls.target.set({x!r}, {z!r}, {-y!r}); viewer.controls.update(); "
            "viewer.set_dirty();")
