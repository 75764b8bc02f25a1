"""Desired impedance and the backstepping gains that realise it (docs/method.md §2, §3, §5, §6).

* (3.65): ``M_d⁻¹ B_d = c_1 + c_2`` and ``M_d⁻¹ K_d = c_1 c_2``, per axis.
* (3.77)/(3.96): variable ``c_2,i = c̄_2,i − (1 − Σ_i) c̄_2,i exp(−η_i z_2,i²)``.
* Theorem 6: (i) ``B_d − c_1 M_d > 0`` and (ii) ``c_1 K_d − ½ K̇_d − ½ c_1 Ḃ_d > 0``.

All matrices are diagonal and handled as vectors of their diagonals.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

import numpy as np

from ..model.engine_support import COMPILED
from ..model.errors import ParameterError
from ..model.interfaces import FloatArray, Gain
from ..model.validation import diagonal

__all__ = ["Impedance", "BacksteppingGains", "VariableC2", "theorem6_margins"]


@dataclass(frozen=True)
class Impedance:
    """Desired impedance ``M_d ë + B_d ė + K_d e = −F_e`` (3.48), diagonal, per task axis.

    Parameters
    ----------
    inertia : M_d, kg (scalar or diagonal).
    damping : B_d, N·s/m.
    stiffness : K_d, N/m.
    """

    inertia: Annotated[Gain, COMPILED]
    damping: Annotated[Gain, COMPILED]
    stiffness: Annotated[Gain, COMPILED]

    def __post_init__(self) -> None:
        for name in ("inertia", "damping", "stiffness"):
            object.__setattr__(self, name, diagonal(f"impedance {name}", getattr(self, name)))

    def gains(self, c1_root: Literal["larger", "smaller"] = "larger") -> BacksteppingGains:
        """Backstepping gains (c_1, c_2) with this impedance, from (3.65).

        c_1 and c_2 are the roots of ``c² − (B_d/M_d) c + K_d/M_d = 0``; ``c1_root`` says which
        root is c_1 (the seed's choice, c_1 = diag(30, 40, 20), is the larger one).

        Raises
        ------
        ParameterError
            If ``B_d² < 4 M_d K_d`` on some axis (the roots are complex: an underdamped impedance
            cannot be realised by real backstepping gains).
        """
        m, b, k = (np.atleast_1d(np.asarray(a, dtype=float))
                   for a in (self.inertia, self.damping, self.stiffness))
        m, b, k = np.broadcast_arrays(m, b, k)
        disc = (b / m) ** 2 - 4.0 * k / m
        if np.any(disc < -1e-12 * (b / m) ** 2):
            bad = np.flatnonzero(disc < 0).tolist()
            raise ParameterError(
                f"impedance on axes {bad} is underdamped (B_d² < 4 M_d K_d): no real c_1, c_2 "
                "realise it; raise B_d or lower K_d")
        root = np.sqrt(np.maximum(disc, 0.0))
        big, small = 0.5 * (b / m + root), 0.5 * (b / m - root)
        c1, c2 = (big, small) if c1_root == "larger" else (small, big)
        return BacksteppingGains(c1, c2)


@dataclass(frozen=True)
class BacksteppingGains:
    """Backstepping design parameters c_1, c_2 (1/s, diagonal), docs/method.md §3."""

    c1: Gain
    c2: Gain

    def __post_init__(self) -> None:
        object.__setattr__(self, "c1", diagonal("c1", self.c1))
        object.__setattr__(self, "c2", diagonal("c2", self.c2))

    def impedance(self, inertia: Gain) -> Impedance:
        """The impedance (M_d, B_d, K_d) realised with desired inertia M_d, from (3.65)."""
        m = diagonal("impedance inertia", inertia)
        c1, c2 = np.asarray(self.c1), np.asarray(self.c2)
        return Impedance(m, m * (c1 + c2), m * c1 * c2)


@dataclass(frozen=True)
class VariableC2:
    """Schedule of the variable c_2 (3.77): ``c_2 = c̄_2 − (1 − Σ) c̄_2 exp(−η z_2²)``, per axis.

    Parameters
    ----------
    selection : Σ, 1 for a free-motion axis (c_2 stays c̄_2), 0 for a contact axis.
    eta : η, 1/m² (> 0).
    """

    selection: Annotated[Gain, COMPILED]
    eta: Annotated[Gain, COMPILED]
    _free: FloatArray = field(init=False, repr=False, compare=False)
    _eta: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        sel = diagonal("selection", self.selection, allow_zero=True)
        if np.any((np.asarray(sel) != 0) & (np.asarray(sel) != 1)):
            raise ParameterError(
                f"selection entries must be 0 or 1, got {np.asarray(sel).tolist()}")
        object.__setattr__(self, "selection", sel)
        object.__setattr__(self, "eta", diagonal("eta", self.eta))
        object.__setattr__(self, "_free", 1.0 - np.asarray(sel))
        object.__setattr__(self, "_eta", np.asarray(self.eta))

    def c2(self, c2_bar: FloatArray | float, z2: FloatArray,
           z2_dot: FloatArray | float = 0.0) -> tuple[FloatArray, FloatArray]:
        """c_2(z_2) (3.77), 1/s, and its rate ċ_2 = (1 − Σ) c̄_2 · 2 η z_2 ż_2 exp(−η z_2²),
        1/s², for the nominal gain c̄_2 (1/s), the backstepping error z_2 (m) and its rate
        ż_2 (m/s; 0 when only c_2 is wanted)."""
        eta = self._eta
        soft = self._free * c2_bar * np.exp(-eta * z2 * z2)
        return c2_bar - soft, 2.0 * eta * z2 * z2_dot * soft

    def c2_switched(self, c2_bar: FloatArray, z2: FloatArray, z2_dot: FloatArray,
                    sigma: FloatArray, sigma_rate: FloatArray) -> tuple[FloatArray, FloatArray]:
        """c_2 (3.77) with a time-varying selection Σ(t) in place of the fixed one (the
        :class:`~hybrid_impedance.control.contact_aware.ContactSelection` extension), 1/s,
        and its rate, 1/s², which then also carries the switching:
        ``ċ_2 = (1 − Σ) c̄_2 2 η z_2 ż_2 e^{−η z_2²} + Σ̇ c̄_2 e^{−η z_2²}``.

        Parameters
        ----------
        c2_bar : c̄_2, 1/s. z2 : z_2, m. z2_dot : ż_2, m/s.
        sigma : Σ(t) per axis, in [0, 1]. sigma_rate : Σ̇ per axis, 1/s.
        """
        exponential = c2_bar * np.exp(-self._eta * z2 * z2)
        soft = (1.0 - sigma) * exponential
        return (c2_bar - soft,
                2.0 * self._eta * z2 * z2_dot * soft + sigma_rate * exponential)


def theorem6_margins(c1: Any, c2: Any, c2_rate: Any,
                     inertia: Any) -> tuple[FloatArray, FloatArray]:
    """The two Theorem 6 margins per axis, for B_d = M_d(c_1 + c_2) and K_d = M_d c_1 c_2.

    With constant M_d, c_1 and time-varying c_2:

    * (i) ``B_d − c_1 M_d = M_d c_2``, N·s/m;
    * (ii) ``c_1 K_d − ½ K̇_d − ½ c_1 Ḃ_d = M_d c_1 (c_1 c_2 − ċ_2)``, N/(m·s)
      (since K̇_d = M_d c_1 ċ_2 and Ḃ_d = M_d ċ_2).

    The impedance is asymptotically stable (F_e = 0) where both are positive. Arguments broadcast,
    so time series of shape (T, p) give margins of shape (T, p).
    """
    c1, c2, c2_rate, m = (np.asarray(a, dtype=float) for a in (c1, c2, c2_rate, inertia))
    return m * c2, m * c1 * (c1 * c2 - c2_rate)
