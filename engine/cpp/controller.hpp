// What every compiled controller shares: its output and diagnostics of one step, the interface
// the closed loop calls, and the end-effector task's errors (control/tasks.py, EndEffectorTask).
#pragma once

#include "arm.hpp"

namespace hi {

// The controller's output and diagnostics of one step (each diagnostic a p-vector; s, k_hat,
// c2 and c2_rate from ABSMC-PID only; sigma, z1 and approach_bound only with one of its
// contact-aware options on).
struct ControlOutput {
  Vec tau, force_command, s, k_hat, c2, c2_rate, damping_d, stiffness_d;
  Vec sigma, z1, approach_bound;
};

// A controller on the controller's model (base.Controller): reset, then one step per control
// period on the measured (q, v, F_e) and the reference (x_d, ẋ_d, ẍ_d), writing `out`.
class Controller {
 public:
  virtual ~Controller() = default;
  virtual void reset() = 0;
  virtual void step(const Vec& q, const Vec& v, const Vec3& measured_force, const double* x_d,
                    const double* xd_dot, const double* xd_ddot) = 0;

  ControlOutput out;
};

// EndEffectorTask.errors: e_x = x − x_d (and log3(R R_dᵀ) for p = 6) and ė_x = ẋ − ẋ_d.
inline void task_errors(const Terms& terms, const double* x_d, const double* xd_dot, Vec& e,
                        Vec& e_dot) {
  const long p = e.size();
  const Eigen::Map<const Vec> xd(x_d, p), vd(xd_dot, p);
  e.head<3>() = terms.x - xd.head<3>();
  if (p == 6) e.tail<3>() = log3(terms.R * exp3(xd.tail<3>()).transpose());
  e_dot = terms.xdot - vd;
}

// EndEffectorTask.measured_force: F_e along the task axes (no moment about the origin, p = 6).
inline void task_force(const Vec3& measured_force, Vec& force) {
  force.head<3>() = measured_force;
  if (force.size() == 6) force.tail<3>().setZero();
}

}  // namespace hi
