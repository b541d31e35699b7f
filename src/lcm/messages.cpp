// Validation and translation between the lcm-gen types and the loop-side fixed-size structs.
#include "exc/lcm/messages.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace exc::lcm {

namespace {

template <std::size_t N>
void copy_truncated(std::array<char, N>& dst, std::string_view text) noexcept {
  const std::size_t n = std::min(text.size(), N - 1);
  std::memcpy(dst.data(), text.data(), n);
  dst[n] = '\0';
}

template <std::size_t N>
std::string_view view_of(const std::array<char, N>& a) noexcept {
  return std::string_view(a.data(), ::strnlen(a.data(), N));
}

bool finite_all(const double* v, std::size_t n) noexcept {
  return std::all_of(v, v + n, [](double x) { return std::isfinite(x); });
}

}  // namespace

bool ClientId::assign(std::string_view s) noexcept {
  chars.fill('\0');
  if (s.empty() || s.size() > kClientIdMax) return false;
  // Printable ASCII only: ids end up in logs and status lines.
  if (!std::all_of(s.begin(), s.end(), [](char c) { return c > ' ' && c < 127; })) return false;
  std::memcpy(chars.data(), s.data(), s.size());
  return true;
}

std::string_view ClientId::view() const noexcept {
  return view_of(chars);
}

const char* to_string(TaskKind kind) noexcept {
  switch (kind) {
    case TaskKind::kEnable:
      return "enable";
    case TaskKind::kDisable:
      return "disable";
    case TaskKind::kCancel:
      return "cancel";
    case TaskKind::kDig:
      return "dig";
    case TaskKind::kGrade:
      return "grade";
    case TaskKind::kTrajectory:
      return "trajectory";
    case TaskKind::kCalibrationSweep:
      return "calibration sweep";
    case TaskKind::kPause:
      return "pause";
    case TaskKind::kResume:
      return "resume";
  }
  return "unknown";
}

const char* to_teleop_command(const exc::teleop_cmd_t& msg, TeleopCommand& out) noexcept {
  if (msg.seq <= 0) return "seq must be > 0";
  if (!out.client.assign(msg.client_id)) return "client_id must be 1..31 printable ASCII characters";
  if (msg.mode != exc::teleop_cmd_t::MODE_JOINT && msg.mode != exc::teleop_cmd_t::MODE_CARTESIAN) {
    return "mode must be MODE_JOINT or MODE_CARTESIAN";
  }
  for (const double a : msg.axes) {
    if (!std::isfinite(a) || a < -1.0 || a > 1.0) return "axes must be finite and within [-1, 1]";
  }
  out.seq = msg.seq;
  out.mode = static_cast<TeleopMode>(msg.mode);
  std::copy(std::begin(msg.axes), std::end(msg.axes), out.axes.begin());
  out.bucket_lock = msg.bucket_lock;
  out.deadman = msg.deadman;
  return nullptr;
}

const char* to_task_command(const exc::task_cmd_t& msg, TaskCommand& out) noexcept {
  if (msg.seq <= 0) return "seq must be > 0";
  if (!out.client.assign(msg.client_id)) return "client_id must be 1..31 printable ASCII characters";
  if (msg.num_params < 0 || static_cast<std::size_t>(msg.num_params) != msg.params.size()) {
    return "num_params does not match params";
  }
  const auto n = static_cast<std::size_t>(msg.num_params);
  const double* p = msg.params.data();
  if (!finite_all(p, n)) return "params must be finite";
  switch (msg.kind) {
    case exc::task_cmd_t::KIND_ENABLE:
    case exc::task_cmd_t::KIND_DISABLE:
    case exc::task_cmd_t::KIND_CANCEL:
      if (n != 0) return "enable/disable/cancel take no params";
      break;
    case exc::task_cmd_t::KIND_PAUSE:
    case exc::task_cmd_t::KIND_RESUME:
      if (n != 0) return "pause/resume take no params";
      break;
    case exc::task_cmd_t::KIND_DIG:
      if (n != 3 && n != 5 && n != 6)
        return "dig takes 3, 5 or 6 params: x_m z_m depth_m [dump_x_m dump_z_m [cycles]]";
      if (p[2] <= 0) return "dig depth_m must be > 0";
      break;
    case exc::task_cmd_t::KIND_GRADE:
      if (n != 4) return "grade takes 4 params: x_m z_m slope_rad length_m";
      if (std::abs(p[2]) >= M_PI / 2) return "grade slope_rad must be within (-pi/2, pi/2)";
      if (p[3] <= 0) return "grade length_m must be > 0";
      break;
    case exc::task_cmd_t::KIND_TRAJECTORY: {
      if (n == 0 || n % kWaypointParams != 0 || n > kMaxTaskParams) {
        return "trajectory takes 4*N params (t_s theta1 theta2 theta3), 1 <= N <= 24";
      }
      double last_t = -1.0;
      for (std::size_t i = 0; i < n; i += kWaypointParams) {
        if (p[i] < 0 || p[i] <= last_t) return "trajectory t_s must be >= 0 and strictly increasing";
        last_t = p[i];
      }
      break;
    }
    case exc::task_cmd_t::KIND_CALIBRATION_SWEEP:
      if (n != kSweepParams && n != kSweepProfileParams)
        return "calibration sweep takes 3 params: joint duty theta_stop_rad, or 6: ... step_duty step_s "
               "steps";
      if (n == kSweepProfileParams && p[5] != std::floor(p[5]))
        return "calibration sweep steps must be whole";
      if (p[0] != 0.0 && p[0] != 1.0 && p[0] != 2.0) return "calibration sweep joint must be 0, 1 or 2";
      if (p[1] == 0.0 || std::abs(p[1]) > 1.0) return "calibration sweep duty must satisfy 0 < |duty| <= 1";
      break;
    default:
      return "unknown task kind";
  }
  out.seq = msg.seq;
  out.kind = static_cast<TaskKind>(msg.kind);
  out.num_params = static_cast<std::int32_t>(n);
  out.params.fill(0.0);
  std::copy(p, p + n, out.params.begin());
  return nullptr;
}

const char* to_string(ReplyResult r) noexcept {
  switch (r) {
    case ReplyResult::kAccepted:
      return "accepted";
    case ReplyResult::kNotController:
      return "not the controller";
    case ReplyResult::kStale:
      return "stale";
    case ReplyResult::kWrongSession:
      return "wrong session";
    case ReplyResult::kReplayed:
      return "replayed";
    case ReplyResult::kOutOfOrder:
      return "out of order";
    case ReplyResult::kSeqJump:
      return "seq jump";
    case ReplyResult::kMalformed:
      return "malformed";
    case ReplyResult::kTooManyClients:
      return "too many clients";
    case ReplyResult::kQueueFull:
      return "queue full";
    case ReplyResult::kRejected:
      return "rejected";
  }
  return "unknown";
}

void CommandVerdict::set_reason(std::string_view text) noexcept {
  copy_truncated(reason, text);
}

void ArmStateSnapshot::set_fault_text(std::string_view text) noexcept {
  copy_truncated(fault_text, text);
}
std::string_view ArmStateSnapshot::fault_text_view() const noexcept {
  return view_of(fault_text);
}
void TaskStatusSnapshot::set_message(std::string_view text) noexcept {
  copy_truncated(message, text);
}

void to_lcm(const ArmStateSnapshot& s, exc::arm_state_t& m) {
  m.time_ns = s.time_ns;
  m.seq = s.seq;
  std::copy(s.theta.begin(), s.theta.end(), m.theta);
  std::copy(s.omega.begin(), s.omega.end(), m.omega);
  std::copy(s.phi.begin(), s.phi.end(), m.phi);
  m.stick_end_x = s.stick_end_x;
  m.stick_end_z = s.stick_end_z;
  m.tip_x = s.tip_x;
  m.tip_z = s.tip_z;
  m.bucket_angle = s.bucket_angle;
  std::copy(s.duty.begin(), s.duty.end(), m.duty);
  m.mode = s.mode;
  m.enabled = s.enabled;
  m.bucket_lock = s.bucket_lock;
  m.fault_code = s.fault_code;
  m.fault_text = std::string(view_of(s.fault_text));
  std::copy(s.sensor_health.begin(), s.sensor_health.end(), m.sensor_health);
  std::copy(s.sensor_age_s.begin(), s.sensor_age_s.end(), m.sensor_age_s);
  m.cycle_time_s = s.cycle_time_s;
  m.jitter_s = s.jitter_s;
  m.overrun_count = s.overrun_count;
  std::copy(s.lateness_histogram.begin(), s.lateness_histogram.end(), m.lateness_histogram);
  m.lateness_max_s = s.lateness_max_s;
  m.arrival_to_command_s = s.arrival_to_command_s;
  m.sensor_to_command_s = s.sensor_to_command_s;
  m.lateness_p99_s = s.lateness_p99_s;
  m.compute_p99_s = s.compute_p99_s;
  m.arrival_to_command_p99_s = s.arrival_to_command_p99_s;
  m.sensor_to_command_p99_s = s.sensor_to_command_p99_s;
  m.plc_state = s.plc_state;
  m.plc_flags = s.plc_flags;
  m.commands_dropped = s.commands_dropped;
  m.session_id = s.session_id;
  // Index order of lcm::DropReason (command_gate.hpp; command_gate_test checks it).
  const auto& d = s.dropped_by_reason;
  m.dropped_malformed = d[0];
  m.dropped_unsigned = d[1];
  m.dropped_bad_mac = d[2];
  m.dropped_unknown_client = d[3];
  m.dropped_wrong_session = d[4];
  m.dropped_stale = d[5];
  m.dropped_replayed = d[6];
  m.dropped_out_of_order = d[7];
  m.dropped_seq_jump = d[8];
  m.dropped_not_controller = d[9];
  m.dropped_too_many_clients = d[10];
  m.dropped_queue_full = s.dropped_queue_full;
  m.commands_lost = s.commands_lost;
  m.receive_buffer_drops = s.receive_buffer_drops;
}

ArmStateSnapshot from_lcm(const exc::arm_state_t& m) noexcept {
  ArmStateSnapshot s;
  s.time_ns = m.time_ns;
  s.seq = m.seq;
  std::copy(m.theta, m.theta + 3, s.theta.begin());
  std::copy(m.omega, m.omega + 3, s.omega.begin());
  std::copy(m.phi, m.phi + 4, s.phi.begin());
  s.stick_end_x = m.stick_end_x;
  s.stick_end_z = m.stick_end_z;
  s.tip_x = m.tip_x;
  s.tip_z = m.tip_z;
  s.bucket_angle = m.bucket_angle;
  std::copy(m.duty, m.duty + 3, s.duty.begin());
  s.mode = m.mode;
  s.enabled = m.enabled;
  s.bucket_lock = m.bucket_lock;
  s.fault_code = m.fault_code;
  s.set_fault_text(m.fault_text);
  std::copy(m.sensor_health, m.sensor_health + 4, s.sensor_health.begin());
  std::copy(m.sensor_age_s, m.sensor_age_s + 4, s.sensor_age_s.begin());
  s.cycle_time_s = m.cycle_time_s;
  s.jitter_s = m.jitter_s;
  s.overrun_count = m.overrun_count;
  std::copy(m.lateness_histogram, m.lateness_histogram + 6, s.lateness_histogram.begin());
  s.lateness_max_s = m.lateness_max_s;
  s.arrival_to_command_s = m.arrival_to_command_s;
  s.sensor_to_command_s = m.sensor_to_command_s;
  s.lateness_p99_s = m.lateness_p99_s;
  s.compute_p99_s = m.compute_p99_s;
  s.arrival_to_command_p99_s = m.arrival_to_command_p99_s;
  s.sensor_to_command_p99_s = m.sensor_to_command_p99_s;
  s.plc_state = m.plc_state;
  s.plc_flags = m.plc_flags;
  s.commands_dropped = m.commands_dropped;
  s.session_id = m.session_id;
  // Index order of lcm::DropReason, as to_lcm writes them.
  s.dropped_by_reason = {m.dropped_malformed,      m.dropped_unsigned,        m.dropped_bad_mac,
                         m.dropped_unknown_client, m.dropped_wrong_session,   m.dropped_stale,
                         m.dropped_replayed,       m.dropped_out_of_order,    m.dropped_seq_jump,
                         m.dropped_not_controller, m.dropped_too_many_clients};
  s.dropped_queue_full = m.dropped_queue_full;
  s.commands_lost = m.commands_lost;
  s.receive_buffer_drops = m.receive_buffer_drops;
  return s;
}

void to_lcm(const TaskStatusSnapshot& s, std::int64_t seq, exc::task_status_t& m) {
  m.time_ns = s.time_ns;
  m.seq = seq;
  m.control_client = std::string(s.control_client.view());
  m.enabled = s.enabled;
  m.task_seq = s.task_seq;
  m.kind = s.kind;
  m.state = s.state;
  m.progress = s.progress;
  m.message = std::string(view_of(s.message));
}

void to_lcm(const GuidanceSnapshot& s, exc::guidance_t& m) {
  m.time_ns = s.time_ns;
  m.seq = s.seq;
  m.version = exc::guidance_t::GUIDANCE_VERSION;
  m.boom_m = s.boom_m;
  m.stick_m = s.stick_m;
  m.bucket_tip_m = s.bucket_tip_m;
  m.workspace_x_min = s.workspace_x_min;
  m.workspace_x_max = s.workspace_x_max;
  m.workspace_z_min = s.workspace_z_min;
  m.workspace_z_max = s.workspace_z_max;
  m.efence_enabled = s.efence_enabled;
  m.efence_near_wall = s.efence_near_wall;
  m.efence_far_wall = s.efence_far_wall;
  m.efence_floor = s.efence_floor;
  m.efence_ceiling = s.efence_ceiling;
  m.design_kind = s.design_kind;
  m.design_task_seq = s.design_task_seq;
  m.design_points =
      std::clamp(s.design_points, std::int8_t{0}, static_cast<std::int8_t>(GuidanceSnapshot::kDesignPoints));
  std::copy(s.design_x.begin(), s.design_x.end(), m.design_x);
  std::copy(s.design_z.begin(), s.design_z.end(), m.design_z);
  m.cut_fill_m = s.cut_fill_m;
  m.bucket_target_rad = s.bucket_target_rad;
  m.phase = s.phase;
  m.phase_name = std::string(view_of(s.phase_name));
  m.limit_bits = s.limit_bits;
  m.limit_text = std::string(view_of(s.limit_text));
  m.limit_distance_m = s.limit_distance_m;
  m.limit_nearest = std::string(view_of(s.limit_nearest));
  m.stop_rule = std::string(view_of(s.stop_rule));
}

}  // namespace exc::lcm
