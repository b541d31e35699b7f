// The data of exc-fit-joints: constant-duty runs of each joint (the paper's Fig. 3(a)), as a
// time series of what the daemon's EXC_STATE carries: t, theta, omega and the applied duty of the
// three joints, and the supervisor's status (calib/README.md, "Sweep data").
//
//   format,exc-joint-sweeps,1
//   t_s,theta1_rad,theta2_rad,theta3_rad,omega1_rad_s,omega2_rad_s,omega3_rad_s,duty1,duty2,duty3,status
//   0.00,0.3490,1.7453,1.0472,0,0,0,0,0,0,ok
//
// theta and omega in the convention of arm_model.hpp, duty as a fraction in [-1, 1] (the sign of
// docs/FRAMES.md), status `ok` or the reason the daemon stopped (any other word: a fault, the run
// is refused as interrupted). The CSV reader, sweep_data_from_states() (the live collect
// procedure's EXC_STATE samples) and the lcm-logger reader (load_sweep_log) all produce a SweepData;
// the fit only sees SweepData. Offline: allocates and throws DataError.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "exc/calib/data_file.hpp"

namespace exc::calib {

struct SweepSample {
  double t_s = 0.0;
  std::array<double, 3> theta_rad{};
  std::array<double, 3> omega_rad_s{};
  std::array<double, 3> duty{};
};

struct SweepData {
  std::string label;       ///< the source, for messages
  std::string sha256_hex;  ///< digest of the source bytes
  std::vector<SweepSample> samples;
  std::vector<int> lines;  ///< source line (or log event number) of each sample
};

/// Parses and validates (header, 11 fields, finite values, |duty| <= 1, time increasing, status
/// ok). A non-ok status is refused as an interrupted sweep. Throws DataError.
[[nodiscard]] SweepData parse_sweep_data(const CsvFile& file);
[[nodiscard]] SweepData load_sweep_data(const std::filesystem::path& file);

/// The CSV text of a data set (tests, the collection procedure).
[[nodiscard]] std::string to_csv(const SweepData& data);

/// What the fit needs of one EXC_STATE message (exc.arm_state_t, src/lcm/types/arm_state_t.lcm).
struct StateSample {
  std::int64_t time_ns = 0;  ///< arm_state_t.time_ns: daemon time [ns]
  std::int64_t seq = 0;      ///< arm_state_t.seq (a repeated seq is the same message twice)
  std::array<double, 3> theta_rad{};
  std::array<double, 3> omega_rad_s{};
  std::array<double, 3> duty{};  ///< the duty the daemon sent that cycle
  std::int8_t mode = 0;          ///< arm_state_t.MODE_*; MODE_CALIBRATION (6) during a sweep task
  std::int32_t fault_code = 0;   ///< 0, or the supervisor's fault / inhibit of that cycle
  std::string fault_text;
  int source = 0;  ///< where it came from, for messages: the log's event ordinal, or the caller's index
};

struct StateRowOptions {
  /// A sweep that ended in a fault or an inhibit (deadman, cab lever, stale sensor: the next
  /// sample has mode MODE_FAULT or a non-zero fault_code) is refused, naming where; true drops
  /// that run instead (its rows get duty 0) and lists it in `dropped`.
  bool drop_interrupted = false;
};

/// The interrupted runs drop_interrupted left out, as "SOURCE:N: reason" lines.
struct StateRowReport {
  std::vector<std::string> dropped;
};

/// EXC_STATE samples (in time order) -> exc-fit-joints rows: t_s = time_ns * 1e-9, theta, omega;
/// the duty of the samples in MODE_CALIBRATION, duty 0 on every other sample (teleop between the
/// runs is not constant-duty data, and the zero rows keep two runs of the same duty apart).
/// Repeated messages (same seq) are dropped; time must increase, values be finite. Throws
/// DataError("label:source: rule") for a sweep interrupted by a fault (unless drop_interrupted),
/// NaN, time going back, or no calibration samples at all. `sha256_hex` goes into the result.
[[nodiscard]] SweepData sweep_data_from_states(const std::vector<StateSample>& states,
                                               const std::string& label, const std::string& sha256_hex,
                                               const StateRowOptions& options = {},
                                               StateRowReport* report = nullptr);

/// The EXC_STATE messages of an lcm-logger file (the LCM log format: per event a sync word
/// 0xEDA1DA01, event number, timestamp, channel and data lengths, channel name, data; big-endian),
/// decoded with the generated exc.arm_state_t. Other channels are skipped. Errors read
/// FILE:EVENT: rule, EVENT the 1-based ordinal of the event in the file: a missing or empty file,
/// a bad sync word (a foreign file, or corruption), a truncated event, an EXC_STATE event that does
/// not decode as this version of exc.arm_state_t, no EXC_STATE event. `sha256_hex` (optional)
/// receives the digest of the file's bytes.
[[nodiscard]] std::vector<StateSample> read_state_log(const std::filesystem::path& file,
                                                      std::string* sha256_hex = nullptr,
                                                      const std::string& channel = "EXC_STATE");

/// read_state_log + sweep_data_from_states: what `exc-fit-joints fit --from-log FILE` fits.
[[nodiscard]] SweepData load_sweep_log(const std::filesystem::path& file, const StateRowOptions& options = {},
                                       StateRowReport* report = nullptr);

}  // namespace exc::calib
