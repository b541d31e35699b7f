// The collect procedures of both calibrations, through a MachineLink (exc/calib/machine_link.hpp):
// the same code against the running excavatord over LCM (exc-calibrate-arm collect,
// exc-fit-joints collect) and against the bench's in-process lock-step daemon (exc-bench
// commission). calib/README.md "collect" describes them step by step.
//
// Safety: the procedures only ever ask the daemon (joint teleop inside its soft and speed limits,
// calibration-sweep tasks it runs under every safety rule). They stop at once on any fault the
// daemon reports (a latched fault, a lost enable, the operator's cab lever, a failed or cancelled
// task), on an operator abort, on a stop request (Ctrl-C) and on a silent daemon: neutral, a
// cancel and a disable are sent (stop_machine), the data taken so far is kept in the result, and
// the reason says what happened. Offline code: allocates, throws only for programming errors.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "exc/calib/arm_calibration.hpp"
#include "exc/calib/joint_data.hpp"
#include "exc/calib/machine_link.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::calib {

/// The operator at the cab PC: messages out, typed lines in. Tests script it.
class Operator {
 public:
  virtual ~Operator() = default;
  virtual void say(const std::string& text) = 0;
  /// Shows prompt and returns the next line typed (without the newline), nullopt at end of input.
  virtual std::optional<std::string> ask(const std::string& prompt) = 0;
};

/// An operator on a terminal (or a pipe): prompts to `out`, lines from `in`.
class StreamOperator final : public Operator {
 public:
  StreamOperator(std::istream& in, std::ostream& out) : in_(in), out_(out) {}
  void say(const std::string& text) override;
  std::optional<std::string> ask(const std::string& prompt) override;

 private:
  std::istream& in_;
  std::ostream& out_;
};

/// Parses a typed displacement "DX DZ" (or "DX,DZ") in metres: two finite numbers, each within
/// +/- 50 m, nothing else. On failure returns nullopt and sets error to
/// "<where>:COL: <rule>, got '<text>'" (COL 1-based, where the problem starts).
[[nodiscard]] std::optional<Eigen::Vector2d> parse_displacement(const std::string& text,
                                                                const std::string& where, std::string& error);

/// Sends enable, then centred sticks with the deadman held, until the daemon reports joint teleop
/// engaged. False (reason set: the daemon's refusal, a fault, no answer within timeout_s) if not.
bool engage_joint_teleop(MachineLink& link, std::string& reason, double timeout_s = 5.0);

/// Why the procedure must stop now, or "" to go on: a latched fault, a lost enable, the cab
/// lever, a stop request. Call once engaged.
[[nodiscard]] std::string stop_reason(const MachineLink& link, const std::atomic<bool>* stop_requested);

/// The tool's own position loop through joint teleop (the simulated machine; a real one with
/// --drive): a proportional demand on the EXC_STATE theta error, and a growing extra demand for a
/// joint that is off target and does not move (the machine file's nominal dead zone may be smaller
/// than the machine's), lost when its error changes sign. The tolerance widens with time (to 3x
/// after 20 s) so that a joint hunting around its target does not hold the procedure.
struct DriveOptions {
  std::array<double, 3> tolerance_rad{0.02, 0.02, 0.02};  ///< reached when every joint is this close
  double gain_per_s = 1.5;  ///< normalised demand = gain * error / max_speed_rad_s (+ the extra)
  double max_axis = 0.6;    ///< largest normalised demand
  double timeout_s = 60.0;  ///< not reached after this long: the reason says where the arm is
};

/// One cycle of a driving procedure: sends `axes` with the deadman held (or a deadman re-arm after
/// a teleop timeout, when the procedure waited for the operator), advances, and returns the reason
/// to stop or "".
[[nodiscard]] std::string drive_step(MachineLink& link, const std::array<double, 3>& axes,
                                     const std::atomic<bool>* stop_requested);

/// Drives the arm to target (theta, rad) with drive_step; "" when there, else the reason.
[[nodiscard]] std::string drive_to(MachineLink& link, const core::MachineConfig& machine,
                                   const std::array<double, 3>& target, const DriveOptions& options,
                                   const std::atomic<bool>* stop_requested);

/// Whether the machine's state says the procedure met a fault that may clear (an inclinometer not
/// healthy, a latched daemon fault, with `engaged` also a lost enable) rather than an end (a stop
/// request, the cab lever, no state at all): then the procedures pause instead of ending.
[[nodiscard]] bool transient_fault(const MachineLink& link, const std::atomic<bool>* stop_requested,
                                   bool engaged);

/// The pause on a transient fault: sends neutral, cancel and disable (stop_machine), tells `say`
/// why, waits until every inclinometer has been healthy (and the cab lever released) for clear_s,
/// at most wait_s of daemon time, then with `reengage` enables again (engage_joint_teleop).
/// Returns "" when the procedure may go on, else why not (`why` and what happened).
[[nodiscard]] std::string pause_for_fault(MachineLink& link, const std::string& why, double wait_s,
                                          double clear_s, bool reengage,
                                          const std::atomic<bool>* stop_requested,
                                          const std::function<void(const std::string&)>& say);

/// How a schedule of runs (the sweeps, the valve-timing runs) rides out a fault that may clear:
/// the fault_* and drive fields of SweepCollectOptions / TimingCollectOptions.
struct FaultRetry {
  double wait_s = 30.0;  ///< pause_for_fault's wait_s [s]
  double clear_s = 0.5;  ///< pause_for_fault's clear_s [s]
  int retries = 3;       ///< more faults than this on one step: give up
  DriveOptions drive;    ///< back to where the step started after a pause
};

/// Runs `step` ("" = done, else why it stopped); when it stopped on a transient fault, pauses
/// (pause_for_fault, re-engaging), counts the pause in `pauses`, drives back to where the step
/// started and runs it again, at most f.retries times. Returns "" or why the procedure must stop.
[[nodiscard]] std::string retry_through_faults(MachineLink& link, const core::MachineConfig& machine,
                                               const FaultRetry& f, const std::atomic<bool>* stop_requested,
                                               const std::function<void(const std::string&)>& say,
                                               int& pauses, const std::function<std::string()>& step);

/// One calibration task run (a sweep, a valve-timing run) watched to its end through joint teleop.
struct TaskRunWatch {
  std::int64_t seq = 0;     ///< the run's task seq (send_task)
  std::string name;         ///< the run in reasons: "the sweep boom at 0.60 to 1.200 rad"
  std::string label;        ///< the run in progress lines: "sweep boom at 0.60 to 1.200 rad"
  double timeout_s = 60.0;  ///< not ended this long after it was sent: stop [s]
  /// Running this long: cancel it (the daemon reports the cancel under the cancel's seq) [s].
  double cancel_after_s = std::numeric_limits<double>::infinity();
  double after_s = 0.5;  ///< recorded after the end (the stop belongs to the run's data) [s]
};

/// Sends neutral sticks with the deadman held every cycle (drive_step) and calls `record` after
/// each, until the daemon reports the run ended (succeeded, cancelled, failed, rejected: then
/// `on_end` gets that status, and `say` "LABEL: message"), then records after_s more. Returns ""
/// when it ended, else why the procedure must stop (a stop reason during the run, no answer within
/// 2 s, not ended within timeout_s, a cancel that could not be sent).
[[nodiscard]] std::string watch_task_run(MachineLink& link, const TaskRunWatch& w,
                                         const std::atomic<bool>* stop_requested,
                                         const std::function<void()>& record,
                                         const std::function<void(const std::string&)>& say,
                                         const std::function<void(const TaskStatus&)>& on_end);

/// "boom 10.0 deg, stick 90.0 deg, bucket 45.0 deg".
[[nodiscard]] std::string format_theta_deg(const std::array<double, 3>& theta_rad);

// ---- exc-calibrate-arm collect ------------------------------------------------------------

struct ArmCollectOptions {
  /// The tool brings the arm to each pose itself (joint teleop, a position loop on EXC_STATE
  /// theta): the simulated machine. Otherwise the operator does and confirms with Enter.
  bool drive = false;
  /// The displacement is the stick end / tip of EXC_SIM_TRUTH (averaged over the same window as
  /// phi) plus N(0, noise_m) per component; otherwise the operator types it.
  bool sim_truth = false;
  double noise_m = 0.002;         ///< measurement noise of --sim-truth [m]
  std::uint64_t seed = 1;         ///< of that noise
  double tolerance_rad = 0.02;    ///< drive: the pose is reached when every joint is this close [rad]
  double drive_gain_per_s = 1.5;  ///< drive: joint speed demand = gain * error, capped at max_axis
  double max_axis = 0.6;          ///< drive: largest normalised speed demand
  double move_timeout_s = 60.0;   ///< drive: give up on a pose after this long
  double average_s = 1.0;         ///< phi (and the truth) averaged over this window [s]
  /// Still: judged on what the inclinometers say over that same averaging window (measure_stillness),
  /// not on the daemon's filtered omega, whose standstill noise is the Kalman filter's tuning. The
  /// least-squares slope of every phi (boom, stick, bucket, cab) must lie below this [rad/s]. Why
  /// 0.002: the arm then turns at most 2 mrad (0.11 deg) across the 1 s window, so the averaged phi
  /// stands for the pose to within 1 mrad (0.06 deg), under a third of the 0.2 deg goal on alpha1
  /// and alpha2; and it is 15 standard errors of the slope a still arm shows with the sensor class's
  /// 0.01 deg RMS noise (sim/plants/*.yaml inclinometer.noise_deg): even counting only the ~20
  /// independent samples a second its 10 Hz bandwidth leaves, sigma_slope = sigma * sqrt(12 / N) /
  /// T = 1.4e-4 rad/s, so a still arm passes its first window. A creep at 0.01 rad/s is 5x over.
  double still_slope_rad_s = 0.002;
  /// ... and the RMS of every phi about its fitted line below this [rad] (a swinging arm or a shaken
  /// sensor has no slope but is not still): 1 mrad (0.057 deg) is 6x the sensor's noise, and
  /// ~0.01 m/s^2 of arm acceleration (an inclinometer reads a/g rad of it).
  double still_rms_rad = 0.001;
  double still_timeout_s = 20.0;  ///< no still window this long after the pose was reached: stop [s]
  int attempts = 3;               ///< typed displacement: refused entries before the procedure stops
  /// The ground as a height in S0 [m] (PlanOptions::ground_z_m; NaN: none): a plan pose whose tip
  /// or stick end lies below it is refused before anything moves, and a pose not reached names
  /// where the tip would be against it.
  double ground_z_m = std::numeric_limits<double>::quiet_NaN();
  /// A fault (an inclinometer stale, a latched daemon fault, a lost enable) pauses the procedure:
  /// neutral and disable sent, the operator told why, then it waits until every inclinometer has
  /// been healthy for fault_clear_s, re-enables (drive) or asks the operator to bring the arm
  /// again, and retries the pose. Bounded: a fault that does not clear within fault_wait_s, or
  /// more than fault_retries faults on one pose, stops the procedure as before.
  double fault_wait_s = 30.0;
  double fault_clear_s = 0.5;
  int fault_retries = 3;
};

/// What `collect --resume` continues from: the poses of the `.partial` file, and (--sim-truth) the
/// simulated positions of the first pose of each point, which later displacements are taken
/// against (written into the `.partial` file as `# resume-ref,POINT,X_M,Z_M` comments).
struct ArmResume {
  ArmData data;
  std::array<bool, 2> has_ref{false, false};  ///< by MeasuredPoint
  std::array<Eigen::Vector2d, 2> ref_m{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  /// A callback that only wants the poses takes `const ArmData&`.
  operator const ArmData&() const noexcept { return data; }  // NOLINT(google-explicit-constructor)
};

/// The `# resume-ref` comment lines of a partial file (appended to to_csv(data) by the CLI).
[[nodiscard]] std::string resume_refs_csv(const ArmResume& r);
/// Reads a `.partial` file back (load_arm_data plus its resume-ref lines). Throws DataError.
[[nodiscard]] ArmResume load_arm_resume(const std::filesystem::path& partial);

/// How still the arm was over a window of EXC_STATE messages, from the inclinometer angles they
/// carry (phi_rad: boom, stick, bucket, cab). Each phi is unwrapped against the window's first
/// sample (a bucket near +/-pi reads on both sides of the wrap), so the slope and mean are those
/// of the angle, not of its representation.
struct Stillness {
  int samples = 0;
  double span_s = 0.0;                  ///< last minus first sample time [s]
  std::array<double, 4> slope_rad_s{};  ///< least-squares slope of each phi over the window [rad/s]
  std::array<double, 4> rms_rad{};      ///< RMS of each phi about that line [rad]
  std::array<double, 4> mean_rad{};     ///< mean of each phi, wrapped to (-pi, pi] [rad]
  /// Every |slope| below options.still_slope_rad_s and every RMS below options.still_rms_rad
  /// (and at least 3 samples).
  [[nodiscard]] bool still(const ArmCollectOptions& options) const;
  /// The sensor furthest from still: "stick phi moves at 0.0100 rad/s, RMS 0.0002 rad about that
  /// line over 1.00 s (still: below 0.002 rad/s and 0.001 rad)".
  [[nodiscard]] std::string describe(const ArmCollectOptions& options) const;
};

/// Least-squares line of each phi through window's (time_s, phi_rad) points.
[[nodiscard]] Stillness measure_stillness(std::span<const lcm::ArmStateSnapshot> window);

struct ArmCollectResult {
  ArmData data;           ///< every pose and pair taken (a CSV solve reads, when complete)
  ArmResume resume;       ///< data plus the reference positions: what `--resume` continues from
  int pauses = 0;         ///< faults that paused the procedure and cleared
  bool complete = false;  ///< all poses of the plan taken
  std::string reason;     ///< why it stopped early ("" when complete)
  int poses_planned = 0;
  double seconds = 0.0;                                  ///< daemon time the procedure took [s]
  std::vector<std::array<double, 3>> reached_theta_rad;  ///< theta at each averaged pose
  std::vector<Stillness> stillness;                      ///< of each pose's averaging window
  std::vector<double>
      wait_still_s;  ///< per pose: from reached (or confirmed) to the end of its still window [s]
};

/// Works through the plan's poses (calib/README.md "collect"): engage, for each pose bring the arm
/// there (drive, or the operator), wait for a still window of average_s (measure_stillness) and
/// take its mean phi, take the
/// displacement of the plan's point against the first pose of that point (sim truth + noise, or
/// typed), and call on_pose with the data so far (the CLI rewrites its partial file there).
/// Ends with stop_machine in every case. Never throws for machine trouble or operator input: the
/// result says why it stopped.
/// With `resume`, the poses it holds (by id) are kept and not taken again; the rest of the plan
/// follows, displacements against the same first poses. on_pose then gets resume's poses too.
[[nodiscard]] ArmCollectResult collect_arm(MachineLink& link, const core::MachineConfig& machine,
                                           const Plan& plan, const ArmCollectOptions& options, Operator& op,
                                           const std::atomic<bool>* stop_requested = nullptr,
                                           const std::function<void(const ArmResume&)>& on_pose = {},
                                           const ArmResume* resume = nullptr);

// ---- exc-fit-joints collect --------------------------------------------------------------

/// The sweep schedule (calib/README.md "exc-fit-joints", "collect"): per joint, with the other two
/// held at mid-range, stage 1 at +p_ref from near the lower soft limit to near the upper one and
/// -p_ref back; stage 2 each level of `levels` (but p_ref) up for run_s then down for run_s, from
/// near the lower limit. Each run is one KIND_CALIBRATION_SWEEP task; the daemon ends it at
/// theta_stop (SUCCEEDED) or earlier with its reason; stage-2 runs are cancelled after run_s.
struct SweepCollectOptions {
  double p_ref = 0.6;
  std::vector<double> levels{0.1, 0.14, 0.18, 0.22, 0.26, 0.3, 0.34, 0.38, 0.45, 0.52, 0.7, 0.85, 1.0};
  double run_s = 2.5;                            ///< stage-2 run length [s]
  std::array<bool, 3> joints{true, true, true};  ///< which joints to sweep
  double margin_extra_rad = 0.02;  ///< added to the daemon's reversing margin for theta_stop [rad]
  double after_run_s = 0.5;        ///< recorded after each run ends (the stop is in the data) [s]
  DriveOptions drive{{0.03, 0.03, 0.05}, 1.5, 0.6, 60.0};  ///< positioning between runs
  /// A fault that may clear pauses the schedule (ArmCollectOptions::fault_wait_s): wait for it to
  /// clear, enable again, drive back to where the run started and run it again; bounded as there.
  double fault_wait_s = 30.0;
  double fault_clear_s = 0.5;
  int fault_retries = 3;
  /// Runs (joint 0..2, signed duty) already in the data being resumed: not run again.
  std::vector<std::pair<int, double>> done_runs;
  /// The ground as a height in S0 [m] (PlanOptions::ground_z_m; NaN: none, the other joints held
  /// at mid-range and every joint swept between its soft limits). With it, sweep_range_above_ground.
  double ground_z_m = std::numeric_limits<double>::quiet_NaN();
  double ground_clearance_m = 0.9;  ///< tip and stick end kept this far above the ground [m]
};

/// Where a joint can be swept with the bucket clear of the ground: the other two joints held at
/// the pose (of a grid inside their soft limits) that leaves the longest stretch of the joint's
/// soft range with tip and stick end clearance_m above ground_z_m (machine file's kinematics),
/// and that stretch. hi_rad <= lo_rad when there is none. hold_rad[joint] is unspecified.
struct SweepRange {
  double lo_rad = 0.0, hi_rad = 0.0;
  std::array<double, 3> hold_rad{};
};
[[nodiscard]] SweepRange sweep_range_above_ground(const core::MachineConfig& machine, int joint,
                                                  double ground_z_m, double clearance_m);

/// The runs a sweep data set holds: every (joint, duty) with at least min_s of constant-duty rows
/// on that joint alone (what `exc-fit-joints collect --resume` skips).
[[nodiscard]] std::vector<std::pair<int, double>> runs_in(const SweepData& data, double min_s = 0.5);

/// `resumed` followed by `more`, the times of `more` shifted after resumed's last when the daemon
/// clock started again (a restarted daemon): the fit needs increasing time.
[[nodiscard]] SweepData append_sweeps(const SweepData& resumed, const SweepData& more);

struct SweepCollectResult {
  SweepData data;                    ///< EXC_STATE of every run (and after_run_s after it)
  bool complete = false;             ///< every run of the schedule was sent
  std::string reason;                ///< why it stopped early ("" when complete)
  std::array<double, 3> motion_s{};  ///< seconds of data with the joint swept (non-zero duty) [s]
  double seconds = 0.0;              ///< daemon time of the whole procedure [s]
  int runs = 0;                      ///< sweep tasks sent
  int pauses = 0;                    ///< faults that paused the schedule and cleared
  std::vector<std::string> notes;    ///< runs the daemon refused or ended early, and why
};

/// The reversing margin the daemon's sweep asks before the soft limit for `duty` on `joint`
/// (CalibrationSweepController::margin_rad's rule on the machine file's joint model) plus extra.
[[nodiscard]] double sweep_margin_rad(const core::MachineConfig& machine, int joint, double duty,
                                      double extra);

/// Runs the schedule through the daemon (engage, then per run: drive to the start, send the
/// sweep task, keep the deadman samples coming, record EXC_STATE until it ends). Stops at once
/// on a fault, a lost enable, the cab lever or a stop request, with the data so far and the
/// reason. Ends with stop_machine in every case. `log`, if given, gets one line per run.
[[nodiscard]] SweepCollectResult collect_sweeps(MachineLink& link, const core::MachineConfig& machine,
                                                const SweepCollectOptions& options,
                                                const std::atomic<bool>* stop_requested = nullptr,
                                                const std::function<void(const std::string&)>& log = {});

/// Reads a plan CSV (`format,exc-arm-plan,1`, what `plan` writes). Throws DataError.
[[nodiscard]] Plan load_plan(const std::filesystem::path& file);

}  // namespace exc::calib
