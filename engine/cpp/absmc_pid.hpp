// The ABSMC-PID law on an end-effector task (SPEC §3–§5), as control/absmc_pid.py with
// control/tasks.py (EndEffectorTask), control/impedance.py (VariableC2) and
// control/adaptive_gain.py, in the same order of operations.
#pragma once

#include <Eigen/LU>
#include <optional>

#include "arm.hpp"
#include "taskspace.hpp"

namespace hi {

// Every gain is a p-vector (a diagonal); the posture gains are n-vectors.
struct ABSMCPIDGains {
  Vec c1, c2_bar, impedance_inertia, force_gain, adaptation_gain, leakage, reaching_gain, k_hat0;
  bool variable_c2 = false;
  Vec selection, eta;               // Σ and η of (3.77), with variable_c2
  bool exact_c2_rate = false;       // add −ċ_2 z_2 to ẍ_t
  std::optional<Mat> inertia_estimate;  // constant M̂_T (p×p), or the model's M_T
  bool posture_term = false;        // n > p: μ_N and the null-space torque Nᵀ τ_0
  Vec posture_stiffness, posture_damping;
  std::optional<Vec> posture;       // q_0, or the first measured configuration
};

// The controller's output and diagnostics of one step (each diagnostic a p-vector).
struct ControlOutput {
  Vec tau, force_command, s, k_hat, c2, c2_rate, damping_d, stiffness_d;
};

class ABSMCPID {
 public:
  ABSMCPID(Arm& model, ABSMCPIDGains gains, SingularityRobustDamping damping, double dt)
      : model_(model), g_(std::move(gains)), n_(model.nv()), p_(model.p()), dt_(dt),
        space_(n_, p_, damping), free_(1.0 - g_.selection.array()),
        md_c1_(g_.impedance_inertia.cwiseProduct(g_.c1)),
        dt_gamma_(dt * g_.adaptation_gain.array()),
        decay_(1.0 - dt_gamma_.array() * g_.leakage.array()) {
    terms_.M.resize(n_, n_);
    terms_.C.resize(n_, n_);
    terms_.J.resize(p_, n_);
    terms_.dJ.resize(p_, n_);
    terms_.G.resize(n_);
    terms_.xdot.resize(p_);
    for (Vec* v : {&e_, &e_dot_, &z1_, &force_integral_, &k_hat_, &force_, &z2_, &z2_dot_,
                   &xt_dot_, &xt_ddot_, &soft_, &MT_xt_})
      v->resize(p_);
    for (Vec* v : {&out.tau, &out.force_command, &out.s, &out.k_hat, &out.c2, &out.c2_rate,
                   &out.damping_d, &out.stiffness_d})
      v->resize(p_);
    out.tau.resize(n_);
    for (Vec* v : {&offset_, &acceleration_, &tau0_}) v->resize(n_);
    reset();
  }

  // Zero the integral states, k̂ = k̂(0), forget the held posture.
  void reset() {
    z1_.setZero();
    force_integral_.setZero();
    k_hat_ = g_.k_hat0;
    has_posture_ = g_.posture.has_value();
    if (has_posture_) posture_ = *g_.posture;
  }

  // One control step on the measured (q, v, F_e) and the reference (x_d, ẋ_d, ẍ_d), writing
  // `out`; then the integral states and k̂ advance over the control period.
  void step(const Vec& q, const Vec& v, const Vec3& measured_force, const double* x_d,
            const double* xd_dot, const double* xd_ddot) {
    using Eigen::Map;
    model_.evaluate(q, v, terms_);  // task.update: the controller's model at the measurement
    space_.update(terms_, v);
    const Map<const Vec> xd(x_d, p_), vd(xd_dot, p_), ad(xd_ddot, p_);
    force_.head<3>() = measured_force;  // no moment about the end-effector origin (p = 6)
    if (p_ == 6) force_.tail<3>().setZero();
    e_.head<3>() = terms_.x - xd.head<3>();
    if (p_ == 6) e_.tail<3>() = log3(terms_.R * exp3(xd.tail<3>()).transpose());
    e_dot_ = terms_.xdot - vd;
    const auto c1 = g_.c1.array();
    const auto kf = g_.force_gain.array();
    z2_ = e_.array() + c1 * z1_.array();                          // (3.56)
    z2_dot_ = e_dot_.array() + c1 * e_.array();                   // (3.57), ż_1 = e_x
    if (g_.variable_c2) {                                         // (3.77)
      soft_ = free_.array() * g_.c2_bar.array() * (-g_.eta.array() * z2_.array() * z2_.array()).exp();
      out.c2 = g_.c2_bar - soft_;
      out.c2_rate = 2.0 * g_.eta.array() * z2_.array() * z2_dot_.array() * soft_.array();
    } else {
      out.c2 = g_.c2_bar;
      out.c2_rate.setZero();
    }
    const auto c2 = out.c2.array();
    xt_dot_ = vd.array() - c1 * e_.array() - c2 * z2_.array()
              - kf * force_integral_.array();                      // (3.69)
    out.s = terms_.xdot - xt_dot_;                                 // (3.66)
    xt_ddot_ = ad.array() - c2 * z2_dot_.array() - c1 * e_dot_.array()
               - kf * force_.array();                              // (3.68)
    if (g_.exact_c2_rate) xt_ddot_.array() -= out.c2_rate.array() * z2_.array();
    const Mat& M_hat = g_.inertia_estimate ? *g_.inertia_estimate : space_.M_T;
    MT_xt_.noalias() = M_hat.lazyProduct(xt_ddot_);
    out.force_command.noalias() = space_.C_T.lazyProduct(xt_dot_);
    out.force_command = ((out.force_command + space_.G_T + force_ + MT_xt_).array()
                         - k_hat_.array() * out.s.array().sign()
                         - g_.reaching_gain.array() * out.s.array()).matrix();   // (3.76)
    if (g_.posture_term) out.force_command += space_.coupling;    // + μ_N (n > p)
    out.tau.noalias() = space_.J.transpose().lazyProduct(out.force_command);  // τ = Jᵀ F_c
    if (g_.posture_term) add_posture_torque(q, v);
    out.k_hat = k_hat_;
    out.damping_d = g_.impedance_inertia.array() * (c1 + c2);     // (3.85)
    out.stiffness_d = md_c1_.array() * c2;                         // (3.86)
    // advance the integral states and the adaptive gain (3.74) over the control period
    z1_ += dt_ * e_;
    force_integral_ += dt_ * force_;
    k_hat_ = (k_hat_.array() * decay_.array() + dt_gamma_.array() * out.s.array().abs())
                 .max(0.0).matrix();                               // (3.74)
  }

  ControlOutput out;

 private:
  // τ += Nᵀ τ_0 = (I − Jᵀ J̄ᵀ) τ_0, τ_0 = M (−K_0 (q ⊖ q_0) − D_0 q̇) + G, with the task's
  // dynamically consistent inverse J̄ = M⁻¹ Jᵀ Λ, Λ = (J M⁻¹ Jᵀ + λ I)⁻¹ (control/posture.py).
  void add_posture_torque(const Vec& q, const Vec& v) {
    if (!has_posture_) {
      posture_ = q;
      has_posture_ = true;
    }
    model_.difference(posture_, q, offset_);
    acceleration_ = -g_.posture_stiffness.array() * offset_.array()
                    - g_.posture_damping.array() * v.array();
    tau0_.noalias() = terms_.M * acceleration_;
    tau0_ += terms_.G;
    space_.project_null_space(tau0_);
    out.tau += tau0_;
  }

  Arm& model_;
  ABSMCPIDGains g_;
  int n_, p_;
  double dt_;
  Terms terms_;
  TaskSpace space_;
  Vec free_, md_c1_, dt_gamma_, decay_;
  Vec e_, e_dot_, z1_, force_integral_, k_hat_, force_, z2_, z2_dot_, xt_dot_, xt_ddot_, soft_,
      MT_xt_;
  bool has_posture_ = false;
  Vec posture_, offset_, acceleration_, tau0_;
};

}  // namespace hi
