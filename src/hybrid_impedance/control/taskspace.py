"""Task-space dynamics (SPEC §1): damped pseudo-inverse, M_T, C_T, G_T and F_c ↔ τ.

With ``J⁺ = Jᵀ (J Jᵀ + λ I)⁻¹`` and ``J⁻ᵀ = (J⁺)ᵀ = (J Jᵀ + λ I)⁻¹ J``:

* ``M_T = J⁻ᵀ M J⁺``
* ``C_T = J⁻ᵀ C J⁺ − J⁻ᵀ M J⁺ J̇ J⁺ = J⁻ᵀ C J⁺ − M_T J̇ J⁺``
* ``G_T = J⁻ᵀ G``, ``F_c = J⁻ᵀ τ`` and back to the joints ``τ = Jᵀ F_c``.

The damping λ is singularity-robust (SPEC §9): zero while the smallest singular value of J is
above a threshold, so M_T is exact in the working region, and growing quadratically as σ_min
falls below it (Maciejewski & Klein's scheme), which bounds ‖J⁺‖ at singular poses such as the
COOL arm's stretched start pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack

from ..model.robot import RobotTerms
from ..model.validation import positive_scalar

__all__ = ["SingularityRobustDamping", "TaskSpace"]


@dataclass(frozen=True)
class SingularityRobustDamping:
    """Damping λ(σ_min) of the pseudo-inverse, SPEC §1 and §9.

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

    threshold: float = 0.04
    max_damping: float = 1e-3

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
    """Task-space terms of SPEC §1 computed from :class:`RobotTerms`, in preallocated buffers.

    Attributes after :meth:`update`: ``Jinv_T`` (p×n), ``M_T`` (p×p, kg), ``C_T`` (p×p, kg/s),
    ``G_T`` (p, N), ``damping`` (the λ used, m²) and ``sigma_min`` (m/rad): σ_min(J), or a lower
    bound of it when that bound already clears the damping threshold.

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
        self.sigma_min = 0.0
        self.damping = 0.0

    def update(self, terms: RobotTerms) -> TaskSpace:
        """Compute J⁻ᵀ, M_T, C_T and G_T at the state that ``terms`` describe."""
        J, p = terms.J, self.p
        JJt = J @ J.T
        factor, Jinv_T, info = lapack.dposv(JJt, J)              # (J Jᵀ)⁻¹ J by Cholesky
        bound = 0.0
        if info == 0:
            det = factor.diagonal().prod() ** 2
            bound = det if p == 1 else det / (JJt.trace() / (p - 1)) ** (p - 1)
        if bound >= self._certified:
            self.sigma_min, self.damping = float(np.sqrt(bound)), 0.0
        else:
            self.sigma_min = float(np.sqrt(max(np.linalg.eigvalsh(JJt)[0], 0.0)))
            self.damping = lam = self.damping_law(self.sigma_min)
            JJt.flat[:: p + 1] += lam
            Jinv_T = np.linalg.solve(JJt, J)                     # J⁻ᵀ = (J Jᵀ + λI)⁻¹ J
        Jp = Jinv_T.T                                            # J⁺
        self.J, self.Jinv_T = J.copy(), Jinv_T
        self.M_T = M_T = Jinv_T @ (terms.M @ Jp)                 # M_T = J⁻ᵀ M J⁺
        self.C_T = Jinv_T @ (terms.C @ Jp) - M_T @ (terms.dJ @ Jp)   # J⁻ᵀ C J⁺ − M_T J̇ J⁺
        self.G_T = Jinv_T @ terms.G                              # G_T = J⁻ᵀ G
        return self

    def joint_torque(self, force: np.ndarray) -> np.ndarray:
        """τ = Jᵀ F_c, N·m, for a task force F_c in N."""
        return self.J.T @ force

    def task_force(self, tau: np.ndarray) -> np.ndarray:
        """F_c = J⁻ᵀ τ, N, for joint torques τ in N·m."""
        return self.Jinv_T @ tau
