"""A griffe extension of the API reference: the package root's public names.

The root (``src/hybrid_impedance/__init__.py``) writes each public name once, as an import a type
checker reads, and has no literal ``__all__`` for griffe's static analysis to read; its
``__all__`` at run time (built from those imports) becomes the root's exports here.
"""

from __future__ import annotations

import ast
import importlib
from typing import Any

import griffe


class RootExports(griffe.Extension):
    """Make the package root's run-time ``__all__`` its exports."""

    def on_module_members(self, *, node: Any, mod: griffe.Module, agent: Any,
                          **kwargs: Any) -> None:
        if mod.path == "hybrid_impedance" and isinstance(node, ast.Module):
            mod.exports = list(importlib.import_module("hybrid_impedance").__all__)
