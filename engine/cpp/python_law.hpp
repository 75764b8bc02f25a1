// A controller written in Python, stepped by the closed loop: the loop keeps the plant, the
// integrator, the sensors, contact, the torque limits and the log in C++ and calls the law's
// Python half (experiments/compiled.py's PythonLaw) once per control step, with the GIL taken
// for the call only. That half builds the step's Measurement and Reference from read-only
// views of the log's rows (q_measured, v_measured, the reference and the measured force this
// class writes), steps the user's controller under the contract the Python engine checks
// (plant/contract.py) and writes τ, F_c and the diagnostics into the log's rows of the step;
// this class reads τ and F_c back from there. An exception of the Python step (a broken
// contract, the user's own, a KeyboardInterrupt) leaves the loop at the step it was in and
// propagates to the caller of advance() as the very Python exception.
#pragma once

#include <nanobind/nanobind.h>

#include "controller.hpp"

namespace hi {

class PythonLaw : public Controller {
 public:
  // `law`: an object with reset() and step(k); the log's τ (steps×n), F_c (steps×p) and
  // measured-force (steps×3) arrays, row-major; called with the GIL held.
  PythonLaw(nanobind::handle law, long n, long p, const double* tau_log,
            const double* force_command_log, double* measured_force_log)
      : reset_(law.attr("reset")), step_(law.attr("step")), n_(n), p_(p), tau_log_(tau_log),
        force_command_log_(force_command_log), measured_force_log_(measured_force_log) {
    out.tau = Vec::Zero(n);
    out.force_command = Vec::Zero(p);
  }

  PythonLaw(const PythonLaw&) = delete;
  PythonLaw& operator=(const PythonLaw&) = delete;

  ~PythonLaw() override {
    nanobind::gil_scoped_acquire gil;  // the loop may be dropped by a thread without it
    reset_.reset();
    step_.reset();
  }

  void reset() override {
    nanobind::gil_scoped_acquire gil;
    reset_();
    k_ = 0;
  }

  void step(const Vec&, const Vec&, const Vec3& measured_force, const double*, const double*,
            const double*) override {
    Eigen::Map<Vec3>(measured_force_log_ + 3 * k_) = measured_force;
    {
      nanobind::gil_scoped_acquire gil;
      step_(k_);
    }
    out.tau = Eigen::Map<const Vec>(tau_log_ + k_ * n_, n_);
    out.force_command = Eigen::Map<const Vec>(force_command_log_ + k_ * p_, p_);
    ++k_;
  }

 private:
  nanobind::object reset_, step_;
  long n_, p_, k_ = 0;
  const double *tau_log_, *force_command_log_;
  double* measured_force_log_;
};

}  // namespace hi
