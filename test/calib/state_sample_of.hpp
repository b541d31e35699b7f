// One EXC_STATE snapshot of the daemon as the sweep log reader's row (exc/calib/joint_data.hpp
// StateSample): what the in-process sweep test records and what exc_sweep_state_pub publishes and
// checks, so both compare the same fields.
#pragma once

#include "exc/calib/joint_data.hpp"
#include "exc/lcm/messages.hpp"

namespace exc::calib::testing {

inline StateSample sample_of(const lcm::ArmStateSnapshot& s, int source) {
  StateSample c;
  c.time_ns = s.time_ns;
  c.seq = s.seq;
  c.theta_rad = s.theta;
  c.omega_rad_s = s.omega;
  c.duty = s.duty;
  c.mode = s.mode;
  c.fault_code = s.fault_code;
  c.fault_text = s.fault_text.data();
  c.source = source;
  return c;
}

}  // namespace exc::calib::testing
