// What every compiled controller shares: its output and named diagnostics of one step, the
// interface the closed loop calls, and the errors of the two kinds of task
// (control/tasks.py: EndEffectorTask, JointTask).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "arm.hpp"

namespace hi {

// A diagnostic: its name (the Python law's, as in its `diagnostics`) and the vector, owned by
// the controller and sized when it is declared, that every step writes.
struct Diagnostic {
  std::string name;
  const Vec* value;
};

// The controller's output of one step: τ (n), the task force F_c (p; τ itself on the joint
// task) and the diagnostics the controller declared. The loop logs each diagnostic into the
// array of its name, and the piece binding returns them by name: a new diagnostic is its
// member and one diagnose() line in its law.
struct ControlOutput {
  Vec tau, force_command;
  std::vector<Diagnostic> diagnostics;
};

// A controller on the controller's model (base.Controller): reset, then one step per control
// period on the measured (q, v, F_e) and the reference (x_d, ẋ_d, ẍ_d), writing `out`.
class Controller {
 public:
  Controller() = default;
  Controller(const Controller&) = delete;  // `out.diagnostics` point into the controller
  Controller& operator=(const Controller&) = delete;
  virtual ~Controller() = default;
  virtual void reset() = 0;
  virtual void step(const Vec& q, const Vec& v, const Vec3& measured_force, const double* x_d,
                    const double* xd_dot, const double* xd_ddot) = 0;

  ControlOutput out;

 protected:
  // Declare the diagnostic `name`: the member `value`, sized here to `size` entries (kept as
  // it is if it has that size already), written by step(); returns it.
  Vec& diagnose(std::string name, Vec& value, long size) {
    value.resize(size);
    out.diagnostics.push_back({std::move(name), &value});
    return value;
  }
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

// JointTask.errors: e = q − q_d and ė = q̇ − q̇_d at the measured (q, q̇).
inline void joint_errors(const Vec& q, const Vec& v, const double* q_d, const double* qd_dot,
                         Vec& e, Vec& e_dot) {
  const long n = e.size();
  e = q - Eigen::Map<const Vec>(q_d, n);
  e_dot = v - Eigen::Map<const Vec>(qd_dot, n);
}

// EndEffectorTask.measured_force: F_e along the task axes (no moment about the origin, p = 6).
inline void task_force(const Vec3& measured_force, Vec& force) {
  force.head<3>() = measured_force;
  if (force.size() == 6) force.tail<3>().setZero();
}

}  // namespace hi
