// The closed loop of plant/simulation.py: per control step, the contact force at the true
// state, the sensors, the controller, the log, then the plant integrated over the control period
// (RK4 or semi-implicit Euler, (3.44) by ABA) with the contact re-evaluated at every stage.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "absmc_pid.hpp"
#include "arm.hpp"
#include "contact.hpp"
#include "controller.hpp"
#include "impedance_laws.hpp"
#include "joint_laws.hpp"
#include "sensors.hpp"

namespace hi {

// Where the loop writes the series every run logs (row-major arrays of `steps` rows, owned by
// the caller) and what it reads (the reference, p per row, sampled at the control instants).
struct Log {
  double *q, *v, *q_measured, *v_measured, *tau, *tau_applied, *x, *force, *force_command;
  std::int8_t* contact_face;
  const double *ref_x, *ref_v, *ref_a;
  double* measured_force = nullptr;  // steps×3, the sensed F_e (a law written in Python's)
};

// The array of `steps` rows of `size` columns that the diagnostic `name` is logged into, looked
// up (and checked) once, when the loop is built.
using DiagnosticLog = std::function<double*(const std::string& name, long size)>;

struct Stepping {
  int steps;                // control steps
  int substeps;             // physics steps per control step
  double physics_dt;        // s
  double control_dt;        // s
  bool rk4;                 // else semi-implicit Euler
  double max_joint_speed;   // rad/s
  Vec torque_limit;         // N·m (inf: unlimited), or empty for ideal actuators
};

struct SensorModel {
  double time_constant;           // T_f, s
  const double* position_noise;   // (steps + 1)×n or null
  const double* force_noise;      // steps×3 or null
};

// The controller of a scenario: ABSMC-PID, an impedance baseline or a joint-space baseline.
using ControllerGains = std::variant<ABSMCPIDGains, ImpedanceLawGains, ComputedTorqueGains,
                                     YangGains, IADSCGains>;

// Whether the controller works on the joint task (the joint-space baselines, and ABSMC-PID
// with joint_task).
bool on_joint_task(const ControllerGains& gains);

// The rows of the end-effector terms the controller's Arms evaluate: the task's p, or 3 on the
// joint task (p = n), as Python's JointTask keeps RobotTerms.zeros(n, 3).
int arm_rows(bool joint_task, int p);

// The controller `gains` describe on the controller's `model`, stepped every `dt` seconds.
std::unique_ptr<Controller> make_controller(Arm& model, ControllerGains gains,
                                            SingularityRobustDamping damping, double dt);

// What builds the loop's controller on the loop's own controller model (a shipped law by
// make_controller, or a law written in Python: python_law.hpp).
using ControllerFactory = std::function<std::unique_ptr<Controller>(Arm& model)>;

class ClosedLoop {
 public:
  // `p`: the task dimension (n on the joint task); `rows`: the rows of the end-effector terms
  // the controller's model evaluates (arm_rows); every diagnostic the controller `make`
  // builds declares is logged into the array `diagnostic_log` gives for it.
  ClosedLoop(const std::string& plant_text, const std::string& model_text, int frame, int p,
             int rows, const ControllerFactory& make, std::vector<Box> boxes,
             SensorModel sensors, Stepping stepping, Log log,
             const DiagnosticLog& diagnostic_log, const Vec& q0, const Vec& v0);

  // Run the control steps up to (not including) `until`. Returns false if the run diverged
  // (a non-finite state, or |q̇| above the bound) in the last step taken.
  bool advance(int until);

  int done = 0;        // control steps taken
  double speed = 0.0;  // max |q̇| after the last step, rad/s (NaN if non-finite)

 private:
  void acceleration(const Vec& q, const Vec& v, Vec& a);  // q̈ under τ and F_e at (q, v)
  void integrate_rk4(const Vec& a1);
  void integrate_euler(const Vec& a1);

  Arm plant_, model_;
  ContactModel contact_;
  Sensors sensors_;
  std::unique_ptr<Controller> controller_;
  Stepping st_;
  Log log_;
  std::vector<std::pair<double*, const Vec*>> diagnostics_;  // (its array, the controller's)
  int n_, nq_, p_;
  Vec q_, v_, tau_;
  Vec3 x_, xdot_, F_;
  Mat J3_;
  Vec tau_c_, a1_, a2_, a3_, a4_, v2_, v3_, v4_, qs_, dq_, q_next_;
};

}  // namespace hi
