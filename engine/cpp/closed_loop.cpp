#include "closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hi {

namespace {

template <typename Row>
void put(double* log, int k, const Row& row) {
  Eigen::Map<Vec>(log + static_cast<long>(k) * row.size(), row.size()) = row;
}

}  // namespace

bool on_joint_task(const ControllerGains& gains) {
  if (const auto* g = std::get_if<ABSMCPIDGains>(&gains)) return g->joint_task;
  return !std::holds_alternative<ImpedanceLawGains>(gains);
}

int arm_rows(bool joint_task, int p) { return joint_task ? 3 : p; }

std::unique_ptr<Controller> make_controller(Arm& model, ControllerGains gains,
                                            SingularityRobustDamping damping, double dt) {
  if (auto* g = std::get_if<ABSMCPIDGains>(&gains))
    return std::make_unique<ABSMCPID>(model, std::move(*g), damping, dt);
  if (auto* g = std::get_if<ImpedanceLawGains>(&gains))
    return std::make_unique<ImpedanceLaw>(model, std::move(*g), damping);
  if (auto* g = std::get_if<ComputedTorqueGains>(&gains))
    return std::make_unique<ComputedTorque>(model, std::move(*g));
  if (auto* g = std::get_if<YangGains>(&gains))
    return std::make_unique<YangDOB>(model.nv(), std::move(*g), dt);
  return std::make_unique<IADSC>(model, std::get<IADSCGains>(std::move(gains)), dt);
}

ClosedLoop::ClosedLoop(const std::string& plant_text, const std::string& model_text, int frame,
                       int p, int rows, const ControllerFactory& make, std::vector<Box> boxes,
                       SensorModel sensors, Stepping stepping, Log log,
                       const DiagnosticLog& diagnostic_log, const Vec& q0, const Vec& v0)
    : plant_(plant_text, frame, rows), model_(model_text, frame, rows),
      contact_(std::move(boxes)),
      sensors_(model_, sensors.time_constant, stepping.control_dt, sensors.position_noise,
               sensors.force_noise),
      controller_(make(model_)),
      st_(std::move(stepping)), log_(log), n_(plant_.nv()), nq_(plant_.nq()), p_(p), q_(q0),
      v_(v0), tau_(n_), J3_(3, n_) {
  for (Vec* v : {&tau_c_, &a1_, &a2_, &a3_, &a4_, &v2_, &v3_, &v4_, &dq_}) v->resize(n_);
  qs_.resize(nq_);
  q_next_.resize(nq_);
  for (const Diagnostic& d : controller_->out.diagnostics)
    diagnostics_.emplace_back(diagnostic_log(d.name, d.value->size()), d.value);
  sensors_.reset(q_);
  controller_->reset();
}

void ClosedLoop::acceleration(const Vec& q, const Vec& v, Vec& a) {
  plant_.point_kinematics(q, x_, J3_);
  xdot_.noalias() = J3_.lazyProduct(v);
  contact_.force(x_, xdot_, F_);
  tau_c_ = tau_;
  tau_c_.noalias() -= J3_.transpose().lazyProduct(F_);
  plant_.forward_dynamics(q, v, tau_c_, a);
}

void ClosedLoop::integrate_rk4(const Vec& a1) {
  // classical RK4 on (q, v) under the held τ, q ⊕ δ on the configuration manifold
  const double h = st_.physics_dt, half = 0.5 * h;
  v2_ = v_ + half * a1;
  dq_ = half * v_;
  plant_.integrate(q_, dq_, qs_);
  acceleration(qs_, v2_, a2_);
  v3_ = v_ + half * a2_;
  dq_ = half * v2_;
  plant_.integrate(q_, dq_, qs_);
  acceleration(qs_, v3_, a3_);
  v4_ = v_ + h * a3_;
  dq_ = h * v3_;
  plant_.integrate(q_, dq_, qs_);
  acceleration(qs_, v4_, a4_);
  dq_ = (h / 6.0) * (v_ + 2.0 * (v2_ + v3_) + v4_);
  plant_.integrate(q_, dq_, q_next_);
  q_.swap(q_next_);
  v_ = v_ + (h / 6.0) * (a1 + 2.0 * (a2_ + a3_) + a4_);
}

void ClosedLoop::integrate_euler(const Vec& a1) {
  // v ← v + h q̈, then q ← q ⊕ h v (symplectic Euler)
  const double h = st_.physics_dt;
  v_ = v_ + h * a1;
  dq_ = h * v_;
  plant_.integrate(q_, dq_, q_next_);
  q_.swap(q_next_);
}

bool ClosedLoop::advance(int until) {
  const int k_end = std::min(until, st_.steps);
  const ControlOutput& out = controller_->out;
  const bool limited = st_.torque_limit.size() > 0;
  const long faces = static_cast<long>(contact_.size());
  for (int k = done; k < k_end; ++k) {
    // the contact force at the true state, the sensors and the controller
    plant_.point_kinematics(q_, x_, J3_);
    xdot_.noalias() = J3_.lazyProduct(v_);
    contact_.force(x_, xdot_, F_);
    sensors_.measure(k, q_, F_);
    put(log_.q_measured, k, sensors_.q);  // before the step: a Python law reads these rows
    put(log_.v_measured, k, sensors_.v);
    if (log_.measured_force != nullptr) put(log_.measured_force, k, sensors_.force);
    const long r = static_cast<long>(k) * p_;
    controller_->step(sensors_.q, sensors_.v, sensors_.force, log_.ref_x + r, log_.ref_v + r,
                      log_.ref_a + r);
    if (limited)  // np.clip: NaN stays NaN
      tau_ = out.tau.cwiseMax<Eigen::PropagateNaN>(-st_.torque_limit)
                 .cwiseMin<Eigen::PropagateNaN>(st_.torque_limit);
    else
      tau_ = out.tau;
    put(log_.q, k, q_);
    put(log_.v, k, v_);
    put(log_.tau, k, out.tau);
    put(log_.tau_applied, k, tau_);
    put(log_.x, k, x_);
    put(log_.force, k, F_);
    put(log_.force_command, k, out.force_command);
    for (const auto& [log, value] : diagnostics_) put(log, k, *value);
    std::copy(contact_.faces.begin(), contact_.faces.end(), log_.contact_face + k * faces);
    // the plant over the control period; the first stage is the sensed state
    tau_c_ = tau_;
    tau_c_.noalias() -= J3_.transpose().lazyProduct(F_);
    plant_.forward_dynamics(q_, v_, tau_c_, a1_);
    for (int j = 0; j < st_.substeps; ++j) {
      if (j) acceleration(q_, v_, a1_);
      if (st_.rk4)
        integrate_rk4(a1_);
      else
        integrate_euler(a1_);
    }
    done = k + 1;
    speed = 0.0;
    for (int i = 0; i < n_; ++i) {
      const double a = std::abs(v_(i));
      if (std::isnan(a)) {
        speed = std::numeric_limits<double>::quiet_NaN();
        break;
      }
      speed = std::max(speed, a);
    }
    if (!(speed <= st_.max_joint_speed)) return false;
  }
  return true;
}

}  // namespace hi
