// What exc-view's page shows, as one JSON frame: the newest EXC_STATE, EXC_TASK_STATUS and
// EXC_GUIDANCE (src/lcm/types/*.lcm), the tip's recent trail, and the link's health (the age of
// the newest EXC_STATE by this program's clock at receipt: no clock is shared with the daemon).
// The state, task and trail are exc-teleop's status model (src/teleop/status_model.hpp), so the
// browser and the terminal station read the daemon the same way.
//
// A guidance message of another version than this build's GUIDANCE_VERSION is not shown (its
// fields may mean something else); the frame says so ("guidance_refused").
//
// Frame fields (units of the .lcm files: S0, metres, radians, seconds; NaN is JSON null):
//   rx_age_s, link ("NONE" | "OK" | "LATE" | "LOST"), states, states_lost,
//   state {time_ns, seq, theta[3], stick_end[2], tip[2], bucket_angle, duty[3], mode, mode_name,
//          enabled, bucket_lock, fault_code, fault_text, fault_latched, sensor_health[4],
//          sensor_age_s[4], plc_state}                                          (null before any)
//   task  {task_seq, kind, state, progress, message, control_client, paused}    (null before any)
//   guidance {time_ns, boom_m, stick_m, bucket_tip_m, workspace{x_min, x_max, z_min, z_max},
//          efence{enabled, near, far, floor, ceiling}, design{kind, task_seq, x[], z[]},
//          cut_fill_m, bucket_target_rad, phase, phase_name, limit_bits, limit_text,
//          limit_distance_m, limit_nearest, stop_rule}                           (null before any)
//   trail [[x, z], ...] oldest first: every kTrailStride-th of the status model's last 400 tips.
//
// Not thread-safe (exc-view's server holds a mutex around it); not real-time code.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "exc/arm_state_t.hpp"
#include "exc/guidance_t.hpp"
#include "exc/task_status_t.hpp"
#include "status_model.hpp"

namespace exc::view {

class ViewModel {
 public:
  static constexpr std::size_t kTrailStride = 8;

  /// Each takes the message and this program's CLOCK_MONOTONIC receive time [ns].
  void on_state(const exc::arm_state_t& m, std::int64_t now_ns);
  void on_task(const exc::task_status_t& m, std::int64_t now_ns);
  void on_guidance(const exc::guidance_t& m, std::int64_t now_ns);

  /// The frame as JSON text (allocates).
  [[nodiscard]] std::string frame_json(std::int64_t now_ns) const;

  [[nodiscard]] const teleop::StatusModel& status() const noexcept { return status_; }
  [[nodiscard]] const std::optional<exc::guidance_t>& guidance() const noexcept { return guidance_; }
  /// Guidance messages refused for their version.
  [[nodiscard]] std::uint64_t guidance_refused() const noexcept { return guidance_refused_; }

 private:
  teleop::StatusModel status_;
  std::optional<exc::guidance_t> guidance_;
  std::uint64_t guidance_refused_ = 0;
};

}  // namespace exc::view
