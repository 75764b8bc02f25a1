// A controller written in Python, stepped by the closed loop: the loop keeps the plant, the
// integrator, the sensors, contact, the torque limits and the log in C++ and calls the law's
// Python half (experiments/python_law.py's PythonLaw) once per control step, with the GIL
// taken for the call only. That half builds the step's Measurement and Reference from
// read-only views of the log's rows (q_measured, v_measured, measured_force, which the loop
// writes before the step, and the reference) and returns the user's controller's output as
// it is. This class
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
  // chunk; called with the GIL held. `model`: the controller's model, whose task terms the
  // law is handed (null without a handed task), with the task space of `damping` on an
  // end-effector task.
  PythonLaw(nanobind::handle law, long n, long p, Arm* model,
            std::optional<SingularityRobustDamping> damping)
      : reset_(law.attr("reset")), step_(law.attr("step")), verdict_(law.attr("verdict")),
        output_type_(law.attr("output_type")),
        ndarray_(nanobind::module_::import_("numpy").attr("ndarray")), n_(n), p_(p),
        model_(model) {
    out.tau = Vec::Zero(n);
    out.force_command = Vec::Zero(p);
    const auto declared = nanobind::cast<nanobind::dict>(law.attr("diagnostics"));
    values_.resize(declared.size());  // sized once: out.diagnostics point into it
    std::size_t i = 0;
    for (auto [name, size] : declared) {
      names_.push_back(nanobind::borrow<nanobind::object>(name));
      diagnose(nanobind::cast<std::string>(name), values_[i++], nanobind::cast<long>(size));
    }
    if (model_ == nullptr) return;
    rows_ = law.attr("rows");
    chunk_ = nanobind::cast<long>(law.attr("chunk"));
    if (chunk_ < 1) throw std::invalid_argument("law.chunk must be >= 1");
    terms_.resize(static_cast<int>(model_->nv()), static_cast<int>(model_->p()));
    if (damping) space_ = std::make_unique<TaskSpace>(model_->nv(), p_, *damping);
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

  void reset() override {
    nanobind::gil_scoped_acquire gil;
    reset_();
    k_ = 0;
  }

  void step(const Vec& q, const Vec& v, const Vec3&, const double*, const double*,
            const double*) override {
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
  // Where a chunk's rows of each term start (row-major, chunk × the term's size), in
  // Python's names; the space's rows on an end-effector task only, μ_N's on a redundant one.
  struct Rows {
    double *M, *C, *J, *dJ, *G, *xdot, *x, *R;
    double *space_J = nullptr, *Jinv_T = nullptr, *M_T = nullptr, *C_T = nullptr,
           *G_T = nullptr, *coupling = nullptr, *scalars = nullptr;
  };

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

  // A native float64 buffer: NumPy's format "d", or "=d" for an array that is not aligned.
  static bool native_double(const Py_buffer& view) {
    return view.itemsize == 8 && view.format != nullptr &&
           (std::strcmp(view.format, "d") == 0 || std::strcmp(view.format, "=d") == 0);
  }

  bool take_array(PyObject* a, Vec& to, bool finite) const {
    if (Py_TYPE(a) != reinterpret_cast<PyTypeObject*>(ndarray_.ptr())) return false;
    Py_buffer view;
    if (PyObject_GetBuffer(a, &view, PyBUF_RECORDS_RO) != 0) {
      PyErr_Clear();
      return false;
    }
    const long size = to.size();
    bool ok = view.ndim == 1 && view.shape[0] == size && native_double(view);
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

  // Row 0 of `name` in the chunk the Python half allocated: a C-contiguous float64 array of
  // chunk × `size` entries (the chunk's dict holds it).
  double* chunk_row(const nanobind::dict& given, const char* name, long size) const {
    if (!given.contains(name))
      throw std::invalid_argument(std::string("rows(k) gave no array '") + name + "'");
    Py_buffer view;
    if (PyObject_GetBuffer(given[name].ptr(), &view,
                           PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) != 0)
      throw nanobind::python_error();
    const bool ok = native_double(view) && view.ndim >= 1 && view.shape[0] == chunk_ &&
                    view.len == 8 * chunk_ * size;
    double* data = static_cast<double*>(view.buf);
    PyBuffer_Release(&view);
    if (!ok)
      throw std::invalid_argument(std::string("rows(k)['") + name +
                                  "'] must be a C-contiguous float64 array of " +
                                  std::to_string(chunk_) + " rows of " + std::to_string(size) +
                                  " entries");
    return data;
  }

  // The rows the Python half allocated for the next chunk of steps, held here until the next.
  void retarget(nanobind::object chunk_rows) {
    const auto given = nanobind::cast<nanobind::dict>(chunk_rows);
    const long n = n_, rows = terms_.J.rows(), p = p_;
    at_ = Rows{chunk_row(given, "terms.M", n * n),     chunk_row(given, "terms.C", n * n),
               chunk_row(given, "terms.J", rows * n),  chunk_row(given, "terms.dJ", rows * n),
               chunk_row(given, "terms.G", n),         chunk_row(given, "terms.xdot", rows),
               chunk_row(given, "terms.x", 3),         chunk_row(given, "terms.R", 9)};
    if (space_) {
      at_.space_J = chunk_row(given, "space.J", p * n);
      at_.Jinv_T = chunk_row(given, "space.Jinv_T", p * n);
      at_.M_T = chunk_row(given, "space.M_T", p * p);
      at_.C_T = chunk_row(given, "space.C_T", p * p);
      at_.G_T = chunk_row(given, "space.G_T", p);
      at_.scalars = chunk_row(given, "space.scalars", 2);
      if (space_->redundant) at_.coupling = chunk_row(given, "space.coupling", p);
    }
    chunk_rows_ = std::move(chunk_rows);
  }

  template <typename Matrix>
  static void write(double* to, const Eigen::MatrixBase<Matrix>& m) {
    Eigen::Map<Eigen::Matrix<double, Matrix::RowsAtCompileTime, Matrix::ColsAtCompileTime,
                              Eigen::RowMajor>>(to, m.rows(), m.cols()) = m;
  }

  // The task's terms at (q, v) into row i of the chunk.
  void evaluate(const Vec& q, const Vec& v, long i) {
    model_->evaluate(q, v, terms_);
    const long n = n_, rows = terms_.J.rows(), p = p_;
    write(at_.M + i * n * n, terms_.M);
    write(at_.C + i * n * n, terms_.C);
    write(at_.J + i * rows * n, terms_.J);
    write(at_.dJ + i * rows * n, terms_.dJ);
    Eigen::Map<Vec>(at_.G + i * n, n) = terms_.G;
    Eigen::Map<Vec>(at_.xdot + i * rows, rows) = terms_.xdot;
    Eigen::Map<Vec3>(at_.x + i * 3) = terms_.x;
    write(at_.R + i * 9, terms_.R);
    if (!space_) return;
    TaskSpace& s = *space_;
    s.update(terms_, v);
    write(at_.space_J + i * p * n, terms_.J);
    write(at_.Jinv_T + i * p * n, s.Jinv_T);
    write(at_.M_T + i * p * p, s.M_T);
    write(at_.C_T + i * p * p, s.C_T);
    Eigen::Map<Vec>(at_.G_T + i * p, p) = s.G_T;
    if (at_.coupling != nullptr) Eigen::Map<Vec>(at_.coupling + i * p, p) = s.coupling;
    at_.scalars[2 * i] = s.sigma_min;
    at_.scalars[2 * i + 1] = s.damping;
  }

  nanobind::object reset_, step_, verdict_, output_type_, ndarray_, rows_, chunk_rows_;
  std::vector<nanobind::object> names_;  // the declared diagnostics' names, as Python's str
  std::vector<Vec> values_;              // their values, logged by the loop
  long n_, p_, k_ = 0, chunk_ = 1;
  Arm* model_;  // null: no handed task
  Rows at_{};   // this chunk's rows
  Terms terms_;
  std::unique_ptr<TaskSpace> space_;
};

}  // namespace hi
