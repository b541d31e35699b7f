// The operator's station logic (see station.hpp).
#include "station.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "exc/core/decimal.hpp"
#include "exc/lcm/messages.hpp"

namespace exc::teleop {

using exc::lcm::TeleopMode;

Station::Station(const TeleopMap& map, TaskPresets presets)
    : map_(map),
      presets_(std::move(presets)),
      keyboard_(map.repeat_delay_s, map.repeat_gap_s),
      pad_(map.js),
      speed_(map.speed_scale) {}

void Station::use_device(DeviceFormat format) {
  pad_ = GamepadState(format == DeviceFormat::kEvdev ? map_.evdev : map_.js);
}

void Station::key(unsigned char c, std::int64_t now_ns) {
  if (prompt_open_) {
    // The command line owns the keyboard: nothing typed here moves the arm.
    if (c == 27) {
      prompt_open_ = false;
      prompt_.clear();
      message_ = "command line closed";
    } else if (c == '\r' || c == '\n') {
      prompt_open_ = false;
      const std::string line = prompt_;
      prompt_.clear();
      command(line);
    } else if (c == 127 || c == 8) {
      if (!prompt_.empty()) prompt_.pop_back();
    } else if (c == 3) {
      quit_ = true;
    } else if (c >= 32 && c < 127 && prompt_.size() < 70) {
      prompt_ += static_cast<char>(c);
    }
    return;
  }
  act(keyboard_.key(c, now_ns));
}

void Station::end_of_read() {
  if (!prompt_open_) act(keyboard_.end_of_read());
}

void Station::device_event(const DeviceEvent& e) {
  act(pad_.event(e));
}

void Station::act(Action a) {
  switch (a) {
    case Action::kNone:
    case Action::kEscape:
    case Action::kEnter:
    case Action::kBackspace:
      break;
    case Action::kQuit:
      quit_ = true;
      break;
    case Action::kMode:
      mode_ = mode_ == TeleopMode::kJoint ? TeleopMode::kCartesian : TeleopMode::kJoint;
      centre_needed_ = true;
      message_ = mode_ == TeleopMode::kJoint ? "joint mode" : "cartesian mode";
      break;
    case Action::kLock:
      lock_ = !lock_;
      message_ = lock_ ? "bucket lock on" : "bucket lock off";
      break;
    case Action::kSpeedUp:
    case Action::kSpeedDown: {
      const double step = a == Action::kSpeedUp ? map_.speed_step : -map_.speed_step;
      // Rounded to the step's grid so repeated presses do not drift.
      speed_ =
          std::clamp(std::round((speed_ + step) / map_.speed_step) * map_.speed_step, map_.speed_step, 1.0);
      char buf[48];
      std::snprintf(buf, sizeof(buf), "speed %.0f %%", speed_ * 100);
      message_ = buf;
      break;
    }
    case Action::kEnable:
      task(exc::task_cmd_t::KIND_ENABLE, {}, "enable");
      break;
    case Action::kDisable:
      task(exc::task_cmd_t::KIND_DISABLE, {}, "disable");
      break;
    case Action::kCancel:
      task(exc::task_cmd_t::KIND_CANCEL, {}, "cancel");
      break;
    case Action::kPause:
      command("pause");
      break;
    case Action::kResume:
      command("resume");
      break;
    case Action::kDig:
      if (presets_.dig) {
        const auto& d = *presets_.dig;
        task(exc::task_cmd_t::KIND_DIG, {d[0], d[1], d[2]}, "dig");
      } else {
        message_ = "no dig parameters: --dig X,Z,DEPTH or ':dig X Z DEPTH'";
      }
      break;
    case Action::kGrade:
      if (presets_.grade) {
        const auto& g = *presets_.grade;
        task(exc::task_cmd_t::KIND_GRADE, {g[0], g[1], g[2], g[3]}, "grade");
      } else {
        message_ = "no grade parameters: --grade X,Z,SLOPE,LENGTH or ':grade X Z SLOPE LENGTH'";
      }
      break;
    case Action::kTrajectory:
      if (presets_.trajectory) {
        tasks_.push_back(*presets_.trajectory);
        message_ = "trajectory " + presets_.trajectory_file + " (" +
                   std::to_string(presets_.trajectory->num_params / 4) + " waypoints)";
      } else {
        message_ = "no trajectory: --trajectory FILE or ':trajectory FILE'";
      }
      break;
    case Action::kPrompt:
      prompt_open_ = true;
      prompt_.clear();
      keyboard_.release_all();
      message_ = "command: enable disable cancel pause resume dig grade trajectory speed mode lock quit";
      break;
  }
}

void Station::task(std::int8_t kind, std::vector<double> params, const std::string& what) {
  exc::task_cmd_t msg{};
  msg.kind = kind;
  msg.params = std::move(params);
  msg.num_params = static_cast<std::int16_t>(msg.params.size());
  tasks_.push_back(msg);
  message_ = what;
  if (!msg.params.empty()) {
    message_ += " (";
    for (std::size_t i = 0; i < msg.params.size(); ++i) {
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%s%g", i ? ", " : "", msg.params[i]);
      message_ += buf;
    }
    message_ += ")";
  }
}

void Station::command(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> w;
  for (std::string x; in >> x;) w.push_back(x);
  if (w.empty()) {
    message_ = "";
    return;
  }
  const std::string& verb = w[0];
  // The one number grammar (exc/core/decimal.hpp), as in scripts and task words.
  const auto number = [&](const std::string& s, double& out) { return core::parse_decimal_ok(s, out); };
  if (verb == "quit" || verb == "q") {
    quit_ = true;
  } else if ((verb == "pause" || verb == "resume") && w.size() == 1) {
    task(verb == "pause" ? exc::task_cmd_t::KIND_PAUSE : exc::task_cmd_t::KIND_RESUME, {}, verb);
  } else if (verb == "speed" && w.size() == 2) {
    double s = 0;
    if (!number(w[1], s) || s <= 0 || s > 1) {
      message_ = "speed: expected a number in (0, 1]";
    } else {
      speed_ = s;
      message_ = "speed " + w[1];
    }
  } else if (verb == "mode" && w.size() == 2 && (w[1] == "joint" || w[1] == "cartesian")) {
    const TeleopMode m = w[1] == "joint" ? TeleopMode::kJoint : TeleopMode::kCartesian;
    if (m != mode_) act(Action::kMode);
  } else if (verb == "lock" && w.size() == 2 && (w[1] == "on" || w[1] == "off")) {
    if ((w[1] == "on") != lock_) act(Action::kLock);
  } else if (verb == "trajectory" && w.size() == 2) {
    exc::task_cmd_t msg{};
    std::string error;
    if (!load_trajectory_file(w[1], msg, error)) {  // bounded, a FIFO refused (file_input.hpp)
      message_ = error;
    } else {
      presets_.trajectory = msg;
      presets_.trajectory_file = w[1];
      act(Action::kTrajectory);
    }
  } else {
    exc::task_cmd_t msg{};
    std::string error;
    if (!parse_task(w, msg, error)) {
      message_ = error;
      return;
    }
    // A dig or grade typed here only sets what the D / G keys send: the command line releases the
    // deadman, and the daemon runs automation only while the deadman is held, so sending from
    // here would always fail "deadman released".
    if (msg.kind == exc::task_cmd_t::KIND_DIG || msg.kind == exc::task_cmd_t::KIND_GRADE) {
      const bool dig = msg.kind == exc::task_cmd_t::KIND_DIG;
      if (dig) {
        presets_.dig = {{msg.params[0], msg.params[1], msg.params[2]}};
      } else {
        presets_.grade = {{msg.params[0], msg.params[1], msg.params[2], msg.params[3]}};
      }
      message_ = verb + " set (";
      for (std::size_t i = 0; i < msg.params.size(); ++i) {
        char buf[32];
        std::snprintf(buf, sizeof(buf), "%s%g", i ? ", " : "", msg.params[i]);
        message_ += buf;
      }
      message_ += dig ? "): hold space and press D to start" : "): hold space and press G to start";
      return;
    }
    task(msg.kind, msg.params, verb);
  }
}

TeleopSample Station::sample(std::int64_t now_ns) {
  TeleopSample s;
  s.mode = mode_;
  s.bucket_lock = lock_;
  if (prompt_open_) return s;  // released
  const bool deadman = keyboard_.deadman(now_ns) || pad_.deadman();
  // A held key is a full lever; a stick is shaped (dead band, expo). A held key wins over the pad.
  Levers l = keyboard_.levers(now_ns);
  if (l.centred()) {
    const Levers& raw = pad_.levers();
    l = {shape_lever(raw.left_x, map_.dead_band, map_.expo),
         shape_lever(raw.left_y, map_.dead_band, map_.expo),
         shape_lever(raw.right_x, map_.dead_band, map_.expo),
         shape_lever(raw.right_y, map_.dead_band, map_.expo)};
  }
  if (centre_needed_ && l.centred()) centre_needed_ = false;
  s.deadman = deadman;
  if (!deadman || centre_needed_) return s;
  s.axes = levers_to_axes(l, map_.pattern, mode_);
  for (double& a : s.axes) a = std::clamp(a * speed_, -1.0, 1.0);
  return s;
}

std::vector<exc::task_cmd_t> Station::take_tasks() {
  std::vector<exc::task_cmd_t> out;
  out.swap(tasks_);
  return out;
}

}  // namespace exc::teleop
