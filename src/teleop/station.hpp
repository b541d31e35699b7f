// The operator's station without its devices: what the keys, the gamepad and the command line
// ask for, turned into the teleop sample to stream and the task commands to send.
//
//  - Motion needs the deadman (keyboard: space, see KeyboardSticks; gamepad: its deadman button).
//    Without it every axis is 0 and deadman false goes out: the daemon stops the arm.
//  - After a mode change (joint <-> Cartesian) the axes stay 0 until every lever was centred once,
//    so a held lever does not start a motion in the other mode's meaning.
//  - While the command line (':') is open the sticks and the deadman are released.
//  - Speed scale multiplies every axis; it is clamped to [speed_step, 1].
//
// Task commands: enable, disable, cancel, dig and grade with their parameters (the presets from
// the command line or typed at ':'), pause and resume (KIND_PAUSE / KIND_RESUME: the running dig
// or grade holds on its path / goes on), and a trajectory from a CSV file (parse_trajectory_csv).
// Not thread-safe; not real-time code.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "exc/task_cmd_t.hpp"
#include "input_devices.hpp"
#include "teleop_input.hpp"
#include "teleop_map.hpp"

namespace exc::teleop {

/// What the D, G and T keys send.
struct TaskPresets {
  std::optional<std::array<double, 3>> dig;    ///< x_m, z_m, depth_m
  std::optional<std::array<double, 4>> grade;  ///< x_m, z_m, slope_rad, length_m
  std::optional<exc::task_cmd_t> trajectory;   ///< from --trajectory FILE
  std::string trajectory_file;
};

class Station {
 public:
  Station(const TeleopMap& map, TaskPresets presets);

  /// Terminal input: one byte at now_ns, then end_of_read() after each read().
  void key(unsigned char c, std::int64_t now_ns);
  void end_of_read();
  /// Gamepad input: use_device() picks the numbering (js or evdev) of the DeviceMap.
  void use_device(DeviceFormat format);
  void device_event(const DeviceEvent& e);

  /// The sample to stream at now_ns.
  [[nodiscard]] TeleopSample sample(std::int64_t now_ns);
  /// Task commands asked for since the last call (kind and params set; the stream stamps them).
  [[nodiscard]] std::vector<exc::task_cmd_t> take_tasks();
  [[nodiscard]] bool quit() const noexcept { return quit_; }

  [[nodiscard]] exc::lcm::TeleopMode mode() const noexcept { return mode_; }
  [[nodiscard]] bool bucket_lock() const noexcept { return lock_; }
  [[nodiscard]] double speed() const noexcept { return speed_; }
  [[nodiscard]] Pattern pattern() const noexcept { return map_.pattern; }
  [[nodiscard]] bool waiting_for_centre() const noexcept { return centre_needed_; }
  [[nodiscard]] bool prompt_open() const noexcept { return prompt_open_; }
  [[nodiscard]] const std::string& prompt() const noexcept { return prompt_; }
  /// The newest thing the station has to say (what was sent, what was refused).
  [[nodiscard]] const std::string& message() const noexcept { return message_; }
  [[nodiscard]] const TaskPresets& presets() const noexcept { return presets_; }
  /// Replaces message() (the caller reports what became of a task command).
  void note(std::string text) { message_ = std::move(text); }

  /// Runs one command line (what ':' collects): enable | disable | cancel | pause | resume |
  /// dig X Z DEPTH | grade X Z SLOPE LENGTH | trajectory FILE | speed S | mode joint|cartesian |
  /// lock on|off | quit. Sets message().
  void command(const std::string& line);

 private:
  void act(Action a);
  void task(std::int8_t kind, std::vector<double> params, const std::string& what);

  TeleopMap map_;
  TaskPresets presets_;
  KeyboardSticks keyboard_;
  GamepadState pad_;
  exc::lcm::TeleopMode mode_ = exc::lcm::TeleopMode::kJoint;
  bool lock_ = false;
  double speed_;
  bool centre_needed_ = false;
  bool quit_ = false;
  bool prompt_open_ = false;
  std::string prompt_;
  std::string message_;
  std::vector<exc::task_cmd_t> tasks_;
};

}  // namespace exc::teleop
