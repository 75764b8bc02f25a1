"""Live view of a running simulation in a local Meshcat server, decimated in simulated time."""

from __future__ import annotations

import math
import queue
import threading
from collections.abc import Iterable
from typing import Any

import numpy as np

from ...experiments.scenario import Scenario
from ...model.robot import Robot
from ...plant.contact import BoxObstacle
from ._server import MeshcatServer
from .scene import PALETTE, ForceArrow, RobotDrawing, draw_obstacles, draw_path, set_camera

__all__ = ["LiveViewer"]


class LiveViewer:
    """A robot, its obstacles, desired path, end-effector trail and contact force, drawn live.

    Starts its own :class:`~hybrid_impedance.present.viz._server.MeshcatServer`; open
    :attr:`url` in a browser. The simulator calls :meth:`update` at every control step and the
    viewer draws only once per ``1 / fps`` of *simulated* time, so the cost per simulated second
    is fixed. Frames are drawn by a background thread, in order: the simulation waits for none
    of Meshcat's round trips (a frame is about ten of them), only for copying the state.

    Parameters
    ----------
    robot
        The robot to draw (its URDF visuals).
    obstacles
        Boxes drawn translucent.
    desired_path
        (N, 3) points of the desired end-effector path, m, drawn as a dark line.
    fps
        Frames per second of simulated time.
    force_scale
        Force arrow length per newton, m/N.
    host
        Address the viewer page listens on (127.0.0.1: this machine only).
    trail_piece
        The trail is sent in polylines of this many points (bounds the cost of one frame).

    Examples
    --------
    >>> with LiveViewer.for_scenario(scenario) as viewer:        # doctest: +SKIP
    ...     print(viewer.url)
    ...     for k in range(len(result)):
    ...         viewer.update(result.t[k], result.q[k], result.x[k], result.force[k])
    """

    def __init__(self, robot: Robot, obstacles: Iterable[BoxObstacle] = (),
                 desired_path: np.ndarray | None = None, fps: float = 30.0,
                 force_scale: float = 0.01, host: str = "127.0.0.1",
                 trail_piece: int = 32) -> None:
        if not fps > 0 or trail_piece < 2:
            raise ValueError("fps must be positive and trail_piece at least 2")
        self.fps, self.trail_piece = float(fps), int(trail_piece)
        self.server = MeshcatServer(host=host)
        try:
            vis = self.server.visualizer
            node = vis["live"]
            self._robot = RobotDrawing(robot, node)
            draw_obstacles(node, obstacles)
            reach = 0.6
            if desired_path is not None:
                draw_path(node["desired"], desired_path)
                reach = max(float(np.max(np.linalg.norm(desired_path, axis=1))), 0.3)
            self._arrow = ForceArrow(node, force_scale)
            self._trail_node = node["trail"]
            set_camera(vis, 2.2 * reach * np.array([1.0, -0.55, 0.6]))
        except BaseException:
            self.server.close()
            raise
        self._trail: list[np.ndarray] = []
        self._pieces = 0
        self._next_time = self._last_time = -math.inf
        self._drawn = 0
        self._pending: queue.Queue = queue.Queue()
        self._worker = threading.Thread(target=self._draw_frames, name="meshcat-live",
                                        daemon=True)
        self._worker.start()

    @classmethod
    def for_scenario(cls, scenario: Scenario, **kwargs: Any) -> LiveViewer:
        """A viewer of a scenario's robot, obstacles and reference path (the reference itself,
        without the blend-in; none for a joint task); keyword arguments go to
        :class:`LiveViewer`."""
        t = np.arange(0.0, scenario.simulation.duration, 0.01)
        robot = Robot.load(scenario.robot, scenario.ee_frame, scenario.locked_joints)
        cartesian = scenario.task.axis_names(robot)[:3] == ("x", "y", "z")
        path = scenario.reference.sample(t)[0][:, :3] if cartesian else None
        return cls(robot, scenario.obstacles, path, **kwargs)

    @property
    def url(self) -> str:
        """The viewer page, ``http://127.0.0.1:PORT/static/``."""
        return self.server.url

    def update(self, t: float, q: np.ndarray, x: np.ndarray, force: np.ndarray) -> bool:
        """Draw the state at simulated time t if a frame is due.

        Parameters
        ----------
        t : simulated time, s.
        q : (n,) joint positions, rad.
        x : (3,) end-effector position, m.
        force : (3,) interaction force on the environment F_e, N (the arrow shows −F_e, the
            force on the robot).

        Returns
        -------
        bool
            Whether a frame was drawn (at most one per ``1 / fps`` of simulated time).

        Notes
        -----
        A time earlier than the previous call's starts a new run: the trail is cleared.
        """
        new_run = t < self._last_time               # a new run: restart the clock and trail
        if new_run:
            self._next_time = -math.inf
        self._last_time = t
        if t < self._next_time - 1e-9:
            return False
        self._next_time = (math.floor(t * self.fps + 1e-9) + 1) / self.fps
        self._pending.put((new_run, np.array(q, dtype=float), np.array(x, dtype=float),
                           -np.asarray(force, dtype=float)))
        return True

    @property
    def frames(self) -> int:
        """Number of frames drawn so far (waits for the frames still being drawn)."""
        self.flush()
        return self._drawn

    def flush(self) -> None:
        """Wait until every frame asked for so far is drawn."""
        self._pending.join()

    def _draw_frames(self) -> None:
        """The drawing thread: one frame per queued state, until ``None``."""
        while (item := self._pending.get()) is not None:
            try:
                self._draw(*item)
            finally:
                self._pending.task_done()
        self._pending.task_done()

    def _draw(self, new_run: bool, q: np.ndarray, x: np.ndarray, force_on_robot: np.ndarray
              ) -> None:
        if new_run:
            self._trail_node.delete()
            self._trail, self._pieces = [], 0
        self._robot.draw(q)
        self._arrow.draw(x, force_on_robot)
        self._trail.append(x)
        draw_path(self._trail_node[f"{self._pieces:06d}"], np.array(self._trail),
                  color=PALETTE[0], linewidth=3.0)
        if len(self._trail) == self.trail_piece:
            self._pieces += 1
            self._trail = [x]
        self._drawn += 1

    def close(self) -> None:
        """Draw what is pending, stop the drawing thread and the server."""
        if self._worker.is_alive():
            self._pending.put(None)
            self._worker.join(timeout=30.0)
        self.server.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
