// exc-teleop input sources (see teleop_input.hpp).
#include "teleop_input.hpp"

#include "exc/core/decimal.hpp"
#include "exc/core/file_input.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace exc::teleop {

namespace {
constexpr double kMaxScriptTimeS = 86400.0;  ///< a script's last time at most a day [s]
}  // namespace

using exc::lcm::TeleopMode;

namespace {

// The one number grammar (exc/core/decimal.hpp): strtod took hex (`0x6` = 6.0), hex floats and
// subnormals that every other reader refuses.
bool parse_double(const std::string& s, double& out) {
  return core::parse_decimal_ok(s, out);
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
    // A script longer than a day is a typing error, and past ~1e15 s a time no longer changes by
    // a second (the fuzzer's 6.7e43 s made "one second after the end" the end itself).
    if (!parse_double(w[0], step.t_s) || step.t_s < 0 || step.t_s > kMaxScriptTimeS) {
      error = where() + "t_s '" + w[0] + "' is not a time in [0, 86400] seconds";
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

bool parse_task(const std::vector<std::string>& args, exc::task_cmd_t& msg, std::string& error) {
  constexpr const char* kKinds = "enable|disable|cancel|pause|resume|dig|grade|trajectory";
  if (args.empty()) {
    error = std::string("task: expected ") + kKinds;
    return false;
  }
  const std::string& kind = args[0];
  std::size_t expect = 0;
  const char* usage = "";
  if (kind == "enable") {
    msg.kind = exc::task_cmd_t::KIND_ENABLE;
  } else if (kind == "disable") {
    msg.kind = exc::task_cmd_t::KIND_DISABLE;
  } else if (kind == "cancel") {
    msg.kind = exc::task_cmd_t::KIND_CANCEL;
  } else if (kind == "pause") {
    msg.kind = exc::task_cmd_t::KIND_PAUSE;
  } else if (kind == "resume") {
    msg.kind = exc::task_cmd_t::KIND_RESUME;
  } else if (kind == "dig") {
    msg.kind = exc::task_cmd_t::KIND_DIG;
    expect = 3;
    usage = " X_M Z_M DEPTH_M";
  } else if (kind == "grade") {
    msg.kind = exc::task_cmd_t::KIND_GRADE;
    expect = 4;
    usage = " X_M Z_M SLOPE_RAD LENGTH_M";
  } else if (kind == "trajectory") {
    msg.kind = exc::task_cmd_t::KIND_TRAJECTORY;
    expect = args.size() - 1;  // checked below: 4 per waypoint
  } else {
    error = "task: unknown kind '" + kind + "' (" + kKinds + ")";
    return false;
  }
  if (args.size() - 1 != expect) {
    error = "task: usage: " + kind + usage;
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

bool parse_trajectory_csv(std::istream& in, const std::string& filename, exc::task_cmd_t& msg,
                          std::string& error) {
  msg = exc::task_cmd_t{};
  msg.kind = exc::task_cmd_t::KIND_TRAJECTORY;
  std::string line;
  bool data_seen = false;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string where = filename + ":" + std::to_string(number) + ": ";
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<std::string> fields;
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) {
      const auto b = cell.find_first_not_of(" \t");
      const auto e = cell.find_last_not_of(" \t");
      fields.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
    }
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    if (!data_seen && fields.size() == 4 && fields[0] == "t_s" && fields[1] == "theta_boom_rad" &&
        fields[2] == "theta_stick_rad" && fields[3] == "theta_bucket_rad")
      continue;  // the header
    data_seen = true;
    if (fields.size() != 4) {
      error = where + "expected 4 fields 't_s,theta_boom_rad,theta_stick_rad,theta_bucket_rad', found " +
              std::to_string(fields.size());
      return false;
    }
    static const char* const names[] = {"t_s", "theta_boom_rad", "theta_stick_rad", "theta_bucket_rad"};
    double v[4];
    for (std::size_t i = 0; i < 4; ++i) {
      if (!parse_double(fields[i], v[i])) {
        error = where + names[i] + " '" + fields[i] + "' is not a finite number";
        return false;
      }
    }
    if (v[0] < 0) {
      error = where + "t_s " + fields[0] + " is negative";
      return false;
    }
    if (!msg.params.empty() && v[0] <= msg.params[msg.params.size() - 4]) {
      error = where + "t_s " + fields[0] + " is not after the previous waypoint's";
      return false;
    }
    if (msg.params.size() / 4 >= exc::lcm::kMaxWaypoints) {
      error =
          where + "more than " + std::to_string(exc::lcm::kMaxWaypoints) + " waypoints (task_cmd_t's limit)";
      return false;
    }
    msg.params.insert(msg.params.end(), v, v + 4);
  }
  if (msg.params.empty()) {
    error = filename + ": no waypoints";
    return false;
  }
  msg.num_params = static_cast<std::int16_t>(msg.params.size());
  exc::task_cmd_t probe = msg;
  probe.seq = 1;
  probe.client_id = "x";
  exc::lcm::TaskCommand out;
  if (const char* why = exc::lcm::to_task_command(probe, out)) {
    error = filename + ": " + why;
    return false;
  }
  return true;
}

namespace {
/// The text of a script or trajectory file, or false with error = "FILE: what is wrong".
bool read_bounded(const std::string& path, std::uint64_t max_bytes, const char* what, std::string& text,
                  std::string& error) {
  try {
    text = core::read_text_file(path, max_bytes, kMaxInputLineBytes, what);
    return true;
  } catch (const core::FileInputError& e) {
    error = e.what();
    return false;
  }
}
}  // namespace

bool load_script_file(const std::string& path, std::vector<ScriptStep>& steps, std::string& error) {
  std::string text;
  if (!read_bounded(path, kMaxScriptBytes, "teleop script", text, error)) return false;
  std::istringstream in(text);
  return parse_script(in, path, steps, error);
}

bool load_trajectory_file(const std::string& path, exc::task_cmd_t& msg, std::string& error) {
  std::string text;
  if (!read_bounded(path, kMaxTrajectoryBytes, "trajectory file", text, error)) return false;
  std::istringstream in(text);
  return parse_trajectory_csv(in, path, msg, error);
}

}  // namespace exc::teleop
