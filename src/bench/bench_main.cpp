// exc-bench: the paper's experiments and the product's figures, reproducible in simulation.
//
//   exc-bench EXPERIMENT [--plant FILE|NAME|family:SEED] [--machine FILE] [--seed N] [--duration S]
//                        [--json FILE] [--out DIR]
//   exc-bench list
//   exc-bench all [--out DIR] [--plant ...] [--seed N] [--plants LIST] [--gen-seeds N]   (default DIR: docs)
//   exc-bench generalization [--seeds N] [--first S] [--duration S] [--json FILE] [--out DIR]
//
// Exit status: 0 done, 1 an experiment failed, 2 bad usage or input.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench.hpp"
#include "commission.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/sim/plant_config.hpp"
#include "exc/sim/plant_family.hpp"
#include "exc_cli.hpp"

namespace exc::bench {

const std::vector<Experiment>& experiments() {
  static const std::vector<Experiment> list = {
      {"sim_speed", "lock-step plant speed (alone and with the daemon loop) and loop compute time",
       run_sim_speed},
      {"stroke_times", "full-duty extend/retract stroke time per cylinder vs published figures",
       run_stroke_times},
      {"pwm_sweep", "constant-PWM stick sweeps: omega vs theta (the paper's Fig. 3(a))", run_pwm_sweep},
      {"estimator", "velocity estimate vs truth (RMS, lag, standstill noise) and angle error", run_estimator},
      {"sensor_dynamics", "boom inclinometer error at start/reversal/stop, fused vs plain",
       run_sensor_dynamics},
      {"joint_teleop_step", "joint-teleop steps: rise, settling, steady state vs prediction (Table I, FF)",
       run_joint_teleop_step},
      {"safety_latency", "fault injection -> daemon neutral command and PLC applied neutral",
       run_safety_latency},
      {"plant_realism", "the plant's strokes, valves, stops and drift against published ranges",
       run_plant_realism},
      {"velocity",
       "FF / PID / FF-PID joint velocity: steps and periodic demands vs truth (Table I, Figs. 8-9)",
       run_velocity},
      {"trajectory", "Eq. (13) tip lines and the letters FUXI via IK: max tip error vs truth (Fig. 10)",
       run_trajectory},
      {"teleop", "Cartesian teleop (Eq. 14) of a rectangle: mean tip error vs truth (Fig. 11)", run_teleop},
      {"bucket_lock", "bucket lock (Eq. 15) under boom/stick motion, slow and fast: angle error (Fig. 12)",
       run_bucket_lock},
      {"soak",
       "simulated hours (default 2) of joint teleop in lock-step: cycle time and memory, start vs end",
       run_soak},
      {"dig", "semi-automatic dig (Section V-D): cycle time and bucket fill on the earthmoving soil",
       run_dig},
      {"grade", "semi-automatic grade (Section V-D): finished surface vs design line, RMS and max",
       run_grade},
      {"calibration", "exc-calibrate-arm through the daemon: arm parameters and still tip error vs truth",
       run_calibration},
      {"joint_model", "exc-fit-joints sweeps through the daemon: held-out PWM error, seconds of motion",
       run_joint_model},
      {"generalization",
       "commissions unseen family members (--seeds N, --first S) and runs the headline experiments on each: "
       "median and worst per figure, failures named",
       run_generalization_experiment},
      {"valve_timing", "exc-fit-joints collect-timing/fit-timing through the daemon: valve timing vs truth",
       run_valve_timing},
      {"realtime",
       "the paced daemon, the plant on its own thread, 60 s (--seconds S) under 2 busy processes: lateness, "
       "arrival-to-command, faults",
       run_realtime},
  };
  return list;
}

namespace {

constexpr const char* kDescription =
    "exc-bench: runs an experiment on the simulated excavator (the daemon's ControlLoop on the MuJoCo\n"
    "plant, in lock-step), prints its table and, with --json, writes {experiment, plant, seed, metrics,\n"
    "paper}. --out DIR also writes DIR/results/EXPERIMENT.json, trace files and PNG plots. `all` runs\n"
    "every experiment and writes DIR/RESULTS.md. Without --machine, config/machines/<plant name>.yaml\n"
    "is used; with --plant and a nominal machine file (provenance nominal) the plant is commissioned first\n"
    "(both calibrations through the in-process daemon, cached in $TMPDIR/excavatord-commission/ by plant,\n"
    "nominal file, seed and the exc-bench executable's sha256) unless\n"
    "--no-commission. `commission` writes the calibrated file to --out (a file there, not a directory).\n"
    "  exc-bench EXPERIMENT [--plant FILE|NAME|family:SEED] [--machine FILE] [--seed N] [--duration S]\n"
    "                       [--json FILE] [--out DIR]\n"
    "  exc-bench list\n"
    "  exc-bench commission --plant P --machine NOMINAL.yaml --out CALIBRATED.yaml\n"
    "  exc-bench all [--out DIR] [--plant FILE|NAME|family:SEED] [--machine FILE] [--seed N] [--duration "
    "S]\n"
    "                [--plants LIST]   (RESULTS.md's goals table on further plants; default\n"
    "                                   xe75d,family:7,family:11; `all` always commissions)\n"
    "                [--gen-seeds N]   (RESULTS.md's generalization section on N unseen family members)\n"
    "  exc-bench generalization [--seeds N] [--first S] [--duration S] [--json FILE] [--out DIR]\n"
    "                (commissions family:S .. family:S+N-1 from their installers' nominal files, runs the\n"
    "                 headline experiments on each; median and worst per figure, failures named)\n";

constexpr const char* kExitStatus =
    "Exit status: 0 done; 1 an experiment failed; 2 bad arguments, or a bad plant or machine file.";

using UsageError = cli::UsageError;

// The seeds the gains and goals were tuned on: the family members of RESULTS.md's goals table
// (family:7, family:11) and the shipped plants. The generalization's default range starts far
// above them, so its figures are on machines nobody tuned for.
// Every family member anything was tuned, diagnosed for a constant or made a test on: the goals
// table's (7, 11), the gain rule's (13), the accelerometer-only filter's (3, 25, test 4), the dig's
// and the trajectory placement's tests (5, 28, 60).
constexpr std::uint64_t kTuningSeeds[] = {3, 4, 5, 7, 11, 13, 25, 28, 60};
constexpr std::uint64_t kGenFirstSeed = 1000;
// `all`'s generalization section: ten members (about 20 s of wall time each when commissioned).
constexpr std::uint64_t kAllGenSeeds = 10;

std::string resolve_plant(const std::string& arg) {
  std::error_code ec;
  // A member of the seeded family is written out as a plant file (the plant file's own writer),
  // so every experiment, and a user reading the result, sees an ordinary plant file.
  std::optional<std::uint64_t> seed;
  try {
    seed = family_seed(arg);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());  // names --plant and the spec itself
  }
  if (seed) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "excavatord-family";
    std::filesystem::create_directories(dir);
    const std::filesystem::path file = dir / ("family-" + std::to_string(*seed) + ".yaml");
    sim::save_plant(sim::make_family_plant(*seed), file.string());
    return file.string();
  }
  if (std::filesystem::is_regular_file(arg, ec)) return arg;
  if (arg.find('/') == std::string::npos && arg.find('.') == std::string::npos) {
    const std::string p = sim::plant_path(arg);
    if (std::filesystem::is_regular_file(p, ec)) return p;
  }
  throw UsageError("--plant: no plant file '" + arg + "'");
}

/// What the command line gives, before the plant and machine files are resolved.
struct Command {
  Options o;
  std::string plant = "ze205e";
  double duration_s = 0.0;
  bool no_commission = false;
  /// `all` only: the further plants of the goals table ("none": just the main plant).
  std::string plants = "xe75d,family:7,family:11";
  /// generalization: members family:first .. family:first+seeds-1.
  std::uint64_t gen_seeds = 10;
  std::uint64_t gen_first = kGenFirstSeed;
  /// all only: members of the generalization section (0: none).
  std::uint64_t all_gen_seeds = kAllGenSeeds;
};

void build(CLI::App& app, Command& c) {
  cli::configure(app, "exc-bench");
  app.description(kDescription);
  app.footer(kExitStatus);
  app.require_subcommand(1, 1);
  // The options belong to the program, so that --help lists them once; they may stand before or
  // after the experiment (subcommands fall through to them).
  app.fallthrough();
  cli::add_text(app, "--plant", c.plant, "FILE|NAME|family:SEED",
                "plant file, the name of one in sim/plants/, or family:SEED (a generated plant, written to "
                "$TMPDIR/excavatord-family/)");
  cli::add_text(app, "--machine", c.o.machine_file, "FILE",
                "machine file the daemon believes (default: config/machines/<plant name>.yaml)");
  cli::add_unsigned(app, "--seed", c.o.seed, "plant noise seed");
  cli::add_number(app, "--duration,--seconds", c.duration_s, cli::Range{0.0, 3600.0, true, "in (0, 3600]"},
                  "S",
                  "experiment length override, in (0, 3600] s (sim_speed: simulated seconds; default: the "
                  "experiment's own)")
      ->default_str("");
  cli::add_text(app, "--json", c.o.json_file, "FILE", "EXPERIMENT only: write the result object to FILE");
  cli::add_text(
      app, "--out", c.o.out_dir, "DIR",
      "write DIR/results/: JSON, traces and plots (all: also DIR/RESULTS.md; default for all: docs)");
  cli::add_text(app, "--plants", c.plants, "LIST",
                "all only: further plants, comma-separated, on which the experiments with goals run again "
                "(commissioned) for RESULTS.md's goals table; 'none' for none (default: "
                "xe75d,family:7,family:11)");
  cli::add_unsigned(app, "--seeds", c.gen_seeds, "generalization only: how many family members (default 10)");
  cli::add_unsigned(
      app, "--first", c.gen_first,
      "generalization only: the first member's seed (default 1000: above the tuning seeds 7, 11)");
  cli::add_unsigned(app, "--gen-seeds", c.all_gen_seeds,
                    "all only: family members of RESULTS.md's generalization section, from seed 1000 "
                    "(default 10; 0: none)");
  app.add_flag("--no-commission", c.no_commission,
               "with --plant and a nominal machine file: benchmark the nominal file as it is");
  for (const Experiment& e : experiments()) app.add_subcommand(e.name, e.description);
  app.add_subcommand(
      "commission",
      "calibrate --machine (nominal) on --plant through the in-process daemon; write --out FILE");
  app.add_subcommand("list", "print the experiments, one a line: NAME<TAB>DESCRIPTION");
  app.add_subcommand("all", "run every experiment and write DIR/RESULTS.md");
}

/// Resolves the plant and machine files of `c` (refusing bad ones here, with their
/// file:line:column message, rather than inside an experiment).
Options resolve_for(const Command& c, const std::string& what, bool plant_given, bool duration_given) {
  Options o = c.o;
  if (duration_given) o.duration_s = c.duration_s;
  o.plant_file = resolve_plant(c.plant);
  o.plant_name = std::filesystem::path(o.plant_file).stem().string();
  if (o.machine_file.empty() && family_seed(c.plant)) {
    // A member of the family has no machine file: write the installer's nominal one (sensors as
    // mounted, catalogue lengths), which commissioning then calibrates.
    const std::string base = find_machine_file("ze205e");
    if (!base.empty()) {
      const std::filesystem::path file =
          std::filesystem::path(o.plant_file).replace_extension(".nominal.yaml");
      core::save_machine_config(
          installer_nominal(load_plant_source(o.plant_file), core::load_machine_config(base)), file);
      o.machine_file = file.string();
    }
  }
  if (o.machine_file.empty()) {
    o.machine_file = find_machine_file(o.plant_name);
    if (o.machine_file.empty()) {
      throw UsageError("no machine file for plant '" + o.plant_name +
                       "': pass --machine FILE (`exc-bench commission --plant P --machine NOMINAL --out "
                       "FILE` makes one by calibration)");
    }
  } else {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(o.machine_file, ec))
      throw UsageError("--machine: no file '" + o.machine_file + "'");
  }
  // Refuse a bad machine file here, with its file:line:column message, not inside an experiment.
  const core::MachineConfig m = core::load_machine_config(o.machine_file);
  // docs/OVERVIEW.md "exc-bench output": a plant benchmarked with a nominal machine file is commissioned
  // first, as a user would. The calibration experiments commission themselves (they report it).
  const bool self_commissioning =
      what == "calibration" || what == "joint_model" || what == "commission" || what == "valve_timing";
  // `all` writes RESULTS.md, whose accuracy figures are promised on calibrated files: it
  // commissions its plant whether --plant was typed or defaulted.
  if ((plant_given || what == "all") && !c.no_commission && is_nominal(m) && !self_commissioning &&
      what != "list") {
    std::string log;
    o.nominal_machine_file = o.machine_file;
    o.machine_file = commissioned_machine_file(o.plant_file, o.machine_file, o.seed, log);
    std::cerr << "exc-bench: " << log << "\n";
  }
  return o;
}

Options resolve(const CLI::App& app, const Command& c) {
  return resolve_for(c, app.get_subcommands().front()->get_name(), app.count("--plant") > 0,
                     app.count("--duration") > 0);
}

/// The comma-separated plant list of --plants ("none" or empty: none).
std::vector<std::string> split_plants(const std::string& list) {
  std::vector<std::string> out;
  if (list.empty() || list == "none") return out;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = list.find(',', start);
    const std::string item =
        list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (item.empty()) throw UsageError("--plants: an empty item in '" + list + "'");
    out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

Result run_one(const Experiment& e, const Options& o) {
  const std::int64_t t0 = monotonic_ns();
  Result r = e.run(o);
  r.experiment = e.name;
  // An experiment over plants of its own (generalization) names them itself.
  const bool on_this_plant = r.plant.empty();
  if (on_this_plant) r.plant = o.plant_file;
  if (r.machine.empty()) r.machine = o.machine_file;
  if (on_this_plant && !o.nominal_machine_file.empty())
    r.notes.push_back("Machine file `" + o.machine_file + "`: commissioned on this plant from the nominal `" +
                      o.nominal_machine_file + "` (exc-bench commission; " + commission_key_note() + ").");
  r.seed = o.seed;
  r.wall_time_s = static_cast<double>(monotonic_ns() - t0) * 1e-9;
  return r;
}

void save_outputs(const Result& r, const Options& o, bool plot) {
  if (!o.json_file.empty()) write_text_file(o.json_file, result_json(r));
  if (!o.out_dir.empty()) {
    const std::string dir = o.out_dir + "/results";
    write_text_file(dir + "/" + r.experiment + ".json", portable_paths(result_json(r)));
    write_traces(r, dir);
    if (plot && !r.plots.empty()) run_plot_script(dir, {r.experiment});
  }
}

/// The experiments `wanted` (default: those the goals table needs), run on one further plant
/// (commissioned first); their JSON goes to OUT/results/plants/PLANT/ unless out_dir is empty.
PlantResults run_on_plant(const Command& base, const std::string& plant, bool duration_given,
                          const std::string& out_dir,
                          const std::set<std::string>& wanted = goal_experiments()) {
  Command c = base;
  c.plant = plant;
  c.o.machine_file.clear();  // each plant's own (or its installer's nominal) file
  PlantResults pr;
  pr.plant = plant;
  bool commissioned = false;
  for (const Experiment& e : experiments()) {
    if (wanted.count(e.name) == 0) continue;
    std::cerr << "exc-bench: " << plant << ": " << e.name << " ..." << std::flush;
    try {
      // The calibration experiments commission themselves; the others share the cached file.
      Options o = resolve_for(c, e.name, true, duration_given);
      if (!o.nominal_machine_file.empty()) commissioned = true;
      o.out_dir.clear();
      o.quiet = true;
      Result r = run_one(e, o);
      std::cerr << " " << fmt(r.wall_time_s, 1) << " s\n";
      if (!out_dir.empty()) {
        const std::string dir = out_dir + "/results/plants/" + sanitize_plant(plant);
        write_text_file(dir + "/" + r.experiment + ".json", portable_paths(result_json(r)));
      }
      if (pr.machine.empty() && !o.nominal_machine_file.empty()) pr.machine = o.machine_file;
      pr.results.push_back(std::move(r));
    } catch (const std::exception& ex) {
      std::cerr << "\nexc-bench: " << plant << ": " << e.name << " failed: " << ex.what() << "\n";
      pr.failed.push_back(e.name + ": " + ex.what());
    }
  }
  if (!commissioned) pr.machine = "(not commissioned)";
  return pr;
}

std::string seed_list(std::uint64_t first, std::uint64_t n) {
  if (n == 0) return "none";
  return n == 1 ? "family:" + std::to_string(first)
                : "family:" + std::to_string(first) + " .. family:" + std::to_string(first + n - 1);
}

/// Commissions family:first .. family:first+n-1 from their installers' nominal files and runs the
/// headline experiments on each through run_on_plant (the path of `all --plants`); a member whose
/// commissioning fails is kept with its reason, its experiments not run.
Result run_generalization(const Command& base, std::uint64_t first, std::uint64_t n, bool duration_given,
                          const std::string& out_dir) {
  if (n == 0) throw UsageError("generalization: --seeds must be at least 1");
  const std::int64_t t0 = monotonic_ns();
  std::vector<GenPlant> plants;
  for (std::uint64_t seed = first; seed < first + n; ++seed) {
    const std::string spec = "family:" + std::to_string(seed);
    GenPlant p;
    p.seed = seed;
    p.runs.plant = spec;
    Command c = base;
    c.plant = spec;
    c.o.machine_file.clear();
    // The plant file and its installer's nominal file, not yet commissioned.
    const Options o = resolve_for(c, "commission", true, duration_given);
    const sim::PlantConfig plant = load_plant_source(o.plant_file);
    p.mass_kg = sim::family_operating_mass_kg(seed);
    p.sensor = plant.inclinometer.model == sim::InclinometerModel::kFused ? "fused" : "accelerometer";
    p.soil = plant.soil.material == sim::SoilMaterial::kLoam         ? "loam"
             : plant.soil.material == sim::SoilMaterial::kStiffClay  ? "stiff_clay"
             : plant.soil.material == sim::SoilMaterial::kSandGravel ? "sand_gravel"
                                                                     : "other";
    std::cerr << "exc-bench: generalization: " << spec << " (" << fmt(p.mass_kg / 1000.0, 1) << " t, "
              << p.sensor << ", " << p.soil << "): commissioning ..." << std::flush;
    try {
      const Commissioning& cm = commissioning_for(o.plant_file, o.machine_file, o.seed);
      p.commission_motion_s = cm.arm.seconds + cm.sweeps.seconds + cm.timing.seconds;
      p.timing_refusal = cm.timing_refusal;
      std::cerr << " " << fmt(cm.wall_s, 1) << " s\n";
    } catch (const std::exception& e) {
      p.commission_failure = e.what();
      std::cerr << " failed: " << e.what() << "\n";
    }
    if (p.commission_failure.empty()) {
      p.runs = run_on_plant(base, spec, duration_given, out_dir, generalization_experiments());
    }
    plants.push_back(std::move(p));
  }
  bool overlap = false;
  for (const std::uint64_t t : kTuningSeeds) overlap = overlap || (t >= first && t < first + n);
  const std::string note =
      "Measured on " + seed_list(first, n) +
      ". Tuned on: the shipped plants ze205e and xe75d and the family members family:7 and family:11 (the "
      "goals table's plants), family:13 (the gain rule), family:3, family:4 and family:25 (the "
      "accelerometer-only sensors' filter), family:5, family:28 and family:60 (the dig's and the "
      "trajectory's tests); " +
      (overlap ? "**this range includes a tuning seed: its figures are not unseen.**"
               : "none of the measured members was used for tuning.");
  Result r = summarize_generalization(plants, note);
  r.seed = base.o.seed;
  r.plant = seed_list(first, n);
  r.machine = "each member's commissioned file (plants[].machine)";
  r.wall_time_s = static_cast<double>(monotonic_ns() - t0) * 1e-9;
  return r;
}

int run_all(Options o, const Command& c, bool duration_given) {
  if (!o.json_file.empty()) throw UsageError("all: --json is per experiment; use --out");
  if (o.out_dir.empty()) o.out_dir = "docs";
  const std::int64_t t0 = monotonic_ns();
  std::vector<Result> results;
  std::vector<std::string> names;
  int failed = 0;
  o.gen_seeds = c.all_gen_seeds;
  o.gen_first = kGenFirstSeed;
  for (const Experiment& e : experiments()) {
    if (e.name == "generalization" && o.gen_seeds == 0) continue;
    std::cerr << "exc-bench: " << e.name << " ..." << std::flush;
    try {
      Result r = run_one(e, o);
      std::cerr << " " << fmt(r.wall_time_s, 1) << " s\n";
      print_result(r);
      save_outputs(r, o, false);
      names.push_back(r.experiment);
      results.push_back(std::move(r));
    } catch (const std::exception& ex) {
      std::cerr << "\nexc-bench: " << e.name << " failed: " << ex.what() << "\n";
      ++failed;
    }
  }
  run_plot_script(o.out_dir + "/results", names);
  std::vector<PlantResults> plants;
  {
    PlantResults main_plant;
    main_plant.plant = c.plant;
    main_plant.machine = o.machine_file;
    main_plant.results = results;
    plants.push_back(std::move(main_plant));
  }
  for (const std::string& p : split_plants(c.plants)) {
    if (p == c.plant) continue;
    plants.push_back(run_on_plant(c, p, duration_given, o.out_dir));
    failed += static_cast<int>(plants.back().failed.size());
  }
  const double total = static_cast<double>(monotonic_ns() - t0) * 1e-9;
  write_text_file(o.out_dir + "/RESULTS.md", portable_paths(results_markdown(results, o, total, plants)));
  std::cerr << "exc-bench: wrote " << o.out_dir << "/RESULTS.md (" << fmt(total, 1) << " s)\n";
  return failed == 0 ? 0 : 1;
}

int main_impl(int argc, char** argv) {
  Command c;
  CLI::App app;
  build(app, c);
  // An unknown first word is most likely a mistyped experiment: say so (CLI11 would only say
  // that the argument was not expected).
  const auto names = app.get_subcommands({});
  if (argc > 1 && argv[1][0] != '-' && std::none_of(names.begin(), names.end(), [&](const CLI::App* sub) {
        return sub->get_name() == argv[1];
      }))
    throw UsageError("unknown experiment '" + std::string(argv[1]) + "' (exc-bench list)");
  switch (cli::parse(app, argc, argv)) {
    case cli::Parsed::kHelp:
      std::cout << cli::help_text(app);
      return 0;
    case cli::Parsed::kVersion:
      std::cout << cli::version_line("exc-bench") << "\n";
      return 0;
    case cli::Parsed::kRun:
      break;
  }
  const std::string what = app.get_subcommands().front()->get_name();
  if (what == "list") {
    for (const Experiment& e : experiments()) std::cout << e.name << "\t" << e.description << "\n";
    return 0;
  }
  if (what == "all") {
    const Options o = resolve(app, c);
    split_plants(c.plants);  // refuse a malformed list before an hour of experiments
    return run_all(o, c, app.count("--duration") > 0);
  }
  if (what == "generalization") {
    if (!c.o.machine_file.empty() || app.count("--plant") > 0)
      throw UsageError(
          "generalization: the members' plants and nominal files are its own (no --plant, --machine)");
    Options o = c.o;
    if (app.count("--duration") > 0) o.duration_s = c.duration_s;
    o.gen_seeds = c.gen_seeds;
    o.gen_first = c.gen_first;
    for (const Experiment& e : experiments()) {
      if (e.name != what) continue;
      const Result r = run_one(e, o);
      print_result(r);
      save_outputs(r, o, false);
    }
    return 0;
  }
  if (what == "commission") {
    const Options o = resolve(app, c);
    if (o.out_dir.empty()) throw UsageError("commission: --out CALIBRATED.yaml is required");
    const core::MachineConfig nominal = core::load_machine_config(o.machine_file);
    std::cerr << "exc-bench: commissioning plant " << o.plant_file << " from " << o.machine_file << " ...\n";
    const Commissioning cm = commission(load_plant_source(o.plant_file), nominal, o.seed);
    write_commissioning(cm, o.out_dir);
    std::cout << "wrote " << o.out_dir << " (arm: " << cm.arm.data.poses.size() << " poses, RMS residual "
              << fmt(cm.arm_fit.rms_m * 1000, 2) << " mm; joints: pwm_error_p95 "
              << fmt(cm.joint_fit.pwm_error_p95, 4) << ", seconds of motion "
              << fmt(cm.joint_fit.joints[0].seconds_of_motion, 1) << " / "
              << fmt(cm.joint_fit.joints[1].seconds_of_motion, 1) << " / "
              << fmt(cm.joint_fit.joints[2].seconds_of_motion, 1) << " s; " << fmt(cm.wall_s, 1)
              << " s wall) and its data beside it\n";
    return 0;
  }
  for (const Experiment& e : experiments()) {
    if (e.name != what) continue;
    const Options o = resolve(app, c);
    const Result r = run_one(e, o);
    print_result(r);
    save_outputs(r, o, true);
    return 0;
  }
  throw UsageError("unknown experiment '" + what + "' (exc-bench list)");
}

}  // namespace

Result run_generalization_experiment(const Options& o) {
  // The members' plants and nominal files are the experiment's own; the rest of the options
  // (seed, duration, output directory) go to every member's experiments.
  Command c;
  c.o = o;
  c.o.plant_file.clear();
  c.o.machine_file.clear();
  c.o.nominal_machine_file.clear();
  c.o.json_file.clear();
  if (o.duration_s) c.duration_s = *o.duration_s;
  return run_generalization(c, o.gen_first, o.gen_seeds, o.duration_s.has_value(), o.out_dir);
}

}  // namespace exc::bench

int main(int argc, char** argv) {
  namespace cli = exc::cli;
  try {
    return exc::bench::main_impl(argc, argv);
  } catch (const cli::UsageError& e) {
    std::cerr << "exc-bench: error: " << e.what() << "\n(see exc-bench --help)\n";
    return cli::kExitUsage;
  } catch (const exc::core::ConfigError& e) {  // machine and plant files (one error type)
    std::cerr << "exc-bench: error: machine or plant file refused: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "exc-bench: " << e.what() << "\n";
    return cli::kExitFailure;
  }
}
