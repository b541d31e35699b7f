// The bench's long joint-teleop run (teleop_run.hpp).
#include "teleop_run.hpp"

#include <cmath>
#include <numbers>

#include "bench.hpp"
#include "exc/control/modes.hpp"

namespace exc::bench {
namespace {
constexpr std::array<const char*, 4> kSensorName{"boom", "stick", "bucket", "cab"};
}  // namespace

TeleopRunResult run_teleop_sines(LockstepRig& rig, std::int64_t cycles, double period_s,
                                 const TeleopSines& sines,
                                 const std::function<void(std::int64_t, double)>& on_cycle) {
  TeleopRunResult r;
  const double two_pi = 2.0 * std::numbers::pi;
  int rearm = 0;
  const std::int64_t t0 = monotonic_ns();
  for (std::int64_t i = 0; i < cycles; ++i) {
    const double t = static_cast<double>(i) * period_s;
    const control::SupervisorOutput& sup = rig.loop.supervision();
    if (rearm == 0 && sup.fault != control::Fault::kNone) {
      ++r.faults;
      std::string why = control::to_string(sup.fault);
      if (sup.fault_joint >= 0 && sup.fault_joint < 4)
        why += " (" + std::string(kSensorName[static_cast<std::size_t>(sup.fault_joint)]) + ")";
      ++r.reasons[why];
      rearm = 1;
    }
    if (rearm > 0) {
      // 3 cycles deadman released, then pressed with the enable request.
      if (rearm <= 3) {
        rig.commands.teleop({0, 0, 0}, false);
      } else {
        rig.commands.teleop({0, 0, 0}, true);
        if (rearm == 4) rig.commands.task(lcm::TaskKind::kEnable);
      }
      rearm = rearm >= 8 ? 0 : rearm + 1;
    } else {
      std::array<double, 3> axes{};
      for (std::size_t j = 0; j < 3; ++j)
        axes[j] = sines.amplitude[j] * std::sin(two_pi * t / sines.period_s[j]);
      rig.commands.teleop(axes, true);
    }
    const std::int64_t c0 = monotonic_ns();
    rig.cycle_only();
    const double c = static_cast<double>(monotonic_ns() - c0) * 1e-9;
    if (on_cycle) on_cycle(i, c);
    if (!rig.neutral()) ++r.moving_cycles;
    rig.runner.finish_period();
  }
  r.wall_s = static_cast<double>(monotonic_ns() - t0) * 1e-9;
  return r;
}

std::string fault_list(const std::map<std::string, int>& reasons) {
  std::string list;
  for (const auto& [why, n] : reasons) list += (list.empty() ? "" : "; ") + why + " x" + std::to_string(n);
  return list;
}

}  // namespace exc::bench
