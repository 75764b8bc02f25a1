"""Figures (a public alias of :mod:`hybrid_impedance.present.plots`)."""

from .present.plots import (
    SavedFigures,
    first_contact,
    forces,
    impedance,
    joint_errors,
    paths,
    save_all,
    save_figure,
    sliding,
    stacked_figure,
    torque_panels,
    torques,
    tracking,
)

__all__ = ["SavedFigures", "first_contact", "forces", "impedance", "joint_errors", "paths",
           "save_all", "save_figure", "sliding", "stacked_figure", "torque_panels", "torques",
           "tracking"]
