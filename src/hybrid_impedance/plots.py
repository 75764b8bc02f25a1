"""Figures (a public alias of :mod:`hybrid_impedance.present.plots`)."""

from .present.plots import (
    SavedFigures,
    forces,
    impedance,
    joint_errors,
    paths,
    save_all,
    sliding,
    stacked_figure,
    torque_panels,
    torques,
    tracking,
)

__all__ = ["SavedFigures", "forces", "impedance", "joint_errors", "paths", "save_all",
           "sliding", "stacked_figure", "torque_panels", "torques", "tracking"]
