"""Replay of simulation results as a Meshcat animation, side by side, in a page or a live viewer.

Each run gets its own group ``/meshcat/replay/<label>``, offset along y: its robot (colour-coded
when there are several runs), obstacles, desired path (dark line), end-effector trail (run colour,
growing with time) and the contact force on the robot as an arrow at the end effector. The
animation has meshcat's play / pause / reset buttons and time scrubber (Open Controls →
Animations).
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import meshcat
import meshcat.transformations as tf
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation

from ...model.errors import Argument, ParameterError
from ...model.resources import check_memory
from ...model.robot import Robot
from ...plant.contact import BoxObstacle
from ...plant.result import SimulationResult, atomic_write
from ._offline import OfflineWindow, camera_target_js, scene_html
from ._server import MeshcatServer
from .scene import (
    PALETTE,
    ForceArrow,
    RobotDrawing,
    check_triangles,
    draw_obstacles,
    draw_path,
    set_camera,
)

__all__ = ["Replay", "write_replay_html", "serve_replay"]

FRAME_BYTES = 2_000
"""Memory a replay may hold per animation frame and per drawn frame of a robot (plus three for
its arrow, trail and path), bytes: 0.57–0.74 kB measured for the thesis pair at 120 and 30 fps,
so this bound is about three times what it takes."""

Results = SimulationResult | str | Path | Mapping[str, SimulationResult | str | Path]
"""One run (a result or the path of its NPZ) or ``{label: run}``."""

ROOT = "replay"
"""Node under ``/meshcat`` holding every run."""

FIELD_OF_VIEW = 75.0
"""meshcat's default camera: vertical field of view, degrees."""

FILL = 0.9
"""Share of the view's height (from the centre to the edges) the framed scene may take."""

MAX_ARROW = 0.5
"""Longest force arrow drawn, m (a larger force is drawn this long; its run is marked)."""


@dataclass
class _Run:
    label: str
    result: SimulationResult
    robot: Robot
    obstacles: tuple[BoxObstacle, ...]
    offset: np.ndarray
    color: int


def _as_results(results: Results) -> dict[str, SimulationResult]:
    if not isinstance(results, Mapping):
        one = results if isinstance(results, SimulationResult) else SimulationResult.load(results)
        results = {one.metadata.get("scenario", {}).get("name", "run"): one}
    runs = {str(label): r if isinstance(r, SimulationResult) else SimulationResult.load(r)
            for label, r in results.items()}
    if not runs:
        raise ValueError("nothing to replay: no results given")
    for label, r in runs.items():
        if len(r) == 0:
            raise ValueError(f"result {label!r} has no samples")
        if "scenario" not in r.metadata:
            raise ValueError(f"result {label!r} has no metadata['scenario'] (robot and "
                             "obstacles); replay results of Scenario.run()")
    return runs


def _desired(result: SimulationResult) -> np.ndarray:
    """The desired end-effector points, or none for a task without them (joints)."""
    desired = result.ee_reference
    return np.zeros((0, 3)) if desired is None else desired


def _set_pose(frame, pose: np.ndarray) -> None:
    """``frame.set_transform(pose)`` for a rigid pose (4×4), with the quaternion from
    Pinocchio: meshcat's own (an eigendecomposition per call) took a third of a replay's
    time."""
    x, y, z, w = pin.Quaternion(np.ascontiguousarray(pose[:3, :3])).coeffs()
    frame.set_property("position", "vector3", [float(v) for v in pose[:3, 3]])
    frame.set_property("quaternion", "quaternion", [float(x), float(y), float(z), float(w)])


def _every_10ms(result: SimulationResult, first: int, last: int) -> np.ndarray:
    """Sample indices from ``first`` to ``last`` (both included), about 10 ms apart: enough for
    a smooth line at a tenth of the points of a 1 kHz run."""
    stride = max(1, round(0.01 / result.sample_period))
    return np.unique(np.r_[np.arange(first, last, stride), last])


class Replay:
    """Meshcat animation of one or more simulation results.

    Parameters
    ----------
    results
        A :class:`~hybrid_impedance.SimulationResult`, the path of a saved one (NPZ), or
        ``{label: result or path}`` for runs drawn side by side (in this order, along +y).
    fps
        Animation frame rate, frames per second of simulated time (at most the runs' sample
        rate: a higher one is lowered to it).
    force_scale
        Force arrow length per newton, m/N.
    spacing
        Distance between neighbouring runs along y, m (default: the y extent of the obstacles
        and paths plus 0.3 m, so that the runs do not overlap).
    trail_step
        The end-effector trail grows in pieces of this duration, s.
    view
        Direction from the centre of the paths to the camera, world frame (default: in front
        (+x), to the right and above).
    memory_limit
        Bytes (or a size such as "2G") the replay may plan to use; default: half of the
        available memory, or ``HI_MEMORY_LIMIT`` (:mod:`hybrid_impedance.model.resources`).
    marks
        ``{label: note}`` written after a run's label in the legend ("diverged at t = ...").
        The force arrow of every run is at most :data:`MAX_ARROW` long, so a diverged run's
        force stays on the screen.

    Raises
    ------
    ParameterError
        For a non-positive or non-finite fps, force scale or trail step.
    ResourceLimitError
        If the frames would need more memory than the limit, or a run's robot has more
        triangles in its visual meshes than ``HI_MAX_TRIANGLES`` allows (before any mesh is
        loaded).

    Examples
    --------
    >>> Replay({"variable": r1, "constant": r2}).save_html("replay.html")  # doctest: +SKIP
    """

    def __init__(self, results: Results, fps: float = 30.0, force_scale: float = 0.01,
                 spacing: float | None = None, trail_step: float = 0.1,
                 view: tuple[float, float, float] = (1.0, -0.45, 0.55),
                 memory_limit: int | str | None = None,
                 marks: Mapping[str, str] | None = None) -> None:
        for name, value in (("fps", fps), ("force_scale", force_scale),
                            ("trail_step", trail_step)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ParameterError(f"replay {name} must be a finite number > 0, got {value!r}")
        runs = _as_results(results)
        rate = min(1.0 / r.sample_period for r in runs.values())
        self.fps = float(min(fps, rate))
        """Frames per second of simulated time: the one asked for, at most the sample rate."""
        self.force_scale, self.trail_step = float(force_scale), trail_step
        self.marks = dict(marks or {})
        self.view = np.asarray(view, dtype=float) / np.linalg.norm(view)
        obstacles = {label: tuple(BoxObstacle(**d) for d in r.metadata["scenario"]["obstacles"])
                     for label, r in runs.items()}
        if spacing is None:
            y = [[*_desired(r)[:, 1], *r.x[:, 1], *(b for ob in obstacles[label]
                                               for b in (ob.lower[1], ob.upper[1]))]
                 for label, r in runs.items()]
            spacing = float(np.ptp(np.concatenate(y))) + 0.3
        self.runs = []
        for i, (label, r) in enumerate(runs.items()):
            scenario = r.metadata["scenario"]
            robot = Robot.load(scenario["robot"], scenario.get("ee_frame"),
                               scenario.get("locked_joints", "auto"))
            check_triangles(robot)          # before any run's meshes are loaded
            offset = np.array([0.0, (i - 0.5 * (len(runs) - 1)) * spacing, 0.0])
            self.runs.append(_Run(label, r, robot, obstacles[label], offset,
                                  PALETTE[i % len(PALETTE)]))
        duration = max(float(r.t[-1] - r.t[0]) for r in runs.values())
        self.frames = int(np.floor(duration * self.fps + 1e-9)) + 1
        """Number of animation frames (frame k shows time k / fps)."""
        drawn = sum(len(run.robot.model.frames) + 3 for run in self.runs)
        check_memory(f"a replay of {self.frames} frames", FRAME_BYTES * drawn * self.frames,
                     ("lower ", Argument("fps"), " or replay a shorter run"), memory_limit)

    # ------------------------------------------------------------------ layout
    def _scene_points(self) -> np.ndarray:
        """What the camera frames, m: every robot frame's origin at the first, middle and
        last sample, the desired and travelled paths, and the obstacles' corners."""
        points = []
        for run in self.runs:
            model, data, r = run.robot.model, run.robot.data, run.result
            for k in (0, len(r) // 2, len(r) - 1):
                pin.framesForwardKinematics(model, data, r.q[k])
                points += [frame.translation + run.offset for frame in data.oMf]
            points += list(np.concatenate([_desired(r), r.x]) + run.offset)
            for ob in run.obstacles:
                points += [np.array([x, y, z]) + run.offset for x in (ob.lower[0], ob.upper[0])
                           for y in (ob.lower[1], ob.upper[1])
                           for z in (ob.lower[2], ob.upper[2])]
        cloud = np.array(points)
        return cloud[np.isfinite(cloud).all(axis=1)]

    @property
    def camera_target(self) -> np.ndarray:
        """Centre of the box around the robots, paths and obstacles of all runs, m (where the
        camera looks)."""
        points = self._scene_points()
        return 0.5 * (points.min(axis=0) + points.max(axis=0))

    @property
    def camera_position(self) -> np.ndarray:
        """Camera position, m: along ``view`` from :attr:`camera_target`, at the nearest
        distance from which every point of the scene (:meth:`_scene_points`) is in the view,
        in perspective, within :data:`FILL` of its height and 95 % of its width in a 16:10
        window (meshcat's 75° vertical field of view)."""
        points = self._scene_points() - self.camera_target
        back = self.view
        up = np.array([0.0, 0.0, 1.0]) - back[2] * back
        up /= np.linalg.norm(up)
        across, high, along = points @ np.cross(back, up), points @ up, points @ back
        tangent = math.tan(math.radians(FIELD_OF_VIEW / 2))

        def fits(distance: float) -> bool:
            depth = distance - along                       # > 0: in front of the camera
            return bool((depth > 0.05).all()
                        and (np.abs(high) <= FILL * tangent * depth).all()
                        and (np.abs(across) <= 0.95 * 1.6 * tangent * depth).all())

        near, far = 0.0, 1.0
        while not fits(far):
            near, far = far, 2.0 * far
        for _ in range(40):
            middle = 0.5 * (near + far)
            near, far = (near, middle) if fits(middle) else (middle, far)
        return self.camera_target + far * back

    # ------------------------------------------------------------------ drawing
    def _indices(self, result: SimulationResult) -> np.ndarray:
        times = result.t[0] + np.arange(self.frames) / self.fps
        return np.clip(np.searchsorted(result.t, times + 1e-9, side="right") - 1, 0,
                       len(result) - 1)

    def draw(self, vis: meshcat.Visualizer) -> None:
        """Draw the runs and their animation into a meshcat visualizer (live or offline),
        replacing what was under ``/meshcat/replay``, and set the camera position."""
        vis[ROOT].delete()
        animation = Animation(default_framerate=self.fps)
        for run in self.runs:
            self._draw_run(vis[ROOT][run.label.replace("/", "_")], run, animation)
        set_camera(vis, self.camera_position)
        vis["/Axes"].set_property("visible", len(self.runs) == 1)   # world origin = robot base
        vis.set_animation(animation, play=True, repetitions=1)

    def _draw_run(self, node, run: _Run, animation: Animation) -> None:
        r, idx = run.result, self._indices(run.result)
        node.set_transform(tf.translation_matrix(run.offset))
        robot = RobotDrawing(run.robot, node, None if len(self.runs) == 1 else run.color)
        robot.draw(r.q[idx[0]])
        draw_obstacles(node, run.obstacles)
        desired = r.ee_reference
        if desired is not None:
            draw_path(node["desired"], desired[_every_10ms(r, 0, len(r) - 1)])
        arrow = ForceArrow(node, self.force_scale)
        for k, j in enumerate(idx):
            frame = animation.at_frame(node, k)
            for name, pose in zip(robot.nodes, robot.poses(r.q[j]), strict=True):
                _set_pose(frame[name], pose)
            pose, length, visible = arrow.geometry(r.x[j], -r.force[j])   # force on the robot
            length = min(length, MAX_ARROW)
            _set_pose(frame["force"], pose)
            frame["force"].set_property("visible", "boolean", visible)
            frame["force/shaft"].set_property("scale", "vector3", [1.0, max(length, 1e-6), 1.0])
            frame["force/shaft"].set_property("position", "vector3", [0.0, 0.5 * length, 0.0])
            frame["force/head"].set_property("position", "vector3", arrow.head_offset(length))
        self._draw_trail(node["trail"], run, idx, animation)

    def _draw_trail(self, node, run: _Run, idx: np.ndarray, animation: Animation) -> None:
        """The trail in pieces of ``trail_step`` seconds, each shown from the frame it ends
        at."""
        step = max(1, round(self.trail_step * self.fps))
        for start in range(0, self.frames - 1, step):
            end = min(start + step, self.frames - 1)
            points = run.result.x[_every_10ms(run.result, idx[start], idx[end])]
            name = f"{start:06d}"
            draw_path(node[name], points, color=run.color, linewidth=3.0)
            node[name].set_property("visible", False)
            animation.at_frame(node, 0)[name].set_property("visible", "boolean", False)
            animation.at_frame(node, end)[name].set_property("visible", "boolean", True)

    # ------------------------------------------------------------------ output
    def legend_html(self) -> str:
        """The page's legend: run colours, force scale and where the player controls are."""
        rows = "".join(f'<div><span style="color:#{run.color:06x}">&#9632;</span> '
                       f"{html.escape(run.label)}"
                       + (f' <b style="color:#b00">{html.escape(self.marks[run.label])}</b>'
                          if run.label in self.marks else "") + "</div>" for run in self.runs)
        return (f"{rows}<div>dark line: desired path; arrow: force on the robot, "
                f"{self.force_scale:g} m/N (at most {MAX_ARROW:g} m)</div><div>Open Controls "
                "&rarr; Animations: play, pause, time</div>")

    def page(self, tree, buffers: Mapping | None = None) -> str:
        """A self-contained page of a recorded scene tree (and the geometry arrays it shares,
        :attr:`OfflineWindow.buffers`), with this replay's camera target and legend."""
        return scene_html(tree, title="hybrid-impedance replay: " + ", ".join(
            run.label for run in self.runs), head_js=camera_target_js(self.camera_target),
            overlay_html=self.legend_html(), buffers=buffers)

    def html(self) -> str:
        """The replay as one self-contained HTML page (meshcat's JavaScript inlined, no URL
        to fetch: it opens offline from a file)."""
        window = OfflineWindow()
        self.draw(meshcat.Visualizer(window=window))
        return self.page(window.tree, window.buffers)

    def _repr_html_(self) -> str:
        """Jupyter display: the page in an iframe (``srcdoc``, so it needs no server)."""
        return (f'<iframe srcdoc="{html.escape(self.html(), quote=True)}" '
                'style="width: 100%; height: 520px; border: none"></iframe>')

    def save_html(self, path: str | Path) -> Path:
        """Write :meth:`html` to ``path`` (folders created; written under a temporary name and
        moved into place); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        page = self.html().encode("utf-8")
        with atomic_write(path) as handle:
            handle.write(page)
        return path


def write_replay_html(results: Results, path: str | Path, fps: float = 30.0) -> Path:
    """Write the replay of ``results`` (see :class:`Replay`) as a self-contained HTML file.

    Parameters
    ----------
    results
        ``{label: SimulationResult or NPZ path}``, or a single result or path.
    path
        Output file (``.html``).
    fps
        Animation frames per second of simulated time.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    return Replay(results, fps=fps).save_html(path)


def serve_replay(results: Results, fps: float = 30.0, host: str = "127.0.0.1") -> MeshcatServer:
    """Show the replay of ``results`` in a live local Meshcat server.

    Parameters
    ----------
    results, fps
        As for :func:`write_replay_html`.
    host
        Address the viewer page listens on (127.0.0.1: this machine only).

    Returns
    -------
    MeshcatServer
        Open ``.url`` in a browser; the server runs until ``.close()`` or until this process
        exits.
    """
    replay = Replay(results, fps=fps)
    server = MeshcatServer(host=host)
    try:
        replay.draw(server.visualizer)
    except BaseException:
        server.close()
        raise
    return server
