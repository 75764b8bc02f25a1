// The three joint-space baselines on the joint task (x = q, J = I, M_T = M, C_T = C, G_T = G;
// control/tasks.py, JointTask), as control/baselines/computed_torque.py, yang.py and iadsc.py
// with control/adaptive_gain.py and model/filters.py, in the same order of operations. Each
// logs τ as its force command (τ = F_c on the joint task) and the diagnostics its Python law
// declares.
#pragma once

#include <Eigen/Core>

#include "adaptive_gain.hpp"
#include "arm.hpp"
#include "controller.hpp"
#include "filters.hpp"
#include "parameters.hpp"

namespace hi {

// K_P (1/s²) and K_D (1/s), n-vectors (ComputedTorqueParams, read as parameters.hpp reads).
struct ComputedTorqueGains : Reads {
  using Reads::Reads;
  Vec proportional = diagonal("proportional_gain", above_zero);
  Vec derivative = diagonal("derivative_gain", above_zero);
};

// τ = M (q̈_d − K_D ė − K_P e) + C q̇ + G at the measured state (no diagnostics).
class ComputedTorque final : public Controller {
 public:
  ComputedTorque(Arm& model, ComputedTorqueGains gains)
      : model_(model), g_(std::move(gains)), e_(model.nv()), e_dot_(model.nv()),
        acceleration_(model.nv()), coriolis_(model.nv()) {
    terms_.resize(model.nv(), model.p());
    out.tau.resize(model.nv());
    out.force_command.resize(model.nv());
  }

  // The law is static: nothing to reset.
  void reset() override {}

  void step(const Vec& q, const Vec& v, const Vec3&, const double* q_d, const double* qd_dot,
            const double* qd_ddot) override {
    model_.evaluate(q, v, terms_);  // task.update: M, C, G of the model at the measurement
    joint_errors(q, v, q_d, qd_dot, e_, e_dot_);
    const Eigen::Map<const Vec> ad(qd_ddot, e_.size());
    acceleration_ = ad.array() - g_.derivative.array() * e_dot_.array()
                    - g_.proportional.array() * e_.array();
    out.tau.noalias() = terms_.M.lazyProduct(acceleration_);
    coriolis_.noalias() = terms_.C.lazyProduct(v);
    out.tau += coriolis_;                                               // + C q̇
    out.tau += terms_.G;                                                // + G
    out.force_command = out.tau;
  }

 private:
  Arm& model_;
  ComputedTorqueGains g_;
  Terms terms_;
  Vec e_, e_dot_, acceleration_, coriolis_;
};

// m̄ (kg·m²), λ (1/s), k (N·m·s/rad), κ (N·m·s²/rad²), Γ, ε, k̂(0) (N·m) per joint; T_Q (s)
// (YangParams).
struct YangGains : Reads {
  using Reads::Reads;
  Vec nominal_inertia = diagonal("nominal_inertia", above_zero);
  Vec surface_gain = diagonal("surface_gain", above_zero);
  Vec feedback_gain = diagonal("feedback_gain", above_zero);
  Vec nonlinear_damping = diagonal("nonlinear_damping", at_least_zero);
  Vec adaptation_gain = diagonal("adaptation_gain", above_zero);
  Vec leakage = diagonal("leakage", at_least_zero);
  Vec k_hat0 = diagonal("k_hat0", at_least_zero);
  double observer_time_constant = number("observer_time_constant", above_zero);
};

// Yang et al.'s decentralized controller (docs/method.md §8): s = ė + λ e, the DOB
// d̂ = p/(T_Q p + 1) [m̄ q̇ − ∫u dt] on the torque of the previous periods (the one-sample delay),
// u = m̄ (q̈_d − λ ė) − k s − κ |s| s − d̂ − k̂ sign(s). It uses no model.
class YangDOB final : public Controller {
 public:
  YangDOB(int n, YangGains gains, double dt)
      : g_(std::move(gains)), dt_(dt),
        adaptive_(g_.adaptation_gain, g_.leakage, g_.k_hat0, dt),
        observer_(g_.observer_time_constant, dt, n), torque_integral_(n), e_(n), e_dot_(n),
        qr_ddot_(n), observed_(n) {
    out.tau.resize(n);
    out.force_command.resize(n);
    diagnose("s", s_, n);  // YangDOB.diagnostics
    diagnose("k_hat", k_hat_, n);
    diagnose("disturbance_estimate", d_hat_, n);
    reset();
  }

  // Zero the observer and the torque integral, k̂ = k̂(0).
  void reset() override {
    adaptive_.reset();
    torque_integral_.setZero();
    d_hat_.setZero();
    observer_.reset();
  }

  void step(const Vec& q, const Vec& v, const Vec3&, const double* q_d, const double* qd_dot,
            const double* qd_ddot) override {
    const auto m = g_.nominal_inertia.array(), lam = g_.surface_gain.array();
    joint_errors(q, v, q_d, qd_dot, e_, e_dot_);
    const Eigen::Map<const Vec> ad(qd_ddot, e_.size());
    s_ = e_dot_.array() + lam * e_.array();
    qr_ddot_ = ad.array() - lam * e_dot_.array();
    observed_ = m * v.array() - torque_integral_.array();              // m̄ q̇ − ∫u
    d_hat_ = observer_.update(observed_);
    k_hat_ = adaptive_.value;
    out.tau = m * qr_ddot_.array() - g_.feedback_gain.array() * s_.array()
              - g_.nonlinear_damping.array() * s_.array().abs() * s_.array() - d_hat_.array()
              - k_hat_.array() * s_.array().sign();
    out.force_command = out.tau;
    torque_integral_ += dt_ * out.tau;                                  // the DOB's next input
    adaptive_.advance(s_);
  }

 private:
  YangGains g_;
  double dt_;
  AdaptiveGain adaptive_;
  PseudoDifferentiator observer_;
  Vec torque_integral_, e_, e_dot_, qr_ddot_, observed_;
  Vec s_, k_hat_, d_hat_;  // the diagnostics
};

// Λ, β, W, Γ, ε (1/s) and k̂(0) (rad/s³) per joint; T_σ (s) (IADSCParams).
struct IADSCGains : Reads {
  using Reads::Reads;
  Vec surface_gain = diagonal("surface_gain", above_zero);
  Vec dynamic_surface_gain = diagonal("dynamic_surface_gain", above_zero);
  Vec reaching_gain = diagonal("reaching_gain", above_zero);
  Vec adaptation_gain = diagonal("adaptation_gain", above_zero);
  Vec leakage = diagonal("leakage", at_least_zero);
  Vec k_hat0 = diagonal("k_hat0", at_least_zero);
  double surface_filter_time_constant = number("surface_filter_time_constant", above_zero);
};

// The adaptive dynamic sliding-mode controller: s = ė + Λ e, ṡ its pseudo-derivative,
// σ = ṡ + β s, τ = M ν + C q̇ + G with the integrated ν,
// ν̇ = q⃛_d − Λ (ṡ − Λ ė) − β ṡ − W σ − k̂ sign(σ), q⃛_d the backward difference of q̈_d (0 at
// the first step).
class IADSC final : public Controller {
 public:
  IADSC(Arm& model, IADSCGains gains, double dt)
      : model_(model), g_(std::move(gains)), dt_(dt), n_(model.nv()),
        adaptive_(g_.adaptation_gain, g_.leakage, g_.k_hat0, dt),
        surface_rate_(g_.surface_filter_time_constant, dt, n_), nu_(n_), nu_rate_(n_), e_(n_),
        e_dot_(n_), s_(n_), jerk_(n_), last_acceleration_(n_), coriolis_(n_), qr_jerk_(n_) {
    terms_.resize(n_, model.p());
    out.tau.resize(n_);
    out.force_command.resize(n_);
    diagnose("sigma", sigma_, n_);  // IADSC.diagnostics
    diagnose("k_hat", k_hat_, n_);
    diagnose("nu", nu_logged_, n_);
    reset();
  }

  // ν = 0 (rest), k̂ = k̂(0), and restart the surface differentiator and q⃛_d.
  void reset() override {
    nu_.setZero();
    nu_rate_.setZero();
    adaptive_.reset();
    surface_rate_.reset();
    started_ = false;
  }

  void step(const Vec& q, const Vec& v, const Vec3&, const double* q_d, const double* qd_dot,
            const double* qd_ddot) override {
    const auto lam = g_.surface_gain.array(), beta = g_.dynamic_surface_gain.array();
    model_.evaluate(q, v, terms_);  // task.update: M, C, G of the model at the measurement
    joint_errors(q, v, q_d, qd_dot, e_, e_dot_);
    const Eigen::Map<const Vec> ad(qd_ddot, n_);
    s_ = e_dot_.array() + lam * e_.array();
    const Vec& s_dot = surface_rate_.update(s_);
    if (started_)
      jerk_ = (ad - last_acceleration_) / dt_;                          // q⃛_d
    else
      jerk_.setZero();
    last_acceleration_ = ad;
    started_ = true;
    sigma_ = s_dot.array() + beta * s_.array();
    out.tau.noalias() = terms_.M.lazyProduct(nu_);
    coriolis_.noalias() = terms_.C.lazyProduct(v);
    out.tau += coriolis_;                                               // + C q̇
    out.tau += terms_.G;                                                // + G
    qr_jerk_ = jerk_.array() - lam * (s_dot.array() - lam * e_dot_.array());  // q⃛_d − Λ ë
    k_hat_ = adaptive_.value;
    nu_rate_ = qr_jerk_.array() - beta * s_dot.array() - g_.reaching_gain.array() * sigma_.array()
               - k_hat_.array() * sigma_.array().sign();
    nu_logged_ = nu_;
    out.force_command = out.tau;
    nu_ += dt_ * nu_rate_;                                              // ν over the period
    adaptive_.advance(sigma_);
  }

 private:
  Arm& model_;
  IADSCGains g_;
  double dt_;
  int n_;
  bool started_ = false;  // a q̈_d was seen since reset()
  Terms terms_;
  AdaptiveGain adaptive_;
  PseudoDifferentiator surface_rate_;
  Vec nu_, nu_rate_, e_, e_dot_, s_, jerk_, last_acceleration_, coriolis_, qr_jerk_;
  Vec sigma_, k_hat_, nu_logged_;  // the diagnostics
};

}  // namespace hi
