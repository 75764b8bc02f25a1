// A controller written in Python, stepped by the closed loop: the loop keeps the plant, the
// integrator, the sensors, contact, the torque limits and the log in C++ and calls the law's
// Python half (experiments/python_law.py's PythonLaw) once per control step, with the GIL
// taken for the call only. That half builds the step's Measurement and Reference from
// read-only views of the log's rows (q_measured, v_measured, the reference and the measured
// force this class writes) and returns the user's controller's output as it is. This class
// takes an output that keeps the contract plainly (plant/contract.py: a ControlOutput of
// float64 NumPy arrays of n, p and the declared lengths, every entry finite) into τ, F_c and
// its diagnostics, which the loop logs; any other output goes to the Python half's verdict(k,
// out), the Python engine's check, which raises its one-line error or returns what it lets
// through. With a handed task it first evaluates the task's terms at the measurement on the
// controller's model (what task.update computes in Python: Robot.evaluate, and
// TaskSpace.update on an end-effector task) into that step's rows of arrays the Python half
// allocates a chunk at a time (rows(k)). An exception of the Python step (a broken contract,
// the user's own, a KeyboardInterrupt) leaves the loop at the step it was in and propagates
// to the caller of advance() as the very Python exception.
#pragma once

#include <nanobind/nanobind.h>

#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "controller.hpp"
#include "taskspace.hpp"

namespace hi {

class PythonLaw : public Controller {
 public:
  // `law`: the Python half, with reset(), step(k), verdict(k, out), diagnostics (name →
  // length), output_type, terms (name → shape; empty without a handed task), rows(k) and
  // chunk; called with the GIL held. `measured_force_log`: steps×3, row-major.
  PythonLaw(nanobind::handle law, long n, long p, double* measured_force_log)
      : reset_(law.attr("reset")), step_(law.attr("step")), verdict_(law.attr("verdict")),
        output_type_(law.attr("output_type")),
        ndarray_(nanobind::module_::import_("numpy").attr("ndarray")), n_(n), p_(p),
        measured_force_log_(measured_force_log) {
    out.tau = Vec::Zero(n);
    out.force_command = Vec::Zero(p);
    const auto declared = nanobind::cast<nanobind::dict>(law.attr("diagnostics"));
    values_.resize(declared.size());  // sized once: out.diagnostics point into it
    std::size_t i = 0;
    for (auto [name, size] : declared) {
      names_.push_back(nanobind::borrow<nanobind::object>(name));
      diagnose(nanobind::cast<std::string>(name), values_[i++], nanobind::cast<long>(size));
    }
    terms_given_ = nanobind::len(nanobind::object(law.attr("terms"))) > 0;
    if (terms_given_) {
      rows_ = law.attr("rows");
      chunk_ = nanobind::cast<long>(law.attr("chunk"));
      if (chunk_ < 1) throw std::invalid_argument("law.chunk must be >= 1");
    }
  }

  PythonLaw(const PythonLaw&) = delete;
  PythonLaw& operator=(const PythonLaw&) = delete;

  ~PythonLaw() override {
    nanobind::gil_scoped_acquire gil;  // the loop may be dropped by a thread without it
    for (nanobind::object* o : {&reset_, &step_, &verdict_, &output_type_, &ndarray_, &rows_,
                                &chunk_rows_})
      o->reset();
    names_.clear();
  }

  // Whether the law is handed its task's terms (Python's `terms` is not empty): then
  // task_terms() must be called before the first step.
  bool terms_given() const { return terms_given_; }

  // Evaluate the task's terms at every measurement on `model` (the loop's controller model),
  // with the task space of `damping` on an end-effector task.
  void task_terms(Arm& model, std::optional<SingularityRobustDamping> damping) {
    model_ = &model;
    terms_.resize(static_cast<int>(model.nv()), static_cast<int>(model.p()));
    if (damping) space_ = std::make_unique<TaskSpace>(model.nv(), p_, *damping);
  }

  void reset() override {
    nanobind::gil_scoped_acquire gil;
    reset_();
    k_ = 0;
  }

  void step(const Vec& q, const Vec& v, const Vec3& measured_force, const double*,
            const double*, const double*) override {
    Eigen::Map<Vec3>(measured_force_log_ + 3 * k_) = measured_force;
    if (model_ != nullptr) {
      if (k_ % chunk_ == 0) {
        nanobind::gil_scoped_acquire gil;
        retarget(rows_(k_));
      }
      evaluate(q, v, k_ % chunk_);
    }
    {
      nanobind::gil_scoped_acquire gil;
      nanobind::object given = step_(k_);
      if (!take(given.ptr(), true)) {
        nanobind::object judged = verdict_(k_, given);
        if (!take(judged.ptr(), false))
          throw std::logic_error("the contract let through an output of step " +
                                 std::to_string(k_) +
                                 " that is not a ControlOutput of float64 arrays");
      }
    }
    ++k_;
  }

 private:
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  // Whether the ControlOutput `o` keeps the contract plainly (every array a NumPy array of
  // its exact type, 1-D, native float64, of its size, and with `finite` every entry finite;
  // the diagnostics a dict of exactly the declared names): then τ, F_c and the diagnostics
  // are taken from it. Anything else is the Python check's to judge.
  bool take(PyObject* o, bool finite) {
    if (Py_TYPE(o) != reinterpret_cast<PyTypeObject*>(output_type_.ptr()) ||
        PyTuple_GET_SIZE(o) != 3 || !take_array(PyTuple_GET_ITEM(o, 0), out.tau, finite) ||
        !take_array(PyTuple_GET_ITEM(o, 1), out.force_command, finite))
      return false;
    PyObject* given = PyTuple_GET_ITEM(o, 2);
    if (!PyDict_CheckExact(given) ||
        PyDict_GET_SIZE(given) != static_cast<Py_ssize_t>(names_.size()))
      return false;
    for (std::size_t i = 0; i < names_.size(); ++i) {
      PyObject* value = PyDict_GetItemWithError(given, names_[i].ptr());  // borrowed
      if (value == nullptr) {
        PyErr_Clear();
        return false;
      }
      if (!take_array(value, values_[i], finite)) return false;
    }
    return true;
  }

  bool take_array(PyObject* a, Vec& to, bool finite) const {
    if (Py_TYPE(a) != reinterpret_cast<PyTypeObject*>(ndarray_.ptr())) return false;
    Py_buffer view;
    if (PyObject_GetBuffer(a, &view, PyBUF_RECORDS_RO) != 0) {
      PyErr_Clear();
      return false;
    }
    const long size = to.size();
    bool ok = view.ndim == 1 && view.shape[0] == size && view.itemsize == 8 &&
              view.format != nullptr && std::strcmp(view.format, "d") == 0;
    const char* at = static_cast<const char*>(view.buf);
    for (long i = 0; ok && i < size; ++i) {
      double x;
      std::memcpy(&x, at + i * view.strides[0], sizeof x);
      ok = !finite || std::isfinite(x);
      to[i] = x;
    }
    PyBuffer_Release(&view);
    return ok;
  }

  // The rows the Python half allocated for the next chunk of steps: name → C-contiguous
  // float64 array of chunk × the term's size, held here until the next chunk.
  void retarget(nanobind::object chunk_rows) {
    const auto given = nanobind::cast<nanobind::dict>(chunk_rows);
    const long n = n_, rows = terms_.J.rows(), p = p_;
    const std::vector<std::pair<const char*, long>> sizes = {
        {"terms.M", n * n}, {"terms.C", n * n},  {"terms.J", rows * n}, {"terms.dJ", rows * n},
        {"terms.G", n},     {"terms.xdot", rows}, {"terms.x", 3},        {"terms.R", 9},
        {"space.J", p * n}, {"space.Jinv_T", p * n}, {"space.M_T", p * p},
        {"space.C_T", p * p}, {"space.G_T", p}, {"space.coupling", p}, {"space.scalars", 2}};
    at_.clear();
    for (const auto& [name, size] : sizes) {
      if (!space_ && name[0] == 's') break;  // the space's rows: an end-effector task only
      if (!given.contains(name))
        throw std::invalid_argument(std::string("rows(k) gave no array '") + name + "'");
      Py_buffer view;
      if (PyObject_GetBuffer(given[name].ptr(), &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT |
                                                           PyBUF_WRITABLE) != 0)
        throw nanobind::python_error();
      const bool ok = view.itemsize == 8 && view.format != nullptr &&
                      std::strcmp(view.format, "d") == 0 && view.ndim >= 1 &&
                      view.shape[0] == chunk_ && view.len == 8 * chunk_ * size;
      double* data = static_cast<double*>(view.buf);
      PyBuffer_Release(&view);  // the array itself is held by chunk_rows_
      if (!ok)
        throw std::invalid_argument(std::string("rows(k)['") + name +
                                    "'] must be a C-contiguous float64 array of " +
                                    std::to_string(chunk_) + " rows of " +
                                    std::to_string(size) + " entries");
      at_.push_back(data);
    }
    chunk_rows_ = std::move(chunk_rows);
  }

  static void write(double* to, const Mat& m) {
    Eigen::Map<RowMajor>(to, m.rows(), m.cols()) = m;
  }

  // The task's terms at (q, v) into row i of the chunk (the order of retarget's sizes).
  void evaluate(const Vec& q, const Vec& v, long i) {
    model_->evaluate(q, v, terms_);
    const long n = n_, rows = terms_.J.rows(), p = p_;
    write(at_[0] + i * n * n, terms_.M);
    write(at_[1] + i * n * n, terms_.C);
    write(at_[2] + i * rows * n, terms_.J);
    write(at_[3] + i * rows * n, terms_.dJ);
    Eigen::Map<Vec>(at_[4] + i * n, n) = terms_.G;
    Eigen::Map<Vec>(at_[5] + i * rows, rows) = terms_.xdot;
    Eigen::Map<Vec3>(at_[6] + i * 3) = terms_.x;
    write(at_[7] + i * 9, terms_.R);
    if (!space_) return;
    TaskSpace& s = *space_;
    s.update(terms_, v);
    write(at_[8] + i * p * n, terms_.J);
    write(at_[9] + i * p * n, s.Jinv_T);
    write(at_[10] + i * p * p, s.M_T);
    write(at_[11] + i * p * p, s.C_T);
    Eigen::Map<Vec>(at_[12] + i * p, p) = s.G_T;
    Eigen::Map<Vec>(at_[13] + i * p, p) = s.coupling;
    at_[14][2 * i] = s.sigma_min;
    at_[14][2 * i + 1] = s.damping;
  }

  nanobind::object reset_, step_, verdict_, output_type_, ndarray_, rows_, chunk_rows_;
  std::vector<nanobind::object> names_;  // the declared diagnostics' names, as Python's str
  std::vector<Vec> values_;              // their values, logged by the loop
  bool terms_given_ = false;
  long chunk_ = 1;
  Arm* model_ = nullptr;
  std::vector<double*> at_;  // this chunk's rows, in retarget's order
  Terms terms_;
  std::unique_ptr<TaskSpace> space_;
  long n_, p_, k_ = 0;
  double* measured_force_log_;
};

}  // namespace hi
