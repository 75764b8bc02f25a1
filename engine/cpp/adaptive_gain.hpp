// The leaky adaptive switching gain that ABSMC-PID, Yang et al.'s controller and IADSC share,
// as control/adaptive_gain.py: dk̂/dt = Γ (|s| − ε k̂), k̂ ≥ 0 (3.74), advanced by forward Euler
// over the control period, k̂ ← max(0, (1 − Δt Γ ε) k̂ + Δt Γ |s|).
#pragma once

#include <stdexcept>

#include "arm.hpp"
#include "parameters.hpp"  // number_text

namespace hi {

class AdaptiveGain {
 public:
  // Γ (the parameter adaptation_gain), ε (leakage) and k̂(0) per axis; `period`: the control
  // period Δt, s. An error unless Δt Γ ε < 1 (as Python's AdaptiveGain: else the discrete law
  // no longer decays monotonically).
  AdaptiveGain(const Vec& gamma, const Vec& leakage, Vec initial, double period)
      : dt_gamma_(period * gamma.array()), decay_(1.0 - dt_gamma_.array() * leakage.array()),
        initial_(std::move(initial)), value(initial_) {
    if ((decay_.array() <= 0.0).any())
      throw std::invalid_argument(
          "parameter 'adaptation_gain' × parameter 'leakage' × the control period must be < 1 "
          "for the adaptive law (3.74) to be integrated stably; it is " +
          number_text((1.0 - decay_.array()).maxCoeff()) +
          ": lower Γ or ε, or the control period");
  }

  // k̂ = k̂(0).
  void reset() { value = initial_; }

  // One control period under the sliding variable s.
  void advance(const Vec& s) {
    value = (value.array() * decay_.array() + dt_gamma_.array() * s.array().abs())
                .max(0.0)
                .matrix();
  }

 private:
  Vec dt_gamma_, decay_, initial_;

 public:
  Vec value;  // the current k̂
};

}  // namespace hi
