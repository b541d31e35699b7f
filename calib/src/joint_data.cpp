#include "exc/calib/joint_data.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace exc::calib {
namespace {

constexpr const char* kColumns[11] = {"t_s",          "theta1_rad",   "theta2_rad",   "theta3_rad",
                                      "omega1_rad_s", "omega2_rad_s", "omega3_rad_s", "duty1",
                                      "duty2",        "duty3",        "status"};

}  // namespace

SweepData parse_sweep_data(const CsvFile& f) {
  expect_format(f, "exc-joint-sweeps", 1);
  if (f.rows.size() < 2)
    throw DataError(f.label, f.rows.front().line, 0, "no column header after the format line");
  const CsvRow& header = f.rows[1];
  for (std::size_t i = 0; i < 11; ++i) {
    if (i >= header.fields.size() || header.fields[i].text != kColumns[i]) {
      throw DataError(
          f.label, header.line, i < header.fields.size() ? header.fields[i].column : 0,
          std::string("wrong header: column ") + std::to_string(i + 1) + " must be '" + kColumns[i] + "'");
    }
  }
  if (header.fields.size() != 11)
    throw DataError(f.label, header.line, header.fields[11].column, "wrong header: 11 columns expected");
  SweepData d;
  d.label = f.label;
  d.sha256_hex = f.sha256_hex;
  for (std::size_t r = 2; r < f.rows.size(); ++r) {
    const CsvRow& row = f.rows[r];
    if (row.fields.size() != 11) {
      throw DataError(f.label, row.line, 0, "expected 11 fields, got " + std::to_string(row.fields.size()));
    }
    SweepSample s;
    s.t_s = field_real(f, row, 0, kColumns[0]);
    for (std::size_t j = 0; j < 3; ++j) {
      s.theta_rad[j] = field_real(f, row, 1 + j, kColumns[1 + j]);
      s.omega_rad_s[j] = field_real(f, row, 4 + j, kColumns[4 + j]);
      s.duty[j] = field_real(f, row, 7 + j, kColumns[7 + j]);
      if (!(std::abs(s.duty[j]) <= 1.0)) {
        throw DataError(f.label, row.line, row.fields[7 + j].column,
                        std::string(kColumns[7 + j]) + ": must be within [-1, 1]");
      }
    }
    const std::string& status = row.fields[10].text;
    if (status != "ok") {
      throw DataError(
          f.label, row.line, row.fields[10].column,
          "sweep interrupted: status '" + status +
              "' (the daemon stopped the run); re-run the sweep, the machine file is left as it was");
    }
    if (!d.samples.empty() && !(s.t_s > d.samples.back().t_s)) {
      throw DataError(f.label, row.line, row.fields[0].column, "t_s: time must increase from line to line");
    }
    d.samples.push_back(s);
    d.lines.push_back(row.line);
  }
  if (d.samples.empty()) throw DataError(f.label, f.last_line, 0, "no samples after the header");
  return d;
}

SweepData load_sweep_data(const std::filesystem::path& file) {
  return parse_sweep_data(read_csv(file));
}

std::string to_csv(const SweepData& data) {
  std::ostringstream o;
  o << "format,exc-joint-sweeps,1\n";
  for (std::size_t i = 0; i < 11; ++i) o << kColumns[i] << (i + 1 < 11 ? ',' : '\n');
  o << std::setprecision(9);
  for (const SweepSample& s : data.samples) {
    // Time exactly: with 9 digits two samples 10 ms apart at t >= 1e7 s (CLOCK_MONOTONIC
    // after 116 days) were written equal, and the file no longer read back (fuzz_calib_data).
    // The shortest text that reads back exactly (std::to_chars).
    std::array<char, 32> t{};
    o.write(t.data(), std::to_chars(t.data(), t.data() + t.size(), s.t_s).ptr - t.data());
    for (double v : s.theta_rad) o << ',' << v;
    for (double v : s.omega_rad_s) o << ',' << v;
    for (double v : s.duty) o << ',' << v;
    o << ",ok\n";
  }
  return o.str();
}

}  // namespace exc::calib
