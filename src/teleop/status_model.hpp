// What exc-teleop's status view shows, from EXC_STATE, EXC_TASK_STATUS and (simulation only)
// EXC_SIM_TRUTH: the daemon's mode, joints, tip, bucket angle and lock, the task and its progress,
// faults with their reasons, link health (the age of the newest EXC_STATE, by this client's clock
// at receipt: no clock is shared with the daemon), a trail of the tip and the soil surface.
//
// The soil surface: where this build's sim_truth_t carries a sampled profile (soil_profile_x0,
// soil_profile_dx, soil_profile_z[], the earthmoving soil of docs/SOIL.md) the view draws it whole;
// otherwise the model keeps the newest soil_height_at_tip per 0.1 m of x where the tip has been,
// so the view draws the surface the bucket has passed over. Frames and units: S0, metres,
// radians (arm_state_t.lcm).
//
// Not thread-safe; not real-time code.
#pragma once

#include <cmath>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "exc/arm_state_t.hpp"
#include "exc/guidance_t.hpp"
#include "exc/lcm/messages.hpp"
#include "exc/sim_truth_t.hpp"
#include "exc/task_status_t.hpp"

namespace exc::teleop {

/// A soil surface profile: z [m] at x0 + k dx [m] in S0.
struct SoilProfile {
  double x0 = 0, dx = 0;
  std::vector<double> z;
};

/// The profile of a truth message whose type has the fields (found at compile time, so this
/// builds against a sim_truth_t with or without them). False, p unchanged, if it has none or the
/// message says none (dx <= 0, non-finite values).
template <class Truth>
bool soil_profile_of(const Truth& m, SoilProfile& p) {
  if constexpr (requires { m.soil_profile_x0, m.soil_profile_dx, m.soil_profile_z[0]; }) {
    if (!(m.soil_profile_dx > 0) || !std::isfinite(m.soil_profile_x0) || !std::isfinite(m.soil_profile_dx))
      return false;
    SoilProfile out{m.soil_profile_x0, m.soil_profile_dx, {}};
    for (double z : m.soil_profile_z) {
      if (!std::isfinite(z)) return false;
      out.z.push_back(z);
    }
    p = std::move(out);
    return true;
  } else {
    (void)m;
    (void)p;
    return false;
  }
}

enum class LinkHealth : std::uint8_t { kNone, kOk, kLate, kLost };
[[nodiscard]] const char* to_string(LinkHealth h) noexcept;

class StatusModel {
 public:
  static constexpr double kLateS = 0.1;       ///< newest EXC_STATE older than this: late (10 cycles)
  static constexpr double kLostS = 0.5;       ///< older than this: lost
  static constexpr std::size_t kTrail = 400;  ///< tip positions kept for the trail
  static constexpr double kSoilBinM = 0.1;

  /// Each takes the message and this client's CLOCK_MONOTONIC receive time.
  void on_state(const exc::arm_state_t& m, std::int64_t now_ns);
  void on_task(const exc::task_status_t& m, std::int64_t now_ns);
  void on_truth(const exc::sim_truth_t& m, std::int64_t now_ns);
  /// EXC_GUIDANCE (guidance_t): what limit changed this cycle's command. A message of another
  /// version is ignored (its fields may mean something else).
  void on_guidance(const exc::guidance_t& m, std::int64_t now_ns);
  /// The limit that slowed or stopped the arm in the newest guidance message, in the daemon's
  /// words ("boom upper soft limit"), "" when none acts (or no guidance was heard).
  [[nodiscard]] const std::string& acting_limit() const noexcept { return acting_limit_; }

  /// The newest EXC_STATE, decoded (exc/lcm/messages.hpp: the one arm-state struct).
  [[nodiscard]] const std::optional<exc::lcm::ArmStateSnapshot>& state() const noexcept { return state_; }
  [[nodiscard]] const std::optional<exc::task_status_t>& task() const noexcept { return task_; }
  /// The automation task (dig, grade, trajectory, calibration sweep) the newest status is about:
  /// its kind and seq. The daemon reports a running task's progress and end under the seq and
  /// kind of the newest command about it (a PAUSE, a RESUME, a CANCEL), so the view names the task
  /// from this and the command from task(). kind 0 when the newest status is not about a running
  /// task (no task accepted, or the command was refused: a refusal changes no task).
  struct Automation {
    std::int8_t kind = 0;
    std::int64_t seq = 0;
  };
  [[nodiscard]] Automation automation() const noexcept { return about_ ? automation_ : Automation{}; }
  /// The running dig or grade is paused or pausing (EXC_TASK_STATUS RUNNING with the daemon's
  /// "...: paused" or "pausing: ..." message): the view shows PAUSED.
  [[nodiscard]] bool task_paused() const noexcept;
  [[nodiscard]] const std::optional<exc::sim_truth_t>& truth() const noexcept { return truth_; }
  [[nodiscard]] std::uint64_t states() const noexcept { return states_; }
  /// Age of the newest EXC_STATE [s], negative if none yet.
  [[nodiscard]] double link_age_s(std::int64_t now_ns) const noexcept;
  [[nodiscard]] LinkHealth link(std::int64_t now_ns) const noexcept;
  /// EXC_STATE messages lost on the way (gaps in its seq).
  [[nodiscard]] std::int64_t states_lost() const noexcept { return lost_; }
  /// Tip positions (x, z) [m], oldest first.
  [[nodiscard]] const std::deque<std::pair<double, double>>& trail() const noexcept { return trail_; }
  /// Soil surface z [m] by x bin (x = bin * kSoilBinM): the profile's samples, or those seen
  /// under the tip.
  [[nodiscard]] const std::map<int, double>& soil() const noexcept { return soil_; }
  /// True once a truth message carried a whole profile.
  [[nodiscard]] bool soil_is_profile() const noexcept { return profile_seen_; }
  /// Takes a profile (what on_truth does with one). Public for tests.
  void on_profile(const SoilProfile& p);

 private:
  std::optional<exc::lcm::ArmStateSnapshot> state_;
  std::optional<exc::task_status_t> task_;
  Automation automation_;           // the newest automation task accepted
  bool automation_active_ = false;  // ... and not ended since
  bool about_ = false;              // the newest status is about it
  std::string acting_limit_;
  std::optional<exc::sim_truth_t> truth_;
  std::int64_t state_rx_ns_ = 0;
  std::uint64_t states_ = 0;
  std::int64_t lost_ = 0;
  std::deque<std::pair<double, double>> trail_;
  std::map<int, double> soil_;
  bool profile_seen_ = false;
};

/// What an EXC_STATE fault code means to the operator: a latched fault (cleared only by an
/// enable once its cause is gone), or why the arm does not move this cycle without anything being
/// latched (the deadman released, no enable yet, sticks not centred, ...).
enum class StopKind : std::uint8_t { kNone, kLatched, kStop };
[[nodiscard]] StopKind stop_kind(const exc::lcm::ArmStateSnapshot& s) noexcept;

/// What the operator can do about a daemon's reason (a fault text or a task's message), e.g.
/// "hold space (the deadman) to move, ..." for "deadman released"; "" when the reason needs no
/// hint.
[[nodiscard]] const char* operator_hint(std::string_view reason) noexcept;

/// True for the task command kinds that start automation (dig, grade, trajectory, sweep).
[[nodiscard]] bool is_automation_kind(std::int8_t kind) noexcept;

/// Names of arm_state_t.mode, task_status_t.state and task_cmd_t.kind ("?" if unknown).
[[nodiscard]] const char* mode_name(std::int8_t mode) noexcept;
[[nodiscard]] const char* task_state_name(std::int8_t state) noexcept;
[[nodiscard]] const char* task_kind_name(std::int8_t kind) noexcept;

}  // namespace exc::teleop
