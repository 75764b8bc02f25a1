"""What runs before the first look-up of a type tag (:mod:`.serialization`).

The package installs one step that imports its own tagged classes (controllers, tasks,
trajectories), so that importing the package stays light (nothing here imports NumPy) and every
shipped tag is known whenever one is looked up.
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["on_first_lookup", "before_lookup"]

_STEPS: list[Callable[[], None]] = []


def on_first_lookup(load: Callable[[], None]) -> None:
    """Run ``load`` (which imports modules that define tagged classes) before the first
    look-up of a tag."""
    _STEPS.append(load)


def before_lookup() -> None:
    """Run, once, every step installed by :func:`on_first_lookup`."""
    while _STEPS:
        _STEPS.pop()()
