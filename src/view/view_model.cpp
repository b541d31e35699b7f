// exc-view's frame (see view_model.hpp).
#include "view_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

namespace exc::view {
namespace {

using nlohmann::json;

/// NaN and infinities have no JSON number: null ("no value"), which the page shows as "--".
json num(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

template <std::size_t N>
json nums(const double (&a)[N]) {
  json out = json::array();
  for (double v : a) out.push_back(num(v));
  return out;
}

template <std::size_t N>
json nums(const std::array<double, N>& a) {
  json out = json::array();
  for (double v : a) out.push_back(num(v));
  return out;
}

json state_json(const exc::lcm::ArmStateSnapshot& s) {
  json health = json::array();
  for (std::int8_t h : s.sensor_health) health.push_back(h);
  return {{"time_ns", s.time_ns},
          {"seq", s.seq},
          {"theta", nums(s.theta)},
          {"stick_end", {num(s.stick_end_x), num(s.stick_end_z)}},
          {"tip", {num(s.tip_x), num(s.tip_z)}},
          {"bucket_angle", num(s.bucket_angle)},
          {"duty", nums(s.duty)},
          {"mode", s.mode},
          {"mode_name", teleop::mode_name(s.mode)},
          {"enabled", s.enabled},
          {"bucket_lock", s.bucket_lock},
          {"fault_code", s.fault_code},
          {"fault_text", std::string(s.fault_text_view())},
          // A latched fault (the machine neutral until an explicit enable) against a reason the
          // arm may not move this cycle (deadman released, not enabled): the page shows them apart.
          {"fault_latched", s.mode == exc::arm_state_t::MODE_FAULT},
          {"sensor_health", health},
          {"sensor_age_s", nums(s.sensor_age_s)},
          {"plc_state", s.plc_state}};
}

json task_json(const exc::task_status_t& t, bool paused) {
  return {{"task_seq", t.task_seq},
          {"kind", teleop::task_kind_name(t.kind)},
          {"state", teleop::task_state_name(t.state)},
          {"progress", num(t.progress)},
          {"message", t.message},
          {"control_client", t.control_client},
          {"paused", paused}};
}

json guidance_json(const exc::guidance_t& g) {
  json x = json::array(), z = json::array();
  const int n = std::clamp<int>(g.design_points, 0, 8);
  for (int i = 0; i < n; ++i) {
    x.push_back(num(g.design_x[i]));
    z.push_back(num(g.design_z[i]));
  }
  return {{"time_ns", g.time_ns},
          {"boom_m", num(g.boom_m)},
          {"stick_m", num(g.stick_m)},
          {"bucket_tip_m", num(g.bucket_tip_m)},
          {"workspace",
           {{"x_min", num(g.workspace_x_min)},
            {"x_max", num(g.workspace_x_max)},
            {"z_min", num(g.workspace_z_min)},
            {"z_max", num(g.workspace_z_max)}}},
          {"efence",
           {{"enabled", g.efence_enabled},
            {"near", num(g.efence_near_wall)},
            {"far", num(g.efence_far_wall)},
            {"floor", num(g.efence_floor)},
            {"ceiling", num(g.efence_ceiling)}}},
          {"design", {{"kind", g.design_kind}, {"task_seq", g.design_task_seq}, {"x", x}, {"z", z}}},
          {"cut_fill_m", num(g.cut_fill_m)},
          {"bucket_target_rad", num(g.bucket_target_rad)},
          {"phase", g.phase},
          {"phase_name", g.phase_name},
          {"limit_bits", g.limit_bits},
          {"limit_text", g.limit_text},
          {"limit_distance_m", num(g.limit_distance_m)},
          {"limit_nearest", g.limit_nearest},
          {"stop_rule", g.stop_rule}};
}

}  // namespace

void ViewModel::on_state(const exc::arm_state_t& m, std::int64_t now_ns) {
  status_.on_state(m, now_ns);
}

void ViewModel::on_task(const exc::task_status_t& m, std::int64_t now_ns) {
  status_.on_task(m, now_ns);
}

void ViewModel::on_guidance(const exc::guidance_t& m, std::int64_t /*now_ns*/) {
  if (m.version != exc::guidance_t::GUIDANCE_VERSION) {
    ++guidance_refused_;
    return;
  }
  if (guidance_ && m.seq <= guidance_->seq && m.time_ns <= guidance_->time_ns) return;  // late datagram
  guidance_ = m;
}

std::string ViewModel::frame_json(std::int64_t now_ns) const {
  json f;
  f["rx_age_s"] = num(status_.link_age_s(now_ns));
  f["link"] = teleop::to_string(status_.link(now_ns));
  f["states"] = status_.states();
  f["states_lost"] = status_.states_lost();
  f["guidance_refused"] = guidance_refused_;
  f["state"] = status_.state() ? state_json(*status_.state()) : json(nullptr);
  f["task"] = status_.task() ? task_json(*status_.task(), status_.task_paused()) : json(nullptr);
  f["guidance"] = guidance_ ? guidance_json(*guidance_) : json(nullptr);
  json trail = json::array();
  // Every kTrailStride-th point (and the newest): the page keeps its own trail from the frames'
  // tips, this only seeds a page opened mid-task, so it need not cost 400 points a frame.
  const auto& t = status_.trail();
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (i % kTrailStride == 0 || i + 1 == t.size()) trail.push_back({t[i].first, t[i].second});
  }
  f["trail"] = std::move(trail);
  return f.dump();
}

}  // namespace exc::view
