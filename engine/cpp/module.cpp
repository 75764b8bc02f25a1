// Python bindings (nanobind): the closed loop writing into NumPy arrays that Python allocated,
// and the C++ floor of the Pinocchio calls of one step. Marshalling and every check of a
// scenario live in hybrid_impedance/experiments/compiled.py; this file checks every argument
// against the models it loads (their joint counts and names, the sizes of the vectors, gains
// and arrays, the time stepping), so that no call from Python can make the loop read or write
// outside an array: a wrong argument is a ValueError naming it. `advance` holds the loop's mutex
// (with the GIL released), so two threads advancing one loop take turns.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/map.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "loop_config.hpp"
#include "closed_loop.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using Array = nb::ndarray<nb::device::cpu>;

// The arrays a loop is given, with the names rows() took from them: every array given must be
// one the loop reads or writes, so that a series the engine does not know is refused instead
// of staying at zero, and the loop reports the series it writes (`ClosedLoop.writes`).
struct Arrays : std::map<std::string, Array> {
  Arrays(std::map<std::string, Array>&& given) : std::map<std::string, Array>(std::move(given)) {}
  mutable std::set<std::string> taken;
};

// What the loop reads (the reference, the sensor noise); every other array it takes it writes.
const std::set<std::string> kReads = {"ref_x", "ref_v", "ref_a", "position_noise",
                                      "force_noise"};

// A C-contiguous (rows × cols) array of T, checked before the loop ever writes into it.
template <typename T>
T* rows(const Arrays& arrays, const std::string& name, std::size_t n_rows,
        std::size_t n_cols) {
  const auto found = arrays.find(name);
  if (found == arrays.end()) throw std::invalid_argument("no array '" + name + "'");
  arrays.taken.insert(name);
  const Array& a = found->second;
  const bool ok = a.dtype() == nb::dtype<T>() && a.ndim() == 2 && a.shape(0) == n_rows &&
                  a.shape(1) == n_cols && (n_rows < 2 || a.stride(0) == (int64_t)n_cols) &&
                  (n_cols < 2 || a.stride(1) == 1);
  if (!ok)
    throw std::invalid_argument("array '" + name + "' must be C-contiguous, of shape (" +
                                std::to_string(n_rows) + ", " + std::to_string(n_cols) +
                                ") and of the log's dtype");
  return static_cast<T*>(a.data());
}

std::string size_text(long value) { return std::to_string(value); }

std::string names_text(const std::vector<std::string>& names) {
  std::string out = "[";
  for (std::size_t i = 0; i < names.size(); ++i) out += (i ? ", " : "") + names[i];
  return out + "]";
}

void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

bool positive(double value) { return std::isfinite(value) && value > 0.0; }

// The models against the sizes given: the plant and the controller's model must be the same
// arm (same joints, in the same order; the plant may carry a payload), of nq positions and n
// velocities.
void check_models(const std::string& plant, const std::string& model, int frame, int nq,
                  int n) {
  const hi::Arm plant_arm(plant, frame, 3), model_arm(model, frame, 3);
  for (const auto* arm : {&plant_arm, &model_arm}) {
    const char* which = arm == &plant_arm ? "the plant model" : "the controller's model";
    require(arm->nq() == nq && arm->nv() == n,
            std::string(which) + " has nq = " + size_text(arm->nq()) + " and nv = " +
                size_text(arm->nv()) + ", but nq = " + size_text(nq) + " and n = " +
                size_text(n) + " were given");
  }
  require(plant_arm.joint_names() == model_arm.joint_names(),
          "the plant model and the controller's model are different arms: joints " +
              names_text(plant_arm.joint_names()) + " and " +
              names_text(model_arm.joint_names()));
}

// The time stepping, the sensors' filter and the boxes.
void check_stepping(int steps, int substeps, double physics_dt, double control_dt,
                    double max_joint_speed, double time_constant,
                    const std::vector<std::array<double, 8>>& boxes) {
  require(steps >= 0, "steps must be >= 0, got " + size_text(steps));
  require(substeps >= 1, "substeps must be >= 1, got " + size_text(substeps));
  require(positive(physics_dt) && positive(control_dt) && positive(max_joint_speed) &&
              positive(time_constant),
          "physics_dt, control_dt, max_joint_speed and time_constant must be finite and > 0");
  for (const auto& b : boxes) {
    bool finite = true;
    for (double value : b) finite = finite && std::isfinite(value);
    require(finite && b[3] > 0 && b[4] > 0 && b[5] > 0 && b[6] > 0 && b[7] >= 0,
            "a box must be (center, half extents > 0, stiffness > 0, damping >= 0), finite");
  }
}

// The parameter tree of a controller from the Python dict experiments/compiled.py sends
// (parameters()): each value None, a bool, a number, a str, a float64 array of 1 or 2
// dimensions, a dict (a section) or a list of dicts. Converted once per loop, within the
// bounds of parameters.hpp (kMaxDepth levels, kMaxValues values, kMaxEntries array entries,
// kMaxText characters a name or a text), each checked before more is held: so a dict or a
// list that holds itself, or one nested without end, is an error naming it, never a recursion
// without end. `name` names a value by its path in the messages ("approach.surfaces[0]").
class TreeConverter {
 public:
  hi::Parameters section(nb::handle tree, const std::string& path) {
    require(nb::isinstance<nb::dict>(tree),
            path.empty() ? std::string("the parameters must be a dict")
                         : "parameter '" + path + "' must be a dict");
    hi::Parameters out;
    out.path = path.empty() ? path : path + ".";
    const Enter enter(*this, tree, path);
    count(nb::len(tree), path);
    // the items held (not borrowed): an object's conversion may run Python code that changes
    // the dict
    const nb::list items = nb::borrow<nb::dict>(tree).items();
    for (nb::handle item : items) {
      const nb::object key = item[0], value = item[1];
      const std::string name = text(key, "a parameter's name in " +
                                             (path.empty() ? std::string("the parameters")
                                                           : "'" + path + "'"));
      out.values.emplace(name, parameter(value, out.path + name));
    }
    return out;
  }

 private:
  // A dict or a list on the path from the top to the value converted (at most kMaxDepth).
  struct Enter {
    Enter(TreeConverter& self, nb::handle container, const std::string& name) : self_(self) {
      for (PyObject* outer : self.open_)
        require(outer != container.ptr(), "parameter '" + name +
                                              "' refers to itself: a dict or a list of the "
                                              "tree holds itself");
      require(self.open_.size() < static_cast<std::size_t>(hi::kMaxDepth),
              "parameter '" + name + "' nests deeper than " + std::to_string(hi::kMaxDepth) +
                  " levels of dicts and lists (or refers to itself): the parameters of a "
                  "controller are at most " + std::to_string(hi::kMaxDepth) + " levels deep");
      self.open_.push_back(container.ptr());
    }
    ~Enter() { self_.open_.pop_back(); }
    TreeConverter& self_;
  };

  hi::Parameter parameter(nb::handle value, const std::string& name) {
    if (value.is_none()) return std::monostate{};
    if (nb::isinstance<nb::bool_>(value)) return value.ptr() == Py_True;
    if (nb::isinstance<nb::float_>(value)) return PyFloat_AsDouble(value.ptr());
    if (nb::isinstance<nb::int_>(value)) return integer(value, name);
    if (nb::isinstance<nb::str>(value)) return text(value, "parameter '" + name + "'");
    if (nb::isinstance<nb::dict>(value))
      return hi::Section(std::make_shared<const hi::Parameters>(section(value, name)));
    if (nb::isinstance<nb::list>(value)) return sections(value, name);
    return array(value, name);
  }

  // The `size` values of the dict or list `name` counted, within kMaxValues in all.
  void count(std::size_t size, const std::string& name) {
    values_ += static_cast<long>(std::min<std::size_t>(size, hi::kMaxValues + 1));
    require(values_ <= hi::kMaxValues,
            (name.empty() ? std::string("the parameters") : "parameter '" + name + "'") +
                " hold" + (name.empty() ? "" : "s") + " " + std::to_string(size) +
                " values, past the " + std::to_string(hi::kMaxValues) +
                " values a tree of parameters holds at most");
  }

  // A Python int as a float64 (as Python's float() converts it), if it fits one.
  static double integer(nb::handle value, const std::string& name) {
    const double out = PyLong_AsDouble(value.ptr());
    if (out == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      throw std::invalid_argument("parameter '" + name +
                                  "' is an int too large for a float64 (more than about "
                                  "1.8e308): give a finite number");
    }
    return out;
  }

  // A str of 1 to kMaxText characters, none a control character (so that a message quoting
  // it stays one line); `what` names it.
  static std::string text(nb::handle value, const std::string& what) {
    const std::string rule = " must be a str of 1 to " + std::to_string(hi::kMaxText) +
                             " characters, none a control character";
    require(nb::isinstance<nb::str>(value),
            what + rule + ", got " + nb::cast<std::string>(nb::type_name(value.type())));
    Py_ssize_t size = 0;
    const char* utf8 = PyUnicode_AsUTF8AndSize(value.ptr(), &size);
    if (utf8 == nullptr) PyErr_Clear();  // a lone surrogate: no UTF-8 text
    const Py_ssize_t length = PyUnicode_GetLength(value.ptr());
    bool ok = utf8 != nullptr && length >= 1 && length <= hi::kMaxText;
    for (Py_ssize_t i = 0; ok && i < size; ++i)
      ok = static_cast<unsigned char>(utf8[i]) >= 0x20 && utf8[i] != 0x7f;
    require(ok, what + rule + ", got one of " + std::to_string(length) + " characters" +
                    (utf8 == nullptr ? " that is not valid text" : ""));
    return std::string(utf8, static_cast<std::size_t>(size));
  }

  std::vector<hi::Section> sections(nb::handle value, const std::string& name) {
    const Enter enter(*this, value, name);
    std::vector<hi::Section> out;
    const auto list = nb::borrow<nb::list>(value);
    count(list.size(), name);
    for (std::size_t i = 0; i < list.size(); ++i) {  // the size read each time: it may change
      const std::string at = name + "[" + std::to_string(i) + "]";
      const nb::object item = list[i];
      out.push_back(std::make_shared<const hi::Parameters>(section(item, at)));
    }
    return out;
  }

  // A float64 array of 1 or 2 dimensions, within the entries left to the tree.
  hi::Parameter array(nb::handle value, const std::string& name) {
    nb::ndarray<const double, nb::device::cpu> array;
    require(nb::ndarray_check(value) && nb::try_cast(value, array, false) &&
                (array.ndim() == 1 || array.ndim() == 2),
            "parameter '" + name + "' is of type " +
                nb::cast<std::string>(nb::type_name(value.type())) +
                ": a parameter must be None, a bool, a number, a str, a float64 array of 1 or "
                "2 dimensions, a dict or a list of dicts");
    entries_ += static_cast<long>(array.size());
    require(entries_ <= hi::kMaxEntries,
            "parameter '" + name + "' has " + std::to_string(array.size()) +
                " entries, past the " + std::to_string(hi::kMaxEntries) +
                " numbers the arrays of a tree of parameters hold at most");
    if (array.ndim() == 1) return nb::cast<hi::Vec>(value);  // nanobind's Eigen casters
    return nb::cast<hi::Mat>(value);
  }

  std::vector<PyObject*> open_;  // the dicts and lists being converted, outermost first
  long values_ = 0, entries_ = 0;
};

hi::Parameters to_parameters(nb::handle tree) { return TreeConverter().section(tree, ""); }

// The tree back as Python values (LoopConfig.parameters read from Python).
nb::object to_python(const hi::Parameters& tree) {
  nb::dict out;
  for (const auto& [name, value] : tree.values)
    out[name.c_str()] = std::visit(
        [](const auto& v) -> nb::object {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, std::monostate>) {
            return nb::none();
          } else if constexpr (std::is_same_v<T, hi::Section>) {
            return to_python(*v);
          } else if constexpr (std::is_same_v<T, std::vector<hi::Section>>) {
            nb::list list;
            for (const hi::Section& item : v) list.append(to_python(*item));
            return std::move(list);
          } else {
            return nb::cast(v);
          }
        },
        value);
  return std::move(out);
}

}  // namespace

namespace hi {

void check_task(const LoopConfig& c) {
  if (c.joint_task) {
    require(c.p == c.n && c.nq == c.n,
            "the joint task needs p = n = nq (revolute and prismatic joints only), got p = " +
                size_text(c.p) + ", nq = " + size_text(c.nq) + " and n = " + size_text(c.n));
    return;
  }
  require(c.p == 3 || c.p == 6, "the task dimension p must be 3 or 6, got " + size_text(c.p));
  require(std::isfinite(c.damping[0]) && c.damping[0] > 0.0 && std::isfinite(c.damping[1]) &&
              c.damping[1] >= 0.0,
          "damping must be (threshold > 0, max_damping >= 0), finite");
}

ControllerGains controller_gains(const LoopConfig& c) {
  const std::string& controller = c.controller;
  require(!controller.empty(),
          "controller must be set (absmc-pid, cartesian-impedance, operational-space, "
          "computed-torque, yang or iadsc)");
  const Reader reader(c.parameters, Shape{c.p, c.n, c.nq, c.joint_task},
                      "controller '" + controller + "'");
  if (controller == "absmc-pid") return read<ABSMCPIDGains>(reader);
  const bool joint_law =
      controller == "computed-torque" || controller == "yang" || controller == "iadsc";
  if (joint_law)
    require(c.joint_task, "controller '" + controller +
                              "' is a joint-space law: it needs joint_task (p = n)");
  if (controller == "computed-torque") return read<ComputedTorqueGains>(reader);
  if (controller == "yang") return read<YangGains>(reader);
  if (controller == "iadsc") return read<IADSCGains>(reader);
  if (controller == "cartesian-impedance" || controller == "operational-space") {
    require(!c.joint_task, "controller '" + controller +
                               "' works on an end-effector task, not the joint task");
    return read<ImpedanceLawGains>(reader, controller == "cartesian-impedance"
                                               ? ImpedanceLawKind::cartesian
                                               : ImpedanceLawKind::operational_space);
  }
  throw std::invalid_argument("no compiled controller '" + controller + "'");
}

}  // namespace hi

namespace {

// The loop and the arrays it reads and writes (held, so that they outlive it).
struct PyClosedLoop {
  Arrays arrays;
  std::unique_ptr<hi::ClosedLoop> loop;
  std::mutex mutex;  // held by advance() and the properties: one thread at a time
  bool failed = false;  // a step raised: the loop's state is that step's, half taken

  explicit PyClosedLoop(const hi::LoopConfig& c)
      : arrays(std::map<std::string, Array>(c.arrays)) {
    // the fields by the names the checks below use
    const std::string &plant = c.plant, &model = c.model;
    const int frame = c.frame, p = c.p, nq = c.nq, n = c.n, steps = c.steps,
              substeps = c.substeps;
    const auto& boxes = c.boxes;
    const auto& torque_limit = c.torque_limit;
    const double time_constant = c.time_constant, physics_dt = c.physics_dt,
                 control_dt = c.control_dt, max_joint_speed = c.max_joint_speed;
    const bool rk4 = c.rk4;
    const hi::Vec &q0 = c.q0, &v0 = c.v0;
    require(!plant.empty() && !model.empty(),
            "plant and model must be set (each a Model.saveToString())");
    const bool python_law = c.law.is_valid() && !c.law.is_none();
    const bool task_terms = python_law && nb::len(nb::object(c.law.attr("terms"))) > 0;
    if (python_law)
      require(c.controller.empty() && c.parameters.values.empty() && p >= 1 &&
                  (task_terms || !c.joint_task),
              "a law written in Python takes no controller tag or parameters, a task "
              "dimension p >= 1, and joint_task only with its task's terms (law.terms)");
    if (!python_law || task_terms) hi::check_task(c);
    check_models(plant, model, frame, nq, n);
    check_stepping(steps, substeps, physics_dt, control_dt, max_joint_speed, time_constant,
                   boxes);
    require(q0.size() == nq && v0.size() == n,
            "q0 must have nq = " + size_text(nq) + " entries and v0 n = " + size_text(n) +
                ", got " + size_text(q0.size()) + " and " + size_text(v0.size()));
    std::optional<hi::ControllerGains> config;
    if (!python_law) config = hi::controller_gains(c);

    std::vector<hi::Box> box_list;
    for (const auto& b : boxes) box_list.push_back({b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]});
    const auto S = static_cast<std::size_t>(steps);
    const auto P = static_cast<std::size_t>(p);
    const auto N = static_cast<std::size_t>(n);
    hi::Log log{};
    log.q = rows<double>(arrays, "q", S, nq);
    log.q_measured = rows<double>(arrays, "q_measured", S, nq);
    log.v = rows<double>(arrays, "v", S, N);
    log.v_measured = rows<double>(arrays, "v_measured", S, N);
    log.tau = rows<double>(arrays, "tau", S, N);
    log.tau_applied = rows<double>(arrays, "tau_applied", S, N);
    log.x = rows<double>(arrays, "x", S, 3);
    log.force = rows<double>(arrays, "force", S, 3);
    log.force_command = rows<double>(arrays, "force_command", S, P);
    log.contact_face = rows<std::int8_t>(arrays, "contact_face", S, box_list.size());
    log.ref_x = rows<double>(arrays, "ref_x", S, P);
    log.ref_v = rows<double>(arrays, "ref_v", S, P);
    log.ref_a = rows<double>(arrays, "ref_a", S, P);
    hi::SensorModel sensors{time_constant, nullptr, nullptr};
    if (arrays.count("position_noise"))
      sensors.position_noise = rows<double>(arrays, "position_noise", S + 1, N);
    if (arrays.count("force_noise")) sensors.force_noise = rows<double>(arrays, "force_noise", S, 3);
    hi::Stepping stepping{steps, substeps, physics_dt, control_dt, rk4, max_joint_speed,
                          torque_limit ? *torque_limit : hi::Vec()};
    if (stepping.torque_limit.size() != 0 && stepping.torque_limit.size() != n)
      throw std::invalid_argument("torque_limit must have n entries");
    // each diagnostic the controller declares, into the array of its name
    const hi::DiagnosticLog diagnostic_log = [this, S](const std::string& name, long size) {
      return rows<double>(arrays, name, S, static_cast<std::size_t>(size));
    };
    hi::ControllerFactory make;
    int arm_rows = 3;  // the end-effector terms' rows: the task's p, or the point's 3
    if (python_law) {
      log.measured_force = rows<double>(arrays, "measured_force", S, 3);
      std::optional<hi::SingularityRobustDamping> damping;
      if (task_terms) {
        arm_rows = hi::arm_rows(c.joint_task, p);
        if (!c.joint_task) damping = hi::SingularityRobustDamping{c.damping[0], c.damping[1]};
      }
      make = [&c, n, p, task_terms, damping](hi::Arm& arm) {
        return std::make_unique<hi::PythonLaw>(c.law, n, p, task_terms ? &arm : nullptr,
                                               damping);
      };
    } else {
      arm_rows = hi::arm_rows(hi::on_joint_task(*config), p);
      make = [&](hi::Arm& arm) {
        return hi::make_controller(arm, std::move(*config),
                                   hi::SingularityRobustDamping{c.damping[0], c.damping[1]},
                                   control_dt);
      };
    }
    loop = std::make_unique<hi::ClosedLoop>(plant, model, frame, p, arm_rows, make,
                                            std::move(box_list), sensors, std::move(stepping),
                                            log, diagnostic_log, q0, v0);
    for (const auto& given : arrays)
      require(arrays.taken.count(given.first) > 0,
              "array '" + given.first + "' is not one the engine reads or writes (it writes " +
                  names_text(writes()) + ")");
  }

  // The arrays the loop writes: the result's series and the controller's diagnostics.
  std::vector<std::string> writes() const {
    std::vector<std::string> out;
    for (const auto& name : arrays.taken)
      if (kReads.count(name) == 0) out.push_back(name);
    return out;
  }
};

}  // namespace

NB_MODULE(_engine, m) {
  m.doc() = "The compiled closed-loop engine of hybrid-impedance: the plant, sensors, contact "
            "and log on Pinocchio, stepping a shipped law in C++ or a law written in Python";
  m.attr("PINOCCHIO_VERSION") = hi::pinocchio_version();
  // The interface experiments/compiled.py speaks (its API_VERSION); CHANGELOG.md says what
  // each version added.
  m.attr("API_VERSION") = 9;
  nb::dict limits;
  limits["depth"] = hi::kMaxDepth;
  limits["values"] = hi::kMaxValues;
  limits["entries"] = hi::kMaxEntries;
  limits["text"] = hi::kMaxText;
  m.attr("PARAMETER_LIMITS") = limits;  // the bounds of a parameter tree (parameters.hpp)
  hi::bind_pieces(m);  // TaskSpace, ContactModel, Sensors, a Controller on their own

  // one line per field: an option of the loop (not of its controller: those are the
  // parameters) is a field of LoopConfig and its line here
  nb::class_<hi::LoopConfig>(m, "LoopConfig",
                         "The configuration of one ClosedLoop, by name (fields in SI units)")
      .def(nb::init<>())
      .def_rw("plant", &hi::LoopConfig::plant)
      .def_rw("model", &hi::LoopConfig::model)
      .def_rw("frame", &hi::LoopConfig::frame)
      .def_rw("p", &hi::LoopConfig::p)
      .def_rw("nq", &hi::LoopConfig::nq)
      .def_rw("n", &hi::LoopConfig::n)
      .def_rw("joint_task", &hi::LoopConfig::joint_task)
      .def_rw("controller", &hi::LoopConfig::controller)
      .def_rw("law", &hi::LoopConfig::law,
              "A law written in Python (instead of a controller tag and parameters): an "
              "object with reset(), step(k) -> its output, verdict(k, output), diagnostics "
              "(name -> size), output_type, terms, rows(k) and chunk, stepped with the GIL "
              "held; see experiments/python_law.py's PythonLaw")
      .def_prop_rw(
          "parameters", [](const hi::LoopConfig& c) { return to_python(c.parameters); },
          [](hi::LoopConfig& c, nb::handle tree) { c.parameters = to_parameters(tree); },
          nb::for_setter(nb::arg("tree").none()),  // None too: refused by to_parameters
          "The controller's parameters by name (a dict of None, bools, numbers, strs, float64 "
          "arrays, dicts and lists of dicts), read by name by the law: a name it does not "
          "read is refused; converted within PARAMETER_LIMITS")
      .def_rw("damping", &hi::LoopConfig::damping)
      .def_rw("boxes", &hi::LoopConfig::boxes)
      .def_rw("time_constant", &hi::LoopConfig::time_constant)
      .def_rw("arrays", &hi::LoopConfig::arrays)
      .def_rw("torque_limit", &hi::LoopConfig::torque_limit, nb::arg().none())
      .def_rw("steps", &hi::LoopConfig::steps)
      .def_rw("substeps", &hi::LoopConfig::substeps)
      .def_rw("physics_dt", &hi::LoopConfig::physics_dt)
      .def_rw("control_dt", &hi::LoopConfig::control_dt)
      .def_rw("rk4", &hi::LoopConfig::rk4)
      .def_rw("max_joint_speed", &hi::LoopConfig::max_joint_speed)
      .def_rw("q0", &hi::LoopConfig::q0)
      .def_rw("v0", &hi::LoopConfig::v0);

  nb::class_<PyClosedLoop>(m, "ClosedLoop",
                           "The closed loop of one scenario, writing into the given arrays")
      .def(nb::init<const hi::LoopConfig&>(), "config"_a)
      .def(
          "advance",
          [](PyClosedLoop& self, int until) {
            const std::lock_guard<std::mutex> hold(self.mutex);
            require(!self.failed, "this loop stopped at step " + size_text(self.loop->done) +
                                      " with the exception of its controller; build a new "
                                      "one to run again");
            try {
              return self.loop->advance(until);
            } catch (...) {
              self.failed = true;
              throw;
            }
          },
          "until"_a, nb::call_guard<nb::gil_scoped_release>(),
          "Run the control steps up to `until`; False if the last one diverged. Safe from "
          "several threads: they take turns.")
      .def_prop_ro(
          "done",
          [](PyClosedLoop& self) {
            nb::gil_scoped_release release;  // an advance() in another thread may hold it
            const std::lock_guard<std::mutex> hold(self.mutex);
            return self.loop->done;
          },
          "Control steps taken.")
      .def_prop_ro(
          "speed",
          [](PyClosedLoop& self) {
            nb::gil_scoped_release release;
            const std::lock_guard<std::mutex> hold(self.mutex);
            return self.loop->speed;
          },
          "max |q̇| after the last step, rad/s (NaN if non-finite).")
      .def_prop_ro("writes", &PyClosedLoop::writes,
                   "The names of the arrays the loop writes (the result's series and the "
                   "controller's diagnostics), sorted.");

  m.def(
      "pinocchio_floor",
      [](const std::string& plant, const std::string& model, int frame, int p,
         const hi::Vec& q, const hi::Vec& v, const hi::Vec& tau, int substeps, int repeats,
         int blocks, bool model_pass) {
        hi::Arm plant_arm(plant, frame, p), model_arm(model, frame, p);
        require(q.size() == plant_arm.nq() && v.size() == plant_arm.nv() &&
                    tau.size() == plant_arm.nv(),
                "q must have nq entries, v and tau nv");
        nb::gil_scoped_release release;
        return hi::pinocchio_floor(plant_arm, model_arm, q, v, tau, substeps, repeats, blocks,
                                   model_pass);
      },
      "plant"_a, "model"_a, "frame"_a, "p"_a, "q"_a, "v"_a, "tau"_a, "substeps"_a = 1,
      "repeats"_a = 2000, "blocks"_a = 20, "model_pass"_a = true,
      "µs of exactly the Pinocchio calls of one control step (the controller's model pass "
      "unless model_pass is false, for a law that uses no model; the sensing pass and "
      "4 × substeps RK4 stages), timed alone in C++: the best of `blocks` blocks of `repeats` "
      "steps. p: the rows of the end-effector terms (3 or 6; 3 for a joint task).");
}
