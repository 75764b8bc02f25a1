"""Task-space dynamics (docs/method.md §1): the generalised inverse, M_T, C_T, G_T and F_c ↔ τ.

A square task (n = p, the thesis) uses the damped pseudo-inverse ``J⁺ = Jᵀ (J Jᵀ + λ I)⁻¹``
and ``J⁻ᵀ = (J⁺)ᵀ = (J Jᵀ + λ I)⁻¹ J``:

* ``M_T = J⁻ᵀ M J⁺``
* ``C_T = J⁻ᵀ C J⁺ − J⁻ᵀ M J⁺ J̇ J⁺ = J⁻ᵀ C J⁺ − M_T J̇ J⁺``
* ``G_T = J⁻ᵀ G``, ``F_c = J⁻ᵀ τ`` and back to the joints ``τ = Jᵀ F_c``.

A redundant task (n > p) uses Khatib's dynamically consistent inverse instead, the one inverse
that also defines the null-space projector (docs/method.md §1, "Redundant arms"):
``Λ = (J M⁻¹ Jᵀ + λ I)⁻¹``, ``J̄ = M⁻¹ Jᵀ Λ`` and ``J̄ᵀ = Λ J M⁻¹`` in place of ``J⁻ᵀ``:

* ``M_T = Λ``, ``C_T = J̄ᵀ C J̄ − Λ J̇ J̄``, ``G_T = J̄ᵀ G``, ``F_c = J̄ᵀ τ``;
* the null-space coupling ``μ_N = (J̄ᵀ C − Λ J̇) (q̇ − J̄ ẋ)``, the task-space Coriolis force of
  the self-motion, which ``C_T ẋ`` leaves out (zero for a square task);
* the projector ``Nᵀ = I − Jᵀ J̄ᵀ``: ``Jᵀ G_T + Nᵀ G = G`` for any λ, so gravity enters exactly
  once, and ``J M⁻¹ Nᵀ = λ Λ J M⁻¹`` is zero where λ = 0 (a null-space torque then causes no
  task acceleration; with λ > 0 it leaks that much).

The damping λ is singularity-robust (docs/method.md §9): zero while the smallest singular value of
J is above a threshold, so M_T is exact in the working region, and growing quadratically as σ_min
falls below it (Maciejewski & Klein's scheme), which bounds ‖J⁺‖ at singular poses such as the
COOL arm's stretched start pose.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np
from scipy.linalg import lapack

from ..model.engine_support import COMPILED
from ..model.robot import RobotTerms
from ..model.validation import positive_scalar

__all__ = ["SingularityRobustDamping", "TaskSpace"]


@dataclass(frozen=True)
class SingularityRobustDamping:
    """Damping λ(σ_min) of the pseudo-inverse, docs/method.md §1 and §9.

    ``λ = 0`` for ``σ_min ≥ threshold`` and ``λ = max_damping · (1 − (σ_min / threshold)²)``
    below it, so λ is continuous and reaches ``max_damping`` at a singularity.

    Parameters
    ----------
    threshold
        σ_min (m/rad) below which damping starts. Default 0.04 m: below the 0.07 m that the
        COOL-arm reconstruction keeps along the thesis reference, so M_T is exact there.
    max_damping
        λ at σ_min = 0, m². Default 1e-3 m², which bounds ‖J⁺‖ by 1/(2√λ) ≈ 16 rad/m.
    """

    threshold: Annotated[float, COMPILED] = 0.04
    max_damping: Annotated[float, COMPILED] = 1e-3

    def __post_init__(self) -> None:
        object.__setattr__(self, "threshold", positive_scalar("damping threshold",
                                                              self.threshold))
        object.__setattr__(self, "max_damping", positive_scalar("max_damping", self.max_damping,
                                                                allow_zero=True))

    def __call__(self, sigma_min: float) -> float:
        if sigma_min >= self.threshold:
            return 0.0
        ratio = sigma_min / self.threshold
        return self.max_damping * (1.0 - ratio * ratio)


class TaskSpace:
    """Task-space terms of docs/method.md §1 computed from :class:`RobotTerms`, in preallocated
    buffers.

    Attributes after :meth:`update`: ``Jinv_T`` (p×n: J⁻ᵀ, or J̄ᵀ on a redundant task),
    ``M_T`` (p×p, kg), ``C_T`` (p×p, kg/s), ``G_T`` (p, N), ``coupling`` (μ_N, p, N),
    ``damping`` (the λ used, m²) and ``sigma_min`` (m/rad): σ_min(J), or a lower bound of it
    when that bound already clears the damping threshold.

    The undamped solve is tried first (one Cholesky solve of J Jᵀ X = J); its factor gives
    det(J Jᵀ), and ``λ_min ≥ det / (tr / (p − 1))^(p − 1)`` certifies σ_min ≥ threshold without an
    eigenvalue decomposition. Only near a singularity is σ_min computed exactly and λ applied.
    """

    def __init__(self, n: int, p: int = 3,
                 damping: SingularityRobustDamping | None = None) -> None:
        self.n, self.p = n, p
        self.damping_law = damping if damping is not None else SingularityRobustDamping()
        self._certified = self.damping_law.threshold ** 2
        self.J = np.zeros((p, n))
        self.Jinv_T = np.zeros((p, n))
        self.M_T = np.zeros((p, p))
        self.C_T = np.zeros((p, p))
        self.G_T = np.zeros(p)
        self.coupling = np.zeros(p)
        self.redundant = n > p
        self.sigma_min = 0.0
        self.damping = 0.0

    def update(self, terms: RobotTerms, v: np.ndarray | None = None) -> TaskSpace:
        """Compute J⁻ᵀ (J̄ᵀ), M_T, C_T, G_T and μ_N at the state that ``terms`` describe, with
        the joint velocity ``v`` (rad/s) for μ_N (a redundant task only; zero velocity if
        None)."""
        J, p = terms.J, self.p
        JJt = J @ J.T
        if self.redundant:                                       # the factor alone: J̄ follows
            factor, info = lapack.dpotrf(JJt)
        else:
            factor, Jinv_T, info = lapack.dposv(JJt, J)          # (J Jᵀ)⁻¹ J by Cholesky
        bound = 0.0
        if info == 0:
            det = factor.diagonal().prod() ** 2
            bound = det if p == 1 else det / (JJt.trace() / (p - 1)) ** (p - 1)
        if bound >= self._certified:
            self.sigma_min, self.damping = float(np.sqrt(bound)), 0.0
        else:
            self.sigma_min = float(np.sqrt(max(np.linalg.eigvalsh(JJt)[0], 0.0)))
            self.damping = lam = self.damping_law(self.sigma_min)
            if not self.redundant:
                JJt.flat[:: p + 1] += lam
                Jinv_T = np.linalg.solve(JJt, J)                 # J⁻ᵀ = (J Jᵀ + λI)⁻¹ J
        if self.redundant:
            return self._consistent(terms, v)
        Jp = Jinv_T.T                                            # J⁺
        self.J, self.Jinv_T = J.copy(), Jinv_T
        self.M_T = M_T = Jinv_T @ (terms.M @ Jp)                 # M_T = J⁻ᵀ M J⁺
        self.C_T = Jinv_T @ (terms.C @ Jp) - M_T @ (terms.dJ @ Jp)   # J⁻ᵀ C J⁺ − M_T J̇ J⁺
        self.G_T = Jinv_T @ terms.G                              # G_T = J⁻ᵀ G
        return self

    def _consistent(self, terms: RobotTerms, v: np.ndarray | None) -> TaskSpace:
        """The redundant task's terms with J̄ = M⁻¹ Jᵀ Λ, Λ = (J M⁻¹ Jᵀ + λ I)⁻¹."""
        J, p = terms.J, self.p
        M_inv_Jt = np.linalg.solve(terms.M, J.T)                 # M⁻¹ Jᵀ (n×p)
        inverse_inertia = J @ M_inv_Jt
        inverse_inertia.flat[:: p + 1] += self.damping          # J M⁻¹ Jᵀ + λ I
        Lambda = np.linalg.inv(inverse_inertia)                  # Λ, kg
        Jbar = M_inv_Jt @ Lambda                                 # J̄ = M⁻¹ Jᵀ Λ (n×p)
        Jbar_T = Jbar.T                                          # J̄ᵀ = Λ J M⁻¹
        self.J, self.Jinv_T, self.M_T = J.copy(), Jbar_T, Lambda
        bias = Jbar_T @ terms.C - Lambda @ terms.dJ              # J̄ᵀ C − Λ J̇ (p×n)
        self.C_T = bias @ Jbar                                   # J̄ᵀ C J̄ − Λ J̇ J̄
        self.G_T = Jbar_T @ terms.G                              # G_T = J̄ᵀ G
        if v is None:
            self.coupling = np.zeros(p)
        else:                                                    # μ_N = (J̄ᵀC − ΛJ̇)(q̇ − J̄ẋ)
            self.coupling = bias @ (v - Jbar @ (J @ v))
        return self

    def null_space_torque(self, tau0: np.ndarray) -> np.ndarray:
        """``Nᵀ τ_0 = (I − Jᵀ J̄ᵀ) τ_0``, N·m: the part of a joint torque τ_0 that acts only in
        the null space of a redundant task (zero for a square task)."""
        if not self.redundant:
            return np.zeros_like(tau0)
        return tau0 - self.J.T @ (self.Jinv_T @ tau0)

    def joint_torque(self, force: np.ndarray) -> np.ndarray:
        """τ = Jᵀ F_c, N·m, for a task force F_c in N."""
        return self.J.T @ force

    def task_force(self, tau: np.ndarray) -> np.ndarray:
        """F_c = J⁻ᵀ τ (J̄ᵀ τ on a redundant task), N, for joint torques τ in N·m."""
        return self.Jinv_T @ tau
