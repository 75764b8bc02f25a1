// Sensors (docs/method.md §7), as plant/sensors.py and model/filters.py: noisy joint positions q ⊕ n_k,
// velocities from the backward-Euler pseudo-differentiator s/(T_f s + 1),
// v_k = (T_f v_{k−1} + q_k ⊖ q_{k−1}) / (T_f + Δt), and the force with optional noise. The noise
// itself is drawn in Python from the scenario's generator, in the order the Python sensors draw
// it, and handed over as arrays: row 0 of the position noise is the reset sample.
#pragma once

#include "arm.hpp"

namespace hi {

class Sensors {
 public:
  // `model` gives ⊕ and ⊖ (the controller's robot); `position_noise` is (steps + 1)×n
  // row-major or null for none, `force_noise` steps×3 or null.
  Sensors(const Arm& model, double time_constant, double period, const double* position_noise,
          const double* force_noise)
      : model_(model), a_(time_constant / (time_constant + period)),
        b_(1.0 / (time_constant + period)), position_noise_(position_noise),
        force_noise_(force_noise), n_(model.nv()), q(model.nq()), v(Vec::Zero(model.nv())),
        last_(model.nq()), noise_(model.nv()), delta_(model.nv()) {}

  // Start the filter from a first noisy sample of q0, at rest.
  void reset(const Vec& q0) {
    noisy_position(q0, 0);
    last_ = q;
    v.setZero();
  }

  // The measurement of control step k for the true q (rad) and F_e (N).
  void measure(int k, const Vec& q_true, const Vec3& force_true) {
    noisy_position(q_true, k + 1);
    model_.difference(last_, q, delta_);
    v = v * a_ + b_ * delta_;
    last_ = q;
    force = force_true;
    if (force_noise_ != nullptr) force += Eigen::Map<const Vec3>(force_noise_ + 3 * k);
  }

 private:
  void noisy_position(const Vec& q_true, int row) {
    if (position_noise_ == nullptr) {
      q = q_true;
      return;
    }
    noise_ = Eigen::Map<const Vec>(position_noise_ + static_cast<long>(row) * n_, n_);
    model_.integrate(q_true, noise_, q);
  }

  const Arm& model_;
  double a_, b_;
  const double* position_noise_;
  const double* force_noise_;
  int n_;

 public:
  Vec q, v;    // measured positions (rad) and velocities (rad/s)
  Vec3 force;  // measured F_e, N

 private:
  Vec last_, noise_, delta_;
};

}  // namespace hi
