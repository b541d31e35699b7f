#include "daemon.hpp"

#include <sodium.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>
#include <thread>

#include "bus_backends.hpp"
#include "control_loop.hpp"
#include "exc/can/can_bus.hpp"
#include "exc/control/modes.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/lcm/auth.hpp"
#include "exc/lcm/command_receiver.hpp"
#include "exc/lcm/state_publisher.hpp"
#include "exc/lcm/transport.hpp"
#include "lcm_io.hpp"
#include "loop_runner.hpp"
#include "notify.hpp"
#include "pacer.hpp"
#include "plant_thread_bus.hpp"
#include "realtime.hpp"
#include "session_log.hpp"

namespace exc::daemon {

std::atomic<bool> g_stop_requested{false};

namespace {

extern "C" void on_signal(int) {
  g_stop_requested.store(true);
}

const char* task_state_name(std::int8_t state) {
  switch (state) {
    case exc::task_status_t::STATE_IDLE:
      return "idle";
    case exc::task_status_t::STATE_ACCEPTED:
      return "accepted";
    case exc::task_status_t::STATE_RUNNING:
      return "running";
    case exc::task_status_t::STATE_SUCCEEDED:
      return "succeeded";
    case exc::task_status_t::STATE_CANCELLED:
      return "cancelled";
    case exc::task_status_t::STATE_FAILED:
      return "failed";
    case exc::task_status_t::STATE_REJECTED:
      return "rejected";
    default:
      return "unknown";
  }
}

// One console line of EXC_STATE. A pose is printed only when the estimate has one (a sensor never
// heard makes its angles NaN: "theta=[unknown]", not a made-up pose); the sensors' part names every
// sensor that is not healthy, with its age ("boom never heard", "stick stale 41 ms").
std::string status_line(const lcm::ArmStateSnapshot& s) {
  constexpr const char* kSensor[] = {"boom", "stick", "bucket", "cab"};
  // core::SensorHealth's values, short (core::to_string's are sentences).
  constexpr const char* kHealth[] = {"ok", "never heard", "stale", "frozen", "jump", "error", "rate stale"};
  auto health_name = [&](std::int8_t v) { return v >= 0 && v <= 6 ? kHealth[v] : "unknown"; };
  char buf[160];
  std::snprintf(
      buf, sizeof buf, "t=%7.2fs mode=%-16s ", static_cast<double>(s.time_ns) * 1e-9,
      control::to_string(static_cast<control::Mode>(s.mode == exc::arm_state_t::MODE_FAULT ? 0 : s.mode)));
  std::string line = buf;
  const bool pose = std::all_of(s.theta.begin(), s.theta.end(), [](double t) { return std::isfinite(t); }) &&
                    std::isfinite(s.tip_x) && std::isfinite(s.tip_z);
  if (pose) {
    std::snprintf(buf, sizeof buf, "theta=[%6.3f %6.3f %6.3f] tip=(%6.3f, %6.3f) m ", s.theta[0], s.theta[1],
                  s.theta[2], s.tip_x, s.tip_z);
  } else {
    std::snprintf(buf, sizeof buf, "theta=[unknown] tip=unknown ");
  }
  line += buf;
  std::snprintf(buf, sizeof buf, "duty=[%5.2f %5.2f %5.2f] ", s.duty[0], s.duty[1], s.duty[2]);
  line += buf;
  std::string bad;
  for (std::size_t i = 0; i < 4; ++i) {
    if (s.sensor_health[i] == 0) continue;
    if (static_cast<core::SensorHealth>(s.sensor_health[i]) == core::SensorHealth::kNeverSeen) {
      std::snprintf(buf, sizeof buf, "%s%s never heard", bad.empty() ? "" : ", ", kSensor[i]);
    } else if (!std::isfinite(s.sensor_age_s[i])) {
      std::snprintf(buf, sizeof buf, "%s%s %s, no valid sample", bad.empty() ? "" : ", ", kSensor[i],
                    health_name(s.sensor_health[i]));
    } else {
      std::snprintf(buf, sizeof buf, "%s%s %s %.0f ms", bad.empty() ? "" : ", ", kSensor[i],
                    health_name(s.sensor_health[i]), 1e3 * s.sensor_age_s[i]);
    }
    bad += buf;
  }
  if (bad.empty()) {
    std::snprintf(buf, sizeof buf, "sensor age %2.0f ms",
                  1e3 * *std::max_element(s.sensor_age_s.begin(), s.sensor_age_s.end()));
    line += buf;
  } else {
    line += "sensors: " + bad;
  }
  // The loop's real-time figures since start (p99 refreshed once a second).
  std::snprintf(buf, sizeof buf, "  late %lld (max %.1f ms) p99 lateness %.2f ms, arrival-to-command %.2f ms",
                static_cast<long long>(s.overrun_count), 1e3 * s.lateness_max_s, 1e3 * s.lateness_p99_s,
                1e3 * s.arrival_to_command_p99_s);
  line += buf;
  line += "  ";
  line += s.fault_code != 0 ? s.fault_text.data() : "ok";
  line += "\n";
  return line;
}

// The plant thread's step: the simulator's own (exc-sim paces the same 1 ms).
constexpr std::int64_t kPlantStepNs = 1'000'000;

// The loop's real-time percentiles (rt_stats.hpp), for the summary: p50 / p99 / max in ms.
std::string realtime_line(const RealtimeStats& r) {
  auto fig = [](const char* name, const LatencyHistogram& h) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "%s %.3f / %.3f / %.3f", name,
                  static_cast<double>(h.percentile_ns(0.5)) * 1e-6,
                  static_cast<double>(h.percentile_ns(0.99)) * 1e-6, static_cast<double>(h.max_ns()) * 1e-6);
    return std::string(buf);
  };
  return "real time p50 / p99 / max [ms]: " + fig("lateness", r.lateness) + ", compute " +
         fig("", r.compute).substr(1) + ", arrival-to-command " + fig("", r.arrival_to_command).substr(1) +
         ", sensor-to-command " + fig("", r.sensor_to_command).substr(1);
}

// The summary's verdict on each inclinometer at the end: "boom ok, stick never heard, ...".
std::string sensors_summary(const core::EstimatedState& e) {
  constexpr const char* kSensor[] = {"boom", "stick", "bucket", "cab"};
  std::string text;
  for (std::size_t i = 0; i < 4; ++i) {
    if (!text.empty()) text += ", ";
    text += kSensor[i];
    if (e.health[i] == core::SensorHealth::kNeverSeen) {
      text += " never heard";
    } else if (e.health[i] == core::SensorHealth::kOk) {
      text += " ok";
    } else {
      text += std::string(" ") + core::to_string(e.health[i]);
    }
  }
  return text;
}

// Prints one status line per interval from its own thread, so the loop never writes to a terminal.
class Console {
 public:
  Console(LcmIo& io, std::ostream& out, double interval_s) : io_(io), out_(out), interval_s_(interval_s) {
    if (interval_s_ > 0) thread_ = std::thread([this] { run(); });
  }
  ~Console() { stop(); }
  void stop() {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  void run() {
    std::unique_lock<std::mutex> lock(m_);
    while (!cv_.wait_for(lock, std::chrono::duration<double>(interval_s_), [this] { return stop_; })) {
      lcm::TaskStatusSnapshot ts;
      if (io_.read_console(ts)) {
        out_ << "task: " << task_state_name(ts.state) << " (" << ts.message.data() << ")\n";
      }
      lcm::ArmStateSnapshot s;
      if (!io_.read_console(s)) continue;
      out_ << status_line(s) << std::flush;
    }
  }

  LcmIo& io_;
  std::ostream& out_;
  double interval_s_;
  std::mutex m_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

// Start-up steps of run_daemon, each its own function so that run_daemon reads as the service's
// life: refuse what cannot run (exit 2 with the reason), run the loop, stop neutral, summarise.

// The command keys: a file is one shared key, a directory one <client_id>.key per operator station
// (auth.hpp); no file, a random key nobody else knows (every command fails authentication).
std::optional<lcm::KeyRing> command_keys(const Options& o, std::ostream& err) {
  if (o.key_file.empty()) {
    std::array<std::uint8_t, lcm::kKeyBytes> random{};
    randombytes_buf(random.data(), random.size());
    err << "excavatord: no --key given: every command will be refused (monitor only)\n";
    return lcm::KeyRing::shared(lcm::Key(random));
  }
  std::string why;
  std::optional<lcm::KeyRing> k = lcm::load_keys(o.key_file, why);
  if (!k) err << "excavatord: key file refused: " << why << "\n";
  return k;
}

// The bus and the time the loop lives in. A simulator paced in real time runs on a thread of its
// own behind the bus (the loop meets it as it meets a machine, in the simulated machine's time:
// CLOCK_MONOTONIC that pauses when the plant's thread is held up); in lock-step the runner steps it
// between cycles.
struct OpenedBus {
  std::unique_ptr<can::CanBus> bus;
  PlantThreadBus* plant_thread = nullptr;  // inside `bus` when the plant has a thread
  can::TimeSource* time = nullptr;
};

std::optional<OpenedBus> open_daemon_bus(const Options& o, const core::MachineConfig& machine,
                                         std::ostream& err) {
  OpenedBus b;
  try {
    register_bus_backends();
    const auto ids = ControlLoop::rx_ids(machine);
    b.bus = can::open_bus(o.bus, ids, can::BusOptions{.seed = o.seed});
  } catch (const std::exception& e) {
    err << "excavatord: bus '" << o.bus << "': " << e.what() << "\n";
    return std::nullopt;
  }
  if (b.bus->own_time() != nullptr && !o.lockstep) {
    auto threaded = std::make_unique<PlantThreadBus>(std::move(b.bus), kPlantStepNs);
    b.plant_thread = threaded.get();
    b.bus = std::move(threaded);
  }
  // The plant thread's world, the bus's own (a lock-step simulator's) or CLOCK_MONOTONIC.
  b.time = b.plant_thread != nullptr      ? &b.plant_thread->world_time()
           : b.bus->own_time() != nullptr ? b.bus->own_time()
                                          : &can::monotonic_time();
  return b;
}

// What the service's run measured, for the summary.
struct RunTally {
  double wall_s = 0.0;
  double tip_path_m = 0.0;
};

// The loop until SIGTERM / SIGINT / --duration: a cycle, the service manager's watchdog, the
// tip's path, the rest of the period.
RunTally run_cycles(const Options& o, ControlLoop& loop, LoopRunner& runner, SystemdNotifier& notifier) {
  const std::int64_t max_cycles = o.duration_s > 0 ? runner.cycles_in(o.duration_s) : -1;
  const auto wall_start = std::chrono::steady_clock::now();
  RunTally t;
  Eigen::Vector2d last_tip = Eigen::Vector2d::Zero();
  bool have_tip = false;
  while (!g_stop_requested.load(std::memory_order_relaxed) &&
         (max_cycles < 0 || runner.cycles() < max_cycles)) {
    runner.cycle();
    if (runner.cycles() == 1) notifier.ready();
    notifier.cycle(monotonic_ns(), loop.healthy());
    const core::EstimatedState& e = loop.estimate();
    if (e.valid) {
      if (have_tip) t.tip_path_m += (e.pose.bucket_tip_m - last_tip).norm();
      last_tip = e.pose.bucket_tip_m;
      have_tip = true;
    }
    runner.finish_period();
  }
  t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return t;
}

// Shutdown: neutral with the enable bit clear, a few times over, one period apart (each frame
// advances the alive counter), so one refused frame cannot leave the last duty standing until the
// PLC watchdog.
void send_shutdown_neutral(ControlLoop& loop, LoopRunner& runner, std::ostream& err) {
  int neutral_sent = 0;
  for (int i = 0; i < 3; ++i) {
    if (loop.send_neutral()) ++neutral_sent;
    if (i < 2) runner.finish_period();
  }
  if (neutral_sent == 0) err << "excavatord: warning: no neutral frame reached the bus at shutdown\n";
}

// The summary lines the service prints when it stops.
void print_summary(std::ostream& out, const ControlLoop& loop, const LoopRunner& runner,
                   const lcm::CommandReceiver& receiver, const PlantThreadBus* plant_thread,
                   const RunTally& t) {
  const LoopCounts& c = loop.counts();
  const PacerStats& p = runner.pacer();
  const lcm::ReceiverCounts rc = receiver.counts();
  const control::SupervisorOutput& sup = loop.supervision();
  char last_fault[64];
  control::describe_fault(sup.fault, sup.fault_joint, sup.fault_value, sup.fault_limit, last_fault,
                          sizeof last_fault);
  out << "summary: " << c.cycles << " cycles (" << static_cast<double>(c.cycles) * runner.period_s()
      << " s of control, " << t.wall_s << " s wall), moving in " << c.cycles_moving << ", late cycles "
      << p.late_cycles << ", max lateness " << static_cast<double>(p.max_lateness_ns) * 1e-6
      << " ms, max cycle " << static_cast<double>(c.max_cycle_ns) * 1e-6 << " ms\n"
      << "summary: " << realtime_line(loop.realtime()) << "\n"
      << "summary: frames rx " << c.frames_rx << " (unknown " << c.frames_unknown << "), tx failures "
      << c.tx_failures << ", faults latched " << c.faults << ", last: " << last_fault << "\n"
      << "summary: sensors: " << sensors_summary(loop.estimate()) << "\n"
      << "summary: teleop samples used " << c.teleop_accepted << ", tasks " << c.tasks_accepted
      << " (rejected " << c.tasks_rejected << "), commands dropped " << rc.gate.dropped_abnormal()
      << ", not in control " << rc.gate.of(lcm::DropReason::kNotController) << ", lost "
      << rc.gate.lost_teleop << ", answers " << rc.replies_sent << ", tip path " << t.tip_path_m << " m\n";
  if (plant_thread != nullptr) {
    const PlantThreadStats ps = plant_thread->plant_stats();
    out << "summary: plant thread: " << ps.steps << " steps, late wake-ups " << ps.late_wakeups
        << ", max lateness " << static_cast<double>(ps.max_lateness_ns) * 1e-6 << " ms, slipped "
        << static_cast<double>(ps.slipped_ns) * 1e-6 << " ms in " << ps.slips << "\n";
  }
  const PlanStats& plans = loop.tasks().plan_stats();
  out << "summary: plans " << plans.plans << " (on the planning worker), planning time max "
      << static_cast<double>(plans.max_ns) * 1e-6 << " ms, mean "
      << (plans.plans > 0 ? static_cast<double>(plans.sum_ns) * 1e-6 / static_cast<double>(plans.plans) : 0.0)
      << " ms\n";
  out << std::flush;
}

}  // namespace

int run_daemon(const Options& o, std::ostream& out, std::ostream& err) {
  core::MachineConfig machine;
  try {
    machine = core::load_machine_config(o.machine_file);
  } catch (const std::exception& e) {
    err << "excavatord: machine file refused: " << e.what() << "\n";
    return 2;
  }
  if (!lcm::sodium_ready()) {
    err << "excavatord: libsodium failed to initialise\n";
    return 2;
  }
  std::optional<lcm::KeyRing> keys = command_keys(o, err);
  if (!keys) return 2;
  std::optional<OpenedBus> opened = open_daemon_bus(o, machine, err);
  if (!opened) return 2;
  PlantThreadBus* const plant_thread = opened->plant_thread;

  std::unique_ptr<lcm::Transport> transport;
  try {
    transport = std::make_unique<lcm::LcmTransport>(o.lcm_url);
  } catch (const std::exception& e) {
    err << "excavatord: LCM '" << o.lcm_url << "': " << e.what() << "\n";
    return 2;
  }
  // Commands are judged stale by the daemon time they echo, against the teleop timeout.
  lcm::ReceiverConfig receiver_config;
  receiver_config.gate.max_age_ns = static_cast<std::int64_t>(machine.safety.teleop_timeout_s * 1e9);
  receiver_config.key_path = o.key_file;    // re-read every 2 s: removing a station's key revokes it
  std::unique_ptr<SessionLog> session_log;  // --log DIR: frames, state and commands, events
  try {
    if (!o.log_dir.empty()) session_log = open_session_log(o, *transport, opened->bus);
  } catch (const std::exception& e) {
    err << "excavatord: --log '" << o.log_dir << "': " << e.what() << "\n";
    return 2;
  }
  can::CanBus& bus = *opened->bus;  // the LoggingBus when --log
  lcm::CommandReceiver receiver(*transport, std::move(*keys), receiver_config);
  lcm::StatePublisher publisher(*transport);
  LcmIo io(receiver, publisher);

  std::optional<ControlLoop> loop;
  try {
    loop.emplace(machine, bus, io, session_log ? session_log->sink(io) : static_cast<StateSink&>(io));
  } catch (const std::exception& e) {
    err << "excavatord: " << e.what() << "\n";
    return 2;
  }
  loop->send_neutral();  // start-up is neutral, before anything else happens
  // Paced in real time the loop never waits for the planning worker; in lock-step it does, with
  // simulated time standing still (a run stays reproducible).
  loop->set_plan_handoff(o.lockstep ? PlanHandoff::kWait : PlanHandoff::kAsync);

  // The helper threads must not inherit a real-time policy the service manager gave the process.
  const bool was_realtime = demote_to_normal_scheduling();
  // A simulated bus publishes its ground truth as exc-sim --lcm does (calibration --sim-truth).
  // (On the simulator itself: its truth hook then runs on the plant thread, which is stopped
  // before this publisher goes.)
  const std::unique_ptr<SimTruthPublisher> sim_truth =
      publish_sim_truth(plant_thread != nullptr ? plant_thread->inner() : unlogged(bus), *transport);
  receiver.start();
  publisher.start();
  if (session_log) session_log->start();
  Console console(io, out, o.status_interval_s);
  // Real-time set-up after the helper threads exist, so only this (the loop) thread is FIFO.
  const RealtimeResult rt = configure_realtime(o.lockstep ? RealtimePolicy::kIgnore : o.realtime, o.priority);
  out << "excavatord " << EXC_VERSION << ": machine " << machine.name << " (" << o.machine_file << "), bus "
      << o.bus << ", lcm " << o.lcm_url << (o.lockstep ? ", lock-step" : "") << "\nreal-time: " << rt.message
      << (was_realtime ? " (helper threads moved to SCHED_OTHER)" : "") << "\n"
      << std::flush;
  if (!rt.ok) {
    err << "excavatord: --realtime=enforce and real-time set-up failed: " << rt.message << "\n";
    receiver.stop();
    publisher.stop();
    return 2;
  }

  if (plant_thread != nullptr) {
    plant_thread->start();
    // The machine does not wait for the loop: on a real-time host the plant gets a priority too,
    // one below the loop's.
    if (rt.fifo && !plant_thread->set_realtime_priority(std::max(1, o.priority - 1)))
      err << "excavatord: warning: the plant thread could not get SCHED_FIFO\n";
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  SystemdNotifier notifier;
  // One cycle per PLC command frame: the runner owns the machine file's period (10 ms = 100 Hz as
  // shipped) and hands it to the loop and the bus's time.
  LoopRunner runner(*loop, control_period_ns(machine), *opened->time,
                    o.lockstep ? Pacing::kLockstep : Pacing::kRealTime);
  const RunTally tally = run_cycles(o, *loop, runner, notifier);
  send_shutdown_neutral(*loop, runner, err);
  if (plant_thread != nullptr) plant_thread->stop();  // the neutral frames reach the plant first
  notifier.stopping();
  if (session_log) session_log->stop();  // after the last neutral frame
  console.stop();
  receiver.stop();
  publisher.stop();
  print_summary(out, *loop, runner, receiver, plant_thread, tally);
  if (session_log) out << "summary: " << session_log->summary() << "\n" << std::flush;
  return 0;
}

}  // namespace exc::daemon
