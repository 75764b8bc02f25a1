"""Meshcat views (a public alias of :mod:`hybrid_impedance.present.viz`)."""

from .present.viz import LiveViewer, MeshcatServer, Replay, serve_replay, write_replay_html

__all__ = ["LiveViewer", "MeshcatServer", "Replay", "serve_replay", "write_replay_html"]
