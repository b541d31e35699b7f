// exc-teleop's maps: how the operator's two sticks (a gamepad's, or the keyboard's WASD / IJKL
// block standing in for them) become one teleop_cmd_t sample. docs/TELEOP.md has the tables.
//
//   device axis --(sign)--> lever in [-1, 1]   (+x = right, +y = forward, away from the operator)
//   lever --(dead band, expo)--> shaped lever   (gamepads; a held key is a full lever)
//   levers --(control pattern, mode)--> axes    (ISO or SAE; joint or Cartesian)
//   axes * speed scale, and zero without the deadman.
//
// Control patterns (the two excavator layouts, ISO 10968 / SAE J1177; the left stick's x is the
// swing, which this arm has not):
//   ISO: left y = stick (forward = out), right y = boom (forward = down), right x = bucket (left = curl)
//   SAE: left y = boom (forward = down), right y = stick (forward = out), right x = bucket (left = curl)
// In Cartesian mode the same levers keep their feel: the stick lever drives the tip along S0 x
// (forward = out, +x), the boom lever along z (forward = down), the bucket lever the bucket rate.
//
// The config file (config/teleop/*.yaml) goes through the project's config engine
// (exc/core/config_schema.hpp): strict YAML, unknown keys refused, errors `FILE:LINE:COL: key: rule`.
//
// Not real-time code (exc-teleop is a client); nothing here touches a device or a terminal.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "exc/lcm/messages.hpp"

namespace exc::teleop {

enum class Pattern : std::uint8_t { kIso, kSae };
[[nodiscard]] const char* to_string(Pattern p) noexcept;

/// One stick axis of a device: its number (js axis index, or the evdev ABS_* code) and the sign
/// that makes it +right / +forward (a gamepad's y axes grow towards the operator: sign -1).
struct AxisSource {
  int number = 0;
  int sign = 1;  ///< +1 or -1
};

/// Buttons of a device (js button index, or the evdev key code, e.g. BTN_TL = 310); -1 = none.
struct ButtonMap {
  int deadman = -1;     ///< held = deadman (every motion needs it)
  int mode = -1;        ///< press: joint <-> Cartesian
  int lock = -1;        ///< press: bucket lock on / off
  int enable = -1;      ///< press: task enable (take control)
  int disable = -1;     ///< press: task disable (stop, give control back)
  int cancel = -1;      ///< press: cancel the running task
  int pause = -1;       ///< press: pause the running dig or grade (holds on its path)
  int resume = -1;      ///< press: resume it
  int speed_up = -1;    ///< press: speed scale + step
  int speed_down = -1;  ///< press: speed scale - step
};

/// One device kind's numbering (the js driver and evdev number axes and buttons differently).
struct DeviceMap {
  AxisSource left_x{0, 1}, left_y{1, -1}, right_x{3, 1}, right_y{4, -1};
  ButtonMap buttons;
  /// evdev only: raw range of an ABS axis when the device cannot say (a file or FIFO); a real
  /// device's EVIOCGABS range wins.
  int abs_min = -32768;
  int abs_max = 32767;
};

struct TeleopMap {
  Pattern pattern = Pattern::kIso;
  double dead_band = 0.08;   ///< fraction of full lever travel read as 0, [0, 0.5]
  double expo = 0.3;         ///< 0 linear .. 1 cubic: fine control near the centre
  double speed_scale = 0.5;  ///< start value of the speed scale, (0, 1]
  double speed_step = 0.1;   ///< speed up / down step
  double repeat_delay_s =
      0.7;  ///< keyboard: a pressed key counts as held this long before its first repeat (X: 660 ms)
  double repeat_gap_s = 0.15;  ///< keyboard: once repeating, released after this long without a repeat
  DeviceMap js;                ///< /dev/input/js* numbering (struct js_event)
  DeviceMap evdev;             ///< /dev/input/event* numbering (struct input_event)

  TeleopMap();  ///< the shipped gamepad buttons (config/teleop/gamepad.yaml has the same)
};

/// Reads a map file. Throws exc::core::ConfigError (`FILE:LINE:COL: key.path: rule`).
[[nodiscard]] TeleopMap load_teleop_map(const std::string& file);
/// Parses map text; label names it in errors. Throws exc::core::ConfigError.
[[nodiscard]] TeleopMap parse_teleop_map(const std::string& text, const std::string& label);
/// The map as a commented file (what `exc-teleop --print-map` shows).
[[nodiscard]] std::string teleop_map_to_yaml(const TeleopMap& map);

/// Dead band, then expo: |v| <= dead_band reads 0; above it the rest of the travel is rescaled
/// to (0, 1] (continuous at the band's edge, still reaching +-1) and curved by
/// y = (1 - expo) u + expo u^3. Input clamped to [-1, 1]; NaN reads 0.
[[nodiscard]] double shape_lever(double v, double dead_band, double expo) noexcept;

/// The four lever positions, each in [-1, 1], +x right, +y forward.
struct Levers {
  double left_x = 0, left_y = 0, right_x = 0, right_y = 0;
  [[nodiscard]] bool centred() const noexcept {
    return left_x == 0 && left_y == 0 && right_x == 0 && right_y == 0;
  }
};

/// Levers -> teleop axes (teleop_cmd_t.axes) for the pattern and mode (table above).
[[nodiscard]] std::array<double, 3> levers_to_axes(const Levers& l, Pattern p,
                                                   exc::lcm::TeleopMode mode) noexcept;

}  // namespace exc::teleop
