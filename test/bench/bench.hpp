// exc-bench: the product's figures measured in simulation (DESIGN.md "exc-bench output").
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
Result run_valve_timing(const Options& o);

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
/// The object of DESIGN.md: {"experiment","plant","seed","metrics","paper"} (+ "machine").
std::string result_json(const Result& r);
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
  std::string issue;    ///< e.g. "#11"
};

/// The issues' goals, in the order of the table.
const std::vector<Goal>& goals();
/// The experiments the goals table needs.
std::set<std::string> goal_experiments();
/// "family:7" -> "family_7": a plant spec as a directory name.
std::string sanitize_plant(const std::string& plant);

/// docs/RESULTS.md text for these results; `plants` (the main one first) fills the goals table.
std::string results_markdown(const std::vector<Result>& results, const Options& o, double total_wall_s,
                             const std::vector<PlantResults>& plants = {});

}  // namespace exc::bench
