#include "rig.hpp"

#include "exc/calib/lcm_link.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <utility>

#ifndef EXC_SOURCE_DIR
#define EXC_SOURCE_DIR ""
#endif
#ifndef EXC_BENCH_MACHINE_DIR
#define EXC_BENCH_MACHINE_DIR "/usr/share/excavatord/machines"
#endif

namespace exc::bench {

bool BenchCommands::read_teleop(lcm::TeleopCommand& out) noexcept {
  if (!fresh_) return false;
  out = teleop_;
  if (!streaming_) fresh_ = false;
  return true;
}

bool BenchCommands::read_task(lcm::TaskCommand& out) noexcept {
  if (head_ == tail_) return false;
  out = tasks_[head_++ % tasks_.size()];
  return true;
}

void BenchCommands::teleop(std::array<double, 3> axes, bool deadman, bool streaming, lcm::TeleopMode mode,
                           bool bucket_lock) {
  teleop_.seq++;
  teleop_.client.assign("exc-bench");
  teleop_.axes = axes;
  teleop_.deadman = deadman;
  teleop_.mode = mode;
  teleop_.bucket_lock = bucket_lock;
  fresh_ = true;
  streaming_ = streaming;
}

void BenchCommands::silence() noexcept {
  fresh_ = false;
  streaming_ = false;
}

std::int64_t BenchCommands::task(lcm::TaskKind kind, std::span<const double> params) {
  lcm::TaskCommand t;
  t.seq = ++task_seq_;
  t.client.assign("exc-bench");
  t.control_client.assign("exc-bench");
  t.kind = kind;
  t.num_params = static_cast<std::int32_t>(std::min(params.size(), t.params.size()));
  std::copy_n(params.begin(), t.num_params, t.params.begin());
  tasks_[tail_++ % tasks_.size()] = t;
  return t.seq;
}

std::int64_t machine_period_ns(const std::string& machine_file) {
  return daemon::control_period_ns(core::load_machine_config(machine_file));
}

DaemonRig::DaemonRig(const std::string& plant_file, const core::MachineConfig& m, std::uint64_t seed)
    : machine(m),
      sim(plant_file, seed),
      loop(machine, sim, commands, sink),
      runner(loop, daemon::control_period_ns(machine), sim, daemon::Pacing::kLockstep) {}

DaemonRig::DaemonRig(sim::PlantConfig plant, const core::MachineConfig& m, std::uint64_t seed)
    : machine(m),
      sim(std::move(plant), seed),
      loop(machine, sim, commands, sink),
      runner(loop, daemon::control_period_ns(machine), sim, daemon::Pacing::kLockstep) {}

bool DaemonRig::engage() {
  runner.run_s(0.3);  // an operator enables once the sensors have reported for a while
  commands.teleop({0, 0, 0}, true);
  commands.task(lcm::TaskKind::kEnable);
  runner.run_s(0.1);
  return loop.supervision().motion_allowed && loop.supervision().mode == control::Mode::kJointTeleop;
}

bool DaemonRig::daemon_neutral() const noexcept {
  const auto& d = sink.last.duty;
  return d[0] == 0.0 && d[1] == 0.0 && d[2] == 0.0;
}

bool RigLink::advance() {
  received_.clear();
  rig_.cycle();
  const lcm::ArmStateSnapshot& s = rig_.sink.last;
  if (s.seq != last_seq_) {
    last_seq_ = s.seq;
    received_.push_back(s);  // the decoded arm state the LCM link hands out too
    state_ = received_.back();
  }
  const lcm::TaskStatusSnapshot& ts = rig_.sink.status;
  if (ts.time_ns != last_status_time_ns_ && ts.time_ns != 0) {
    last_status_time_ns_ = ts.time_ns;
    exc::task_status_t msg{};
    lcm::to_lcm(ts, 0, msg);
    status_ = calib::task_status_from(msg);
  }
  const sim::Truth t = rig_.sim.truth();
  calib::SimTruth st;
  st.time_s = static_cast<double>(t.time_ns) * 1e-9;
  st.theta_rad = t.theta_rad;
  st.stick_end_m = {t.stick_end_m[0], t.stick_end_m[1]};
  st.tip_m = {t.tip_m[0], t.tip_m[1]};
  st.tip_depth_m = t.tip_depth_m;
  truth_ = st;
  return !received_.empty();
}

bool RigLink::send_teleop(const std::array<double, 3>& axes, bool deadman) {
  rig_.commands.teleop(axes, deadman, /*streaming=*/false);
  return true;
}

std::int64_t RigLink::send_task(int kind, std::span<const double> params) {
  return rig_.commands.task(static_cast<lcm::TaskKind>(kind), params);
}

std::string RigLink::describe() const {
  return "in-process daemon on the simulated plant " + rig_.sim.plant().config().name;
}

PlcRig::PlcRig(const std::string& plant_file, std::uint64_t seed, std::int64_t period_ns)
    : sim(plant_file, seed), period_ns_(period_ns) {}
PlcRig::PlcRig(sim::PlantConfig plant, std::uint64_t seed, std::int64_t period_ns)
    : sim(std::move(plant), seed), period_ns_(period_ns) {}

sim::PlantConfig plant_without_soil(const std::string& plant_file) {
  sim::PlantConfig c = sim::load_plant(plant_file);
  c.soil.cutting_n_per_m = 0.0;
  c.soil.bearing_n_per_m = 0.0;
  c.soil.damping_ns_per_m2 = 0.0;
  c.soil.model = sim::SoilModel::kNone;  // the earthmoving soil off too
  return c;
}

void PlcRig::command(const std::array<double, 3>& duty, bool enable) noexcept {
  can::PlcCommand c;
  for (std::size_t j = 0; j < 3; ++j)
    c.duty[j] = static_cast<std::int16_t>(std::lround(duty[j] * can::kDutyMax));
  c.counter = counter_;
  counter_ = static_cast<std::uint8_t>((counter_ + 1) & 0x0F);
  c.enable = enable;
  (void)sim.send(can::encode_plc_command(c));
  // Nobody reads the sensors here: empty the receive queue so it never fills.
  while (sim.drain(rx_) == rx_.size()) {
  }
}

bool PlcRig::enable() {
  command({0, 0, 0}, false);
  advance_period();
  command({0, 0, 0}, true);
  advance_period();
  return sim.plc().state() == can::PlcState::kEnabled;
}

std::string find_machine_file(const std::string& plant_name) {
  namespace fs = std::filesystem;
  const std::string file = plant_name + ".yaml";
  const std::string source_dir = EXC_SOURCE_DIR;
  for (const std::string& dir : {source_dir.empty() ? std::string() : source_dir + "/config/machines",
                                 std::string(EXC_BENCH_MACHINE_DIR)}) {
    if (dir.empty()) continue;
    std::error_code ec;
    if (fs::is_regular_file(fs::path(dir) / file, ec)) return (fs::path(dir) / file).string();
  }
  return {};
}

}  // namespace exc::bench
