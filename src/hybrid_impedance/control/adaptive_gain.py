"""The leaky adaptive switching gain that ABSMC-PID, Yang et al.'s controller and IADSC share."""

from __future__ import annotations

import numpy as np

from ..model.validation import ParameterError

__all__ = ["AdaptiveGain"]


class AdaptiveGain:
    """``dk̂/dt = Γ (|s| − ε k̂)``, k̂ ≥ 0 (3.74), advanced by forward Euler over the control
    period: ``k̂ ← max(0, (1 − Δt Γ ε) k̂ + Δt Γ |s|)``.

    Parameters
    ----------
    gamma : Γ per axis. leakage : ε per axis (≥ 0). initial : k̂(0) per axis (≥ 0).
    period : control period Δt, s.

    Raises
    ------
    ParameterError
        If Δt Γ ε ≥ 1, where the discrete law no longer decays monotonically.
    """

    def __init__(self, gamma: np.ndarray, leakage: np.ndarray, initial: np.ndarray,
                 period: float) -> None:
        self._dt_gamma = period * np.asarray(gamma, dtype=float)
        self._decay = 1.0 - self._dt_gamma * leakage
        if np.any(self._decay <= 0):
            raise ParameterError(
                "adaptation_gain × leakage × control_period must be < 1 for the adaptive law "
                f"(3.74) to be integrated stably; it is {np.max(1 - self._decay):.3g}: lower "
                "Γ or ε, or the control period")
        self._initial = np.array(initial, dtype=float)
        self.value = self._initial.copy()
        """The current k̂ (updated in place)."""

    def reset(self) -> None:
        """k̂ = k̂(0)."""
        self.value[:] = self._initial

    def advance(self, s: np.ndarray) -> None:
        """One control period under the sliding variable s."""
        k = self.value
        k *= self._decay
        k += self._dt_gamma * np.abs(s)
        np.maximum(k, 0.0, out=k)
