// The robot behind a firewall: every Pinocchio call of the engine is made in arm.cpp, the one
// translation unit that includes Pinocchio's algorithm headers. Everything else sees this
// interface (Eigen only) and recompiles in seconds.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace hi {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Dynamics and task kinematics at one state (q, v), as model/robot.py's RobotTerms (docs/method.md §1):
// M (n×n, symmetric), C (computeCoriolisMatrix), G, J and J̇ (p×n, LOCAL_WORLD_ALIGNED, linear
// rows then angular rows), the frame origin x and rotation R, and the frame velocity J v.
struct Terms {
  Mat M, C, J, dJ;
  Vec G, xdot;
  Vec3 x;
  Mat3 R;

  // Sized for an n-joint robot and a p-dimensional task (RobotTerms.zeros in Python).
  void resize(int n, int p) {
    M.resize(n, n);
    C.resize(n, n);
    J.resize(p, n);
    dJ.resize(p, n);
    G.resize(n);
    xdot.resize(p);
  }
};

// One Pinocchio model and its data, with its end-effector frame.
class Arm {
 public:
  // `model_text` is Python's `model.saveToString()`; `frame` the end-effector frame index;
  // `p` the task dimension (3 or 6).
  Arm(const std::string& model_text, int frame, int p);
  ~Arm();
  Arm(const Arm&) = delete;
  Arm& operator=(const Arm&) = delete;

  int nq() const;
  int nv() const;
  int p() const;
  // The names of the model's joints (the universe excluded), in Pinocchio's order.
  std::vector<std::string> joint_names() const;

  // Robot.evaluate: one Coriolis pass (placements, J, J̇), the frame placement, J and J̇, one
  // CRBA (made symmetric) and one gravity pass.
  void evaluate(const Vec& q, const Vec& v, Terms& out);
  // Robot.point_kinematics: x(q) (m) and the 3×n position Jacobian (m/rad).
  void point_kinematics(const Vec& q, Vec3& x, Mat& J3);
  // Robot.forward_dynamics: ABA of M q̈ + C q̇ + G + D q̇ = τ (3.44), rad/s².
  void forward_dynamics(const Vec& q, const Vec& v, const Vec& tau, Vec& ddq);
  // q ⊕ δ and q1 ⊖ q0 on the configuration manifold.
  void integrate(const Vec& q, const Vec& dq, Vec& out) const;
  void difference(const Vec& q0, const Vec& q1, Vec& out) const;

  // µs of exactly the Pinocchio calls of one control step on `plant` with the controller's
  // `model` (its pass of evaluate() if `model_pass`: every law but Yang et al.'s, which uses no
  // model) and `substeps` RK4 physics steps, timed alone: the best of `blocks` blocks of
  // `repeats` steps (short blocks, so that one of them misses the other work on the machine).
  friend double pinocchio_floor(Arm& plant, Arm& model, const Vec& q, const Vec& v,
                                const Vec& tau, int substeps, int repeats, int blocks,
                                bool model_pass);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

double pinocchio_floor(Arm& plant, Arm& model, const Vec& q, const Vec& v, const Vec& tau,
                       int substeps, int repeats, int blocks, bool model_pass);

// SO(3) logarithm and exponential (pin.log3, pin.exp3).
Vec3 log3(const Mat3& R);
Mat3 exp3(const Vec3& r);

// The Pinocchio version the engine was built against, e.g. "4.1.0".
std::string pinocchio_version();

}  // namespace hi
