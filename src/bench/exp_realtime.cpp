// realtime: the daemon paced in real time as `excavatord --bus sim` runs it (without --lockstep):
// its ControlLoop on CLOCK_MONOTONIC, the plant on a thread of its own behind the bus
// (daemon::PlantThreadBus), SCHED_FIFO and locked memory where the host grants them (the loop at
// 80, the plant at 79, as excavatord does), for 60 s by default (--duration / --seconds S), under
// a CPU load this experiment starts itself: two busy processes at normal priority (SCHED_OTHER),
// killed at the end. Joint teleop streams slow sinusoids (as soak) so the arm moves throughout.
// Every figure is the daemon's own measurement (daemon::RealtimeStats, rt_stats.hpp): a cycle's
// lateness (its start minus the deadline it was due at), its compute time, arrival-to-command
// (the newest sensor frame's hand-off stamp to the command's send: the software's own share) and
// sensor-to-command age (the newest sample's measurement to the send: the sensor's filter and CAN
// delay on top). Real time on a shared host: the figures are this run's, not a bound.
#include <sched.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "bench.hpp"
#include "commission.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/core/realtime.hpp"
#include "exc/sim/sim_bus.hpp"
#include "loop_runner.hpp"
#include "plant_thread_bus.hpp"

namespace exc::bench {
namespace {

constexpr int kLoadProcesses = 2;
constexpr int kLoopPriority = 80;  // excavatord's --priority default

// Two processes spinning at normal priority; killed (SIGKILL) and reaped by the destructor.
class CpuLoad {
 public:
  explicit CpuLoad(int n) {
    for (int i = 0; i < n; ++i) {
      const pid_t pid = fork();
      if (pid == 0) {
        // Normal priority whatever the bench runs at: a child inherits its parent's policy, and a
        // load spinning at the bench's SCHED_FIFO would starve everything of lower priority.
        const sched_param normal{};
        sched_setscheduler(0, SCHED_OTHER, &normal);
        volatile std::uint64_t x = 0;
        for (;;) x = x + 1;  // busy; never returns, never allocates
      }
      if (pid > 0) pids_.push_back(pid);
    }
  }
  ~CpuLoad() {
    for (pid_t p : pids_) kill(p, SIGKILL);
    for (pid_t p : pids_) waitpid(p, nullptr, 0);
  }
  CpuLoad(const CpuLoad&) = delete;
  CpuLoad& operator=(const CpuLoad&) = delete;
  [[nodiscard]] int started() const { return static_cast<int>(pids_.size()); }

 private:
  std::vector<pid_t> pids_;
};

double s_of(std::int64_t ns) {
  return static_cast<double>(ns) * 1e-9;
}

/// What the teleop run under load counted.
struct SineRun {
  int faults = 0;
  std::string first_fault;
  std::int64_t moving = 0;  // cycles the daemon commanded motion
};

// Joint teleop streaming sinusoids for `cycles`, re-enabled after each fault (the operator's part).
SineRun run_sines(daemon::LoopRunner& runner, const daemon::ControlLoop& loop, InjectedCommands& commands,
                  const RecordingSink& sink, std::int64_t cycles, double period_s) {
  SineRun sr;
  auto& [faults, first_fault, moving] = sr;
  control::Fault last = control::Fault::kNone;
  for (std::int64_t i = 0; i < cycles; ++i) {
    const double t = static_cast<double>(i) * period_s;
    constexpr double kTwoPi = 6.283185307179586;
    commands.teleop({0.35 * std::sin(kTwoPi * t / 40.0), 0.35 * std::sin(kTwoPi * t / 30.0),
                     0.4 * std::sin(kTwoPi * t / 25.0)},
                    true);
    runner.step();
    const control::Fault f = loop.supervision().fault;
    if (f != control::Fault::kNone && last == control::Fault::kNone) {
      ++faults;
      if (first_fault.empty()) first_fault = sink.last_state.fault_text.data();
      commands.task(lcm::TaskKind::kEnable);  // an operator re-enables, so the run goes on
    }
    last = f;
    const auto& d = sink.last_state.duty;
    if (d[0] != 0.0 || d[1] != 0.0 || d[2] != 0.0) ++moving;
  }
  return sr;
}

// The planner under the same load: a grade (the live demo's, on the ZE205E's ground) is planned
// on the daemon's worker while the loop goes on cycling; the task is cancelled as soon as its
// plan is in. On a plant where that grade is out of reach it is refused and the figure is null.
void plan_a_grade(daemon::LoopRunner& runner, daemon::ControlLoop& loop, InjectedCommands& commands) {
  const std::array<double, 4> grade{7.0, -2.05, 0.0, 3.0};
  commands.task(lcm::TaskKind::kGrade, grade);
  for (std::int64_t i = 0; i < runner.cycles_in(5.0) && loop.tasks().plan_stats().plans == 0; ++i) {
    commands.teleop({0, 0, 0}, true);
    runner.step();
  }
  commands.task(lcm::TaskKind::kCancel);
  for (int i = 0; i < 3; ++i) {
    loop.send_neutral();
    runner.finish_period();
  }
}

// The daemon's own latency figures (rt_stats.hpp) and counts, as tables.
void latency_tables(Result& r, const daemon::RealtimeStats& st, std::int64_t late_cycles, int faults,
                    const daemon::PlantThreadStats& ps) {
  Table t;
  t.header = {"measure", "p50 [ms]", "p99 [ms]", "max [ms]"};
  auto row = [&](const std::string& name, const daemon::LatencyHistogram& h) {
    t.rows.push_back({name, fmt(s_of(h.percentile_ns(0.5)) * 1e3, 3),
                      fmt(s_of(h.percentile_ns(0.99)) * 1e3, 3), fmt(s_of(h.max_ns()) * 1e3, 3)});
  };
  row("cycle lateness (start - deadline)", st.lateness);
  row("cycle compute", st.compute);
  row("arrival-to-command (software)", st.arrival_to_command);
  row("sensor-to-command age (newest sample)", st.sensor_to_command);
  row("sensor-to-command age (oldest sensor)", st.sensor_to_command_oldest);
  r.tables.push_back(t);
  Table c;
  c.header = {"count", "value"};
  c.rows.push_back({"cycles", std::to_string(st.lateness.count())});
  c.rows.push_back({"late cycles (> 1/5 period)", std::to_string(late_cycles)});
  c.rows.push_back({"faults latched", std::to_string(faults)});
  c.rows.push_back({"plant thread: late wake-ups / slips",
                    std::to_string(ps.late_wakeups) + " / " + std::to_string(ps.slips)});
  r.tables.push_back(c);
}

}  // namespace

Result run_realtime(const Options& o) {
  Result r;
  r.title = "Real time: the paced daemon with the plant on its own thread, under CPU load";
  const double seconds = o.duration_s.value_or(60.0);
  const core::MachineConfig machine = core::load_machine_config(o.machine_file);
  // The load first: fork() before any thread of this run exists.
  CpuLoad load(kLoadProcesses);

  auto sim = std::make_unique<sim::SimBus>(plant_without_soil(o.plant_file), o.seed);
  daemon::PlantThreadBus bus(std::move(sim), kSubstepNs);
  InjectedCommands commands;
  RecordingSink sink;
  daemon::ControlLoop loop(machine, bus, commands, sink);
  loop.set_plan_handoff(daemon::PlanHandoff::kAsync);  // as excavatord paced in real time
  loop.send_neutral();
  bus.start();
  // As excavatord: the loop thread FIFO (this thread), the plant one below it.
  const core::RealtimeResult rt = core::configure_realtime(core::RealtimePolicy::kTry, kLoopPriority);
  const bool plant_fifo = rt.fifo && bus.set_realtime_priority(kLoopPriority - 1);
  daemon::LoopRunner runner(loop, daemon::control_period_ns(machine), bus.world_time(),
                            daemon::Pacing::kRealTime);

  const double period_s = runner.period_s();
  const auto cycles = runner.cycles_in(seconds);
  runner.run_s(0.3);
  commands.teleop({0, 0, 0}, true);
  commands.task(lcm::TaskKind::kEnable);
  runner.run_s(0.2);
  const bool engaged = loop.supervision().motion_allowed;
  const SineRun sr = run_sines(runner, loop, commands, sink, cycles, period_s);
  const int faults = sr.faults;
  const std::int64_t moving = sr.moving;
  plan_a_grade(runner, loop, commands);
  bus.stop();
  const daemon::PlanStats& plans = loop.tasks().plan_stats();
  // Back to normal scheduling for what follows in this process (the report, other experiments).
  (void)core::demote_to_normal_scheduling();

  const daemon::RealtimeStats& st = loop.realtime();
  const daemon::PlantThreadStats ps = bus.plant_stats();
  r.metric("rt_seconds", seconds);
  r.metric("rt_cycles", static_cast<double>(st.lateness.count()));
  r.metric("rt_cycle_lateness_p99_s", s_of(st.lateness.percentile_ns(0.99)));
  r.metric("rt_cycle_lateness_max_s", s_of(st.lateness.max_ns()));
  r.metric("rt_compute_p99_s", s_of(st.compute.percentile_ns(0.99)));
  r.metric("rt_arrival_to_command_p99_s", s_of(st.arrival_to_command.percentile_ns(0.99)));
  r.metric("rt_arrival_to_command_max_s", s_of(st.arrival_to_command.max_ns()));
  r.metric("rt_sensor_to_command_age_p99_s", s_of(st.sensor_to_command.percentile_ns(0.99)));
  r.metric("rt_late_cycles", static_cast<double>(runner.pacer().late_cycles));
  r.metric("rt_faults", faults);
  r.metric("planning_time_max_s",
           plans.plans > 0 ? s_of(plans.max_ns) : std::numeric_limits<double>::quiet_NaN());
  r.metric("planning_plans", static_cast<double>(plans.plans));
  r.metric("rt_load_processes", load.started());
  r.metric("rt_loop_fifo", rt.fifo ? 1.0 : 0.0);
  r.metric("rt_plant_slipped_s", s_of(ps.slipped_ns));

  r.summary =
      fmt(seconds, 0) + " s of the daemon's ControlLoop paced in real time (CLOCK_MONOTONIC, " +
      fmt(1.0 / period_s, 0) + " Hz) with the plant (in air) on its own thread behind the bus, under " +
      std::to_string(load.started()) +
      " busy processes at normal priority; joint teleop streaming sinusoids (the arm moved in " +
      fmt(100.0 * static_cast<double>(moving) / static_cast<double>(std::max<std::int64_t>(cycles, 1)), 0) +
      " % of the cycles). Loop " + (rt.fifo ? "SCHED_FIFO 80" : "SCHED_OTHER (FIFO refused)") + ", plant " +
      (plant_fifo ? "SCHED_FIFO 79" : "SCHED_OTHER") +
      ". Every figure is the daemon's own (rt_stats.hpp); percentiles are upper bucket edges (10 us).";
  latency_tables(r, st, runner.pacer().late_cycles, faults, ps);
  if (!engaged)
    r.notes.push_back("**Warning:** the daemon did not engage joint teleop; the loop ran neutral.");
  if (faults > 0)
    r.notes.push_back("**Finding:** " + std::to_string(faults) + " fault(s), the first: " + sr.first_fault);
  if (!rt.fifo) r.notes.push_back("Real-time scheduling was refused: " + rt.message);
  return r;
}

}  // namespace exc::bench
