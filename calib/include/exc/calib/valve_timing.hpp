// exc-fit-joints collect-timing / fit-timing as a library: the valves' timing per joint and
// direction (dead time, spool lag, the pilot's play, the dead-zone edge and how it moves with
// posture and load) from short excitations the daemon runs as calibration sweep tasks with a
// timed duty profile (control::CalibrationSweep: steps from rest, staircases through the dead zone).
//
// The model each direction is fitted with (core::ValveDirectionTiming):
//   pilot q   = play(command, hysteresis)               (the pilot's mechanical play, full width h)
//   target o  = max(0, (|q| - deadzone) / (1 - deadzone)) (the spring preload, in pilot duty)
//   spool s   : ds/dt = (o(t - dead_time) - s) / lag      (dead time, then a first-order lag)
//   omega     = sign * gain * |omega_m(theta)| * y,  y'' + 2 zeta wn y' + wn^2 y = wn^2 s^exponent
//               (the load's mode: the arm on its oil columns; the boom rings at 1-2 Hz), kept
//               only where the data demand it (the residual falls by more than mode_gain; else y =
//               s^exponent: the mode would trade against the dead time within the noise)
// omega_m(theta) is the joint model's (exc-fit-joints' Eq. 9 fit: posture, cylinder geometry);
// gain and exponent describe the metering (what v_n describes for constant duty). Observed is
// theta from the inclinometers' raw angles (EXC_STATE phi through Eq. 1 of the machine file's arm;
// not the daemon's estimate, whose Kalman filter models the valves with the file's old timing):
// model and data are compared as the mean speed over a centred window (theta differences,
// window_samples either side), which adds no delay. So dead_time_s is the command frame to the
// first motion the inclinometers show: the valve's own dead time plus the loop's transport and
// sensing delays, the delay a controller of this machine lives with.
// Every direction is fitted by Nelder-Mead from several starts over all its excitations; the edge
// is then refitted per staircase (posture, gravity aiding or opposing): deadzone is their mean,
// deadzone_span their spread.
//
// Units: s, rad, rad/s, duty fractions. Offline code: allocates and throws DataError; never call it
// from the 100 Hz loop.
#pragma once

#include <array>
#include <atomic>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "exc/calib/collect.hpp"
#include "exc/calib/data_file.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::calib {

/// One EXC_STATE sample of the timing data.
struct TimingSample {
  double t_s = 0.0;              ///< daemon time [s]
  std::array<double, 4> phi{};   ///< raw inclinometer angles boom, stick, bucket, cab [rad]
  std::array<double, 3> duty{};  ///< the duty the daemon sent that cycle
  int run = 0;                   ///< the schedule's run (1-based) it belongs to, 0 between runs
  bool fault = false;            ///< a fault or inhibit latched in that cycle
};

struct TimingData {
  std::string label;       ///< the source, for messages
  std::string sha256_hex;  ///< digest of the source bytes
  std::vector<TimingSample> samples;
};

/// CSV `format,exc-valve-timing,1` (calib/README.md). parse refuses a bad header, a non-finite
/// value, |duty| > 1, time not increasing; throws DataError.
[[nodiscard]] std::string to_csv(const TimingData& data);
[[nodiscard]] TimingData load_timing_data(const std::filesystem::path& file);
[[nodiscard]] TimingData parse_timing_data(const CsvFile& f);

/// One excitation of the schedule: a control::CalibrationSweep profile on one joint at one posture.
struct TimingRun {
  int id = 0;         ///< 1-based, stable for a machine file and options (what --resume matches)
  int joint = 0;      ///< 0 boom, 1 stick, 2 bucket
  int posture = 0;    ///< index into TimingCollectOptions::postures
  double duty = 0.0;  ///< first level, signed
  double step_duty = 0.0;
  double step_s = 0.0;
  int steps = 0;  ///< 0: a duty step from rest of step_s
  [[nodiscard]] std::string describe() const;
};

struct TimingCollectOptions {
  std::array<bool, 3> joints{true, true, true};
  /// Postures: where the other two joints are held, as fractions of their soft range (the load
  /// and gravity's lever change with them); each posture gets a staircase per direction.
  std::vector<double> postures{0.3, 0.75};
  std::vector<double> step_duties{0.5, 0.8};  ///< duty steps from rest (at the first posture)
  double step_s = 0.7;                        ///< length of a duty step [s]
  double stair_step_duty = 0.01;              ///< staircase level spacing [duty]
  double stair_step_s = 0.25;                 ///< time at each level [s]
  double stair_below = 0.13;                  ///< staircase from the file's dead zone less this ...
  double stair_above = 0.06;                  ///< ... up to it plus this [duty]
  double after_run_s = 0.5;                   ///< recorded after each run (the stop) [s]
  double settle_rad_s = 0.01;                 ///< before each run, neutral until |omega| stays below this ...
  double settle_still_s = 0.3;                ///< ... for this long ...
  double settle_max_s = 3.0;                  ///< ... or this long at most [s]
  DriveOptions drive{{0.03, 0.03, 0.05}, 1.5, 0.6, 60.0};  ///< positioning between postures
  double fault_wait_s = 30.0;
  double fault_clear_s = 0.5;
  int fault_retries = 3;
  std::vector<int> done_runs;  ///< run ids in the data being resumed: not run again
  /// The ground as a height in S0 [m] (NaN: none, the arm in air). With it, a posture whose runs
  /// would bring tip or stick end within ground_clearance_m of it (the joint +-0.3 rad about its
  /// start) is replaced by the pose sweep_range_above_ground holds the other joints at.
  double ground_z_m = std::numeric_limits<double>::quiet_NaN();
  double ground_clearance_m = 0.9;
};

/// The schedule for a machine file (deterministic: the same file and options give the same ids).
[[nodiscard]] std::vector<TimingRun> timing_schedule(const core::MachineConfig& machine,
                                                     const TimingCollectOptions& options);
/// The pose (theta) a joint's runs at `posture` start from: the joint at mid-range, the others at
/// the posture's fraction of their soft range.
[[nodiscard]] std::array<double, 3> timing_start_pose(const core::MachineConfig& machine, int joint,
                                                      double posture_fraction);

struct TimingCollectResult {
  TimingData data;
  bool complete = false;
  std::string reason;                ///< why it stopped early
  std::array<double, 3> motion_s{};  ///< seconds with a non-zero duty per joint [s]
  double seconds = 0.0;              ///< daemon time of the whole procedure [s]
  int runs = 0;
  int pauses = 0;
  std::vector<std::string> notes;  ///< runs the daemon refused or ended early, and why
};

/// Runs the schedule through the daemon, like collect_sweeps (engage, drive to each posture, one
/// KIND_CALIBRATION_SWEEP task with a profile per run, deadman samples throughout); a run a fault
/// interrupts is left out of the data and repeated after the fault clears (bounded). Ends with
/// stop_machine in every case; never throws for machine trouble.
[[nodiscard]] TimingCollectResult collect_timing(MachineLink& link, const core::MachineConfig& machine,
                                                 const TimingCollectOptions& options,
                                                 const std::atomic<bool>* stop_requested = nullptr,
                                                 const std::function<void(const std::string&)>& log = {});

/// The run ids a data set holds (what --resume skips).
[[nodiscard]] std::vector<int> timing_runs_in(const TimingData& data);
/// resumed then more (times shifted after resumed's last if the daemon clock started again).
[[nodiscard]] TimingData append_timing(const TimingData& resumed, const TimingData& more);

struct TimingFitOptions {
  int window_samples = 3;         ///< speed = theta difference over +-this many samples
  double lead_s = 0.15;           ///< data kept before a run's first non-zero duty [s]
  double max_rms_fraction = 0.5;  ///< refused when the RMS residual exceeds this x the RMS speed
  /// The load mode is kept only when it lowers the residual RMS by more than this fraction.
  double mode_gain = 0.15;
};

/// One direction of one joint.
struct DirectionTimingFit {
  bool fitted = false;
  core::ValveDirectionTiming timing;
  double gain = 1.0;      ///< omega / |omega_m| at full opening
  double exponent = 1.0;  ///< metering power law
  double load_wn_rad_s =
      0.0;                 ///< the load's mode between flow and joint speed (0: none): natural frequency ...
  double load_zeta = 0.0;  ///< ... and damping (report only: the machine file keeps the valve's)
  double rms_rad_s = 0.0;  ///< residual RMS of the windowed speed over its excitations
  double signal_rms_rad_s = 0.0;  ///< RMS of the measured windowed speed
  int excitations = 0;
  std::vector<double> edge_by_staircase;        ///< deadzone refitted per staircase [duty]
  std::vector<std::string> staircase_postures;  ///< what each of them was (joint angles)
};

struct ValveTimingFit {
  std::array<std::array<DirectionTimingFit, 2>, 3> joints;  ///< [joint][0 positive, 1 negative]
  std::array<double, 3> seconds_of_motion{};                ///< non-zero duty per joint [s]
  double rms_rad_s = 0.0;                                   ///< over every excitation
};

/// Fits every joint and direction the data excites. Throws DataError (naming the joint and
/// direction and why) when a direction has no step from rest, no staircase, no motion in its
/// staircase, motion from the staircase's first level, or a fit that does not explain the data;
/// when no joint is excited at all.
[[nodiscard]] ValveTimingFit fit_valve_timing(const TimingData& data, const core::MachineConfig& machine,
                                              const TimingFitOptions& options = {});

/// The machine file with velocity_estimate.valves.<joint>.{positive,negative} from the fit (every
/// fitted direction), provenance.valves and the top-level provenance. The joint-level
/// dead_time_s / lag_s (the Kalman estimate's, the spool lead's, the limits' stop model's) are kept:
/// see valve_timing.cpp for why.
[[nodiscard]] core::MachineConfig apply_valve_timing(const core::MachineConfig& machine,
                                                     const ValveTimingFit& fit, const std::string& sha256_hex,
                                                     const std::string& date);

[[nodiscard]] nlohmann::json to_json(const ValveTimingFit& fit, const std::string& label,
                                     const std::string& sha256_hex);
[[nodiscard]] std::string format_timing_report(const ValveTimingFit& fit);

/// The model's joint speed at each sample time [rad/s] for the duty commanded from each sample on
/// (the state at rest before the first), 1 ms integration steps; theta: the joint's angle per
/// sample (for omega_m); wn_rad_s <= 0: no load mode. What the fit minimises, windowed like the data.
[[nodiscard]] std::vector<double> simulate_valve_speed(const core::ValveDirectionTiming& timing, double gain,
                                                       double exponent, const core::JointModel& model,
                                                       double sign, const std::vector<double>& t_s,
                                                       const std::vector<double>& duty,
                                                       const std::vector<double>& theta,
                                                       double wn_rad_s = 0.0, double zeta = 1.0);

}  // namespace exc::calib
