// The Pinocchio-heavy unit: every rigid-body call of the engine (docs/method.md §1, (3.44)). The calls and
// their order are those of model/robot.py and of the Python bindings it goes through (J and J̇
// zeroed before they are filled, M made symmetric after CRBA), so that both engines run the
// same instantiations of libpinocchio_default on the same inputs.
#include "arm.hpp"

#include <chrono>
#include <limits>
#include <stdexcept>

#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/joint-configuration.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/serialization.hpp"

namespace hi {

namespace pin = pinocchio;
using Ref = Eigen::Ref<const Vec>;

struct Arm::Impl {
  pin::Model model;
  pin::Data data;
  pin::FrameIndex frame;
  int p;
  bool vector_space;  // nq = nv: every joint is 1-DoF and not continuous, so q ⊕ δ = q + δ
  Vec damping;  // viscous joint friction D (URDF <dynamics damping>), N·m·s/rad
  pin::Data::Matrix6x J6, dJ6;
  Vec tau_f;

  Impl(const std::string& text, int frame_id, int p_) : p(p_) {
    model.loadFromString(text);
    if (frame_id < 0 || frame_id >= static_cast<int>(model.nframes))
      throw std::invalid_argument("end-effector frame index out of range");
    if (p != 3 && p != 6) throw std::invalid_argument("the task dimension must be 3 or 6");
    frame = static_cast<pin::FrameIndex>(frame_id);
    vector_space = model.nq == model.nv;
    data = pin::Data(model);
    damping = model.damping;
    J6 = pin::Data::Matrix6x::Zero(6, model.nv);
    dJ6 = pin::Data::Matrix6x::Zero(6, model.nv);
    tau_f = Vec::Zero(model.nv);
  }

  void kinematics(const Vec& q) {  // point_kinematics: a Jacobian pass, then the frame
    pin::computeJointJacobians(model, data, q);
    pin::updateFramePlacement(model, data, frame);
    J6.setZero();
    pin::getFrameJacobian(model, data, frame, pin::LOCAL_WORLD_ALIGNED, J6);
  }

  void dynamics(const Vec& q, const Vec& v, const Vec& tau) {  // aba(τ − D q̇)
    tau_f = tau - damping.cwiseProduct(v);
    aba(q, v, tau_f);
  }

  void aba(const Ref q, const Ref v, const Ref tau) {  // libpinocchio's instantiation
    pin::aba(model, data, q, v, tau);
  }
};

Arm::Arm(const std::string& model_text, int frame, int p)
    : impl_(std::make_unique<Impl>(model_text, frame, p)) {}
Arm::~Arm() = default;

int Arm::nq() const { return impl_->model.nq; }
int Arm::nv() const { return impl_->model.nv; }
int Arm::p() const { return impl_->p; }

std::vector<std::string> Arm::joint_names() const {
  const auto& names = impl_->model.names;
  return std::vector<std::string>(names.begin() + 1, names.end());
}

void Arm::evaluate(const Vec& q, const Vec& v, Terms& out) {
  Impl& a = *impl_;
  pin::Model& m = a.model;
  pin::Data& d = a.data;
  out.C = pin::computeCoriolisMatrix(m, d, q, v);
  const pin::SE3& placement = pin::updateFramePlacement(m, d, a.frame);
  out.x = placement.translation();
  out.R = placement.rotation();
  a.J6.setZero();
  pin::getFrameJacobian(m, d, a.frame, pin::LOCAL_WORLD_ALIGNED, a.J6);
  out.J = a.J6.topRows(a.p);
  a.dJ6.setZero();
  pin::getFrameJacobianTimeVariation(m, d, a.frame, pin::LOCAL_WORLD_ALIGNED, a.dJ6);
  out.dJ = a.dJ6.topRows(a.p);
  out.xdot.noalias() = out.J.lazyProduct(v);
  d.M.fill(0.0);
  pin::crba(m, d, Ref(q));
  d.M.triangularView<Eigen::StrictlyLower>() = d.M.transpose().triangularView<Eigen::StrictlyLower>();
  out.M = d.M;
  out.G = pin::computeGeneralizedGravity(m, d, q);
}

void Arm::point_kinematics(const Vec& q, Vec3& x, Mat& J3) {
  impl_->kinematics(q);
  x = impl_->data.oMf[impl_->frame].translation();
  J3 = impl_->J6.topRows(3);
}

void Arm::forward_dynamics(const Vec& q, const Vec& v, const Vec& tau, Vec& ddq) {
  impl_->dynamics(q, v, tau);
  ddq = impl_->data.ddq;
}

// On a vector space Pinocchio's q ⊕ δ is q + δ and q1 ⊖ q0 is q1 − q0: the same operations.
void Arm::integrate(const Vec& q, const Vec& dq, Vec& out) const {
  if (impl_->vector_space)
    out = q + dq;
  else
    pin::integrate(impl_->model, q, dq, out);
}

void Arm::difference(const Vec& q0, const Vec& q1, Vec& out) const {
  if (impl_->vector_space)
    out = q1 - q0;
  else
    pin::difference(impl_->model, q0, q1, out);
}

double pinocchio_floor(Arm& plant, Arm& model, const Vec& q, const Vec& v, const Vec& tau,
                       int substeps, int repeats, int blocks, bool model_pass) {
  // The calls of one closed-loop step with RK4 physics, as bench_step.py's Python floor: the
  // controller's model pass (if the law makes one), the sensing pass (= the first RK4 stage),
  // the other stages and the q ⊕ δ of RK4.
  Arm::Impl& pl = *plant.impl_;
  Arm::Impl& mo = *model.impl_;
  Vec qi(q.size());
  double best = std::numeric_limits<double>::infinity();
  for (int block = 0; block < blocks; ++block) {
    const auto start = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r) {
      if (model_pass) {
        pin::computeCoriolisMatrix(mo.model, mo.data, q, v);
        pin::updateFramePlacement(mo.model, mo.data, mo.frame);
        mo.J6.setZero();
        pin::getFrameJacobian(mo.model, mo.data, mo.frame, pin::LOCAL_WORLD_ALIGNED, mo.J6);
        mo.dJ6.setZero();
        pin::getFrameJacobianTimeVariation(mo.model, mo.data, mo.frame,
                                           pin::LOCAL_WORLD_ALIGNED, mo.dJ6);
        pin::crba(mo.model, mo.data, Ref(q));
        pin::computeGeneralizedGravity(mo.model, mo.data, q);
      }
      pl.kinematics(q);
      pl.aba(q, v, tau);
      for (int stage = 1; stage < 4 * substeps; ++stage) {
        pin::integrate(pl.model, q, v, qi);
        pl.kinematics(qi);
        pl.aba(qi, v, tau);
      }
      for (int step = 0; step < substeps; ++step) pin::integrate(pl.model, q, v, qi);
    }
    const std::chrono::duration<double, std::micro> elapsed =
        std::chrono::steady_clock::now() - start;
    best = std::min(best, elapsed.count() / repeats);
  }
  return best;
}

Vec3 log3(const Mat3& R) { return pin::log3(R); }

Mat3 exp3(const Vec3& r) { return pin::exp3(r); }

std::string pinocchio_version() { return PINOCCHIO_VERSION; }

}  // namespace hi
