// The one lock-step rig (exc/rig/lockstep_rig.hpp).
#include "exc/rig/lockstep_rig.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "exc/calib/lcm_link.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/rig/plant_source.hpp"

namespace exc::rig {

bool InjectedCommands::read_teleop(lcm::TeleopCommand& out) noexcept {
  if (!fresh_) return false;
  out = teleop_;
  if (!streaming_) fresh_ = false;
  return true;
}

bool InjectedCommands::read_task(lcm::TaskCommand& out) noexcept {
  if (head_ == tail_) return false;
  out = tasks_[head_++ % tasks_.size()];
  return true;
}

void InjectedCommands::teleop(std::array<double, 3> axes, bool deadman, bool streaming, lcm::TeleopMode mode,
                              bool bucket_lock) {
  teleop_.seq++;
  teleop_.client.assign(client_);
  teleop_.axes = axes;
  teleop_.deadman = deadman;
  teleop_.mode = mode;
  teleop_.bucket_lock = bucket_lock;
  fresh_ = true;
  streaming_ = streaming;
}

void InjectedCommands::silence() noexcept {
  fresh_ = false;
  streaming_ = false;
}

std::int64_t InjectedCommands::task(lcm::TaskKind kind, std::span<const double> params) {
  lcm::TaskCommand t;
  t.seq = ++task_seq_;
  t.client.assign(client_);
  t.control_client.assign(client_);
  t.kind = kind;
  t.num_params = static_cast<std::int32_t>(std::min(params.size(), t.params.size()));
  std::copy_n(params.begin(), t.num_params, t.params.begin());
  tasks_[tail_++ % tasks_.size()] = t;
  return t.seq;
}

std::int64_t machine_period_ns(const std::string& machine_file) {
  return daemon::control_period_ns(core::load_machine_config(machine_file));
}

// The loop's bus, command source and state sink as the options ask (the rig's own by default).
namespace {
can::CanBus& bus_of(sim::SimBus& sim, TapBus& tap, const RigOptions& o) {
  return o.tap_plc_frames ? static_cast<can::CanBus&>(tap) : static_cast<can::CanBus&>(sim);
}
}  // namespace

// Four constructors, one member list each: a SimBus is built in place (neither copied nor moved),
// from a plant file or a PlantConfig, and the machine file may be made from that SimBus.
LockstepRig::LockstepRig(const std::string& plant_file, const core::MachineConfig& m, std::uint64_t seed,
                         RigOptions o)
    : sim(plant_file, seed),
      machine(m),
      tap(sim),
      commands(o.client),
      loop(machine, bus_of(sim, tap, o), o.source ? *o.source : commands, o.sink ? *o.sink : sink),
      runner(loop, daemon::control_period_ns(machine), sim, daemon::Pacing::kLockstep) {}

LockstepRig::LockstepRig(sim::PlantConfig plant, const core::MachineConfig& m, std::uint64_t seed,
                         RigOptions o)
    : sim(std::move(plant), seed),
      machine(m),
      tap(sim),
      commands(o.client),
      loop(machine, bus_of(sim, tap, o), o.source ? *o.source : commands, o.sink ? *o.sink : sink),
      runner(loop, daemon::control_period_ns(machine), sim, daemon::Pacing::kLockstep) {}

LockstepRig::LockstepRig(const std::string& plant_file, std::uint64_t seed, const MachineFor& machine_for,
                         RigOptions o)
    : sim(plant_file, seed),
      machine(machine_for(sim)),
      tap(sim),
      commands(o.client),
      loop(machine, bus_of(sim, tap, o), o.source ? *o.source : commands, o.sink ? *o.sink : sink),
      runner(loop, daemon::control_period_ns(machine), sim, daemon::Pacing::kLockstep) {}

LockstepRig::LockstepRig(sim::PlantConfig plant, std::uint64_t seed, const MachineFor& machine_for,
                         RigOptions o)
    : sim(std::move(plant), seed),
      machine(machine_for(sim)),
      tap(sim),
      commands(o.client),
      loop(machine, bus_of(sim, tap, o), o.source ? *o.source : commands, o.sink ? *o.sink : sink),
      runner(loop, daemon::control_period_ns(machine), sim, daemon::Pacing::kLockstep) {}

bool LockstepRig::engage() {
  runner.run_s(0.3);  // an operator enables once the sensors have reported for a while
  commands.teleop({0, 0, 0}, true);
  commands.task(lcm::TaskKind::kEnable);
  runner.run_s(0.1);
  return loop.supervision().motion_allowed && loop.supervision().mode == control::Mode::kJointTeleop;
}

bool LockstepRig::neutral() const noexcept {
  const auto& d = sink.last_state.duty;
  return d[0] == 0.0 && d[1] == 0.0 && d[2] == 0.0;
}

bool RigLink::advance() {
  received_.clear();
  rig_.cycle();
  const lcm::ArmStateSnapshot& s = rig_.sink.last_state;
  if (s.seq != last_seq_) {
    last_seq_ = s.seq;
    received_.push_back(s);  // the decoded arm state the LCM link hands out too
    state_ = received_.back();
  }
  const lcm::TaskStatusSnapshot& ts = rig_.sink.last_status;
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
  return without_soil(sim::load_plant(plant_file));
}

void send_plc_command(can::CanBus& bus, const std::array<double, 3>& duty, bool enable,
                      std::uint8_t& counter) noexcept {
  can::PlcCommand c;
  for (std::size_t j = 0; j < 3; ++j)
    c.duty[j] = static_cast<std::int16_t>(std::lround(duty[j] * can::kDutyMax));
  c.counter = counter;
  counter = static_cast<std::uint8_t>((counter + 1) & 0x0F);
  c.enable = enable;
  (void)bus.send(can::encode_plc_command(c));
}

void PlcRig::command(const std::array<double, 3>& duty, bool enable) noexcept {
  send_plc_command(sim, duty, enable, counter_);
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

can::IoStatus TapBus::send(const can::CanFrame& f) noexcept {
  can::PlcCommand c;
  if (can::decode_plc_command(f, c) == can::DecodeStatus::kOk) {
    last_duty = c.duty;
    ++commands;
  }
  return sim_.send(f);
}

WireStation::WireStation(lcm::NanoClock clock)
    : transport("memq://"),
      key(lcm::Key::generate()),
      rx(transport, key, lcm::ReceiverConfig{}, std::move(clock)),
      io(rx) {}

WireRig::WireRig(std::uint64_t seed, const MachineFor& machine_for)
    : WireStation([this] { return sim.now_ns(); }),
      LockstepRig(sim::default_plant_path(), seed, machine_for,
                  RigOptions{.client = "station", .tap_plc_frames = true, .source = &io, .sink = &io}) {}

std::int64_t WireRig::next_seq() {
  const std::int64_t s = std::max(last_seq + 1, io.state.time_ns / 1000);
  last_seq = s;
  return s;
}

exc::task_cmd_t WireRig::signed_task(std::int8_t kind, std::vector<double> p, const char* client) {
  exc::task_cmd_t m{};
  m.seq = next_seq();
  m.client_id = client;
  m.session_id = rx.session_id();
  m.daemon_time_ns = io.state.time_ns;
  m.kind = kind;
  m.num_params = static_cast<std::int16_t>(p.size());
  m.params = std::move(p);
  lcm::sign(key, lcm::kTaskChannel, m);
  return m;
}

void WireRig::send(const exc::task_cmd_t& m) {
  if (!lcm::publish_message(transport, lcm::kTaskChannel, m))
    throw std::runtime_error("WireRig: memq:// refused a task_cmd_t");
}

void WireRig::teleop_deadman() {
  exc::teleop_cmd_t m{};
  m.seq = next_seq();
  m.client_id = "station";
  m.session_id = rx.session_id();
  m.daemon_time_ns = io.state.time_ns;
  m.mode = exc::teleop_cmd_t::MODE_JOINT;
  m.deadman = true;
  lcm::sign(key, lcm::kTeleopChannel, m);
  if (!lcm::publish_message(transport, lcm::kTeleopChannel, m))
    throw std::runtime_error("WireRig: memq:// refused a teleop_cmd_t");
}

void WireRig::cycle() {
  teleop_deadman();
  while (rx.poll(0) > 0) {
  }
  runner.step();
}

void WireRig::run_s(double s) {
  cycles(static_cast<int>(std::lround(s / runner.period_s())));
}

void WireRig::engage() {
  runner.run_s(0.3);  // the sensors report
  cycle();            // EXC_STATE heard: the station knows the daemon time
  task(exc::task_cmd_t::KIND_ENABLE);
  cycles(10);
}

}  // namespace exc::rig
