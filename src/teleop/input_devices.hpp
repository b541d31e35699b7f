// exc-teleop's input devices: the terminal (raw mode, key repeat) and Linux joysticks / gamepads,
// both as /dev/input/js* (struct js_event, linux/joystick.h) and as evdev /dev/input/event*
// (struct input_event, EV_ABS / EV_KEY, linux/input.h). The decoders take the kernel's structs and
// know nothing of file descriptors, so tests feed them bytes; InputDevice and RawTerminal are the
// only parts that touch the system.
//
// Not real-time code, not thread-safe (exc-teleop's one thread).
#pragma once

#include <linux/input.h>
#include <linux/joystick.h>
#include <termios.h>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "teleop_map.hpp"

namespace exc::teleop {

// ---- terminal ---------------------------------------------------------------------------------

/// Puts standard input into raw mode (no echo, no line buffering, no signals from keys: Ctrl-C
/// arrives as byte 3) and restores it on every way out: the destructor, and restore_now(), which
/// is async-signal-safe for the fatal-signal handler (SIGSEGV, SIGABRT: restore, then die).
class RawTerminal {
 public:
  RawTerminal() = default;
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;
  ~RawTerminal();
  /// False if stdin is not a terminal (nothing changed).
  bool enable();
  /// Restores the saved settings if raw mode is on. Async-signal-safe.
  static void restore_now() noexcept;
};

/// What a key asks for besides the sticks and the deadman (docs/TELEOP.md, "Keys").
enum class Action : std::uint8_t {
  kNone,
  kQuit,        ///< q, Ctrl-C, Ctrl-D: stop and leave
  kMode,        ///< m: joint <-> Cartesian
  kLock,        ///< b: bucket lock on / off
  kSpeedUp,     ///< + or =
  kSpeedDown,   ///< -
  kEnable,      ///< E: task enable (take control)
  kDisable,     ///< X: task disable (stop, give control back)
  kCancel,      ///< C: cancel the running task
  kDig,         ///< D: start the configured dig
  kGrade,       ///< G: start the configured grade
  kPause,       ///< P: pause the running task
  kResume,      ///< R: resume it
  kTrajectory,  ///< T: send the --trajectory file
  kPrompt,      ///< ':' opens the command line
  kEscape,      ///< Esc alone (not the start of an escape sequence)
  kEnter,       ///< Enter
  kBackspace,   ///< Backspace / DEL
};

/// The terminal's keys standing in for the two sticks (WASD = left stick, IJKL = right stick,
/// each key a full lever) and the deadman (space). A terminal reports presses and the auto-repeat
/// of the one key held last, never releases, so:
///  - a key counts as held from its press for repeat_delay (the wait for the first repeat), then,
///    once it repeats, for repeat_gap after each repeat: "no repeat for repeat_gap = released";
///  - only the key pressed last can be held (the terminal repeats only that one);
///  - the deadman is armed by space and stays held while the key stream goes on without a gap
///    by the same rule (space repeating, or a stick key held after it); when the stream stops it
///    drops and must be armed again with a fresh space.
class KeyboardSticks {
 public:
  KeyboardSticks(double repeat_delay_s, double repeat_gap_s) noexcept;

  /// One byte read from the terminal at now_ns (CLOCK_MONOTONIC). Stick keys and space return
  /// kNone; escape sequences (arrows, function keys) are swallowed.
  Action key(unsigned char c, std::int64_t now_ns) noexcept;
  /// Call after the bytes of one read(): a lone ESC at the end of a read was the Esc key.
  Action end_of_read() noexcept;

  [[nodiscard]] Levers levers(std::int64_t now_ns) const noexcept;
  /// The deadman at now_ns (disarms itself once the stream has stopped).
  bool deadman(std::int64_t now_ns) noexcept;
  /// Forget every held key and the deadman (the command line opened, focus lost).
  void release_all() noexcept;

  /// The layout as two help lines of at most 80 characters: the sticks, the task keys.
  static const char* help() noexcept;
  static const char* help_tasks() noexcept;

 private:
  [[nodiscard]] bool stream_alive(std::int64_t now_ns) const noexcept;
  std::int64_t delay_ns_;
  std::int64_t gap_ns_;
  unsigned char last_key_ = 0;
  std::int64_t last_ns_ = 0;
  bool repeating_ = false;
  bool armed_ = false;
  int esc_ = 0;  // 0 none, 1 after ESC, 2 inside a CSI / SS3 sequence
};

// ---- joystick / gamepad -------------------------------------------------------------------------

enum class DeviceFormat : std::uint8_t { kAuto, kJs, kEvdev };
[[nodiscard]] const char* to_string(DeviceFormat f) noexcept;

/// One decoded device event, format-independent.
struct DeviceEvent {
  enum class Kind : std::uint8_t { kAxis, kButton };
  Kind kind = Kind::kAxis;
  int number = 0;     ///< js axis / button index, or evdev ABS_* / KEY_* code
  double value = 0;   ///< axis: raw position scaled to [-1, 1] (before the map's sign); button: 0 / 1
  bool init = false;  ///< js: the driver's initial-state report (not a real press)
};

/// struct js_event -> DeviceEvent (axis value / 32767).
[[nodiscard]] std::optional<DeviceEvent> decode(const js_event& e) noexcept;

/// struct input_event -> DeviceEvent: EV_ABS with the axis's raw range scaled to [-1, 1]
/// (the device's range from EVIOCGABS, else the map's abs_min / abs_max), EV_KEY press / release
/// (auto-repeat value 2 ignored). EV_SYN and everything else: nullopt.
class EvdevDecoder {
 public:
  EvdevDecoder(int abs_min, int abs_max) noexcept;
  void set_range(int code, int min, int max) noexcept;
  [[nodiscard]] std::optional<DeviceEvent> decode(const input_event& e) const noexcept;

 private:
  static constexpr int kCodes = ABS_CNT;
  std::array<int, kCodes> min_{};
  std::array<int, kCodes> max_{};
};

/// The gamepad's levers and buttons from its events, through a DeviceMap.
class GamepadState {
 public:
  explicit GamepadState(const DeviceMap& map) noexcept : map_(map) {}
  /// Applies one event; returns the action of a button press (kNone for anything else). The
  /// driver's initial-state reports set the state but never fire an action.
  Action event(const DeviceEvent& e) noexcept;
  /// Raw levers (signed to +right / +forward, not yet shaped).
  [[nodiscard]] const Levers& levers() const noexcept { return levers_; }
  [[nodiscard]] bool deadman() const noexcept { return deadman_; }

 private:
  DeviceMap map_;
  Levers levers_;
  bool deadman_ = false;
};

/// An open joystick / gamepad. Reads never block.
class InputDevice {
 public:
  /// Opens path. kAuto asks the device (JSIOCGVERSION, then EVIOCGVERSION); a FIFO or a regular
  /// file (recorded events, tests) needs an explicit format. Anything else — /dev/null, a tty, a
  /// directory, a device that answers neither — is refused with error naming path and why.
  static std::unique_ptr<InputDevice> open(const std::string& path, DeviceFormat format, const TeleopMap& map,
                                           std::string& error);
  ~InputDevice();
  InputDevice(const InputDevice&) = delete;
  InputDevice& operator=(const InputDevice&) = delete;

  [[nodiscard]] int fd() const noexcept { return fd_; }
  [[nodiscard]] DeviceFormat format() const noexcept { return format_; }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  /// Appends every event readable now. False once the device is gone (end of file: unplugged or
  /// the FIFO's writer closed; a read error such as ENODEV), with why set.
  bool read(std::vector<DeviceEvent>& out, std::string& why);

 private:
  InputDevice(int fd, DeviceFormat format, std::string name, const DeviceMap& map) noexcept;
  int fd_;
  DeviceFormat format_;
  std::string name_;
  EvdevDecoder evdev_;
  std::vector<unsigned char> pending_;  // a partial struct left by the last read (FIFOs)
};

}  // namespace exc::teleop
