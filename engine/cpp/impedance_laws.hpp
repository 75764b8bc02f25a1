// The two impedance baselines on an end-effector task, as control/baselines/
// (_impedance_law.py, cartesian_impedance.py, operational_space.py) with control/tasks.py
// (EndEffectorTask) and control/posture.py, in the same order of operations.
#pragma once

#include <optional>

#include "arm.hpp"
#include "controller.hpp"
#include "parameters.hpp"
#include "posture.hpp"
#include "taskspace.hpp"

namespace hi {

// CartesianImpedance: τ = Jᵀ (−K_d e − B_d ė) + C q̇ + G [+ Nᵀ M a_0];
// OperationalSpaceImpedance: τ = Jᵀ (M_T ẍ_t + C_T ẋ + G_T [+ μ_N]) [+ Nᵀ τ_0], ẍ_t of (3.49).
enum class ImpedanceLawKind { cartesian, operational_space };

// The desired impedance M_d (kg), B_d (N·s/m), K_d (N/m) of (3.48), p-vectors (Impedance).
struct ImpedanceGains : Reads {
  using Reads::Reads;
  Vec inertia = diagonal("inertia", above_zero), damping = diagonal("damping", above_zero);
  Vec stiffness = diagonal("stiffness", above_zero);
};

// ImpedanceLawParams's fields, read from its parameters (parameters.hpp).
struct ImpedanceLawGains : Reads {
  ImpedanceLawGains(const Reader& reader, ImpedanceLawKind kind) : Reads(reader), law(kind) {}
  ImpedanceLawKind law;
  ImpedanceGains impedance = section<ImpedanceGains>("impedance");
  std::optional<PostureGains> posture = part_if<PostureGains>(n() > p());  // Nᵀ τ_0
};

class ImpedanceLaw final : public Controller {
 public:
  ImpedanceLaw(Arm& model, ImpedanceLawGains gains, SingularityRobustDamping damping)
      : model_(model), g_(std::move(gains)), p_(model.p()), space_(model.nv(), p_, damping),
        inverse_inertia_(1.0 / g_.impedance.inertia.array()), e_(p_), e_dot_(p_), force_(p_),
        xt_ddot_(p_), MT_xt_(p_) {
    // the posture torque carries G only where the task force carries G_T = J̄ᵀ G
    if (g_.posture)
      posture_.emplace(model, *g_.posture, g_.law == ImpedanceLawKind::operational_space);
    const int n = model.nv();
    terms_.resize(n, p_);
    out.tau.resize(n);
    out.force_command.resize(p_);
    diagnose("damping_d", g_.impedance.damping, p_);  // the constant impedance as diagnostics
    diagnose("stiffness_d", g_.impedance.stiffness, p_);
    reset();
  }

  // Forget the held posture (the law itself is static).
  void reset() override {
    if (posture_) posture_->reset();
  }

  void step(const Vec& q, const Vec& v, const Vec3& measured_force, const double* x_d,
            const double* xd_dot, const double* xd_ddot) override {
    model_.evaluate(q, v, terms_);  // task.update: the controller's model at the measurement
    space_.update(terms_, v);
    if (g_.law == ImpedanceLawKind::cartesian)
      cartesian(v, x_d, xd_dot);
    else
      operational_space(measured_force, x_d, xd_dot, xd_ddot);
    if (posture_) posture_->add_torque(q, v, terms_, space_, out.tau);   // + Nᵀ τ_0
  }

 private:
  // τ = Jᵀ (−K_d e − B_d ė) + C q̇ + G
  void cartesian(const Vec& v, const double* x_d, const double* xd_dot) {
    task_errors(terms_, x_d, xd_dot, e_, e_dot_);                        // e, ė
    const ImpedanceGains& imp = g_.impedance;
    out.force_command = -imp.stiffness.array() * e_.array() - imp.damping.array() * e_dot_.array();
    out.tau.noalias() = space_.J.transpose().lazyProduct(out.force_command);        // Jᵀ F
    out.tau.noalias() += terms_.C.lazyProduct(v);                                  // + C q̇
    out.tau += terms_.G;                                                 // + G
  }

  // τ = Jᵀ F_c, F_c = M_T ẍ_t + C_T ẋ + G_T [+ μ_N], ẍ_t = ẍ_d − M_d⁻¹ (B_d ė + K_d e + F_e)
  void operational_space(const Vec3& measured_force, const double* x_d, const double* xd_dot,
                         const double* xd_ddot) {
    const Eigen::Map<const Vec> ad(xd_ddot, p_);
    task_force(measured_force, force_);
    task_errors(terms_, x_d, xd_dot, e_, e_dot_);                        // e, ė
    const ImpedanceGains& imp = g_.impedance;
    xt_ddot_ = ad.array() - inverse_inertia_.array() * (imp.damping.array() * e_dot_.array()
                                                        + imp.stiffness.array() * e_.array()
                                                        + force_.array());   // (3.49)
    MT_xt_.noalias() = space_.M_T.lazyProduct(xt_ddot_);
    out.force_command = MT_xt_;
    out.force_command.noalias() += space_.C_T.lazyProduct(terms_.xdot);            // + C_T ẋ
    out.force_command += space_.G_T;                                     // + G_T
    if (posture_) out.force_command += space_.coupling;                  // + μ_N (n > p)
    out.tau.noalias() = space_.J.transpose().lazyProduct(out.force_command);        // τ = Jᵀ F_c
  }

  Arm& model_;
  ImpedanceLawGains g_;
  int p_;
  Terms terms_;
  TaskSpace space_;
  Vec inverse_inertia_, e_, e_dot_, force_, xt_ddot_, MT_xt_;
  std::optional<NullSpacePosture> posture_;
};

}  // namespace hi
