"""Meshcat views of the simulation: a live viewer and self-contained HTML replays.

* :class:`LiveViewer` draws a running simulation in a local Meshcat server (127.0.0.1 only),
  decimated to a frame rate of simulated time.
* :class:`Replay`, :func:`write_replay_html` and :func:`serve_replay` animate finished runs, side
  by side, as one HTML file that opens offline, or in a live server.
"""

from ._server import MeshcatServer
from .live import LiveViewer
from .replay import Replay, serve_replay, write_replay_html

__all__ = ["LiveViewer", "MeshcatServer", "Replay", "serve_replay", "write_replay_html"]
