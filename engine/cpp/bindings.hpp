// What the binding units share: the configuration of a loop by name (LoopConfig, bound in
// module.cpp), the controller's gains read from it (controller_gains, once, for the closed
// loop and for the law's piece binding alike) and the piece bindings (pieces.cpp).
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <array>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absmc_pid.hpp"
#include "closed_loop.hpp"
#include "contact_aware.hpp"

namespace hi {

using Array = nanobind::ndarray<nanobind::device::cpu>;

constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

// The configuration of one closed loop, field by field by name (experiments/compiled.py fills
// it): what were 25 positional arguments, of which two neighbours of one type could be swapped
// silently. A field left unset keeps a value the checks refuse, but for the options whose
// default is the law's own (exact_c2_rate, inertia_estimate, posture, torque_limit, boxes,
// contact_aware: all off) and the default integrator (rk4).
struct LoopConfig {
  std::string plant, model;  // Model.saveToString() of the plant and of the controller's model
  int frame = -1;            // the end-effector frame's index
  int p = 0, nq = 0, n = 0;  // task dimension, joint positions, joint velocities
  bool joint_task = false;   // the joint task (p = n = nq); else an end-effector task
  std::map<std::string, Vec> gains;     // experiments/compiled.py's _controller gains
  bool exact_c2_rate = false;
  std::optional<Mat> inertia_estimate;  // M̂_T (p×p, kg), or the model's M_T
  std::optional<Vec> posture;           // q_0 (nq, rad), or the first measured q
  std::array<double, 2> damping{kUnset, kUnset};  // (threshold m/rad, max_damping m²); an
                                                  // end-effector task's only
  std::vector<std::array<double, 8>> boxes;       // (center, half extents, K, D) per box
  double time_constant = kUnset;                  // T_f, s
  std::map<std::string, Array> arrays;            // the log and the noise
  std::optional<Vec> torque_limit;                // N·m, or ideal actuators
  int steps = -1, substeps = 0;
  double physics_dt = kUnset, control_dt = kUnset;  // s
  bool rk4 = true;                                  // else semi-implicit Euler
  double max_joint_speed = kUnset;                  // rad/s
  Vec q0, v0;                                       // rad, rad/s
  ContactAware contact_aware;  // ABSMC-PID's contact-aware options (each empty = off)
  std::string controller;      // a name of experiments/compiled.py's CONTROLLERS
};

// The gains and options of the configuration's controller (ABSMC-PID, an impedance baseline
// or a joint-space baseline; the gains p-vectors by name, the posture gains n-vectors, a time
// constant a 1-vector), checked against p, n, nq and the task: a wrong size, an unknown
// controller, a law on a task it does not work on or a contact-aware option on a baseline is a
// std::invalid_argument naming it.
ControllerGains controller_gains(const LoopConfig& c);

// The task of `c` against its sizes: p = 3 or 6 on an end-effector task with a finite damping,
// p = n = nq on the joint task; a std::invalid_argument naming the bad field.
void check_task(const LoopConfig& c);

// TaskSpace, ContactModel, Sensors and one Controller step bound on their own
// (tests/test_engine_pieces.py holds each against its Python counterpart).
void bind_pieces(nanobind::module_& m);

}  // namespace hi
