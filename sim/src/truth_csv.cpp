#include "exc/sim/truth_csv.hpp"

namespace exc::sim {

void write_truth_csv_header(std::FILE* f) {
  std::fputs(
      "t_s,theta1,theta2,theta3,omega1,omega2,omega3,stick_x,stick_z,tip_x,tip_z,bucket_angle,tip_depth,"
      "duty1,duty2,duty3,spool1,spool2,spool3,pa1,pa2,pa3,pb1,pb2,pb3,pump_pa,flow_share,plc_state\n",
      f);
}

void write_truth_csv_row(std::FILE* f, const Truth& t) {
  std::fprintf(f, "%.4f", static_cast<double>(t.time_ns) * 1e-9);
  for (double v : t.theta_rad) std::fprintf(f, ",%.6f", v);
  for (double v : t.omega_rad_s) std::fprintf(f, ",%.6f", v);
  std::fprintf(f, ",%.5f,%.5f,%.5f,%.5f,%.6f,%.5f", t.stick_end_m[0], t.stick_end_m[1], t.tip_m[0],
               t.tip_m[1], t.bucket_angle_rad, t.tip_depth_m);
  for (double v : t.duty) std::fprintf(f, ",%.4f", v);
  for (double v : t.spool) std::fprintf(f, ",%.4f", v);
  for (double v : t.p_a_pa) std::fprintf(f, ",%.0f", v);
  for (double v : t.p_b_pa) std::fprintf(f, ",%.0f", v);
  std::fprintf(f, ",%.0f,%.4f,%u\n", t.pump_pressure_pa, t.flow_share, static_cast<unsigned>(t.plc_state));
}

}  // namespace exc::sim
