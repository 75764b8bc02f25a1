"""What the seed reports (docs/method.md §8), to compare against, not to tune to. Its sample period
is not stated."""

from __future__ import annotations

from typing import Any

__all__ = ["SEED_FIGURES", "SEED_TABLE_3_2"]

SEED_FIGURES: dict[str, Any] = {
    "peak_impact_force_z": {"variable": 26.0, "constant": 52.0},
    "peak_force_x_max": 30.0,
    "torque_norm": {"variable": [316.59, 341.32, 230.78], "constant": [322.63, 407.32, 233.77]},
    "torque_tv": {"variable": [6.47e3, 4.01e3, 1.62e3], "constant": [5.46e3, 4.56e3, 1.31e3]},
}
"""The seed's Section 3.3.3 figures and Table 3.3 (variable and constant c_2), N and N·m."""

SEED_TABLE_3_2: dict[str, dict[str, tuple[float, float]]] = {
    "yang": {"torque_norm": (5e3, 2.7e3), "torque_tv": (2.9e5, 1.59e5)},
    "iadsc": {"torque_norm": (5e3, 2.1e3), "torque_tv": (0.47e5, 0.25e5)},
    "absmc-pid": {"torque_norm": (4.6e3, 3.04e3), "torque_tv": (4.04e5, 1.9e5)},
}
"""The seed's Table 3.2 (joint 1, joint 2), N·m, sample period not stated (docs/method.md §8)."""
