// Loop-side mirrors of the LCM messages: plain fixed-size, trivially copyable structs (no
// std::string, no std::vector) that cross the thread boundary through exc/lcm/realtime_buffer.hpp.
// Translation from / to the lcm-gen types (which allocate) happens in the LCM threads only.
//
// Units and frames as in src/lcm/types/*.lcm: S0 machine frame, radians, metres, seconds;
// times are CLOCK_MONOTONIC (or simulated) nanoseconds.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "exc/arm_state_t.hpp"
#include "exc/command_reply_t.hpp"
#include "exc/guidance_t.hpp"
#include "exc/task_cmd_t.hpp"
#include "exc/task_status_t.hpp"
#include "exc/teleop_cmd_t.hpp"

namespace exc::lcm {

/// Longest client id accepted on the wire.
inline constexpr std::size_t kClientIdMax = 31;

/// A client id in fixed storage (NUL-terminated).
struct ClientId {
  std::array<char, kClientIdMax + 1> chars{};

  /// Copies s if it is 1..kClientIdMax printable ASCII characters; false (and empty) otherwise.
  bool assign(std::string_view s) noexcept;
  [[nodiscard]] std::string_view view() const noexcept;
  [[nodiscard]] bool empty() const noexcept { return chars[0] == '\0'; }
  friend bool operator==(const ClientId& a, const ClientId& b) noexcept { return a.view() == b.view(); }
};

enum class TeleopMode : std::int8_t {
  kJoint = exc::teleop_cmd_t::MODE_JOINT,
  kCartesian = exc::teleop_cmd_t::MODE_CARTESIAN,
};

/// One accepted teleop sample (see teleop_cmd_t.lcm for the meaning of the axes).
struct TeleopCommand {
  std::int64_t seq = 0;
  ClientId client;
  TeleopMode mode = TeleopMode::kJoint;
  std::array<double, 3> axes{};  ///< each in [-1, 1]
  bool bucket_lock = false;
  bool deadman = false;
  std::int64_t receive_time_ns = 0;  ///< local CLOCK_MONOTONIC receive time (the 200 ms rule)
  std::uint32_t control_epoch = 0;   ///< the gate's control epoch (+1 per change of holder)
};

enum class TaskKind : std::int8_t {
  kEnable = exc::task_cmd_t::KIND_ENABLE,
  kDisable = exc::task_cmd_t::KIND_DISABLE,
  kCancel = exc::task_cmd_t::KIND_CANCEL,
  kDig = exc::task_cmd_t::KIND_DIG,
  kGrade = exc::task_cmd_t::KIND_GRADE,
  kTrajectory = exc::task_cmd_t::KIND_TRAJECTORY,
  kCalibrationSweep = exc::task_cmd_t::KIND_CALIBRATION_SWEEP,
  kPause = exc::task_cmd_t::KIND_PAUSE,    ///< a stop: any authenticated client (CommandGate)
  kResume = exc::task_cmd_t::KIND_RESUME,  ///< motion again: the controlling client only
};
[[nodiscard]] const char* to_string(TaskKind kind) noexcept;

inline constexpr std::size_t kMaxWaypoints = 24;
inline constexpr std::size_t kWaypointParams = 4;  ///< t_s, theta boom, stick, bucket [rad]
inline constexpr std::size_t kMaxTaskParams = kMaxWaypoints * kWaypointParams;
/// KIND_CALIBRATION_SWEEP: joint (0, 1, 2), duty (0 < |duty| <= 1), theta_stop_rad.
inline constexpr std::size_t kSweepParams = 3;
/// ... or those and a timed profile: step_duty, step_s, steps (whole number).
inline constexpr std::size_t kSweepProfileParams = 6;

/// One accepted task command. params[0..num_params) as documented in task_cmd_t.lcm.
struct TaskCommand {
  std::int64_t seq = 0;
  ClientId client;
  TaskKind kind = TaskKind::kCancel;
  std::int32_t num_params = 0;
  std::array<double, kMaxTaskParams> params{};
  std::int64_t receive_time_ns = 0;  ///< local CLOCK_MONOTONIC receive time
  ClientId control_client;           ///< who holds control once the gate applied this command
  std::uint32_t control_epoch = 0;   ///< the gate's control epoch (+1 per change of holder)
};

/// The result of a validly signed command, as command_reply_t RESULT_* carries it.
enum class ReplyResult : std::int8_t {
  kAccepted = exc::command_reply_t::RESULT_ACCEPTED,
  kNotController = exc::command_reply_t::RESULT_NOT_CONTROLLER,
  kStale = exc::command_reply_t::RESULT_STALE,
  kWrongSession = exc::command_reply_t::RESULT_WRONG_SESSION,
  kReplayed = exc::command_reply_t::RESULT_REPLAYED,
  kOutOfOrder = exc::command_reply_t::RESULT_OUT_OF_ORDER,
  kSeqJump = exc::command_reply_t::RESULT_SEQ_JUMP,
  kMalformed = exc::command_reply_t::RESULT_MALFORMED,
  kTooManyClients = exc::command_reply_t::RESULT_TOO_MANY_CLIENTS,
  kQueueFull = exc::command_reply_t::RESULT_QUEUE_FULL,
  kRejected = exc::command_reply_t::RESULT_REJECTED,
};
[[nodiscard]] const char* to_string(ReplyResult r) noexcept;

/// The loop's verdict on one task command it read (accepted, or refused by the supervisor or the
/// task layer with the reason), handed back to the receiver thread, which signs and publishes
/// the answer on EXC_REPLY (command_receiver.hpp). Plain and fixed-size: the loop fills it
/// without allocating.
struct CommandVerdict {
  ClientId client;
  std::int64_t seq = 0;
  TaskKind kind = TaskKind::kCancel;
  ReplyResult result = ReplyResult::kAccepted;
  std::array<char, 64> reason{};  ///< NUL-terminated, truncated to 63 characters

  void set_reason(std::string_view text) noexcept;
};

/// Checks every field of msg (client id, mode, finite axes in [-1, 1]) and fills out (except
/// receive_time_ns). Returns nullptr if valid, else a static string naming the broken rule.
[[nodiscard]] const char* to_teleop_command(const exc::teleop_cmd_t& msg, TeleopCommand& out) noexcept;

/// Checks kind, parameter count and values for that kind (task_cmd_t.lcm) and fills out (except
/// receive_time_ns). Returns nullptr if valid, else a static string naming the broken rule.
[[nodiscard]] const char* to_task_command(const exc::task_cmd_t& msg, TaskCommand& out) noexcept;

/// The arm state, decoded: what the loop hands to the publisher each cycle and what every reader
/// of EXC_STATE (the calibration tools, exc-teleop, exc-bench) decodes the message into, with
/// from_lcm / to_lcm below. Mirrors exc.arm_state_t field by field (see arm_state_t.lcm for units
/// and frames; times in ns of the daemon's clock). Fixed-size and trivially copyable. seq is the
/// loop's cycle counter, so gaps on EXC_STATE also reveal snapshots overwritten before the
/// publisher thread took them.
struct ArmStateSnapshot {
  std::int64_t time_ns = 0;
  std::int64_t seq = 0;
  std::array<double, 3> theta{};
  std::array<double, 3> omega{};
  std::array<double, 4> phi{};
  double stick_end_x = 0, stick_end_z = 0;
  double tip_x = 0, tip_z = 0;
  double bucket_angle = 0;
  std::array<double, 3> duty{};
  std::int8_t mode = exc::arm_state_t::MODE_NEUTRAL;
  bool enabled = false;
  bool bucket_lock = false;
  std::int32_t fault_code = 0;
  std::array<char, 64> fault_text{};  ///< NUL-terminated, truncated to 63 characters
  std::array<std::int8_t, 4> sensor_health{};
  std::array<double, 4> sensor_age_s{};
  double cycle_time_s = 0, jitter_s = 0;
  std::int64_t overrun_count = 0;
  std::int8_t plc_state = 0, plc_flags = 0;
  std::int64_t commands_dropped = 0;
  // Filled by the LCM side (daemon LcmIo), not by the loop: see arm_state_t.lcm.
  std::int64_t session_id = 0;
  std::array<std::int64_t, 11> dropped_by_reason{};  ///< indexed by lcm::DropReason (command_gate.hpp)
  std::int64_t dropped_queue_full = 0;
  std::int64_t commands_lost = 0;
  std::int64_t receive_buffer_drops = -1;
  // The loop's real-time figures (arm_state_t.lcm).
  std::array<std::int64_t, 6> lateness_histogram{};
  double lateness_max_s = 0;
  double arrival_to_command_s = 0;
  double sensor_to_command_s = 0;
  double lateness_p99_s = 0, compute_p99_s = 0, arrival_to_command_p99_s = 0, sensor_to_command_p99_s = 0;

  /// Copies text into fault_text, truncating. Real-time safe.
  void set_fault_text(std::string_view text) noexcept;
  /// fault_text up to its NUL.
  [[nodiscard]] std::string_view fault_text_view() const noexcept;
};

/// Task status the loop hands to the publisher on change; mirrors exc.task_status_t.
struct TaskStatusSnapshot {
  std::int64_t time_ns = 0;
  ClientId control_client;
  bool enabled = false;
  std::int64_t task_seq = 0;
  std::int8_t kind = 0;
  std::int8_t state = exc::task_status_t::STATE_IDLE;
  double progress = 0;
  std::array<char, 64> message{};  ///< NUL-terminated, truncated to 63 characters

  void set_message(std::string_view text) noexcept;
};

/// Guidance the loop hands to the publisher with each state snapshot; mirrors exc.guidance_t
/// (guidance_t.lcm: units, frames, the meaning of NaN). seq is the state's (the cycle counter).
struct GuidanceSnapshot {
  static constexpr std::size_t kDesignPoints = 8;
  std::int64_t time_ns = 0;
  std::int64_t seq = 0;
  double boom_m = 0, stick_m = 0, bucket_tip_m = 0;
  double workspace_x_min = 0, workspace_x_max = 0, workspace_z_min = 0, workspace_z_max = 0;
  bool efence_enabled = false;
  double efence_near_wall = 0, efence_far_wall = 0, efence_floor = 0, efence_ceiling = 0;
  std::int8_t design_kind = exc::guidance_t::DESIGN_NONE;
  std::int64_t design_task_seq = 0;
  std::int8_t design_points = 0;
  std::array<double, kDesignPoints> design_x{}, design_z{};
  double cut_fill_m = 0;
  double bucket_target_rad = 0;
  std::int8_t phase = 0;
  std::array<char, 24> phase_name{};  ///< NUL-terminated
  std::int32_t limit_bits = 0;
  std::array<char, 64> limit_text{};  ///< NUL-terminated, truncated to 63 characters
  double limit_distance_m = 0;
  std::array<char, 32> limit_nearest{};  ///< NUL-terminated
  std::array<char, 64> stop_rule{};      ///< NUL-terminated, truncated to 63 characters
};

/// Copies text into a fixed NUL-terminated field, truncating. Real-time safe.
template <std::size_t N>
void set_text(std::array<char, N>& field, std::string_view text) noexcept {
  const std::size_t n = text.size() < N - 1 ? text.size() : N - 1;
  for (std::size_t i = 0; i < n; ++i) field[i] = text[i];
  field[n] = '\0';
}

/// Snapshot -> LCM message (allocates: publisher thread only).
void to_lcm(const ArmStateSnapshot& s, exc::arm_state_t& msg);
/// LCM message -> snapshot, every field (fault_text truncated to 63 characters, as the daemon
/// publishes it). Does not allocate; not for the loop all the same (it reads a decoded message).
[[nodiscard]] ArmStateSnapshot from_lcm(const exc::arm_state_t& msg) noexcept;
/// Snapshot -> LCM message, version set (allocates: publisher thread only).
void to_lcm(const GuidanceSnapshot& s, exc::guidance_t& msg);
/// Snapshot -> LCM message; seq is the publisher's counter (allocates: publisher thread only).
void to_lcm(const TaskStatusSnapshot& s, std::int64_t seq, exc::task_status_t& msg);

}  // namespace exc::lcm
