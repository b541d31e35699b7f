// Ground-truth CSV log of the simulator (exc-sim --truth-csv, sweeps; read by plot_plant.py).
// One header line, then one row per call: SI units, angles in radians, time in seconds.
// Columns: t_s, theta1..3, omega1..3, stick_x, stick_z, tip_x, tip_z, bucket_angle, tip_depth,
// duty1..3, spool1..3, pa1..3, pb1..3, pump_pa, flow_share, plc_state.
// Writing uses stdio on a caller-owned FILE (buffered; no allocation per row in glibc once the
// stream buffer exists). Not for the daemon's loop.
#pragma once

#include <cstdio>

#include "exc/sim/plant.hpp"

namespace exc::sim {

void write_truth_csv_header(std::FILE* f);
void write_truth_csv_row(std::FILE* f, const Truth& t);

}  // namespace exc::sim
