// exc-teleop's maps (see teleop_map.hpp): the config file's schema, lever shaping, patterns.
#include "teleop_map.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>
#include <utility>

#include "exc/core/config_schema.hpp"

namespace exc::teleop {
namespace {

namespace cfg = core::config;

constexpr std::array<cfg::Choice<Pattern>, 2> kPatterns{{{"iso", Pattern::kIso}, {"sae", Pattern::kSae}}};

template <class V>
void describe_axis(V& v, const char* key, const char* sign_key, AxisSource& a) {
  v.integer(key, a.number, 0, 1023, "axis number (js index or evdev ABS_* code)", cfg::kOptional);
  v.sign(sign_key, a.sign, "+1, or -1 to flip it to +right / +forward", cfg::kOptional);
}

template <class V>
void describe_device(V& v, DeviceMap& d) {
  describe_axis(v, "left_x", "left_x_sign", d.left_x);
  describe_axis(v, "left_y", "left_y_sign", d.left_y);
  describe_axis(v, "right_x", "right_x_sign", d.right_x);
  describe_axis(v, "right_y", "right_y_sign", d.right_y);
  v.section(
      "buttons", "button numbers (js index or evdev key code), -1 = none",
      [&] {
        ButtonMap& b = d.buttons;
        v.integer("deadman", b.deadman, -1, 1023, "held = deadman", cfg::kOptional);
        v.integer("mode", b.mode, -1, 1023, "joint <-> cartesian", cfg::kOptional);
        v.integer("lock", b.lock, -1, 1023, "bucket lock on / off", cfg::kOptional);
        v.integer("enable", b.enable, -1, 1023, "task enable", cfg::kOptional);
        v.integer("disable", b.disable, -1, 1023, "task disable", cfg::kOptional);
        v.integer("cancel", b.cancel, -1, 1023, "task cancel", cfg::kOptional);
        v.integer("pause", b.pause, -1, 1023, "task pause", cfg::kOptional);
        v.integer("resume", b.resume, -1, 1023, "task resume", cfg::kOptional);
        v.integer("speed_up", b.speed_up, -1, 1023, "speed scale up", cfg::kOptional);
        v.integer("speed_down", b.speed_down, -1, 1023, "speed scale down", cfg::kOptional);
      },
      cfg::kOptional);
  v.integer("abs_min", d.abs_min, -2147483647LL, 2147483647LL,
            "evdev: raw minimum when the device cannot say", cfg::kOptional);
  v.integer("abs_max", d.abs_max, -2147483647LL, 2147483647LL,
            "evdev: raw maximum when the device cannot say", cfg::kOptional);
}

struct TeleopMapSchema {
  using Value = TeleopMap;
  static constexpr const char* kKind = "teleop map file";
  static constexpr const char* kHeader =
      "# exc-teleop input map (docs/TELEOP.md). Lever signs make +x right and +y forward.\n";
  static constexpr int kMaxDepth = 4;
  template <class V>
  static void describe(V& v, TeleopMap& m) {
    v.choice("pattern", m.pattern, kPatterns, "iso | sae control pattern", cfg::kOptional);
    v.real("dead_band", m.dead_band, cfg::closed(0.0, 0.5), "fraction of lever travel read as 0",
           cfg::kOptional);
    v.real("expo", m.expo, cfg::closed(0.0, 1.0), "0 linear .. 1 cubic", cfg::kOptional);
    v.real("speed_scale", m.speed_scale, cfg::open_closed(0.0, 1.0), "start value of the speed scale",
           cfg::kOptional);
    v.real("speed_step", m.speed_step, cfg::open_closed(0.0, 0.5), "speed scale step", cfg::kOptional);
    v.section(
        "keyboard", "terminal key repeat",
        [&] {
          v.real("repeat_delay_ms", m.repeat_delay_s, cfg::closed(50.0, 2000.0, cfg::kMilliseconds),
                 "a pressed key is held this long before its first repeat", cfg::kOptional);
          v.real("repeat_gap_ms", m.repeat_gap_s, cfg::closed(20.0, 1000.0, cfg::kMilliseconds),
                 "a repeating key is released after this long without a repeat", cfg::kOptional);
        },
        cfg::kOptional);
    v.section(
        "js", "/dev/input/js* (struct js_event) numbering", [&] { describe_device(v, m.js); },
        cfg::kOptional);
    v.section(
        "evdev", "/dev/input/event* (struct input_event) numbering", [&] { describe_device(v, m.evdev); },
        cfg::kOptional);
  }
  static void check_ranges(const TeleopMap& m, const cfg::Reporter& rep) {
    if (m.js.abs_min >= m.js.abs_max) rep.fail("js.abs_max", "must be above js.abs_min");
    if (m.evdev.abs_min >= m.evdev.abs_max) rep.fail("evdev.abs_max", "must be above evdev.abs_min");
  }
  static void check_repeat(const TeleopMap& m, const cfg::Reporter& rep) {
    if (m.repeat_gap_s > m.repeat_delay_s)
      rep.fail("keyboard.repeat_gap_ms", "must not exceed keyboard.repeat_delay_ms");
  }
  // One function per button and one lever per axis. The deadman on the enable button made one
  // press take control and arm motion at once; two levers on one axis moved two joints with one
  // stick. The key named is the one whose value is not the built-in one (the file's change that
  // made the clash), else the later one.
  static std::array<std::pair<const char*, int>, 10> buttons_of(const ButtonMap& b) {
    return {{{"deadman", b.deadman},
             {"mode", b.mode},
             {"lock", b.lock},
             {"enable", b.enable},
             {"disable", b.disable},
             {"cancel", b.cancel},
             {"pause", b.pause},
             {"resume", b.resume},
             {"speed_up", b.speed_up},
             {"speed_down", b.speed_down}}};
  }
  static std::array<std::pair<const char*, int>, 4> axes_of(const DeviceMap& d) {
    return {{{"left_x", d.left_x.number},
             {"left_y", d.left_y.number},
             {"right_x", d.right_x.number},
             {"right_y", d.right_y.number}}};
  }
  template <std::size_t N>
  static void check_unique(const std::string& prefix, const std::array<std::pair<const char*, int>, N>& v,
                           const std::array<std::pair<const char*, int>, N>& built_in, bool buttons,
                           const cfg::Reporter& rep) {
    for (std::size_t i = 0; i < N; ++i) {
      for (std::size_t j = i + 1; j < N; ++j) {
        if (v[i].second != v[j].second || (buttons && v[i].second < 0)) continue;
        const bool i_changed = v[i].second != built_in[i].second;
        const bool j_changed = v[j].second != built_in[j].second;
        const std::size_t k = i_changed && !j_changed ? i : j;  // the key named
        const std::string key = prefix + v[k].first;
        const std::string other = prefix + v[k == i ? j : i].first;
        const std::string n = std::to_string(v[i].second);
        if (!buttons)
          rep.fail(key, "axis " + n + " is also " + other +
                            ": one lever per axis (one stick would move two joints)");
        if (i == 0) {  // the deadman
          rep.fail(key,
                   "button " + n + " is also " + (k == i ? other : "the deadman (" + other + ")") +
                       ": the deadman must be a button of its own, held for motion and for nothing else");
        }
        rep.fail(key, "button " + n + " is also " + other + ": one function per button");
      }
    }
  }
  static void check_device(const char* device, const DeviceMap& d, const DeviceMap& built_in,
                           const cfg::Reporter& rep) {
    const std::string dev = device;
    check_unique(dev + ".buttons.", buttons_of(d.buttons), buttons_of(built_in.buttons), true, rep);
    check_unique(dev + ".", axes_of(d), axes_of(built_in), false, rep);
  }
  static void check_functions(const TeleopMap& m, const cfg::Reporter& rep) {
    const TeleopMap built_in;
    check_device("js", m.js, built_in.js, rep);
    check_device("evdev", m.evdev, built_in.evdev, rep);
  }
  static constexpr std::array<cfg::Check<TeleopMap>, 3> kChecks{{{"abs range", &check_ranges},
                                                                 {"repeat timing", &check_repeat},
                                                                 {"one function each", &check_functions}}};
};

}  // namespace

TeleopMap::TeleopMap() {
  // An Xbox-style pad: js numbers buttons A B X Y LB RB back start ..., evdev uses key codes.
  js.buttons = {.deadman = 4,
                .mode = 3,
                .lock = 2,
                .enable = 7,
                .disable = 6,
                .cancel = 1,
                .pause = 0,    // A
                .resume = 10,  // the right stick pressed: a deliberate press to move again
                .speed_up = 5,
                .speed_down = -1};
  evdev.buttons = {.deadman = 310,   // BTN_TL
                   .mode = 308,      // BTN_WEST (Y on an Xbox pad)
                   .lock = 307,      // BTN_NORTH (X)
                   .enable = 315,    // BTN_START
                   .disable = 314,   // BTN_SELECT
                   .cancel = 305,    // BTN_EAST (B)
                   .pause = 304,     // BTN_SOUTH (A)
                   .resume = 318,    // BTN_THUMBR (the right stick pressed)
                   .speed_up = 311,  // BTN_TR
                   .speed_down = -1};
}

const char* to_string(Pattern p) noexcept {
  return p == Pattern::kIso ? "iso" : "sae";
}

TeleopMap load_teleop_map(const std::string& file) {
  return cfg::load_file<TeleopMapSchema>(file);
}

TeleopMap parse_teleop_map(const std::string& text, const std::string& label) {
  return cfg::parse_text<TeleopMapSchema>(text, label);
}

std::string teleop_map_to_yaml(const TeleopMap& map) {
  return cfg::to_yaml<TeleopMapSchema>(map);
}

double shape_lever(double v, double dead_band, double expo) noexcept {
  if (!std::isfinite(v)) return 0.0;
  v = std::clamp(v, -1.0, 1.0);
  const double mag = std::abs(v);
  if (mag <= dead_band) return 0.0;
  const double u = (mag - dead_band) / (1.0 - dead_band);
  return std::copysign((1.0 - expo) * u + expo * u * u * u, v);
}

std::array<double, 3> levers_to_axes(const Levers& l, Pattern p, exc::lcm::TeleopMode mode) noexcept {
  const double boom_lever = p == Pattern::kIso ? l.right_y : l.left_y;   // forward = boom down
  const double stick_lever = p == Pattern::kIso ? l.left_y : l.right_y;  // forward = stick out
  const double bucket_lever = -l.right_x;                                // left = curl (+)
  // Either mode: axes[0..2] = boom (+up), stick (+out), bucket (+curl) in joint space
  // (docs/FRAMES.md: positive duty = larger theta), or tip x (+out), tip z (+up), bucket rate.
  // (+ 0.0: a centred lever negated is -0.0; the wire and the view should read 0.)
  if (mode == exc::lcm::TeleopMode::kJoint) return {-boom_lever + 0.0, stick_lever + 0.0, bucket_lever + 0.0};
  return {stick_lever + 0.0, -boom_lever + 0.0, bucket_lever + 0.0};
}

}  // namespace exc::teleop
