// The null-space posture torque of a redundant arm (n > p), as control/posture.py:
// Nᵀ τ_0 = (I − Jᵀ J̄ᵀ) τ_0, τ_0 = M (−K_0 (q ⊖ q_0) − D_0 q̇) [+ G], with the task's
// dynamically consistent inverse J̄ = M⁻¹ Jᵀ Λ, Λ = (J M⁻¹ Jᵀ + λ I)⁻¹.
#pragma once

#include <optional>

#include "arm.hpp"
#include "parameters.hpp"
#include "taskspace.hpp"

namespace hi {

// K_0 (1/s²) and D_0 (1/s), n-vectors; q_0 (nq entries) or the first measured configuration:
// the posture fields of ABSMCPIDParams and of the impedance baselines' parameters.
struct PostureGains : Reads {
  using Reads::Reads;
  Vec stiffness = diagonal("posture_stiffness", at_least_zero, n());
  Vec damping = diagonal("posture_damping", at_least_zero, n());
  std::optional<Vec> target = optional_vector("posture", nq());
};

class NullSpacePosture {
 public:
  // `gravity`: put G into τ_0 (for laws whose task force carries G_T = J̄ᵀ G).
  NullSpacePosture(Arm& model, PostureGains gains, bool gravity)
      : model_(model), g_(std::move(gains)), gravity_(gravity), offset_(model.nv()),
        acceleration_(model.nv()), tau0_(model.nv()) {
    reset();
  }

  // Forget the held posture (q_0 = the next measured q unless a target is given).
  void reset() {
    held_ = g_.target.has_value();
    if (held_) target_ = *g_.target;
  }

  // τ += Nᵀ τ_0 at the measured state (q, v), with the model's M and G there (`terms`) and the
  // task's projector (`space`, updated there).
  void add_torque(const Vec& q, const Vec& v, const Terms& terms, const TaskSpace& space,
                  Vec& tau) {
    if (!held_) {
      target_ = q;
      held_ = true;
    }
    model_.difference(target_, q, offset_);                                // q ⊖ q_0
    acceleration_ = -g_.stiffness.array() * offset_.array() - g_.damping.array() * v.array();
    tau0_.noalias() = terms.M.lazyProduct(acceleration_);                            // M (−K_0 … − D_0 q̇)
    if (gravity_) tau0_ += terms.G;                                        // + G
    space.project_null_space(tau0_);                                       // Nᵀ τ_0
    tau += tau0_;
  }

 private:
  Arm& model_;
  PostureGains g_;
  bool gravity_, held_ = false;
  Vec target_, offset_, acceleration_, tau0_;
};

}  // namespace hi
