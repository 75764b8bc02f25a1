// The pseudo-differentiator of model/filters.py on a vector signal (plain subtraction): the
// first-order filtered derivative s/(T_f s + 1) by backward Euler,
// v_k = (T_f v_{k−1} + x_k − x_{k−1}) / (T_f + Δt), started at rest by the first sample.
#pragma once

#include "arm.hpp"

namespace hi {

class PseudoDifferentiator {
 public:
  // T_f (s), the sample period Δt (s) and the signal's size.
  PseudoDifferentiator(double time_constant, double period, long size)
      : a_(time_constant / (time_constant + period)), b_(1.0 / (time_constant + period)),
        value(Vec::Zero(size)), last_(size) {}

  // The next update starts the filter at its sample.
  void reset() { started_ = false; }

  // Feed sample x_k; the estimate v_k (0 for the first sample after reset()).
  const Vec& update(const Vec& x) {
    if (!started_) {
      started_ = true;
      last_ = x;
      value.setZero();
      return value;
    }
    value = value * a_ + b_ * (x - last_);
    last_ = x;
    return value;
  }

 private:
  double a_, b_;
  bool started_ = false;

 public:
  Vec value;

 private:
  Vec last_;
};

}  // namespace hi
