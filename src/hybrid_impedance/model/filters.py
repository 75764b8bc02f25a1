"""Signal filters shared by the sensors (plant) and by controllers that filter their own
signals (control)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .interfaces import FloatArray

__all__ = ["PseudoDifferentiator"]


def _vector_difference(q0: FloatArray, q1: FloatArray) -> FloatArray:
    return q1 - q0


class PseudoDifferentiator:
    """First-order filtered derivative s/(T_f s + 1), discretised by backward Euler:

    ``v_k = (T_f v_{k−1} + q_k ⊖ q_{k−1}) / (T_f + Δt)``.

    Parameters
    ----------
    time_constant : T_f, s.
    period : sample period Δt, s.
    difference : ``difference(q0, q1)`` = q1 ⊖ q0 (plain subtraction by default; a robot's
        :meth:`~hybrid_impedance.model.robot.Robot.difference` for continuous joints).
    """

    def __init__(self, time_constant: float, period: float,
                 difference: Callable[[FloatArray, FloatArray], FloatArray] = _vector_difference
                 ) -> None:
        self._a = time_constant / (time_constant + period)
        self._b = 1.0 / (time_constant + period)
        self._difference = difference
        self.value: FloatArray = np.zeros(0)
        self._last: FloatArray | None = None

    def reset(self, q0: FloatArray | None = None, nv: int | None = None) -> None:
        """Start at rest at q0 (``nv`` velocity entries, default ``q0.size``); without q0, the
        next :meth:`update` starts the filter at its sample."""
        if q0 is None:
            self._last = None
            return
        self._last = np.array(q0, dtype=float)
        self.value = np.zeros(q0.size if nv is None else nv)

    def update(self, q: FloatArray) -> FloatArray:
        """Feed sample q_k, return the velocity estimate v_k (a buffer, updated in place);
        the first sample after ``reset()`` starts the filter at rest (estimate 0)."""
        if self._last is None:
            self.reset(q)
            return self.value
        v = self.value
        v *= self._a
        v += self._b * self._difference(self._last, q)
        self._last[:] = q
        return v
