// What the binding units share: the ABSMC-PID's gains as Python hands them over (module.cpp
// marshals them once, for the closed loop and for the law's piece binding alike), and the
// piece bindings (pieces.cpp).
#pragma once

#include <nanobind/nanobind.h>

#include <map>
#include <optional>
#include <string>

#include "absmc_pid.hpp"

namespace hi {

// The gains of experiments/compiled.py's `_controller` (p-vectors by name, the posture gains
// n-vectors), checked against p, n and nq: a wrong size is a std::invalid_argument naming it.
ABSMCPIDGains absmc_gains(const std::map<std::string, Vec>& gains, bool exact_c2_rate,
                          std::optional<Mat> inertia_estimate, std::optional<Vec> posture, int p,
                          int n, int nq);

// TaskSpace, ContactModel, Sensors and ABSMCPID bound on their own (tests/test_engine_pieces.py
// holds each against its Python counterpart).
void bind_pieces(nanobind::module_& m);

}  // namespace hi
