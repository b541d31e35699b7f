// exc-bench: the product's figures measured in simulation (docs/OVERVIEW.md "exc-bench output").
//
// Every experiment is a function Options -> Result. A Result holds
//   - metrics: measured values, snake_case names with the SI unit as suffix (_s, _rad, _rad_s, _m;
//     plain ratios as fractions), stable once published in docs/RESULTS.md;
//   - paper:   the paper's or a published figure to compare with, same naming (empty when none);
//   - a table (what is printed, and what RESULTS.md shows), notes (Markdown), and optional traces
//     (columns of numbers) that plot_results.py turns into the PNG plots.
// Nothing here runs in the daemon's 100 Hz path: the bench allocates and throws freely; only the
// daemon loop and the plant it drives are the product code under test.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace exc::bench {

/// Command-line settings shared by every experiment.
struct Options {
  std::string plant_file;    ///< plant YAML (the simulated truth); default: the ze205e plant
  std::string plant_name;    ///< its stem ("ze205e"), for messages and the machine file lookup
  std::string machine_file;  ///< machine YAML the daemon believes; default config/machines/<plant>.yaml
  /// The nominal file machine_file was commissioned from ("" when machine_file is used as given).
  std::string nominal_machine_file;
  std::uint64_t seed = 42;
  std::optional<double> duration_s;  ///< experiment-specific length override (sim_speed: simulated s)
  std::string json_file;             ///< --json: write the result object here
  std::string out_dir;               ///< --out: traces (and plots) go to OUT/results/
  bool quiet = false;                ///< no table on stdout (used by `all`)
  /// generalization: the family members family:gen_first .. family:gen_first+gen_seeds-1.
  std::uint64_t gen_seeds = 10;
  std::uint64_t gen_first = 1000;
};

/// One table: header and rows of already formatted cells.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

/// Named columns of equal length, written as one JSON object for the plotting script.
struct Trace {
  std::string name;  ///< file stem: OUT/results/<name>.trace.json
  std::vector<std::pair<std::string, std::vector<double>>> columns;
  std::map<std::string, std::string> attributes;  ///< free-form labels (units, titles)

  std::vector<double>& column(const std::string& key);
};

struct Result {
  std::string experiment;
  std::string title;    ///< section heading in RESULTS.md
  std::string summary;  ///< one paragraph: what was measured and how (Markdown)
  std::string plant;    ///< plant file used
  std::string machine;  ///< machine file used
  std::uint64_t seed = 0;
  std::vector<std::pair<std::string, double>> metrics;
  std::vector<std::pair<std::string, double>> paper;
  std::vector<Table> tables;
  std::vector<std::string> notes;  ///< Markdown paragraphs after the tables
  std::vector<Trace> traces;
  std::vector<std::pair<std::string, std::string>> plots;  ///< (png file name, caption)
  double wall_time_s = 0.0;                                ///< how long the experiment took
  /// Further members of the JSON object: (key, JSON text), e.g. generalization's "plants" array.
  std::vector<std::pair<std::string, std::string>> json_sections;

  void metric(const std::string& name, double value) { metrics.emplace_back(name, value); }
  void paper_value(const std::string& name, double value) { paper.emplace_back(name, value); }
};

struct Experiment {
  std::string name;
  std::string description;
  std::function<Result(const Options&)> run;
};

/// Every experiment, in the order of RESULTS.md.
const std::vector<Experiment>& experiments();

// The experiments (one source file each).
Result run_sim_speed(const Options& o);
Result run_stroke_times(const Options& o);
Result run_pwm_sweep(const Options& o);
Result run_estimator(const Options& o);
Result run_sensor_dynamics(const Options& o);
Result run_joint_teleop_step(const Options& o);
Result run_safety_latency(const Options& o);
Result run_plant_realism(const Options& o);
Result run_velocity(const Options& o);
Result run_trajectory(const Options& o);
Result run_teleop(const Options& o);
Result run_bucket_lock(const Options& o);
Result run_soak(const Options& o);
Result run_dig(const Options& o);
Result run_grade(const Options& o);
Result run_calibration(const Options& o);
Result run_joint_model(const Options& o);
/// bench_main.cpp: commissions each member and runs the headline experiments (run_on_plant).
Result run_generalization_experiment(const Options& o);
Result run_valve_timing(const Options& o);
Result run_realtime(const Options& o);

// ---- small shared helpers -----------------------------------------------------------------
/// Fixed-point text of v with `digits` decimals ("n/a" for NaN).
std::string fmt(double v, int digits = 3);
/// v in milliseconds with `digits` decimals.
std::string fmt_ms(double seconds, int digits = 1);
/// "0p4" for 0.4: a number as it can appear in a metric name.
std::string name_number(double v, int digits = 1);

double mean(const std::vector<double>& v);
double rms(const std::vector<double>& v);
double stddev(const std::vector<double>& v);
/// q-quantile (0..1) by linear interpolation; NaN for an empty vector.
double quantile(std::vector<double> v, double q);
double max_abs(const std::vector<double>& v);

/// CLOCK_MONOTONIC [ns].
std::int64_t monotonic_ns() noexcept;

// ---- output -------------------------------------------------------------------------------
void print_result(const Result& r);
/// The object of docs/OVERVIEW.md "exc-bench output": {"experiment","plant","seed","metrics","paper"} (+
/// "machine").
std::string result_json(const Result& r);
/// `text` with the temporary directory written as $TMPDIR/ and the working directory's files
/// relative to it: what files under --out (committed as docs/) say of paths.
std::string portable_paths(std::string text);
void write_text_file(const std::string& path, const std::string& text);
/// Writes every trace of r to dir/<name>.trace.json.
void write_traces(const Result& r, const std::string& dir);
/// Runs plot_results.py on dir; returns false (with a message on stderr) when it cannot.
bool run_plot_script(const std::string& results_dir, const std::vector<std::string>& experiments);
/// The experiments of one plant for the goals table of RESULTS.md.
struct PlantResults {
  std::string plant;    ///< as given to --plant / --plants ("ze205e", "family:7")
  std::string machine;  ///< the (commissioned) machine file the experiments used
  std::vector<Result> results;
  std::vector<std::string> failed;  ///< "experiment: reason" for those that threw
};

/// One goal an issue sets on a metric (goals to reach and report, never test thresholds).
struct Goal {
  std::string experiment;  ///< "" = the worst value over every experiment that reports the metric
  std::string metric;
  double bound = 0.0;
  bool at_most = true;  ///< metric <= bound (else >= bound)
  std::string issue;    ///< the goal set it belongs to, e.g. "control"
};

/// The issues' goals, in the order of the table.
const std::vector<Goal>& goals();
/// The experiments the goals table needs.
std::set<std::string> goal_experiments();
/// "family:7" -> "family_7": a plant spec as a directory name.
std::string sanitize_plant(const std::string& plant);

// ---- generalization (exp_generalization.cpp) ----------------------------------------------

/// One member of the plant family as `exc-bench generalization` measured it.
struct GenPlant {
  std::uint64_t seed = 0;
  double mass_kg = std::numeric_limits<double>::quiet_NaN();
  std::string sensor;              ///< its inclinometer.model ("fused", "accelerometer")
  std::string soil;                ///< its soil.material ("loam", "stiff_clay", "sand_gravel")
  std::string commission_failure;  ///< why commissioning failed ("" = commissioned)
  std::string timing_refusal;      ///< why fit-timing refused ("" = fitted; nominal timing kept)
  /// Daemon time of the three commissioning procedures (arm collect, joint sweeps, valve-timing
  /// excitations) [s]; NaN if failed.
  double commission_motion_s = std::numeric_limits<double>::quiet_NaN();
  PlantResults runs;  ///< the headline experiments (none when commissioning failed)
};

/// A headline figure: the experiment's own metric name, which way is bad, the goals and the paper.
struct GenFigure {
  std::string experiment;
  std::string metric;
  bool at_most = true;  ///< an error or a time (worst = largest); false: a fill (worst = smallest)
  double goal_median;   ///< the goal for the median over unseen members (NaN: none)
  double goal_worst;    ///< the goal for the worst unseen member (NaN: none)
  double paper;         ///< the paper's figure when the experiment reports none (NaN: none)
};

/// Median and worst of one figure over the members that delivered it (non-finite values left out).
struct GenStat {
  double median = std::numeric_limits<double>::quiet_NaN();
  double worst = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t worst_seed = 0;  ///< the member that gave `worst` (the first such)
  int n = 0;                     ///< members that delivered the figure
};

/// The headline figures, in the order of the table.
const std::vector<GenFigure>& generalization_figures();
/// The experiments they come from.
std::set<std::string> generalization_experiments();
/// The soils dig is judged by separately ("loam", "stiff_clay", "sand_gravel").
std::vector<std::string> generalization_soils();
/// Median and worst of (seed, value) pairs; `at_most` says worst = largest.
GenStat gen_stat(const std::vector<std::pair<std::uint64_t, double>>& values, bool at_most);
/// The generalization Result: metrics gen_<metric>_median / _worst / _worst_seed per figure (dig also
/// per soil), gen_commission_motion_s_*, gen_plants, gen_commission_failures, gen_task_failures
/// (an experiment that threw or left a headline figure NaN); tables; the JSON "plants" array.
/// `seeds_note` (Markdown) says which seeds were measured and which were used for tuning.
Result summarize_generalization(const std::vector<GenPlant>& plants, const std::string& seeds_note);

/// docs/RESULTS.md text for these results; `plants` (the main one first) fills the goals table.
std::string results_markdown(const std::vector<Result>& results, const Options& o, double total_wall_s,
                             const std::vector<PlantResults>& plants = {});

}  // namespace exc::bench
