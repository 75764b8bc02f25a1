// Penalty contact of the end-effector point with axis-aligned boxes (docs/method.md §7, (3.95)), as
// plant/contact.py: inside a box the point is pushed out through its nearest face with
// f_n = max(0, K d − D ẋ·n); the force on the environment is F_e = −f_n n.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "arm.hpp"

namespace hi {

struct Box {
  double cx, cy, cz, hx, hy, hz, stiffness, damping;
};

class ContactModel {
 public:
  explicit ContactModel(std::vector<Box> boxes)
      : boxes_(std::move(boxes)), faces(boxes_.size(), -1) {}

  // F_e (N, world frame) at point x (m) moving at ẋ (m/s) into `out`; faces[i] is the face
  // index (2 axis + (r > 0)) of box i the point is in contact with, or −1.
  void force(const Vec3& x, const Vec3& xdot, Vec3& out) {
    out.setZero();
    for (std::size_t i = 0; i < boxes_.size(); ++i) {
      const Box& b = boxes_[i];
      const double rx = x(0) - b.cx, ry = x(1) - b.cy, rz = x(2) - b.cz;
      // depth below the nearest face along each axis (> 0 inside the box)
      const double dx = b.hx - std::abs(rx), dy = b.hy - std::abs(ry), dz = b.hz - std::abs(rz);
      if (dx <= 0.0 || dy <= 0.0 || dz <= 0.0) {
        faces[i] = -1;
        continue;
      }
      int axis;
      double depth, r;
      if (dx <= dy && dx <= dz) {
        axis = 0, depth = dx, r = rx;
      } else if (dy <= dz) {
        axis = 1, depth = dy, r = ry;
      } else {
        axis = 2, depth = dz, r = rz;
      }
      const double sign = r > 0.0 ? 1.0 : -1.0;
      faces[i] = static_cast<std::int8_t>(2 * axis + (r > 0.0));
      const double normal_force = b.stiffness * depth - b.damping * sign * xdot(axis);
      if (normal_force > 0.0) out(axis) -= sign * normal_force;
    }
  }

  std::size_t size() const { return boxes_.size(); }

 private:
  std::vector<Box> boxes_;

 public:
  std::vector<std::int8_t> faces;
};

}  // namespace hi
