// The plant's truth as the EXC_SIM_TRUTH message (src/lcm/types/sim_truth_t.lcm): one conversion
// for both publishers, exc-sim --lcm and the daemon's embedded simulator. Header-only so that
// exc_sim itself stays free of LCM; include it only where exc_lcm's generated types are linked.
// Allocates nothing; not for the control loop all the same (the publishers run on their own
// threads or in exc-sim's plant loop).
#pragma once

#include <cstddef>
#include <cstdint>

#include "exc/sim/plant.hpp"
#include "exc/sim_truth_t.hpp"

namespace exc::sim {

/// Frames and units as Truth (S0, radians, metres, newtons); `seq` is the publication counter.
inline exc::sim_truth_t to_sim_truth_message(const Truth& t, std::int64_t seq) {
  exc::sim_truth_t m{};  // a field added to the .lcm later is sent as 0, not as stack garbage
  m.time_ns = t.time_ns;
  m.seq = seq;
  for (int j = 0; j < 3; ++j) {
    m.theta[j] = t.theta_rad[static_cast<std::size_t>(j)];
    m.omega[j] = t.omega_rad_s[static_cast<std::size_t>(j)];
  }
  m.stick_end_x = t.stick_end_m[0];
  m.stick_end_z = t.stick_end_m[1];
  m.tip_x = t.tip_m[0];
  m.tip_z = t.tip_m[1];
  m.bucket_angle = t.bucket_angle_rad;
  m.soil_height_at_tip = t.soil_surface_z_m;
  m.tip_depth = t.tip_depth_m;
  m.cut_force_x = t.soil_force_n[0];
  m.cut_force_z = t.soil_force_n[1];
  m.bucket_load_kg = t.bucket_load_kg;
  m.bucket_fill_m3 = t.bucket_fill_m3;
  m.bucket_fill_fraction = t.bucket_fill_fraction;
  m.soil_profile_x0 = t.soil_profile_x0_m;
  m.soil_profile_dx = t.soil_profile_dx_m;
  for (int k = 0; k < kSoilProfileSamples; ++k)
    m.soil_profile_z[k] = t.soil_profile_z_m[static_cast<std::size_t>(k)];
  return m;
}

}  // namespace exc::sim
