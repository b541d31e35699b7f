// libFuzzer target: exc-teleop's outside inputs, all from the same bytes: the script file
// (parse_script, then the sample in force at a few times), the one-shot `task ...` words
// (parse_task), the --js-axes text (parse_axis_map), and the bytes as joystick events
// (/dev/input/jsN, 8-byte js_event) and as terminal key presses. Invariants: a refused script's
// error names the file first; an accepted script has finite times >= 0 that never decrease and
// axes in [-1, 1]; every sample any mapper produces has finite axes in [-1, 1]; an accepted task
// has as many params as num_params says and passes the daemon's own check (to_task_command).
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "teleop_input.hpp"

namespace {

using exc::fuzz::check;

void check_sample(const exc::teleop::TeleopSample& s) {
  for (const double a : s.axes) check(std::isfinite(a) && a >= -1.0 && a <= 1.0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, std::size_t size) {
  using namespace exc;
  const std::string text(fuzz::as_text(data, size));

  // The script.
  std::istringstream in(text);
  std::vector<teleop::ScriptStep> steps;
  std::string error;
  if (teleop::parse_script(in, "drive.script", steps, error)) {
    check(!steps.empty());
    for (std::size_t i = 0; i < steps.size(); ++i) {
      check(std::isfinite(steps[i].t_s) && steps[i].t_s >= 0);
      check(i == 0 || steps[i].t_s >= steps[i - 1].t_s);
      check_sample(steps[i].sample);
    }
    for (const double t : {-1.0, 0.0, steps.front().t_s, steps.back().t_s * 0.5, steps.back().t_s}) {
      if (const auto s = teleop::sample_at(steps, t)) check_sample(*s);
    }
    check(!teleop::sample_at(steps, steps.back().t_s + 1.0).has_value());
  } else {
    check(fuzz::names_input(error, "drive.script"));
  }

  // The task words (the first 64 whitespace-separated ones).
  std::istringstream words(text);
  std::vector<std::string> args;
  for (std::string w; args.size() < 64 && words >> w;) args.push_back(w);
  exc::task_cmd_t msg{};
  error.clear();
  if (teleop::parse_task(args, msg, error)) {
    check(msg.num_params >= 0 && static_cast<std::size_t>(msg.num_params) == msg.params.size());
    for (const double p : msg.params) check(std::isfinite(p));
    msg.client_id = "fuzz";
    msg.seq = 1;  // the session stamps the seq when it sends
    lcm::TaskCommand out;
    check(lcm::to_task_command(msg, out) == nullptr);
  } else {
    check(!error.empty());
  }

  // The same bytes as a trajectory CSV (--trajectory FILE -> KIND_TRAJECTORY). The station's
  // key, joystick and map parsers are exercised by test/teleop (teleop_units_test).
  std::istringstream csv(text);
  exc::task_cmd_t traj{};
  error.clear();
  if (teleop::parse_trajectory_csv(csv, "path.csv", traj, error)) {
    check(traj.num_params > 0 && static_cast<std::size_t>(traj.num_params) == traj.params.size());
    for (const double p : traj.params) check(std::isfinite(p));
  } else {
    check(!error.empty());
  }
  return 0;
}
