// exc-teleop input sources (see teleop_input.hpp).
#include "teleop_input.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace exc::teleop {

using exc::lcm::TeleopMode;

namespace {

bool parse_double(const std::string& s, double& out) {
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(out);
}

bool parse_flag(const std::string& s, bool& out) {
  if (s == "0")
    out = false;
  else if (s == "1")
    out = true;
  else
    return false;
  return true;
}

TeleopMode toggled(TeleopMode m) {
  return m == TeleopMode::kJoint ? TeleopMode::kCartesian : TeleopMode::kJoint;
}

}  // namespace

bool parse_script(std::istream& in, const std::string& filename, std::vector<ScriptStep>& steps,
                  std::string& error) {
  steps.clear();
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const auto where = [&] { return filename + ":" + std::to_string(number) + ": "; };
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string x; words >> x;) w.push_back(x);
    if (w.empty()) continue;
    if (w.size() != 7) {
      error =
          where() + "expected 7 fields 't_s mode a1 a2 a3 lock deadman', found " + std::to_string(w.size());
      return false;
    }
    ScriptStep step;
    if (!parse_double(w[0], step.t_s) || step.t_s < 0) {
      error = where() + "t_s '" + w[0] + "' is not a time >= 0 in seconds";
      return false;
    }
    if (!steps.empty() && step.t_s < steps.back().t_s) {
      error = where() + "t_s " + w[0] + " is before the previous line's";
      return false;
    }
    if (w[1] == "joint" || w[1] == "j") {
      step.sample.mode = TeleopMode::kJoint;
    } else if (w[1] == "cartesian" || w[1] == "c") {
      step.sample.mode = TeleopMode::kCartesian;
    } else {
      error = where() + "mode '" + w[1] + "' is not joint|cartesian|j|c";
      return false;
    }
    for (std::size_t i = 0; i < 3; ++i) {
      double& a = step.sample.axes[i];
      if (!parse_double(w[2 + i], a) || a < -1.0 || a > 1.0) {
        error = where() + "axis a" + std::to_string(i + 1) + " '" + w[2 + i] + "' is not a number in [-1, 1]";
        return false;
      }
    }
    if (!parse_flag(w[5], step.sample.bucket_lock)) {
      error = where() + "lock '" + w[5] + "' is not 0 or 1";
      return false;
    }
    if (!parse_flag(w[6], step.sample.deadman)) {
      error = where() + "deadman '" + w[6] + "' is not 0 or 1";
      return false;
    }
    steps.push_back(step);
  }
  if (steps.empty()) {
    error = filename + ": no script lines";
    return false;
  }
  return true;
}

std::optional<TeleopSample> sample_at(const std::vector<ScriptStep>& steps, double t_s) {
  if (steps.empty() || t_s > steps.back().t_s) return std::nullopt;
  const auto after = std::upper_bound(steps.begin(), steps.end(), t_s,
                                      [](double t, const ScriptStep& s) { return t < s.t_s; });
  if (after == steps.begin()) return TeleopSample{};
  return std::prev(after)->sample;
}

bool KeyboardMapper::key(char c, std::int64_t now_ns) {
  const auto bump = [&](std::size_t axis, double delta) {
    s_.axes[axis] = std::clamp(s_.axes[axis] + delta, -1.0, 1.0);
  };
  switch (c) {
    case 'w':
      bump(0, kStep);
      break;
    case 's':
      bump(0, -kStep);
      break;
    case 'e':
      bump(1, kStep);
      break;
    case 'd':
      bump(1, -kStep);
      break;
    case 'r':
      bump(2, kStep);
      break;
    case 'f':
      bump(2, -kStep);
      break;
    case 'x':
      s_.axes = {};
      break;
    case 'm':
      s_.mode = toggled(s_.mode);
      s_.axes = {};  // axes mean different things in the two modes
      break;
    case 'b':
      s_.bucket_lock = !s_.bucket_lock;
      break;
    case ' ':
      if (hold_ns_ > 0) {
        deadman_until_ns_ = now_ns + hold_ns_;
        s_.deadman = true;
      } else {
        s_.deadman = !s_.deadman;
        if (!s_.deadman) s_.axes = {};
      }
      break;
    case 'q':
    case 3:   // Ctrl-C in raw mode
    case 27:  // Esc
      return false;
    default:
      break;
  }
  return true;
}

TeleopSample KeyboardMapper::sample(std::int64_t now_ns) {
  if (hold_ns_ > 0 && s_.deadman && now_ns >= deadman_until_ns_) {
    s_.deadman = false;
    s_.axes = {};
  }
  return s_;
}

const char* KeyboardMapper::help() noexcept {
  return "keys: w/s a1+/-  e/d a2+/-  r/f a3+/-  x zero  m joint/cartesian  b bucket lock  "
         "space deadman  q quit";
}

bool parse_axis_map(const std::string& text, JoystickMap& map, std::string& error) {
  std::istringstream in(text);
  std::string item;
  for (std::size_t i = 0; i < 3; ++i) {
    if (!std::getline(in, item, ',') || item.empty()) {
      error = "--js-axes '" + text + "': expected three comma-separated axis numbers, e.g. -1,-4,3";
      return false;
    }
    const bool inv = item[0] == '-';
    const std::string digits = inv ? item.substr(1) : item;
    if (digits.empty() || digits.size() > 2 || !std::all_of(digits.begin(), digits.end(), ::isdigit)) {
      error = "--js-axes '" + text + "': '" + item + "' is not an axis number";
      return false;
    }
    map.axis[i] = std::atoi(digits.c_str());
    map.invert[i] = inv;
  }
  if (std::getline(in, item)) {
    error = "--js-axes '" + text + "': more than three axes";
    return false;
  }
  return true;
}

void JoystickMapper::event(const js_event& e) {
  const auto type = static_cast<unsigned>(e.type & ~JS_EVENT_INIT);
  if (type == JS_EVENT_AXIS) {
    for (std::size_t i = 0; i < 3; ++i) {
      if (map_.axis[i] != e.number) continue;
      double v = std::clamp(static_cast<double>(e.value) / 32767.0, -1.0, 1.0);
      if (map_.invert[i]) v = -v;
      // Dead zone, rescaled so the output is continuous and still reaches +-1.
      const double mag = std::abs(v);
      raw_[i] = mag <= map_.deadzone ? 0.0 : std::copysign((mag - map_.deadzone) / (1.0 - map_.deadzone), v);
    }
  } else if (type == JS_EVENT_BUTTON) {
    const bool pressed = e.value != 0;
    const bool init = (e.type & JS_EVENT_INIT) != 0;
    if (e.number == map_.deadman_button) s_.deadman = pressed;
    // Toggles fire on a real press only, not on the device's initial-state report.
    if (pressed && !init && e.number == map_.mode_button) s_.mode = toggled(s_.mode);
    if (pressed && !init && e.number == map_.lock_button) s_.bucket_lock = !s_.bucket_lock;
  }
}

TeleopSample JoystickMapper::sample() const {
  TeleopSample out = s_;
  out.axes = s_.deadman ? raw_ : std::array<double, 3>{};
  return out;
}

bool parse_task(const std::vector<std::string>& args, exc::task_cmd_t& msg, std::string& error) {
  if (args.empty()) {
    error = "task: expected enable|disable|cancel|dig|grade|trajectory";
    return false;
  }
  const std::string& kind = args[0];
  std::size_t expect = 0;
  if (kind == "enable") {
    msg.kind = exc::task_cmd_t::KIND_ENABLE;
  } else if (kind == "disable") {
    msg.kind = exc::task_cmd_t::KIND_DISABLE;
  } else if (kind == "cancel") {
    msg.kind = exc::task_cmd_t::KIND_CANCEL;
  } else if (kind == "dig") {
    msg.kind = exc::task_cmd_t::KIND_DIG;
    expect = 3;
  } else if (kind == "grade") {
    msg.kind = exc::task_cmd_t::KIND_GRADE;
    expect = 4;
  } else if (kind == "trajectory") {
    msg.kind = exc::task_cmd_t::KIND_TRAJECTORY;
    expect = args.size() - 1;  // checked below: 4 per waypoint
  } else {
    error = "task: unknown kind '" + kind + "' (enable|disable|cancel|dig|grade|trajectory)";
    return false;
  }
  static const char* const usage[] = {"",
                                      "enable",
                                      "disable",
                                      "cancel",
                                      "dig X_M Z_M DEPTH_M",
                                      "grade X_M Z_M SLOPE_RAD LENGTH_M",
                                      "trajectory T_S TH1 TH2 TH3 ..."};
  if (args.size() - 1 != expect) {
    error = std::string("task: usage: ") + usage[msg.kind];
    return false;
  }
  msg.params.clear();
  for (std::size_t i = 1; i < args.size(); ++i) {
    double v = 0;
    if (!parse_double(args[i], v)) {
      error = "task " + kind + ": argument " + std::to_string(i) + " '" + args[i] + "' is not a number";
      return false;
    }
    msg.params.push_back(v);
  }
  msg.num_params = static_cast<std::int16_t>(std::min<std::size_t>(msg.params.size(), 32767));
  // Same rules as the daemon applies, so a bad command fails here with a message, not silently there.
  exc::task_cmd_t probe = msg;
  probe.seq = 1;
  probe.client_id = "x";
  exc::lcm::TaskCommand out;
  if (const char* why = exc::lcm::to_task_command(probe, out)) {
    error = "task " + kind + ": " + why;
    return false;
  }
  return true;
}

}  // namespace exc::teleop
