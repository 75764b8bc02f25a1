// The engine's pieces bound on their own, as crocoddyl binds its C++ models next to the
// Python ones: the task space (taskspace.hpp), the contact model (contact.hpp), the sensors
// (sensors.hpp) and one step of any compiled controller (absmc_pid.hpp, impedance_laws.hpp,
// joint_laws.hpp), each the very class the closed loop runs. tests/test_engine_pieces.py holds
// each against its Python counterpart on random states (control/taskspace.py,
// plant/contact.py, plant/sensors.py with model/filters.py, control/absmc_pid.py,
// control/baselines/). Every size is checked before a piece reads or writes, so that no call
// from Python can make it read outside an array. Only the small headers are included here
// (Pinocchio stays behind arm.hpp), so this unit compiles in seconds.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/map.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "arm.hpp"
#include "loop_config.hpp"
#include "closed_loop.hpp"
#include "contact.hpp"
#include "sensors.hpp"
#include "taskspace.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

std::string shape(long rows, long cols) {
  return "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
}

void require_vector(const hi::Vec& value, long size, const char* name) {
  require(value.size() == size, std::string(name) + " must have " + std::to_string(size) +
                                    " entries, got " + std::to_string(value.size()));
}

void require_matrix(const hi::Mat& value, long rows, long cols, const char* name) {
  require(value.rows() == rows && value.cols() == cols,
          std::string(name) + " must be " + shape(rows, cols) + ", got " +
              shape(value.rows(), value.cols()));
}

// hi::TaskSpace on given terms (M, C, G, J, J̇ and the joint velocity v; ẋ = J v).
struct PyTaskSpace {
  int n, p;
  hi::Terms terms;
  hi::TaskSpace space;

  PyTaskSpace(int n_, int p_, double threshold, double max_damping)
      : n(n_), p(p_), space(checked(n_, p_), p_, {threshold, max_damping}) {}

  static int checked(int n, int p) {
    require(p >= 1 && p <= n, "a task space needs 1 <= p <= n");
    return n;
  }

  void update(const hi::Mat& M, const hi::Mat& C, const hi::Vec& G, const hi::Mat& J,
              const hi::Mat& dJ, const hi::Vec& v) {
    require_matrix(M, n, n, "M");
    require_matrix(C, n, n, "C");
    require_vector(G, n, "G");
    require_matrix(J, p, n, "J");
    require_matrix(dJ, p, n, "dJ");
    require_vector(v, n, "v");
    terms.M = M, terms.C = C, terms.G = G, terms.J = J, terms.dJ = dJ;
    terms.xdot = J * v;
    space.update(terms, v);
  }

  hi::Vec null_space_torque(const hi::Vec& tau0) const {
    require(space.redundant, "the null-space projection is the redundant task's (n > p)");
    require_vector(tau0, n, "tau0");
    hi::Vec out = tau0;
    space.project_null_space(out);
    return out;
  }
};

// hi::ContactModel over boxes (center, half extents, stiffness, damping).
struct PyContact {
  hi::ContactModel model;

  static std::vector<hi::Box> boxes(const std::vector<std::array<double, 8>>& given) {
    std::vector<hi::Box> out;
    for (const auto& b : given) out.push_back({b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]});
    return out;
  }

  explicit PyContact(const std::vector<std::array<double, 8>>& given) : model(boxes(given)) {}

  nb::tuple force(const hi::Vec3& x, const hi::Vec3& xdot) {
    hi::Vec3 out;
    model.force(x, xdot, out);
    const std::vector<int> faces(model.faces.begin(), model.faces.end());
    return nb::make_tuple(out, faces);
  }
};

// hi::Sensors on the controller's model, with the noise samples held here.
struct PySensors {
  std::unique_ptr<hi::Arm> arm;
  RowMat position_noise, force_noise;
  bool has_position_noise, has_force_noise;
  std::unique_ptr<hi::Sensors> sensors;

  PySensors(const std::string& model, int frame, int p, double time_constant, double period,
            std::optional<RowMat> position, std::optional<RowMat> force)
      : arm(std::make_unique<hi::Arm>(model, frame, p)),
        has_position_noise(position.has_value()), has_force_noise(force.has_value()) {
    require(time_constant > 0.0 && period > 0.0, "time_constant and period must be > 0");
    if (position) {
      require(position->cols() == arm->nv() && position->rows() >= 1,
              "position_noise must have nv = " + std::to_string(arm->nv()) +
                  " columns and at least one row");
      position_noise = std::move(*position);
    }
    if (force) {
      require(force->cols() == 3, "force_noise must have 3 columns");
      force_noise = std::move(*force);
    }
    sensors = std::make_unique<hi::Sensors>(
        *arm, time_constant, period, has_position_noise ? position_noise.data() : nullptr,
        has_force_noise ? force_noise.data() : nullptr);
  }

  void reset(const hi::Vec& q0) {
    require_vector(q0, arm->nq(), "q0");
    sensors->reset(q0);
  }

  void measure(int k, const hi::Vec& q, const hi::Vec3& force) {
    require(k >= 0, "k must be >= 0");
    require(!has_position_noise || k + 1 < position_noise.rows(),
            "position_noise has no row for step " + std::to_string(k));
    require(!has_force_noise || k < force_noise.rows(),
            "force_noise has no row for step " + std::to_string(k));
    require_vector(q, arm->nq(), "q");
    sensors->measure(k, q, force);
  }
};

// One controller on the controller's model (ABSMC-PID, an impedance or a joint-space
// baseline), built as the closed loop builds it.
struct PyController {
  std::unique_ptr<hi::Arm> arm;
  std::unique_ptr<hi::Controller> law;
  int p;

  // The law of `config` (its model, frame, sizes, task, controller and parameters, damping and
  // control_dt; the rest of a loop's configuration is not read).
  explicit PyController(const hi::LoopConfig& c) : p(c.p) {
    hi::check_task(c);
    require(std::isfinite(c.control_dt) && c.control_dt > 0.0,
            "control_dt must be finite and > 0");
    hi::ControllerGains gains = hi::controller_gains(c);
    arm = std::make_unique<hi::Arm>(c.model, c.frame, hi::arm_rows(hi::on_joint_task(gains), p));
    require(arm->nq() == c.nq && arm->nv() == c.n,
            "the model has nq = " + std::to_string(arm->nq()) + " and nv = " +
                std::to_string(arm->nv()) + ", not the nq and n given");
    law = hi::make_controller(*arm, std::move(gains),
                              hi::SingularityRobustDamping{c.damping[0], c.damping[1]},
                              c.control_dt);
  }

  nb::dict step(const hi::Vec& q, const hi::Vec& v, const hi::Vec3& force, const hi::Vec& x_d,
                const hi::Vec& xd_dot, const hi::Vec& xd_ddot) {
    require_vector(q, arm->nq(), "q");
    require_vector(v, arm->nv(), "v");
    require_vector(x_d, p, "x_d");
    require_vector(xd_dot, p, "xd_dot");
    require_vector(xd_ddot, p, "xd_ddot");
    law->step(q, v, force, x_d.data(), xd_dot.data(), xd_ddot.data());
    const hi::ControlOutput& o = law->out;
    nb::dict out;
    out["tau"] = o.tau;
    out["force_command"] = o.force_command;
    for (const hi::Diagnostic& d : o.diagnostics) out[d.name.c_str()] = *d.value;
    return out;
  }
};

}  // namespace

namespace hi {

void bind_pieces(nb::module_& m) {
  nb::class_<PyTaskSpace>(m, "TaskSpace",
                          "taskspace.hpp's TaskSpace on given terms (control/taskspace.py)")
      .def(nb::init<int, int, double, double>(), "n"_a, "p"_a, "threshold"_a, "max_damping"_a)
      .def("update", &PyTaskSpace::update, "M"_a, "C"_a, "G"_a, "J"_a, "dJ"_a, "v"_a,
           "J⁻ᵀ (J̄ᵀ), M_T, C_T, G_T and μ_N at the state the terms describe (ẋ = J v).")
      .def("null_space_torque", &PyTaskSpace::null_space_torque, "tau0"_a,
           "Nᵀ τ_0 = (I − Jᵀ J̄ᵀ) τ_0, N·m (a redundant task only).")
      .def_prop_ro("redundant", [](const PyTaskSpace& s) { return s.space.redundant; })
      .def_prop_ro("J", [](const PyTaskSpace& s) -> Mat { return s.space.J; })
      .def_prop_ro("Jinv_T", [](const PyTaskSpace& s) -> Mat { return s.space.Jinv_T; })
      .def_prop_ro("M_T", [](const PyTaskSpace& s) -> Mat { return s.space.M_T; })
      .def_prop_ro("C_T", [](const PyTaskSpace& s) -> Mat { return s.space.C_T; })
      .def_prop_ro("G_T", [](const PyTaskSpace& s) -> Vec { return s.space.G_T; })
      .def_prop_ro("coupling", [](const PyTaskSpace& s) -> Vec { return s.space.coupling; })
      .def_prop_ro("damping", [](const PyTaskSpace& s) { return s.space.damping; })
      .def_prop_ro("sigma_min", [](const PyTaskSpace& s) { return s.space.sigma_min; });

  nb::class_<PyContact>(m, "ContactModel", "contact.hpp's ContactModel (plant/contact.py)")
      .def(nb::init<const std::vector<std::array<double, 8>>&>(), "boxes"_a)
      .def("force", &PyContact::force, "x"_a, "xdot"_a,
           "(F_e in N, the contact face per box or -1) at the point x (m) moving at ẋ (m/s).");

  nb::class_<PySensors>(m, "Sensors",
                        "sensors.hpp's Sensors (plant/sensors.py, model/filters.py) on the "
                        "controller's model, with the noise samples given")
      .def(nb::init<const std::string&, int, int, double, double, std::optional<RowMat>,
                    std::optional<RowMat>>(),
           "model"_a, "frame"_a, "p"_a, "time_constant"_a, "period"_a,
           "position_noise"_a.none(), "force_noise"_a.none())
      .def("reset", &PySensors::reset, "q0"_a)
      .def("measure", &PySensors::measure, "k"_a, "q"_a, "force"_a)
      .def_prop_ro("q", [](const PySensors& s) -> Vec { return s.sensors->q; })
      .def_prop_ro("v", [](const PySensors& s) -> Vec { return s.sensors->v; })
      .def_prop_ro("force", [](const PySensors& s) -> Vec3 { return s.sensors->force; });

  nb::class_<PyController>(m, "Controller",
                           "A compiled controller (absmc_pid.hpp, impedance_laws.hpp, "
                           "joint_laws.hpp; control/) on the controller's model, from a "
                           "LoopConfig as the closed loop builds it")
      .def(nb::init<const LoopConfig&>(), "config"_a)
      .def("reset", [](PyController& self) { self.law->reset(); })
      .def("step", &PyController::step, "q"_a, "v"_a, "force"_a, "x_d"_a, "xd_dot"_a,
           "xd_ddot"_a,
           "One control step; τ, F_c and every diagnostic the law declares, by name (its "
           "states then advance over the control period).");
}

}  // namespace hi
