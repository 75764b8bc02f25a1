// The contact-aware options of ABSMC-PID, as control/contact_aware.py in the same order of
// operations: the force-sensed selection Σ(t) of (3.77) (ContactSelection, run by
// ForceSelection), the management of the integral state z_1 (3.52) (IntegralManagement, which
// ABSMCPID applies itself) and the approach governor (ApproachShaping, run by
// ApproachGovernor). Each option is off when its std::optional is empty; each struct reads its
// fields from the parameter tree (parameters.hpp).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "arm.hpp"
#include "parameters.hpp"

namespace hi {

using Mask = Eigen::Array<bool, Eigen::Dynamic, 1>;

// ContactSelection: touch at |F_e,i| ≥ force_on (N), release after `dwell` (s) below
// force_off (N), then Σ_i from stiffen_from growing as Σ̇_i = ρ c_1,i Σ_i (ρ = stiffen_rate).
struct ContactSelectionParams : Reads {
  explicit ContactSelectionParams(const Reader& reader) : Reads(reader) {
    require(force_off <= force_on,
            reader.quoted("force_off") + " = " + number_text(force_off) + " is above " +
                reader.quoted("force_on") + " = " + number_text(force_on) +
                ": the release threshold must not exceed the touch one");
  }
  double force_on = number("force_on", above_zero);
  double force_off = number("force_off", at_least_zero);
  double dwell = number("dwell", at_least_zero);
  double stiffen_from = number("stiffen_from", up_to_one);
  double stiffen_rate = number("stiffen_rate", below_one);
};

// IntegralManagement: z_1,i integrated only while |s_i| ≤ windup_limit (m/s; always without
// one), and at a touch the integrals kept, reset to 0, or set so that s_i = 0.
enum class AtTouch { keep, reset, sliding };
struct IntegralParams : Reads {
  using Reads::Reads;
  std::optional<double> windup_limit = optional_number("windup_limit", above_zero);
  AtTouch at_touch = choice<AtTouch>(
      "at_touch", {{"keep", AtTouch::keep}, {"reset", AtTouch::reset}, {"sliding", AtTouch::sliding}});
};

// ApproachSurface: the face along world axis `axis` (0, 1, 2) with outward normal sign
// `normal` (±1) at `position` (m); Python's `face` ("+z": the top of a table).
struct ApproachSurface : Reads {
  using Reads::Reads;
  int face = choice<int>("face", {{"+x", 0}, {"-x", 1}, {"+y", 2}, {"-y", 3}, {"+z", 4}, {"-z", 5}});
  int axis = face / 2;
  double normal = face % 2 ? -1.0 : 1.0;
  double position = number("position", any_number);
};

// ApproachShaping: the faces (at most one per axis), v_c = contact_speed (m/s) and
// T = time_constant (s); an end-effector task's only.
struct ApproachParams : Reads {
  explicit ApproachParams(const Reader& reader) : Reads(reader) {
    require(!joint_task(), "approach bounds the end effector's approach: it needs an "
                           "end-effector task, not the joint task");
    require(!surfaces.empty(), reader.quoted("surfaces") + " must hold one or more surfaces");
    for (std::size_t i = 0; i < surfaces.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        require(surfaces[i].axis != surfaces[j].axis,
                reader.quoted("surfaces[" + std::to_string(i) + "].face") + " is on the axis of " +
                    reader.quoted("surfaces[" + std::to_string(j) + "].face") +
                    ": at most one surface per axis");
  }
  std::vector<ApproachSurface> surfaces = sections<ApproachSurface>("surfaces");
  double contact_speed = number("contact_speed", above_zero);
  double time_constant = number("time_constant", above_zero);
};

// The options of one ABSMC-PID (each empty = off, as ABSMCPIDParams's None), read from its
// section.
struct ContactAware : Reads {
  using Reads::Reads;
  std::optional<ContactSelectionParams> selection =
      optional_section<ContactSelectionParams>("contact_selection");
  std::optional<IntegralParams> integral = optional_section<IntegralParams>("integral");
  std::optional<ApproachParams> approach = optional_section<ApproachParams>("approach");

  // ABSMCPID._aware: any option on (the sigma, z1 and approach_bound diagnostics are logged).
  bool any() const { return selection || integral || approach; }
};

// ForceSelection: the runtime Σ(t) on p task axes. `candidates`: the axes that may become
// contact axes (Σ_i = 0 in the fixed schedule); c1: c_1 (1/s); period: Δt (s).
class ForceSelection {
 public:
  ForceSelection(const ContactSelectionParams& params, Mask candidates, const Vec& c1,
                 double period)
      : prm_(params), period_(period), candidates_(std::move(candidates)),
        growth_((params.stiffen_rate * c1.array() * period).exp()),
        magnitude_(candidates_.size()), quiet_(candidates_.size()),
        previous_(candidates_.size()), released_(candidates_.size()),
        sigma(candidates_.size()), rate(candidates_.size()),
        in_contact(candidates_.size()), touched(Mask::Constant(candidates_.size(), false)) {
    reset();
  }

  // Every axis free.
  void reset() {
    sigma.setOnes();
    rate.setZero();
    in_contact.setConstant(false);
    quiet_.setZero();
  }

  // Advance Σ(t) with the measured force F_e (N, along the task axes); `touched` marks the
  // axes whose contact began at this step, and the return says whether there is one.
  bool update(const Vec& force) {
    magnitude_ = force.array().abs();
    touched = candidates_ && !in_contact && (magnitude_ >= prm_.force_on);
    quiet_ = (magnitude_ < prm_.force_off).select(quiet_ + period_, 0.0);
    released_ = in_contact && (quiet_ >= prm_.dwell - 1e-12);
    in_contact = (in_contact || touched) && !released_;
    previous_ = sigma.array();
    sigma = in_contact.select(0.0, (previous_.max(prm_.stiffen_from) * growth_).min(1.0))
                .matrix();                            // Σ̇ = ρ c_1 Σ from stiffen_from
    rate = (sigma.array() - previous_) / period_;    // Σ̇ over the control period
    return touched.any();
  }

 private:
  ContactSelectionParams prm_;
  double period_;
  Mask candidates_;
  Eigen::ArrayXd growth_, magnitude_, quiet_, previous_;
  Mask released_;

 public:
  Vec sigma, rate;    // Σ(t) (1 free, 0 contact) and Σ̇, 1/s
  Mask in_contact, touched;
};

// ApproachGovernor: the runtime reference governor on an end-effector task of p axes.
class ApproachGovernor {
 public:
  ApproachGovernor(ApproachParams params, int p, double period)
      : prm_(std::move(params)), period_(period), inverse_t_(1.0 / prm_.time_constant),
        position_(prm_.surfaces.size()), x_g(p), xg_dot(p), xg_ddot(p),
        bounded(Vec::Zero(p)) {}

  // Start again from the next measured position.
  void reset() { started_ = false; }

  // The governed reference (x_g, ẋ_g, ẍ_g) for the measured task position x (m) and the
  // reference (x_d, ẋ_d, ẍ_d); advances x_g over the control period.
  void govern(const Vec3& x, const double* x_d, const double* xd_dot, const double* xd_ddot) {
    const long p = x_g.size();
    if (!started_) {  // x_g starts at the measured position
      for (std::size_t i = 0; i < prm_.surfaces.size(); ++i)
        position_(static_cast<long>(i)) = x(prm_.surfaces[i].axis);
      started_ = true;
    }
    x_g = Eigen::Map<const Vec>(x_d, p);
    xg_dot = Eigen::Map<const Vec>(xd_dot, p);
    xg_ddot = Eigen::Map<const Vec>(xd_ddot, p);
    for (std::size_t i = 0; i < prm_.surfaces.size(); ++i) {
      const ApproachSurface& face = prm_.surfaces[i];
      const int axis = face.axis;
      const double n = face.normal;
      const double r = position_(static_cast<long>(i));
      double rate = xd_dot[axis] + inverse_t_ * (x_d[axis] - r);   // ẋ_g = ẋ_d + (x_d − x_g)/T
      const double distance = n * (r - face.position);             // d, outside the face
      const double bound = prm_.contact_speed + inverse_t_ * std::max(distance, 0.0);  // v_b(d)
      const bool held = -n * rate > bound;
      bounded(axis) = held ? 1.0 : 0.0;
      double acceleration;
      if (held) {                                                  // approach at v_b(d)
        rate = -n * bound;
        acceleration = distance > 0.0 ? -inverse_t_ * rate : 0.0;
      } else {
        acceleration = xd_ddot[axis] + inverse_t_ * (xd_dot[axis] - rate);
      }
      x_g(axis) = r;
      xg_dot(axis) = rate;
      xg_ddot(axis) = acceleration;
      position_(static_cast<long>(i)) = r + period_ * rate;        // x_g over Δt
    }
  }

 private:
  ApproachParams prm_;
  double period_, inverse_t_;
  bool started_ = false;
  Vec position_;

 public:
  Vec x_g, xg_dot, xg_ddot;
  Vec bounded;  // 1 on the axes where the damper held x_g back at the last step, else 0
};

}  // namespace hi
