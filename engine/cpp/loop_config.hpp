// What the binding units share: the configuration of a loop by name (LoopConfig, bound in
// module.cpp, with the controller's parameter tree converted from Python there), the
// controller's gains read from it (controller_gains, once, for the closed loop and for the
// law's piece binding alike) and the piece bindings (pieces.cpp).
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
#include "parameters.hpp"
#include "python_law.hpp"

namespace hi {

using Array = nanobind::ndarray<nanobind::device::cpu>;

constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

// The configuration of one closed loop, field by field by name (experiments/compiled.py fills
// it): what were 25 positional arguments, of which two neighbours of one type could be swapped
// silently. A field left unset keeps a value the checks refuse, but for the options whose
// default is off (torque_limit, boxes) and the default integrator (rk4). The controller's
// gains and options are not fields of it: they are its parameter tree (parameters.hpp), read
// by name by the law's gains struct, so that an option of a law is no field here.
struct LoopConfig {
  std::string plant, model;  // Model.saveToString() of the plant and of the controller's model
  int frame = -1;            // the end-effector frame's index
  int p = 0, nq = 0, n = 0;  // task dimension, joint positions, joint velocities
  bool joint_task = false;   // the joint task (p = n = nq); else an end-effector task
  std::string controller;    // the controller's tag (its parameter class's, e.g. "absmc-pid")
  Parameters parameters;     // its parameters (experiments/compiled.py's parameters())
  // or a law written in Python (python_law.hpp), without a tag: its Python half
  // (experiments/python_law.py's PythonLaw)
  nanobind::object law = nanobind::none();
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
};

// The gains and options of the configuration's controller (ABSMC-PID, an impedance baseline
// or a joint-space baseline), read from its parameter tree by its gains struct (each gain
// broadcast to p entries, the posture gains to n), checked against p, n, nq and the task: a
// wrong size, a parameter the law does not read, an unknown controller or a law on a task it
// does not work on is a std::invalid_argument naming it.
ControllerGains controller_gains(const LoopConfig& c);

// The task of `c` against its sizes: p = 3 or 6 on an end-effector task with a finite damping,
// p = n = nq on the joint task; a std::invalid_argument naming the bad field.
void check_task(const LoopConfig& c);

// TaskSpace, ContactModel, Sensors and one Controller step bound on their own
// (tests/test_engine_pieces.py holds each against its Python counterpart).
void bind_pieces(nanobind::module_& m);

}  // namespace hi
