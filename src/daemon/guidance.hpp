// EXC_GUIDANCE's content (src/lcm/types/guidance_t.lcm), filled by the loop each cycle: the arm's
// geometry and the limits the daemon believes (the machine file), the design of the dig or grade
// it last accepted, the tip against that design (cut/fill), the bucket lock's target, the task's
// phase, and which limit or rule acts on the arm now. A guidance display (exc-view) draws from it
// and EXC_STATE; the loop publishes nothing here that it does not act on itself.
//
// Why a separate object: the loop's cycle stays a sequence of steps; this is one of them (the
// display's view of that cycle), with the design kept from the task command that set it.
//
// Real-time contract: every member function but the constructor neither allocates, locks nor
// throws; fill() is called from the 100 Hz loop. Units and frames: S0, metres, radians.
#pragma once

#include <cstdint>

#include "exc/control/dig_grade_controller.hpp"
#include "exc/control/mode_manager.hpp"
#include "exc/control/supervisor.hpp"
#include "exc/core/estimator.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/lcm/messages.hpp"
#include "task_runner.hpp"

namespace exc::daemon {

class GuidanceFiller {
 public:
  /// The machine's geometry and limits, constant for the run. Start-up only.
  explicit GuidanceFiller(const core::MachineConfig& machine) noexcept;

  /// A dig or grade command the loop just handled: its design becomes the one shown when the task
  /// layer accepted it (`answer`: TaskRunner::last_answer() after the command). Other kinds, and
  /// refused digs and grades, leave the design as it was.
  void note_task(const lcm::TaskCommand& t, const TaskStatus& answer) noexcept;

  /// This cycle's guidance. `est`: the estimate the controllers used (its tip is EXC_STATE's);
  /// `task`: the dig/grade controller (its phase); `bucket_target_rad`: the grade's locked Theta,
  /// NaN when no grade runs.
  const lcm::GuidanceSnapshot& fill(std::int64_t now_ns, std::int64_t seq, const core::EstimatedState& est,
                                    const control::SupervisorOutput& sup,
                                    const control::ModeManagerOutput& out,
                                    const control::DigGradeController& task, bool task_running,
                                    double bucket_target_rad) noexcept;

  [[nodiscard]] const lcm::GuidanceSnapshot& snapshot() const noexcept { return g_; }

 private:
  /// The nearest wall of the workspace box and the e-fence to the tip (and, for the fence, the
  /// stick end): its name and signed distance.
  void fill_nearest_wall(const core::EstimatedState& est) noexcept;
  /// The limit bits in words, with the nearest wall's distance when a wall is among them.
  void fill_limit_text() noexcept;

  core::ArmParameters arm_;
  core::LimitsConfig limits_;
  lcm::GuidanceSnapshot g_{};
};

/// Tip z minus the polyline's z at tip_x [m] (linear between points; the polyline in any x
/// order); NaN when tip_x is outside the polyline's span or it has fewer than two points.
[[nodiscard]] double cut_fill_m(const lcm::GuidanceSnapshot& g, double tip_x, double tip_z) noexcept;

}  // namespace exc::daemon
