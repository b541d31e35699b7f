#include "exc/sim/plc_emulator.hpp"

namespace exc::sim {

using exc::can::DecodeStatus;
using exc::can::PlcState;

PlcEmulator::PlcEmulator(std::int64_t watchdog_ns, std::int64_t status_period_ns,
                         std::int64_t status_phase_ns) noexcept
    : watchdog_ns_(watchdog_ns), period_ns_(status_period_ns), next_status_ns_(status_phase_ns) {}

void PlcEmulator::go_neutral(PlcState s) noexcept {
  state_ = s;
  duty_ = {0, 0, 0};
}

void PlcEmulator::on_frame(const exc::can::CanFrame& frame, std::int64_t now_ns) noexcept {
  if (!frame.extended || frame.error || frame.remote) {
    ++counters_.other_id;
    return;
  }
  const exc::can::J1939Id id = exc::can::parse_id(frame.id);
  if (id.pgn != exc::can::kPgnPlcCommand || id.source != exc::can::kDaemonAddress) {
    ++counters_.other_id;
    return;
  }
  exc::can::PlcCommand cmd;
  if (exc::can::decode_plc_command(frame, cmd) != DecodeStatus::kOk) {
    ++counters_.bad_frame;
    return;
  }
  if (!alive_.accept(cmd.counter)) {
    ++counters_.stale_counter;
    return;
  }
  ++counters_.valid;
  last_valid_ns_ = now_ns;
  const bool edge = cmd.enable && !last_enable_;
  last_enable_ = cmd.enable;
  if (estop_) return;
  switch (state_) {
    case PlcState::kNeutral:
    case PlcState::kWatchdogTripped:
      if (edge) {
        state_ = PlcState::kEnabled;
        duty_ = cmd.duty;
      }
      break;
    case PlcState::kEnabled:
      if (cmd.enable) {
        duty_ = cmd.duty;
      } else {
        go_neutral(PlcState::kNeutral);
      }
      break;
    case PlcState::kEStop:
      break;
  }
}

bool PlcEmulator::update(std::int64_t now_ns, exc::can::CanFrame& status) noexcept {
  if (state_ == PlcState::kEnabled && now_ns - last_valid_ns_ >= watchdog_ns_) {
    go_neutral(PlcState::kWatchdogTripped);
    ++counters_.watchdog_trips;
  }
  if (now_ns < next_status_ns_) return false;
  next_status_ns_ += period_ns_;
  exc::can::PlcStatus s;
  s.state = state_;
  s.operator_lever = lever_;
  s.estop_input = estop_;
  s.key_on = key_on_;
  s.boom_duty_echo = duty_[0];
  s.stick_duty_echo = duty_[1];
  s.counter = status_counter_++;
  status = exc::can::encode_plc_status(s);
  status.timestamp_ns = now_ns;
  return true;
}

std::array<double, 3> PlcEmulator::applied_duty() const noexcept {
  if (state_ != PlcState::kEnabled) return {0.0, 0.0, 0.0};
  return {duty_[0] / 1000.0, duty_[1] / 1000.0, duty_[2] / 1000.0};
}

void PlcEmulator::set_estop(bool pressed) noexcept {
  if (pressed && !estop_) go_neutral(PlcState::kEStop);
  if (!pressed && estop_) go_neutral(PlcState::kNeutral);
  estop_ = pressed;
}

}  // namespace exc::sim
