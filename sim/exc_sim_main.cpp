// exc-sim: the simulated excavator as its own process.
//
//   exc-sim --plant FILE --bus cannelloni:HOST:PORT[:LOCAL_PORT] [--seed N] [--truth-csv FILE]
//           [--duration S] [--realtime enforce|try|ignore] [--priority N]
//       Runs the plant in real time (1 ms steps on CLOCK_MONOTONIC, clock_nanosleep) behind a
//       cannelloni UDP bus: frames from the network go to the PLC emulator, sensor and PLC
//       status frames go out. Ground truth goes to the CSV log (and to the truth hook). The
//       plant loop asks for SCHED_FIFO and locked memory as excavatord's loop does
//       (exc/core/realtime.hpp): a plant that stalls on a busy VM starves the daemon of sensor
//       frames, and its 25 ms staleness limit trips although nothing is wrong with the machine.
//   exc-sim --plant FILE --plot-side-view OUT.png      side view of the arm at three poses
//   exc-sim --plant FILE --sweep OUT.png [--joint stick] [--sweep-csv FILE]
//       constant-PWM sweeps in lock-step (paper Fig. 3a): omega against theta per duty.
//
// Exit codes: 0 ok, 1 runtime failure, 2 usage or bad plant file (the exc_cli conventions; every
// flag and its default in --help).
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "exc/can/can_bus.hpp"
#include "exc/can/cannelloni.hpp"
#include "exc/core/file_output.hpp"
#include "exc/core/realtime.hpp"
#include "exc/core/run_program.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/transport.hpp"
#include "exc/lcm/url_check.hpp"
#include "exc/sim/linkage.hpp"
#include "exc/sim/plant.hpp"
#include "exc/sim/plant_config.hpp"
#include "exc/sim/plant_family.hpp"
#include "exc/sim/sim_bus.hpp"
#include "exc/sim/truth_csv.hpp"
#include "exc/sim/truth_message.hpp"
#include "exc/sim_truth_t.hpp"
#include "exc_cli.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

struct Options {
  std::string plant;
  std::string bus;
  std::uint64_t seed = 1;
  std::string truth_csv;
  std::string lcm_url;      // "" = no EXC_SIM_TRUTH
  double duration_s = 0.0;  // 0 = until a signal
  std::string side_view_png;
  std::string sweep_png;
  std::string sweep_csv;
  std::string joint = "stick";
  std::uint64_t plant_family = 0;  // with has_family: a member of the seeded plant family
  bool has_family = false;
  std::string write_plant;       // write the plant used to this file
  std::string realtime = "try";  // --realtime, parsed by exc::core::parse_realtime_policy
  int priority = 70;             // below excavatord's loop (80): the daemon is the one that must not miss
};

constexpr const char* kDescription =
    "exc-sim: the simulated excavator as its own process.\n"
    "  exc-sim [--plant FILE] --bus cannelloni:HOST:PORT[:LOCAL_PORT] [--seed N] [--truth-csv FILE]\n"
    "          [--lcm URL] [--duration S] [--realtime enforce|try|ignore] [--priority N]\n"
    "      runs the plant in real time (1 ms steps) behind a cannelloni UDP bus\n"
    "  exc-sim [--plant FILE] --plot-side-view OUT.png      side view of the arm at three poses\n"
    "  exc-sim [--plant FILE] --sweep OUT.png [--joint boom|stick|bucket] [--sweep-csv FILE]\n"
    "      constant-PWM sweeps in lock-step (the paper's Fig. 3a)\n";

constexpr double kMaxDurationS = 365.0 * 24 * 3600;

constexpr const char* kExitStatus =
    "Exit status: 0 ok; 1 runtime failure; 2 bad arguments, a bad plant file, or real-time\n"
    "refused under --realtime=enforce.";

/// A cannelloni URL is checked here, so that a bad port is a usage error naming --bus; other
/// URLs are checked by the bus when it opens.
std::string check_bus(const std::string& url) {
  constexpr std::string_view kCannelloni = "cannelloni:";
  if (url.rfind(kCannelloni, 0) != 0) return "";
  try {
    (void)exc::can::parse_cannelloni_endpoint(std::string_view(url).substr(kCannelloni.size()));
  } catch (const std::exception& e) {
    return std::string(e.what()) + ", got '" + url + "'";
  }
  return "";
}

void build(CLI::App& app, Options& o) {
  namespace cli = exc::cli;
  cli::configure(app, "exc-sim");
  app.description(kDescription);
  app.footer(kExitStatus);
  CLI::Option* plant = cli::add_text(app, "--plant", o.plant, "FILE", "plant file (the simulated truth)");
  CLI::Option* family =
      cli::add_unsigned(app, "--plant-family", o.plant_family,
                        "instead of --plant: member SEED of the seeded family of plausible plants (5-40 t)");
  plant->excludes(family);
  cli::add_text(app, "--write-plant", o.write_plant, "FILE",
                "write the plant used (e.g. a family member) as a plant file; alone: write and exit");
  CLI::Option* bus =
      cli::add_text(app, "--bus", o.bus, "URL",
                    "serve the plant in real time on this bus: cannelloni:HOST:PORT[:LOCAL_PORT]")
          ->check(CLI::Validator(check_bus, "", "BUS"));
  cli::add_unsigned(app, "--seed", o.seed, "plant noise seed");  // plain decimal: no -1, 1e30, 1.5
  cli::add_text(app, "--truth-csv", o.truth_csv, "FILE", "with --bus: log the ground truth to this CSV file");
  cli::add_text(app, "--lcm", o.lcm_url, "URL",
                "with --bus: publish the ground truth on EXC_SIM_TRUTH at 100 Hz (benchmarks only; "
                "default: none)")
      ->check(exc::lcm::lcm_url_validator());
  // 0, or at least one 1 ms step (1e-12 rounded to 0 ns and ran for ever) and at most a year
  // (the end time in ns must fit an int64: 1e300 wrapped).
  cli::add_number(app, "--duration", o.duration_s, cli::zero_or_between(1e-3, kMaxDurationS), "S",
                  "with --bus: stop after S seconds of simulated time (0: until SIGTERM / SIGINT)");
  CLI::Option* rt =
      app.add_option("--realtime", o.realtime,
                     "with --bus: SCHED_FIFO + mlockall for the plant loop: enforce (refuse to run "
                     "without them) | try (ask, run anyway) | ignore")
          ->type_name("enforce|try|ignore")
          ->capture_default_str()
          ->check(CLI::IsMember({"enforce", "try", "ignore"}).description(""));
  CLI::Option* prio =
      cli::add_integer(app, "--priority", o.priority, 1, 99,
                       "with --bus: SCHED_FIFO priority of the plant loop, 1..99 (excavatord's: 80)");
  CLI::Option* side = cli::add_text(app, "--plot-side-view", o.side_view_png, "OUT.png",
                                    "plot a side view of the arm at three poses");
  CLI::Option* sweep = cli::add_text(app, "--sweep", o.sweep_png, "OUT.png",
                                     "constant-PWM sweeps of --joint, plotted to OUT.png");
  app.add_option("--joint", o.joint, "with --sweep: the joint swept")
      ->type_name("boom|stick|bucket")
      ->capture_default_str()
      ->check(CLI::IsMember({"boom", "stick", "bucket"}).description(""));
  CLI::Option* sweep_csv = cli::add_text(app, "--sweep-csv", o.sweep_csv, "FILE",
                                         "sweep samples to FILE (default: OUT.png.csv; alone: no plot)");
  bus->excludes(side)->excludes(sweep)->excludes(sweep_csv);
  rt->needs(bus);
  prio->needs(bus);
  side->excludes(sweep)->excludes(sweep_csv);
}

/// Parses argv into `o`. Returns -1 to go on, else the exit code (help, version, usage error).
int parse(int argc, char** argv, Options& o) {
  namespace cli = exc::cli;
  o.plant = exc::sim::default_plant_path();
  CLI::App app;
  build(app, o);
  try {
    switch (cli::parse(app, argc, argv)) {
      case cli::Parsed::kHelp:
        std::fputs(cli::help_text(app).c_str(), stdout);
        return cli::kExitOk;
      case cli::Parsed::kVersion:
        std::printf("%s\n", cli::version_line("exc-sim").c_str());
        return cli::kExitOk;
      case cli::Parsed::kRun:
        break;
    }
    o.has_family = app.count("--plant-family") > 0;
    // An output that is a directory failed late and obscurely ("cannot keep the previous file as
    // DIR.bak: Invalid argument"): refuse it up front, naming the flag.
    const std::pair<const char*, const std::string*> outputs[] = {{"--write-plant", &o.write_plant},
                                                                  {"--truth-csv", &o.truth_csv},
                                                                  {"--sweep-csv", &o.sweep_csv},
                                                                  {"--sweep", &o.sweep_png},
                                                                  {"--plot-side-view", &o.side_view_png}};
    for (const auto& [flag, path] : outputs) {
      std::error_code ec;
      if (!path->empty() && std::filesystem::is_directory(*path, ec))
        throw cli::UsageError(std::string(flag) + ": '" + *path +
                              "' is a directory, expected a file to write");
    }
    // An output over the plant file truncated it (--truth-csv PLANT): no output may be an input.
    if (!o.has_family) {
      const std::string sweep_csv =
          o.sweep_csv.empty() && !o.sweep_png.empty() ? o.sweep_png + ".csv" : o.sweep_csv;
      const std::string side_csv = o.side_view_png.empty() ? "" : o.side_view_png + ".csv";
      const std::pair<const char*, std::string> written[] = {{"--write-plant", o.write_plant},
                                                             {"--truth-csv", o.truth_csv},
                                                             {"--sweep-csv", sweep_csv},
                                                             {"--sweep", o.sweep_png},
                                                             {"--plot-side-view", o.side_view_png},
                                                             {"--plot-side-view", side_csv}};
      for (const auto& [flag, path] : written) {
        std::string why;
        if (exc::core::refuse_output_over_inputs(path, {{o.plant, "plant file (--plant)"}}, why))
          throw cli::UsageError(std::string(flag) + ": " + why);
      }
    }
    if (o.bus.empty() && o.side_view_png.empty() && o.sweep_png.empty() && o.sweep_csv.empty() &&
        o.write_plant.empty())
      throw cli::UsageError("give --bus, --plot-side-view, --sweep or --write-plant");
  } catch (const cli::UsageError& e) {
    std::fprintf(stderr, "exc-sim: error: %s\n(see exc-sim --help)\n", e.what());
    return cli::kExitUsage;
  }
  return -1;
}

std::string plot_script() {
#ifdef EXC_SIM_PLOT_SCRIPT
  if (std::filesystem::exists(EXC_SIM_PLOT_SCRIPT)) return EXC_SIM_PLOT_SCRIPT;
#endif
#ifdef EXC_SIM_INSTALLED_PLOT_SCRIPT
  return EXC_SIM_INSTALLED_PLOT_SCRIPT;
#else
  return "plot_plant.py";
#endif
}

int run_plot(const std::string& kind, const std::string& csv, const std::string& png) {
  // The system Python carries python3-matplotlib; a user's pyenv shim may not.
  const std::string py = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  // An argument vector, no shell: the file names came from the command line, and quoting them
  // into a shell command let --plot-side-view "x'$(touch INJECTED)'.png" run a command.
  const std::vector<std::string> argv{py, plot_script(), kind, csv, png};
  const exc::core::ProgramResult r = exc::core::run_program(argv);
  if (!r.ok()) {
    std::fprintf(
        stderr, "exc-sim: plotting failed (%s: %s)\n", exc::core::describe_command(argv).c_str(),
        r.started && r.error.empty() ? ("exit " + std::to_string(r.exit_code)).c_str() : r.error.c_str());
    return 1;
  }
  std::printf("wrote %s\n", png.c_str());
  return 0;
}

int side_view(const exc::sim::PlantConfig& cfg, const std::string& png) {
  exc::sim::Plant plant(cfg);
  const auto lim = plant.joint_limits();
  const std::string csv = png + ".csv";
  exc::core::AtomicOutputFile out(csv);  // the one atomic save: refuses a device, FIFO, ...
  std::FILE* f = out.stream();
  std::fprintf(f, "pose,pin,x,z\n");
  const std::array<double, 3> fr{0.15, 0.5, 0.85};
  for (int pose = 0; pose < 3; ++pose) {
    std::array<double, 3> q{};
    for (int j = 0; j < 3; ++j)
      q[j] = exc::sim::theta_to_q(j, lim.lower[j] + fr[pose] * (lim.upper[j] - lim.lower[j]));
    const exc::sim::ArmPins p = exc::sim::arm_pins(cfg.geometry, q);
    const std::pair<const char*, exc::sim::Vec2> pins[] = {
        {"C", p.c}, {"A", p.a}, {"B", p.b}, {"D", p.d}, {"F", p.f}, {"E", p.e},
        {"I", p.i}, {"K", p.k}, {"J", p.j}, {"L", p.l}, {"G", p.g}, {"tip", p.tip}};
    for (const auto& [name, v] : pins) std::fprintf(f, "%d,%s,%.4f,%.4f\n", pose, name, v.x, v.z);
  }
  std::fprintf(f, "-1,ground,%.4f,%.4f\n", cfg.soil.x_min_m,
               cfg.soil.surface_z_m - cfg.geometry.boom_foot_world_m.z);
  // The earthmoving soil's surface (docs/SOIL.md): plot_plant.py draws these rows as the profile.
  if (const exc::sim::Soil* soil = plant.soil()) {
    for (int i = 0; i < soil->cells(); i += 5)
      std::fprintf(f, "-1,soil,%.4f,%.4f\n", soil->x0() + soil->dx() * i, soil->cell_surface_z(i));
  }
  out.commit();
  return run_plot("side-view", csv, png);
}

int sweep(const exc::sim::PlantConfig& cfg_in, const std::string& joint_name, const std::string& csv_in,
          const std::string& png) {
  exc::sim::PlantConfig cfg = cfg_in;
  cfg.soil.x_min_m = 1e3;  // no load
  exc::sim::Plant plant(cfg);
  const int j = joint_name == "boom" ? 0 : joint_name == "stick" ? 1 : 2;
  const auto lim = plant.joint_limits();
  const std::string csv = csv_in.empty() ? png + ".csv" : csv_in;
  exc::core::AtomicOutputFile out(csv);
  std::FILE* f = out.stream();
  std::fprintf(f, "joint,duty,t_s,theta,omega\n");
  const std::array<double, 3> pose{0.35, 1.6, 1.0};
  for (double duty : {0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0, -0.3, -0.4, -0.5, -0.6, -0.7, -0.8, -1.0}) {
    std::array<double, 3> start = pose;
    start[j] = duty > 0 ? lim.lower[j] : lim.upper[j];
    plant.set_pose(start);
    std::array<double, 3> d{0, 0, 0};
    d[j] = duty;
    plant.set_duty(d);
    for (int k = 0; k < 20000; ++k) {
      plant.step();
      const double th = plant.theta()[j];
      if (k % 10 == 0) std::fprintf(f, "%d,%.2f,%.3f,%.5f,%.5f\n", j, duty, k * 1e-3, th, plant.omega()[j]);
      const double frac = (th - lim.lower[j]) / (lim.upper[j] - lim.lower[j]);
      if ((duty > 0 && frac > 0.995) || (duty < 0 && frac < 0.005)) break;
    }
  }
  out.commit();
  if (png.empty()) return 0;
  return run_plot("sweep", csv, png);
}

void add_ns(timespec& t, long ns) {
  t.tv_nsec += ns;
  while (t.tv_nsec >= 1'000'000'000L) t.tv_nsec -= 1'000'000'000L, ++t.tv_sec;
}

int serve(const exc::sim::PlantConfig& cfg, const Options& o) {
  exc::sim::SimBus sim(cfg, o.seed);
  std::unique_ptr<exc::can::CanBus> net = exc::can::open_bus(o.bus);
  // The CSV is written by its own thread: the 1 kHz loop only copies each row into a ring (a
  // stalled disk drops rows, counted, instead of stalling the plant).
  std::unique_ptr<exc::sim::TruthCsvWriter> csv;
  if (!o.truth_csv.empty()) {
    try {
      csv = std::make_unique<exc::sim::TruthCsvWriter>(o.truth_csv);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "exc-sim: %s\n", e.what());
      return 1;
    }
  }
  // The truth hook: the CSV log and the EXC_SIM_TRUTH publisher (benchmarks only).
  std::vector<std::function<void(const exc::sim::Truth&)>> truth_sinks;
  if (csv != nullptr)
    truth_sinks.emplace_back([w = csv.get()](const exc::sim::Truth& t) { (void)w->push(t); });
  std::unique_ptr<exc::lcm::Transport> lcm;
  if (!o.lcm_url.empty()) {
    lcm = std::make_unique<exc::lcm::LcmTransport>(o.lcm_url);
    truth_sinks.emplace_back([&lcm, seq = std::int64_t{0}](const exc::sim::Truth& t) mutable {
      const exc::sim_truth_t m = exc::sim::to_sim_truth_message(t, ++seq);
      exc::lcm::publish_message(*lcm, exc::lcm::kSimTruthChannel, m);
    });
  }
  sim.set_truth_callback([&truth_sinks](const exc::sim::Truth& t) {
    for (auto& s : truth_sinks) s(t);
  });

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  // Real time for this (the plant loop's) thread only: the CSV writer thread already exists and
  // keeps the normal policy.
  exc::core::RealtimePolicy policy = exc::core::RealtimePolicy::kTry;
  (void)exc::core::parse_realtime_policy(o.realtime, policy);  // the option's check allows only these
  const exc::core::RealtimeResult rt = exc::core::configure_realtime(policy, o.priority);
  std::printf("exc-sim: real-time: %s\n", rt.message.c_str());
  if (!rt.ok) {
    std::fprintf(stderr, "exc-sim: --realtime=enforce and real-time set-up failed: %s\n", rt.message.c_str());
    if (csv != nullptr) (void)csv->close();
    return exc::cli::kExitUsage;
  }

  constexpr long kPeriodNs = 1'000'000;
  std::array<exc::can::CanFrame, 64> out{};
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  std::uint64_t overruns = 0;
  const auto end_ns = static_cast<std::int64_t>(o.duration_s * 1e9);
  std::printf("exc-sim: plant %s, seed %llu, bus %s\n", cfg.name.c_str(),
              static_cast<unsigned long long>(o.seed), o.bus.c_str());
  std::fflush(stdout);
  while (!g_stop && (end_ns == 0 || sim.now_ns() < end_ns)) {
    exc::can::CanFrame f;
    while (net->receive(f, 0) == exc::can::IoStatus::kOk) (void)sim.send(f);
    sim.advance(kPeriodNs);
    const std::size_t n = sim.drain(out);
    for (std::size_t i = 0; i < n; ++i) (void)net->send(out[i]);
    add_ns(next, kPeriodNs);
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const long long late = (now.tv_sec - next.tv_sec) * 1'000'000'000LL + (now.tv_nsec - next.tv_nsec);
    if (late > 10 * kPeriodNs) {  // far behind: resynchronise rather than burst to catch up
      ++overruns;
      next = now;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
  if (csv != nullptr) {
    if (!csv->close())
      std::fprintf(stderr, "exc-sim: writing %s failed: %s\n", o.truth_csv.c_str(), csv->error().c_str());
    if (csv->dropped() > 0)
      std::fprintf(stderr, "exc-sim: %s: %llu of %llu truth rows dropped (writer too slow)\n",
                   o.truth_csv.c_str(), static_cast<unsigned long long>(csv->dropped()),
                   static_cast<unsigned long long>(csv->pushed()));
  }
  std::printf("exc-sim: stopped at t = %.3f s, %llu overruns\n", static_cast<double>(sim.now_ns()) * 1e-9,
              static_cast<unsigned long long>(overruns));
  return 0;
}

int run(int argc, char** argv) {
  Options o;
  if (const int code = parse(argc, argv, o); code >= 0) return code;
  exc::sim::PlantConfig cfg;
  try {
    cfg = o.has_family ? exc::sim::make_family_plant(o.plant_family) : exc::sim::load_plant(o.plant);
  } catch (const exc::sim::PlantConfigError& e) {
    std::fprintf(stderr, "exc-sim: %s\n", e.what());
    return exc::cli::kExitUsage;
  }
  if (!o.write_plant.empty()) {
    exc::sim::save_plant(cfg, o.write_plant);  // validated, atomic, previous file kept as .bak
    std::printf("exc-sim: plant %s written to %s\n", cfg.name.c_str(), o.write_plant.c_str());
    if (o.bus.empty() && o.side_view_png.empty() && o.sweep_png.empty() && o.sweep_csv.empty()) return 0;
  }
  if (!o.side_view_png.empty()) return side_view(cfg, o.side_view_png);
  if (!o.sweep_png.empty() || !o.sweep_csv.empty()) return sweep(cfg, o.joint, o.sweep_csv, o.sweep_png);
  return serve(cfg, o);
}

}  // namespace

int main(int argc, char** argv) {
  // Whatever escapes (a std::ios_failure from a plant directory aborted exc-sim) is reported and
  // is exit 1, never std::terminate.
  return exc::cli::run_main("exc-sim", [&] { return run(argc, argv); });
}
