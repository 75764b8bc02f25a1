// Task-space dynamics (docs/method.md §1) with the singularity-robust damping of docs/method.md §9, as
// control/taskspace.py. A square task (n = p): J⁺ = Jᵀ (J Jᵀ + λ I)⁻¹,
// J⁻ᵀ = (J Jᵀ + λ I)⁻¹ J, M_T = J⁻ᵀ M J⁺, C_T = J⁻ᵀ C J⁺ − M_T J̇ J⁺, G_T = J⁻ᵀ G.
// A redundant task (n > p), with the dynamically consistent inverse (docs/method.md §1):
// Λ = (J M⁻¹ Jᵀ + λ I)⁻¹, J̄ = M⁻¹ Jᵀ Λ, J̄ᵀ in place of J⁻ᵀ, M_T = Λ,
// C_T = J̄ᵀ C J̄ − Λ J̇ J̄, G_T = J̄ᵀ G, μ_N = (J̄ᵀ C − Λ J̇)(q̇ − J̄ ẋ).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "arm.hpp"

namespace hi {

// λ(σ_min) = 0 for σ_min ≥ threshold, max_damping (1 − (σ_min / threshold)²) below (docs/method.md §9).
struct SingularityRobustDamping {
  double threshold;    // m/rad
  double max_damping;  // m²

  double operator()(double sigma_min) const {
    if (sigma_min >= threshold) return 0.0;
    const double ratio = sigma_min / threshold;
    return max_damping * (1.0 - ratio * ratio);
  }
};

// X = A⁻¹ B for a symmetric A (J Jᵀ, M, J M⁻¹ Jᵀ + λ I): by Cholesky, or by LU where A is not
// positive definite (a singular J Jᵀ without damping: np.linalg.solve's answer), one column
// at a time (for these small systems Eigen's blocked matrix solve packs its operands first).
class SymmetricSolve {
 public:
  explicit SymmetricSolve(int size) : llt_(size), lu_(size) {}

  void compute(const Mat& A) {
    llt_.compute(A);
    if (!definite()) lu_.compute(A);
  }
  bool definite() const { return llt_.info() == Eigen::Success; }
  const Eigen::LLT<Mat>& cholesky() const { return llt_; }

  void solve(const Mat& B, Mat& X) const {
    if (definite())
      for (Eigen::Index j = 0; j < B.cols(); ++j) X.col(j) = llt_.solve(B.col(j));
    else
      for (Eigen::Index j = 0; j < B.cols(); ++j) X.col(j) = lu_.solve(B.col(j));
  }

 private:
  Eigen::LLT<Mat> llt_;
  Eigen::PartialPivLU<Mat> lu_;
};

class TaskSpace {
 public:
  TaskSpace(int n, int p, SingularityRobustDamping law)
      : p_(p), law_(law), certified_(law.threshold * law.threshold), redundant(n > p), J(p, n),
        Jinv_T(p, n), M_T(p, p), C_T(p, p), G_T(p), coupling(Vec::Zero(p)), JJt_(p, p),
        Jp_(n, p), MJp_(n, p), CJp_(n, p), dJJp_(p, p), MinvJt_(n, p), Jt_(n, p),
        identity_(Mat::Identity(p, p)), bias_(p, n), null_velocity_(n), lambda_(p), task_(p), mass_(n), lu_(p), eig_(p) {}

  // J⁻ᵀ (J̄ᵀ), M_T, C_T, G_T (and μ_N at the joint velocity v, on a redundant task) at the
  // state `terms` describes. The undamped Cholesky solve comes first; its factor certifies
  // σ_min(J) ≥ threshold through λ_min(J Jᵀ) ≥ det / (tr / (p − 1))^(p − 1); only below that
  // is σ_min computed and λ applied.
  void update(const Terms& terms, const Vec& v) {
    const Mat& Jt = terms.J;
    JJt_.noalias() = Jt.lazyProduct(Jt.transpose());
    double bound = 0.0;
    task_.compute(JJt_);
    if (task_.definite()) {
      const double root = task_.cholesky().matrixLLT().diagonal().prod();
      const double det = root * root;
      bound = p_ == 1 ? det : det / std::pow(JJt_.trace() / (p_ - 1), p_ - 1);
    }
    const bool certified = bound >= certified_;
    if (certified) {
      sigma_min = std::sqrt(bound);
      damping = 0.0;
    } else {
      eig_.compute(JJt_, Eigen::EigenvaluesOnly);
      sigma_min = std::sqrt(std::max(eig_.eigenvalues()(0), 0.0));
      damping = law_(sigma_min);
    }
    if (redundant) {  // J̄ follows from M; the factor only certified σ_min
      consistent(terms, v);
      return;
    }
    if (certified) {
      Jinv_T = task_.cholesky().solve(Jt);  // (J Jᵀ)⁻¹ J
    } else {
      JJt_.diagonal().array() += damping;
      lu_.compute(JJt_);
      Jinv_T = lu_.solve(Jt);  // J⁻ᵀ = (J Jᵀ + λ I)⁻¹ J
    }
    J = Jt;
    Jp_ = Jinv_T.transpose();                         // J⁺
    MJp_.noalias() = terms.M.lazyProduct(Jp_);
    M_T.noalias() = Jinv_T.lazyProduct(MJp_);                   // M_T = J⁻ᵀ M J⁺
    CJp_.noalias() = terms.C.lazyProduct(Jp_);
    dJJp_.noalias() = terms.dJ.lazyProduct(Jp_);
    C_T.noalias() = Jinv_T.lazyProduct(CJp_);
    C_T.noalias() -= M_T.lazyProduct(dJJp_);                    // C_T = J⁻ᵀ C J⁺ − M_T J̇ J⁺
    G_T.noalias() = Jinv_T.lazyProduct(terms.G);                // G_T = J⁻ᵀ G
  }

  // τ_0 − Jᵀ J̄ᵀ τ_0 = Nᵀ τ_0, in place (a redundant task only).
  void project_null_space(Vec& tau0) const {
    lambda_.noalias() = Jinv_T.lazyProduct(tau0);
    tau0.noalias() -= J.transpose().lazyProduct(lambda_);
  }

 private:
  // The redundant task's terms with J̄ = M⁻¹ Jᵀ Λ, Λ = (J M⁻¹ Jᵀ + λ I)⁻¹.
  void consistent(const Terms& terms, const Vec& v) {
    J = terms.J;
    Jt_ = J.transpose();
    mass_.compute(terms.M);
    mass_.solve(Jt_, MinvJt_);                                  // M⁻¹ Jᵀ
    JJt_.noalias() = J.lazyProduct(MinvJt_);
    JJt_.diagonal().array() += damping;                         // J M⁻¹ Jᵀ + λ I
    task_.compute(JJt_);
    task_.solve(identity_, M_T);                                // Λ
    Jp_.noalias() = MinvJt_.lazyProduct(M_T);                   // J̄ = M⁻¹ Jᵀ Λ
    Jinv_T = Jp_.transpose();                                   // J̄ᵀ
    bias_.noalias() = Jinv_T.lazyProduct(terms.C);
    bias_.noalias() -= M_T.lazyProduct(terms.dJ);               // J̄ᵀ C − Λ J̇
    C_T.noalias() = bias_.lazyProduct(Jp_);                     // J̄ᵀ C J̄ − Λ J̇ J̄
    G_T.noalias() = Jinv_T.lazyProduct(terms.G);                // G_T = J̄ᵀ G
    null_velocity_ = v;
    null_velocity_.noalias() -= Jp_.lazyProduct(terms.xdot);    // q̇ − J̄ ẋ
    coupling.noalias() = bias_.lazyProduct(null_velocity_);     // μ_N
  }

  int p_;
  SingularityRobustDamping law_;
  double certified_;

 public:
  const bool redundant;
  Mat J, Jinv_T, M_T, C_T;
  Vec G_T, coupling;
  double sigma_min = 0.0;  // m/rad (a certified lower bound where it clears the threshold)
  double damping = 0.0;    // the λ used, m²

 private:
  Mat JJt_, Jp_, MJp_, CJp_, dJJp_, MinvJt_, Jt_, identity_, bias_;
  Vec null_velocity_;
  mutable Vec lambda_;
  SymmetricSolve task_, mass_;  // of J Jᵀ or J M⁻¹ Jᵀ + λ I, and of M
  Eigen::PartialPivLU<Mat> lu_;  // of J Jᵀ + λ I (a square task), as np.linalg.solve
  Eigen::SelfAdjointEigenSolver<Mat> eig_;
};

}  // namespace hi
