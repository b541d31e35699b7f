// libFuzzer target: the calibration data files (calib/README.md) as exc-calibrate-arm and
// exc-fit-joints read them: parse_csv, then the arm data (format,exc-arm-calibration,1) and the
// joint sweeps (format,exc-joint-sweeps,1) parsers on the same rows. Invariants: the digest is the
// SHA-256 of exactly the bytes; a refusal is a calib::DataError naming the file first, nothing
// else escapes; accepted data holds what the parsers promise (finite values, |phi| <= 180 deg,
// pair indices in range and of the same point, |duty| <= 1, time increasing); and what to_csv
// writes of it (the collection procedure's output) is accepted again and is a fixed point: written
// once more, the same text.
#include <cmath>
#include <numbers>
#include <string>

#include "exc/calib/arm_data.hpp"
#include "exc/calib/data_file.hpp"
#include "exc/calib/joint_data.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace exc;
using fuzz::check;

void check_arm(const calib::ArmData& d) {
  for (const calib::CalibPose& p : d.poses) {
    check(!p.id.empty());
    for (int k = 0; k < 4; ++k)
      check(std::isfinite(p.phi_rad[k]) && std::abs(p.phi_rad[k]) <= std::numbers::pi);
    if (p.has_position) check(p.position_m.allFinite());
  }
  for (const calib::Displacement& q : d.pairs) {
    check(q.a >= 0 && q.b >= 0 && q.a != q.b);
    check(static_cast<std::size_t>(q.a) < d.poses.size() && static_cast<std::size_t>(q.b) < d.poses.size());
    check(d.poses[static_cast<std::size_t>(q.a)].point == d.poses[static_cast<std::size_t>(q.b)].point);
    check(q.delta_m.allFinite());
  }
}

void check_sweeps(const calib::SweepData& d) {
  check(!d.samples.empty() && d.lines.size() == d.samples.size());
  for (std::size_t i = 0; i < d.samples.size(); ++i) {
    const calib::SweepSample& s = d.samples[i];
    check(std::isfinite(s.t_s) && (i == 0 || s.t_s > d.samples[i - 1].t_s));
    for (std::size_t j = 0; j < 3; ++j) {
      check(std::isfinite(s.theta_rad[j]) && std::isfinite(s.omega_rad_s[j]));
      check(std::abs(s.duty[j]) <= 1.0);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, std::size_t size) {
  const std::string_view text = fuzz::as_text(data, size);
  const calib::CsvFile f = calib::parse_csv(text, "data.csv");
  check(f.sha256_hex == calib::sha256_hex(text) && f.sha256_hex.size() == 64);

  try {
    const calib::ArmData d = calib::parse_arm_data(f);
    check_arm(d);
    const std::string once = calib::to_csv(d);
    const calib::ArmData again = calib::parse_arm_data(calib::parse_csv(once, "data.csv (written)"));
    check_arm(again);
    check(again.poses.size() == d.poses.size());
    check(calib::to_csv(calib::parse_arm_data(calib::parse_csv(calib::to_csv(again), "data.csv (twice)"))) ==
          calib::to_csv(again));
  } catch (const calib::DataError& e) {
    check(fuzz::names_input(e.what(), "data.csv"));
  }

  try {
    const calib::SweepData d = calib::parse_sweep_data(f);
    check_sweeps(d);
    const std::string once = calib::to_csv(d);
    const calib::SweepData again = calib::parse_sweep_data(calib::parse_csv(once, "data.csv (written)"));
    check_sweeps(again);
    check(again.samples.size() == d.samples.size());
    check(calib::to_csv(again) == once);
  } catch (const calib::DataError& e) {
    check(fuzz::names_input(e.what(), "data.csv"));
  }
  return 0;
}
