// exc-teleop's status model (see status_model.hpp).
#include "status_model.hpp"

#include <cmath>
#include <string_view>

#include "exc/task_cmd_t.hpp"

namespace exc::teleop {
namespace {}  // namespace

const char* to_string(LinkHealth h) noexcept {
  switch (h) {
    case LinkHealth::kOk:
      return "OK";
    case LinkHealth::kLate:
      return "LATE";
    case LinkHealth::kLost:
      return "LOST";
    case LinkHealth::kNone:
      break;
  }
  return "NONE";
}

void StatusModel::on_state(const exc::arm_state_t& m, std::int64_t now_ns) {
  // A seq gap is lost messages; a new session (daemon restart) starts counting afresh.
  if (state_ && state_->session_id == m.session_id && m.seq > state_->seq + 1)
    lost_ += m.seq - state_->seq - 1;
  if (state_ && state_->session_id == m.session_id && m.seq <= state_->seq) return;  // late datagram
  state_ = exc::lcm::from_lcm(m);
  state_rx_ns_ = now_ns;
  ++states_;
  if (std::isfinite(m.tip_x) && std::isfinite(m.tip_z)) {
    trail_.emplace_back(m.tip_x, m.tip_z);
    if (trail_.size() > kTrail) trail_.pop_front();
  }
}

void StatusModel::on_task(const exc::task_status_t& m, std::int64_t /*now_ns*/) {
  task_ = m;
  // A status about an automation command names the task; one about a command on a running task
  // (pause, resume, cancel) is about that task, unless it refuses the command.
  const bool active =
      m.state == exc::task_status_t::STATE_ACCEPTED || m.state == exc::task_status_t::STATE_RUNNING;
  if (is_automation_kind(m.kind)) {
    automation_ = {m.kind, m.task_seq};
    automation_active_ = active;
    about_ = false;  // it names itself
    return;
  }
  about_ = automation_active_ && m.state != exc::task_status_t::STATE_REJECTED;
  if (about_ && !active) automation_active_ = false;  // the task ended under this command
}

void StatusModel::on_guidance(const exc::guidance_t& m, std::int64_t /*now_ns*/) {
  if (m.version != exc::guidance_t::GUIDANCE_VERSION) return;
  acting_limit_ = m.limit_bits != 0 ? (m.limit_text.empty() ? std::string("a limit") : m.limit_text) : "";
}

bool is_automation_kind(std::int8_t kind) noexcept {
  return kind == exc::task_cmd_t::KIND_DIG || kind == exc::task_cmd_t::KIND_GRADE ||
         kind == exc::task_cmd_t::KIND_TRAJECTORY || kind == exc::task_cmd_t::KIND_CALIBRATION_SWEEP;
}

StopKind stop_kind(const exc::lcm::ArmStateSnapshot& s) noexcept {
  if (s.mode == exc::arm_state_t::MODE_FAULT) return StopKind::kLatched;
  return s.fault_code != 0 || !s.fault_text_view().empty() ? StopKind::kStop : StopKind::kNone;
}

const char* operator_hint(std::string_view reason) noexcept {
  // The daemon's words (exc::control::to_string(Fault), describe_fault): matched on the phrase the
  // operator reads, so a reworded reason loses its hint, never gains a wrong one.
  if (reason.find("deadman") != std::string_view::npos)
    return "hold space (the deadman) to move, and through a dig or grade";
  if (reason.find("not enabled") != std::string_view::npos) return "press E to take control";
  if (reason.find("centre") != std::string_view::npos || reason.find("center") != std::string_view::npos)
    return "let go of the sticks once";
  return "";
}

bool StatusModel::task_paused() const noexcept {
  if (!task_ || task_->state != exc::task_status_t::STATE_RUNNING) return false;
  // The daemon's words (control_loop.cpp, the task controller's "paused" phase text).
  const std::string_view msg = task_->message;
  constexpr std::string_view kPaused = ": paused";
  return msg.starts_with("pausing") ||
         (msg.size() >= kPaused.size() && msg.substr(msg.size() - kPaused.size()) == kPaused);
}

void StatusModel::on_truth(const exc::sim_truth_t& m, std::int64_t /*now_ns*/) {
  truth_ = m;
  if (SoilProfile p; soil_profile_of(m, p)) {
    on_profile(p);
    return;
  }
  if (profile_seen_) return;  // a whole profile beats the samples under the tip
  if (std::isfinite(m.tip_x) && std::isfinite(m.soil_height_at_tip) && std::abs(m.tip_x) < 1e3)
    soil_[static_cast<int>(std::lround(m.tip_x / kSoilBinM))] = m.soil_height_at_tip;
}

void StatusModel::on_profile(const SoilProfile& p) {
  profile_seen_ = true;
  soil_.clear();
  for (std::size_t k = 0; k < p.z.size(); ++k) {
    const double x = p.x0 + static_cast<double>(k) * p.dx;
    if (std::abs(x) < 1e3) soil_[static_cast<int>(std::lround(x / kSoilBinM))] = p.z[k];
  }
}

double StatusModel::link_age_s(std::int64_t now_ns) const noexcept {
  if (!state_) return -1.0;
  return static_cast<double>(now_ns - state_rx_ns_) * 1e-9;
}

LinkHealth StatusModel::link(std::int64_t now_ns) const noexcept {
  const double age = link_age_s(now_ns);
  if (age < 0) return LinkHealth::kNone;
  if (age <= kLateS) return LinkHealth::kOk;
  if (age <= kLostS) return LinkHealth::kLate;
  return LinkHealth::kLost;
}

const char* mode_name(std::int8_t mode) noexcept {
  static const char* const names[] = {"NEUTRAL", "JOINT TELEOP", "CARTESIAN TELEOP", "TRAJECTORY",
                                      "DIG",     "GRADE",        "CALIBRATION",      "FAULT"};
  return mode >= 0 && mode < 8 ? names[mode] : "?";
}

const char* task_state_name(std::int8_t state) noexcept {
  static const char* const names[] = {"IDLE",      "ACCEPTED", "RUNNING", "SUCCEEDED",
                                      "CANCELLED", "FAILED",   "REJECTED"};
  return state >= 0 && state < 7 ? names[state] : "?";
}

const char* task_kind_name(std::int8_t kind) noexcept {
  switch (kind) {
    case exc::task_cmd_t::KIND_ENABLE:
      return "ENABLE";
    case exc::task_cmd_t::KIND_DISABLE:
      return "DISABLE";
    case exc::task_cmd_t::KIND_CANCEL:
      return "CANCEL";
    case exc::task_cmd_t::KIND_DIG:
      return "DIG";
    case exc::task_cmd_t::KIND_GRADE:
      return "GRADE";
    case exc::task_cmd_t::KIND_TRAJECTORY:
      return "TRAJECTORY";
    case exc::task_cmd_t::KIND_CALIBRATION_SWEEP:
      return "CALIBRATION";
    case exc::task_cmd_t::KIND_PAUSE:
      return "PAUSE";
    case exc::task_cmd_t::KIND_RESUME:
      return "RESUME";
    default:
      break;
  }
  return kind == 0 ? "-" : "?";
}

}  // namespace exc::teleop
