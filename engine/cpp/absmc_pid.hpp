// The ABSMC-PID law on an end-effector or the joint task (docs/method.md §3–§5), as
// control/absmc_pid.py with control/tasks.py (EndEffectorTask, JointTask),
// control/impedance.py (VariableC2), control/adaptive_gain.py and control/contact_aware.py, in
// the same order of operations.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <optional>

#include "adaptive_gain.hpp"
#include "arm.hpp"
#include "contact_aware.hpp"
#include "controller.hpp"
#include "parameters.hpp"
#include "posture.hpp"
#include "taskspace.hpp"

namespace hi {

// The schedule of the variable c_2 (3.77): Σ (1 free, 0 contact) and η (1/m²), p-vectors.
struct VariableC2Gains : Reads {
  using Reads::Reads;
  Vec selection = diagonal("selection", zero_or_one), eta = diagonal("eta", above_zero);
};

// ABSMCPIDParams's fields, read from its parameters (parameters.hpp): every gain a p-vector (a
// diagonal; p = n on the joint task), the posture gains n-vectors.
struct ABSMCPIDGains : Reads {
  explicit ABSMCPIDGains(const Reader& reader) : Reads(reader) {
    if (!inertia_estimate) return;  // M̂_T symmetric (as NumPy's allclose) positive definite
    const Mat& m = *inertia_estimate;
    const bool symmetric =
        ((m - m.transpose()).array().abs() <= 1e-8 + 1e-5 * m.transpose().array().abs()).all();
    require(symmetric && m.llt().info() == Eigen::Success,
            reader.quoted("inertia_estimate") + " must be symmetric positive definite");
  }
  Vec c1 = diagonal("c1", above_zero), c2_bar = diagonal("c2_bar", above_zero);  // 1/s
  Vec impedance_inertia = diagonal("impedance_inertia", above_zero);  // M_d, kg
  Vec force_gain = diagonal("force_gain", above_zero);    // k_f
  Vec adaptation_gain = diagonal("adaptation_gain", above_zero);  // Γ
  Vec leakage = diagonal("leakage", at_least_zero);                // ε
  Vec reaching_gain = diagonal("reaching_gain", above_zero);  // W, N·s/m
  Vec k_hat0 = diagonal("k_hat0", at_least_zero);            // k̂(0), N
  // Σ and η of (3.77), or a constant c_2
  std::optional<VariableC2Gains> variable_c2 = optional_section<VariableC2Gains>("variable_c2");
  bool exact_c2_rate = flag("exact_c2_rate");  // add −ċ_2 z_2 to ẍ_t
  std::optional<Mat> inertia_estimate = optional_matrix("inertia_estimate", p(), p());  // M̂_T
  std::optional<PostureGains> posture = part_if<PostureGains>(n() > p());  // μ_N and Nᵀ τ_0
  ContactAware contact_aware = part<ContactAware>();  // control/contact_aware.py
  bool joint_task = Reads::joint_task();  // x = q, J = I, M_T = M, C_T = C, G_T = G, F_e = 0
};

class ABSMCPID final : public Controller {
 public:
  ABSMCPID(Arm& model, ABSMCPIDGains gains, SingularityRobustDamping damping, double dt)
      : model_(model), g_(std::move(gains)), n_(model.nv()),
        p_(static_cast<int>(g_.c1.size())), dt_(dt), joints_(g_.joint_task),
        space_(n_, p_, damping),
        free_(g_.variable_c2 ? Vec(1.0 - g_.variable_c2->selection.array()) : Vec::Ones(p_)),
        md_c1_(g_.impedance_inertia.cwiseProduct(g_.c1)),
        adaptive_(g_.adaptation_gain, g_.leakage, g_.k_hat0, dt),
        contact_axes_(g_.variable_c2 ? Mask(g_.variable_c2->selection.array() == 0.0)
                                     : Mask::Constant(p_, true)),
        held_(p_), aware_(g_.contact_aware.any()) {
    const ContactAware& options = g_.contact_aware;
    if (options.integral) {
      windup_limit_ = options.integral->windup_limit;
      at_touch_ = options.integral->at_touch;
    }
    if (options.selection) selection_.emplace(*options.selection, contact_axes_, g_.c1, dt);
    if (options.approach) approach_.emplace(*options.approach, p_, dt);
    if (g_.posture) posture_.emplace(model, *g_.posture, true);
    terms_.resize(n_, model.p());
    for (Vec* v : {&e_, &e_dot_, &z1_, &force_integral_, &force_, &z2_, &z2_dot_, &xt_dot_,
                   &xt_ddot_, &soft_, &exponential_, &MT_xt_, &out.force_command})
      v->resize(p_);
    out.tau.resize(n_);
    diagnose("s", s_, p_);  // ABSMCPID.DIAGNOSTICS
    diagnose("k_hat", k_hat_, p_);
    diagnose("c2", c2_, p_);
    diagnose("c2_rate", c2_rate_, p_);
    diagnose("damping_d", damping_d_, p_);
    diagnose("stiffness_d", stiffness_d_, p_);
    if (aware_) {  // ABSMCPID.CONTACT_DIAGNOSTICS
      diagnose("sigma", sigma_, p_).setOnes();          // every axis free without a selection
      diagnose("z1", z1_logged_, p_);
      diagnose("approach_bound", approach_bound_, p_).setZero();  // never held without one
    }
    reset();
  }

  // Zero the integral states, k̂ = k̂(0), forget the held posture.
  void reset() override {
    z1_.setZero();
    force_integral_.setZero();
    adaptive_.reset();
    if (posture_) posture_->reset();
    if (selection_) selection_->reset();
    if (approach_) approach_->reset();
  }

  // One control step on the measured (q, v, F_e) and the reference (x_d, ẋ_d, ẍ_d), writing
  // `out`; then the integral states and k̂ advance over the control period.
  void step(const Vec& q, const Vec& v, const Vec3& measured_force, const double* x_d,
            const double* xd_dot, const double* xd_ddot) override {
    using Eigen::Map;
    model_.evaluate(q, v, terms_);  // task.update: the controller's model at the measurement
    if (!joints_) space_.update(terms_, v);
    if (approach_) {  // the governed reference x_g
      approach_->govern(terms_.x, x_d, xd_dot, xd_ddot);
      x_d = approach_->x_g.data();
      xd_dot = approach_->xg_dot.data();
      xd_ddot = approach_->xg_ddot.data();
    }
    const Map<const Vec> vd(xd_dot, p_), ad(xd_ddot, p_);
    if (joints_) {                                                // F_e is no joint force
      force_.setZero();
      joint_errors(q, v, x_d, xd_dot, e_, e_dot_);                // e = q − q_d, ė
    } else {
      task_force(measured_force, force_);
      task_errors(terms_, x_d, xd_dot, e_, e_dot_);               // e_x, ė_x
    }
    const Vec& xdot = joints_ ? v : terms_.xdot;                  // ẋ (q̇ on the joint task)
    const auto c1 = g_.c1.array();
    const auto kf = g_.force_gain.array();
    const bool touched = selection_ && selection_->update(force_);  // Σ(t) from F_e
    if (touched && at_touch_ != AtTouch::keep) {                  // both integrals start afresh
      z1_.array() = selection_->touched.select(0.0, z1_.array());
      force_integral_.array() = selection_->touched.select(0.0, force_integral_.array());
    }
    z2_ = e_.array() + c1 * z1_.array();                          // (3.56)
    z2_dot_ = e_dot_.array() + c1 * e_.array();                   // (3.57), ż_1 = e_x
    if (!g_.variable_c2) {
      c2_ = g_.c2_bar;
      c2_rate_.setZero();
    } else if (const auto eta = g_.variable_c2->eta.array(); !selection_) {  // (3.77)
      soft_ = free_.array() * g_.c2_bar.array() * (-eta * z2_.array() * z2_.array()).exp();
      c2_ = g_.c2_bar - soft_;
      c2_rate_ = 2.0 * eta * z2_.array() * z2_dot_.array() * soft_.array();
    } else {                                                      // (3.77) with the sensed Σ(t)
      exponential_ = g_.c2_bar.array() * (-eta * z2_.array() * z2_.array()).exp();
      soft_ = (1.0 - selection_->sigma.array()) * exponential_.array();
      c2_ = g_.c2_bar - soft_;
      c2_rate_ = 2.0 * eta * z2_.array() * z2_dot_.array() * soft_.array()
                 + selection_->rate.array() * exponential_.array();
    }
    const auto c2 = c2_.array();
    if (touched && at_touch_ == AtTouch::sliding)                 // s = 0 at the touch (3.66)
      force_integral_.array() = selection_->touched.select(
          (vd.array() - c1 * e_.array() - c2 * z2_.array() - xdot.array()) / kf,
          force_integral_.array());
    xt_dot_ = vd.array() - c1 * e_.array() - c2 * z2_.array()
              - kf * force_integral_.array();                      // (3.69)
    s_ = xdot - xt_dot_;                                           // (3.66)
    xt_ddot_ = ad.array() - c2 * z2_dot_.array() - c1 * e_dot_.array()
               - kf * force_.array();                              // (3.68)
    if (g_.exact_c2_rate) xt_ddot_.array() -= c2_rate_.array() * z2_.array();
    // M_T, C_T, G_T: the task space's, or M, C, G themselves on the joint task
    const Mat& M_T = joints_ ? terms_.M : space_.M_T;
    const Mat& M_hat = g_.inertia_estimate ? *g_.inertia_estimate : M_T;
    MT_xt_.noalias() = M_hat.lazyProduct(xt_ddot_);
    k_hat_ = adaptive_.value;                                      // k̂ of this step
    Vec& F_c = out.force_command;
    F_c.noalias() = (joints_ ? terms_.C : space_.C_T).lazyProduct(xt_dot_);
    F_c = ((F_c + (joints_ ? terms_.G : space_.G_T) + force_ + MT_xt_).array()
           - k_hat_.array() * s_.array().sign()
           - g_.reaching_gain.array() * s_.array()).matrix();      // (3.76), k̂ before (3.74)
    if (posture_) F_c += space_.coupling;                          // + μ_N (n > p)
    if (joints_)
      out.tau = F_c;                                               // τ = F_c (J = I)
    else
      out.tau.noalias() = space_.J.transpose().lazyProduct(F_c);   // τ = Jᵀ F_c
    if (posture_) posture_->add_torque(q, v, terms_, space_, out.tau);       // + Nᵀ τ_0
    damping_d_ = g_.impedance_inertia.array() * (c1 + c2);         // (3.85)
    stiffness_d_ = md_c1_.array() * c2;                            // (3.86)
    if (aware_) {
      if (selection_) sigma_ = selection_->sigma;
      z1_logged_ = z1_;
      if (approach_) approach_bound_ = approach_->bounded;
    }
    // advance the integral states and the adaptive gain (3.74) over the control period
    if (!windup_limit_) {
      z1_ += dt_ * e_;
    } else {                                                      // conditional integration
      held_ = contact_axes_ && (s_.array().abs() > *windup_limit_);  // far from s = 0
      z1_.array() += dt_ * held_.select(0.0, e_.array());     // (3.52), ż_1 = e_x where not held
    }
    force_integral_ += dt_ * force_;
    adaptive_.advance(s_);                                         // (3.74)
  }

 private:
  Arm& model_;
  ABSMCPIDGains g_;
  int n_, p_;
  double dt_;
  bool joints_;        // the joint task (no task space, no contact force)
  Terms terms_;
  TaskSpace space_;
  Vec free_, md_c1_;
  AdaptiveGain adaptive_;
  Mask contact_axes_;  // the axes the fixed Σ marks 0 (every axis with constant c_2)
  Mask held_;          // the contact axes whose z_1 conditional integration holds
  bool aware_;         // a contact-aware option is on
  std::optional<double> windup_limit_;
  AtTouch at_touch_ = AtTouch::keep;
  std::optional<ForceSelection> selection_;
  std::optional<ApproachGovernor> approach_;
  std::optional<NullSpacePosture> posture_;
  Vec e_, e_dot_, z1_, force_integral_, force_, z2_, z2_dot_, xt_dot_, xt_ddot_, soft_,
      exponential_, MT_xt_;
  Vec s_, k_hat_, c2_, c2_rate_, damping_d_, stiffness_d_;  // the diagnostics
  Vec sigma_, z1_logged_, approach_bound_;                  // with a contact-aware option

};

}  // namespace hi
