// exc-teleop's input sources, kept free of terminals and devices so they can be tested:
// a script player, a keyboard key mapper, a Linux joystick event mapper, and the parser of the
// one-shot `task ...` command line. All produce a TeleopSample (teleop_cmd_t's payload).
#pragma once

#include <linux/joystick.h>

#include <array>
#include <cstdint>
#include <istream>
#include <optional>
#include <string>
#include <vector>

#include "exc/lcm/messages.hpp"
#include "exc/task_cmd_t.hpp"

namespace exc::teleop {

/// What one teleop message says, before seq / client id / MAC are added.
struct TeleopSample {
  exc::lcm::TeleopMode mode = exc::lcm::TeleopMode::kJoint;
  std::array<double, 3> axes{};  ///< each in [-1, 1]
  bool bucket_lock = false;
  bool deadman = false;
};

// ---- script -----------------------------------------------------------------------------------

/// One script line: from t_s on (seconds after start), send sample.
struct ScriptStep {
  double t_s = 0;
  TeleopSample sample;
};

/// Parses lines `t_s mode a1 a2 a3 lock deadman` (mode: joint|cartesian|j|c; lock, deadman: 0|1;
/// axes in [-1, 1]; t_s >= 0 and non-decreasing; '#' starts a comment; blank lines ignored).
/// On error returns false with error = "FILE:LINE: what is wrong".
bool parse_script(std::istream& in, const std::string& filename, std::vector<ScriptStep>& steps,
                  std::string& error);

/// The sample in force t_s seconds after start: the last step with step.t_s <= t_s; before the
/// first step a neutral sample (deadman released). nullopt once t_s is past the last step.
std::optional<TeleopSample> sample_at(const std::vector<ScriptStep>& steps, double t_s);

// ---- keyboard ---------------------------------------------------------------------------------

/// Maps terminal key presses to a sample. A terminal reports presses (and auto-repeats), never
/// releases, so axes move in steps and stay until changed:
///   w/s  axis 1 +/-     e/d  axis 2 +/-     r/f  axis 3 +/-     x  all axes to 0
///   m    toggle joint/cartesian (axes to 0)  b  toggle bucket lock
///   space  deadman: toggle, or with hold mode active while space repeats (auto-repeat)
///   q, Ctrl-C, Esc  quit
/// Releasing the deadman also zeroes the axes, so motion never resumes by itself.
class KeyboardMapper {
 public:
  static constexpr double kStep = 0.25;
  /// hold_ns > 0: deadman held while space events come at most hold_ns apart; 0: toggle.
  explicit KeyboardMapper(std::int64_t hold_ns = 0) : hold_ns_(hold_ns) {}

  /// Applies one key pressed at now_ns. Returns false if the key asks to quit.
  bool key(char c, std::int64_t now_ns);
  /// The sample at now_ns (expires a held deadman).
  TeleopSample sample(std::int64_t now_ns);

  static const char* help() noexcept;

 private:
  std::int64_t hold_ns_;
  std::int64_t deadman_until_ns_ = 0;
  TeleopSample s_;
};

// ---- joystick ---------------------------------------------------------------------------------

/// Mapping of a Linux joystick (/dev/input/jsN, linux/joystick.h) onto the three axes.
struct JoystickMap {
  std::array<int, 3> axis{1, 4, 3};               ///< js axis number for a1, a2, a3
  std::array<bool, 3> invert{true, true, false};  ///< js Y axes grow downwards
  double deadzone = 0.08;                         ///< fraction of full scale ignored around 0
  int deadman_button = 0;                         ///< held = deadman
  int mode_button = 1;                            ///< press toggles joint/cartesian
  int lock_button = 2;                            ///< press toggles bucket lock
};

/// Parses "-1,-4,3" (axis numbers, '-' = inverted) into map. False + error on bad syntax.
bool parse_axis_map(const std::string& text, JoystickMap& map, std::string& error);

class JoystickMapper {
 public:
  explicit JoystickMapper(JoystickMap map = {}) : map_(map) {}
  /// Applies one event read from the device (initial-state events included).
  void event(const js_event& e);
  [[nodiscard]] TeleopSample sample() const;

 private:
  JoystickMap map_;
  std::array<double, 3> raw_{};
  TeleopSample s_;
};

// ---- one-shot task commands --------------------------------------------------------------------

/// Parses `enable | disable | cancel | dig X Z DEPTH | grade X Z SLOPE_RAD LENGTH |
/// trajectory T TH1 TH2 TH3 [T TH1 TH2 TH3 ...]` into msg.kind / num_params / params.
/// Values are checked with the daemon's own rules (exc::lcm::to_task_command).
bool parse_task(const std::vector<std::string>& args, exc::task_cmd_t& msg, std::string& error);

}  // namespace exc::teleop
