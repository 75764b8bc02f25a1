// A controller written in Python, stepped by the closed loop: the loop keeps the plant, the
// integrator, the sensors, contact, the torque limits and the log in C++ and calls the law's
// Python half (experiments/compiled.py's PythonLaw) once per control step, with the GIL taken
// for the call only. That half builds the step's Measurement and Reference from read-only
// views of the log's rows (q_measured, v_measured, the reference and the measured force this
// class writes), steps the user's controller under the contract the Python engine checks
// (plant/contract.py) and writes τ, F_c and the diagnostics into the log's rows of the step;
// this class reads τ and F_c back from there. With TaskTerms, it first evaluates the task's
// terms at the measurement on the controller's model (what task.update computes in Python:
// Robot.evaluate, and TaskSpace.update on an end-effector task) into arrays the Python half
// hands to the law's task. An exception of the Python step (a broken contract, the user's
// own, a KeyboardInterrupt) leaves the loop at the step it was in and propagates to the
// caller of advance() as the very Python exception.
#pragma once

#include <nanobind/nanobind.h>

#include <memory>
#include <optional>

#include "controller.hpp"
#include "taskspace.hpp"

namespace hi {

// Where the task's terms at the measurement are written (row-major, owned by Python): the
// joint-space terms of Robot.evaluate (M, C: n×n; J, J̇: rows×n; G: n; ẋ: rows; x: 3; R: 3×3)
// and, on an end-effector task, TaskSpace's (J⁻ᵀ: p×n; M_T, C_T: p×p; G_T, μ_N: p;
// σ_min and λ).
struct TermsOut {
  double *M, *C, *J, *dJ, *G, *xdot, *x, *R;
  double *Jinv_T = nullptr, *M_T = nullptr, *C_T = nullptr, *G_T = nullptr,
         *coupling = nullptr, *scalars = nullptr;  // scalars: (σ_min m/rad, λ m²)
};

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

  // Evaluate the task's terms at every measurement on `model` (the loop's controller model,
  // of `rows` Jacobian rows), with the task space of `damping` on an end-effector task.
  void task_terms(Arm& model, TermsOut where, std::optional<SingularityRobustDamping> damping) {
    model_ = &model;
    where_ = where;
    terms_.resize(static_cast<int>(model.nv()), static_cast<int>(model.p()));
    if (damping) space_ = std::make_unique<TaskSpace>(model.nv(), p_, *damping);
  }

  void step(const Vec& q, const Vec& v, const Vec3& measured_force, const double*,
            const double*, const double*) override {
    Eigen::Map<Vec3>(measured_force_log_ + 3 * k_) = measured_force;
    if (model_ != nullptr) evaluate(q, v);
    {
      nanobind::gil_scoped_acquire gil;
      step_(k_);
    }
    out.tau = Eigen::Map<const Vec>(tau_log_ + k_ * n_, n_);
    out.force_command = Eigen::Map<const Vec>(force_command_log_ + k_ * p_, p_);
    ++k_;
  }

 private:
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  static void write(double* to, const Mat& m) {
    Eigen::Map<RowMajor>(to, m.rows(), m.cols()) = m;
  }

  void evaluate(const Vec& q, const Vec& v) {
    model_->evaluate(q, v, terms_);
    const TermsOut& w = where_;
    write(w.M, terms_.M);
    write(w.C, terms_.C);
    write(w.J, terms_.J);
    write(w.dJ, terms_.dJ);
    Eigen::Map<Vec>(w.G, terms_.G.size()) = terms_.G;
    Eigen::Map<Vec>(w.xdot, terms_.xdot.size()) = terms_.xdot;
    Eigen::Map<Vec3>(w.x) = terms_.x;
    write(w.R, terms_.R);
    if (!space_) return;
    TaskSpace& s = *space_;
    s.update(terms_, v);
    write(w.Jinv_T, s.Jinv_T);
    write(w.M_T, s.M_T);
    write(w.C_T, s.C_T);
    Eigen::Map<Vec>(w.G_T, p_) = s.G_T;
    Eigen::Map<Vec>(w.coupling, p_) = s.coupling;
    w.scalars[0] = s.sigma_min;
    w.scalars[1] = s.damping;
  }

  nanobind::object reset_, step_;
  Arm* model_ = nullptr;
  TermsOut where_{};
  Terms terms_;
  std::unique_ptr<TaskSpace> space_;
  long n_, p_, k_ = 0;
  const double *tau_log_, *force_command_log_;
  double* measured_force_log_;
};

}  // namespace hi
