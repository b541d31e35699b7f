// exc-teleop's units without a terminal or a device: the map file, lever shaping and the ISO / SAE
// patterns, key-repeat-aware keyboard sticks and deadman, js_event / input_event decoding, the
// station's gating (deadman, centre after a mode change, command line), the trajectory CSV, the
// stop, and the 80x24 view with its row-wise redraw.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "command_stream.hpp"
#include "exc/core/config_schema.hpp"
#include "exc/lcm/channels.hpp"
#include "input_devices.hpp"
#include "screen.hpp"
#include "station.hpp"
#include "status_model.hpp"
#include "teleop_map.hpp"

namespace exc::teleop {
namespace {

using exc::lcm::TeleopMode;
constexpr std::int64_t kMs = 1'000'000;

// ---- map ---------------------------------------------------------------------------------------

TEST(TeleopMap, DeadBandThenExpoIsContinuousAndReachesFullScale) {
  EXPECT_EQ(shape_lever(0.05, 0.08, 0.3), 0.0);
  EXPECT_EQ(shape_lever(-0.08, 0.08, 0.3), 0.0);
  EXPECT_NEAR(shape_lever(0.0801, 0.08, 0.0), 0.0, 1e-3);  // no jump at the band's edge
  EXPECT_DOUBLE_EQ(shape_lever(1.0, 0.08, 0.3), 1.0);
  EXPECT_DOUBLE_EQ(shape_lever(-2.0, 0.08, 0.3), -1.0);
  const double u = (0.5 - 0.08) / 0.92;
  EXPECT_NEAR(shape_lever(0.5, 0.08, 0.3), 0.7 * u + 0.3 * u * u * u, 1e-12);
  EXPECT_LT(shape_lever(0.5, 0.08, 1.0), shape_lever(0.5, 0.08, 0.0));  // expo: finer near the centre
  EXPECT_EQ(shape_lever(std::nan(""), 0.08, 0.3), 0.0);
}

TEST(TeleopMap, IsoAndSaeSwapBoomAndStickBetweenTheSticks) {
  Levers right_forward;
  right_forward.right_y = 1;  // ISO: boom down; SAE: stick out
  EXPECT_EQ(levers_to_axes(right_forward, Pattern::kIso, TeleopMode::kJoint),
            (std::array<double, 3>{-1, 0, 0}));
  EXPECT_EQ(levers_to_axes(right_forward, Pattern::kSae, TeleopMode::kJoint),
            (std::array<double, 3>{0, 1, 0}));
  Levers left_back;
  left_back.left_y = -1;  // ISO: stick in; SAE: boom up
  EXPECT_EQ(levers_to_axes(left_back, Pattern::kIso, TeleopMode::kJoint), (std::array<double, 3>{0, -1, 0}));
  EXPECT_EQ(levers_to_axes(left_back, Pattern::kSae, TeleopMode::kJoint), (std::array<double, 3>{1, 0, 0}));
  Levers right_left;
  right_left.right_x = -1;  // bucket curl in both
  EXPECT_EQ(levers_to_axes(right_left, Pattern::kIso, TeleopMode::kJoint), (std::array<double, 3>{0, 0, 1}));
  EXPECT_EQ(levers_to_axes(right_left, Pattern::kSae, TeleopMode::kJoint), (std::array<double, 3>{0, 0, 1}));
  // Cartesian keeps the levers' feel: stick lever -> x (out), boom lever -> z (forward = down).
  Levers l;
  l.left_y = 1;
  l.right_y = 1;
  EXPECT_EQ(levers_to_axes(l, Pattern::kIso, TeleopMode::kCartesian), (std::array<double, 3>{1, -1, 0}));
}

TEST(TeleopMap, FileOverridesDefaultsAndErrorsNamePosition) {
  const TeleopMap m = parse_teleop_map(
      "pattern: sae\ndead_band: 0.1\nkeyboard:\n  repeat_gap_ms: 200\njs:\n  right_y: 5\n  right_y_sign: 1\n"
      "  buttons:\n    deadman: 8\n",  // 8: a free button (0 is pause: one function per button)
      "pad.yaml");
  EXPECT_EQ(m.pattern, Pattern::kSae);
  EXPECT_DOUBLE_EQ(m.dead_band, 0.1);
  EXPECT_DOUBLE_EQ(m.repeat_gap_s, 0.2);
  EXPECT_EQ(m.js.right_y.number, 5);
  EXPECT_EQ(m.js.right_y.sign, 1);
  EXPECT_EQ(m.js.buttons.deadman, 8);
  EXPECT_EQ(m.js.buttons.mode, TeleopMap().js.buttons.mode);  // untouched keys keep the defaults
  const auto fails = [](const std::string& text, const std::string& expect) {
    try {
      (void)parse_teleop_map(text, "pad.yaml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const exc::core::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  };
  fails("pattern: iso\ndead_band: 0.9\n", "pad.yaml:2:12: dead_band");
  fails("pattern: jcb\n", "pad.yaml:1:10: pattern: must be one of: iso, sae");
  fails("js:\n  left_y_sign: 2\n", "pad.yaml:2:16: js.left_y_sign");
  fails("js:\n  buttons:\n    deadmen: 3\n", "pad.yaml:3:5: js.buttons.deadmen");
  fails("keyboard:\n  repeat_delay_ms: 100\n  repeat_gap_ms: 300\n",
        "keyboard.repeat_gap_ms: must not exceed");
  // What --print-map writes reads back as the same map.
  const TeleopMap back = parse_teleop_map(teleop_map_to_yaml(m), "printed");
  EXPECT_EQ(back.pattern, m.pattern);
  EXPECT_EQ(back.js.right_y.number, 5);
  EXPECT_DOUBLE_EQ(back.repeat_gap_s, m.repeat_gap_s);
}

TEST(TeleopMap, ShippedFilesLoadAndAreTheBuiltInMap) {
  const TeleopMap shipped = load_teleop_map(std::string(EXC_SOURCE_DIR) + "/config/teleop/gamepad.yaml");
  EXPECT_EQ(teleop_map_to_yaml(shipped), teleop_map_to_yaml(TeleopMap{}));
  std::ifstream lift(std::string(EXC_SOURCE_DIR) + "/config/teleop/lift.csv");
  exc::task_cmd_t msg{};
  std::string err;
  EXPECT_TRUE(parse_trajectory_csv(lift, "lift.csv", msg, err)) << err;
  EXPECT_EQ(msg.num_params, 12);
}

// ---- keyboard -----------------------------------------------------------------------------------

TEST(KeyboardSticks, HeldKeyIsAHeldLeverAndStopsWhenRepeatsStop) {
  KeyboardSticks k(0.5, 0.1);  // first repeat within 500 ms, then every < 100 ms
  k.key('w', 0);
  EXPECT_EQ(k.levers(400 * kMs).left_y, 1.0);  // waiting for the first repeat
  k.key('w', 450 * kMs);                       // the first repeat
  for (int t = 480; t <= 1000; t += 30) k.key('w', t * kMs);
  EXPECT_EQ(k.levers(1050 * kMs).left_y, 1.0);
  EXPECT_EQ(k.levers(1101 * kMs).left_y, 0.0);  // no repeat for the gap: released
  // A tap is held for the repeat delay only.
  k.key('i', 2000 * kMs);
  EXPECT_EQ(k.levers(2499 * kMs).right_y, 1.0);
  EXPECT_EQ(k.levers(2501 * kMs).right_y, 0.0);
  // Another key: only the newest one is held (the terminal repeats only that one).
  k.key('j', 3000 * kMs);
  k.key('l', 3010 * kMs);
  EXPECT_EQ(k.levers(3020 * kMs).right_x, 1.0);
}

TEST(KeyboardSticks, DeadmanArmedBySpaceHeldWhileTheStreamGoesOn) {
  KeyboardSticks k(0.5, 0.1);
  k.key('w', 0);
  EXPECT_FALSE(k.deadman(10 * kMs));  // sticks alone never hold the deadman
  k.key(' ', 1000 * kMs);
  EXPECT_TRUE(k.deadman(1100 * kMs));
  k.key('w', 1200 * kMs);  // space held, then w: the terminal repeats w now
  for (int t = 1650; t <= 2500; t += 30) k.key('w', t * kMs);
  EXPECT_TRUE(k.deadman(2550 * kMs));
  EXPECT_FALSE(k.deadman(2650 * kMs));  // everything released
  k.key('w', 2660 * kMs);               // a stick key does not re-arm it
  EXPECT_FALSE(k.deadman(2670 * kMs));
}

TEST(KeyboardSticks, HelpFitsTheScreen) {
  EXPECT_LE(std::string(KeyboardSticks::help()).size(), 80u);
  EXPECT_LE(std::string(KeyboardSticks::help_tasks()).size(), 80u);
}

TEST(KeyboardSticks, ActionsAndEscapeSequences) {
  KeyboardSticks k(0.5, 0.1);
  EXPECT_EQ(k.key('q', 0), Action::kQuit);
  EXPECT_EQ(k.key(3, 0), Action::kQuit);
  EXPECT_EQ(k.key('E', 0), Action::kEnable);
  EXPECT_EQ(k.key('X', 0), Action::kDisable);
  EXPECT_EQ(k.key('D', 0), Action::kDig);
  EXPECT_EQ(k.key('P', 0), Action::kPause);
  EXPECT_EQ(k.key('R', 0), Action::kResume);
  EXPECT_EQ(k.key(':', 0), Action::kPrompt);
  // An arrow key (ESC [ A) is swallowed whole: its 'A' is no key.
  EXPECT_EQ(k.key(27, 0), Action::kNone);
  EXPECT_EQ(k.key('[', 0), Action::kNone);
  EXPECT_EQ(k.key('A', 0), Action::kNone);
  EXPECT_EQ(k.end_of_read(), Action::kNone);
  EXPECT_EQ(k.key(27, 0), Action::kNone);
  EXPECT_EQ(k.end_of_read(), Action::kEscape);  // a lone ESC
}

// ---- joystick decoding --------------------------------------------------------------------------

TEST(Joystick, JsEventsDecodeAndInitReportsFireNoAction) {
  const TeleopMap map;
  GamepadState pad(map.js);
  const auto feed = [&](std::uint8_t type, std::uint8_t number, std::int16_t value) {
    js_event e{0, value, type, number};
    const auto d = decode(e);
    return d ? pad.event(*d) : Action::kNone;
  };
  EXPECT_EQ(feed(JS_EVENT_BUTTON | JS_EVENT_INIT, 3, 1), Action::kNone);  // mode button down at start
  EXPECT_EQ(feed(JS_EVENT_BUTTON, 3, 0), Action::kNone);
  EXPECT_EQ(feed(JS_EVENT_BUTTON, 3, 1), Action::kMode);
  feed(JS_EVENT_AXIS, 4, -32767);  // right stick pushed fully forward (js y grows towards the operator)
  EXPECT_DOUBLE_EQ(pad.levers().right_y, 1.0);
  feed(JS_EVENT_AXIS, 0, 16384);
  EXPECT_NEAR(pad.levers().left_x, 0.5, 1e-4);
  EXPECT_FALSE(pad.deadman());
  feed(JS_EVENT_BUTTON, 4, 1);
  EXPECT_TRUE(pad.deadman());
  feed(JS_EVENT_BUTTON, 4, 0);
  EXPECT_FALSE(pad.deadman());
  EXPECT_EQ(feed(JS_EVENT_BUTTON, 0, 1), Action::kPause);  // A
  EXPECT_EQ(feed(JS_EVENT_BUTTON, 0, 0), Action::kNone);
  EXPECT_EQ(feed(JS_EVENT_BUTTON, 10, 1), Action::kResume);  // the right stick pressed
}

TEST(Joystick, EvdevEventsScaleByTheAxisRangeAndIgnoreKeyRepeat) {
  const TeleopMap map;
  EvdevDecoder dec(map.evdev.abs_min, map.evdev.abs_max);
  dec.set_range(ABS_RY, 0, 255);  // an 8-bit stick
  GamepadState pad(map.evdev);
  const auto feed = [&](std::uint16_t type, std::uint16_t code, std::int32_t value) {
    input_event e{};
    e.type = type;
    e.code = code;
    e.value = value;
    const auto d = dec.decode(e);
    return d ? pad.event(*d) : Action::kNone;
  };
  feed(EV_ABS, ABS_RY, 0);  // fully up = forward
  EXPECT_DOUBLE_EQ(pad.levers().right_y, 1.0);
  feed(EV_ABS, ABS_Y, 32767);  // fully back
  EXPECT_NEAR(pad.levers().left_y, -1.0, 1e-9);
  EXPECT_EQ(feed(EV_SYN, SYN_REPORT, 0), Action::kNone);
  EXPECT_EQ(feed(EV_KEY, BTN_TL, 1), Action::kNone);
  EXPECT_TRUE(pad.deadman());
  EXPECT_EQ(feed(EV_KEY, BTN_TL, 2), Action::kNone);  // auto-repeat: still held
  EXPECT_TRUE(pad.deadman());
  EXPECT_EQ(feed(EV_KEY, BTN_START, 1), Action::kEnable);
  EXPECT_EQ(feed(EV_KEY, BTN_SOUTH, 1), Action::kPause);
  EXPECT_EQ(feed(EV_KEY, BTN_THUMBR, 1), Action::kResume);
  EXPECT_EQ(feed(EV_KEY, BTN_TL, 0), Action::kNone);
  EXPECT_FALSE(pad.deadman());
}

TEST(Joystick, NotADeviceIsRefusedNamingIt) {
  std::string error;
  EXPECT_EQ(InputDevice::open("/dev/null", DeviceFormat::kAuto, TeleopMap{}, error), nullptr);
  EXPECT_NE(error.find("'/dev/null': not a joystick"), std::string::npos) << error;
  EXPECT_EQ(InputDevice::open("/dev/null", DeviceFormat::kJs, TeleopMap{}, error), nullptr);
  EXPECT_NE(error.find("not a js device"), std::string::npos) << error;
  EXPECT_EQ(InputDevice::open("/nonexistent/js0", DeviceFormat::kAuto, TeleopMap{}, error), nullptr);
  EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
  EXPECT_EQ(InputDevice::open("/tmp", DeviceFormat::kJs, TeleopMap{}, error), nullptr);
}

// ---- station ------------------------------------------------------------------------------------

TEST(Station, MotionNeedsTheDeadmanAndScalesBySpeed) {
  Station st(TeleopMap{}, {});
  for (int t = 0; t < 600; t += 30) st.key('w', t * kMs);  // left forward = ISO stick out
  TeleopSample s = st.sample(620 * kMs);
  EXPECT_FALSE(s.deadman);
  EXPECT_EQ(s.axes, (std::array<double, 3>{}));
  st.key(' ', 700 * kMs);
  for (int t = 750; t < 1500; t += 30) st.key('w', t * kMs);
  s = st.sample(1500 * kMs);
  EXPECT_TRUE(s.deadman);
  EXPECT_DOUBLE_EQ(s.axes[1], 0.5);  // speed scale 0.5
  st.key('+', 1510 * kMs);
  for (int t = 1520; t < 1700; t += 30) st.key('w', t * kMs);
  EXPECT_NEAR(st.sample(1700 * kMs).axes[1], 0.6, 1e-12);
  s = st.sample(2000 * kMs);  // released
  EXPECT_FALSE(s.deadman);
  EXPECT_EQ(s.axes, (std::array<double, 3>{}));
}

TEST(Station, ModeChangeWaitsForCentredLevers) {
  TeleopMap map;
  map.expo = 0;
  map.dead_band = 0;
  Station st(map, {});
  st.device_event({DeviceEvent::Kind::kButton, 4, 1, false});   // deadman
  st.device_event({DeviceEvent::Kind::kAxis, 1, -1.0, false});  // left stick forward
  EXPECT_DOUBLE_EQ(st.sample(0).axes[1], 0.5);
  st.device_event({DeviceEvent::Kind::kButton, 3, 1, false});  // mode
  EXPECT_EQ(st.mode(), TeleopMode::kCartesian);
  EXPECT_EQ(st.sample(0).axes, (std::array<double, 3>{}));  // still deflected: nothing
  st.device_event({DeviceEvent::Kind::kAxis, 1, 0.0, false});
  (void)st.sample(0);
  st.device_event({DeviceEvent::Kind::kAxis, 1, -1.0, false});
  EXPECT_DOUBLE_EQ(st.sample(0).axes[0], 0.5);  // now tip x out
}

TEST(Station, TasksFromKeysAndTheCommandLine) {
  TaskPresets p;
  p.dig = {{5.0, -1.0, 0.5}};
  Station st(TeleopMap{}, p);
  st.key('E', 0);
  st.key('D', 0);
  st.key('G', 0);  // no grade preset: refused here, saying how
  EXPECT_NE(st.message().find("no grade parameters"), std::string::npos);
  auto tasks = st.take_tasks();
  ASSERT_EQ(tasks.size(), 2u);
  EXPECT_EQ(tasks[0].kind, int{exc::task_cmd_t::KIND_ENABLE});
  EXPECT_EQ(tasks[1].kind, int{exc::task_cmd_t::KIND_DIG});
  EXPECT_EQ(tasks[1].params, (std::vector<double>{5.0, -1.0, 0.5}));
  // The command line: keys typed there never move the arm.
  st.key(':', 0);
  EXPECT_TRUE(st.prompt_open());
  for (char c : std::string("grade 6 -1.5 0.1 2")) st.key(static_cast<unsigned char>(c), 0);
  EXPECT_FALSE(st.sample(0).deadman);
  st.key('\r', 0);
  // A grade typed there only sets what G sends (the command line released the deadman, so sent
  // from there it would always fail "deadman released"); G sends it.
  EXPECT_TRUE(st.take_tasks().empty());
  EXPECT_NE(st.message().find("hold space and press G"), std::string::npos) << st.message();
  st.key('G', 0);
  tasks = st.take_tasks();
  ASSERT_EQ(tasks.size(), 1u);
  EXPECT_EQ(tasks[0].kind, int{exc::task_cmd_t::KIND_GRADE});
  EXPECT_EQ(tasks[0].params, (std::vector<double>{6.0, -1.5, 0.1, 2.0}));
  st.command("grade 6 -1.5 0.1 -2");  // the daemon's own rules: length > 0
  EXPECT_TRUE(st.take_tasks().empty());
  EXPECT_EQ(st.presets().grade, (std::array<double, 4>{6.0, -1.5, 0.1, 2.0}));  // a refused one sets nothing
  st.command("dig 7 -1 0.3");
  EXPECT_TRUE(st.take_tasks().empty());
  EXPECT_EQ(st.presets().dig, (std::array<double, 3>{7.0, -1.0, 0.3}));
  // Pause and resume: the P / R keys and the command line, no parameters.
  st.key('P', 0);
  st.command("resume");
  st.command("pause now");  // takes nothing: refused here
  tasks = st.take_tasks();
  ASSERT_EQ(tasks.size(), 2u);
  EXPECT_EQ(tasks[0].kind, int{exc::task_cmd_t::KIND_PAUSE});
  EXPECT_EQ(tasks[1].kind, int{exc::task_cmd_t::KIND_RESUME});
  EXPECT_EQ(tasks[0].num_params, 0);
  EXPECT_TRUE(tasks[1].params.empty());
  st.command("speed 0.3");
  EXPECT_DOUBLE_EQ(st.speed(), 0.3);
  st.command("quit");
  EXPECT_TRUE(st.quit());
}

TEST(TrajectoryCsv, ParsesHeaderCommentsAndChecksRules) {
  std::istringstream in(
      "# a lift\nt_s,theta_boom_rad,theta_stick_rad,theta_bucket_rad\n0, 0.5, 1.8, 0.4\n2.0,0.6,1.7,0.5\n");
  exc::task_cmd_t msg{};
  std::string err;
  ASSERT_TRUE(parse_trajectory_csv(in, "lift.csv", msg, err)) << err;
  EXPECT_EQ(msg.kind, int{exc::task_cmd_t::KIND_TRAJECTORY});
  EXPECT_EQ(msg.num_params, 8);
  EXPECT_DOUBLE_EQ(msg.params[5], 0.6);
  const auto fails = [](const std::string& text, const std::string& expect) {
    std::istringstream s(text);
    exc::task_cmd_t m{};
    std::string e;
    EXPECT_FALSE(parse_trajectory_csv(s, "t.csv", m, e));
    EXPECT_NE(e.find(expect), std::string::npos) << e;
  };
  fails("0,0.5,1.8\n", "t.csv:1: expected 4 fields");
  fails("0,0.5,1.8,0.4\n0,0.5,1.8,0.4\n", "t.csv:2: t_s 0 is not after");
  fails("0,0.5,x,0.4\n", "t.csv:1: theta_stick_rad 'x'");
  fails("0,0.5,nan,0.4\n", "theta_stick_rad 'nan'");
  fails("-1,0.5,1,0.4\n", "negative");
  fails("# nothing\n", "t.csv: no waypoints");
  std::string many;
  for (int i = 0; i < 25; ++i) many += std::to_string(i) + ",0.5,1.8,0.4\n";
  fails(many, "t.csv:25: more than 24 waypoints");
}

// ---- command stream ---------------------------------------------------------------------------

TEST(CommandStream, NothingBeforeTheDaemonThenSignedAndTheStopEndsWithDisable) {
  exc::lcm::InMemoryTransport bus;
  const exc::lcm::Key key = exc::lcm::Key::generate();
  CommandStream stream(bus, key, "op");
  TeleopSample s;
  s.deadman = true;
  s.axes = {0.5, 0, 0};
  EXPECT_FALSE(stream.send(s));
  exc::arm_state_t st{};
  st.session_id = 77;
  st.time_ns = 5'000'000'000;
  stream.on_state(st);
  EXPECT_TRUE(stream.send(s));
  stream.stop(TeleopMode::kCartesian, true);
  const auto sent = bus.published();
  ASSERT_EQ(sent.size(), 5u);
  exc::teleop_cmd_t first{};
  ASSERT_EQ(first.decode(sent[0].bytes.data(), 0, static_cast<int>(sent[0].bytes.size())),
            static_cast<int>(sent[0].bytes.size()));
  EXPECT_TRUE(exc::lcm::verify(key, exc::lcm::kTeleopChannel, first));
  EXPECT_EQ(first.session_id, 77);
  for (std::size_t i = 1; i <= 3; ++i) {
    exc::teleop_cmd_t m{};
    m.decode(sent[i].bytes.data(), 0, static_cast<int>(sent[i].bytes.size()));
    EXPECT_FALSE(m.deadman);
    EXPECT_EQ(m.axes[0], 0.0);
    EXPECT_EQ(int{m.mode}, int{exc::teleop_cmd_t::MODE_CARTESIAN});
    EXPECT_GT(m.seq, first.seq);
  }
  EXPECT_EQ(sent[4].channel, exc::lcm::kTaskChannel);
  exc::task_cmd_t off{};
  off.decode(sent[4].bytes.data(), 0, static_cast<int>(sent[4].bytes.size()));
  EXPECT_EQ(off.kind, int{exc::task_cmd_t::KIND_DISABLE});
  EXPECT_TRUE(exc::lcm::verify(key, exc::lcm::kTaskChannel, off));
}

TEST(CommandStream, AReleaseIsTheDeadmanLetGoOrTheSticksBackToZero) {
  TeleopSample moving;
  moving.deadman = true;
  moving.axes = {0.0, 0.5, 0.0};
  TeleopSample held = moving;
  held.axes = {0.0, 0.0, 0.0};
  TeleopSample released = moving;
  released.deadman = false;
  released.axes = {0.0, 0.0, 0.0};
  TeleopSample let_go = moving;  // the deadman let go with the stick still deflected
  let_go.deadman = false;
  EXPECT_TRUE(is_release(moving, let_go));
  EXPECT_TRUE(is_release(moving, released));
  EXPECT_TRUE(is_release(moving, held));
  EXPECT_TRUE(is_release(held, released));
  EXPECT_FALSE(is_release(moving, moving));
  EXPECT_FALSE(is_release(held, held));
  EXPECT_FALSE(is_release(released, released));
  EXPECT_FALSE(is_release(released, moving));
  TeleopSample other = moving;  // a different deflection is no release
  other.axes = {0.2, 0.5, 0.0};
  EXPECT_FALSE(is_release(moving, other));
}

// ---- view ---------------------------------------------------------------------------------------

TEST(Screen, ElbowFromTheStateMatchesEq2) {
  // theta = (0.6, 1.9): Eq. (2) with l1 = 5.7, l2 = 2.925.
  const double t1 = 0.6, t2 = 1.9, t12 = t1 + t2 - M_PI / 2;
  const double px = 5.7 * std::cos(t1) + 2.925 * std::sin(t12),
               pz = 5.7 * std::sin(t1) - 2.925 * std::cos(t12);
  double x = 0, z = 0;
  ASSERT_TRUE(elbow_from_state(t1, t2, px, pz, x, z));
  EXPECT_NEAR(x, 5.7 * std::cos(t1), 1e-9);
  EXPECT_NEAR(z, 5.7 * std::sin(t1), 1e-9);
  EXPECT_FALSE(elbow_from_state(t1, 0.0, px, pz, x, z));  // stretched: no unique solution
}

TEST(Screen, FrameIs80x24WithStatusFaultTaskAndArm) {
  StatusModel model;
  exc::arm_state_t st{};
  st.session_id = 0x1234abcd;
  st.seq = 1;
  st.theta[0] = 0.6;
  st.theta[1] = 1.9;
  st.stick_end_x = 5.79;
  st.stick_end_z = 1.71;
  st.tip_x = 6.4;
  st.tip_z = 0.4;
  st.mode = exc::arm_state_t::MODE_FAULT;
  st.fault_code = 9;
  st.fault_text = "boom sensor stale";
  model.on_state(st, 0);
  exc::task_status_t tk{};
  tk.kind = exc::task_cmd_t::KIND_DIG;
  tk.task_seq = 12;
  tk.state = exc::task_status_t::STATE_REJECTED;
  tk.message = "no dig controller";
  model.on_task(tk, 0);
  exc::sim_truth_t truth{};
  truth.tip_x = 6.4;
  truth.soil_height_at_tip = -1.0;
  model.on_truth(truth, 0);
  Station station(TeleopMap{}, {});
  exc::lcm::InMemoryTransport bus;
  const exc::lcm::Key key = exc::lcm::Key::generate();
  CommandStream stream(bus, key, "op1");
  stream.on_state(st);
  const auto frame = render_frame({model, station, stream, "op1", "keyboard", 50 * kMs});
  ASSERT_EQ(frame.size(), 24u);
  std::string all;
  for (const auto& row : frame) {
    EXPECT_EQ(row.size(), 80u);
    all += row + "\n";
  }
  for (const char* want :
       {"session 1234abcd", "link OK 0.05s", "FAULT", "LATCHED 9: boom sensor stale", "DIG #12 REJECTED",
        "no dig controller", "tip x +6.40 z +0.40", "input: keyboard", "T trajectory"})
    EXPECT_NE(all.find(want), std::string::npos) << want << " not in\n" << all;
  // The side view: foot pin, elbow and stick-end pins, tip, the soil seen under the tip.
  for (char c : {'H', 'o', 'V', '#', '=', '~'}) EXPECT_NE(all.find(c), std::string::npos) << c << "\n" << all;
  EXPECT_EQ(model.link(600 * kMs), LinkHealth::kLost);
}

TEST(Screen, APausedDigShowsPaused) {
  StatusModel model;
  exc::task_status_t tk{};
  tk.kind = exc::task_cmd_t::KIND_PAUSE;
  tk.task_seq = 30;
  tk.state = exc::task_status_t::STATE_RUNNING;
  tk.message = "dig cycle 1/1: approach";
  model.on_task(tk, 0);
  EXPECT_FALSE(model.task_paused());
  for (const char* text : {"pausing: decelerating on the path", "dig cycle 1/1: paused", "grade: paused"}) {
    tk.message = text;
    model.on_task(tk, 0);
    EXPECT_TRUE(model.task_paused()) << text;
  }
  Station station(TeleopMap{}, {});
  exc::lcm::InMemoryTransport bus;
  const exc::lcm::Key key = exc::lcm::Key::generate();
  CommandStream stream(bus, key, "op1");
  std::string all;
  for (const auto& row : render_frame({model, station, stream, "op1", "keyboard", 0})) all += row + "\n";
  EXPECT_NE(all.find("task   PAUSE #30 PAUSED"), std::string::npos) << all;
  tk.kind = exc::task_cmd_t::KIND_RESUME;
  tk.message = "resumed";
  model.on_task(tk, 0);
  EXPECT_FALSE(model.task_paused());
  tk.state = exc::task_status_t::STATE_REJECTED;  // a refused pause is not a paused task
  tk.message = "rejected: pause: no dig or grade running";
  model.on_task(tk, 0);
  EXPECT_FALSE(model.task_paused());
}

namespace {
// One frame of a station that heard m's state and task statuses, as one string.
std::string frame_text(const StatusModel& model, const Station& station) {
  exc::lcm::InMemoryTransport bus;
  const exc::lcm::Key key = exc::lcm::Key::generate();
  CommandStream stream(bus, key, "op1");
  std::string all;
  for (const auto& row : render_frame({model, station, stream, "op1", "keyboard", 0})) all += row + "\n";
  return all;
}
}  // namespace

TEST(Screen, TheTaskRowNamesTheTaskNotTheNewestCommandAboutIt) {
  // The daemon reports a dig's progress and end under the newest command about it: the row says
  // DIG with the command beside it, not "PAUSE ... FAILED".
  StatusModel model;
  exc::task_status_t tk{};
  tk.kind = exc::task_cmd_t::KIND_DIG;
  tk.task_seq = 12;
  tk.state = exc::task_status_t::STATE_RUNNING;
  tk.message = "dig cycle 1/2: approach";
  model.on_task(tk, 0);
  tk.kind = exc::task_cmd_t::KIND_PAUSE;
  tk.task_seq = 13;
  tk.message = "dig cycle 1/2: paused";
  model.on_task(tk, 0);
  Station station(TeleopMap{}, {});
  std::string all = frame_text(model, station);
  EXPECT_NE(all.find("task   DIG #12 PAUSED"), std::string::npos) << all;
  EXPECT_NE(all.find("last command PAUSE #13"), std::string::npos) << all;
  tk.state = exc::task_status_t::STATE_FAILED;
  tk.message = "dig cycle 1/2: stopped: teleop deadman released";  // the wire keeps 63
  model.on_task(tk, 0);
  all = frame_text(model, station);
  EXPECT_NE(all.find("task   DIG #12 FAILED"), std::string::npos) << all;
  EXPECT_EQ(all.find("PAUSE #13 FAILED"), std::string::npos) << all;
  // The reason is whole on its own row (it would not fit beside the task), with what to do.
  EXPECT_NE(all.find("       " + tk.message + " - hold space"), std::string::npos) << all;
  // A new task names itself.
  tk.kind = exc::task_cmd_t::KIND_GRADE;
  tk.task_seq = 14;
  tk.state = exc::task_status_t::STATE_RUNNING;
  tk.message = "grade: approach";
  model.on_task(tk, 0);
  all = frame_text(model, station);
  EXPECT_NE(all.find("task   GRADE #14 RUNNING"), std::string::npos) << all;
  EXPECT_EQ(all.find("last command"), std::string::npos) << all;
  // A refused pause changes no task: it is shown as what it is.
  tk.kind = exc::task_cmd_t::KIND_PAUSE;
  tk.task_seq = 15;
  tk.state = exc::task_status_t::STATE_REJECTED;
  tk.message = "rejected: pause: only while moving";
  model.on_task(tk, 0);
  all = frame_text(model, station);
  EXPECT_NE(all.find("task   PAUSE #15 REJECTED"), std::string::npos) << all;
  // A rejected dig is no running task: a pause after it is not about it.
  tk.kind = exc::task_cmd_t::KIND_DIG;
  tk.task_seq = 16;
  tk.message = "rejected: not enabled";
  model.on_task(tk, 0);
  tk.kind = exc::task_cmd_t::KIND_PAUSE;
  tk.task_seq = 17;
  tk.state = exc::task_status_t::STATE_RUNNING;
  tk.message = "pausing: decelerating on the path";
  model.on_task(tk, 0);
  all = frame_text(model, station);
  EXPECT_NE(all.find("task   PAUSE #17 PAUSED"), std::string::npos) << all;
}

TEST(Screen, AStopThatLatchesNothingIsNotShownAsAFault) {
  StatusModel model;
  exc::arm_state_t st{};
  st.seq = 1;
  st.mode = exc::arm_state_t::MODE_NEUTRAL;
  st.enabled = true;
  st.fault_code = 16;
  st.fault_text = "teleop deadman released";
  model.on_state(st, 0);
  Station station(TeleopMap{}, {});
  std::string all = frame_text(model, station);
  EXPECT_NE(all.find("stop   teleop deadman released - hold space"), std::string::npos) << all;
  EXPECT_EQ(all.find("fault  "), std::string::npos) << all;
  EXPECT_EQ(all.find("LATCHED"), std::string::npos) << all;
  st.seq = 2;
  st.enabled = false;
  st.fault_code = 19;
  st.fault_text = "not enabled: an explicit enable request is needed";
  model.on_state(st, 0);
  all = frame_text(model, station);
  EXPECT_NE(all.find("stop   not enabled: an explicit enable request is needed - press E"), std::string::npos)
      << all;
  st.seq = 3;
  st.mode = exc::arm_state_t::MODE_FAULT;
  st.fault_code = 2;
  st.fault_text = "boom inclinometer stale";
  model.on_state(st, 0);
  all = frame_text(model, station);
  EXPECT_NE(all.find("fault  LATCHED 2: boom inclinometer stale"), std::string::npos) << all;
}

TEST(Screen, ALimitHoldingTheCommandIsShownWhereNothingElseStopsTheArm) {
  // Holding a lever at the boom's soft limit: axes +0.70, duty 0, and nothing latched. The view
  // says which limit holds the command (EXC_GUIDANCE), not "no fault".
  StatusModel model;
  exc::arm_state_t st{};
  st.seq = 1;
  st.mode = exc::arm_state_t::MODE_JOINT_TELEOP;
  st.enabled = true;
  model.on_state(st, 0);
  exc::guidance_t g{};
  g.version = exc::guidance_t::GUIDANCE_VERSION;
  g.limit_bits = 1;
  g.limit_text = "boom upper soft limit";
  model.on_guidance(g, 0);
  Station station(TeleopMap{}, {});
  std::string all = frame_text(model, station);
  EXPECT_NE(all.find("limit  boom upper soft limit"), std::string::npos) << all;
  EXPECT_EQ(all.find("fault  none"), std::string::npos) << all;
  g.limit_bits = 0;
  g.limit_text = "";
  model.on_guidance(g, 0);
  EXPECT_NE(frame_text(model, station).find("fault  none"), std::string::npos);
  g.version = exc::guidance_t::GUIDANCE_VERSION + 1;  // another version: not read
  g.limit_bits = 1;
  g.limit_text = "boom upper soft limit";
  model.on_guidance(g, 0);
  EXPECT_NE(frame_text(model, station).find("fault  none"), std::string::npos);
}

TEST(Screen, TheStationsLockSaysAskedUntilTheDaemonHoldsTheBucket) {
  StatusModel model;
  exc::arm_state_t st{};
  st.seq = 1;
  model.on_state(st, 0);
  Station station(TeleopMap{}, {});
  station.command("lock on");
  std::string all = frame_text(model, station);
  EXPECT_NE(all.find("lock asked"), std::string::npos) << all;
  EXPECT_NE(all.find("lock off"), std::string::npos) << all;  // the daemon row: both are true
  EXPECT_EQ(all.find("LOCK"), std::string::npos) << all;
  st.seq = 2;
  st.bucket_lock = true;
  model.on_state(st, 0);
  all = frame_text(model, station);
  EXPECT_NE(all.find("LOCK held"), std::string::npos) << all;
  EXPECT_NE(all.find("lock ON"), std::string::npos) << all;
}

// A truth message with the earthmoving soil's sampled profile (the fields another branch adds to
// sim_truth_t): found at compile time, drawn whole.
struct TruthWithProfile {
  double soil_profile_x0 = 4.0;
  double soil_profile_dx = 0.5;
  double soil_profile_z[4] = {-1.0, -1.2, -1.4, -1.2};
};
struct TruthWithout {
  double tip_x = 0;
};

TEST(Screen, SoilProfileFieldsAreUsedWhereTheTypeHasThem) {
  SoilProfile p;
  EXPECT_FALSE(soil_profile_of(TruthWithout{}, p));
  ASSERT_TRUE(soil_profile_of(TruthWithProfile{}, p));
  EXPECT_EQ(p.z.size(), 4u);
  TruthWithProfile none;
  none.soil_profile_dx = 0;  // "no profile" in the message
  EXPECT_FALSE(soil_profile_of(none, p));
  StatusModel model;
  model.on_profile(p);
  EXPECT_TRUE(model.soil_is_profile());
  ASSERT_EQ(model.soil().size(), 4u);
  EXPECT_DOUBLE_EQ(model.soil().at(50), -1.4);  // x = 5.0 m
  const auto view = render_side_view(model, 14, 80);
  std::size_t tildes = 0;
  for (const auto& row : view) tildes += static_cast<std::size_t>(std::count(row.begin(), row.end(), '~'));
  EXPECT_GE(tildes, 8u);  // 1.5 m of surface at 0.16 m per column, joined between samples
}

TEST(Screen, RedrawWritesOnlyChangedRows) {
  TerminalScreen screen;
  std::vector<std::string> a(24, std::string(80, ' '));
  const std::string first = screen.update(a);
  EXPECT_NE(first.find("\033[2J"), std::string::npos);  // cleared once
  a[5][3] = 'x';
  const std::string second = screen.update(a);
  EXPECT_EQ(second.find("\033[2J"), std::string::npos);  // never again: no flicker
  EXPECT_EQ(second, "\033[6;1H" + a[5]);
  EXPECT_EQ(screen.update(a), "");
}

}  // namespace
}  // namespace exc::teleop
