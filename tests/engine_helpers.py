"""The compiled engine for the tests that need it: skipped where it is not built, a failure
under CI (which builds it), and refused when older than this toolkit."""

from __future__ import annotations

import os
from types import ModuleType

import pytest

from hybrid_impedance.experiments import compiled


def require_engine() -> ModuleType:
    """The ``hybrid_impedance_engine`` extension, or skip the calling test module (fail it
    when ``CI`` is set)."""
    try:
        import hybrid_impedance_engine

        compiled.load()                # an extension older than this toolkit is refused
    except ImportError as err:
        if os.environ.get("CI"):
            pytest.fail(f"CI must build the compiled engine (pip install ./engine): {err}",
                        pytrace=False)
        pytest.skip(f"the compiled engine is not installed ({err}); pip install ./engine",
                    allow_module_level=True)
    return hybrid_impedance_engine
