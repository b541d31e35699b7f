// Hold instead of reversing: the position loops of Eq. (13) and Eq. (14) add a PID correction to a
// planned joint velocity omega_d. A joint that has run ahead of its moving reference would be
// driven back across its valve's dead zone by a plain P term; instead it is stopped and waits for
// the reference, as long as the reference reaches it within wait_s (|error| < |omega_d| wait_s).
//
// Why: a hydraulic joint's slowest speed past its dead zone is often faster than a slow plan (the
// commissioned ze205e boom lowers at 0.04 rad/s by the truth at the dead-zone edge, asked for
// 0.022: exc-bench trajectory), so the position loop has to pulse it between that speed and rest.
// A reversal costs the dead zone, the hysteresis and the valve delay twice, and turns the pulsing
// into a limit cycle through zero.
//
// The guard narrows the PID's output clamp to [-omega_d, max] (omega_d > 0; mirrored below), so
// omega_d + correction never changes sign, and the PID's anti-windup freezes its integral there.
// Pure function: allocation-, lock- and exception-free (100 Hz loop).
#pragma once

#include <algorithm>
#include <cmath>

#include "exc/core/pid.hpp"

namespace exc::control {

/// The gains `g` with the output clamp narrowed as above for planned velocity omega_d [rad/s],
/// position error [rad] and wait [s] (wait_s <= 0 or omega_d == 0: g unchanged). The result always
/// has output_min < output_max (g is returned unchanged when narrowing would close the range).
[[nodiscard]] inline core::PidGains hold_not_reverse(const core::PidGains& g, double omega_d, double error,
                                                     double wait_s) noexcept {
  if (!(wait_s > 0.0) || !(omega_d != 0.0) || !std::isfinite(error) || !std::isfinite(omega_d) ||
      !(std::abs(error) < std::abs(omega_d) * wait_s)) {
    return g;
  }
  core::PidGains h = g;
  if (omega_d > 0.0) {
    h.output_min = std::max(g.output_min, -omega_d);
  } else {
    h.output_max = std::min(g.output_max, -omega_d);
  }
  return h.output_min < h.output_max ? h : g;
}

}  // namespace exc::control
