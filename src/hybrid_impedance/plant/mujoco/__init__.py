"""MuJoCo as a second plant: its settings (:mod:`.settings`), its MJCF written from the
plant's Pinocchio model (:mod:`.mjcf`) and the closed loop on it (:mod:`.simulator`, the one
module that imports ``mujoco``, an optional dependency: ``pip install -e ".[mujoco]"``)."""

from .settings import MujocoSettings

__all__ = ["MujocoSettings"]
