#include "exc/calib/joint_data.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <sstream>

#include "exc/arm_state_t.hpp"
#include "exc/core/file_input.hpp"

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

// --- EXC_STATE samples and lcm-logger files --------------------------------------------------

namespace exc::calib {
namespace {

constexpr std::uint32_t kLogSync = 0xEDA1DA01u;
constexpr std::size_t kLogHeaderBytes = 4 + 8 + 8 + 4 + 4;
constexpr std::uint64_t kMaxLogBytes = std::uint64_t{1} << 30;
constexpr std::int8_t kModeCalibration = 6;  // arm_state_t.MODE_CALIBRATION
constexpr std::int8_t kModeFault = 7;        // arm_state_t.MODE_FAULT

std::uint64_t be(const unsigned char* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | p[i];
  return v;
}

bool finite3(const std::array<double, 3>& a) {
  return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]);
}

}  // namespace

SweepData sweep_data_from_states(const std::vector<StateSample>& states, const std::string& label,
                                 const std::string& sha256_hex, const StateRowOptions& options,
                                 StateRowReport* report) {
  SweepData d;
  d.label = label;
  d.sha256_hex = sha256_hex;
  // Duty per row: the sweep's while in MODE_CALIBRATION, else 0. Runs = stretches of calibration
  // samples; one that is followed by a fault or an inhibit was stopped by the daemon.
  std::vector<const StateSample*> kept;
  kept.reserve(states.size());
  for (const StateSample& s : states) {
    if (!kept.empty() && s.seq == kept.back()->seq && s.time_ns == kept.back()->time_ns) continue;  // repeat
    // Until every inclinometer was first heard the daemon has no pose (theta and omega NaN,
    // arm_state_t.lcm): a log's first samples may carry nothing to fit.
    if (kept.empty() && (!finite3(s.theta_rad) || !finite3(s.omega_rad_s))) continue;
    if (!finite3(s.theta_rad) || !finite3(s.omega_rad_s) || !finite3(s.duty)) {
      throw DataError(label, s.source, 0, "EXC_STATE sample with a non-finite theta, omega or duty");
    }
    if (!kept.empty() && s.time_ns <= kept.back()->time_ns) {
      throw DataError(label, s.source, 0,
                      "EXC_STATE time_ns does not increase (two daemons, or a log spliced)");
    }
    kept.push_back(&s);
  }
  std::vector<bool> use(kept.size(), false);
  std::size_t calibration_rows = 0;
  for (std::size_t i = 0; i < kept.size();) {
    if (kept[i]->mode != kModeCalibration) {
      ++i;
      continue;
    }
    const std::size_t begin = i;
    while (i < kept.size() && kept[i]->mode == kModeCalibration) ++i;
    // The sample after the run (or its last, if the log ends in it) says how it ended.
    const StateSample& after = i < kept.size() ? *kept[i] : *kept[i - 1];
    const bool interrupted = after.mode == kModeFault || after.fault_code != 0;
    if (interrupted) {
      const std::string why =
          "sweep interrupted: " +
          (after.fault_text.empty() ? "fault " + std::to_string(after.fault_code) : after.fault_text) +
          " (the run from " + std::to_string(kept[begin]->source) + " on)";
      if (!options.drop_interrupted) {
        throw DataError(label, after.source, 0,
                        why +
                            "; re-run it, or fit without it (--drop-interrupted); the machine file is "
                            "left as it was");
      }
      if (report != nullptr)
        report->dropped.push_back(label + ":" + std::to_string(after.source) + ": " + why);
      continue;
    }
    for (std::size_t k = begin; k < i; ++k) use[k] = true;
    calibration_rows += i - begin;
  }
  if (calibration_rows == 0) {
    throw DataError(label, 0, 0,
                    "no complete calibration sweep (EXC_STATE in MODE_CALIBRATION) in " +
                        std::to_string(states.size()) + " samples");
  }
  d.samples.reserve(kept.size());
  for (std::size_t k = 0; k < kept.size(); ++k) {
    SweepSample smp;
    smp.t_s = static_cast<double>(kept[k]->time_ns) * 1e-9;
    smp.theta_rad = kept[k]->theta_rad;
    smp.omega_rad_s = kept[k]->omega_rad_s;
    if (use[k]) smp.duty = kept[k]->duty;
    d.samples.push_back(smp);
    d.lines.push_back(kept[k]->source);
  }
  return d;
}

std::vector<StateSample> read_state_log(const std::filesystem::path& file, std::string* sha256,
                                        const std::string& channel) {
  const std::string label = file.string();
  // Opened as every outside input (exc/core/file_input.hpp): a FIFO blocked for ever, /dev/zero
  // ended in std::bad_alloc. 1 GiB is hours of every channel at full rate.
  std::string bytes;
  try {
    bytes = core::read_input_file(label, kMaxLogBytes, "lcm-logger log file");
  } catch (const core::FileInputError& e) {
    throw DataError(label, 0, 0, e.rule());
  }
  if (bytes.empty()) throw DataError(label, 0, 0, "empty log file");
  if (sha256 != nullptr) *sha256 = sha256_hex(bytes);
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t n = bytes.size();
  std::vector<StateSample> out;
  std::size_t pos = 0;
  int event = 0;
  while (pos < n) {
    ++event;
    if (n - pos < kLogHeaderBytes) {
      throw DataError(label, event, 0,
                      "truncated event: " + std::to_string(n - pos) + " bytes left, an event header has " +
                          std::to_string(kLogHeaderBytes));
    }
    if (be(p + pos, 4) != kLogSync) {
      throw DataError(label, event, 0,
                      event == 1 ? "not an LCM log (no sync word 0xEDA1DA01 at the start)"
                                 : "bad sync word at byte " + std::to_string(pos) + " (corrupt log)");
    }
    const std::uint64_t channel_len = be(p + pos + 20, 4);
    const std::uint64_t data_len = be(p + pos + 24, 4);
    if (channel_len == 0 || channel_len > 256 || data_len > (1u << 28)) {
      throw DataError(label, event, 0, "implausible event lengths (corrupt log)");
    }
    pos += kLogHeaderBytes;
    if (n - pos < channel_len + data_len) {
      throw DataError(label, event, 0,
                      "truncated event: " + std::to_string(channel_len + data_len) + " bytes announced, " +
                          std::to_string(n - pos) + " left");
    }
    const std::string name(bytes.data() + pos, channel_len);
    pos += channel_len;
    const unsigned char* data = p + pos;
    pos += data_len;
    if (name != channel) continue;
    exc::arm_state_t msg;
    if (msg.decode(data, 0, static_cast<int>(data_len)) != static_cast<int>(data_len)) {
      throw DataError(label, event, 0,
                      channel +
                          " does not decode as this version of exc.arm_state_t (a foreign type or "
                          "another release's log)");
    }
    StateSample s;
    s.time_ns = msg.time_ns;
    s.seq = msg.seq;
    for (std::size_t j = 0; j < 3; ++j) {
      s.theta_rad[j] = msg.theta[j];
      s.omega_rad_s[j] = msg.omega[j];
      s.duty[j] = msg.duty[j];
    }
    s.mode = msg.mode;
    s.fault_code = msg.fault_code;
    s.fault_text = msg.fault_text;
    s.source = event;
    out.push_back(std::move(s));
  }
  if (out.empty())
    throw DataError(label, 0, 0, "no " + channel + " event in " + std::to_string(event) + " events");
  return out;
}

SweepData load_sweep_log(const std::filesystem::path& file, const StateRowOptions& options,
                         StateRowReport* report) {
  std::string sha;
  const std::vector<StateSample> states = read_state_log(file, &sha);
  return sweep_data_from_states(states, file.string(), sha, options, report);
}

}  // namespace exc::calib
