// exc-teleop: the operator's station for excavatord (docs/OVERVIEW.md "LCM", docs/TELEOP.md).
//
//   exc-teleop [OPTIONS]                           keyboard in this terminal, live status view
//   exc-teleop --joystick DEV [OPTIONS]            a gamepad (/dev/input/js* or /dev/input/event*)
//   exc-teleop --script FILE [OPTIONS]             scripted samples (tests, demos)
//   exc-teleop task enable|disable|cancel|dig ...  one task command
//   exc-teleop task trajectory FILE                a trajectory from a CSV file; waits for its end
//   exc-teleop keygen FILE                         write a new key file (mode 0600)
//
// Every command is signed with the key file (--key) and carries the daemon's session id, the
// daemon time and a seq seeded from it (daemon_session.hpp): nothing is sent before the daemon has been
// heard, and once it has answered (EXC_REPLY, signed) only its answers are believed. The
// one-shots wait for the answer (exit 0 accepted, 1 refused, 3 no answer). Teleop samples go out at a fixed
// rate; losing the terminal (SIGHUP, end of input) or the joystick (read error, unplugged, its FIFO closed)
// sends the stop (deadman released, then DISABLE; command_stream.hpp) and exits 1.
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "command_stream.hpp"
#include "exc/arm_state_t.hpp"
#include "exc/command_reply_t.hpp"
#include "exc/core/config_schema.hpp"
#include "exc/guidance_t.hpp"
#include "exc/lcm/auth.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/command_receiver.hpp"  // monotonic_now_ns
#include "exc/lcm/transport.hpp"
#include "exc/lcm/url_check.hpp"
#include "exc/sim_truth_t.hpp"
#include "exc/task_status_t.hpp"
#include "exc_cli.hpp"
#include "input_devices.hpp"
#include "screen.hpp"
#include "station.hpp"
#include "status_model.hpp"
#include "teleop_input.hpp"
#include "teleop_map.hpp"

namespace {

using exc::lcm::monotonic_now_ns;
using exc::teleop::TeleopSample;

constexpr int kExitOk = exc::cli::kExitOk;
constexpr int kExitError = exc::cli::kExitFailure;
constexpr int kExitUsage = exc::cli::kExitUsage;
constexpr int kExitNoAnswer = 3;  ///< a one-shot got no signed answer: wrong key, or no daemon

volatile std::sig_atomic_t g_signal = 0;
void on_signal(int sig) {
  g_signal = sig;
}
/// A crash must not leave the operator's terminal raw and without a cursor.
void on_fatal(int sig) {
  exc::teleop::RawTerminal::restore_now();
  static const char show[] = "\033[?25h\r\n";
  (void)!::write(STDOUT_FILENO, show, sizeof(show) - 1);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

void install_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;  // no SA_RESTART: poll() returns and the loop sees the flag
  sigemptyset(&sa.sa_mask);
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaction(s, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  for (int s : {SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL}) std::signal(s, on_fatal);
}

struct Options {
  std::string key_file;
  std::string url = exc::lcm::kDefaultUrl;
  std::string client_id = "exc-teleop";
  double rate_hz = 50.0;
  std::string script;
  std::string joystick;
  std::string joystick_format = "auto";
  std::string map_file;
  std::string pattern;  ///< "" = the map's
  std::vector<double> dig, grade;
  std::string trajectory;
  double duration_s = 0;
  bool quiet = false;
  bool print_map = false;
  exc::teleop::TeleopMap map;
  exc::teleop::TaskPresets presets;
  std::vector<std::string> positional;  ///< {"keygen", FILE} or {"task", KIND, ARGS...}; empty: stream
};

constexpr const char* kDescription =
    R"(exc-teleop: the operator's station for excavatord. Streams signed exc.teleop_cmd_t on EXC_TELEOP at a
fixed rate from the keyboard in this terminal (hold space, then WASD / IJKL as the two sticks),
a gamepad (--joystick) or a script (--script); sends task commands (enable, disable, cancel,
dig, grade, pause, resume, trajectory) on EXC_TASK from keys or the ':' command line; shows
EXC_STATE, EXC_TASK_STATUS and EXC_SIM_TRUTH as a live 80x24 view with a side view of the arm.
Take control first (E, or `task enable`) with the same --client-id. docs/TELEOP.md has the keys,
maps and patterns.
  exc-teleop [OPTIONS]                                  stream keyboard / joystick / script input
  exc-teleop [OPTIONS] task enable|disable|cancel|pause|resume
  exc-teleop [OPTIONS] task dig X_M Z_M DEPTH_M
  exc-teleop [OPTIONS] task grade X_M Z_M SLOPE_RAD LENGTH_M
  exc-teleop [OPTIONS] task trajectory FILE | T_S TH1 TH2 TH3 [T_S TH1 TH2 TH3 ...]
  exc-teleop keygen FILE
Every `task` command waits for the daemon's signed answer on EXC_REPLY and prints it: exit 0 when
accepted, 1 with the daemon's reason when refused, 3 when no answer came (a stop is sent again).
`task trajectory` then waits for the trajectory's end in EXC_TASK_STATUS, prints it and exits 0 on
SUCCEEDED, 1 with the daemon's reason otherwise (the deadman must be held meanwhile, e.g. by a
station streaming with the same --client-id: the daemon needs it for every automation task).
)";

constexpr const char* kExitStatus =
    "Exit status: 0 ok (a `task` command: the daemon accepted it); 1 runtime failure (key file refused,\n"
    "LCM or publishing failed, script, joystick or trajectory unreadable, the terminal or the joystick\n"
    "lost: the stop was sent; a stop the daemon did not confirm; a `task` command refused by the daemon,\n"
    "with its reason; `task trajectory` FAILED, CANCELLED or no status); 2 bad arguments or a bad map\n"
    "file (or standard input not a terminal for the keyboard); 3 a `task` command got no signed answer\n"
    "(\"no answer: wrong key or no daemon?\").";

struct Text {
  std::string key_out;            ///< keygen FILE
  std::vector<std::string> args;  ///< task KIND's arguments
};

void build(CLI::App& app, Options& o, Text& t) {
  namespace cli = exc::cli;
  cli::configure(app, "exc-teleop");
  app.description(kDescription);
  app.footer(kExitStatus);
  app.require_subcommand(0, 1);
  app.fallthrough();  // options of the program may also follow the subcommand
  cli::add_text(app, "--key", o.key_file, "FILE",
                "key file (64 hex characters, mode 0600 or 0400, see keygen); required but for keygen");
  cli::add_text(app, "--lcm", o.url, "URL", "LCM URL")->check(exc::lcm::lcm_url_validator());
  cli::add_text(app, "--client-id", o.client_id, "ID", "client id, 1..31 printable characters without spaces")
      ->check(CLI::Validator(
          [](const std::string& s) {
            exc::lcm::ClientId id;
            return id.assign(s) ? std::string() : "must be 1..31 printable ASCII characters without spaces";
          },
          "", "CLIENTID"));
  cli::add_number(app, "--rate", o.rate_hz, cli::between(20, 50), "HZ",
                  "teleop publish rate, 20..50 Hz (the daemon stops the arm after its teleop timeout)");
  CLI::Option* script = cli::add_text(app, "--script", o.script, "FILE",
                                      "play FILE: lines 't_s mode a1 a2 a3 lock deadman' (mode "
                                      "joint|cartesian, axes in [-1,1], lock/deadman 0|1)");
  CLI::Option* joystick =
      cli::add_text(app, "--joystick", o.joystick, "DEV",
                    "read a gamepad: /dev/input/jsN, /dev/input/eventN, or a FIFO / file of "
                    "recorded events (with --joystick-format)");
  script->excludes(joystick);
  app.add_option("--joystick-format", o.joystick_format, "event format of --joystick")
      ->type_name("auto|js|evdev")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "js", "evdev"}).description(""));
  cli::add_text(app, "--map", o.map_file, "FILE",
                "input map (config/teleop/gamepad.yaml: pattern, sticks, buttons, dead band, expo, key "
                "repeat); default: the built-in one (--print-map)");
  app.add_option("--pattern", o.pattern, "control pattern, overrides the map's")
      ->type_name("iso|sae")
      ->check(CLI::IsMember({"iso", "sae"}).description(""));
  cli::add_numbers(app, "--dig", o.dig, 3, "X_M Z_M DEPTH_M", "what the D key digs (S0 point, depth)");
  cli::add_numbers(app, "--grade", o.grade, 4, "X_M Z_M SLOPE_RAD LENGTH_M", "what the G key grades");
  cli::add_text(app, "--trajectory", o.trajectory, "FILE",
                "what the T key sends: CSV t_s,theta_boom_rad,theta_stick_rad,theta_bucket_rad");
  cli::add_number(app, "--duration", o.duration_s, cli::at_least(0), "S",
                  "stop after S seconds (keyboard / joystick; 0: until q)");
  cli::add_switch(app, "--quiet", o.quiet, "no status view or status lines");
  cli::add_switch(app, "--print-map", o.print_map,
                  "print the input map in force (--map or built in) and exit");

  CLI::App* keygen = app.add_subcommand("keygen", "write a new random key file (mode 0600)");
  keygen->add_option("FILE", t.key_out, "the key file to create")
      ->type_name("")
      ->required()
      ->check(cli::non_empty());
  CLI::App* task = app.add_subcommand("task", "send one signed task command on EXC_TASK and exit");
  task->require_subcommand(1, 1);
  task->add_subcommand("enable", "take control (the same --client-id streams teleop afterwards)");
  task->add_subcommand("disable", "give control back");
  task->add_subcommand("cancel", "cancel the running task");
  task->add_subcommand("pause", "pause the running dig or grade on its path (a stop: any client may)");
  task->add_subcommand("resume", "resume the paused dig or grade (the client holding control)");
  task->add_subcommand("dig", "dig at (X_M, Z_M) in S0 down to DEPTH_M")
      ->add_option("X_M Z_M DEPTH_M", t.args, "target x, z [m] and depth [m]")
      ->type_name("")
      ->expected(3)
      ->required();
  task->add_subcommand("grade", "grade from (X_M, Z_M) along SLOPE_RAD for LENGTH_M")
      ->add_option("X_M Z_M SLOPE_RAD LENGTH_M", t.args, "start x, z [m], slope [rad], length [m]")
      ->type_name("")
      ->expected(4)
      ->required();
  task->add_subcommand(
          "trajectory",
          "joint-space trajectory: a CSV FILE (t_s,theta_boom_rad,theta_stick_rad,theta_bucket_rad "
          "per line) or the waypoints inline (T_S TH1 TH2 TH3 each); waits for its end")
      ->add_option("FILE | T_S TH1 TH2 TH3", t.args,
                   "a CSV file, or time [s] and joint angles [rad] of each waypoint, repeated")
      ->type_name("")
      ->expected(1, -1)
      ->required();
}

/// Parses argv into `o`. Returns -1 to go on, else the exit code (help, version, usage error).
int parse_options(int argc, char** argv, Options& o) {
  namespace cli = exc::cli;
  Text t;
  CLI::App app;
  build(app, o, t);
  try {
    switch (cli::parse(app, argc, argv)) {
      case cli::Parsed::kHelp:
        std::cout << cli::help_text(app);
        return kExitOk;
      case cli::Parsed::kVersion:
        std::cout << cli::version_line("exc-teleop") << "\n";
        return kExitOk;
      case cli::Parsed::kRun:
        break;
    }
    if (app.got_subcommand("keygen")) {
      o.positional = {"keygen", t.key_out};
    } else if (CLI::App* task = app.get_subcommand("task"); task->parsed()) {
      o.positional = {"task", task->get_subcommands().front()->get_name()};
      o.positional.insert(o.positional.end(), t.args.begin(), t.args.end());
      if (o.positional[1] == "trajectory" && t.args.size() != 1 && t.args.size() % 4 != 0) {
        throw cli::UsageError(
            "task trajectory: expected FILE, or T_S TH1 TH2 TH3 for each waypoint (4*N "
            "numbers); got " +
            std::to_string(t.args.size()) + " arguments");
      }
    }
    if (!o.print_map && (o.positional.empty() || o.positional[0] != "keygen")) {
      if (o.key_file.empty())
        throw cli::UsageError("--key FILE is required (commands are signed; see `exc-teleop keygen`)");
    }
  } catch (const cli::UsageError& e) {
    std::cerr << "exc-teleop: error: " << e.what() << "\n(see exc-teleop --help)\n";
    return kExitUsage;
  }
  // The map file and the presets: bad files are named with their position.
  try {
    if (!o.map_file.empty()) o.map = exc::teleop::load_teleop_map(o.map_file);
  } catch (const exc::core::ConfigError& e) {
    std::cerr << "exc-teleop: " << e.what() << "\n";
    return kExitUsage;
  }
  if (o.pattern == "iso") o.map.pattern = exc::teleop::Pattern::kIso;
  if (o.pattern == "sae") o.map.pattern = exc::teleop::Pattern::kSae;
  if (o.dig.size() == 3) o.presets.dig = {{o.dig[0], o.dig[1], o.dig[2]}};
  if (o.grade.size() == 4) o.presets.grade = {{o.grade[0], o.grade[1], o.grade[2], o.grade[3]}};
  if (!o.trajectory.empty()) {
    exc::task_cmd_t msg{};
    std::string error;
    if (!exc::teleop::load_trajectory_file(o.trajectory, msg, error)) {
      std::cerr << "exc-teleop: " << error << "\n";
      return kExitError;
    }
    o.presets.trajectory = msg;
    o.presets.trajectory_file = o.trajectory;
  }
  return -1;
}

int run_keygen(const Options& o) {
  std::string error;
  if (!exc::lcm::write_key_file(o.positional[1], exc::lcm::Key::generate(), error)) {
    std::cerr << "exc-teleop: " << error << "\n";
    return kExitError;
  }
  std::cout << "wrote " << o.positional[1] << " (mode 0600)\n";
  return kExitOk;
}

/// A one-shot command's message: `task trajectory FILE` reads the CSV, the rest parse_task.
/// Returns -1 to go on, else the exit code.
int task_message(const Options& o, exc::task_cmd_t& msg) {
  std::string error;
  const bool file = o.positional.size() == 3 && o.positional[1] == "trajectory";
  if (file) {
    if (!exc::teleop::load_trajectory_file(o.positional[2], msg, error)) {
      std::cerr << "exc-teleop: " << error << "\n";
      return kExitError;
    }
    return -1;
  }
  if (!exc::teleop::parse_task({o.positional.begin() + 1, o.positional.end()}, msg, error)) {
    std::cerr << "exc-teleop: " << error << "\n";
    return kExitUsage;
  }
  return -1;
}

/// Waits for the end of the trajectory sent as `sent` (EXC_TASK_STATUS with its seq in a final
/// state, or a cancel's "cancelled" after it ran) for at most its duration plus 10 s. Prints the
/// outcome; 0 on SUCCEEDED, else 1 with the daemon's reason.
int wait_for_trajectory(const Options& o, const exc::task_cmd_t& sent, exc::lcm::Transport& lcm,
                        std::optional<exc::task_status_t>& status) {
  namespace ts = exc::teleop;
  const double duration_s = sent.params.empty() ? 0.0 : sent.params[sent.params.size() - 4];
  const std::int64_t start = monotonic_now_ns();
  const std::int64_t answer_by = start + 3'000'000'000;
  const std::int64_t end_by = start + static_cast<std::int64_t>((duration_s + 10.0) * 1e9);
  const auto final_state = [](std::int8_t state) {
    return state == exc::task_status_t::STATE_SUCCEEDED || state == exc::task_status_t::STATE_CANCELLED ||
           state == exc::task_status_t::STATE_FAILED || state == exc::task_status_t::STATE_REJECTED;
  };
  bool answered = false;
  std::int8_t shown = -1;
  while (g_signal == 0) {
    const std::int64_t now = monotonic_now_ns();
    if (status) {
      const exc::task_status_t& st = *status;
      const bool mine = st.task_seq == sent.seq;
      answered = answered || mine;
      if (mine && st.state != shown && !final_state(st.state) && !o.quiet) {
        std::cout << "trajectory " << ts::task_state_name(st.state) << ": " << st.message << std::endl;
        shown = st.state;
      }
      // Ours, ended; or, once it ran, ended by another command (a cancel, a disable).
      const bool ended_by_other = answered && !mine && st.kind != exc::task_cmd_t::KIND_PAUSE &&
                                  st.kind != exc::task_cmd_t::KIND_RESUME && final_state(st.state) &&
                                  st.state != exc::task_status_t::STATE_REJECTED;
      if ((mine && final_state(st.state)) || ended_by_other) {
        const char* state = ts::task_state_name(st.state);
        if (mine && st.state == exc::task_status_t::STATE_SUCCEEDED) {
          if (!o.quiet) std::cout << "trajectory SUCCEEDED: " << st.message << "\n";
          return kExitOk;
        }
        std::cerr << "exc-teleop: trajectory " << (mine ? state : "ended") << ": "
                  << (mine ? "" : std::string(ts::task_kind_name(st.kind)) + " " + state + ": ") << st.message
                  << "\n";
        return kExitError;
      }
    }
    if (!answered && now > answer_by) {
      std::cerr << "exc-teleop: no EXC_TASK_STATUS for the trajectory within 3 s on " << o.url << "\n";
      return kExitError;
    }
    if (now > end_by) {
      std::cerr << "exc-teleop: the trajectory (" << duration_s << " s) has not ended after "
                << duration_s + 10.0 << " s" << (status ? std::string(": ") + status->message : std::string())
                << "\n";
      return kExitError;
    }
    lcm.handle(20);
  }
  std::cerr << "exc-teleop: " << strsignal(g_signal) << " while waiting; the trajectory goes on (cancel it "
            << "with `exc-teleop task cancel`)\n";
  return kExitError;
}

int run_task(const Options& o, const exc::lcm::Key& key, exc::lcm::Transport& lcm) {
  namespace ts = exc::teleop;
  exc::task_cmd_t msg{};
  if (const int code = task_message(o, msg); code >= 0) return code;
  std::string error;
  ts::CommandStream stream(lcm, key, o.client_id);
  exc::lcm::subscribe_message<exc::arm_state_t>(lcm, exc::lcm::kStateChannel,
                                                [&](const exc::arm_state_t& m) { stream.on_state(m); });
  std::optional<exc::task_status_t> status;
  exc::lcm::subscribe_message<exc::task_status_t>(lcm, exc::lcm::kTaskStatusChannel,
                                                  [&](const exc::task_status_t& m) { status = m; });
  lcm.subscribe(exc::lcm::kReplyChannel,
                [&](std::string_view, std::span<const std::uint8_t> bytes) { stream.on_reply(bytes); });
  if (!exc::lcm::wait_for_daemon(lcm, stream.session(), 3000)) {
    std::cerr << "exc-teleop: no EXC_STATE from excavatord within 3 s on " << o.url << "; nothing sent\n";
    return kExitError;
  }
  // Wait for the daemon's answer (command_stream.hpp): success only when it says so.
  exc::command_reply_t answer;
  const std::string what = o.positional[1];
  switch (stream.send_and_wait(msg, answer, error, [] { return g_signal != 0; })) {
    case ts::TaskOutcome::kNotSent:
      std::cerr << "exc-teleop: " << error << " (" << o.url << ")\n";
      return kExitError;
    case ts::TaskOutcome::kNoAnswer:
      std::cerr << "exc-teleop: task " << what << ": " << error << " (no signed answer on "
                << exc::lcm::kReplyChannel << " for client '" << o.client_id << "' on " << o.url << ")\n";
      return kExitNoAnswer;
    case ts::TaskOutcome::kRefused:
      std::cerr << "exc-teleop: " << what << " "
                << (answer.result == exc::command_reply_t::RESULT_REJECTED
                        ? std::string("REJECTED")
                        : std::string("refused (") + ts::result_name(answer.result) + ")")
                << ": " << answer.reason << "\n";
      return kExitError;
    case ts::TaskOutcome::kAccepted:
      break;
  }
  if (!o.quiet)
    std::cout << "task " << what << " accepted as " << o.client_id << ": " << answer.reason << "\n";
  if (msg.kind != exc::task_cmd_t::KIND_TRAJECTORY) return kExitOk;
  msg.seq = answer.seq;  // the stream stamped its own copy; what arrived meanwhile is kept
  return wait_for_trajectory(o, msg, lcm, status);
}

/// Why the stream ended.
enum class End { kQuit, kScriptDone, kDuration, kSignal, kTerminalLost, kDeviceLost };

void write_all(int fd, const std::string& s) {
  std::size_t off = 0;
  while (off < s.size()) {
    const ssize_t w = ::write(fd, s.data() + off, s.size() - off);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return;  // the terminal is gone: nothing to draw on
    off += static_cast<std::size_t>(w);
  }
}

std::string status_line(const exc::teleop::StatusModel& model, const TeleopSample& s, std::uint64_t sent,
                        std::int64_t now) {
  char buf[320];
  const char* mode = s.mode == exc::lcm::TeleopMode::kJoint ? "joint" : "cart";
  int n = std::snprintf(buf, sizeof(buf), "tx#%llu %s [%+.2f %+.2f %+.2f]%s%s | ",
                        static_cast<unsigned long long>(sent), mode, s.axes[0], s.axes[1], s.axes[2],
                        s.bucket_lock ? " LOCK" : "", s.deadman ? " DEADMAN" : " (deadman off)");
  const auto& st = model.state();
  if (!st) {
    std::snprintf(buf + n, sizeof(buf) - static_cast<std::size_t>(n), "no EXC_STATE yet");
  } else {
    std::snprintf(buf + n, sizeof(buf) - static_cast<std::size_t>(n),
                  "%s%s th=[%+.3f %+.3f %+.3f] tip=(%.2f, %.2f) m link %s%s%s",
                  exc::teleop::mode_name(st->mode), st->enabled ? " en" : "", st->theta[0], st->theta[1],
                  st->theta[2], st->tip_x, st->tip_z, exc::teleop::to_string(model.link(now)),
                  st->fault_code != 0 ? " FAULT: " : "", st->fault_code != 0 ? st->fault_text.data() : "");
  }
  return buf;
}

// What the stream reads: a script, or a gamepad and / or this terminal's keyboard.
struct StreamInputs {
  std::vector<exc::teleop::ScriptStep> script;
  std::unique_ptr<exc::teleop::InputDevice> device;
  exc::teleop::RawTerminal terminal;
  bool keyboard = false;
  bool scripted = false;
  bool screen_on = false;
  std::string name;  ///< for the view's caption
};

// Opens what the options name. Returns an exit code when one cannot be opened, nullopt when all is
// ready (the station then knows the gamepad's numbering).
std::optional<int> open_inputs(const Options& o, exc::teleop::Station& station, StreamInputs& in) {
  if (!o.script.empty()) {
    std::string error;
    if (!exc::teleop::load_script_file(o.script, in.script, error)) {
      std::cerr << "exc-teleop: " << error << "\n";
      return kExitError;
    }
  }
  if (!o.joystick.empty()) {
    const auto format = o.joystick_format == "js"      ? exc::teleop::DeviceFormat::kJs
                        : o.joystick_format == "evdev" ? exc::teleop::DeviceFormat::kEvdev
                                                       : exc::teleop::DeviceFormat::kAuto;
    std::string error;
    in.device = exc::teleop::InputDevice::open(o.joystick, format, o.map, error);
    if (!in.device) {
      std::cerr << "exc-teleop: " << error << "\n";
      return kExitError;
    }
    station.use_device(in.device->format());
  }
  in.scripted = !in.script.empty();
  // The keyboard: always when there is nothing else; with a joystick too if stdin is a terminal.
  if (!in.scripted) {
    in.keyboard = in.terminal.enable();
    if (!in.keyboard && !in.device) {
      std::cerr << "exc-teleop: standard input is not a terminal; use --script FILE or --joystick DEV\n";
      return kExitUsage;
    }
  }
  in.screen_on = !o.quiet && ::isatty(STDOUT_FILENO) && !in.scripted;
  in.name = in.scripted ? "script " + o.script
            : in.device ? std::string(exc::teleop::to_string(in.device->format())) + " " + in.device->name() +
                              (in.keyboard ? " + keyboard" : "")
                        : "keyboard";
  return std::nullopt;
}

// Feeds the station what the terminal and the gamepad have ready (never waits). Returns why the
// stream must end (a signal, the terminal or the device gone) with the words for it.
std::optional<End> read_inputs(const Options& o, StreamInputs& in, exc::teleop::Station& station,
                               std::int64_t& now, std::string& lost_why) {
  pollfd fds[2];
  nfds_t n = 0;
  if (in.keyboard) fds[n++] = {STDIN_FILENO, POLLIN, 0};
  if (in.device) fds[n++] = {in.device->fd(), POLLIN, 0};
  const int rc = ::poll(fds, n, 0);
  now = monotonic_now_ns();
  if (g_signal != 0) {
    lost_why = g_signal == SIGHUP ? "the terminal hung up (SIGHUP)" : strsignal(g_signal);
    return g_signal == SIGHUP ? End::kTerminalLost : End::kSignal;
  }
  if (rc > 0 && in.keyboard && fds[0].revents != 0) {
    unsigned char buf[64];
    const ssize_t r = ::read(STDIN_FILENO, buf, sizeof(buf));
    if (r > 0) {
      for (ssize_t i = 0; i < r; ++i) station.key(buf[i], now);
      station.end_of_read();
    } else if (r == 0 || (errno != EAGAIN && errno != EINTR)) {
      lost_why = r == 0 ? "end of input on the terminal" : std::string("terminal: ") + std::strerror(errno);
      return End::kTerminalLost;
    }
  }
  if (in.device && (in.keyboard ? rc > 0 && fds[1].revents != 0 : rc > 0)) {
    std::vector<exc::teleop::DeviceEvent> events;
    std::string why;
    const bool alive = in.device->read(events, why);
    for (const auto& e : events) station.device_event(e);
    if (!alive) {
      lost_why = "joystick '" + o.joystick + "': " + why;
      return End::kDeviceLost;
    }
  }
  return std::nullopt;
}

// Sends the task commands the station asked for and shows what the daemon answered: to the task
// commands, and a change in how it takes the stream. Without the view each goes to stderr.
void exchange_tasks(const Options& o, const StreamInputs& in, exc::teleop::Station& station,
                    exc::teleop::CommandStream& stream, std::int8_t& teleop_result_shown, std::int64_t now) {
  const bool to_stderr = !o.quiet && !in.screen_on;
  for (const exc::task_cmd_t& t : station.take_tasks()) {
    std::string why;
    if (stream.send(t, why)) {
      stream.track(t, now);
      station.note("sent " + station.message());
    } else {
      station.note(std::string(exc::teleop::task_kind_name(t.kind)) + " not sent: " + why);
      if (to_stderr) std::fprintf(stderr, "exc-teleop: %s\n", station.message().c_str());
    }
  }
  for (const std::string& note : stream.poll_tasks(now)) {
    station.note(note);
    if (to_stderr) std::fprintf(stderr, "exc-teleop: %s\n", note.c_str());
  }
  if (const auto& a = stream.last_teleop_answer(); a && a->result != teleop_result_shown) {
    teleop_result_shown = a->result;
    station.note(std::string("teleop ") + exc::teleop::result_name(a->result) + ": " + a->reason);
    if (to_stderr) std::fprintf(stderr, "exc-teleop: %s\n", station.message().c_str());
  }
}

// Leaves the machine stopped and says how the stream went; returns the exit code. A script that
// ran to its end only releases the deadman (the control stays, as after any sample); every other
// way out also gives control back.
int finish_stream(const Options& o, const StreamInputs& in, End end, const std::string& lost_why,
                  exc::lcm::TeleopMode mode, exc::teleop::CommandStream& stream,
                  const exc::teleop::StatusModel& model, const exc::teleop::TerminalScreen& screen) {
  const bool disable = end != End::kScriptDone;
  const bool confirmed = stream.stop(mode, disable);
  // A daemon that answers this station must also confirm its stop (command_stream.hpp).
  const bool unconfirmed = stream.session().verified() && !confirmed;
  if (in.screen_on) write_all(STDOUT_FILENO, screen.leave());
  exc::teleop::RawTerminal::restore_now();  // before the summary is printed
  const bool lost = end == End::kTerminalLost || end == End::kDeviceLost;
  if (lost) std::fprintf(stderr, "exc-teleop: %s: stop sent (deadman released, disable)\n", lost_why.c_str());
  if (!o.quiet) {
    std::fprintf(stderr,
                 "exc-teleop: sent %llu teleop messages and %llu task commands (%llu failed), received %llu "
                 "EXC_STATE\n",
                 static_cast<unsigned long long>(stream.teleop_sent()),
                 static_cast<unsigned long long>(stream.tasks_sent()),
                 static_cast<unsigned long long>(stream.failures()),
                 static_cast<unsigned long long>(model.states()));
  }
  if (unconfirmed) {
    std::fprintf(stderr, "exc-teleop: the daemon did not confirm the stop (%s) within the retries\n",
                 disable ? "deadman released, disable" : "deadman released");
  }
  if (lost || unconfirmed) return kExitError;
  return stream.failures() == 0 ? kExitOk : kExitError;
}

// The interactive (or scripted) station: samples at the stream rate, task commands as asked,
// the view at 10 Hz (or a status line a second), LCM handled in between.
int run_stream(const Options& o, const exc::lcm::Key& key, exc::lcm::Transport& lcm) {
  exc::teleop::Station station(o.map, o.presets);
  StreamInputs in;
  if (const auto code = open_inputs(o, station, in)) return *code;
  exc::teleop::TerminalScreen screen;
  exc::teleop::StatusModel model;
  exc::teleop::CommandStream stream(lcm, key, o.client_id);
  exc::lcm::subscribe_message<exc::arm_state_t>(lcm, exc::lcm::kStateChannel, [&](const exc::arm_state_t& m) {
    model.on_state(m, monotonic_now_ns());
    stream.on_state(m);
  });
  exc::lcm::subscribe_message<exc::task_status_t>(
      lcm, exc::lcm::kTaskStatusChannel,
      [&](const exc::task_status_t& m) { model.on_task(m, monotonic_now_ns()); });
  exc::lcm::subscribe_message<exc::sim_truth_t>(
      lcm, exc::lcm::kSimTruthChannel,
      [&](const exc::sim_truth_t& m) { model.on_truth(m, monotonic_now_ns()); });
  exc::lcm::subscribe_message<exc::guidance_t>(
      lcm, exc::lcm::kGuidanceChannel,
      [&](const exc::guidance_t& m) { model.on_guidance(m, monotonic_now_ns()); });
  lcm.subscribe(exc::lcm::kReplyChannel,
                [&](std::string_view, std::span<const std::uint8_t> bytes) { stream.on_reply(bytes); });
  std::int8_t teleop_result_shown = exc::command_reply_t::RESULT_ACCEPTED;

  const auto period_ns = static_cast<std::int64_t>(1e9 / o.rate_hz);
  const std::int64_t start = monotonic_now_ns();
  std::int64_t next = start;
  std::int64_t next_status = start;
  std::optional<End> end;
  std::string lost_why;
  TeleopSample sample;
  TeleopSample attempted;  // the last sample handed to the stream (sent or not)
  while (!end) {
    std::int64_t now = 0;
    if ((end = read_inputs(o, in, station, now, lost_why))) break;
    const double t_s = static_cast<double>(now - start) * 1e-9;
    if (in.scripted) {
      const auto s = exc::teleop::sample_at(in.script, t_s);
      if (!s) {
        end = End::kScriptDone;
        break;
      }
      sample = *s;
    } else {
      sample = station.sample(now);
    }
    if (station.quit()) end = End::kQuit;
    if (o.duration_s > 0 && t_s >= o.duration_s) end = End::kDuration;
    if (end) break;
    exchange_tasks(o, in, station, stream, teleop_result_shown, now);
    if (now >= next) {
      stream.send(sample);
      attempted = sample;
      // Never burst to catch up after a stall: skip to the next period boundary.
      next += period_ns * (1 + (now - next) / period_ns);
    } else if (exc::teleop::is_release(attempted, sample)) {
      // A release goes out now, not up to a period later (command_stream.hpp); the rate resumes
      // a full period after it.
      stream.send(sample);
      attempted = sample;
      next = now + period_ns;
    }
    if (!o.quiet && now >= next_status) {
      if (in.screen_on) {
        write_all(
            STDOUT_FILENO,
            screen.update(exc::teleop::render_frame({model, station, stream, o.client_id, in.name, now})));
        next_status = now + 100'000'000;  // 10 Hz is smooth enough and cheap over ssh
      } else {
        std::fprintf(stderr, "%s\n",
                     status_line(model, stream.last_sent(), stream.teleop_sent(), now).c_str());
        next_status += 1'000'000'000;
      }
    }
    const std::int64_t wait_ns = std::max<std::int64_t>(0, next - monotonic_now_ns());
    lcm.handle(static_cast<int>(std::min<std::int64_t>(wait_ns / 1'000'000, 5)));
  }
  return finish_stream(o, in, *end, lost_why, sample.mode, stream, model, screen);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const int code = parse_options(argc, argv, o); code >= 0) return code;
  if (o.print_map) {
    std::cout << exc::teleop::teleop_map_to_yaml(o.map);
    return kExitOk;
  }
  if (!o.positional.empty() && o.positional[0] == "keygen") return run_keygen(o);
  std::string error;
  const auto key = exc::lcm::load_key_file(o.key_file, error);
  if (!key) {
    std::cerr << "exc-teleop: " << error << " (refusing to start without this station's key)\n";
    return kExitError;
  }
  install_signals();
  try {
    exc::lcm::LcmTransport lcm(o.url);
    return o.positional.empty() ? run_stream(o, *key, lcm) : run_task(o, *key, lcm);
  } catch (const std::exception& e) {
    exc::teleop::RawTerminal::restore_now();
    std::cerr << "exc-teleop: " << e.what() << "\n";
    return kExitError;
  }
}
